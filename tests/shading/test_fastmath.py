"""The vectorisable power used by the kernel, against float64 x**y; the kernel's intrinsics."""

import numba
import numpy as np
import pytest

from phonglab.shading._fastmath import power, prefetch_lines, select


@numba.njit
def power_all(x, y):
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = power(x[i], y[i])
    return out


@numba.njit
def select_all(condition, a, b):
    out = np.empty_like(a)
    for i in range(a.shape[0]):
        out[i] = select(condition[i], a[i], b[i])
    return out


@numba.njit
def prefetch_all(values, ids):
    prefetch_lines(values, 0, 64)  # past the end too: a prefetch never faults
    prefetch_lines(ids, 2, 1)
    return values.sum()


class TestPower:
    def test_float32_accuracy(self):
        rng = np.random.default_rng(7)
        x = (rng.uniform(0, 1, 100_000) ** rng.uniform(0, 4, 100_000)).astype(np.float32)
        y = rng.uniform(0, 128, 100_000).astype(np.float32)
        result = power_all(x, y).astype(np.float64)
        exact = x.astype(np.float64) ** y.astype(np.float64)
        assert np.abs(result - exact).max() < 2e-7
        visible = exact > 1e-6
        assert (np.abs(result - exact)[visible] / exact[visible]).max() < 5e-6

    @pytest.mark.parametrize("dtype", [np.float32, np.float64])
    def test_special_values(self, dtype):
        x = np.array([0, 0, 1, 0.5, 1e-30, 2.0], dtype)
        y = np.array([0, 3, 128, 0, 0.5, 3], dtype)
        np.testing.assert_allclose(power_all(x, y), [1, 0, 1, 1, 1e-15, 8], rtol=1e-6)

    def test_float64_is_exact(self):
        x = np.linspace(0.001, 1, 1000)
        y = np.linspace(0, 100, 1000)
        np.testing.assert_allclose(power_all(x, y), x**y, rtol=1e-15)

    def test_select(self):
        np.testing.assert_array_equal(select_all(np.array([True, False]), np.array([1.0, 2.0]),
                                                 np.array([3.0, 4.0])), [1.0, 4.0])


def test_prefetch_emits_prefetch_instructions_and_reads_nothing():
    values = np.arange(4, dtype=np.float32)
    assert prefetch_all(values, np.zeros(4, np.int32)) == 6.0
    assert "prefetcht0" in next(iter(prefetch_all.inspect_asm().values()))

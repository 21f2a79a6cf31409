"""Tests for phonglab.shading.supersample: the compiled supersample mean against numpy's."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from phonglab.shading.supersample import sample_mean


@pytest.mark.parametrize("threads", [1, 2])
def test_sample_mean_is_the_mean_of_the_scattered_samples(threads):
    rng = np.random.default_rng(7)
    mask = rng.random((37, 23, 4)) < 0.6
    mask[5] = False  # a row without hits
    mask[9] = True  # a row of hits only
    radiance = rng.random((int(mask.sum()), 3), dtype=np.float32) * 4.0
    samples = np.zeros(mask.shape + (3,), np.float32)
    samples[mask] = radiance
    out = np.full((37, 23, 3), np.nan, np.float32)
    previous = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        sample_mean(mask, radiance, out)
    finally:
        numba.set_num_threads(previous)
    np.testing.assert_array_equal(out, samples.mean(axis=2, dtype=np.float32))


def test_sample_mean_without_hits_is_zero():
    out = np.full((2, 3, 3), np.nan, np.float32)
    sample_mean(np.zeros((2, 3, 4), bool), None, out)
    np.testing.assert_array_equal(out, 0.0)

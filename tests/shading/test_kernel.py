"""The kernel's variants (one per model flags and light kinds) against the generic kernel they replaced."""

import numpy as np
import pytest

from helpers import generic_kernel
from phonglab.shading import kernel
from phonglab.shading.kernel import FLAGS, KINDS, light_kinds, shade_kernel
from phonglab.shading.weights import COS_CUTOFF, EXPONENT, HAS_SPOT, KC, KQ, LIGHT_COLUMNS, POSITIONAL, SX, SZ, X, Z

SEED = 20261215


def random_table(rng, kinds):
    """A packed light table (`pack_lights` layout) with one light of each kind in ``kinds``, in that order."""
    table = np.zeros((len(kinds), LIGHT_COLUMNS))
    for row, kind in zip(table, kinds, strict=True):
        if kind == "directional":
            direction = rng.normal(size=3)
            row[X : Z + 1] = direction / np.linalg.norm(direction)
            row[KC] = 1.0
            continue
        row[POSITIONAL] = 1.0
        row[X : Z + 1] = rng.uniform(-3, 3, 3)
        row[KC : KQ + 1] = rng.uniform(0.2, 1.5), rng.uniform(0, 0.5), rng.uniform(0, 0.3)
        if kind == "spot":
            axis = rng.normal(size=3)
            row[HAS_SPOT] = 1.0
            row[SX : SZ + 1] = axis / np.linalg.norm(axis)
            row[COS_CUTOFF] = np.cos(np.radians(rng.uniform(20, 90)))
            row[EXPONENT] = rng.uniform(0, 40)
    return table


def random_arguments(rng, kinds, flags, dtype, n=1000, materials=3):
    """Random kernel arguments: ``n`` samples, ``materials`` front (and as many back) materials, the lights."""
    lights = random_table(rng, kinds)
    rows, count = 2 * materials, len(kinds)
    facing = rng.random(n) < 0.7
    ids = rng.integers(0, materials, n).astype(np.int32)
    ids[: n // 2] = 1  # the first half of the blocks has one material (the kernel's uniform path)
    weights = [rng.uniform(0, 1, (rows, count, 3)) for _ in range(3)]
    return [np.ascontiguousarray(a, dtype=dtype) for a in (
        rng.uniform(-4, 4, (n, 3)), rng.normal(size=(n, 3)))] + [ids, facing] + [
        np.ascontiguousarray(a, dtype=dtype) for a in (
            lights, *weights, rng.uniform(0, 0.3, (rows, 3)), rng.uniform(0, 0.3, (rows, 3)),
            rng.uniform(0, 120, rows), rng.uniform(-6, 6, 3), (0.0, 0.0, 1.0))] + [
        np.array(flags, dtype=np.int64)]


def outputs(shade, arguments, dtype):
    """(radiance, AOVs, counters) of ``shade`` (a kernel) on ``arguments``."""
    n, write_aovs = arguments[0].shape[0], arguments[-1][FLAGS.index("write_aovs")]
    out = np.full((n, 3), np.nan, dtype=dtype)
    aovs = np.full((4, n, 3) if write_aovs else (4, 1, 3), np.nan, dtype=dtype)
    counters = shade(*arguments, out, aovs)
    return out, aovs, counters


def flags(**on):
    return tuple(int(on.get(name, False)) for name in FLAGS)


# Each flag on and off, each kind alone and all together (7 variants of the 14, cached on disk).
CASES = [
    (flags(local_viewer=True), ("point",) * 8),
    (flags(local_viewer=True), ("spot", "point", "spot")),
    (flags(local_viewer=True), ("directional", "directional")),
    (flags(local_viewer=True), ("point", "spot", "directional", "point")),
    (flags(blinn=True), ("directional", "point", "spot")),
    (flags(blinn=True, two_sided=True, write_aovs=True), ("spot", "directional", "point")),
    (flags(local_viewer=True, clamp=True, separate_specular=True), ("point", "directional", "spot")),
    (flags(local_viewer=True, clamp=True), ("point", "spot", "directional")),
    (flags(two_sided=True, separate_specular=True, write_aovs=True), ("directional", "spot")),
]


class TestVariantsAgainstGenericKernel:
    """Radiance, AOVs and counters of each variant against the generic kernel's, relative to each sample's
    largest channel: to 1e-6 in float64. In float32 both kernels are up to 1.5-5e-6 from the float64 result
    (σ up to 120 and τ up to 40 amplify a rounding in d; the variants sum and contract in another order), so
    there the variant must agree with the generic kernel and with the float64 result to 1e-6 at the 99th
    percentile, and with the float64 result to 1e-5 everywhere."""

    @pytest.mark.parametrize("dtype", [np.float32, np.float64])
    @pytest.mark.parametrize(("flag_values", "kinds"), CASES)
    def test_random_inputs(self, flag_values, kinds, dtype):
        if dtype is np.float64 and CASES.index((flag_values, kinds)) not in (3, 4, 8):
            pytest.skip("float64: the variants with every kind of light (Phong, Blinn) and spot + directional")
        rng = np.random.default_rng([SEED, CASES.index((flag_values, kinds))])
        arguments = random_arguments(rng, kinds, flag_values, dtype)
        new, old = outputs(shade_kernel, arguments, dtype), outputs(generic_kernel.shade_kernel, arguments, dtype)
        in_float64 = [a.astype(np.float64) if a.dtype == np.float32 else a for a in arguments]
        exact = outputs(generic_kernel.shade_kernel, in_float64, np.float64)
        compared = [(new[0], old[0], exact[0])]
        if flag_values[FLAGS.index("write_aovs")]:
            compared.append((new[1], old[1], exact[1]))
        else:
            assert np.isnan(new[1]).all()  # not written
        # relative to the sample's largest radiance channel (AOVs too: a term may be 0)
        scale = np.maximum(np.abs(exact[0]).max(axis=-1, keepdims=True), np.finfo(dtype).tiny)
        for got, expected, reference in compared:
            assert np.isfinite(got).all()
            difference = np.abs(got - expected) / scale
            if dtype is np.float64:
                assert difference.max() <= 1e-6
            else:
                assert np.quantile(difference, 0.99) <= 1e-6
                error = np.abs(got - reference) / scale
                assert np.quantile(error, 0.99) <= 1e-6
                assert error.max() <= 1e-5
        assert new[2][kernel.ZERO_ATTENUATION] == old[2][generic_kernel.ZERO_ATTENUATION]
        assert new[2][kernel.REFUSED] == new[2][kernel.NON_FINITE] == 0

    def test_a_zero_attenuation_is_counted_as_before(self):
        rng = np.random.default_rng(SEED)
        arguments = random_arguments(rng, ("point", "spot"), flags(local_viewer=True), np.float32, n=300)
        lights = arguments[4]
        lights[:, KC : KQ + 1] = 0.0, 0.0, 1.0
        lights[:, X : Z + 1] = arguments[0][[5, 250]]  # each light at a sample
        lights[1, SX : SZ + 1] = 0.0, 0.0, 1.0
        lights[1, COS_CUTOFF] = -1.0  # a cone of 180° minus rounding: the sample at the light is counted
        new = outputs(shade_kernel, arguments, np.float32)[2]
        old = outputs(generic_kernel.shade_kernel, arguments, np.float32)[2]
        assert new[kernel.ZERO_ATTENUATION] == old[generic_kernel.ZERO_ATTENUATION] == 2


class TestLightKinds:
    def test_kinds_of_a_table(self):
        rng = np.random.default_rng(SEED)
        assert light_kinds(random_table(rng, ("point", "spot"))) == (False, True, True)
        assert light_kinds(random_table(rng, ("directional",))) == (True, False, False)
        assert light_kinds(random_table(rng, ())) == (False, False, False)
        assert KINDS == ("directional", "point", "spot")

    def test_a_spot_light_without_a_cone_is_a_point_light(self):
        from phonglab import SpotLight
        from phonglab.shading import pack_lights

        table, _, _ = pack_lights([SpotLight((0, 0, 1), (0, 0, -1), cutoff=180.0)])
        assert light_kinds(table) == (False, True, False)

    def test_a_scene_compiles_only_its_variant(self):
        kernel.variant.cache_clear()
        rng = np.random.default_rng(SEED)
        arguments = random_arguments(rng, ("point",) * 3, flags(local_viewer=True), np.float32, n=200)
        outputs(shade_kernel, arguments, np.float32)
        outputs(shade_kernel, arguments, np.float32)
        info = kernel.variant.cache_info()
        assert (info.misses, info.hits, info.currsize) == (1, 1, 1)
        assert kernel.variant(False, False, True, False).signatures  # Phong; point lights only


class TestBlocksAndThreads:
    def test_a_sample_is_shaded_the_same_in_any_block_and_on_any_number_of_threads(self):
        import numba

        rng = np.random.default_rng(SEED)
        arguments = random_arguments(rng, ("point", "spot", "directional"), flags(local_viewer=True), np.float32,
                                     n=1000)
        threads = numba.get_num_threads()
        try:
            numba.set_num_threads(1)
            one = outputs(shade_kernel, arguments, np.float32)
        finally:
            numba.set_num_threads(threads)
        every = outputs(shade_kernel, arguments, np.float32)
        head = outputs(shade_kernel, [a[:301] for a in arguments[:4]] + arguments[4:], np.float32)  # a partial block
        np.testing.assert_array_equal(every[0], one[0])
        np.testing.assert_array_equal(head[0], every[0][:301])
        np.testing.assert_array_equal(every[2], one[2])

    def test_refused_samples_and_non_finite_values_are_counted(self):
        rng = np.random.default_rng(SEED)
        arguments = random_arguments(rng, ("point",), flags(local_viewer=True), np.float32, n=300)
        arguments[0][7] = np.nan
        arguments[1][200] = 0.0
        arguments[5][:, :, 0] = np.finfo(np.float32).max  # ambient weights: the red channel overflows
        counters = outputs(shade_kernel, arguments, np.float32)[2]
        assert counters[kernel.REFUSED] == 2
        assert counters[kernel.NON_FINITE] > 0

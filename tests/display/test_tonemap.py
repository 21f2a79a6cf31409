"""Tests for phonglab.display.tonemap: hand-computed values, colour-hdri as the reference for its operators."""

from __future__ import annotations

import numpy as np
import pytest

from phonglab._colour import colour_hdri, colour_science
from phonglab.display.tonemap import (
    AGX_MAX_EV,
    AGX_MIN_EV,
    TONEMAPS,
    fit_peak,
    luminance,
    luminance_weights,
    tonemap,
    tonemap_agx,
    tonemap_pbr_neutral,
    tonemap_reinhard,
)
from phonglab.errors import InputError
from phonglab.spaces import WORKING_SPACES, working_space

REC709_Y = np.array([0.2126, 0.7152, 0.0722])
#: A luminance ramp from black to 10**4 (grey, so every operator sees Y = value).
GREY_RAMP = np.repeat(np.concatenate([[0.0], np.geomspace(1e-5, 1e4, 1500)])[:, None], 3, axis=1)


def _positive_image(seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.lognormal(-1.0, 1.5, (6, 7, 3))


class TestLuminance:
    def test_rec709_weights(self):
        np.testing.assert_allclose(luminance_weights("sRGB"), REC709_Y, atol=1e-4)

    @pytest.mark.parametrize("name", list(WORKING_SPACES))
    def test_weights_are_the_Y_row_of_the_space_table(self, name):
        space = working_space(name)
        np.testing.assert_array_equal(luminance_weights(name), space.matrix_RGB_to_XYZ()[1])
        np.testing.assert_allclose(luminance_weights(space).sum(), 1.0, atol=1e-15)
        derived = colour_science().normalised_primary_matrix(space.primaries, space.whitepoint)[1]
        np.testing.assert_allclose(luminance_weights(name), derived, atol=1e-15)

    def test_any_leading_shape(self):
        rgb = _positive_image()
        np.testing.assert_allclose(luminance(rgb), rgb @ luminance_weights("sRGB"))
        assert luminance(rgb[0, 0]).shape == ()


@pytest.mark.parametrize("name", sorted(TONEMAPS))
class TestEveryOperator:
    def test_black_stays_black(self, name):
        out = tonemap(np.zeros((2, 3, 3)), name)
        np.testing.assert_array_equal(out, 0.0)

    def test_monotonic_on_luminance_ramp(self, name):
        y = tonemap(GREY_RAMP, name) @ REC709_Y
        assert np.all(np.diff(y) >= -1e-12), np.diff(y).min()
        assert y[-1] > y[1]

    def test_finite_on_huge_input(self, name):
        rgb = np.array([[1e30, 1e30, 1e30], [1e30, 0.0, 0.0], [0.5, 0.2, 0.1], [0.0, 0.0, 0.0]])
        assert np.all(np.isfinite(tonemap(rgb, name)))

    def test_keeps_shape(self, name):
        rgb = _positive_image()
        assert tonemap(rgb, name).shape == rgb.shape


@pytest.mark.parametrize("name", sorted(n for n, t in TONEMAPS.items() if t.hue_preserving))
def test_hue_preserving_operators_keep_rgb_ratios(name):
    rgb = np.array([[0.3, 0.2, 0.1], [1.2, 0.6, 0.3], [5.0, 2.5, 1.25]])
    out = tonemap(rgb, name)
    np.testing.assert_allclose(out / out[:, :1], rgb / rgb[:, :1], rtol=1e-9)


def test_fit_peak_keeps_ratios_and_leaves_in_range_pixels():
    rgb = np.array([[4.0, 2.0, 1.0], [0.5, 0.25, 0.0], [1.0, 1.0, 1.0], [0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(fit_peak(rgb), [[1.0, 0.5, 0.25], [0.5, 0.25, 0.0], [1, 1, 1], [0, 0, 0]])


class TestColourHdri:
    @pytest.mark.parametrize(
        "name, suffix, params, takes_colourspace",
        [
            ("reinhard2004", "Reinhard2004", {"f": -1.0}, True),
            ("filmic", "filmic", {}, False),
            ("schlick1994", "Schlick1994", {"p": 3.0}, True),
            ("tumblin1999", "Tumblin1999", {}, True),
            ("simple", "simple", {}, False),
            ("normalisation", "normalisation", {}, True),
            ("logarithmic", "logarithmic", {"q": 2.0, "k": 3.0}, True),
            ("exponential", "exponential", {}, True),
            ("logarithmic-mapping", "logarithmic_mapping", {"p": 2.0}, True),
            ("exponentiation-mapping", "exponentiation_mapping", {}, True),
        ],
    )
    def test_equals_direct_call(self, name, suffix, params, takes_colourspace):
        rgb = _positive_image()
        direct = getattr(colour_hdri(), f"tonemapping_operator_{suffix}")
        kwargs = dict(params)
        if takes_colourspace:
            kwargs["colourspace"] = colour_science().RGB_COLOURSPACES["sRGB"]
        # colour-hdri derives its luminance from the primaries, as the space table does.
        np.testing.assert_allclose(tonemap(rgb, name, **params), direct(rgb, **kwargs), rtol=1e-12, atol=1e-15)

    def test_finite_picture_that_the_formula_divides_by_zero_is_refused_by_name(self):
        # issue 13: a 3×3 picture of 1e-30: log10(1 + 1e-30) is 0 in float64, so colour-hdri's logarithmic
        # operator computes 0 / 0 at every pixel; phonglab names the display instead of passing NaN on
        rgb = np.full((3, 3, 3), 1e-30)
        with np.errstate(divide="ignore", invalid="ignore"):
            assert np.isnan(colour_hdri().tonemapping_operator_logarithmic(rgb)).all()
        with pytest.raises(InputError, match="at 9 of 9 pixels") as caught:
            tonemap(rgb, "logarithmic")
        assert (caught.value.key, caught.value.value) == ("display", "logarithmic")
        # a dim picture the formula can take is mapped as colour-hdri maps it: every pixel at L_max → 1
        np.testing.assert_allclose(tonemap(np.full((3, 3, 3), 1e-3), "logarithmic"), 1.0, rtol=1e-12)

    def test_colourspace_is_passed(self):
        rgb = _positive_image()
        expected = colour_hdri().tonemapping_operator_Schlick1994(
            rgb, colourspace=colour_science().RGB_COLOURSPACES["ACEScg"]
        )
        np.testing.assert_allclose(tonemap(rgb, "schlick1994", colourspace="ACEScg"), expected, rtol=1e-12)
        assert not np.allclose(tonemap(rgb, "schlick1994", colourspace="sRGB"), expected, rtol=1e-6)


class TestReinhard:
    def test_white_point_formula_on_grey(self):
        # L_out = L (1 + L / Lw^2) / (1 + L): L = 1, Lw = 2 gives 1.25 / 2.
        np.testing.assert_allclose(tonemap_reinhard([1.0, 1.0, 1.0], white=2.0), [0.625] * 3)

    def test_white_maps_to_one(self):
        np.testing.assert_allclose(tonemap_reinhard([3.0, 3.0, 3.0], white=3.0), [1.0] * 3)

    def test_default_white_is_image_maximum(self):
        ramp = np.repeat(np.array([[0.5], [2.0], [8.0]]), 3, axis=1)
        out = tonemap_reinhard(ramp)
        np.testing.assert_allclose(out[-1], 1.0)
        np.testing.assert_allclose(out[1], 2.0 * (1 + 2.0 / 64.0) / 3.0)

    def test_scales_rgb_by_luminance_ratio(self):
        rgb = np.array([0.8, 0.4, 0.2])
        lum = rgb @ REC709_Y
        expected = rgb * (lum * (1 + lum / 16.0) / (1 + lum)) / lum
        np.testing.assert_allclose(tonemap_reinhard(rgb, white=4.0), expected, rtol=1e-4)

    def test_overflowing_channel_scales_the_triple(self):
        # Saturated red: L = 2.126 maps to 0.68, but R would reach 3.2; the triple
        # is divided by its peak instead of clamping red alone.
        out = tonemap_reinhard([[10.0, 1.0, 0.0]], white=1e6)
        np.testing.assert_allclose(out, [[1.0, 0.1, 0.0]], atol=1e-12)

    def test_bad_white(self):
        with pytest.raises(ValueError, match="white"):
            tonemap_reinhard([1.0, 1.0, 1.0], white=0.0)


class TestPbrNeutral:
    """Values worked by hand from the specification's equations."""

    def test_below_compression_subtracts_offset(self):
        # min = 0.1 >= 0.08: offset 0.04; peak 0.46 < 0.76: returned as is.
        np.testing.assert_allclose(tonemap_pbr_neutral([0.5, 0.3, 0.1]), [0.46, 0.26, 0.06])

    def test_toe(self):
        # min = 0.05 < 0.08: offset = 0.05 - 6.25 * 0.05**2 = 0.034375.
        np.testing.assert_allclose(
            tonemap_pbr_neutral([0.05, 0.2, 0.5]), [0.015625, 0.165625, 0.465625]
        )
        # Grey 0.04: offset 0.04 - 6.25 * 0.0016 = 0.03, leaving 0.01.
        np.testing.assert_allclose(tonemap_pbr_neutral([0.04] * 3), [0.01] * 3)

    def test_highlight_compression(self):
        # (2, 1, 0.5) - 0.04 = (1.96, 0.96, 0.46); d = 0.24;
        # newPeak = 1 - 0.0576 / (1.96 + 0.24 - 0.76) = 0.96; scale 0.96 / 1.96;
        # g = 1 - 1 / (0.15 * (1.96 - 0.96) + 1) = 0.15 / 1.15.
        g = 0.15 / 1.15
        scaled = np.array([1.96, 0.96, 0.46]) * 0.96 / 1.96
        expected = scaled * (1 - g) + 0.96 * g
        np.testing.assert_allclose(tonemap_pbr_neutral([2.0, 1.0, 0.5]), expected, atol=1e-12)
        np.testing.assert_allclose(expected[0], 0.96)

    def test_continuous_at_compression_start(self):
        below = tonemap_pbr_neutral([0.7999999] * 3)
        above = tonemap_pbr_neutral([0.8000001] * 3)
        np.testing.assert_allclose(below, above, atol=1e-6)

    def test_approaches_white(self):
        np.testing.assert_allclose(tonemap_pbr_neutral([1e9, 1e9, 1e9]), [1.0] * 3, atol=1e-9)


class TestAgX:
    @staticmethod
    def _sigmoid(x: float) -> float:
        return (
            15.5 * x**6 - 40.14 * x**5 + 31.96 * x**4 - 6.868 * x**3
            + 0.4298 * x**2 + 0.1191 * x - 0.00232
        )

    def test_middle_grey(self):
        # Grey passes the matrices unchanged (their rows sum to 1 to 4 digits), so
        # 0.18 encodes to (log2 0.18 + 12.47393) / 16.5 = 10 / 16.5 exactly.
        x = (np.log2(0.18) - AGX_MIN_EV) / (AGX_MAX_EV - AGX_MIN_EV)
        np.testing.assert_allclose(x, 10.0 / 16.5, atol=1e-6)
        expected = self._sigmoid(10.0 / 16.5) ** 2.2
        np.testing.assert_allclose(tonemap_agx([0.18] * 3), [expected] * 3, rtol=1e-3)

    def test_range_ends(self):
        # Below -12.47 EV the sigmoid gives -0.00232, clamped to black; above
        # +4.03 EV it gives 0.99838, i.e. 0.99838**2.2 after linearising.
        np.testing.assert_array_equal(tonemap_agx([1e-6] * 3), 0.0)
        np.testing.assert_allclose(tonemap_agx([1e6] * 3), [self._sigmoid(1.0) ** 2.2] * 3, rtol=1e-3)

    def test_other_colourspace_round_trips_grey(self):
        # AgX's own output for a grey is not exactly neutral, so the conversion back to P3 moves it slightly.
        p3 = tonemap_agx([0.18] * 3, colourspace="P3-D65")
        np.testing.assert_allclose(p3, tonemap_agx([0.18] * 3), atol=1e-4)
        np.testing.assert_array_equal(tonemap_agx([0.18] * 3, colourspace="lin_p3d65_scene"), p3)


def test_unknown_operator_lists_choices():
    with pytest.raises(InputError, match="unknown tone curve.*'agx'") as info:
        tonemap(np.zeros(3), "nope")
    assert (info.value.key, info.value.value) == ("method", "nope")

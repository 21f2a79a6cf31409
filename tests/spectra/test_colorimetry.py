"""Tests for phonglab.spectra.colorimetry and phonglab.spectra.upsampling: the scene white, spectra to
working-space RGB, and RGB upsampling (Jakob 2019, Mallett 2019) of reflectances and lights."""

import numpy as np
import pytest

from phonglab._colour import colour_science
from phonglab.errors import InputError
from phonglab.spectra import Colorimetry, SpectralGrid, illuminant

colour = colour_science()  # imported with its optional-dependency warnings silenced, as phonglab does
GRID = SpectralGrid()


def xy(XYZ):
    XYZ = np.asarray(XYZ)
    return XYZ[..., :2] / XYZ.sum(axis=-1, keepdims=True)


SPACES = ["sRGB", "ACEScg", "Rec.2020", "Display P3"]
REFLECTANCES = [(0.8, 0.3, 0.05), (0.05, 0.2, 0.6), (0.3, 0.7, 0.2), (0.95, 0.9, 0.85), (0.02, 0.03, 0.01)]


class TestColorimetry:
    @pytest.mark.parametrize("space", SPACES)
    def test_white_is_unit_rgb(self, space):
        colorimetry = Colorimetry(space=space)
        assert GRID.luminance(colorimetry.white.values) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(colorimetry.RGB(colorimetry.white.values), [1, 1, 1], atol=1e-12)

    def test_acescg_white_is_near_d60(self):
        white = Colorimetry(space="ACEScg").white
        np.testing.assert_allclose(xy(GRID.XYZ(white.values)), [0.32168, 0.33767], atol=2e-4)

    def test_other_white_adapts(self):
        colorimetry = Colorimetry(white=illuminant("A"), adaptation="CAT02")
        np.testing.assert_allclose(colorimetry.RGB(illuminant("A").values), [1, 1, 1], atol=1e-12)

    @pytest.mark.parametrize("space", SPACES)
    @pytest.mark.parametrize("rgb", REFLECTANCES)
    def test_jakob_round_trip(self, space, rgb):
        colorimetry = Colorimetry(space=space)
        spectrum = colorimetry.reflectance_from_RGB(rgb)
        assert 0 < spectrum.values.min() and spectrum.values.max() < 1
        back = colorimetry.RGB(spectrum.values * colorimetry.white.values)
        np.testing.assert_allclose(back, rgb, atol=1e-4)
        np.testing.assert_allclose(back, rgb, atol=1e-9)  # the polish makes it exact, not just within 1e-4

    def test_jakob_10_degree_observer(self):
        colorimetry = Colorimetry(SpectralGrid(observer="CIE 1964 10 Degree Standard Observer"))
        rgb = (0.7, 0.4, 0.2)
        back = colorimetry.RGB(colorimetry.reflectance_from_RGB(rgb).values * colorimetry.white.values)
        np.testing.assert_allclose(back, rgb, atol=1e-9)

    def test_jakob_is_solved_once_per_colour(self, monkeypatch):
        calls = []
        solver = colour.recovery.find_coefficients_Jakob2019
        monkeypatch.setattr(colour.recovery, "find_coefficients_Jakob2019",
                            lambda *a, **k: calls.append(a) or solver(*a, **k))
        first = Colorimetry().reflectance_from_RGB((0.6, 0.2, 0.4))
        second = Colorimetry().reflectance_from_RGB((0.6, 0.2, 0.4))
        Colorimetry().reflectance_from_RGB((0.6, 0.2, 0.41))
        assert len(calls) == 2
        np.testing.assert_array_equal(first.values, second.values)

    def test_grey_is_constant(self):
        np.testing.assert_array_equal(Colorimetry().reflectance_from_RGB((0.4, 0.4, 0.4)).values, np.full(85, 0.4))

    @pytest.mark.parametrize("rgb", [(1.2, 0.5, 0.5), (0.5, -0.1, 0.5)])
    def test_jakob_range(self, rgb):
        with pytest.raises(ValueError, match=r"RGB \(.*\): Jakob 2019 needs reflectances in \[0, 1\]"):
            Colorimetry().reflectance_from_RGB(rgb)

    @pytest.mark.parametrize("rgb", [(0.5, 0.0, 0.0), (0.0, 0.50980392, 0.50980392), (0.5, 0.5, 0.0)])
    def test_jakob_zero_channels_within_1e4(self, rgb):
        colorimetry = Colorimetry()
        spectrum = colorimetry.reflectance_from_RGB(rgb)
        np.testing.assert_allclose(colorimetry.RGB(spectrum.values * colorimetry.white.values), rgb, atol=1.0001e-4)

    def test_jakob_unreachable_colour(self):
        with pytest.raises(ValueError, match=r"RGB \(1.0, 0.01, 0.01\): no Jakob 2019 reflectance .* Rec.2020"):
            Colorimetry(space="Rec.2020").reflectance_from_RGB((1.0, 0.01, 0.01))

    def test_mallett_round_trip_in_srgb(self):
        colorimetry = Colorimetry(upsampling="Mallett 2019")
        rgb = np.array([0.8, 0.3, 0.05])
        spectrum = colorimetry.reflectance_from_RGB(rgb)
        np.testing.assert_allclose(spectrum.values, rgb @ np.array(
            colour.recovery.MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019.copy().align(GRID.shape).values).T)
        np.testing.assert_allclose(colorimetry.RGB(spectrum.values * colorimetry.white.values), rgb, atol=2e-3)

    def test_mallett_is_srgb_only(self):
        with pytest.raises(ValueError, match="'Mallett 2019' works in sRGB only, not in 'ACEScg'"):
            Colorimetry(space="ACEScg", upsampling="Mallett 2019")

    def test_mallett_range(self):
        with pytest.raises(ValueError, match=r"RGB \(1.5, 0.5, 0.5\): Mallett 2019"):
            Colorimetry(upsampling="Mallett 2019").reflectance_from_RGB((1.5, 0.5, 0.5))

    def test_unknown_method(self):
        expected = r"^upsampling: unknown upsampling method \(did you mean 'Jakob 2019'\?\)"
        with pytest.raises(InputError, match=expected) as info:
            Colorimetry(upsampling="Jakob 2020")
        assert (info.value.key, info.value.value) == ("upsampling", "Jakob 2020")

    def test_method_names_are_case_insensitive(self):
        assert Colorimetry(upsampling="jakob 2019").upsampling == "Jakob 2019"

    def test_unknown_space(self):
        with pytest.raises(InputError, match="unknown working space") as info:
            Colorimetry(space="Adobe RGB")
        assert info.value.value == "Adobe RGB"

    def test_white_light_is_the_white(self):
        colorimetry = Colorimetry()
        np.testing.assert_array_equal(colorimetry.light_from_RGB((1, 1, 1)).values, colorimetry.white.values)
        np.testing.assert_allclose(colorimetry.light_from_RGB((3, 3, 3)).values, 3 * colorimetry.white.values)

    @pytest.mark.parametrize("space", SPACES)
    def test_coloured_light_round_trip(self, space):
        colorimetry = Colorimetry(space=space)
        light = colorimetry.light_from_RGB((2.0, 1.0, 0.5))
        np.testing.assert_allclose(colorimetry.RGB(light.values), [2.0, 1.0, 0.5], atol=1e-9)

    def test_negative_light(self):
        with pytest.raises(ValueError, match=r"lamp: RGB \(1.0, -0.5, 1.0\) has a negative component"):
            Colorimetry().light_from_RGB((1, -0.5, 1), name="lamp")

"""Tests for phonglab.spectra.colorimetry: grid, spectrum sources, normalisation, RGB upsampling, bad input."""

import numpy as np
import pytest

from phonglab.spectra.colorimetry import (
    Colorimetry,
    SpectralGrid,
    Spectrum,
    blackbody,
    constant,
    from_samples,
    illuminant,
    read_csv,
    reflectance,
)

import colour  # noqa: E402  (after phonglab.spectra.colorimetry, which imports colour with its matplotlib warning silenced)

GRID = SpectralGrid()


def xy(XYZ):
    XYZ = np.asarray(XYZ)
    return XYZ[..., :2] / XYZ.sum(axis=-1, keepdims=True)


class TestSpectralGrid:
    def test_default(self):
        assert len(GRID) == 85
        assert GRID.wavelengths[0] == 360 and GRID.wavelengths[-1] == 780
        assert GRID.cmfs.shape == (85, 3)
        assert GRID.observer == "CIE 1931 2 Degree Standard Observer"

    def test_configurable(self):
        grid = SpectralGrid(400, 700, 10, "10°")
        np.testing.assert_array_equal(grid.wavelengths, np.arange(400, 701, 10))
        assert grid.observer == "CIE 1964 10 Degree Standard Observer"
        expected = colour.MSDS_CMFS["CIE 1964 10 Degree Standard Observer"][550]
        np.testing.assert_allclose(grid.cmfs[15], expected)

    def test_equal_energy_has_unit_luminance_and_white_chromaticity(self):
        XYZ = GRID.XYZ(np.ones(85))
        assert XYZ[1] == pytest.approx(1.0, abs=1e-15)
        np.testing.assert_allclose(xy(XYZ), [1 / 3, 1 / 3], atol=2e-4)

    def test_n_dimensional(self):
        values = np.random.default_rng(0).uniform(size=(2, 3, 85))
        XYZ = GRID.XYZ(values)
        assert XYZ.shape == (2, 3, 3)
        np.testing.assert_allclose(XYZ[1, 2], GRID.XYZ(values[1, 2]))

    @pytest.mark.parametrize(
        ("kwargs", "message"),
        [({"step": 0}, "step"), ({"start": 300}, "360 <= start"), ({"end": 900}, "830"),
         ({"step": 8}, "whole"), ({"observer": "CIE 1931 3°"}, "CIE 1931 2°")],
    )
    def test_bad_grid(self, kwargs, message):
        with pytest.raises(ValueError, match=message):
            SpectralGrid(**kwargs)


class TestSources:
    def test_d65_unit_luminance_at_its_whitepoint(self):
        d65 = illuminant("D65")
        assert GRID.luminance(d65.values) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(xy(GRID.XYZ(d65.values)), [0.3127, 0.3290], atol=1e-4)

    def test_intensity_scales_luminance(self):
        assert GRID.luminance(illuminant("FL2", intensity=3.5).values) == pytest.approx(3.5, rel=1e-14)

    def test_unnormalised_illuminant_keeps_colour_data(self):
        a = illuminant("A", normalise=False)
        assert a.values[np.searchsorted(GRID.wavelengths, 560)] == pytest.approx(100.0, abs=1e-6)

    def test_blackbody_2856_is_illuminant_a(self):
        body = blackbody(2856)
        assert GRID.luminance(body.values) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(xy(GRID.XYZ(body.values)), xy(GRID.XYZ(illuminant("A").values)), atol=2e-4)
        np.testing.assert_allclose(xy(GRID.XYZ(body.values)), [0.44757, 0.40745], atol=5e-4)

    def test_led_illuminant(self):
        led = illuminant("LED-B1")
        assert GRID.luminance(led.values) == pytest.approx(1.0)

    def test_reflectance(self):
        dark_skin = reflectance("BabelColor Average/dark skin")
        sd = colour.SDS_COLOURCHECKERS["BabelColor Average"]["dark skin"]
        np.testing.assert_allclose(dark_skin.values[np.searchsorted(GRID.wavelengths, 500)], sd[500])
        assert dark_skin.values[0] == pytest.approx(sd[380])  # constant extrapolation below 380 nm
        assert reflectance("BabelColor Average/dark skin", intensity=0.5).values[20] == pytest.approx(0.5 * dark_skin.values[20])

    @pytest.mark.parametrize(
        ("function", "name", "close"),
        [(illuminant, "D66", "'D65'"), (illuminant, "FL 2", "'FL2'"),
         (reflectance, "BabelColor Average/dark skim", "'BabelColor Average/dark skin'"),
         (reflectance, "dark skin", "BabelColor Average/dark skin")],
    )
    def test_unknown_names_list_close_matches(self, function, name, close):
        with pytest.raises(ValueError, match="close matches") as info:
            function(name)
        assert repr(name) in str(info.value)
        assert close in str(info.value)

    def test_bad_blackbody(self):
        with pytest.raises(ValueError, match="temperature"):
            blackbody(-5)

    def test_negative_intensity(self):
        with pytest.raises(ValueError, match="'D65'.*intensity"):
            illuminant("D65", intensity=-1)

    def test_samples_list_and_dict(self):
        listed = from_samples([[300, 0.0], [830, 1.0]], name="ramp")
        expected = (GRID.wavelengths - 300) / 530
        np.testing.assert_allclose(listed.values, expected)
        as_dict = from_samples({300: 0.0, 830: 2.0}, intensity=0.5)
        np.testing.assert_allclose(as_dict.values, expected)

    def test_samples_normalised(self):
        assert GRID.luminance(from_samples([[360, 3.0], [780, 3.0]], normalise=True).values) == pytest.approx(1.0)

    @pytest.mark.parametrize(
        ("samples", "message"),
        [([[360, 1], [500, "x"], [780, 1]], r"flat\[1\]: value is not a number: 'x'"),
         ([[360, 1], [500, 1], [500, 2], [780, 1]], r"flat: wavelengths must increase, but sample 3"),
         ([[360, 1], [500, -0.1], [780, 1]], r"flat\[1\]: value must be >= 0"),
         ([[400, 1], [780, 1]], "flat: covers 400–780 nm, the grid needs 360–780 nm"),
         ([[360, 1, 2]], r"flat\[0\]: expected \[wavelength_nm, value\]"),
         ("360,1", "flat: expected")],
    )
    def test_bad_samples(self, samples, message):
        with pytest.raises(ValueError, match=message):
            from_samples(samples, name="flat")


class TestCSV:
    def write(self, tmp_path, text):
        path = tmp_path / "lamp.csv"
        path.write_text(text)
        return path

    def test_reads_with_header_and_comments(self, tmp_path):
        path = self.write(tmp_path, "wavelength,value\n# a lamp\n350, 0.5\n\n600,1.0\n800,2.0\n")
        spectrum = read_csv(path, intensity=2)
        assert spectrum.name == str(path)
        np.testing.assert_allclose(spectrum.values, 2 * np.interp(GRID.wavelengths, [350, 600, 800], [0.5, 1, 2]))

    def test_normalised(self, tmp_path):
        path = self.write(tmp_path, "350,0.5\n800,2.0\n")
        assert GRID.luminance(read_csv(path, normalise=True, intensity=4).values) == pytest.approx(4.0)

    @pytest.mark.parametrize(
        ("text", "message"),
        [("350,1\n500,abc\n800,1\n", r"lamp.csv, row 2: value is not a number: 'abc'"),
         ("350,1\nfive,1\n800,1\n", r"lamp.csv, row 2: wavelength is not a number: 'five'"),
         ("350,1\n600,1\n550,1\n800,1\n", r"lamp.csv, row 3: wavelengths must increase, got 550 nm after 600 nm"),
         ("350,1\n600,-2\n800,1\n", r"lamp.csv, row 2: value must be >= 0, got '-2'"),
         ("380,1\n800,1\n", r"lamp.csv: covers 380–800 nm, the grid needs 360–780 nm"),
         ("350,1,3\n800,1\n", r"lamp.csv, row 1: expected 'wavelength_nm, value'"),
         ("350,nan\n800,1\n", r"lamp.csv, row 1: value must be a finite number")],
    )
    def test_bad_files_name_file_and_row(self, tmp_path, text, message):
        with pytest.raises(ValueError, match=message):
            read_csv(self.write(tmp_path, text))

    def test_missing_file(self, tmp_path):
        with pytest.raises(ValueError, match="missing.csv: cannot read"):
            read_csv(tmp_path / "missing.csv")


class TestSpectrum:
    def test_read_only(self):
        spectrum = constant(0.5)
        with pytest.raises(ValueError):
            spectrum.values[0] = 1.0

    def test_off_grid_spectrum_is_named(self):
        other = illuminant("D65", SpectralGrid(380, 780, 10))
        with pytest.raises(ValueError, match="illuminant 'D65': sampled on 41 wavelengths 380–780 nm, not on the grid"):
            GRID.sample(other)

    def test_mismatched_lengths(self):
        with pytest.raises(ValueError, match="odd: 3 wavelengths but 2 values"):
            Spectrum([1, 2, 3], [1, 2], "odd")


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
        import phonglab.spectra.colorimetry as spectra

        calls = []
        solver = spectra.find_coefficients_Jakob2019
        monkeypatch.setattr(spectra, "find_coefficients_Jakob2019", lambda *a, **k: calls.append(a) or solver(*a, **k))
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
        with pytest.raises(ValueError, match="upsampling: unknown name 'Jakob 2020'.*'Jakob 2019'"):
            Colorimetry(upsampling="Jakob 2020")

    def test_unknown_space(self):
        with pytest.raises(ValueError, match="unknown working space 'Adobe RGB'"):
            Colorimetry(space="Adobe RGB")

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

"""Tests for phonglab.spectra.spectrum: the grid, spectrum sources, normalisation, CSV and samples, bad input."""

import numpy as np
import pytest

from phonglab._colour import colour_science
from phonglab.errors import InputError
from phonglab.spectra import (
    SpectralGrid,
    Spectrum,
    blackbody,
    constant,
    from_samples,
    illuminant,
    read_csv,
    reflectance,
)

colour = colour_science()  # imported with its optional-dependency warnings silenced, as phonglab does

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
         ({"step": 8}, "whole"), ({"observer": "CIE 1931 3°"}, "did you mean 'CIE 1931 2 Degree Standard Observer'")],
    )
    def test_bad_grid(self, kwargs, message):
        with pytest.raises(InputError, match=message) as info:
            SpectralGrid(**kwargs)
        key = next(iter(kwargs))
        assert info.value.key == ("step" if key == "step" else key) and info.value.value == kwargs[key]

    def test_observer_aliases(self):
        assert SpectralGrid(observer="10°").observer == "CIE 1964 10 Degree Standard Observer"
        assert SpectralGrid(observer="cie 1931 2°").observer == "CIE 1931 2 Degree Standard Observer"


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
        half = reflectance("BabelColor Average/dark skin", intensity=0.5)
        assert half.values[20] == pytest.approx(0.5 * dark_skin.values[20])

    @pytest.mark.parametrize(
        ("function", "name", "close"),
        [(illuminant, "D66", "'D65'"), (illuminant, "FL 2", "'FL2'"),
         (reflectance, "BabelColor Average/dark skim", "'BabelColor Average/dark skin'"),
         (reflectance, "dark skin", "'BabelColor Average/dark skin'")],
    )
    def test_unknown_names_suggest_close_matches(self, function, name, close):
        what = function.__name__
        with pytest.raises(InputError, match=rf"^{what}: unknown {what} \(did you mean ") as info:
            function(name)
        assert (info.value.key, info.value.value) == (function.__name__, name)
        assert close in info.value.reason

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
        with pytest.raises(ValueError, match="missing.csv: no such spectrum file"):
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

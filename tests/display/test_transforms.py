"""Tests for phonglab.display.transforms: the display registry, exposure, primaries, neutral greys and hue."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

from phonglab.display import (
    ACES_CONFIG,
    DISPLAY_DESCRIPTIONS,
    DISPLAYS,
    ENCODINGS,
    HUE_PRESERVING_DISPLAYS,
    TONEMAPS,
    decode,
    display_clip,
    display_linear,
    encode,
    exposure,
    get_encoding,
    list_displays,
    quantize,
    srgb_decode,
    srgb_encode,
    to_display,
)
from phonglab.errors import InputError
from phonglab.spaces import WORKING_SPACES, working_space

with warnings.catch_warnings():
    # colour-science warns at import time about optional plotting dependencies.
    warnings.simplefilter("ignore")
    import colour



class TestExposure:
    def test_scales_by_power_of_two(self):
        rgb = np.array([[0.1, 0.5, 2.0], [3.0, 0.0, 1.0]])
        np.testing.assert_array_equal(exposure(rgb, 1.0), rgb * 2.0)
        np.testing.assert_array_equal(exposure(rgb, -2.0), rgb * 0.25)
        np.testing.assert_allclose(exposure(rgb, 0.5), rgb * np.sqrt(2.0), rtol=1e-15)

    def test_keeps_float32(self):
        rgb = np.ones((2, 2, 3), dtype=np.float32)
        out = exposure(rgb, 3)
        assert out.dtype == np.float32
        np.testing.assert_array_equal(out, 8.0)

    def test_nan_raises_with_pixel_count(self):
        rgb = np.zeros((4, 4, 3))
        rgb[0, 0, 1] = np.nan
        rgb[2, 3, :] = np.inf
        with pytest.raises(ValueError, match="2 pixels"):
            exposure(rgb, 0.0)

    def test_non_finite_ev_raises(self):
        with pytest.raises(ValueError, match="ev"):
            exposure(np.ones(3), float("nan"))


class TestDisplayClip:
    def test_exposure_then_clamp_then_encode(self):
        rgb = np.array([[0.5, 0.25, 0.125], [2.0, 0.5, -1.0]])
        out = display_clip(rgb, ev=1.0)
        expected = colour.cctf_encoding(np.clip(rgb * 2.0, 0.0, 1.0), function="sRGB")
        np.testing.assert_allclose(out, expected, atol=1e-6)
        np.testing.assert_allclose(out[0, 0], 1.0)

    def test_clamping_shifts_hue(self):
        # An over-exposed orange loses its red/green ratio: red saturates first.
        out = display_clip(np.array([4.0, 2.0, 0.25]))
        np.testing.assert_allclose(out, srgb_encode([1.0, 1.0, 0.25]))

    def test_output_in_unit_interval(self):
        rgb = np.random.default_rng(2).normal(0.5, 3.0, (16, 16, 3))
        out = display_clip(rgb, ev=-0.5)
        assert out.min() >= 0.0 and out.max() <= 1.0

    def test_registry(self):
        assert DISPLAYS["clip"] is display_clip
        rgb = np.array([0.2, 0.4, 0.8])
        np.testing.assert_array_equal(to_display(rgb, "clip", ev=2.0), display_clip(rgb, 2.0))

    def test_unknown_method_lists_choices(self):
        with pytest.raises(InputError, match="unknown display.*'clip', 'reinhard'") as info:
            to_display(np.zeros(3), "nope")
        assert (info.value.key, info.value.value) == ("display", "nope")


#: Extra arguments a display needs to run at all.
_NEEDS = {"ocio": {"ocio_config": ACES_CONFIG}}
#: Grey luminance ramp, black to 2**20 (one image, for the image-global operators).
_GREY_RAMP = np.repeat(np.concatenate([[0.0], np.geomspace(1e-5, 2.0**20, 1200)])[:, None], 3, axis=1)
_ORANGE_RAMP = _GREY_RAMP * np.array([1.0, 0.5, 0.2])
_REC709_Y = np.array([0.2126, 0.7152, 0.0722])


@pytest.mark.parametrize("name", list(DISPLAYS))
class TestEveryDisplay:
    def test_black_stays_black(self, name):
        out = to_display(np.zeros((3, 4, 3)), name, **_NEEDS.get(name, {}))
        np.testing.assert_allclose(out, 0.0, atol=1e-6)

    @pytest.mark.parametrize("ramp", [_GREY_RAMP, _ORANGE_RAMP], ids=["grey", "orange"])
    def test_monotonic_on_luminance_ramp(self, name, ramp):
        out = to_display(ramp, name, **_NEEDS.get(name, {}))
        y = srgb_decode(out) @ _REC709_Y
        assert np.all(np.diff(y) >= -1e-6), np.diff(y).min()
        assert y[-1] > y[1]

    @pytest.mark.parametrize("encoding", list(ENCODINGS))
    def test_finite_in_unit_interval_on_huge_input(self, name, encoding):
        rgb = np.array([[1e30, 1e30, 1e30], [1e30, 0.0, 0.0], [0.0, 1e30, 0.0], [0.3, 0.2, 0.1]])
        out = to_display(rgb, name, encoding=encoding, **_NEEDS.get(name, {}))
        assert np.all(np.isfinite(out))
        assert out.min() >= 0.0 and out.max() <= 1.0

    def test_any_leading_shape_and_float32(self, name):
        rgb = np.random.default_rng(4).lognormal(-1.0, 1.0, (2, 3, 4, 3)).astype(np.float32)
        out = to_display(rgb, name, ev=0.5, working_space="acescg", **_NEEDS.get(name, {}))
        assert out.shape == rgb.shape
        assert out.dtype == np.float32

    def test_nan_raises_with_count(self, name):
        rgb = np.ones((2, 2, 3))
        rgb[1, 1, 2] = np.nan
        with pytest.raises(ValueError, match="1 pixel with NaN"):
            to_display(rgb, name, **_NEEDS.get(name, {}))

    def test_has_description(self, name):
        assert DISPLAY_DESCRIPTIONS[name]
        assert "\n" not in DISPLAY_DESCRIPTIONS[name]


class TestRegistry:
    def test_expected_names(self):
        for name in ("clip", "reinhard", "pbr-neutral", "agx", "aces", "ocio",
                     "reinhard2004", "filmic", "schlick1994", "tumblin1999"):
            assert name in DISPLAYS
        assert list(list_displays()) == list(DISPLAYS)

    def test_hue_preserving_flag_follows_the_tone_curves(self):
        assert HUE_PRESERVING_DISPLAYS == {name for name, curve in TONEMAPS.items() if curve.hue_preserving}
        assert "reinhard" in HUE_PRESERVING_DISPLAYS
        assert "clip" not in HUE_PRESERVING_DISPLAYS

    def test_clip_stays_default(self):
        rgb = np.array([0.2, 0.4, 3.0])
        np.testing.assert_array_equal(to_display(rgb), display_clip(rgb))


class TestToneMappedDisplays:
    def test_reinhard_is_tone_curve_then_encode(self):
        rgb = np.array([[0.5, 0.25, 0.125], [4.0, 2.0, 1.0]])
        lum = (rgb * 2.0) @ _REC709_Y
        white = 3.0
        expected = (rgb * 2.0) * ((1 + lum / white**2) / (1 + lum))[:, None]
        # The second pixel's red would exceed 1: the triple is divided by its peak.
        assert expected[1, 0] > 1.0
        expected[1] /= expected[1, 0]
        np.testing.assert_allclose(
            to_display(rgb, "reinhard", ev=1.0, white=white), srgb_encode(expected), atol=1e-4
        )

    def test_negative_light_is_black(self):
        np.testing.assert_allclose(to_display(np.array([-1.0, -1.0, -1.0]), "pbr-neutral"), 0.0)

    def test_colour_hdri_parameters_pass_through(self):
        rgb = np.random.default_rng(8).lognormal(0.0, 1.0, (4, 4, 3))
        a = to_display(rgb, "schlick1994", p=1.0)
        b = to_display(rgb, "schlick1994", p=50.0)
        assert not np.allclose(a, b)


def _derived(key):
    """colour-science's space ``key`` with matrices derived from its primaries (not a standard's rounded ones)."""
    space = colour.RGB_COLOURSPACES[key].copy()
    space.use_derived_transformation_matrices(True)
    return space


class TestDisplayLinear:
    def test_default_is_identity_on_primaries(self):
        rgb = np.array([0.25, 2.0, -0.5])
        np.testing.assert_array_equal(display_linear(rgb, 1.0), rgb * 2.0)

    @pytest.mark.parametrize("source", list(WORKING_SPACES))
    @pytest.mark.parametrize("encoding", list(ENCODINGS))
    def test_matches_colour_science(self, source, encoding):
        rgb = np.array([[0.18, 0.18, 0.18], [0.5, 0.1, 0.05], [0.0, 2.0, 0.3]])
        target = get_encoding(encoding).space
        expected = colour.RGB_to_RGB(rgb, _derived(WORKING_SPACES[source].colour_key), _derived(target.colour_key),
                                     chromatic_adaptation_transform="Bradford")
        np.testing.assert_allclose(display_linear(rgb, working_space=source, encoding=encoding), expected,
                                   atol=1e-12)

    def test_display_p3_encoding_matches_colour_science(self):
        rgb = np.array([[1.0, 0.0, 0.0], [0.2, 0.5, 0.1], [1.0, 1.0, 1.0]])
        expected = colour.RGB_to_RGB(rgb, _derived("sRGB"), _derived("Display P3"), apply_cctf_encoding=True,
                                     chromatic_adaptation_transform=None)
        np.testing.assert_allclose(display_clip(rgb, encoding="display-p3"), np.clip(expected, 0.0, 1.0),
                                   atol=1e-6)

    def test_interop_ids_and_entries_are_accepted(self):
        rgb = np.array([0.5, 0.1, 0.05])
        by_name = display_linear(rgb, working_space="ACEScg")
        np.testing.assert_array_equal(display_linear(rgb, working_space="lin_ap1_scene"), by_name)
        np.testing.assert_array_equal(display_linear(rgb, working_space=working_space("ACEScg")), by_name)

    def test_issue_reproducer_white_stays_white(self):
        # phonglab issue 10: this printed [0.99984328 1.00009915 1.00007444].
        np.testing.assert_array_equal(display_linear(np.ones(3), working_space="acescg", encoding="srgb"),
                                      [1.0, 1.0, 1.0])

    def test_unknown_working_space(self):
        with pytest.raises(InputError, match="unknown working space.*'sRGB', 'ACEScg'") as info:
            display_clip(np.zeros(3), working_space="adobe")
        assert (info.value.key, info.value.value) == ("working_space", "adobe")


#: The greys of phonglab issue 10, and the working spaces by the names users give them ("lin_rec709" is
#: Rec. 709 linear, the same table entry as sRGB).
_GREYS = np.array([0.001, 0.18, 0.5, 1.0, 4.0])
_GREY_SPACES = ["sRGB", "lin_rec709", "ACEScg", "Rec.2020", "Display P3"]
#: Displays that do not keep a grey exactly neutral, and why: AgX uses three.js's rounded 4-decimal
#: Rec.709↔Rec.2020 matrices (a row sums to 0.9999), ACES 2.0 is computed by OpenColorIO in float32 with
#: its own matrices; ocio is whatever a user's config does.
_NOT_NEUTRAL = {"agx", "aces", "ocio"}
_NEUTRAL_DISPLAYS = [name for name in DISPLAYS if name not in _NOT_NEUTRAL]


class TestNeutralGreys:
    """A grey gives exactly equal code values on all three channels, whatever the space and encoding."""

    @pytest.mark.parametrize("display", _NEUTRAL_DISPLAYS)
    @pytest.mark.parametrize("encoding", list(ENCODINGS))
    @pytest.mark.parametrize("space", _GREY_SPACES)
    @pytest.mark.parametrize("dtype", [np.float64, np.float32])
    def test_equal_codes_at_8_and_16_bits(self, display, encoding, space, dtype):
        rgb = np.repeat(_GREYS[:, None], 3, axis=1).astype(dtype)
        encoded = to_display(rgb, display, working_space=space, encoding=encoding)
        for bits in (8, 16):
            codes = quantize(encoded, bits)
            np.testing.assert_array_equal(codes, np.repeat(codes[:, :1], 3, axis=1))
        if display == "clip":  # and the codes are the encoded greys themselves, 4 clamped to white
            expected = encode(np.minimum(_GREYS, 1.0), encoding)
            np.testing.assert_array_equal(quantize(encoded, 16)[:, 0], quantize(expected, 16))

    @pytest.mark.parametrize("display", sorted(_NOT_NEUTRAL - {"ocio"}))
    def test_the_exceptions_are_real(self, display):
        rgb = np.repeat(_GREYS[:, None], 3, axis=1)
        codes = [quantize(to_display(rgb, display, working_space=space, encoding=encoding), 16)
                 for space in _GREY_SPACES for encoding in ENCODINGS]
        assert any((c != c[:, :1]).any() for c in codes)


#: Saturated HDR colours, in gamut for every encoding's primaries (the display works on the non-negative part).
_SATURATED = np.array([[8.0, 0.5, 0.1], [0.2, 6.0, 1.0], [0.3, 0.6, 12.0], [3.0, 2.0, 0.05], [0.9, 0.1, 0.4],
                       [40.0, 20.0, 1.0], [0.05, 0.02, 0.01]])


def _chromaticity(encoded, encoding):
    linear = decode(encoded, encoding)
    return linear[..., :2] / linear.sum(axis=-1, keepdims=True)


class TestHuePreserving:
    """The flag is set exactly where a display keeps r/(r+g+b) and g/(r+g+b) to 1e-6."""

    @pytest.mark.parametrize("display", sorted(HUE_PRESERVING_DISPLAYS))
    @pytest.mark.parametrize("encoding", list(ENCODINGS))
    @pytest.mark.parametrize("ev", [0.0, 3.0])
    def test_flagged_displays_keep_rgb_ratios(self, display, encoding, ev):
        linear = display_linear(_SATURATED, ev, encoding=encoding)
        assert linear.min() > 0.0
        out = to_display(_SATURATED, display, ev=ev, encoding=encoding)
        assert out.max() <= 1.0
        np.testing.assert_allclose(_chromaticity(out, encoding), linear[:, :2] / linear.sum(axis=1, keepdims=True),
                                   rtol=0, atol=1e-6)

    @pytest.mark.parametrize("display", sorted(set(DISPLAYS) - HUE_PRESERVING_DISPLAYS))
    def test_other_displays_shift_hue(self, display):
        out = to_display(_SATURATED, display, ev=3.0, **_NEEDS.get(display, {}))
        shift = np.abs(_chromaticity(out, "srgb") - _SATURATED[:, :2] / _SATURATED.sum(axis=1, keepdims=True))
        assert shift.max() > 1e-3


def _heavy_modules_after(code):
    """Which of colour-science, colour-hdri and OpenColorIO ``code`` leaves imported in a fresh interpreter."""
    report = "import json, sys; print(json.dumps([m for m in ('colour', 'colour_hdri', 'PyOpenColorIO') " \
             "if m in sys.modules]))"
    result = subprocess.run([sys.executable, "-c", f"{code}\n{report}"], capture_output=True, text=True, check=True,
                            timeout=300)
    return set(json.loads(result.stdout.splitlines()[-1]))


@pytest.mark.parametrize(("code", "loaded"), [
    ("import phonglab.display, phonglab.spaces, phonglab.reports.clamp", set()),
    ("import numpy as np, phonglab.display as D\n"
     "D.to_display(np.ones(3), 'reinhard', working_space='ACEScg', encoding='display-p3')", set()),
    ("import numpy as np, phonglab.display as D\nD.to_display(np.ones(3), 'schlick1994')",
     {"colour", "colour_hdri"}),
    ("import numpy as np, phonglab.display as D\nD.to_display(np.ones(3), 'aces')", {"PyOpenColorIO"}),
])
def test_heavy_modules_load_only_where_used(code, loaded):
    assert _heavy_modules_after(code) == loaded

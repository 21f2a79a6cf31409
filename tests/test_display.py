"""Tests for phonglab.display.transforms, with colour-science as the independent sRGB reference."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from phonglab.display.transforms import (
    ACES_CONFIG,
    DISPLAY_DESCRIPTIONS,
    DISPLAYS,
    ENCODINGS,
    HUE_PRESERVING_DISPLAYS,
    clip,
    decode,
    display_aces,
    display_clip,
    display_linear,
    display_ocio,
    dither,
    encode,
    exposure,
    gamma22_decode,
    gamma22_encode,
    get_working_space,
    list_displays,
    quantize,
    srgb_decode,
    srgb_encode,
    to_display,
)

with warnings.catch_warnings():
    # colour-science warns at import time about optional plotting dependencies.
    warnings.simplefilter("ignore")
    import colour

import PyOpenColorIO as ocio

RAMP = np.concatenate(
    [np.linspace(0.0, 1.0, 10001), np.linspace(0.0030, 0.0032, 201), [0.0031308]]
)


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


class TestSrgbEncode:
    def test_matches_colour_science(self):
        expected = colour.cctf_encoding(RAMP, function="sRGB")
        np.testing.assert_allclose(srgb_encode(RAMP), expected, rtol=0, atol=1e-6)

    def test_known_values(self):
        # 18 % grey encodes to 0.4613561..., 1.0 to full white, 0 to 0.
        np.testing.assert_allclose(
            srgb_encode([0.0, 0.0031308, 0.18, 1.0]),
            [0.0, 0.0031308 * 12.92, 0.46135612950044164, 1.0],
            atol=1e-12,
        )

    def test_linear_segment_below_threshold(self):
        x = np.array([1e-5, 1e-3, 0.003])
        np.testing.assert_array_equal(srgb_encode(x), 12.92 * x)

    def test_input_is_clipped(self):
        np.testing.assert_allclose(srgb_encode([-1.0, 2.0, 1e9]), [0.0, 1.0, 1.0], atol=1e-15)

    def test_any_leading_shape(self):
        rgb = np.random.default_rng(1).random((2, 5, 7, 3))
        out = srgb_encode(rgb)
        assert out.shape == rgb.shape
        np.testing.assert_allclose(out[1, 2, 3], srgb_encode(rgb[1, 2, 3]))

    def test_float32_stays_float32(self):
        assert srgb_encode(np.full(3, 0.5, dtype=np.float32)).dtype == np.float32

    def test_nan_raises(self):
        with pytest.raises(ValueError, match="1 pixel with NaN"):
            srgb_encode(np.array([[0.1, np.nan, 0.2], [0.1, 0.2, 0.3]]))


class TestSrgbDecode:
    def test_matches_colour_science(self):
        expected = colour.cctf_decoding(RAMP, function="sRGB")
        np.testing.assert_allclose(srgb_decode(RAMP), expected, rtol=0, atol=1e-6)

    def test_inverts_encode(self):
        np.testing.assert_allclose(srgb_decode(srgb_encode(RAMP)), RAMP, atol=1e-12)

    def test_inf_raises(self):
        with pytest.raises(ValueError, match="infinite"):
            srgb_decode(np.array([np.inf, 0.0, 0.0]))


class TestClip:
    def test_clamps_each_channel(self):
        np.testing.assert_array_equal(
            clip([[-0.5, 0.5, 1.5], [2.0, 1.0, 0.0]]), [[0.0, 0.5, 1.0], [1.0, 1.0, 0.0]]
        )

    def test_nan_raises(self):
        with pytest.raises(ValueError):
            clip([np.nan, 0.0, 0.0])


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
        with pytest.raises(ValueError, match="unknown display method 'nope'.*clip.*reinhard"):
            to_display(np.zeros(3), "nope")


class TestQuantize:
    def test_round_half_up_8_bit(self):
        codes = quantize(np.array([0.0, 0.5 / 255, 2.5 / 255, 254.5 / 255, 1.0]), 8)
        assert codes.dtype == np.uint8
        np.testing.assert_array_equal(codes, [0, 1, 3, 255, 255])

    def test_round_half_up_16_bit(self):
        codes = quantize(np.array([0.0, 0.5 / 65535, 2.5 / 65535, 0.5, 1.0]), 16)
        assert codes.dtype == np.uint16
        np.testing.assert_array_equal(codes, [0, 1, 3, 32768, 65535])

    def test_just_below_half_rounds_down(self):
        assert quantize(np.array([np.nextafter(0.5 / 255, 0.0)]), 8)[0] == 0

    def test_every_8_bit_code_round_trips(self):
        codes = np.arange(256)
        np.testing.assert_array_equal(quantize(codes / 255.0, 8), codes)

    def test_bad_bits(self):
        with pytest.raises(ValueError, match="8 or 16"):
            quantize(np.zeros(3), 12)

    def test_out_of_range_raises(self):
        with pytest.raises(ValueError, match="1 pixel outside"):
            quantize(np.array([[0.0, 1.5, 0.0], [0.0, 0.0, 0.0]]), 8)

    def test_nan_raises(self):
        with pytest.raises(ValueError, match="NaN"):
            quantize(np.array([np.nan, 0.0, 0.0]), 8)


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

    def test_hue_preserving(self):
        assert "reinhard" in HUE_PRESERVING_DISPLAYS
        assert "clip" not in HUE_PRESERVING_DISPLAYS

    def test_clip_stays_default(self):
        rgb = np.array([0.2, 0.4, 3.0])
        np.testing.assert_array_equal(to_display(rgb), display_clip(rgb))


class TestEncodings:
    def test_gamma_22(self):
        x = np.linspace(0.0, 1.0, 11)
        np.testing.assert_allclose(gamma22_encode(x), x ** (1 / 2.2))
        np.testing.assert_allclose(gamma22_decode(gamma22_encode(x)), x, atol=1e-12)
        np.testing.assert_allclose(
            display_clip(np.array([0.5, 2.0, 0.25]), encoding="gamma2.2"),
            [0.5 ** (1 / 2.2), 1.0, 0.25 ** (1 / 2.2)],
        )

    def test_display_p3_matches_colour_science(self):
        rgb = np.array([[1.0, 0.0, 0.0], [0.2, 0.5, 0.1], [1.0, 1.0, 1.0]])
        expected = colour.RGB_to_RGB(
            rgb, "sRGB", "Display P3", apply_cctf_encoding=True, chromatic_adaptation_transform=None
        )
        np.testing.assert_allclose(
            display_clip(rgb, encoding="display-p3"), np.clip(expected, 0.0, 1.0), atol=1e-6
        )

    def test_acescg_to_rec709_matches_colour_science(self):
        rgb = np.array([[0.18, 0.18, 0.18], [0.5, 0.1, 0.05]])
        expected = colour.RGB_to_RGB(
            rgb, "ACEScg", "sRGB", chromatic_adaptation_transform="Bradford"
        )
        np.testing.assert_allclose(display_linear(rgb, working_space="acescg"), expected, atol=1e-12)

    def test_default_is_identity_on_primaries(self):
        rgb = np.array([0.25, 2.0, -0.5])
        np.testing.assert_array_equal(display_linear(rgb, 1.0), rgb * 2.0)

    def test_decode_inverts_encode(self):
        x = np.random.default_rng(6).random((5, 3))
        for name in ENCODINGS:
            np.testing.assert_allclose(decode(encode(x, name), name), x, atol=1e-12)

    def test_unknown_names_list_choices(self):
        with pytest.raises(ValueError, match="srgb, gamma2.2, display-p3"):
            display_clip(np.zeros(3), encoding="rec2100")
        with pytest.raises(ValueError, match="lin_rec709, acescg"):
            display_clip(np.zeros(3), working_space="adobe")

    def test_working_space_aliases(self):
        assert get_working_space("sRGB").name == "lin_rec709"
        assert get_working_space("ACEScg").name == "acescg"
        assert get_working_space("Linear Rec.709 (sRGB)").name == "lin_rec709"
        # The canonical names of phonglab.spaces resolve too.
        assert get_working_space("Rec.2020").name == "lin_rec2020"
        assert get_working_space("Display P3").name == "lin_p3d65"


class TestToneMappedDisplays:
    def test_reinhard_is_tone_curve_then_encode(self):
        rgb = np.array([[0.5, 0.25, 0.125], [4.0, 2.0, 1.0]])
        lum = (rgb * 2.0) @ _REC709_Y
        white = 3.0
        expected = (rgb * 2.0) * (((1 + lum / white**2) / (1 + lum)))[:, None]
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


def _ocio_direct(rgb, source, display, view, config=ACES_CONFIG):
    cfg = ocio.Config.CreateFromFile(config)
    cpu = cfg.getProcessor(source, display, view, ocio.TRANSFORM_DIR_FORWARD).getDefaultCPUProcessor()
    pixels = np.ascontiguousarray(rgb, dtype=np.float32).reshape(-1, 3).copy()
    cpu.applyRGB(pixels)
    return pixels.reshape(rgb.shape)


class TestAces:
    RGB = np.array(
        [[0.0, 0.0, 0.0], [0.18, 0.18, 0.18], [1.0, 1.0, 1.0], [4.0, 1.0, 0.25],
         [0.02, 0.3, 0.05], [16.0, 16.0, 16.0]]
    )

    def test_rec709_sdr_view_matches_pyopencolorio(self):
        expected = _ocio_direct(
            self.RGB * 2.0, "Linear Rec.709 (sRGB)", "sRGB - Display",
            "ACES 2.0 - SDR 100 nits (Rec.709)",
        )
        out = display_aces(self.RGB, ev=1.0)
        np.testing.assert_allclose(out, np.clip(expected, 0.0, 1.0), atol=1e-4)

    def test_acescg_source_and_p3_display(self):
        expected = _ocio_direct(
            self.RGB, "ACEScg", "Display P3 - Display", "ACES 2.0 - SDR 100 nits (P3 D65)"
        )
        out = display_aces(self.RGB, working_space="acescg", encoding="display-p3")
        np.testing.assert_allclose(out, np.clip(expected, 0.0, 1.0), atol=1e-4)

    def test_is_a_tone_map(self):
        out = display_aces(self.RGB)
        # Middle grey lands well inside the range and 16x grey below white.
        assert 0.2 < out[1, 0] < 0.6
        assert out[5, 0] < 1.0

    def test_unknown_view_lists_valid_ones(self):
        with pytest.raises(ValueError, match="no view 'HDR'.*ACES 2.0 - SDR 100 nits \\(Rec.709\\)"):
            display_aces(self.RGB, ocio_view="HDR")

    def test_unknown_display_lists_valid_ones(self):
        with pytest.raises(ValueError, match="no display 'TV'.*sRGB - Display"):
            to_display(self.RGB, "aces", ocio_display="TV")


_TINY_CONFIG = """ocio_profile_version: 2
roles:
  default: lin
  scene_linear: lin
file_rules:
  - !<Rule> {name: Default, colorspace: default}
displays:
  screen:
    - !<View> {name: power, colorspace: g22}
    - !<View> {name: raw, colorspace: lin}
active_displays: []
active_views: []
colorspaces:
  - !<ColorSpace>
    name: lin
  - !<ColorSpace>
    name: g22
    from_scene_reference: !<ExponentTransform> {value: 2.2, direction: inverse}
"""


class TestUserOcioConfig:
    @pytest.fixture
    def config(self, tmp_path):
        path = tmp_path / "config.ocio"
        path.write_text(_TINY_CONFIG)
        return path

    def test_view_of_a_user_config(self, config):
        rgb = np.array([[0.25, 0.5, 2.0]])
        out = display_ocio(rgb, ocio_config=config, ocio_source="lin")
        np.testing.assert_allclose(out, [[0.25 ** (1 / 2.2), 0.5 ** (1 / 2.2), 1.0]], atol=1e-5)
        raw = to_display(rgb, "ocio", ocio_config=config, ocio_source="lin", ocio_view="raw", ev=-1)
        np.testing.assert_allclose(raw, [[0.125, 0.25, 1.0]], atol=1e-6)

    def test_unknown_view(self, config):
        with pytest.raises(ValueError, match="no view 'film'; choose one of: power, raw"):
            display_ocio(np.zeros(3), ocio_config=config, ocio_source="lin", ocio_view="film")

    def test_missing_source_lists_colour_spaces(self, config):
        with pytest.raises(ValueError, match="no colour space 'Linear Rec.709 \\(sRGB\\)'.*lin, g22"):
            display_ocio(np.zeros(3), ocio_config=config)

    def test_config_required(self):
        with pytest.raises(ValueError, match="needs ocio_config"):
            to_display(np.zeros(3), "ocio")

    def test_unreadable_config(self, tmp_path):
        with pytest.raises(ValueError, match="cannot load OCIO config"):
            display_ocio(np.zeros(3), ocio_config=tmp_path / "missing.ocio")


class TestDither:
    RAMP = np.tile(np.linspace(0.0, 1.0, 64), (16, 3, 1)).transpose(0, 2, 1)

    def test_same_seed_same_bytes(self):
        a = quantize(self.RAMP, 8, dither_seed=7)
        b = quantize(self.RAMP, 8, dither_seed=7)
        assert a.tobytes() == b.tobytes()

    def test_other_seed_other_bytes(self):
        assert quantize(self.RAMP, 8, dither_seed=7).tobytes() != quantize(self.RAMP, 8, dither_seed=8).tobytes()

    def test_no_seed_is_plain_rounding(self):
        np.testing.assert_array_equal(quantize(self.RAMP, 8), np.floor(self.RAMP * 255 + 0.5))

    def test_mean_is_preserved(self):
        # TPDF dither: the mean code value equals the unrounded value.
        flat = np.full((200, 200, 3), 100.3 / 255.0)
        codes = quantize(flat, 8, dither_seed=1)
        assert abs(codes.mean() - 100.3) < 0.01
        assert np.ptp(codes) <= 2
        assert quantize(flat, 8).mean() == 100.0

    def test_amplitude_within_one_code(self):
        noisy = dither(self.RAMP, 8, seed=3)
        assert np.abs(noisy - self.RAMP).max() < 1.0 / 255.0
        assert noisy.min() >= 0.0 and noisy.max() <= 1.0

    def test_16_bit(self):
        codes = quantize(self.RAMP, 16, dither_seed=2)
        assert codes.dtype == np.uint16
        assert np.abs(codes.astype(np.int64) - np.floor(self.RAMP * 65535 + 0.5)).max() <= 1

    def test_range_still_checked(self):
        with pytest.raises(ValueError, match="outside"):
            quantize(np.array([1.5, 0.0, 0.0]), 8, dither_seed=0)

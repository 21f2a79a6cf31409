"""Tests for phonglab.display, with colour-science as the independent sRGB reference."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from phonglab.display import (
    DISPLAYS,
    clip,
    display_clip,
    exposure,
    quantize,
    srgb_decode,
    srgb_encode,
    to_display,
)

with warnings.catch_warnings():
    # colour-science warns at import time about optional plotting dependencies.
    warnings.simplefilter("ignore")
    import colour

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
        with pytest.raises(ValueError, match="unknown display method 'reinhard'.*clip"):
            to_display(np.zeros(3), "reinhard")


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

"""Tests for phonglab.display.encodings, with colour-science as the independent sRGB reference."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from phonglab.display import (
    ENCODINGS,
    clip,
    decode,
    encode,
    gamma22_decode,
    gamma22_encode,
    get_encoding,
    srgb_decode,
    srgb_encode,
)
from phonglab.errors import InputError
from phonglab.spaces import WORKING_SPACES, working_space

with warnings.catch_warnings():
    # colour-science warns at import time about optional plotting dependencies.
    warnings.simplefilter("ignore")
    import colour



RAMP = np.concatenate(
    [np.linspace(0.0, 1.0, 10001), np.linspace(0.0030, 0.0032, 201), [0.0031308]]
)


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


class TestEncodings:
    def test_gamma_22(self):
        x = np.linspace(0.0, 1.0, 11)
        np.testing.assert_allclose(gamma22_encode(x), x ** (1 / 2.2))
        np.testing.assert_allclose(gamma22_decode(gamma22_encode(x)), x, atol=1e-12)
        np.testing.assert_allclose(encode(np.array([0.5, 2.0, 0.25]), "gamma2.2"),
                                   [0.5 ** (1 / 2.2), 1.0, 0.25 ** (1 / 2.2)])

    def test_decode_inverts_encode(self):
        x = np.random.default_rng(6).random((5, 3))
        for name in ENCODINGS:
            np.testing.assert_allclose(decode(encode(x, name), name), x, atol=1e-12)

    @pytest.mark.parametrize(("name", "space"), [("srgb", "sRGB"), ("gamma2.2", "sRGB"),
                                                 ("display-p3", "Display P3")])
    def test_primaries_are_entries_of_the_space_table(self, name, space):
        assert get_encoding(name).space is working_space(space)
        assert get_encoding(name).space is WORKING_SPACES[space]

    def test_case_insensitive(self):
        assert get_encoding("Display-P3") is ENCODINGS["display-p3"]

    def test_unknown_name_lists_choices(self):
        with pytest.raises(InputError, match="'srgb', 'gamma2.2', 'display-p3'") as info:
            encode(np.zeros(3), "rec2100")
        assert info.value.key == "encoding"
        assert info.value.value == "rec2100"

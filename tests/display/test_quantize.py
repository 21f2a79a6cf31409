"""Tests for phonglab.display.quantize: rounding, range checks and the seeded dither."""

from __future__ import annotations

import numpy as np
import pytest

from phonglab.display import (
    dither,
    quantize,
)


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

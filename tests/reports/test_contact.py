"""Tests for phonglab.reports.contact: sheet layout, false colour and the overshoot heatmap."""

from __future__ import annotations

import numpy as np
import pytest

from phonglab.reports import contact


class TestContactSheet:
    def test_empty_label_draws_nothing(self):
        image = np.zeros((8, 8, 3), dtype=np.uint8)
        sheet = contact.contact_sheet([contact.Panel("", image)], min_size=8)
        band = sheet[contact.PAD:contact.PAD + contact.LABEL_HEIGHT]
        assert (band == np.array(contact.BACKGROUND)).all()

    def test_panels_must_match(self):
        with pytest.raises(ValueError, match="one shape"):
            contact.contact_sheet([
                contact.Panel("a", np.zeros((4, 4, 3), np.uint8)),
                contact.Panel("b", np.zeros((4, 5, 3), np.uint8)),
            ])

    def test_false_colour_ends(self):
        np.testing.assert_array_equal(contact.false_colour([0.0, 1.0]), contact.RAMP_ANCHORS[[0, -1]])

    def test_heatmap_colours_only_clipped_pixels(self):
        stops = np.array([[0.0, 1.0], [2.0, 0.0]])
        base = np.full((2, 2, 3), 200, np.uint8)
        heat = contact.overshoot_heatmap(stops, base, 2.0)
        np.testing.assert_array_equal(heat[0, 0], [80, 80, 80])
        np.testing.assert_array_equal(heat[1, 0], contact.RAMP_ANCHORS[-1])
        np.testing.assert_array_equal(heat[0, 1], contact.false_colour(0.5))

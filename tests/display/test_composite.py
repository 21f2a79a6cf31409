"""phonglab.display.composite: premultiplied RGB over the background colour, from a render and from its EXR."""

import json

import numpy as np
import pytest

from phonglab.display.composite import BACKGROUND_KEY, background_attribute, exr_picture, over
from phonglab.errors import InputError


class TestOver:
    def test_by_hand(self):
        rgb = np.array([[[0.5, 0.25, 0.0], [0.0, 0.0, 0.0], [2.0, 1.0, 4.0]]])
        alpha = np.array([[0.5, 0.0, 1.0]])
        shown = over(rgb, alpha, [0.2, 0.4, 0.8])
        np.testing.assert_allclose(shown, [[[0.6, 0.45, 0.4], [0.2, 0.4, 0.8], [2.0, 1.0, 4.0]]], rtol=1e-7)
        assert shown.dtype == np.float32

    def test_half_covered_pixel_is_the_mean_of_object_and_background(self):
        colour, background = np.float32([3.0, 0.5, 0.1]), np.float32([0.1, 0.2, 0.3])
        premultiplied = 0.5 * colour
        np.testing.assert_allclose(over(premultiplied[None, None], [[0.5]], background)[0, 0],
                                   (colour + background) / 2, rtol=1e-7)


class TestExrPicture:
    def test_background_attribute_round_trips_float32_exactly(self):
        background = np.float32([0.015, 0.017, 0.022])
        text = background_attribute(background)[BACKGROUND_KEY]
        assert BACKGROUND_KEY == "phonglab:background"
        np.testing.assert_array_equal(np.float32(json.loads(text)), background)

    def test_composites_where_the_file_has_alpha_and_a_background(self):
        rgb = np.full((2, 2, 3), 0.25, np.float32)
        alpha = np.array([[1.0, 0.5], [0.25, 0.0]], np.float32)
        header = background_attribute([1.0, 2.0, 4.0])
        shown = exr_picture(rgb, header, {"A": (alpha[..., None], None)})
        np.testing.assert_array_equal(shown[..., 2], 0.25 + (1 - alpha) * 4.0)

    @pytest.mark.parametrize("has_alpha, has_background", [(False, True), (True, False)])
    def test_another_tools_file_is_its_rgb(self, has_alpha, has_background):
        rgb = np.full((1, 2, 3), 0.25, np.float32)
        layers = {"A": (np.zeros((1, 2, 1), np.float32), None)} if has_alpha else {}
        header = background_attribute([1.0, 1.0, 1.0]) if has_background else {}
        np.testing.assert_array_equal(exr_picture(rgb, header, layers), rgb)

    @pytest.mark.parametrize("text", ["[1, 2]", "not json", "[1, 2, NaN]", '{"r": 1}'])
    def test_a_bad_background_is_keyed(self, text):
        with pytest.raises(InputError) as caught:
            exr_picture(np.zeros((1, 1, 3), np.float32), {BACKGROUND_KEY: text},
                        {"A": (np.zeros((1, 1, 1), np.float32), None)})
        assert caught.value.key == BACKGROUND_KEY and caught.value.value == text

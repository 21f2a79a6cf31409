"""Tests for phonglab.spaces: names, chromaticities, matrices (colour-science as the reference), adaptation."""

import itertools
import warnings

import numpy as np
import pytest

from phonglab.errors import InputError
from phonglab.spaces import (
    CHROMATIC_ADAPTATION_TRANSFORMS,
    WORKING_SPACES,
    RGB_to_RGB,
    matrix_chromatic_adaptation,
    matrix_RGB_to_RGB,
    working_space,
)

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # colour-science warns that matplotlib is missing
    import colour

D50_XYZ = np.array([0.96422, 1.0, 0.82521])
D65_XYZ = np.array([0.95047, 1.0, 1.08883])


class TestWorkingSpace:
    @pytest.mark.parametrize(
        ("name", "canonical"),
        [("sRGB", "sRGB"), ("rec.709", "sRGB"), ("ACEScg", "ACEScg"), ("AP1", "ACEScg"),
         ("Rec.2020", "Rec.2020"), ("bt.2020", "Rec.2020"), ("Display P3", "Display P3"), ("p3-d65", "Display P3"),
         ("lin_rec709", "sRGB"), ("acescg", "ACEScg"), ("lin_p3d65", "Display P3"), ("lin_rec2020", "Rec.2020"),
         ("Linear Rec.709 (sRGB)", "sRGB"), ("ITU-R BT.2020", "Rec.2020")],
    )
    def test_names_and_aliases(self, name, canonical):
        assert working_space(name).name == canonical
        assert working_space(name) is working_space(canonical)

    @pytest.mark.parametrize(
        ("interop_id", "canonical"),
        [("lin_rec709_scene", "sRGB"), ("lin_ap1_scene", "ACEScg"), ("lin_rec2020_scene", "Rec.2020"),
         ("lin_p3d65_scene", "Display P3")],
    )
    def test_interop_ids(self, interop_id, canonical):
        assert working_space(canonical).interop_id == interop_id
        assert working_space(interop_id) is working_space(canonical)
        assert working_space(interop_id.upper()) is working_space(canonical)

    def test_every_name_is_unique_to_one_space(self):
        names = [name.casefold() for space in WORKING_SPACES.values() for name in space.names]
        assert len(names) == len(set(names))
        for space in WORKING_SPACES.values():
            for name in space.names:
                assert working_space(name) is space
        assert working_space(WORKING_SPACES["ACEScg"]) is WORKING_SPACES["ACEScg"]

    @pytest.mark.parametrize("name", list(WORKING_SPACES))
    def test_primaries_and_white_are_colour_sciences(self, name):
        space = working_space(name)
        reference = colour.RGB_COLOURSPACES[space.colour_key]
        np.testing.assert_allclose(space.primaries, reference.primaries, atol=1e-12)
        np.testing.assert_allclose(space.whitepoint, reference.whitepoint, atol=1e-12)
        assert space.whitepoint_name == reference.whitepoint_name

    def test_default_is_srgb(self):
        assert working_space().name == "sRGB"

    def test_unknown_name_lists_valid_ones(self):
        with pytest.raises(InputError, match="Rec.2021") as info:
            working_space("Rec.2021", key="render.colour_space")
        for name in WORKING_SPACES:
            assert repr(name) in str(info.value)
        assert "did you mean 'Rec.2020'" in str(info.value)
        assert (info.value.key, info.value.value) == ("render.colour_space", "Rec.2021")

    def test_not_a_name(self):
        with pytest.raises(InputError, match="expected the name of a working space"):
            working_space(3)

    @pytest.mark.parametrize(
        ("name", "expected", "exr_name"),
        [
            ("sRGB", (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290), "Linear Rec.709 (sRGB)"),
            ("ACEScg", (0.713, 0.293, 0.165, 0.830, 0.128, 0.044, 0.32168, 0.33767), "ACEScg"),
            ("Rec.2020", (0.708, 0.292, 0.170, 0.797, 0.131, 0.046, 0.3127, 0.3290), "Linear Rec.2020"),
            ("Display P3", (0.680, 0.320, 0.265, 0.690, 0.150, 0.060, 0.3127, 0.3290), "Linear P3-D65"),
        ],
    )
    def test_exr_chromaticities(self, name, expected, exr_name):
        space = working_space(name)
        assert space.chromaticities == pytest.approx(expected, abs=1e-12)
        assert len(space.chromaticities) == 8
        assert space.exr_name == exr_name

    @pytest.mark.parametrize("name", list(WORKING_SPACES))
    def test_whitepoint_maps_to_unit_rgb(self, name):
        space = working_space(name)
        np.testing.assert_allclose(space.XYZ_to_RGB(space.white_XYZ), [1, 1, 1], atol=1e-12)
        np.testing.assert_allclose(space.RGB_to_XYZ([1, 1, 1]), space.white_XYZ, atol=1e-12)

    @pytest.mark.parametrize("name", list(WORKING_SPACES))
    def test_matrices_match_colour_science(self, name):
        space = working_space(name)
        npm = colour.normalised_primary_matrix(space.primaries, space.whitepoint)
        np.testing.assert_allclose(space.matrix_RGB_to_XYZ(), npm, atol=1e-15)
        np.testing.assert_allclose(space.matrix_XYZ_to_RGB(), np.linalg.inv(npm), atol=1e-13)
        np.testing.assert_allclose(space.luminance_weights, npm[1], atol=1e-15)

    def test_srgb_matrix_matches_iec_61966(self):
        iec = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
        np.testing.assert_allclose(working_space("sRGB").matrix_RGB_to_XYZ(), iec, atol=1e-4)

    def test_primaries_map_to_their_chromaticities(self):
        space = working_space("Rec.2020")
        XYZ = space.RGB_to_XYZ(np.eye(3))
        xy = XYZ[:, :2] / XYZ.sum(axis=1, keepdims=True)
        np.testing.assert_allclose(xy.ravel(), space.chromaticities[:6], atol=1e-12)

    def test_n_dimensional(self):
        space = working_space("ACEScg")
        rgb = np.random.default_rng(3).uniform(size=(4, 5, 3))
        XYZ = space.RGB_to_XYZ(rgb)
        assert XYZ.shape == (4, 5, 3)
        np.testing.assert_allclose(XYZ[2, 3], space.matrix_RGB_to_XYZ() @ rgb[2, 3])
        np.testing.assert_allclose(space.XYZ_to_RGB(XYZ), rgb, atol=1e-12)

    def test_nan_propagates(self):
        assert np.isnan(working_space().XYZ_to_RGB([np.nan, 0.5, 0.5])).all()


class TestChromaticAdaptation:
    def test_bradford_d65_to_d50_matches_lindbloom(self):
        # Bruce Lindbloom's published Bradford D65 -> D50 matrix.
        expected = np.array([[1.0478112, 0.0228866, -0.0501270],
                             [0.0295424, 0.9904844, -0.0170491],
                             [-0.0092345, 0.0150436, 0.7521316]])
        np.testing.assert_allclose(matrix_chromatic_adaptation(D65_XYZ, D50_XYZ, "Bradford"), expected, atol=2e-5)

    @pytest.mark.parametrize("transform", ["Bradford", "CAT02"])
    def test_scene_white_becomes_rgb_one(self, transform):
        illuminant_a = np.array([1.09850, 1.0, 0.35585])
        space = working_space("sRGB")
        np.testing.assert_allclose(space.XYZ_to_RGB(illuminant_a, white=illuminant_a, adaptation=transform),
                                   [1, 1, 1], atol=1e-12)
        np.testing.assert_allclose(space.XYZ_to_RGB(0.25 * illuminant_a, white=illuminant_a, adaptation=transform),
                                   [0.25, 0.25, 0.25], atol=1e-12)

    def test_bradford_and_cat02_differ_off_white(self):
        illuminant_a = np.array([1.09850, 1.0, 0.35585])
        colour_XYZ = np.array([0.3, 0.2, 0.1])
        space = working_space("sRGB")
        bradford = space.XYZ_to_RGB(colour_XYZ, white=illuminant_a, adaptation="Bradford")
        cat02 = space.XYZ_to_RGB(colour_XYZ, white=illuminant_a, adaptation="CAT02")
        assert np.abs(bradford - cat02).max() > 1e-3

    def test_same_white_is_identity(self):
        np.testing.assert_array_equal(matrix_chromatic_adaptation(D65_XYZ, D65_XYZ), np.eye(3))

    def test_round_trip_with_white(self):
        space = working_space("Display P3")
        rgb = np.array([0.2, 0.5, 0.9])
        XYZ = space.RGB_to_XYZ(rgb, white=D50_XYZ, adaptation="CAT02")
        np.testing.assert_allclose(space.XYZ_to_RGB(XYZ, white=D50_XYZ, adaptation="CAT02"), rgb, atol=1e-12)

    @pytest.mark.parametrize("transform", CHROMATIC_ADAPTATION_TRANSFORMS)
    def test_matches_colour_science(self, transform):
        illuminant_a = np.array([1.09850, 1.0, 0.35585])
        expected = colour.adaptation.matrix_chromatic_adaptation_VonKries(illuminant_a, D65_XYZ, transform)
        np.testing.assert_allclose(matrix_chromatic_adaptation(illuminant_a, D65_XYZ, transform), expected,
                                   atol=1e-14)

    def test_unknown_transform(self):
        with pytest.raises(InputError, match="'Bradford', 'CAT02'.*'CAT16'") as info:
            matrix_chromatic_adaptation(D65_XYZ, D50_XYZ, "CAT16")
        assert info.value.key == "adaptation"

    def test_bad_white(self):
        with pytest.raises(InputError, match="white") as info:
            working_space().matrix_XYZ_to_RGB(white=[0.9, 0.0, 1.0])
        assert info.value.key == "white"


def _derived(key):
    """colour-science's space ``key`` with matrices derived from its primaries (not a standard's rounded ones)."""
    space = colour.RGB_COLOURSPACES[key].copy()
    space.use_derived_transformation_matrices(True)
    return space


_PAIRS = list(itertools.product(WORKING_SPACES, repeat=2))


class TestRGBToRGB:
    @pytest.mark.parametrize(("source", "target"), _PAIRS)
    @pytest.mark.parametrize("transform", CHROMATIC_ADAPTATION_TRANSFORMS)
    def test_matches_colour_science(self, source, target, transform):
        expected = colour.matrix_RGB_to_RGB(_derived(WORKING_SPACES[source].colour_key),
                                            _derived(WORKING_SPACES[target].colour_key), transform)
        np.testing.assert_allclose(matrix_RGB_to_RGB(source, target, transform), expected, atol=1e-14)

    @pytest.mark.parametrize(("source", "target"), _PAIRS)
    def test_rows_sum_to_one(self, source, target):
        matrix = matrix_RGB_to_RGB(source, target)
        np.testing.assert_allclose(matrix.sum(axis=1), 1.0, rtol=0, atol=4.5e-16)  # 2 ulp
        assert not matrix.flags.writeable

    def test_same_space_is_identity(self):
        np.testing.assert_array_equal(matrix_RGB_to_RGB("ACEScg", "lin_ap1_scene"), np.eye(3))

    @pytest.mark.parametrize(("source", "target"), _PAIRS)
    def test_greys_stay_exactly_grey(self, source, target):
        greys = np.repeat(np.array([0.0, 0.001, 0.18, 0.5, 1.0, 4.0, 1e6])[:, None], 3, axis=1)
        np.testing.assert_array_equal(RGB_to_RGB(greys, source, target), greys)

    @pytest.mark.parametrize(("source", "target"), _PAIRS)
    def test_equals_the_matrix_product(self, source, target):
        rgb = np.random.default_rng(5).uniform(-0.5, 4.0, (6, 7, 3))
        np.testing.assert_allclose(RGB_to_RGB(rgb, source, target), rgb @ matrix_RGB_to_RGB(source, target).T,
                                   rtol=0, atol=1e-14)

    def test_chain_through_every_space_keeps_grey(self):
        rgb = np.full(3, 0.18)
        for source, target in itertools.pairwise(["sRGB", "ACEScg", "Rec.2020", "Display P3", "sRGB"]):
            rgb = RGB_to_RGB(rgb, source, target)
        np.testing.assert_array_equal(rgb, np.full(3, 0.18))

    def test_unknown_space(self):
        with pytest.raises(InputError) as info:
            matrix_RGB_to_RGB("sRGB", "AdobeRGB")
        assert (info.value.key, info.value.value) == ("target", "AdobeRGB")

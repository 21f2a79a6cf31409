"""The one choose-by-name: exact, case-insensitive and alias matches; did-you-mean suggestions."""

import pytest

from phonglab._lookup import choose, close_matches, suggest
from phonglab.errors import InputError

REGISTRY = {"sRGB": 1, "ACEScg": 2, "Rec.2020": 3}
ALIASES = {"lin_rec709_scene": "sRGB", "lin_ap1_scene": "ACEScg"}


class TestChoose:
    @pytest.mark.parametrize(
        ("name", "canonical"),
        [("sRGB", "sRGB"), ("srgb", "sRGB"), ("  acescg ", "ACEScg"), ("LIN_AP1_SCENE", "ACEScg"),
         ("lin_rec709_scene", "sRGB")],
    )
    def test_matches(self, name, canonical):
        assert choose(name, REGISTRY, "working space", aliases=ALIASES) == canonical

    def test_unknown_name_suggests_and_lists(self):
        with pytest.raises(InputError) as caught:
            choose("Rec.202", REGISTRY, "working space", key="render.colour_space")
        error = caught.value
        assert (error.key, error.value) == ("render.colour_space", "Rec.202")
        assert error.reason == "unknown working space (did you mean 'Rec.2020'?); valid: 'sRGB', 'ACEScg', 'Rec.2020'"

    def test_alias_suggestion_names_the_canonical_entry(self):
        with pytest.raises(InputError, match=r"did you mean 'ACEScg'"):
            choose("lin_ap1_scen", REGISTRY, "working space", aliases=ALIASES)

    def test_plain_choice_wording(self):
        with pytest.raises(InputError) as caught:
            choose("fnal", {"none": 0, "final": 1}, None, key="clamp")
        assert caught.value.reason == "must be one of 'none', 'final' (did you mean 'final'?)"

    def test_not_a_string(self):
        with pytest.raises(InputError) as caught:
            choose(3, REGISTRY, "working space", key="k")
        assert (caught.value.reason, caught.value.value) == ("expected the name of a working space", 3)


def test_close_matches_case_insensitive_best_first():
    assert close_matches("WIDHT", ["height", "width", "samples"]) == ["width"]
    assert close_matches("zzz", ["width"]) == []


def test_suggest():
    assert suggest("widht", ["width", "height"]) == " (did you mean 'width'?)"
    assert suggest("qqq", ["width"]) == ""

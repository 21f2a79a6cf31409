"""phonglab.batch.keys: dotted keys, their paths, flattening nested tables and looking keys up."""

from __future__ import annotations

import pytest

from phonglab.batch.keys import flatten_keys, format_key, lookup_key, parse_key
from phonglab.errors import InputError


class TestParseKey:
    def test_paths(self):
        assert parse_key("lights[0].diffuse") == ("lights", 0, "diffuse")
        assert parse_key("camera.position[1]") == ("camera", "position", 1)
        assert parse_key("grid[2][3]") == ("grid", 2, 3)

    @pytest.mark.parametrize("bad", ["", "a..b", "a.b()", "__import__('os')", "a[b]", "[0]", "a.b!r", "a b"])
    def test_refuses_what_is_not_a_key(self, bad):
        with pytest.raises(InputError) as info:
            parse_key(bad)
        assert info.value.value == bad


class TestFormatKey:
    @pytest.mark.parametrize("text", ["objects[2].radius", "lights[0].diffuse", "camera.position[1]", "a[1][2].b"])
    def test_inverts_parse_key(self, text):
        assert format_key(parse_key(text)) == text


class TestFlattenKeys:
    def test_nested_tables_become_dotted_keys_in_order(self):
        table = {"render": {"width": 4, "spectral": {"step": 5}}, "output.exposure": [0, 1]}
        assert list(flatten_keys(table)) == [("render.width", 4), ("render.spectral.step", 5),
                                             ("output.exposure", [0, 1])]


class TestLookupKey:
    DOC = {"lights": [{"diffuse": [1, 2, 3]}], "camera": {"fov": 45}}

    def test_finds_the_value(self):
        assert lookup_key(self.DOC, ("lights", 0, "diffuse", 2)) == 3
        assert lookup_key(self.DOC, ("camera", "fov")) == 45

    @pytest.mark.parametrize(("path", "missing"), [(("lights", 1), 1), (("camera", "up"), "up"),
                                                   (("camera", 0), 0), (("lights", "diffuse"), "diffuse")])
    def test_missing_segment_raises_key_error(self, path, missing):
        with pytest.raises(KeyError) as info:
            lookup_key(self.DOC, path)
        assert info.value.args == (missing,)

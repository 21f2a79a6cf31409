"""InputError and its subclasses: source, key, value and reason as data; the one line the CLI prints."""

import math

import numpy as np
import pytest

from phonglab.errors import NO_VALUE, InputError, JobsError, PhonglabError, SceneError, join_key


class TestJoinKey:
    @pytest.mark.parametrize(
        ("prefix", "key", "joined"),
        [
            ("lights[2]", "cutoff", "lights[2].cutoff"),
            ("lights", "[2]", "lights[2]"),
            ("render.spectral", "grid.step", "render.spectral.grid.step"),
            (None, "cutoff", "cutoff"),
            ("", "cutoff", "cutoff"),
            ("camera", None, "camera"),
            (None, None, None),
            ("", "", None),
        ],
    )
    def test_join(self, prefix, key, joined):
        assert join_key(prefix, key) == joined


class TestInputError:
    def test_is_a_value_error_and_a_phonglab_error(self):
        error = SceneError("must be >= 0")
        assert isinstance(error, InputError) and isinstance(error, ValueError) and isinstance(error, PhonglabError)
        assert issubclass(JobsError, InputError)

    def test_fields(self):
        error = InputError("must be in [0, 90] or 180", key="lights[2].cutoff", value=120, source="scene.toml")
        assert (error.reason, error.key, error.value, error.source) == \
            ("must be in [0, 90] or 180", "lights[2].cutoff", 120, "scene.toml")

    @pytest.mark.parametrize(
        ("error", "line"),
        [
            (InputError("must be in [0, 90] or 180", key="lights[2].cutoff", value=120, source="scene.toml"),
             "scene.toml: lights[2].cutoff: must be in [0, 90] or 180, got 120"),
            (InputError("required key is missing", key="camera.position", source="s.toml"),
             "s.toml: camera.position: required key is missing"),
            (InputError("expected a table", value=[1]), "expected a table, got [1]"),
            (InputError("must be finite", key="x", value=math.nan), "x: must be finite, got nan"),
            (InputError("must be finite", key="x", value=-math.inf), "x: must be finite, got -inf"),
            (InputError("bad", key="name", value="wide"), "name: bad, got 'wide'"),
            (InputError("bad", value=None), "bad, got None"),
        ],
    )
    def test_one_line(self, error, line):
        assert str(error) == line

    def test_array_value_is_compact(self):
        with np.printoptions(legacy="1.13"):  # as colour-science sets it on import
            assert str(InputError("bad", key="v", value=np.array([1.0, 2.0]))) == "v: bad, got [1., 2.]"

    def test_long_value_is_cut(self):
        text = str(InputError("bad", value="x" * 500))
        assert text.endswith("...") and len(text) < 220

    def test_no_value_marker(self):
        assert InputError("bad").value is NO_VALUE and repr(NO_VALUE) == "NO_VALUE"


class TestWithin:
    def test_adds_prefix_source_and_class(self):
        inner = InputError("must be > 0 nm", key="step", value=-5)
        outer = inner.within("render.spectral", source="scene.toml", cls=SceneError)
        assert type(outer) is SceneError
        assert (outer.key, outer.value, outer.reason, outer.source) == \
            ("render.spectral.step", -5, "must be > 0 nm", "scene.toml")
        assert str(outer) == "scene.toml: render.spectral.step: must be > 0 nm, got -5"
        assert inner.key == "step" and inner.source is None  # the original is unchanged

    def test_nests(self):
        error = InputError("expected a number", key="step", value="x").within("grid").within("render.spectral")
        assert error.key == "render.spectral.grid.step" and type(error) is InputError

    def test_list_index_and_no_key(self):
        assert InputError("bad", key="cutoff").within("lights[2]").key == "lights[2].cutoff"
        assert InputError("bad").within("lights[2]").key == "lights[2]"
        assert InputError("bad", key="[1]").within("lights").key == "lights[1]"

    def test_keeps_an_inner_source(self):
        error = InputError("bad", key="k", source="inner.csv").within("a", source="scene.toml")
        assert error.source == "inner.csv"

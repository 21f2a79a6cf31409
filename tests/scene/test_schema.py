"""The scene schema: defaults read from the value objects, table checks, and the JSON Schema."""

import dataclasses
import inspect
import json

import pytest

from phonglab import PointLight, SpotLight, light_from_gl
from phonglab.errors import NO_VALUE, InputError, SceneError
from phonglab.geometry.camera import OrthographicCamera, PerspectiveCamera
from phonglab.scene import SCHEMA, OutputSettings, RenderSettings, json_schema, scene_from_dict
from phonglab.scene.schema import REQUIRED, Field, default_of, read_table
from phonglab.spectra import Colorimetry, SpectralGrid


def dataclass_default(cls, name):
    return {f.name: f.default for f in dataclasses.fields(cls)}[name]


class TestDefaultsAreTheValueObjects:
    @pytest.mark.parametrize(
        ("path", "owner", "name"),
        [
            (("lights", "spot", "cutoff"), SpotLight, "cutoff"),
            (("lights", "spot", "exponent"), SpotLight, "exponent"),
            (("lights", "point", "attenuation"), PointLight, "attenuation"),
            (("lights", "point", "diffuse"), PointLight, "diffuse"),
            (("camera", "fov"), PerspectiveCamera, "fov"),
            (("camera", "height"), OrthographicCamera, "height"),
            (("render", "spectral", "start"), SpectralGrid, "start"),
            (("render", "spectral", "end"), SpectralGrid, "end"),
            (("render", "spectral", "step"), SpectralGrid, "step"),
            (("render", "spectral", "upsampling"), Colorimetry, "upsampling"),
            (("render", "width"), RenderSettings, "width"),
            (("render", "samples"), RenderSettings, "samples"),
            (("output", "name"), OutputSettings, "name"),
            (("output", "png", "bits"), OutputSettings, "png_bits"),
            (("output", "aovs"), OutputSettings, "aovs"),
        ],
    )
    def test_schema_default_is_the_field_default(self, path, owner, name):
        field = SCHEMA
        for key in path:
            field = field[key]
        assert field.default == dataclass_default(owner, name)

    def test_gl_light_defaults_are_light_from_gls(self):
        parameters = inspect.signature(light_from_gl).parameters
        for key, field in SCHEMA["lights"]["gl"].items():
            if key != "type":
                assert field.default == parameters[key].default, key

    def test_loader_fills_in_the_field_defaults(self):
        scene = scene_from_dict({"camera": {"position": [0, 0, 3]},
                                 "lights": [{"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0]}]})
        assert scene.lights[0] == SpotLight((0, 1, 0), (0, -1, 0))
        assert scene.camera.fov == dataclass_default(PerspectiveCamera, "fov") == 45.0
        assert (scene.render.width, scene.render.height, scene.render.samples) == (640, 360, 2)
        assert scene.output == OutputSettings()

    def test_default_grid_is_spectral_grids(self):
        scene = scene_from_dict({"render": {"mode": "spectral"}, "camera": {"position": [0, 0, 3]}})
        assert scene.spectral.colorimetry.grid == SpectralGrid()

    def test_default_of(self):
        assert default_of(SpotLight, "cutoff") == 45.0
        assert default_of(light_from_gl, "spot_cutoff") == 180.0
        with pytest.raises(TypeError, match="SpotLight.position has no default"):
            default_of(SpotLight, "position")


class TestReadTable:
    FIELDS = {"n": Field("integer", 1, "", minimum=1), "name": Field("string", REQUIRED, "", ("a", "b")),
              "v": Field("vec3", (0.0, 0.0, 0.0), ""), "sub": {"x": Field("number", 0.0, "")}}

    def test_values_and_defaults(self):
        assert read_table({"name": "B", "v": [1, 2, 3]}, self.FIELDS) == {"n": 1, "name": "b", "v": [1, 2, 3]}

    @pytest.mark.parametrize(
        ("table", "key", "value", "reason"),
        [
            ({"name": "a", "nn": 2}, "nn", NO_VALUE, "unknown key (did you mean 'n'?)"),
            ({}, "name", NO_VALUE, "required key is missing"),
            ({"name": "a", "n": 0}, "n", 0, "must be >= 1"),
            ({"name": "c"}, "name", "c", "must be one of 'a', 'b'"),
            ({"name": "a", "v": [1, 2]}, "v", [1, 2], "expected an array of 3 numbers"),
            ({"name": "a", "sub": 5}, "sub", 5, "expected a table"),
            ([1], None, [1], "expected a table"),
        ],
    )
    def test_errors_are_keyed_relative_to_the_table(self, table, key, value, reason):
        with pytest.raises(InputError) as caught:
            read_table(table, self.FIELDS)
        assert (caught.value.key, caught.value.value, caught.value.reason) == (key, value, reason)


class TestJsonSchema:
    def test_is_json_and_covers_every_key(self):
        schema = json.loads(json.dumps(json_schema()))
        render = schema["properties"]["render"]["properties"]
        assert set(render) == set(SCHEMA["render"])
        assert render["model"]["enum"] == ["slides", "opengl"]
        light_types = [v["properties"]["type"]["const"] for v in schema["properties"]["lights"]["items"]["oneOf"]]
        assert light_types == ["ambient", "directional", "point", "spot", "gl"]
        object_types = [v["properties"]["type"]["const"]
                        for v in schema["properties"]["objects"]["items"]["oneOf"]]
        assert object_types == ["sphere", "plane", "box", "mesh"]
        assert schema["properties"]["camera"]["required"] == ["position"]

    def test_defaults_are_the_value_objects(self):
        schema = json_schema()
        assert schema["properties"]["render"]["properties"]["samples"]["default"] == 2
        assert schema["properties"]["camera"]["properties"]["fov"]["default"] == default_of(PerspectiveCamera, "fov")
        spot = schema["properties"]["lights"]["items"]["oneOf"][3]["properties"]
        assert spot["cutoff"]["default"] == 45.0
        assert spot["attenuation"]["default"] == [1.0, 0.0, 0.0]
        spectral = schema["properties"]["render"]["properties"]["spectral"]["properties"]
        grid = SpectralGrid()
        assert (spectral["start"]["default"], spectral["end"]["default"], spectral["step"]["default"]) == \
            (grid.start, grid.end, grid.step)


class TestOutputAovs:
    """``[output] aovs``: false (no AOV layers), true or "layers" (layers of one EXR part), "parts" (a second part)."""

    def scene(self, **output):
        return scene_from_dict({"camera": {"position": [0, 0, 5]}, "output": output})

    def test_default_is_none_as_layers(self):
        output = self.scene().output
        assert (output.aovs, output.aov_layout) == (False, "layers")
        assert dataclass_default(OutputSettings, "aovs") is False
        assert dataclass_default(OutputSettings, "aov_layout") == "layers"

    @pytest.mark.parametrize(("given", "aovs", "layout"), [(False, False, "layers"), (True, True, "layers"),
                                                           ("layers", True, "layers"), ("Parts", True, "parts")])
    def test_a_flag_or_a_layout_in_any_case(self, given, aovs, layout):
        output = self.scene(aovs=given).output
        assert (output.aovs, output.aov_layout) == (aovs, layout)

    def test_a_number_is_refused(self):
        with pytest.raises(InputError) as caught:
            self.scene(aovs=1)
        assert (caught.value.key, caught.value.value) == ("output.aovs", 1)
        assert "expected true, false or one of 'layers', 'parts'" in caught.value.reason

    def test_anything_else_is_keyed_with_a_suggestion(self):
        with pytest.raises(InputError) as caught:
            self.scene(aovs="part")
        assert caught.value.key == "output.aovs" and caught.value.value == "part"
        assert "parts" in str(caught.value)

    def test_json_schema_states_a_flag_or_a_layout(self):
        aovs = json_schema()["properties"]["output"]["properties"]["aovs"]
        assert aovs["oneOf"] == [{"type": "boolean"}, {"type": "string", "enum": ["layers", "parts"]}]
        assert aovs["default"] is False


class TestJSONSchemaStatesTheConstraints:
    """A real validator (jsonschema) rejects what the loader rejects, from the schema's own keywords."""

    jsonschema = pytest.importorskip("jsonschema")
    BASE = {"camera": {"position": [0, 0, 5]}, "materials": {"m": {}},
            "lights": [{"type": "spot", "position": [0, 2, 0], "direction": [0, -1, 0]}],
            "objects": [{"type": "sphere", "material": "m"}]}

    def validator(self):
        schema = json_schema()
        self.jsonschema.Draft202012Validator.check_schema(schema)
        return self.jsonschema.Draft202012Validator(schema)

    def with_value(self, path, value):
        document = json.loads(json.dumps(self.BASE))
        node = document
        for step in path[:-1]:
            node = node.setdefault(step, {}) if isinstance(step, str) else node[step]
        node[path[-1]] = value
        return document

    def test_the_base_document_is_valid_for_both(self):
        assert self.validator().is_valid(self.BASE)
        scene_from_dict(self.BASE)

    @pytest.mark.parametrize(
        ("path", "value"),
        [
            (("lights", 0, "cutoff"), 120),
            (("lights", 0, "cutoff"), -1),
            (("objects", 0, "radius"), -1.0),
            (("objects", 0, "radius"), 0.0),
            (("camera", "fov"), 180),
            (("camera", "fov"), 0),
            (("render", "width"), 0),
            (("render", "spectral", "step"), 0.01),
            (("render", "spectral", "end"), 900),
            (("output", "exposure"), 1e308),
            (("output", "png", "bits"), 12),
            (("output", "display"), "bogus"),
            (("materials", "m", "shininess"), -1),
            (("materials", "m", "diffuse"), [1e300, 0, 0]),
            (("lights", 0, "attenuation"), [-1, 0, 0]),
            (("camera", "position"), [0, 0, 1e300]),
        ],
    )
    def test_validator_and_loader_both_reject(self, path, value):
        document = self.with_value(path, value)
        assert not self.validator().is_valid(document)
        with pytest.raises(SceneError):
            scene_from_dict(document)

    @pytest.mark.parametrize(
        ("path", "value"),
        [(("lights", 0, "cutoff"), 180), (("lights", 0, "cutoff"), 90), (("camera", "fov"), 179.5),
         (("output", "exposure"), -64), (("objects", 0, "radius"), 1e-30)],
    )
    def test_validator_and_loader_both_accept_the_limits(self, path, value):
        document = self.with_value(path, value)
        assert self.validator().is_valid(document)
        scene_from_dict(document)

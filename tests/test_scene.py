"""Scene files: the schema, key-path errors, relative paths, presets and the JSON Schema."""

import json
import math

import pytest

from phonglab import Material, PointLight, SpotLight
from phonglab.geometry.camera import OrthographicCamera, PerspectiveCamera
from phonglab.geometry.objects import Mesh, Plane, Sphere
from phonglab.model.materials import GL_MATERIALS
from phonglab.scene.load import DEFAULT_SCENE, SCHEMA, SceneError, json_schema, load_scene, scene_from_dict

MINIMAL = """
[camera]
position = [0, 0, 5]

[materials.red]
diffuse = [1, 0, 0]

[[lights]]
type = "point"
position = [0, 2, 2]

[[objects]]
type = "sphere"
material = "red"
"""


def write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


class TestLoading:
    def test_default_scene(self):
        scene = load_scene(DEFAULT_SCENE)
        kinds = {type(light).__name__ for light in scene.lights}
        assert kinds == {"SpotLight", "DirectionalLight", "PointLight", "AmbientLight"}
        assert any(isinstance(o, Mesh) for o in scene.objects)
        names = dict(scene.materials)
        assert names["gold"] == GL_MATERIALS["gold"]
        assert scene.output.name == "default"
        assert len(scene.sha256) == 64

    def test_minimal_scene_defaults(self, tmp_path):
        scene = load_scene(write(tmp_path, MINIMAL))
        assert (scene.render.width, scene.render.height, scene.render.samples) == (640, 360, 2)
        assert scene.render.model_name == "slides" and scene.render.model.clamp == "none"
        assert isinstance(scene.camera, PerspectiveCamera) and scene.camera.fov == 45.0
        assert scene.lights == (PointLight((0, 2, 2)),)
        assert scene.objects == (Sphere((0, 0, 0), 1.0, material_id=0),)
        assert dict(scene.materials)["red"] == Material(diffuse=(1, 0, 0))

    def test_model_preset_and_overrides(self, tmp_path):
        scene = load_scene(write(tmp_path, MINIMAL + '\n[render]\nmodel = "opengl"\nclamp = "none"\n'
                                 "local_viewer = true\n"))
        model = scene.render.model
        assert (model.specular, model.global_ambient, model.clamp, model.local_viewer) == \
            ("blinn", (0.2, 0.2, 0.2), "none", True)

    def test_orthographic_camera(self):
        scene = scene_from_dict({"camera": {"type": "orthographic", "position": [0, 0, 3], "height": 4.0}})
        assert isinstance(scene.camera, OrthographicCamera) and scene.camera.height == 4.0

    def test_gl_light(self):
        scene = scene_from_dict({"camera": {"position": [0, 0, 3]},
                                 "lights": [{"type": "gl", "position": [0, 4, 0, 1], "spot_cutoff": 30,
                                             "spot_direction": [0, -1, 0], "index": 2,
                                             "diffuse": [1, 1, 1]}]})
        light = scene.lights[0]
        assert isinstance(light, SpotLight) and light.position == (0, 4, 0) and light.specular == (0, 0, 0)

    def test_mesh_path_relative_to_scene_file(self, tmp_path):
        folder = tmp_path / "scenes"
        folder.mkdir()
        (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        text = MINIMAL + '\n[[objects]]\ntype = "mesh"\npath = "../tri.obj"\nmaterial = "red"\nsmooth = false\n'
        scene = load_scene(write(folder, text))
        mesh = scene.objects[1]
        assert isinstance(mesh, Mesh) and mesh.faces.shape == (1, 3) and not mesh.smooth

    def test_preset_with_override(self):
        scene = scene_from_dict({"camera": {"position": [0, 0, 3]},
                                 "materials": {"g": {"preset": "gold", "shininess": 5}}})
        assert dict(scene.materials)["g"] == GL_MATERIALS["gold"].replace(shininess=5)

    def test_rectangle_and_transform(self):
        scene = scene_from_dict({"camera": {"position": [0, 0, 3]}, "materials": {"m": {}},
                                 "objects": [{"type": "plane", "size": [2, 3], "material": "m",
                                              "back_material": "m", "rotate": [90, 0, 0], "scale": 2}]})
        plane = scene.objects[0]
        assert isinstance(plane, Plane) and plane.size == (2, 3) and plane.back_material_id == 0
        assert plane.transform.scale == (2, 2, 2)


BAD = [
    ("[camera\nposition = [0, 0, 5]\n", r"^scene.toml: TOML syntax error"),
    (MINIMAL + "\n[render]\nwidht = 3\n", r"^scene.toml: render.widht: unknown key \(did you mean 'width'\?\)$"),
    (MINIMAL + '\n[render]\nwidth = "wide"\n', r"^scene.toml: render.width: expected an integer, got 'wide'$"),
    (MINIMAL + "\n[render]\nwidth = 0\n", r"^scene.toml: render.width: must be >= 1, got 0$"),
    (MINIMAL.replace('material = "red"', 'material = "blue"'),
     r"^scene.toml: objects\[0\].material: no material named 'blue'$"),
    (MINIMAL.replace("position = [0, 2, 2]", "position = [0, nan, 2]"),
     r"^scene.toml: lights\[0\].position: must be finite, got nan$"),
    (MINIMAL + '\n[[lights]]\ntype = "point"\nposition = [0, 0, 0]\n[[lights]]\ntype = "spot"\n'
     "position = [0, 0, 0]\ndirection = [0, -1, 0]\ncutoff = 120\n",
     r"^scene.toml: lights\[2\].cutoff: must be in \[0, 90\] or 180, got 120$"),
    (MINIMAL + '\n[[objects]]\ntype = "sphere"\nmaterial = "red"\nradius = -1\n',
     r"^scene.toml: objects\[1\].radius: .*-1"),
    (MINIMAL + '\n[[objects]]\ntype = "mesh"\nmaterial = "red"\npath = "missing.obj"\n',
     r"^scene.toml: objects\[1\].path: no such mesh file, got 'missing.obj'$"),
    (MINIMAL + '\n[[objects]]\ntype = "mesh"\nmaterial = "red"\npath = "notmesh.obj"\n',
     r"^scene.toml: objects\[1\]"),
    (MINIMAL + '\n[[objects]]\ntype = "cone"\nmaterial = "red"\n',
     r"^scene.toml: objects\[1\].type: must be sphere \| plane \| box \| mesh, got 'cone'$"),
    (MINIMAL + '\n[[lights]]\ntype = "point"\n', r"^scene.toml: lights\[1\].position: required key is missing$"),
    (MINIMAL + "\n[materials.shiny]\nshininess = -3\n", r"^scene.toml: materials.shiny.shininess: must be >= 0"),
    (MINIMAL + '\n[materials.shiny]\npreset = "unobtainium"\n', r"^scene.toml: materials.shiny.preset: must be one"),
    (MINIMAL + "\n[output.png]\nbits = 12\n", r"^scene.toml: output.png.bits: must be 8 or 16, got 12$"),
    (MINIMAL + '\n[output]\nname = "../escape"\n', r"^scene.toml: output.name: must be a plain file name"),
    (MINIMAL + "\n[extra]\nx = 1\n", r"^scene.toml: extra: unknown section"),
    (MINIMAL.replace("[camera]\nposition = [0, 0, 5]", "[camera]\nposition = [0, 0, 0]"),
     r"^scene.toml: camera"),
    (MINIMAL + "\n[render]\nclamp = \"sometimes\"\n", r"^scene.toml: render.clamp: must be one of 'none', 'final'"),
]


@pytest.mark.parametrize(("text", "message"), BAD)
def test_bad_scene_names_file_key_and_value(tmp_path, text, message):
    (tmp_path / "notmesh.obj").write_text("this is not a mesh\n")
    with pytest.raises(SceneError, match=message) as caught:
        load_scene(write(tmp_path, text))
    assert "\n" not in str(caught.value)


def test_missing_scene_file(tmp_path):
    with pytest.raises(SceneError, match="no such scene file"):
        load_scene(tmp_path / "nope.toml")


def test_not_utf8(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(SceneError, match="scene.toml: not a UTF-8 text file"):
        load_scene(path)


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

    def test_defaults_match_parser(self):
        schema = json_schema()
        assert schema["properties"]["render"]["properties"]["samples"]["default"] == 2
        assert math.isclose(schema["properties"]["camera"]["properties"]["fov"]["default"], 45.0)

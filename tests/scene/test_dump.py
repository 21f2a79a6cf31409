"""Scene.to_dict / to_toml (phonglab.scene.dump) and scenes built in code (issue 14, part 2).

The loader is the reference: a written scene must load back to the same value objects (field by field, arrays
bit for bit), render to the same pixels, and be a fixed point (written again, the same text, hence the same
sha256).
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest

from helpers.scenes import MINIMAL_SPHERE
from phonglab import Material, PerspectiveCamera, PointLight, RenderSettings, Scene, Sphere
from phonglab.errors import InputError
from phonglab.geometry import Mesh
from phonglab.scene import DEFAULT_SCENE, load_scene, scene_from_dict
from phonglab.spectra import Spectrum

SCENES = ["default.toml", "default_spectral.toml", "mtl_example.toml"]


def same(a, b, where="scene"):
    """Assert ``a`` and ``b`` are equal value objects, dataclasses compared field by field (arrays exactly).

    A `Spectrum`'s ``name`` (where it came from: "illuminant 'A'" or "samples") is not its value.
    """
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        assert np.array_equal(a, b), where
    elif dataclasses.is_dataclass(a) and not isinstance(a, type):
        assert type(a) is type(b), where
        for field in dataclasses.fields(a):
            if not (isinstance(a, Spectrum) and field.name == "name"):
                same(getattr(a, field.name), getattr(b, field.name), f"{where}.{field.name}")
    elif isinstance(a, (tuple, list)):
        assert type(a) is type(b) and len(a) == len(b), where
        for index, (x, y) in enumerate(zip(a, b, strict=True)):
            same(x, y, f"{where}[{index}]")
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def written(tmp_path, scene, name="written.toml"):
    path = tmp_path / name
    path.write_text(scene.to_toml(), encoding="utf-8")
    return path


@pytest.mark.parametrize("name", SCENES)
class TestRoundTripOfTheShippedScenes:
    def test_loads_back_to_equal_value_objects(self, tmp_path, name):
        original = load_scene(DEFAULT_SCENE.parent / name)
        again = load_scene(written(tmp_path, original))
        for field in ("camera", "materials", "lights", "objects", "render", "output", "spectral"):
            same(getattr(original, field), getattr(again, field), field)
        assert tomllib.loads(original.to_toml()) == original.to_dict()

    def test_is_a_fixed_point_with_equal_sha256(self, tmp_path, name):
        once = load_scene(written(tmp_path, load_scene(DEFAULT_SCENE.parent / name), "once.toml"))
        twice = load_scene(written(tmp_path, once, "twice.toml"))
        assert once.to_toml() == twice.to_toml()
        assert once.sha256 == twice.sha256
        assert scene_from_dict(once.to_dict()).sha256 == scene_from_dict(twice.to_dict()).sha256


def test_the_written_default_scene_renders_the_same_pixels(tmp_path):
    from phonglab.render import render

    small = {("render", "width"): 48, ("render", "height"): 27}
    original = load_scene(DEFAULT_SCENE, small)
    again = load_scene(written(tmp_path, original))
    one, two = render(original), render(again)
    assert np.array_equal(one.rgb, two.rgb) and np.array_equal(one.alpha, two.alpha)
    assert one.rgb.max() > 0.0


class TestValuesTheFileDoesNotSpell:
    def test_a_gl_light_is_written_as_the_light_it_became(self):
        scene = scene_from_dict({**tomllib.loads(MINIMAL_SPHERE),
                                 "lights": [{"type": "gl", "position": [1, 2, 3, 0], "diffuse": [0.5, 0.5, 0.5]}]})
        light = scene.to_dict()["lights"][0]
        assert light["type"] == "directional"
        same(scene.lights, scene_from_dict(scene.to_dict()).lights)

    def test_presets_are_resolved(self):
        document = tomllib.loads(MINIMAL_SPHERE.replace('diffuse = [1, 0, 0]', 'preset = "gold"'))
        document["render"] = {"model": "opengl"}
        table = scene_from_dict(document).to_dict()
        assert table["materials"]["red"]["shininess"] == 51.2
        assert table["render"]["specular"] == "blinn" and table["render"]["clamp"] == "final"

    def test_names_that_need_quotes(self, tmp_path):
        document = tomllib.loads(MINIMAL_SPHERE.replace("[materials.red]", '[materials."white plastic \\u007f"]')
                                 .replace('material = "red"', 'material = "white plastic \\u007f"'))
        scene = scene_from_dict(document)
        assert [name for name, _ in load_scene(written(tmp_path, scene)).materials] == ["white plastic \x7f"]


class TestSceneInCode:
    def scene(self, **changes):
        values = {"camera": PerspectiveCamera(position=(0, 0, 5), look_at=(0, 0, 0)),
                  "materials": {"red": Material(diffuse=(1, 0, 0))},
                  "lights": [PointLight((0, 2, 2))], "objects": [Sphere((0, 0, 0), 1.0)],
                  "render": RenderSettings(width=8, height=6)}
        return Scene(**{**values, **changes})

    def test_equals_the_scene_its_dict_loads_to_sha256_included(self):
        scene = self.scene()
        assert scene_from_dict(scene.to_dict()) == scene
        assert len(scene.sha256) == 64

    def test_equals_the_same_scene_from_a_file(self, tmp_path):
        path = tmp_path / "scene.toml"
        path.write_text(MINIMAL_SPHERE + "[render]\nwidth = 8\nheight = 6\n", encoding="utf-8")
        from_file = load_scene(path)
        same(dataclasses.replace(self.scene(), sha256=from_file.sha256, source=path), from_file)

    def test_a_material_index_out_of_range_is_keyed(self):
        with pytest.raises(InputError) as caught:
            self.scene(objects=[Sphere((0, 0, 0), 1.0), Sphere((0, 0, 0), 1.0, back_material_id=1)])
        assert (caught.value.key, caught.value.value) == ("objects[1].back_material_id", 1)

    def test_a_mesh_from_arrays_has_a_digest_but_no_file(self):
        vertices = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
        one = self.scene(objects=[Mesh(vertices, np.array([[0, 1, 2]]))])
        two = self.scene(objects=[Mesh(vertices * 2, np.array([[0, 1, 2]]))])
        assert one.sha256 != two.sha256
        with pytest.raises(InputError) as caught:
            one.to_dict()
        assert caught.value.key == "objects[0]" and "no file" in caught.value.reason

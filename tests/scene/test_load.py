"""Scene files: loading, presets, relative paths, key-path errors as data, GL limits at load time."""

import os
import re
import warnings

import pytest

from helpers.scenes import MINIMAL_SPHERE as MINIMAL
from phonglab import Material, PointLight, SpotLight
from phonglab.errors import NO_VALUE
from phonglab.geometry.camera import OrthographicCamera, PerspectiveCamera
from phonglab.geometry.objects import Mesh, Plane, Sphere
from phonglab.model.materials import GL_MATERIALS
from phonglab.scene import DEFAULT_SCENE, SceneError, load_scene, scene_from_dict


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


ANY = object()  # a value not compared (NaN is not equal to itself)

BAD = [
    (MINIMAL + "\n[render]\nwidht = 3\n", "render.widht", NO_VALUE, r"unknown key \(did you mean 'width'\?\)$"),
    (MINIMAL + '\n[render]\nwidth = "wide"\n', "render.width", "wide", r"expected an integer$"),
    (MINIMAL + "\n[render]\nwidth = 0\n", "render.width", 0, r"must be >= 1$"),
    (MINIMAL.replace('material = "red"', 'material = "rad"'), "objects[0].material", "rad",
     r"unknown material \(did you mean 'red'\?\); valid: 'red'$"),
    (MINIMAL.replace("position = [0, 2, 2]", "position = [0, nan, 2]"), "lights[0].position", ANY,
     r"must be finite$"),
    (MINIMAL + '\n[[lights]]\ntype = "point"\nposition = [0, 0, 0]\n[[lights]]\ntype = "spot"\n'
     "position = [0, 0, 0]\ndirection = [0, -1, 0]\ncutoff = 120\n", "lights[2].cutoff", 120,
     r"must be in \[0, 90\] or 180$"),
    (MINIMAL + '\n[[lights]]\ntype = "point"\nposition = [0, 0, 0]\nattenuation = [0, 0, 0]\n',
     "lights[1].attenuation", [0, 0, 0], r"k_c \+ k_l d \+ k_q d\^2 is zero everywhere$"),
    (MINIMAL + '\n[[lights]]\ntype = "gl"\nspot_exponent = 129\n', "lights[1].spot_exponent", 129,
     r"must be in \[0, 128\] for OpenGL"),
    (MINIMAL + '\n[[lights]]\ntype = "gl"\nposition = [0, 0, 1]\n', "lights[1].position", [0, 0, 1],
     r"expected an array of 4 numbers$"),
    (MINIMAL + '\n[[objects]]\ntype = "sphere"\nmaterial = "red"\nscale = [1, "x", 1]\n', "objects[1].scale",
     [1, "x", 1], r"expected an array of 3 numbers$"),
    (MINIMAL + '\n[[objects]]\ntype = "mesh"\nmaterial = "red"\npath = "missing.obj"\n', "objects[1].path",
     "missing.obj", r"no such mesh file$"),
    (MINIMAL + '\n[[objects]]\ntype = "cone"\nmaterial = "red"\n', "objects[1].type", "cone",
     r"must be one of 'sphere', 'plane', 'box', 'mesh'$"),
    (MINIMAL + '\n[[objects]]\nmaterial = "red"\n', "objects[1].type", NO_VALUE, r"required key is missing$"),
    (MINIMAL + '\n[[lights]]\ntype = "point"\n', "lights[1].position", NO_VALUE, r"required key is missing$"),
    (MINIMAL + "\n[materials.shiny]\nshininess = -3\n", "materials.shiny.shininess", -3, r"must be >= 0$"),
    (MINIMAL + '\n[materials.shiny]\npreset = "unobtainium"\n', "materials.shiny.preset", "unobtainium",
     r"must be one of 'emerald'"),
    (MINIMAL + "\n[materials.shiny]\ndiffuse = 0.5\n", "materials.shiny.diffuse", 0.5, r"expected \[r, g, b\]"),
    (MINIMAL + "\n[output.png]\nbits = 12\n", "output.png.bits", 12, r"must be 8 or 16$"),
    (MINIMAL + '\n[output]\nname = "../escape"\n', "output.name", "../escape", r"must be a plain file name"),
    (MINIMAL + "\n[output]\nexr = 3\n", "output.exr", 3, r"expected a table$"),
    (MINIMAL + "\n[extra]\nx = 1\n", "extra", NO_VALUE, r"unknown section$"),
    (MINIMAL + "\n[render]\nclamp = \"sometimes\"\n", "render.clamp", "sometimes",
     r"must be one of 'none', 'final'$"),
    (MINIMAL + "\n[render.spectral]\nstep = -5\n", "render.spectral.step", -5, r"must be >= 0.1"),
    (MINIMAL + '\n[render.spectral]\nstep = "fine"\n', "render.spectral.step", "fine", r"expected a number$"),
]


@pytest.mark.parametrize(("text", "key", "value", "reason"), BAD)
def test_bad_scene_error_carries_file_key_and_value(tmp_path, text, key, value, reason):
    with pytest.raises(SceneError) as caught:
        load_scene(write(tmp_path, text))
    error = caught.value
    assert (error.source, error.key) == ("scene.toml", key)
    assert value is ANY or error.value is value or error.value == value
    assert re.search(reason, error.reason), error.reason
    line = str(error)
    assert line.startswith(f"scene.toml: {key}: {error.reason}") and "\n" not in line


def test_error_line_is_file_key_reason_value(tmp_path):
    text = MINIMAL + '\n[[lights]]\ntype = "spot"\nposition = [0, 0, 0]\ndirection = [0, -1, 0]\ncutoff = 120\n'
    with pytest.raises(SceneError) as caught:
        load_scene(write(tmp_path, text))
    assert str(caught.value) == "scene.toml: lights[1].cutoff: must be in [0, 90] or 180, got 120"


def test_non_finite_vector_shows_the_array(tmp_path):
    with pytest.raises(SceneError) as caught:
        load_scene(write(tmp_path, MINIMAL.replace("position = [0, 2, 2]", "position = [0, nan, 2]")))
    assert str(caught.value) == "scene.toml: lights[0].position: must be finite, got [0, nan, 2]"


def test_camera_errors_are_keyed_below_camera(tmp_path):
    with pytest.raises(SceneError) as caught:
        load_scene(write(tmp_path, MINIMAL.replace("[camera]\nposition = [0, 0, 5]",
                                                   "[camera]\nposition = [0, inf, 5]")))
    assert caught.value.key == "camera.position"
    with pytest.raises(SceneError) as caught:
        load_scene(write(tmp_path, MINIMAL.replace("[camera]\nposition = [0, 0, 5]", "[camera]\nposition = [0, 0, 0]")))
    assert caught.value.key.startswith("camera")


def test_unreadable_mesh_is_reported_at_its_object(tmp_path):
    (tmp_path / "notmesh.obj").write_text("this is not a mesh\n")
    with pytest.raises(SceneError) as caught:
        load_scene(write(tmp_path, MINIMAL + '\n[[objects]]\ntype = "mesh"\nmaterial = "red"\npath = "notmesh.obj"\n'))
    assert caught.value.key.startswith("objects[1]") and caught.value.source == "scene.toml"


def test_syntax_error_names_the_file(tmp_path):
    with pytest.raises(SceneError, match=r"^scene.toml: TOML syntax error"):
        load_scene(write(tmp_path, "[camera\nposition = [0, 0, 5]\n"))


def test_command_line_options_are_named_in_the_source(tmp_path):
    with pytest.raises(SceneError) as caught:
        load_scene(write(tmp_path, MINIMAL), overrides={("render", "width"): -2})
    assert caught.value.source == "scene.toml (with command-line options)"
    assert caught.value.key == "render.width"


class TestGlLimitsAtLoad:
    """Under the opengl model (gl_limits), OpenGL's parameter limits fail the load, not the render."""

    def scene(self, model="opengl", shininess=200, exponent=0):
        return {"render": {"model": model}, "camera": {"position": [0, 0, 3]},
                "materials": {"m": {}, "shiny": {"shininess": shininess}},
                "lights": [{"type": "point", "position": [0, 1, 1]},
                           {"type": "spot", "position": [0, 1, 1], "direction": [0, -1, 0], "exponent": exponent}]}

    def test_shininess(self):
        with pytest.raises(SceneError) as caught:
            scene_from_dict(self.scene(), label="jobs.toml: job 3")
        error = caught.value
        assert (error.source, error.key, error.value) == ("jobs.toml: job 3", "materials.shiny.shininess", 200)
        assert error.reason == "must be in [0, 128] for OpenGL (GL_INVALID_VALUE)"

    def test_spot_exponent(self):
        with pytest.raises(SceneError) as caught:
            scene_from_dict(self.scene(shininess=10, exponent=300))
        assert (caught.value.key, caught.value.value) == ("lights[1].exponent", 300)

    def test_limits_hold_only_under_the_opengl_model(self):
        scene = scene_from_dict(self.scene(model="slides", exponent=300))
        assert dict(scene.materials)["shiny"].shininess == 200
        scene_from_dict(self.scene(shininess=128, exponent=128))


def test_missing_scene_file(tmp_path):
    with pytest.raises(SceneError, match="no such scene file"):
        load_scene(tmp_path / "nope.toml")


def test_not_utf8(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(SceneError, match="scene.toml: not a UTF-8 text file"):
        load_scene(path)


class TestHostileSceneFiles:
    """Issue 13's scene-file reproducers, one test each: a SceneError at load time with the file, key and value."""

    def load_error(self, tmp_path, text, overrides=None):
        with pytest.raises(SceneError) as caught:
            load_scene(write(tmp_path, text), overrides)
        return caught.value

    def test_deeply_nested_array_is_a_syntax_error(self, tmp_path):
        error = self.load_error(tmp_path, "a = " + "[" * 3000 + "]" * 3000 + "\n" + MINIMAL)
        assert str(error).startswith("scene.toml: TOML syntax error")

    def test_nesting_the_parser_reads_is_refused_at_its_key(self, tmp_path):
        error = self.load_error(tmp_path, MINIMAL.replace("diffuse = [1, 0, 0]", "diffuse = " + "[" * 40 + "]" * 40))
        assert error.key.startswith("materials.red.diffuse") and "nested more than 32 deep" in error.reason

    def test_integer_beyond_float_range(self, tmp_path):
        error = self.load_error(tmp_path, MINIMAL + "radius = 1" + "0" * 400 + "\n")
        assert (error.key, error.value) == ("objects[0].radius", 10**400) and "float32" in error.reason

    def test_exposure_1e308_with_reinhard(self, tmp_path):
        error = self.load_error(tmp_path, MINIMAL + '[output]\nexposure = 1e308\ndisplay = "reinhard"\n')
        assert (error.key, error.value) == ("output.exposure", 1e308)

    def test_exposure_beyond_64_ev(self, tmp_path):
        error = self.load_error(tmp_path, MINIMAL + "[output]\nexposure = 200\n")
        assert (error.key, error.reason) == ("output.exposure", "must be <= 64")

    @pytest.mark.parametrize("emission", ["[1e6, 1e30, 1e300]", "[1e6, 1e30, 1]"])
    def test_emission_whose_products_overflow_float32(self, tmp_path, emission):
        error = self.load_error(tmp_path, MINIMAL.replace("diffuse = [1, 0, 0]", f"emission = {emission}"))
        assert error.key == "materials.red.emission"

    def test_light_colour_1e300(self, tmp_path):
        error = self.load_error(tmp_path, MINIMAL.replace("position = [0, 2, 2]",
                                                          "position = [0, 2, 2]\ndiffuse = [1e300, 1e300, 1e300]"))
        assert error.key == "lights[0].diffuse"

    def test_spectrum_intensity_beyond_the_colour_limit(self, tmp_path):
        text = MINIMAL.replace("[camera]", '[render]\nmode = "spectral"\n[camera]').replace(
            "diffuse = [1, 0, 0]", 'emission = {illuminant = "D65", intensity = 1e20}')
        error = self.load_error(tmp_path, text)
        assert error.key == "materials.red.emission" and "at most 1e+18" in error.reason

    def test_up_parallel_to_the_view_after_overrides(self, tmp_path):
        text = MINIMAL.replace("position = [0, 0, 5]", "position = [0, 5, 0]")
        error = self.load_error(tmp_path, text, {("render", "width"): 8})
        assert (error.source, error.key) == ("scene.toml (with command-line options)", "camera.up")
        assert error.reason.startswith("must not be parallel to the view direction (0.0, -1.0, 0.0)")

    @pytest.mark.parametrize("vertex", ["inf 0 0", "nan 0 0", "1e39 0 0"])
    def test_mesh_vertex_not_finite(self, tmp_path, vertex):
        (tmp_path / "m.obj").write_text(f"v {vertex}\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            error = self.load_error(tmp_path, MINIMAL + '[[objects]]\ntype = "mesh"\npath = "m.obj"\n'
                                    'material = "red"\n')
        assert not caught, [str(w.message) for w in caught]  # trimesh's RuntimeWarning stays inside
        assert error.key == "objects[1].vertices" and error.reason.startswith("1 of 3 vertices are NaN, infinite")

    def test_degenerate_camera(self, tmp_path):
        error = self.load_error(tmp_path, MINIMAL.replace("position = [0, 0, 5]",
                                                          "position = [0, 0, 0]\nlook_at = [0, 0, 1e-320]"))
        assert (error.key, error.value) == ("camera.look_at", (0.0, 0.0, 1e-320))

    def test_camera_position_1e300_names_the_position(self, tmp_path):
        error = self.load_error(tmp_path, MINIMAL.replace("position = [0, 0, 5]", "position = [0, 0, 1e300]"))
        assert error.key == "camera.position" and "float32" in error.reason

    @pytest.mark.parametrize("samples", ["[[780, 1], [360, 1]]", "[[360, 1], [360, 1], [830, 1]]"])
    def test_inline_spectrum_unsorted_or_repeated(self, tmp_path, samples):
        text = MINIMAL.replace("[camera]", '[render]\nmode = "spectral"\n[camera]').replace(
            "diffuse = [1, 0, 0]", f"diffuse = {{samples = {samples}}}")
        error = self.load_error(tmp_path, text)
        assert error.key == "materials.red.diffuse" and "wavelengths must increase" in error.reason

    def test_csv_spectrum_repeated_wavelength(self, tmp_path):
        (tmp_path / "s.csv").write_text("360,1\n500,1\n500,2\n830,1\n")
        text = MINIMAL.replace("[camera]", '[render]\nmode = "spectral"\n[camera]').replace(
            "diffuse = [1, 0, 0]", 'diffuse = {csv = "s.csv"}')
        error = self.load_error(tmp_path, text)
        assert error.key.startswith("materials.red.diffuse") and "wavelengths must increase" in str(error)

    def test_grid_step_too_fine(self, tmp_path):
        error = self.load_error(tmp_path, MINIMAL + "[render.spectral]\nstep = 1e-9\n")
        assert (error.key, error.value) == ("render.spectral.step", 1e-9)

    def test_override_inside_a_value_that_is_not_a_table(self, tmp_path):
        error = self.load_error(tmp_path, "render = [1]\n" + MINIMAL, {("render", "width"): 8})
        assert (error.key, error.value) == ("render", [1])

    def test_sha256_of_a_dict_ignores_key_order(self):
        one = {"camera": {"position": [0, 0, 5], "fov": 40}, "render": {"width": 8, "height": 4}}
        two = {"render": {"height": 4, "width": 8}, "camera": {"fov": 40, "position": [0, 0, 5]}}
        assert scene_from_dict(one).sha256 == scene_from_dict(two).sha256
        assert scene_from_dict(one).sha256 != scene_from_dict({**one, "render": {"width": 9, "height": 4}}).sha256

    @pytest.mark.parametrize("device", ["/dev/zero", "fifo.csv"])
    def test_csv_spectrum_that_is_not_a_regular_file(self, tmp_path, device):
        if device == "fifo.csv":
            os.mkfifo(tmp_path / device)
        elif not os.path.exists(device):
            pytest.skip(f"no {device}")
        text = MINIMAL.replace("[camera]", '[render]\nmode = "spectral"\n[camera]').replace(
            "diffuse = [1, 0, 0]", f'diffuse = {{csv = "{device}"}}')
        error = self.load_error(tmp_path, text)  # neither blocks nor reads until memory runs out
        assert error.key == "materials.red.diffuse" and "not a regular file" in error.reason


class TestSceneWithOutput:
    """scene_with_output: another [output] for a valid scene, the scene or the error scene_from_dict gives."""

    @staticmethod
    def documents(output):
        import tomllib

        base = tomllib.loads(DEFAULT_SCENE.read_text())
        first = dict(base, output={"name": "first", "exposure": -1})
        return first, dict(base, output=output)

    @pytest.mark.parametrize("output", [{"name": "b", "exposure": 1.5}, {"name": "b", "display": "aces"},
                                        {"name": "b", "png": {"bits": 16}, "exr": {"half": True}}, {}, None])
    def test_the_scene_scene_from_dict_reads(self, output):
        from pathlib import Path

        from phonglab.scene.load import scene_with_output

        first, other = self.documents(output)
        if output is None:
            del other["output"]
        provenance = {"label": "x", "sha256": "2" * 64, "source": Path("t.toml")}
        expected = scene_from_dict(other, folder=DEFAULT_SCENE.parent, **provenance)
        scene = scene_with_output(scene_from_dict(first, folder=DEFAULT_SCENE.parent), other, **provenance)
        assert (scene.output, scene.sha256, scene.source) == (expected.output, "2" * 64, Path("t.toml"))
        assert repr(scene) == repr(expected)
        assert scene_with_output(scene, other).sha256 == scene_from_dict(other, folder=DEFAULT_SCENE.parent).sha256

    @pytest.mark.parametrize("output", [{"name": "b", "png": {"bits": 12}}, {"name": "b", "exposure": "x"},
                                        {"name": "a/b"}, {"name": "b", "exr": {"compression": "lzw"}},
                                        {"name": "b", "exr": {"x": [[[[[[1]]]]]]}}, {"name": "b", "expsure": 1}])
    def test_a_bad_output_is_the_error_scene_from_dict_raises(self, output):
        from phonglab.scene.load import scene_with_output

        first, other = self.documents(output)
        with pytest.raises(SceneError) as full:
            scene_from_dict(other, label="jobs.toml: job 3", folder=DEFAULT_SCENE.parent)
        with pytest.raises(SceneError) as derived:
            scene_with_output(scene_from_dict(first, folder=DEFAULT_SCENE.parent), other, label="jobs.toml: job 3")
        assert (str(derived.value), derived.value.key) == (str(full.value), full.value.key)

"""Scenes with OBJ/MTL materials: each usemtl group shaded with its MTL material, overrides by name, errors."""

import numpy as np
import pytest

from phonglab.cli.main import main
from phonglab.errors import SceneError
from phonglab.render import render
from phonglab.scene.load import load_scene

# three quads in z = 0 side by side along x, one usemtl group each, sharing their edge vertices
QUADS = {"a": (-3.0, -1.0), "b": (-1.0, 1.0), "c": (1.0, 3.0)}
MTL = """# one material per illumination model
newmtl a
Ka 0.24725 0.1995 0.0745
Kd 0.75164 0.60648 0.22648
Ks 0.628281 0.555802 0.366065
Ns 51.2
illum 2

newmtl b
Ka 0.1 0.1 0.1
Kd 0.1 0.35 0.1
Ks 0.9 0.9 0.9
Ke 0.05 0 0.01
illum 1

newmtl c
Kd 0.3 0.6 0.9
illum 0
"""
# the Phong terms each illum selects (illum 1: no specular; illum 0: Kd as emission, nothing lit)
EXPLICIT = """
[materials.a]
ambient = [0.24725, 0.1995, 0.0745]
diffuse = [0.75164, 0.60648, 0.22648]
specular = [0.628281, 0.555802, 0.366065]
shininess = 51.2
emission = [0, 0, 0]

[materials.b]
ambient = [0.1, 0.1, 0.1]
diffuse = [0.1, 0.35, 0.1]
specular = [0, 0, 0]
emission = [0.05, 0, 0.01]
shininess = 0

[materials.c]
ambient = [0, 0, 0]
diffuse = [0, 0, 0]
specular = [0, 0, 0]
emission = [0.3, 0.6, 0.9]
"""
COMMON = """
[render]
width = 60
height = 20
samples = 2
mode = "{mode}"

[camera]
type = "orthographic"
position = [0.3, 0.2, 4]
look_at = [0.3, 0.2, 0]
height = 2.2

[[lights]]
type = "point"
position = [0.5, 1.5, 2.5]
specular = [1, 1, 1]

[[lights]]
type = "ambient"
colour = [0.3, 0.3, 0.3]
"""


def _quad(x0: float, x1: float, offset: int) -> str:
    corners = f"v {x0} -1 0\nv {x1} -1 0\nv {x1} 1 0\nv {x0} 1 0\n"
    return corners, f"f {offset + 1} {offset + 2} {offset + 3}\nf {offset + 1} {offset + 3} {offset + 4}\n"


def _write_mtl_scene(folder, mode="rgb", extra=""):
    """The quads as one OBJ with an MTL; returns the scene file."""
    vertices, faces = "", ""
    for index, (name, (x0, x1)) in enumerate(QUADS.items()):
        v, f = _quad(x0, x1, 4 * index)
        vertices += v
        faces += f"usemtl {name}\n{f}"
    (folder / "quads.mtl").write_text(MTL)
    (folder / "quads.obj").write_text(f"mtllib quads.mtl\n{vertices}{faces}")
    scene = folder / "mtl.toml"
    scene.write_text(COMMON.format(mode=mode) + extra + '\n[[objects]]\ntype = "mesh"\npath = "quads.obj"\n')
    return scene


def _write_explicit_scene(folder, mode="rgb", materials=EXPLICIT):
    """The same quads as three OBJ files without usemtl, each given its material in the scene."""
    objects = ""
    for name, (x0, x1) in QUADS.items():
        v, f = _quad(x0, x1, 0)
        (folder / f"{name}.obj").write_text(v + f)
        objects += f'\n[[objects]]\ntype = "mesh"\npath = "{name}.obj"\nmaterial = "{name}"\n'
    scene = folder / "explicit.toml"
    scene.write_text(COMMON.format(mode=mode) + materials + objects)
    return scene


def _column(x: float) -> int:
    """The pixel column of world x in COMMON's camera (60 columns over 6.6 world units, centred on 0.3)."""
    return int((x - 0.3 + 3.3) / 6.6 * 60)


class TestMtlScene:
    @pytest.mark.parametrize("mode", ["rgb", "spectral"])
    def test_each_group_renders_as_the_scene_with_explicit_materials(self, tmp_path, mode):
        (tmp_path / "m").mkdir()
        (tmp_path / "e").mkdir()
        with_mtl = render(load_scene(_write_mtl_scene(tmp_path / "m", mode)))
        explicit = render(load_scene(_write_explicit_scene(tmp_path / "e", mode)))
        np.testing.assert_allclose(with_mtl.rgb, explicit.rgb, rtol=0, atol=1e-6)
        np.testing.assert_array_equal(with_mtl.alpha, explicit.alpha)
        # each group has its own parameters: three different colours in the middle row
        row = with_mtl.rgb[10]
        centres = [row[_column((x0 + x1) / 2)] for x0, x1 in QUADS.values()]
        assert min(np.abs(p - q).max() for i, p in enumerate(centres) for q in centres[i + 1:]) > 0.05

    def test_illum_0_is_its_colour_unlit(self, tmp_path):
        result = render(load_scene(_write_mtl_scene(tmp_path)))
        np.testing.assert_allclose(result.rgb[5:15, _column(1.6):_column(2.7)], np.broadcast_to(
            [0.3, 0.6, 0.9], (10, _column(2.7) - _column(1.6), 3)), rtol=1e-6)

    def test_the_materials_are_read_at_full_precision(self, tmp_path):
        scene = load_scene(_write_mtl_scene(tmp_path))
        assert dict(scene.materials)["a"].diffuse == (0.75164, 0.60648, 0.22648)
        assert len(scene.objects) == 3  # one mesh per material

    def test_a_scene_table_overrides_the_mtl_material_of_its_name(self, tmp_path):
        override = '\n[materials.b]\npreset = "ruby"\n'
        (tmp_path / "m").mkdir()
        (tmp_path / "e").mkdir()
        with_mtl = render(load_scene(_write_mtl_scene(tmp_path / "m", extra=override)))
        materials = EXPLICIT.replace(EXPLICIT[EXPLICIT.index("[materials.b]"):EXPLICIT.index("[materials.c]")],
                                     override.strip() + "\n\n")
        explicit = render(load_scene(_write_explicit_scene(tmp_path / "e", materials=materials)))
        np.testing.assert_allclose(with_mtl.rgb, explicit.rgb, rtol=0, atol=1e-6)

    def test_faces_before_any_usemtl_take_the_objects_material(self, tmp_path):
        scene = _write_mtl_scene(tmp_path, extra="\n[materials.grey]\ndiffuse = [0.5, 0.5, 0.5]\n")
        obj = tmp_path / "quads.obj"
        obj.write_text(obj.read_text().replace("usemtl a\n", "", 1))
        with pytest.raises(SceneError, match=r"^mtl\.toml: objects\[0\]\.material: required key is missing \(faces"):
            load_scene(scene)
        scene.write_text(scene.read_text() + 'material = "grey"\n')
        ids = sorted(o.material_id for o in load_scene(scene).objects)
        assert [load_scene(scene).materials[i][0] for i in ids] == ["grey", "b", "c"]

    def test_two_meshes_share_a_material_name_only_if_it_is_the_same(self, tmp_path):
        scene = _write_mtl_scene(tmp_path)
        scene.write_text(scene.read_text() + '\n[[objects]]\ntype = "mesh"\npath = "other.obj"\n')
        (tmp_path / "other.obj").write_text("mtllib other.mtl\nv 0 0 1\nv 1 0 1\nv 0 1 1\nusemtl c\nf 1 2 3\n")
        (tmp_path / "other.mtl").write_text("newmtl c\nKd 0.3 0.6 0.9\nillum 0\n")
        assert len(load_scene(scene).materials) == 3
        (tmp_path / "other.mtl").write_text("newmtl c\nKd 0.3 0.6 0.8\nillum 0\n")
        with pytest.raises(SceneError, match=r"^other\.mtl:1: newmtl: differs from the material of this name at "
                                             r"quads\.mtl:16; a \[materials\.'c'\] table would replace both"):
            load_scene(scene)


class TestMtlErrorsOnTheCommandLine:
    @pytest.mark.parametrize(("change", "line"), [
        (lambda mtl: mtl.replace("Kd 0.1 0.35 0.1", "Kd 0.1 x 0.1"),
         "quads.mtl:11: Kd: expected finite numbers, got '0.1 x 0.1'"),
        (lambda mtl: mtl.replace("illum 1", "ilum 1"), "quads.mtl:14: ilum: unknown MTL statement, got '1'"),
        (lambda mtl: mtl.replace("Kd 0.3 0.6 0.9", "Kd 1e30 0 0"),
         "quads.mtl:17: Kd: must be at most 1e+18 in magnitude (a light's and a material's product must fit "
         "float32), got 1e+30"),
    ])
    def test_a_bad_mtl_is_one_line_naming_file_line_and_value(self, tmp_path, capsys, change, line):
        scene = _write_mtl_scene(tmp_path)
        mtl = tmp_path / "quads.mtl"
        mtl.write_text(change(mtl.read_text()))
        out = tmp_path / "out"
        assert main(["render", str(scene), "-o", str(out), "-q"]) == 2
        assert capsys.readouterr().err == f"phonglab: error: {line}\n"
        assert not out.exists()

    def test_a_missing_mtl_and_an_unknown_usemtl_name_the_obj_line(self, tmp_path, capsys):
        scene = _write_mtl_scene(tmp_path)
        obj = tmp_path / "quads.obj"
        obj.write_text(obj.read_text().replace("usemtl b", "usemtl zzz"))
        assert main(["render", str(scene), "-o", str(tmp_path / "out"), "-q"]) == 2
        assert capsys.readouterr().err == ("phonglab: error: quads.obj:17: usemtl: no such material in the OBJ's "
                                           "MTL files or the scene's [materials], got 'zzz'\n")
        (tmp_path / "quads.mtl").unlink()
        assert main(["render", str(scene), "-o", str(tmp_path / "out"), "-q"]) == 2
        assert capsys.readouterr().err == "phonglab: error: quads.obj:1: mtllib: no such MTL file, got 'quads.mtl'\n"

    def test_opengl_limits_apply_to_mtl_shininess(self, tmp_path, capsys):
        scene = _write_mtl_scene(tmp_path)
        scene.write_text(scene.read_text().replace('mode = "rgb"\n', 'mode = "rgb"\nmodel = "opengl"\n', 1))
        mtl = tmp_path / "quads.mtl"
        mtl.write_text(mtl.read_text().replace("Ns 51.2", "Ns 200"))
        assert main(["render", str(scene), "-o", str(tmp_path / "out"), "-q"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("phonglab: error: quads.mtl:6: Ns: ") and "128" in err and err.count("\n") == 1

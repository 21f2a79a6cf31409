"""phonglab.geometry.mtl: MTL files at full precision, illum mapping, errors with FILE:LINE; load_mesh_parts."""

import numpy as np
import pytest

from phonglab.errors import InputError
from phonglab.geometry.meshes import load_mesh, load_mesh_parts
from phonglab.geometry.mtl import MtlMaterial, obj_materials, read_mtl

GOLD = """# the GL gold material's numbers, which 8 bits cannot hold
newmtl gold
Ka 0.24725 0.1995 0.0745
Kd 0.75164 0.60648 0.22648
Ks 0.628281 0.555802 0.366065
Ns 51.2
illum 2
"""


def _mtl(tmp_path, text, name="m.mtl"):
    path = tmp_path / name
    path.write_text(text)
    return path


class TestReadMtl:
    def test_full_precision(self, tmp_path):
        gold = read_mtl(_mtl(tmp_path, GOLD))["gold"]
        assert gold.diffuse == (0.75164, 0.60648, 0.22648)
        assert gold.ambient == (0.24725, 0.1995, 0.0745)
        assert gold.specular == (0.628281, 0.555802, 0.366065)
        assert gold.shininess == 51.2

    def test_trimesh_would_round_to_8_bits(self, tmp_path):
        # why phonglab reads MTL itself: trimesh's parser keeps 0.75164 as 192/255
        import trimesh

        path = _mtl(tmp_path, GOLD)
        (tmp_path / "q.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl gold\nf 1 2 3\n")
        mesh = trimesh.load(tmp_path / "q.obj", process=False)
        assert mesh.visual.material.diffuse[0] == 192
        assert read_mtl(path)["gold"].diffuse[0] * 255 != pytest.approx(192, abs=0.1)

    def test_one_number_is_a_grey_and_left_out_terms_are_black(self, tmp_path):
        grey = read_mtl(_mtl(tmp_path, "newmtl grey\nKd 0.3\n"))["grey"]
        assert grey == MtlMaterial("grey", diffuse=(0.3, 0.3, 0.3))
        assert grey.ambient == grey.specular == grey.emission == (0.0, 0.0, 0.0)
        assert (grey.shininess, grey.illum) == (0.0, 2)

    def test_statements_are_case_insensitive_and_ignored_ones_accepted(self, tmp_path):
        text = "newmtl a\nkd 0.1 0.2 0.3\nKE 1 0 0\nd 0.5\nNi 1.45\nmap_Kd wood.png\nTr 0\n"
        a = read_mtl(_mtl(tmp_path, text))["a"]
        assert a == MtlMaterial("a", diffuse=(0.1, 0.2, 0.3), emission=(1.0, 0.0, 0.0))
        assert a.location("emission") == f"{tmp_path / 'm.mtl'}:3"

    @pytest.mark.parametrize(("illum", "expected"), [
        (0, {"ambient": (0, 0, 0), "diffuse": (0, 0, 0), "specular": (0, 0, 0), "emission": (0.5, 0.6, 0.7),
             "shininess": 0.0}),
        (1, {"ambient": (0.1, 0.2, 0.3), "diffuse": (0.4, 0.5, 0.6), "specular": (0, 0, 0),
             "emission": (0.1, 0.1, 0.1), "shininess": 0.0}),
        (2, {"ambient": (0.1, 0.2, 0.3), "diffuse": (0.4, 0.5, 0.6), "specular": (0.7, 0.8, 0.9),
             "emission": (0.1, 0.1, 0.1), "shininess": 20.0}),
    ])
    def test_illum_selects_the_terms(self, tmp_path, illum, expected):
        text = f"newmtl m\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nKe 0.1\nNs 20\nillum {illum}\n"
        terms = read_mtl(_mtl(tmp_path, text))["m"].terms()
        # illum 0: the colour (Kd) plus Ke as emission, nothing lit
        expected = dict(expected, emission=(0.5, 0.6, 0.7)) if illum == 0 else expected
        assert set(terms) == set(expected)
        for term, value in expected.items():
            np.testing.assert_allclose(terms[term], value, rtol=0, atol=1e-15, err_msg=term)

    def test_illum_beyond_a_local_model_renders_as_2_with_one_warning(self, tmp_path):
        text = "newmtl glass\nKd 0.2\nKs 0.9\nNs 90\nillum 4\n"
        path = _mtl(tmp_path, text)
        with pytest.warns(UserWarning) as caught:
            glass = read_mtl(path)["glass"]
        assert len(caught) == 1
        assert str(caught[0].message).startswith(f"{path}:5: illum 4 (glass) is rendered as illum 2")
        assert glass.terms() == MtlMaterial("x", diffuse=(0.2,) * 3, specular=(0.9,) * 3, shininess=90.0).terms()

    @pytest.mark.parametrize(("text", "line"), [
        ("newmtl a\nKd 0.5 x 0.5\n", "m.mtl:2: Kd: expected finite numbers, got '0.5 x 0.5'"),
        ("newmtl a\nKd 0.5 0.5\n", "m.mtl:2: Kd: expected 1 or 3 numbers, got '0.5 0.5'"),
        ("newmtl a\nKs nan 0 0\n", "m.mtl:2: Ks: expected finite numbers, got 'nan 0 0'"),
        ("newmtl a\n\nNs -1\n", "m.mtl:3: Ns: expected one number >= 0, got '-1'"),
        ("newmtl a\nillum 11\n", "m.mtl:2: illum: expected an illumination model 0 to 10, got '11'"),
        ("newmtl a\nillum 2.5\n", "m.mtl:2: illum: expected an illumination model 0 to 10, got '2.5'"),
        ("newmtl a\nKd spectral x.rfl\n", "m.mtl:2: Kd: 'Kd spectral' is not supported: give linear RGB numbers, "
                                          "got 'spectral x.rfl'"),
        ("newmtl a\nKdd 1 1 1\n", "m.mtl:2: Kdd: unknown MTL statement, got '1 1 1'"),
        ("Kd 1 1 1\n", "m.mtl:1: Kd: statement before the first newmtl"),
        ("newmtl a\nnewmtl a\n", "m.mtl:2: newmtl: material defined twice in this file, got 'a'"),
    ])
    def test_errors_name_file_line_statement_and_value(self, tmp_path, text, line):
        with pytest.raises(InputError) as caught:
            read_mtl(_mtl(tmp_path, text), "m.mtl")
        assert str(caught.value) == line

    def test_missing_and_unreadable_files(self, tmp_path):
        with pytest.raises(InputError, match=r"^gone\.mtl: "):
            read_mtl(tmp_path / "gone.mtl", "gone.mtl")
        (tmp_path / "bin.mtl").write_bytes(b"newmtl \xff\n")
        with pytest.raises(InputError, match=r"^bin\.mtl: not a UTF-8 text file$"):
            read_mtl(tmp_path / "bin.mtl", "bin.mtl")


class TestObjMaterials:
    def test_libraries_and_uses_with_lines(self):
        text = "# c\nmtllib a.mtl b.mtl\nv 0 0 0\nusemtl red  # comment\nf 1 1 1\nusemtl two words\n"
        statements = obj_materials(text)
        assert statements.libraries == (("a.mtl", 2), ("b.mtl", 2))
        assert statements.uses == (("red", 4), ("two words", 6))

    def test_missing_library_names_the_obj_line(self, tmp_path):
        statements = obj_materials("\nmtllib gone.mtl\n")
        with pytest.raises(InputError) as caught:
            statements.read_libraries(tmp_path, "meshes/x.obj")
        assert str(caught.value) == "meshes/x.obj:2: mtllib: no such MTL file, got 'gone.mtl'"

    def test_a_name_two_libraries_define_is_refused(self, tmp_path):
        _mtl(tmp_path, "newmtl a\nKd 1\n", "one.mtl")
        _mtl(tmp_path, "newmtl b\n\nnewmtl a\nKd 1\n", "two.mtl")
        with pytest.raises(InputError, match=r"^x\.obj:1: mtllib: material 'a' is defined by one\.mtl:1 too, "
                                             r"got 'two\.mtl'$"):
            obj_materials("mtllib one.mtl two.mtl\n").read_libraries(tmp_path, "x.obj")


# three quads in the plane z = 0 along x, each its own usemtl group (the middle one before any usemtl),
# every vertex shared with its neighbour; normals tilted in the file so their survival is visible
THREE = """mtllib three.mtl
v -3 -1 0
v -1 -1 0
v -1 1 0
v -3 1 0
v 1 -1 0
v 1 1 0
v 3 -1 0
v 3 1 0
vn 0.6 0 0.8
usemtl left
f 1//1 2//1 3//1
f 1//1 3//1 4//1
usemtl right
f 5//1 7//1 8//1
f 5//1 8//1 6//1
usemtl left
f 2//1 5//1 6//1
"""


class TestLoadMeshParts:
    def test_one_mesh_per_material_with_the_file_normals(self, tmp_path):
        path = tmp_path / "three.obj"
        path.write_text(THREE)
        left, right = load_mesh_parts(path, {"left": 4, "right": 7})
        assert (left.material_id, right.material_id) == (4, 7)
        assert (len(left.faces), len(right.faces)) == (3, 2)
        np.testing.assert_allclose(left.vertex_normals, np.tile([0.6, 0.0, 0.8], (len(left.vertices), 1)))
        # the parts hold exactly the triangles of the whole mesh
        whole = load_mesh(path)
        corners = {tuple(map(tuple, whole.vertices[f])) for f in whole.faces}
        assert {tuple(map(tuple, p.vertices[f])) for p in (left, right) for f in p.faces} == corners

    def test_faces_before_the_first_usemtl_take_material_id(self, tmp_path):
        path = tmp_path / "pre.obj"
        path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nusemtl a\nf 2 4 3\n")
        first, second = load_mesh_parts(path, {"a": 3}, material_id=1)
        assert (first.material_id, second.material_id) == (1, 3)

    def test_smooth_normals_are_those_of_the_whole_mesh(self, tmp_path):
        # a roof of two faces, one material each: the ridge's normal is the average over both, (0, 0, 1)
        path = tmp_path / "roof.obj"
        path.write_text("v -1 0 0\nv 0 -1 1\nv 0 1 1\nv 1 0 0\nusemtl a\nf 1 2 3\nusemtl b\nf 2 4 3\n")
        parts = load_mesh_parts(path, {"a": 0, "b": 1})
        for part in parts:
            ridge = np.isclose(part.vertices[:, 2], 1.0)
            np.testing.assert_allclose(part.vertex_normals[ridge], [[0.0, 0.0, 1.0]] * 2, atol=1e-12)

    def test_a_usemtl_without_a_material_is_refused(self, tmp_path):
        path = tmp_path / "three.obj"
        path.write_text(THREE)
        with pytest.raises(ValueError, match="usemtl 'right' names no material"):
            load_mesh_parts(path, {"left": 0})

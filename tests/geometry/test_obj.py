"""phonglab.geometry.obj: the plain-OBJ reader gives trimesh's arrays, and declines every other file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from phonglab.geometry.meshes import load_mesh
from phonglab.geometry.obj import read_plain_obj

TEAPOT = Path(__file__).resolve().parents[2] / "src" / "phonglab" / "data" / "meshes" / "teapot.obj"

# one quad as two triangles, normals of lengths 2, 1, 1 and 0.5 (kept as written), vertex order not face order
PLAIN = """# a comment

v 0 0 0
v 1.5 0 0
v 0 1e-3 0
v 1.5 1 -.25
vn 0 0 2
vn 0 0 1
vn 0 0.6 0.8
vn 0.5 0 0
f 4//4 2//2 3//3
f 3//3 2//2 1//1
"""


def _trimesh_arrays(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    mesh = trimesh.load(path, process=False)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces), np.asarray(mesh.vertex_normals)


@pytest.mark.parametrize("text", [None, PLAIN, PLAIN.replace("\n", "\r\n")], ids=["teapot", "plain", "crlf"])
def test_plain_obj_is_read_as_trimesh_reads_it(tmp_path, text):
    path = TEAPOT if text is None else tmp_path / "plain.obj"
    if text is not None:
        path.write_text(text, newline="")
    read = read_plain_obj(path)
    assert read is not None
    for ours, theirs in zip(read, _trimesh_arrays(path), strict=True):
        assert ours.dtype == theirs.dtype
        np.testing.assert_array_equal(ours, theirs)


def test_load_mesh_of_a_plain_obj_equals_the_trimesh_path(tmp_path):
    """The same file with a statement the fast path declines (an object name) goes through trimesh."""
    named = tmp_path / "named.obj"
    named.write_text("o teapot\n" + TEAPOT.read_text())
    assert read_plain_obj(named) is None
    fast, slow = load_mesh(TEAPOT, material_id=2), load_mesh(named, material_id=2)
    for field in ("vertices", "faces", "vertex_normals"):
        np.testing.assert_array_equal(getattr(fast, field), getattr(slow, field))
    assert (fast.material_id, fast.smooth) == (slow.material_id, slow.smooth) == (2, True)


@pytest.mark.parametrize("change", [
    ("f 4//4 2//2 3//3", "f 4//4 2//2 3//3 1//1"),  # a polygon
    ("f 4//4 2//2 3//3", "f 4/1/4 2/1/2 3/1/3"),  # texture coordinates
    ("f 4//4 2//2 3//3", "f 4//3 2//2 3//3"),  # a normal index of its own
    ("f 4//4 2//2 3//3", "f -1//-1 2//2 3//3"),  # relative indices
    ("f 4//4 2//2 3//3", "f 4 2 3"),  # no normal index
    ("f 4//4 2//2 3//3", "f 5//5 2//2 3//3"),  # beyond the vertices
    ("f 4//4 2//2 3//3", "f 3//3 2//2 3//3"),  # vertex 4 unused (trimesh drops it)
    ("vn 0.5 0 0\n", ""),  # fewer normals than vertices
    ("v 1.5 0 0", "v nan 0 0"),
    ("v 1.5 0 0", "v 1e400 0 0"),
    ("v 1.5 0 0", "v 1_5 0 0"),
    ("v 1.5 0 0", "v 1.5 0 0 1"),  # a w (or a colour)
    ("v 1.5 0 0", "v 1.5 0 1e"),  # an exponent without digits
    ("f 4//4 2//2 3//3", "f 4//4 2//2 3//33"),  # the normal index a prefix of another
    ("# a comment", "usemtl red"),
    ("# a comment", "s 1"),
    ("# a comment", "vt 0 0"),
    ("# a comment", "# caf\u00e9"),  # not ASCII
])
def test_other_obj_files_are_declined(tmp_path, change):
    path = tmp_path / "other.obj"
    old, new = change
    assert old in PLAIN
    path.write_text(PLAIN.replace(old, new, 1), encoding="utf-8")
    assert read_plain_obj(path) is None


def test_a_file_without_faces_is_declined(tmp_path):
    path = tmp_path / "points.obj"
    path.write_text("v 0 0 0\nvn 0 0 1\n")
    assert read_plain_obj(path) is None

"""phonglab.geometry.meshes: each mesh file is read once per process, and again once it has changed."""

from __future__ import annotations

import os
from collections import OrderedDict
from pathlib import Path

import numpy as np
import pytest

import phonglab.geometry.meshes as meshes
from phonglab.geometry.meshes import load_mesh, load_mesh_parts, mesh_materials

DATA = Path(__file__).resolve().parents[2] / "src" / "phonglab" / "data" / "meshes"
TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\nf 1//1 2//2 3//3\n"


@pytest.fixture
def reads(monkeypatch) -> list[object]:
    """An empty cache, and what is parsed from now on: each OBJ file's path (its geometry, or the plain reader
    declining it) and ``"statements"`` for each text searched for ``mtllib``/``usemtl``."""
    monkeypatch.setattr(meshes, "_CACHE", OrderedDict())
    parsed: list[object] = []
    for name in ("read_plain_obj", "obj_materials"):
        real = getattr(meshes, name)

        def counting(source, _real=real, _name=name):
            parsed.append(source if _name == "read_plain_obj" else "statements")
            return _real(source)

        monkeypatch.setattr(meshes, name, counting)
    return parsed


def _arrays(mesh) -> tuple[np.ndarray, ...]:
    return mesh.vertices, mesh.faces, mesh.vertex_normals


def test_a_file_loaded_twice_is_parsed_once_and_gives_equal_meshes(reads):
    first = load_mesh(DATA / "teapot.obj", material_id=1)
    second = load_mesh(DATA / ".." / "meshes" / "teapot.obj", material_id=2)  # the same file, another spelling
    assert reads == [DATA / "teapot.obj"]
    for a, b in zip(_arrays(first), _arrays(second), strict=True):
        np.testing.assert_array_equal(a, b)
    assert (first.material_id, second.material_id) == (1, 2)


def test_a_changed_file_is_read_again(tmp_path, reads):
    path = tmp_path / "triangle.obj"
    path.write_text(TRIANGLE)
    before = load_mesh(path)
    path.write_text(TRIANGLE.replace("v 1 0 0", "v 2 0 0"))
    status = path.stat()
    os.utime(path, ns=(status.st_atime_ns, status.st_mtime_ns + 1))  # even within the clock's resolution
    after = load_mesh(path)
    assert len(reads) == 2
    assert before.vertices[1, 0] == 1.0 and after.vertices[1, 0] == 2.0


def test_what_is_kept_is_read_only(reads):
    vertices, faces, normals, groups = meshes._read_mesh(DATA / "teapot.obj", named=False)
    assert not any(array.flags.writeable for array in (vertices, faces, normals))
    assert groups == ((None, len(faces)),)


def test_an_obj_with_usemtl_groups_is_parsed_once_for_its_statements_and_once_for_its_parts(reads):
    path = DATA / "mtl_example.obj"
    statements = mesh_materials(path)
    assert mesh_materials(path) is statements and statements.uses
    ids = {name: index for index, (name, _) in enumerate(statements.uses)}
    first, second = (load_mesh_parts(path, ids) for _ in range(2))
    assert [p.material_id for p in first] == [p.material_id for p in second] == sorted(set(ids.values()))
    for a, b in zip(first, second, strict=True):
        for x, y in zip(_arrays(a), _arrays(b), strict=True):
            np.testing.assert_array_equal(x, y)
    assert reads == ["statements", path]  # the plain reader declines it: trimesh reads it, with the statements kept


def test_the_cache_keeps_at_most_its_bytes_least_recently_used_first(tmp_path, reads, monkeypatch):
    paths = [tmp_path / f"{name}.obj" for name in "abc"]
    for path in paths:
        path.write_text(TRIANGLE)
    size = sum(array.nbytes for array in meshes._parse_mesh(paths[0], named=False)[:3])  # not kept
    monkeypatch.setattr(meshes, "_CACHE_BYTES", 2 * size)
    reads.clear()
    for path in (*paths, paths[2], paths[1], paths[0]):  # c and b kept; a read again
        load_mesh(path)
    assert reads == [paths[0], paths[1], paths[2], paths[0]]

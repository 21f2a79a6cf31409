"""Mesh files: a triangle mesh read from disk as one `Mesh`, or as one `Mesh` per OBJ material group.

trimesh reads the geometry (``v``/``vn``/``f`` at full precision; a plain OBJ like the teapot through the faster
`phonglab.geometry.obj.read_plain_obj`); the materials an OBJ names come from phonglab's own MTL reader
(`phonglab.geometry.mtl`), never from trimesh (it rounds colours to 8 bits). Normals stored in the file are kept,
per face group.

Each file is read once per process: what `load_mesh`, `load_mesh_parts` and `mesh_materials` read from it is
kept (read-only) under the file's identity (resolved path, device, inode, size, modification and change times
in nanoseconds), so a batch or a script that loads one scene many times parses its meshes once, and a file
changed since is read again (`_cached`).
"""

from __future__ import annotations

import io
import os
import warnings
from collections import OrderedDict
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from ..errors import InputError
from ..io.files import read_limited
from .mtl import ObjMaterials, obj_materials
from .obj import read_plain_obj
from .objects import _LARGEST_MERGED, MAX_MESH_BYTES, Mesh, MeshFile, Transform

__all__ = ["load_mesh", "load_mesh_parts", "mesh_materials"]

_T = TypeVar("_T")

_CACHE_BYTES = 2**28
"""The most bytes of arrays `_cached` keeps (256 MiB; the least recently used files go first)."""
_CACHE: OrderedDict[tuple[Any, ...], tuple[Any, int]] = OrderedDict()


def _identity(path: Path) -> tuple[Any, ...]:
    """What tells one version of the file ``path`` from another: resolved path, device, inode, size, times (ns)."""
    status = path.stat()
    return (str(path.resolve()), status.st_dev, status.st_ino, status.st_size, status.st_mtime_ns,
            status.st_ctime_ns)


def _cached(path: Path, what: str, read: Callable[[], tuple[_T, int]]) -> _T:
    """The value ``read()`` returns for the file ``path``, read once per version of the file (module docstring).

    ``read()`` returns the value and how many bytes of arrays it holds; ``what`` names the kind of value (two
    kinds of one file are kept apart). The value must not be changed by its users (arrays in it are marked
    read-only). A value larger than `_CACHE_BYTES` is not kept, nor an error ``read()`` raises.
    """
    key = (what, *_identity(path))
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key][0]
    value, size = read()
    _CACHE[key] = (value, size)
    while sum(size for _, size in _CACHE.values()) > _CACHE_BYTES:
        _CACHE.popitem(last=False)
    return value


def _read_only(*arrays: np.ndarray | None) -> int:
    """Mark ``arrays`` (None skipped) read-only; returns their size in bytes."""
    for array in arrays:
        if array is not None:
            array.setflags(write=False)
    return sum(array.nbytes for array in arrays if array is not None)


def mesh_materials(path: str | os.PathLike[str]) -> ObjMaterials:
    """The ``mtllib`` and ``usemtl`` statements of the OBJ file ``path`` (`phonglab.geometry.mtl.obj_materials`).

    Raises
    ------
    ValueError
        If the file is not a regular file or is larger than `MAX_MESH_BYTES` (the message names the path).
    """
    path = Path(path)

    def read() -> tuple[ObjMaterials, int]:
        text = read_limited(path, "mesh", ValueError, limit=MAX_MESH_BYTES)
        return obj_materials(text.decode("utf-8", errors="replace")), 0

    return _cached(path, "materials", read)


def _material_name(geometry) -> str | None:
    """The ``usemtl`` name trimesh gave a geometry's material, or ``None``."""
    return getattr(getattr(geometry.visual, "material", None), "name", None)


def _joined(scene):
    """One ``trimesh.Trimesh`` of every triangle mesh in ``scene``, placed by the scene graph.

    trimesh loads an OBJ with several ``usemtl`` groups as a scene of one mesh per group, and its own
    concatenation (``force="mesh"``) drops the normals read from the file. Here each group's file normals
    are kept (taken through the inverse transpose of its placement) when every group has them.

    Returns
    -------
    mesh : trimesh.Trimesh
    groups : list of (str or None, int)
        Each geometry's material name (`_material_name`) and face count, in the faces' order.
    """
    import trimesh

    vertices, faces, normals, groups = [], [], [], []
    for node in scene.graph.nodes_geometry:
        matrix, name = scene.graph[node]
        geometry = scene.geometry[name]
        if not isinstance(geometry, trimesh.Trimesh):
            continue
        linear, offset = matrix[:3, :3], matrix[:3, 3]
        faces.append(np.asarray(geometry.faces) + sum(len(v) for v in vertices))
        vertices.append(np.asarray(geometry.vertices) @ linear.T + offset)
        groups.append((_material_name(geometry), len(geometry.faces)))
        if "vertex_normals" in geometry._cache:  # normals read from the file (see load_mesh)
            normals.append(np.asarray(geometry.vertex_normals) @ np.linalg.inv(linear))
    if not vertices:
        return trimesh.Trimesh(), groups
    kept = np.concatenate(normals) if len(normals) == len(vertices) else None
    return (trimesh.Trimesh(np.concatenate(vertices), np.concatenate(faces), vertex_normals=kept, process=False),
            groups)


class _UsemtlNames:
    """A trimesh resolver that answers every ``mtllib`` with one empty material per ``usemtl`` name.

    trimesh then names each face group by its ``usemtl`` (``visual.material.name``) and reads no MTL file
    itself (it would round the colours to 8 bits); phonglab reads them with `phonglab.geometry.mtl`.
    """

    file_name = None

    def __init__(self, names: Iterable[str]) -> None:
        self._text = "".join(f"newmtl {name}\n" for name in names).encode()

    def get(self, name: str) -> bytes:
        return self._text

    __getitem__ = get


def _read_obj(path: Path):
    """The OBJ at ``path`` read by trimesh, its face groups named by their ``usemtl``."""
    import trimesh

    text = read_limited(path, "mesh", ValueError, limit=MAX_MESH_BYTES)
    names = {name for name, _ in mesh_materials(path).uses}
    # trimesh reads the first `mtllib` only, and only if there is one: this one answers every name
    named = b"mtllib phonglab-usemtl-names.mtl\n" + text
    return trimesh.load(io.BytesIO(named), file_type="obj", resolver=_UsemtlNames(names), process=False)


def _group_ids(groups: list[tuple[str | None, int]], materials: Mapping[str, int], default: int | None,
               path: Path) -> np.ndarray:
    """Each face's material id from its group's ``usemtl`` name (no name: ``default``), (F,) int32."""
    ids = []
    for name, count in groups:
        if name is not None and name not in materials:
            raise ValueError(f"{path}: usemtl {name!r} names no material")
        if name is None and default is None:
            raise InputError("required: faces come before the first usemtl", key="material_id")
        ids.append(np.full(count, default if name is None else materials[name], dtype=np.int32))
    return np.concatenate(ids) if ids else np.zeros(0, np.int32)


def _read_mesh(path: Path, named: bool):
    """``(vertices, faces, file normals or None, groups)`` of a mesh file (see `load_mesh`), read-only.

    ``groups`` lists ``(usemtl name or None, face count)`` in the faces' order; with ``named`` an OBJ's
    groups carry their ``usemtl`` names, else none has a name. Read once per version of the file (`_cached`).
    """
    if not path.is_file():
        raise ValueError(f"{path}: mesh file does not exist")

    def read():
        vertices, faces, normals, groups = _parse_mesh(path, named)
        return (vertices, faces, normals, tuple(groups)), _read_only(vertices, faces, normals)

    return _cached(path, f"mesh named={named}", read)


def _parse_mesh(path: Path, named: bool):
    """`_read_mesh`'s value, read from the file."""
    plain = read_plain_obj(path) if path.suffix.lower() == ".obj" else None
    if plain is not None:  # phonglab's own meshes, without trimesh (its import costs more than a small render)
        vertices, faces, normals = plain
        return vertices, faces, normals, [(None, len(faces))]
    import trimesh

    named = named and path.suffix.lower() == ".obj"
    try:
        # trimesh's numpy warnings on NaN/inf coordinates would reach stderr; Mesh reports those vertices
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            loaded = _read_obj(path) if named else trimesh.load(path, process=False)
            groups = []
            if isinstance(loaded, trimesh.Scene):  # one geometry per OBJ `usemtl` group, or a glTF scene
                loaded, groups = _joined(loaded)
            elif isinstance(loaded, trimesh.Trimesh):
                groups = [(_material_name(loaded), len(loaded.faces))]
    except Exception as error:  # trimesh raises many types for unreadable input
        raise ValueError(f"{path}: cannot read a mesh ({error})") from error
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ValueError(f"{path}: file holds no triangles")
    if not named:
        groups = [(None, len(loaded.faces))]
    # normals read from the file live in the mesh cache; computed ones would appear
    # only after access, so look before touching ``vertex_normals``
    normals = None
    if "vertex_normals" in loaded._cache:
        normals = np.asarray(loaded.vertex_normals)
    elif np.all(np.abs(loaded.vertices) < _LARGEST_MERGED):  # else unmerged (Mesh names NaN/inf vertices)
        loaded.merge_vertices()
    return np.asarray(loaded.vertices), np.asarray(loaded.faces), normals, groups


def load_mesh(
    path: str | os.PathLike,
    smooth: bool = True,
    *,
    material_id: int = 0,
    back_material_id: int = -1,
    transform: Transform | None = None,
) -> Mesh:
    """Read a triangle mesh (OBJ, PLY, STL, or anything else trimesh reads), all of it of one material.

    Vertex normals stored in the file are kept (per ``usemtl`` group in an OBJ); otherwise coincident
    vertices are merged (STL stores unshared triangles) and area-weighted normals computed.
    `load_mesh_parts` gives each of an OBJ's ``usemtl`` groups its own material.

    Parameters
    ----------
    path : str or os.PathLike
        Mesh file.
    smooth : bool
        See :class:`Mesh`.
    material_id, back_material_id : int
        See :class:`Mesh`.
    transform : Transform, optional
        ``world_from_object`` placement; identity by default.

    Raises
    ------
    ValueError
        If the file does not exist, cannot be read, or holds no triangles; the message names the path.
    """
    vertices, faces, normals, _ = _read_mesh(Path(path), named=False)
    return Mesh(vertices, faces, normals, smooth=smooth, material_id=material_id,
                back_material_id=back_material_id, transform=Transform() if transform is None else transform,
                origin=MeshFile(Path(path), material_id))


def load_mesh_parts(
    path: str | os.PathLike,
    materials: Mapping[str, int],
    smooth: bool = True,
    *,
    material_id: int | None = 0,
    back_material_id: int = -1,
    transform: Transform | None = None,
) -> tuple[Mesh, ...]:
    """Read a triangle mesh as one `Mesh` per material: an OBJ's ``usemtl`` groups each get theirs.

    The vertex normals are those `load_mesh` gives the whole mesh (the file's, or area-weighted over all
    groups, so a smooth surface stays smooth across a material boundary); each part keeps the vertices its
    faces use.

    Parameters
    ----------
    path : str or os.PathLike
        Mesh file; only an OBJ names groups.
    materials : mapping of str to int
        ``usemtl`` name → material id; every name the file uses must be a key. (The MTL files themselves
        are read by `phonglab.geometry.mtl`.)
    smooth, back_material_id, transform
        As `load_mesh`'s, for every part.
    material_id : int or None
        The material of faces before the first ``usemtl``; ``None`` where there must be none.

    Returns
    -------
    tuple of Mesh
        One per material id, in increasing order of id.

    Raises
    ------
    ValueError
        As `load_mesh`, or for a ``usemtl`` name ``materials`` lacks.
    InputError
        Keyed ``material_id``, for faces before the first ``usemtl`` where ``material_id`` is ``None``.
    """
    path = Path(path)
    vertices, faces, normals, groups = _read_mesh(path, named=True)
    ids = _group_ids(groups, materials, material_id, path)
    whole = Mesh(vertices, faces, normals)
    origin = MeshFile(path, material_id)
    parts = []
    for part_id in np.unique(ids).tolist():
        used, corners = np.unique(whole.faces[ids == part_id], return_inverse=True)
        parts.append(Mesh(whole.vertices[used], corners.reshape(-1, 3), whole.vertex_normals[used], smooth=smooth,
                          material_id=part_id, back_material_id=back_material_id,
                          transform=Transform() if transform is None else transform, origin=origin))
    return tuple(parts)


# --------------------------------------------------------------------------------------
# Tessellation of the triangle-traced objects (object space)

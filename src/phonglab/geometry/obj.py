"""A fast reader for the plainest Wavefront OBJ files, so that loading phonglab's own meshes skips trimesh.

Importing trimesh costs 0.15–0.65 s (it pulls in scipy), more than a small render. `read_plain_obj` reads,
in a few milliseconds, an OBJ made only of ``v x y z``, ``vn x y z`` and triangle ``f a//a b//b c//c``
lines (comments and blank lines aside) with one normal per vertex, every vertex used: the files
``scripts/make_teapot.py`` writes. It gives the arrays trimesh gives for such a file (``trimesh.load(path,
process=False)``: the same values in the same order) and declines (returns None) any other file, which
`phonglab.geometry.meshes.load_mesh` then hands to trimesh as before.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

__all__ = ["read_plain_obj"]

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
"""A plain decimal number (no underscores, hex, inf or nan: files with those go to trimesh)."""

_CORNER = re.compile(r"([1-9]\d*)//\1")
"""A face corner whose vertex and normal index are the same positive index."""


def read_plain_obj(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Read a plain OBJ file (see the module docstring), or decline it.

    Parameters
    ----------
    path
        The file (a regular file: `load_mesh` checks that).

    Returns
    -------
    tuple of numpy.ndarray, or None
        ``(vertices, faces, normals)``: (V, 3) float64 positions, (F, 3) int64 zero-based vertex indices and
        (V, 3) float64 vertex normals as the file states them (not normalised); None for a file that is not
        that plain (other statements, polygons, separate normal indices, unused vertices, unreadable text).
    """
    try:
        text = path.read_text(encoding="ascii")
    except (OSError, UnicodeDecodeError):
        return None
    rows: dict[str, list[list[str]]] = {"v": [], "vn": [], "f": []}
    for line in text.splitlines():
        fields = line.split()
        if not fields or fields[0].startswith("#"):
            continue
        kind = rows.get(fields[0])
        if kind is None or len(fields) != 4:
            return None
        kind.append(fields[1:])
    vertices, normals = rows["v"], rows["vn"]
    if not rows["f"] or len(normals) != len(vertices):
        return None
    if not all(_NUMBER.fullmatch(number) for row in (*vertices, *normals) for number in row):
        return None
    corners = [_CORNER.fullmatch(corner) for face in rows["f"] for corner in face]
    if not all(corners):
        return None
    faces = np.array([int(match[1]) for match in corners if match], dtype=np.int64).reshape(-1, 3) - 1
    if faces.max() >= len(vertices) or len(np.unique(faces)) != len(vertices):  # trimesh drops unused ones
        return None
    positions, directions = np.array(vertices, dtype=np.float64), np.array(normals, dtype=np.float64)
    if not (np.isfinite(positions).all() and np.isfinite(directions).all()):  # 1e400: trimesh's and Mesh's errors
        return None
    return positions, faces, directions

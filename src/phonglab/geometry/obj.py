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

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
"""A plain decimal number (no underscores, hex, inf or nan: files with those go to trimesh)."""

_NUMBERS = re.compile(rf"(?:(?>{_NUMBER}) )++")
"""Plain numbers, each followed by one space (the fields of many lines at once: one match, not one per number;
possessive, so that a file that fails is not searched again for other ways to split its numbers)."""

_CORNERS = re.compile(r"(?:([1-9]\d*)//\1 )++")
"""Face corners whose vertex and normal index are the same positive index, each followed by one space."""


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
    fields_of: dict[str, list[str]] = {"v": [], "vn": [], "f": []}  # each kind's fields, in file order
    for line in text.splitlines():
        fields = line.split()
        if len(fields) == 4 and (kind := fields_of.get(fields[0])) is not None:
            kind += fields[1:]
        elif fields and fields[0][0] != "#":  # another statement, or a v, vn or f of other than 3 fields
            return None
    numbers, corners = fields_of["v"] + fields_of["vn"], fields_of["f"]
    count = len(fields_of["v"]) // 3
    if not corners or len(fields_of["vn"]) != 3 * count or not count:
        return None
    if not (_NUMBERS.fullmatch(" ".join(numbers) + " ") and _CORNERS.fullmatch(" ".join(corners) + " ")):
        return None
    indices = " ".join(corners).replace("//", " ").split()[::2]  # each corner's vertex index (= its normal's)
    faces = np.array(list(map(int, indices)), dtype=np.int64).reshape(-1, 3) - 1
    if faces.max() >= count or len(np.unique(faces)) != count:  # trimesh drops unused ones
        return None
    values = np.array(list(map(float, numbers)), dtype=np.float64).reshape(2, count, 3)
    if not np.isfinite(values).all():  # 1e400: trimesh's and Mesh's errors
        return None
    positions, directions = values
    return positions, faces, directions

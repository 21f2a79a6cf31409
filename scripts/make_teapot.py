"""Build ``src/phonglab/data/meshes/teapot.obj`` from Newell's Utah teapot Bezier patches.

The data (scripts/newell_teapot.txt) are the classic 32 bicubic patches over 306 control points (Martin Newell,
1975, public domain; the last four patches close the bottom, as in the widely copied
data set). Each patch is evaluated on a regular ``(n + 1) x (n + 1)`` grid of its
parameters, coincident vertices along patch seams are welded, triangles collapsed at
the lid knob and bottom centre are dropped, and the smooth vertex normals are the
normalised sums of the exact surface normals of every patch meeting at a vertex (falling
back to area-weighted face normals where a patch degenerates to a point).

The model is converted to a y-up frame (x, z, -y in Newell's z-up coordinates), so it
stands on the plane y = 0 with its spout towards +x; its height is 3.15 units.

Usage: ``python scripts/make_teapot.py [--divisions 8] [--output PATH]``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np

DATA = Path(__file__).with_name("newell_teapot.txt")
"""The patches and control points, as text (see the file's header)."""

DEFAULT_OUTPUT = Path(__file__).resolve().parents[1] / "src" / "phonglab" / "data" / "meshes" / "teapot.obj"


def _section(name: str) -> list[str]:
    """The lines of section ``[name]`` of `DATA`."""
    sections: dict[str, list[str]] = {}
    current: list[str] = []
    for line in DATA.read_text(encoding="utf-8").splitlines():
        if line.startswith("["):
            current = sections.setdefault(line.strip("[]"), [])
        elif line.strip() and not line.startswith("#"):
            current.append(line)
    return sections[name]


def control_points() -> np.ndarray:
    """The 306 control points in Newell's z-up frame, shape (306, 3)."""
    points = [[float(c) for c in item.split()] for line in _section("vertices") for item in line.split("|")]
    array = np.array(points)
    assert array.shape == (306, 3), array.shape
    return array


def patches() -> np.ndarray:
    """Zero-based control point indices of the 32 patches, shape (32, 4, 4)."""
    indices = np.array([[int(i) for i in line.split()] for line in _section("patches")])
    assert indices.shape == (32, 16), indices.shape
    return indices.reshape(32, 4, 4) - 1


def bernstein(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Bernstein basis and its derivative at ``t``, each of shape (len(t), 4)."""
    s = 1.0 - t
    basis = np.stack([s**3, 3 * t * s**2, 3 * t**2 * s, t**3], axis=-1)
    derivative = np.stack([-3 * s**2, 3 * s**2 - 6 * t * s, 6 * t * s - 3 * t**2, 3 * t**2], axis=-1)
    return basis, derivative


def evaluate_patch(control: np.ndarray, divisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Points and unnormalised normals ``dP/du x dP/dv`` on a (d + 1)^2 grid, each (d+1, d+1, 3).

    ``u`` runs along the second index of ``control`` (within a row of four), ``v`` along
    the first.
    """
    t = np.linspace(0.0, 1.0, divisions + 1)
    basis, derivative = bernstein(t)
    points = np.einsum("vi,uj,ijc->vuc", basis, basis, control)
    du = np.einsum("vi,uj,ijc->vuc", basis, derivative, control)
    dv = np.einsum("vi,uj,ijc->vuc", derivative, basis, control)
    return points, np.cross(du, dv)


def tessellate(divisions: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Welded teapot mesh in Newell's frame: (vertices (V, 3), faces (F, 3), normals (V, 3))."""
    cps = control_points()
    grid_points, grid_normals, grid_faces = [], [], []
    offset = 0
    side = divisions + 1
    for patch in patches():
        points, normals = evaluate_patch(cps[patch], divisions)
        grid_points.append(points.reshape(-1, 3))
        grid_normals.append(normals.reshape(-1, 3))
        index = np.arange(side * side).reshape(side, side) + offset
        a, b = index[:-1, :-1].ravel(), index[:-1, 1:].ravel()
        c, d = index[1:, 1:].ravel(), index[1:, :-1].ravel()
        grid_faces.append(np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)]))
        offset += side * side
    points = np.concatenate(grid_points)
    normals = np.concatenate(grid_normals)
    faces = np.concatenate(grid_faces)
    # weld coincident vertices along seams (positions agree to rounding)
    keys = np.round(points / 1e-6).astype(np.int64)
    unique, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    vertices = points[first]
    faces = inverse[faces]
    degenerate = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    faces = faces[~degenerate]
    # exact normals summed over the patches meeting at each welded vertex
    unit = normals / np.maximum(np.linalg.norm(normals, axis=-1, keepdims=True), 1e-300)
    valid = np.linalg.norm(normals, axis=-1) > 1e-9
    summed = np.zeros_like(vertices)
    np.add.at(summed, inverse[valid], unit[valid])
    # area-weighted face normals where a patch collapses (lid knob, bottom centre)
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    face_normals = np.cross(b - a, c - a)
    fallback = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(fallback, faces[:, k], face_normals)
    length = np.linalg.norm(summed, axis=-1)
    summed[length < 1e-9] = fallback[length < 1e-9]
    vertex_normals = summed / np.linalg.norm(summed, axis=-1, keepdims=True)
    return vertices, faces, vertex_normals


def orient_outward(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Reverse the winding of faces whose geometric normal opposes their vertex normals."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    geometric = np.cross(b - a, c - a)
    shading = normals[faces].sum(axis=1)
    flip = np.einsum("ij,ij->i", geometric, shading) < 0.0
    faces = faces.copy()
    faces[flip] = faces[flip][:, [0, 2, 1]]
    return faces


def y_up(vectors: np.ndarray) -> np.ndarray:
    """Newell's z-up (x, y, z) to y-up (x, z, -y)."""
    return np.stack([vectors[:, 0], vectors[:, 2], -vectors[:, 1]], axis=-1)


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray) -> None:
    """Write an OBJ with per-vertex normals, via a temporary file renamed into place."""
    vertices = np.round(vertices, 6) + 0.0  # no negative zeros in the text
    normals = np.round(normals, 6) + 0.0
    lines = ["# Utah teapot (Newell 1975 Bezier patches), tessellated by scripts/make_teapot.py"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices]
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in normals]
    lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in faces + 1]
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".obj.tmp")
    try:
        with os.fdopen(handle, "w") as stream:
            stream.write("\n".join(lines) + "\n")
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--divisions", type=int, default=8, help="grid steps per patch side")
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT)
    args = parser.parse_args()
    vertices, faces, normals = tessellate(args.divisions)
    faces = orient_outward(vertices, faces, normals)
    write_obj(args.output, y_up(vertices), faces, y_up(normals))
    print(f"{args.output}: {len(vertices)} vertices, {len(faces)} triangles")


if __name__ == "__main__":
    main()

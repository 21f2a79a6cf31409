"""Build ``src/phonglab/data/meshes/teapot.obj`` from Newell's Utah teapot Bezier patches.

The data are the classic 32 bicubic patches over 306 control points (Martin Newell,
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

# fmt: off
PATCHES = """
1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16
4 17 18 19 8 20 21 22 12 23 24 25 16 26 27 28
19 29 30 31 22 32 33 34 25 35 36 37 28 38 39 40
31 41 42 1 34 43 44 5 37 45 46 9 40 47 48 13
13 14 15 16 49 50 51 52 53 54 55 56 57 58 59 60
16 26 27 28 52 61 62 63 56 64 65 66 60 67 68 69
28 38 39 40 63 70 71 72 66 73 74 75 69 76 77 78
40 47 48 13 72 79 80 49 75 81 82 53 78 83 84 57
57 58 59 60 85 86 87 88 89 90 91 92 93 94 95 96
60 67 68 69 88 97 98 99 92 100 101 102 96 103 104 105
69 76 77 78 99 106 107 108 102 109 110 111 105 112 113 114
78 83 84 57 108 115 116 85 111 117 118 89 114 119 120 93
121 122 123 124 125 126 127 128 129 130 131 132 133 134 135 136
124 137 138 121 128 139 140 125 132 141 142 129 136 143 144 133
133 134 135 136 145 146 147 148 149 150 151 152 69 153 154 155
136 143 144 133 148 156 157 145 152 158 159 149 155 160 161 69
162 163 164 165 166 167 168 169 170 171 172 173 174 175 176 177
165 178 179 162 169 180 181 166 173 182 183 170 177 184 185 174
174 175 176 177 186 187 188 189 190 191 192 193 194 195 196 197
177 184 185 174 189 198 199 186 193 200 201 190 197 202 203 194
204 204 204 204 207 208 209 210 211 211 211 211 212 213 214 215
204 204 204 204 210 217 218 219 211 211 211 211 215 220 221 222
204 204 204 204 219 224 225 226 211 211 211 211 222 227 228 229
204 204 204 204 226 230 231 207 211 211 211 211 229 232 233 212
212 213 214 215 234 235 236 237 238 239 240 241 242 243 244 245
215 220 221 222 237 246 247 248 241 249 250 251 245 252 253 254
222 227 228 229 248 255 256 257 251 258 259 260 254 261 262 263
229 232 233 212 257 264 265 234 260 266 267 238 263 268 269 242
270 270 270 270 279 280 281 282 275 276 277 278 271 272 273 274
270 270 270 270 282 289 290 291 278 286 287 288 274 283 284 285
270 270 270 270 291 298 299 300 288 295 296 297 285 292 293 294
270 270 270 270 300 305 306 279 297 303 304 275 294 301 302 271
"""

VERTICES = """
1.4 0.0 2.4 | 1.4 -0.784 2.4 | 0.784 -1.4 2.4 | 0.0 -1.4 2.4
1.3375 0.0 2.53125 | 1.3375 -0.749 2.53125 | 0.749 -1.3375 2.53125 | 0.0 -1.3375 2.53125
1.4375 0.0 2.53125 | 1.4375 -0.805 2.53125 | 0.805 -1.4375 2.53125 | 0.0 -1.4375 2.53125
1.5 0.0 2.4 | 1.5 -0.84 2.4 | 0.84 -1.5 2.4 | 0.0 -1.5 2.4
-0.784 -1.4 2.4 | -1.4 -0.784 2.4 | -1.4 0.0 2.4
-0.749 -1.3375 2.53125 | -1.3375 -0.749 2.53125 | -1.3375 0.0 2.53125
-0.805 -1.4375 2.53125 | -1.4375 -0.805 2.53125 | -1.4375 0.0 2.53125
-0.84 -1.5 2.4 | -1.5 -0.84 2.4 | -1.5 0.0 2.4
-1.4 0.784 2.4 | -0.784 1.4 2.4 | 0.0 1.4 2.4
-1.3375 0.749 2.53125 | -0.749 1.3375 2.53125 | 0.0 1.3375 2.53125
-1.4375 0.805 2.53125 | -0.805 1.4375 2.53125 | 0.0 1.4375 2.53125
-1.5 0.84 2.4 | -0.84 1.5 2.4 | 0.0 1.5 2.4
0.784 1.4 2.4 | 1.4 0.784 2.4
0.749 1.3375 2.53125 | 1.3375 0.749 2.53125
0.805 1.4375 2.53125 | 1.4375 0.805 2.53125
0.84 1.5 2.4 | 1.5 0.84 2.4
1.75 0.0 1.875 | 1.75 -0.98 1.875 | 0.98 -1.75 1.875 | 0.0 -1.75 1.875
2.0 0.0 1.35 | 2.0 -1.12 1.35 | 1.12 -2.0 1.35 | 0.0 -2.0 1.35
2.0 0.0 0.9 | 2.0 -1.12 0.9 | 1.12 -2.0 0.9 | 0.0 -2.0 0.9
-0.98 -1.75 1.875 | -1.75 -0.98 1.875 | -1.75 0.0 1.875
-1.12 -2.0 1.35 | -2.0 -1.12 1.35 | -2.0 0.0 1.35
-1.12 -2.0 0.9 | -2.0 -1.12 0.9 | -2.0 0.0 0.9
-1.75 0.98 1.875 | -0.98 1.75 1.875 | 0.0 1.75 1.875
-2.0 1.12 1.35 | -1.12 2.0 1.35 | 0.0 2.0 1.35
-2.0 1.12 0.9 | -1.12 2.0 0.9 | 0.0 2.0 0.9
0.98 1.75 1.875 | 1.75 0.98 1.875
1.12 2.0 1.35 | 2.0 1.12 1.35
1.12 2.0 0.9 | 2.0 1.12 0.9
2.0 0.0 0.45 | 2.0 -1.12 0.45 | 1.12 -2.0 0.45 | 0.0 -2.0 0.45
1.5 0.0 0.225 | 1.5 -0.84 0.225 | 0.84 -1.5 0.225 | 0.0 -1.5 0.225
1.5 0.0 0.15 | 1.5 -0.84 0.15 | 0.84 -1.5 0.15 | 0.0 -1.5 0.15
-1.12 -2.0 0.45 | -2.0 -1.12 0.45 | -2.0 0.0 0.45
-0.84 -1.5 0.225 | -1.5 -0.84 0.225 | -1.5 0.0 0.225
-0.84 -1.5 0.15 | -1.5 -0.84 0.15 | -1.5 0.0 0.15
-2.0 1.12 0.45 | -1.12 2.0 0.45 | 0.0 2.0 0.45
-1.5 0.84 0.225 | -0.84 1.5 0.225 | 0.0 1.5 0.225
-1.5 0.84 0.15 | -0.84 1.5 0.15 | 0.0 1.5 0.15
1.12 2.0 0.45 | 2.0 1.12 0.45
0.84 1.5 0.225 | 1.5 0.84 0.225
0.84 1.5 0.15 | 1.5 0.84 0.15
-1.6 0.0 2.025 | -1.6 -0.3 2.025 | -1.5 -0.3 2.25 | -1.5 0.0 2.25
-2.3 0.0 2.025 | -2.3 -0.3 2.025 | -2.5 -0.3 2.25 | -2.5 0.0 2.25
-2.7 0.0 2.025 | -2.7 -0.3 2.025 | -3.0 -0.3 2.25 | -3.0 0.0 2.25
-2.7 0.0 1.8 | -2.7 -0.3 1.8 | -3.0 -0.3 1.8 | -3.0 0.0 1.8
-1.5 0.3 2.25 | -1.6 0.3 2.025 | -2.5 0.3 2.25 | -2.3 0.3 2.025
-3.0 0.3 2.25 | -2.7 0.3 2.025 | -3.0 0.3 1.8 | -2.7 0.3 1.8
-2.7 0.0 1.575 | -2.7 -0.3 1.575 | -3.0 -0.3 1.35 | -3.0 0.0 1.35
-2.5 0.0 1.125 | -2.5 -0.3 1.125 | -2.65 -0.3 0.9375 | -2.65 0.0 0.9375
-2.0 -0.3 0.9 | -1.9 -0.3 0.6 | -1.9 0.0 0.6
-3.0 0.3 1.35 | -2.7 0.3 1.575 | -2.65 0.3 0.9375 | -2.5 0.3 1.125
-1.9 0.3 0.6 | -2.0 0.3 0.9
1.7 0.0 1.425 | 1.7 -0.66 1.425 | 1.7 -0.66 0.6 | 1.7 0.0 0.6
2.6 0.0 1.425 | 2.6 -0.66 1.425 | 3.1 -0.66 0.825 | 3.1 0.0 0.825
2.3 0.0 2.1 | 2.3 -0.25 2.1 | 2.4 -0.25 2.025 | 2.4 0.0 2.025
2.7 0.0 2.4 | 2.7 -0.25 2.4 | 3.3 -0.25 2.4 | 3.3 0.0 2.4
1.7 0.66 0.6 | 1.7 0.66 1.425 | 3.1 0.66 0.825 | 2.6 0.66 1.425
2.4 0.25 2.025 | 2.3 0.25 2.1 | 3.3 0.25 2.4 | 2.7 0.25 2.4
2.8 0.0 2.475 | 2.8 -0.25 2.475 | 3.525 -0.25 2.49375 | 3.525 0.0 2.49375
2.9 0.0 2.475 | 2.9 -0.15 2.475 | 3.45 -0.15 2.5125 | 3.45 0.0 2.5125
2.8 0.0 2.4 | 2.8 -0.15 2.4 | 3.2 -0.15 2.4 | 3.2 0.0 2.4
3.525 0.25 2.49375 | 2.8 0.25 2.475 | 3.45 0.15 2.5125 | 2.9 0.15 2.475
3.2 0.15 2.4 | 2.8 0.15 2.4
0.0 0.0 3.15 | 0.0 -0.002 3.15 | 0.002 0.0 3.15
0.8 0.0 3.15 | 0.8 -0.45 3.15 | 0.45 -0.8 3.15 | 0.0 -0.8 3.15
0.0 0.0 2.85
0.2 0.0 2.7 | 0.2 -0.112 2.7 | 0.112 -0.2 2.7 | 0.0 -0.2 2.7
-0.002 0.0 3.15 | -0.45 -0.8 3.15 | -0.8 -0.45 3.15 | -0.8 0.0 3.15
-0.112 -0.2 2.7 | -0.2 -0.112 2.7 | -0.2 0.0 2.7
0.0 0.002 3.15 | -0.8 0.45 3.15 | -0.45 0.8 3.15 | 0.0 0.8 3.15
-0.2 0.112 2.7 | -0.112 0.2 2.7 | 0.0 0.2 2.7
0.45 0.8 3.15 | 0.8 0.45 3.15
0.112 0.2 2.7 | 0.2 0.112 2.7
0.4 0.0 2.55 | 0.4 -0.224 2.55 | 0.224 -0.4 2.55 | 0.0 -0.4 2.55
1.3 0.0 2.55 | 1.3 -0.728 2.55 | 0.728 -1.3 2.55 | 0.0 -1.3 2.55
1.3 0.0 2.4 | 1.3 -0.728 2.4 | 0.728 -1.3 2.4 | 0.0 -1.3 2.4
-0.224 -0.4 2.55 | -0.4 -0.224 2.55 | -0.4 0.0 2.55
-0.728 -1.3 2.55 | -1.3 -0.728 2.55 | -1.3 0.0 2.55
-0.728 -1.3 2.4 | -1.3 -0.728 2.4 | -1.3 0.0 2.4
-0.4 0.224 2.55 | -0.224 0.4 2.55 | 0.0 0.4 2.55
-1.3 0.728 2.55 | -0.728 1.3 2.55 | 0.0 1.3 2.55
-1.3 0.728 2.4 | -0.728 1.3 2.4 | 0.0 1.3 2.4
0.224 0.4 2.55 | 0.4 0.224 2.55
0.728 1.3 2.55 | 1.3 0.728 2.55
0.728 1.3 2.4 | 1.3 0.728 2.4
0.0 0.0 0.0
1.5 0.0 0.15 | 1.5 0.84 0.15 | 0.84 1.5 0.15 | 0.0 1.5 0.15
1.5 0.0 0.075 | 1.5 0.84 0.075 | 0.84 1.5 0.075 | 0.0 1.5 0.075
1.425 0.0 0.0 | 1.425 0.798 0.0 | 0.798 1.425 0.0 | 0.0 1.425 0.0
-0.84 1.5 0.15 | -1.5 0.84 0.15 | -1.5 0.0 0.15
-0.84 1.5 0.075 | -1.5 0.84 0.075 | -1.5 0.0 0.075
-0.798 1.425 0.0 | -1.425 0.798 0.0 | -1.425 0.0 0.0
-1.5 -0.84 0.15 | -0.84 -1.5 0.15 | 0.0 -1.5 0.15
-1.5 -0.84 0.075 | -0.84 -1.5 0.075 | 0.0 -1.5 0.075
-1.425 -0.798 0.0 | -0.798 -1.425 0.0 | 0.0 -1.425 0.0
0.84 -1.5 0.15 | 1.5 -0.84 0.15
0.84 -1.5 0.075 | 1.5 -0.84 0.075
0.798 -1.425 0.0 | 1.425 -0.798 0.0
"""
# fmt: on

DEFAULT_OUTPUT = Path(__file__).resolve().parents[1] / "src" / "phonglab" / "data" / "meshes" / "teapot.obj"


def control_points() -> np.ndarray:
    """The 306 control points in Newell's z-up frame, shape (306, 3)."""
    points = [
        [float(c) for c in item.split()]
        for line in VERTICES.strip().splitlines()
        for item in line.split("|")
    ]
    array = np.array(points)
    assert array.shape == (306, 3), array.shape
    return array


def patches() -> np.ndarray:
    """Zero-based control point indices of the 32 patches, shape (32, 4, 4)."""
    indices = np.array([[int(i) for i in line.split()] for line in PATCHES.strip().splitlines()])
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

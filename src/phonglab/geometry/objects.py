"""Scene geometry and primary visibility: objects, transforms and ``trace`` -> G-buffer.

Objects are frozen value objects described in their own *object space*; each carries a
:class:`Transform` whose :attr:`Transform.matrix` is ``world_from_object``. ``trace``
finds the nearest hit of every ray over all objects and returns a :class:`GBuffer`.

How each kind of object is intersected:

- :class:`Sphere` and infinite :class:`Plane`: analytically, in float64, in a compiled
  (numba) kernel. A sphere under a non-uniform scale is an ellipsoid and is still exact.
- :class:`Mesh`, :class:`Box` and rectangular :class:`Plane`: as triangles in one Embree
  BVH (float32). The distance of each triangle hit is then recomputed in float64 against
  the triangle's plane, so hit points are accurate to float64 rounding of that plane.

Normals are transformed with the inverse transpose of ``world_from_object`` and
renormalised. ``N`` and ``Ng`` are the surface's *outward* normals (for a mesh the side
from which its faces wind counter-clockwise, for a plane the side its ``normal`` points
to); they are **not** flipped towards the viewer: ``front_facing`` says which side a ray
hit, and two-sided shading flips ``N`` where it is false.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np

from .._validate import as_triple

__all__ = [
    "Transform",
    "Sphere",
    "Plane",
    "Box",
    "Mesh",
    "SceneObject",
    "load_mesh",
    "GBuffer",
    "Tracer",
    "trace",
    "plane_axes",
]


# --------------------------------------------------------------------------------------
# Validation helpers


def _positive(name: str, value) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}") from None
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return number


def _positive_vector(name: str, value, length: int) -> tuple[float, ...]:
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {length} positive finite numbers, got {value!r}") from None
    if array.shape != (length,) or not np.all(np.isfinite(array)) or not np.all(array > 0.0):
        raise ValueError(f"{name} must be {length} positive finite numbers, got {value!r}")
    return tuple(float(c) for c in array)


def _material(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _validate_materials(obj) -> None:
    object.__setattr__(obj, "material_id", _material("material_id", obj.material_id, 0))
    object.__setattr__(
        obj, "back_material_id", _material("back_material_id", obj.back_material_id, -1)
    )
    if not isinstance(obj.transform, Transform):
        raise ValueError(f"transform must be a Transform, got {obj.transform!r}")


# --------------------------------------------------------------------------------------
# Transform


def _rotation_xyz(degrees: tuple[float, float, float]) -> np.ndarray:
    """3x3 rotation ``Rz @ Ry @ Rx`` for angles about the fixed X, Y, Z axes in degrees."""
    ax, ay, az = np.radians(degrees)
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


@dataclass(frozen=True)
class Transform:
    """Placement of an object: scale, then rotate, then translate.

    Parameters
    ----------
    translate : array_like, shape (3,)
        Offset in world units.
    rotate : array_like, shape (3,)
        Rotation angles in degrees about the fixed (extrinsic) X, then Y, then Z axes,
        right-handed (counter-clockwise looking down the axis towards the origin): the
        rotation matrix is ``Rz @ Ry @ Rx`` acting on column vectors.
    scale : float or array_like, shape (3,)
        Scale factors along the object's X, Y, Z axes; non-zero (negative mirrors).

    Notes
    -----
    ``matrix = T(translate) @ R(rotate) @ S(scale)`` is ``world_from_object``.
    """

    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "translate", as_triple(self.translate, "translate"))
        object.__setattr__(self, "rotate", as_triple(self.rotate, "rotate"))
        scale = self.scale
        if np.ndim(scale) == 0:
            scale = (scale, scale, scale)
        scale = as_triple(scale, "scale")
        if any(c == 0.0 for c in scale):
            raise ValueError(f"scale must be non-zero, got {self.scale!r}")
        object.__setattr__(self, "scale", scale)

    @property
    def matrix(self) -> np.ndarray:
        """``world_from_object``, shape (4, 4), float64."""
        matrix = np.eye(4)
        matrix[:3, :3] = _rotation_xyz(self.rotate) * np.asarray(self.scale)[None, :]
        matrix[:3, 3] = self.translate
        return matrix

    @property
    def object_from_world(self) -> np.ndarray:
        """Inverse of :attr:`matrix`, shape (4, 4), float64."""
        inverse = np.eye(4)
        linear = _rotation_xyz(self.rotate).T / np.asarray(self.scale)[:, None]
        inverse[:3, :3] = linear
        inverse[:3, 3] = -linear @ np.asarray(self.translate)
        return inverse

    @property
    def normal_matrix(self) -> np.ndarray:
        """Inverse transpose of the linear part of :attr:`matrix`, shape (3, 3).

        Takes object-space normals to (unnormalised) world-space normals.
        """
        return self.object_from_world[:3, :3].T


# --------------------------------------------------------------------------------------
# Objects


@dataclass(frozen=True)
class Sphere:
    """A sphere in object space.

    Parameters
    ----------
    center : array_like, shape (3,)
        Centre in object units.
    radius : float
        Radius in object units, ``> 0``.
    material_id, back_material_id : int
        Material table indices for the outside and the inside (``-1``: none).
    transform : Transform
        ``world_from_object`` placement.
    """

    center: tuple[float, float, float]
    radius: float
    material_id: int = 0
    back_material_id: int = -1
    transform: Transform = field(default_factory=Transform)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", as_triple(self.center, "center"))
        object.__setattr__(self, "radius", _positive("radius", self.radius))
        _validate_materials(self)


def plane_axes(normal) -> tuple[np.ndarray, np.ndarray]:
    """In-plane unit axes ``(u, v)`` of a plane with the given normal.

    ``u`` is world ``+x`` projected onto the plane, or ``+z`` projected when
    ``|normal . x| > 0.9``; ``v = n x u``. A floor (normal ``+y``) gets ``u = +x``,
    ``v = -z``; a wall facing ``+z`` gets ``u = +x``, ``v = +y``; a wall facing ``+x``
    gets ``u = +z``, ``v = -y``.

    Parameters
    ----------
    normal : array_like, shape (3,)
        Plane normal (need not be unit).

    Returns
    -------
    u, v : numpy.ndarray, shape (3,)
    """
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    reference = np.array([1.0, 0.0, 0.0]) if abs(n[0]) <= 0.9 else np.array([0.0, 0.0, 1.0])
    u = reference - np.dot(reference, n) * n
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


@dataclass(frozen=True)
class Plane:
    """An infinite plane, or a rectangle centred on ``point``.

    Parameters
    ----------
    point : array_like, shape (3,)
        A point on the plane (the rectangle's centre) in object units.
    normal : array_like, shape (3,)
        Front-side normal, non-zero; stored normalised.
    size : None or (float, float)
        ``None`` for an infinite plane, else the rectangle's extents ``(sx, sy)`` along
        the in-plane axes ``(u, v)`` of :func:`plane_axes`, both ``> 0``.
    material_id, back_material_id : int
        Material table indices for the front and back side (``-1``: none).
    transform : Transform
        ``world_from_object`` placement.
    """

    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    size: tuple[float, float] | None = None
    material_id: int = 0
    back_material_id: int = -1
    transform: Transform = field(default_factory=Transform)

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", as_triple(self.point, "point"))
        normal = np.asarray(as_triple(self.normal, "normal"))
        length = np.linalg.norm(normal)
        if length == 0.0:
            raise ValueError(f"normal must be non-zero, got {self.normal!r}")
        object.__setattr__(self, "normal", tuple(float(c) for c in normal / length))
        if self.size is not None:
            object.__setattr__(self, "size", _positive_vector("size", self.size, 2))
        _validate_materials(self)


@dataclass(frozen=True)
class Box:
    """An axis-aligned box in object space.

    Parameters
    ----------
    center : array_like, shape (3,)
        Centre in object units.
    size : array_like, shape (3,)
        Edge lengths along x, y, z in object units, all ``> 0``.
    material_id, back_material_id : int
        Material table indices for the outside and the inside (``-1``: none).
    transform : Transform
        ``world_from_object`` placement.
    """

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    material_id: int = 0
    back_material_id: int = -1
    transform: Transform = field(default_factory=Transform)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", as_triple(self.center, "center"))
        object.__setattr__(self, "size", _positive_vector("size", self.size, 3))
        _validate_materials(self)


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh in object space (compared by identity).

    Parameters
    ----------
    vertices : array_like, shape (V, 3)
        Vertex positions in object units, finite.
    faces : array_like, shape (F, 3), int
        Counter-clockwise (seen from outside) vertex indices, each in ``[0, V)``.
    vertex_normals : None or array_like, shape (V, 3)
        Object-space shading normals; ``None`` computes area-weighted averages of the
        face normals. Stored normalised.
    smooth : bool
        ``True`` interpolates vertex normals across faces, ``False`` shades with the
        face normal.
    material_id, back_material_id : int
        Material table indices for the outside and the inside (``-1``: none).
    transform : Transform
        ``world_from_object`` placement.

    Stored arrays are float64 / int32 copies marked read-only.
    """

    vertices: np.ndarray
    faces: np.ndarray
    vertex_normals: np.ndarray | None = None
    smooth: bool = True
    material_id: int = 0
    back_material_id: int = -1
    transform: Transform = field(default_factory=Transform)

    def __post_init__(self) -> None:
        vertices = np.array(self.vertices, dtype=np.float64)
        if vertices.ndim != 2 or vertices.shape[1] != 3 or not np.all(np.isfinite(vertices)):
            raise ValueError(
                f"vertices must be a finite (V, 3) array, got shape {vertices.shape}"
            )
        faces = np.asarray(self.faces)
        if faces.ndim != 2 or faces.shape[1] != 3 or not np.issubdtype(faces.dtype, np.integer):
            raise ValueError(
                f"faces must be an integer (F, 3) array, got shape {faces.shape} "
                f"and dtype {faces.dtype}"
            )
        if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
            raise ValueError(
                f"faces must index vertices 0..{len(vertices) - 1}, "
                f"got indices {faces.min()}..{faces.max()}"
            )
        faces = faces.astype(np.int32)
        if self.vertex_normals is None:
            normals = _area_weighted_normals(vertices, faces)
        else:
            normals = np.array(self.vertex_normals, dtype=np.float64)
            if normals.shape != vertices.shape or not np.all(np.isfinite(normals)):
                raise ValueError(
                    f"vertex_normals must be a finite {vertices.shape} array, "
                    f"got shape {normals.shape}"
                )
            normals = _normalised(normals)
        for name, array in (("vertices", vertices), ("faces", faces), ("vertex_normals", normals)):
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        object.__setattr__(self, "smooth", bool(self.smooth))
        _validate_materials(self)


SceneObject = Sphere | Plane | Box | Mesh


def _normalised(vectors: np.ndarray) -> np.ndarray:
    """Unit vectors along the last axis; zero vectors stay zero."""
    length = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return np.divide(vectors, length, out=np.zeros_like(vectors), where=length > 0.0)


def _face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unnormalised face normals ``(b - a) x (c - a)``, length = twice the area, (F, 3)."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return np.cross(b - a, c - a)


def _area_weighted_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Vertex normals as area-weighted sums of incident face normals, normalised, (V, 3)."""
    weighted = _face_normals(vertices, faces)
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], weighted)
    return _normalised(normals)


def load_mesh(
    path: str | os.PathLike,
    smooth: bool = True,
    *,
    material_id: int = 0,
    back_material_id: int = -1,
    transform: Transform | None = None,
) -> Mesh:
    """Read a triangle mesh (OBJ, PLY, STL, or anything else trimesh reads).

    Vertex normals stored in the file are kept; otherwise coincident vertices are
    merged (STL stores unshared triangles) and area-weighted normals computed.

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
        If the file does not exist, cannot be read, or holds no triangles; the message
        names the path.
    """
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: mesh file does not exist")
    try:
        loaded = trimesh.load(path, process=False)
        if not isinstance(loaded, trimesh.Trimesh):
            loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as error:  # trimesh raises many types for unreadable input
        raise ValueError(f"{path}: cannot read a mesh ({error})") from error
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ValueError(f"{path}: file holds no triangles")
    # normals read from the file live in the mesh cache; computed ones would appear
    # only after access, so look before touching ``vertex_normals``
    normals = None
    if "vertex_normals" in loaded._cache:
        normals = np.asarray(loaded.vertex_normals)
    else:
        loaded.merge_vertices()
    return Mesh(
        np.asarray(loaded.vertices),
        np.asarray(loaded.faces),
        normals,
        smooth=smooth,
        material_id=material_id,
        back_material_id=back_material_id,
        transform=Transform() if transform is None else transform,
    )


# --------------------------------------------------------------------------------------
# G-buffer


@dataclass(frozen=True, eq=False)
class GBuffer:
    """Nearest-hit record per ray; every array has the rays' leading shape ``(...)``.

    Attributes
    ----------
    P : numpy.ndarray, (..., 3) float64
        World-space hit point in world units (0 where missed).
    N : numpy.ndarray, (..., 3) float64
        Unit world-space outward shading normal (0 where missed).
    Ng : numpy.ndarray, (..., 3) float64
        Unit world-space outward geometric normal (0 where missed).
    V : numpy.ndarray, (..., 3) float64
        Unit world-space direction from the hit point towards the ray origin (the eye),
        ``-direction / |direction|``; set for missed rays too.
    t : numpy.ndarray, (...,) float64
        Distance along the ray in units of the direction's length (``inf`` where
        missed); world units for unit directions.
    material_id, back_material_id : numpy.ndarray, (...,) int32
        The hit object's material ids (``-1`` where missed).
    object_id : numpy.ndarray, (...,) int32
        Index of the hit object in the sequence given to :func:`trace` (``-1``).
    front_facing : numpy.ndarray, (...,) bool
        ``dot(Ng, direction) < 0``: the ray hit the outside / front side.
    mask : numpy.ndarray, (...,) bool
        The ray hit something.
    """

    P: np.ndarray
    N: np.ndarray
    Ng: np.ndarray
    V: np.ndarray
    t: np.ndarray
    material_id: np.ndarray
    back_material_id: np.ndarray
    object_id: np.ndarray
    front_facing: np.ndarray
    mask: np.ndarray

    @property
    def shape(self) -> tuple[int, ...]:
        """Leading shape of the rays."""
        return self.t.shape


# --------------------------------------------------------------------------------------
# Tessellation of the triangle-traced objects (object space)

_BOX_CORNERS = np.array(
    [[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]
)
# two counter-clockwise (seen from outside) triangles per face, corner index = 4x + 2y + z
_BOX_FACES = np.array(
    [
        [0, 1, 3], [0, 3, 2],  # -x
        [4, 6, 7], [4, 7, 5],  # +x
        [0, 4, 5], [0, 5, 1],  # -y
        [2, 3, 7], [2, 7, 6],  # +y
        [0, 2, 6], [0, 6, 4],  # -z
        [1, 5, 7], [1, 7, 3],  # +z
    ],
    dtype=np.int32,
)


def _triangles(obj) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Object-space ``(vertices, faces, vertex_normals, smooth)`` of a triangle object."""
    if isinstance(obj, Mesh):
        return obj.vertices, obj.faces, obj.vertex_normals, obj.smooth
    if isinstance(obj, Box):
        vertices = np.asarray(obj.center) + _BOX_CORNERS * np.asarray(obj.size)
        return vertices, _BOX_FACES, np.zeros_like(vertices), False
    if isinstance(obj, Plane):
        u, v = plane_axes(obj.normal)
        half_u, half_v = obj.size[0] / 2.0 * u, obj.size[1] / 2.0 * v
        centre = np.asarray(obj.point)
        vertices = np.array(
            [centre - half_u - half_v, centre + half_u - half_v,
             centre + half_u + half_v, centre - half_u + half_v]
        )
        # u x v = n, so (0, 1, 2) winds counter-clockwise seen from the normal side
        faces = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32)
        return vertices, faces, np.zeros_like(vertices), False
    raise TypeError(f"not a triangle object: {obj!r}")


def _is_triangle_object(obj) -> bool:
    return isinstance(obj, (Mesh, Box)) or (isinstance(obj, Plane) and obj.size is not None)


# --------------------------------------------------------------------------------------
# Compiled kernels


@numba.njit(cache=True, inline="always")
def _sphere_t(o, d, m, centre, radius):
    """Nearest positive ``t`` of ray ``o + t d`` (world) on an object-space sphere.

    ``m`` is ``object_from_world`` (3x4); returns ``inf`` for a miss.
    """
    ox = m[0, 0] * o[0] + m[0, 1] * o[1] + m[0, 2] * o[2] + m[0, 3] - centre[0]
    oy = m[1, 0] * o[0] + m[1, 1] * o[1] + m[1, 2] * o[2] + m[1, 3] - centre[1]
    oz = m[2, 0] * o[0] + m[2, 1] * o[1] + m[2, 2] * o[2] + m[2, 3] - centre[2]
    dx = m[0, 0] * d[0] + m[0, 1] * d[1] + m[0, 2] * d[2]
    dy = m[1, 0] * d[0] + m[1, 1] * d[1] + m[1, 2] * d[2]
    dz = m[2, 0] * d[0] + m[2, 1] * d[1] + m[2, 2] * d[2]
    a = dx * dx + dy * dy + dz * dz
    b = ox * dx + oy * dy + oz * dz
    c = ox * ox + oy * oy + oz * oz - radius * radius
    disc = b * b - a * c
    if disc < 0.0 or a == 0.0:
        return np.inf
    root = math.sqrt(disc)
    # numerically stable roots of a t^2 + 2 b t + c = 0
    q = -(b + root) if b >= 0.0 else -(b - root)
    if q == 0.0:
        return np.inf
    t0 = q / a
    t1 = c / q
    if t0 > t1:
        t0, t1 = t1, t0
    if t0 > 0.0:
        return t0
    if t1 > 0.0:
        return t1
    return np.inf


@numba.njit(parallel=True, cache=True)
def _resolve(
    origins, directions,
    prim, tri_t,
    tri_v0, tri_ng, tri_object,
    sph_m, sph_centre, sph_radius, sph_normal_matrix, sph_object,
    pln_point, pln_normal, pln_object,
    t_out, object_out, kind_out, normal_out,
):
    """Nearest hit per ray over triangles (already traced) and analytic objects.

    Writes ``t_out`` (inf: miss), ``object_out`` (-1: miss), ``kind_out`` (0 triangle,
    1 sphere, 2 plane, -1 miss) and, for analytic hits, ``normal_out`` (unit outward).
    Triangle hits have ``t`` recomputed in float64 against the triangle's plane.
    """
    n = origins.shape[0]
    for i in numba.prange(n):
        o = origins[i]
        d = directions[i]
        best = np.inf
        best_object = -1
        kind = -1
        p = prim[i]
        if p >= 0:
            ng = tri_ng[p]
            denom = d[0] * ng[0] + d[1] * ng[1] + d[2] * ng[2]
            if denom != 0.0:
                v0 = tri_v0[p]
                best = ((v0[0] - o[0]) * ng[0] + (v0[1] - o[1]) * ng[1]
                        + (v0[2] - o[2]) * ng[2]) / denom
            else:
                best = tri_t[i]
            best_object = tri_object[p]
            kind = 0
        best_k = -1
        for k in range(sph_radius.shape[0]):
            t = _sphere_t(o, d, sph_m[k], sph_centre[k], sph_radius[k])
            if t < best:
                best = t
                best_object = sph_object[k]
                kind = 1
                best_k = k
        for k in range(pln_object.shape[0]):
            nk = pln_normal[k]
            denom = d[0] * nk[0] + d[1] * nk[1] + d[2] * nk[2]
            if denom != 0.0:
                pk = pln_point[k]
                t = ((pk[0] - o[0]) * nk[0] + (pk[1] - o[1]) * nk[1]
                     + (pk[2] - o[2]) * nk[2]) / denom
                if 0.0 < t < best:
                    best = t
                    best_object = pln_object[k]
                    kind = 2
                    best_k = k
        t_out[i] = best
        object_out[i] = best_object
        kind_out[i] = kind
        if kind == 1:
            m = sph_m[best_k]
            c = sph_centre[best_k]
            px = o[0] + best * d[0]
            py = o[1] + best * d[1]
            pz = o[2] + best * d[2]
            lx = (m[0, 0] * px + m[0, 1] * py + m[0, 2] * pz + m[0, 3] - c[0]) / sph_radius[best_k]
            ly = (m[1, 0] * px + m[1, 1] * py + m[1, 2] * pz + m[1, 3] - c[1]) / sph_radius[best_k]
            lz = (m[2, 0] * px + m[2, 1] * py + m[2, 2] * pz + m[2, 3] - c[2]) / sph_radius[best_k]
            w = sph_normal_matrix[best_k]
            nx = w[0, 0] * lx + w[0, 1] * ly + w[0, 2] * lz
            ny = w[1, 0] * lx + w[1, 1] * ly + w[1, 2] * lz
            nz = w[2, 0] * lx + w[2, 1] * ly + w[2, 2] * lz
            length = math.sqrt(nx * nx + ny * ny + nz * nz)
            normal_out[i, 0] = nx / length
            normal_out[i, 1] = ny / length
            normal_out[i, 2] = nz / length
        elif kind == 2:
            normal_out[i, 0] = pln_normal[best_k, 0]
            normal_out[i, 1] = pln_normal[best_k, 1]
            normal_out[i, 2] = pln_normal[best_k, 2]


@numba.njit(parallel=True, cache=True)
def _fill(
    origins, directions, t, obj, kind, analytic_normal, prim, bary_u, bary_v,
    tri_ng, tri_faces, tri_normals, tri_smooth, materials, back_materials,
    P, N, Ng, material_id, back_material_id, front_facing, mask,
):
    """Write the G-buffer arrays from the resolved nearest hits."""
    n = origins.shape[0]
    for i in numba.prange(n):
        k = kind[i]
        if k < 0:
            material_id[i] = -1
            back_material_id[i] = -1
            continue
        for c in range(3):
            P[i, c] = origins[i, c] + t[i] * directions[i, c]
        if k == 0:
            p = prim[i]
            for c in range(3):
                Ng[i, c] = tri_ng[p, c]
            if tri_smooth[p]:
                u = np.float64(bary_u[i])
                v = np.float64(bary_v[i])
                w = 1.0 - u - v
                f = tri_faces[p]
                sx = w * tri_normals[f[0], 0] + u * tri_normals[f[1], 0] + v * tri_normals[f[2], 0]
                sy = w * tri_normals[f[0], 1] + u * tri_normals[f[1], 1] + v * tri_normals[f[2], 1]
                sz = w * tri_normals[f[0], 2] + u * tri_normals[f[1], 2] + v * tri_normals[f[2], 2]
                length = math.sqrt(sx * sx + sy * sy + sz * sz)
                if length > 0.0:
                    N[i, 0] = sx / length
                    N[i, 1] = sy / length
                    N[i, 2] = sz / length
                else:
                    for c in range(3):
                        N[i, c] = Ng[i, c]
            else:
                for c in range(3):
                    N[i, c] = Ng[i, c]
        else:
            for c in range(3):
                Ng[i, c] = analytic_normal[i, c]
                N[i, c] = analytic_normal[i, c]
        material_id[i] = materials[obj[i]]
        back_material_id[i] = back_materials[obj[i]]
        front_facing[i] = (Ng[i, 0] * directions[i, 0] + Ng[i, 1] * directions[i, 1]
                           + Ng[i, 2] * directions[i, 2]) < 0.0
        mask[i] = True


# --------------------------------------------------------------------------------------
# Tracer


class Tracer:
    """Objects prepared for tracing: one Embree BVH plus packed analytic objects.

    Build once, trace many ray batches. Not safe to share between processes.

    Parameters
    ----------
    objects : sequence of Sphere, Plane, Box or Mesh
        The scene; G-buffer ``object_id`` indexes this sequence.
    """

    def __init__(self, objects: Sequence[SceneObject]) -> None:
        objects = list(objects)
        for index, obj in enumerate(objects):
            if not isinstance(obj, (Sphere, Plane, Box, Mesh)):
                raise ValueError(f"objects[{index}] is not a Sphere, Plane, Box or Mesh: {obj!r}")
        self.objects = tuple(objects)
        self._materials = np.array([o.material_id for o in objects] or [0], dtype=np.int32)
        self._back_materials = np.array(
            [o.back_material_id for o in objects] or [0], dtype=np.int32
        )
        self._pack_analytic()
        self._pack_triangles()

    def _pack_analytic(self) -> None:
        spheres = [(i, o) for i, o in enumerate(self.objects) if isinstance(o, Sphere)]
        planes = [
            (i, o) for i, o in enumerate(self.objects) if isinstance(o, Plane) and o.size is None
        ]
        self._sph_m = np.array([o.transform.object_from_world[:3] for _, o in spheres]).reshape(-1, 3, 4)
        self._sph_centre = np.array([o.center for _, o in spheres], dtype=np.float64).reshape(-1, 3)
        self._sph_radius = np.array([o.radius for _, o in spheres], dtype=np.float64)
        self._sph_normal_matrix = np.array(
            [o.transform.normal_matrix for _, o in spheres]
        ).reshape(-1, 3, 3)
        self._sph_object = np.array([i for i, _ in spheres], dtype=np.int32)
        points, normals = [], []
        for _, o in planes:
            points.append((o.transform.matrix @ np.append(o.point, 1.0))[:3])
            normal = o.transform.normal_matrix @ np.asarray(o.normal)
            normals.append(normal / np.linalg.norm(normal))
        self._pln_point = np.array(points, dtype=np.float64).reshape(-1, 3)
        self._pln_normal = np.array(normals, dtype=np.float64).reshape(-1, 3)
        self._pln_object = np.array([i for i, _ in planes], dtype=np.int32)

    def _pack_triangles(self) -> None:
        vertices, faces, normals, face_normals, smooth, owner = [], [], [], [], [], []
        offset = 0
        for index, obj in enumerate(self.objects):
            if not _is_triangle_object(obj):
                continue
            v, f, vn, is_smooth = _triangles(obj)
            world_from_object = obj.transform.matrix
            normal_matrix = obj.transform.normal_matrix
            vertices.append(v @ world_from_object[:3, :3].T + world_from_object[:3, 3])
            normals.append(_normalised(vn @ normal_matrix.T))
            face_normals.append(_normalised(_face_normals(v, f) @ normal_matrix.T))
            faces.append(f + offset)
            smooth.append(np.full(len(f), is_smooth))
            owner.append(np.full(len(f), index, dtype=np.int32))
            offset += len(v)
        if faces:
            self._tri_vertices = np.concatenate(vertices)
            self._tri_faces = np.ascontiguousarray(np.concatenate(faces), dtype=np.int32)
            self._tri_normals = np.concatenate(normals)
            self._tri_ng = np.concatenate(face_normals)
            self._tri_smooth = np.concatenate(smooth)
            self._tri_object = np.concatenate(owner)
        else:
            self._tri_vertices = np.zeros((0, 3))
            self._tri_faces = np.zeros((0, 3), dtype=np.int32)
            self._tri_normals = np.zeros((0, 3))
            self._tri_ng = np.zeros((0, 3))
            self._tri_smooth = np.zeros(0, dtype=bool)
            self._tri_object = np.zeros(0, dtype=np.int32)
        self._tri_v0 = np.ascontiguousarray(self._tri_vertices[self._tri_faces[:, 0]])
        self._scene = None
        if len(self._tri_faces):
            from embreex import rtcore_scene
            from embreex.mesh_construction import TriangleMesh

            self._scene = rtcore_scene.EmbreeScene()
            TriangleMesh(self._scene, self._tri_vertices.astype(np.float32), self._tri_faces)

    @property
    def triangle_count(self) -> int:
        """Number of triangles in the Embree BVH."""
        return len(self._tri_faces)

    def _embree(self, origins: np.ndarray, directions: np.ndarray):
        """Embree nearest hits: ``(prim, t, u, v)`` per ray, float32 / int32."""
        n = len(origins)
        if self._scene is None or n == 0:
            zeros = np.zeros(n, dtype=np.float32)
            return np.full(n, -1, dtype=np.int32), np.full(n, np.inf, np.float32), zeros, zeros
        o32 = origins.astype(np.float32)
        d32 = directions.astype(np.float32)
        workers = max(1, min(numba.get_num_threads(), os.cpu_count() or 1, n // 65536 + 1))
        bounds = np.linspace(0, n, workers + 1).astype(int)

        def run(chunk: int):
            lo, hi = bounds[chunk], bounds[chunk + 1]
            return self._scene.run(o32[lo:hi], d32[lo:hi], output=1)

        if workers == 1:
            results = [run(0)]
        else:
            with ThreadPoolExecutor(workers) as pool:
                results = list(pool.map(run, range(workers)))
        prim = np.concatenate([r["primID"] for r in results])
        return (
            prim,
            np.concatenate([r["tfar"] for r in results]),
            np.concatenate([r["u"] for r in results]),
            np.concatenate([r["v"] for r in results]),
        )

    def trace(self, origins, directions) -> GBuffer:
        """Nearest hit of each ray; see :func:`trace`."""
        origins = np.asarray(origins, dtype=np.float64)
        directions = np.asarray(directions, dtype=np.float64)
        if origins.shape[-1:] != (3,) or directions.shape != origins.shape:
            raise ValueError(
                f"origins and directions must both have shape (..., 3), got "
                f"{origins.shape} and {directions.shape}"
            )
        shape = origins.shape[:-1]
        o = np.ascontiguousarray(origins.reshape(-1, 3))
        d = np.ascontiguousarray(directions.reshape(-1, 3))
        n = len(o)
        prim, tri_t, bary_u, bary_v = self._embree(o, d)
        t = np.empty(n)
        obj = np.empty(n, dtype=np.int32)
        kind = np.empty(n, dtype=np.int8)
        analytic_normal = np.empty((n, 3))
        _resolve(
            o, d, prim, tri_t, self._tri_v0, self._tri_ng, self._tri_object,
            self._sph_m, self._sph_centre, self._sph_radius, self._sph_normal_matrix,
            self._sph_object, self._pln_point, self._pln_normal, self._pln_object,
            t, obj, kind, analytic_normal,
        )
        P = np.zeros((n, 3))
        N = np.zeros((n, 3))
        Ng = np.zeros((n, 3))
        material_id = np.empty(n, dtype=np.int32)
        back_material_id = np.empty(n, dtype=np.int32)
        front_facing = np.zeros(n, dtype=bool)
        mask = np.zeros(n, dtype=bool)
        _fill(
            o, d, t, obj, kind, analytic_normal, prim, bary_u, bary_v,
            self._tri_ng, self._tri_faces, self._tri_normals, self._tri_smooth,
            self._materials, self._back_materials,
            P, N, Ng, material_id, back_material_id, front_facing, mask,
        )
        return GBuffer(
            P=P.reshape(shape + (3,)),
            N=N.reshape(shape + (3,)),
            Ng=Ng.reshape(shape + (3,)),
            V=_normalised(-d).reshape(shape + (3,)),
            t=t.reshape(shape),
            material_id=material_id.reshape(shape),
            back_material_id=back_material_id.reshape(shape),
            object_id=obj.reshape(shape),
            front_facing=front_facing.reshape(shape),
            mask=mask.reshape(shape),
        )


def trace(objects: Sequence[SceneObject] | Tracer, origins, directions) -> GBuffer:
    """Nearest hit of every ray over all objects.

    Parameters
    ----------
    objects : sequence of Sphere, Plane, Box, Mesh, or a prepared Tracer
        The scene. Passing a :class:`Tracer` reuses its BVH.
    origins : array_like, shape (..., 3)
        World-space ray origins in world units.
    directions : array_like, shape (..., 3)
        World-space ray directions (unit length for ``t`` in world units).

    Returns
    -------
    GBuffer
        Arrays with the rays' leading shape ``(...)``. Hits require ``t > 0``.
    """
    tracer = objects if isinstance(objects, Tracer) else Tracer(objects)
    return tracer.trace(origins, directions)

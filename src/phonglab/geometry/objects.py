"""Scene objects in their own *object space*: transforms, spheres, planes, boxes, meshes, mesh loading.

Objects are frozen value objects; each carries a :class:`Transform` whose :attr:`Transform.matrix` is
``world_from_object``. `triangles` tessellates the objects traced as triangles (boxes, rectangles, meshes);
`phonglab.geometry.trace` intersects them all. trimesh is imported only when a mesh file other than a plain
OBJ (`phonglab.geometry.obj`) is loaded.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._validate import as_integer, as_positive, as_triple
from ..errors import InputError

__all__ = [
    "Box",
    "Mesh",
    "MeshFile",
    "Plane",
    "SceneObject",
    "Sphere",
    "Transform",
    "is_triangle_object",
    "normalised",
    "face_normals",
    "plane_axes",
    "triangles",
]


# --------------------------------------------------------------------------------------
# Validation helpers


def _positive_vector(name: str, value: object, length: int) -> tuple[float, ...]:
    """Return ``value`` as ``length`` positive finite floats, or raise `InputError` keyed ``name``."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"expected {length} positive finite numbers", key=name, value=value) from None
    if array.shape != (length,) or not np.all(np.isfinite(array)) or not np.all(array > 0.0):
        raise InputError(f"expected {length} positive finite numbers", key=name, value=value)
    return tuple(float(c) for c in array)


def _validate_materials(obj) -> None:
    object.__setattr__(obj, "material_id", as_integer(obj.material_id, "material_id", 0))
    object.__setattr__(
        obj, "back_material_id", as_integer(obj.back_material_id, "back_material_id", -1)
    )
    if not isinstance(obj.transform, Transform):
        raise InputError("expected a Transform", key="transform", value=obj.transform)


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


_LARGEST_COORDINATE = float(np.finfo(np.float32).max)
"""The largest magnitude of a mesh coordinate (the kernel and the triangle tracer compute in float32)."""

_SMALLEST_SCALE = 1.0 / _LARGEST_COORDINATE
"""The least magnitude of a scale factor: the inverse transform divides by it."""

MAX_MESH_BYTES = 2**30
"""The largest OBJ file whose ``usemtl`` groups are read, in bytes: 1 GiB."""

_LARGEST_MERGED = 1e10
"""The largest coordinate of a mesh whose coincident vertices are merged: trimesh compares them as int64
multiples of 1e-8."""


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
        if any(abs(c) < _SMALLEST_SCALE for c in scale):
            raise InputError(f"must be non-zero, at least {_SMALLEST_SCALE:.7g} in magnitude (1 / scale must fit "
                             "float32)", key="scale", value=self.scale)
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
        object.__setattr__(self, "radius", as_positive(self.radius, "radius"))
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
            raise InputError("must be non-zero", key="normal", value=self.normal)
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


@dataclass(frozen=True)
class MeshFile:
    """Where a `Mesh` came from: a scene's mesh entry, ``{type = "mesh", path = …, material = …}``.

    Parameters
    ----------
    path : Path
        The mesh file as opened.
    material_id : int or None
        The entry's material (of the faces before an OBJ's first ``usemtl``), ``None`` for none. The parts
        `load_mesh_parts` reads from one file share one `MeshFile`.
    """

    path: Path
    material_id: int | None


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
    origin : MeshFile or None
        The file entry it was read from (`load_mesh`, `load_mesh_parts`), for writing the scene back;
        ``None`` for a mesh built from arrays.

    Stored arrays are float64 / int32 copies marked read-only.
    """

    vertices: np.ndarray
    faces: np.ndarray
    vertex_normals: np.ndarray | None = None
    smooth: bool = True
    material_id: int = 0
    back_material_id: int = -1
    transform: Transform = field(default_factory=Transform)
    origin: MeshFile | None = None

    def __post_init__(self) -> None:
        vertices = np.array(self.vertices, dtype=np.float64)
        if vertices.ndim != 2 or vertices.shape[1] != 3:
            raise InputError("must be a (V, 3) array", key="vertices", value=f"shape {vertices.shape}")
        bad = ~np.all(np.abs(vertices) <= _LARGEST_COORDINATE, axis=1)  # NaN too
        if bad.any():
            raise InputError(f"{int(bad.sum())} of {len(vertices)} vertices are NaN, infinite or beyond float32's "
                             f"range, the first is vertex {int(np.argmax(bad))}", key="vertices",
                             value=vertices[np.argmax(bad)].tolist())
        faces = np.asarray(self.faces)
        if faces.ndim != 2 or faces.shape[1] != 3 or not np.issubdtype(faces.dtype, np.integer):
            raise InputError("must be an integer (F, 3) array", key="faces",
                             value=f"shape {faces.shape} and dtype {faces.dtype}")
        if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
            raise InputError(f"must index vertices 0..{len(vertices) - 1}", key="faces",
                             value=f"indices {faces.min()}..{faces.max()}")
        faces = faces.astype(np.int32)
        if self.vertex_normals is None:
            normals = _area_weighted_normals(vertices, faces)
        else:
            normals = np.array(self.vertex_normals, dtype=np.float64)
            if normals.shape != vertices.shape or not np.all(np.isfinite(normals)):
                raise InputError(f"must be a finite {vertices.shape} array", key="vertex_normals",
                                 value=f"shape {normals.shape}")
            normals = normalised(normals)
        for name, array in (("vertices", vertices), ("faces", faces), ("vertex_normals", normals)):
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        object.__setattr__(self, "smooth", bool(self.smooth))
        _validate_materials(self)


SceneObject = Sphere | Plane | Box | Mesh


def normalised(vectors: np.ndarray) -> np.ndarray:
    """Unit vectors along the last axis; zero vectors stay zero."""
    length = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return np.divide(vectors, length, out=np.zeros_like(vectors), where=length > 0.0)


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unnormalised face normals ``(b - a) x (c - a)``, length = twice the area, (F, 3)."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return np.cross(b - a, c - a)


def _area_weighted_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Vertex normals as area-weighted sums of incident face normals, normalised, (V, 3)."""
    weighted = face_normals(vertices, faces)
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], weighted)
    return normalised(normals)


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


def triangles(obj) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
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


def is_triangle_object(obj) -> bool:
    """Whether ``obj`` is traced as triangles: a mesh, a box or a rectangular plane."""
    return isinstance(obj, (Mesh, Box)) or (isinstance(obj, Plane) and obj.size is not None)

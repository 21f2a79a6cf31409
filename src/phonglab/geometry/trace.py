"""Primary visibility: ``trace`` finds the nearest hit of every ray over all objects -> `GBuffer`.

How each kind of object is intersected:

- :class:`Sphere` and infinite :class:`Plane`: analytically, in float64, in a compiled
  (numba) kernel. A sphere under a non-uniform scale is an ellipsoid and is still exact.
- :class:`Mesh`, :class:`Box` and rectangular :class:`Plane`: as triangles in one Embree
  BVH (float32; embreex is imported only when there are triangles). The distance of each
  triangle hit is then recomputed in float64 against the triangle's plane, so hit points
  are accurate to float64 rounding of that plane.

Normals are transformed with the inverse transpose of ``world_from_object`` and
renormalised. ``N`` and ``Ng`` are the surface's *outward* normals (for a mesh the side
from which its faces wind counter-clockwise, for a plane the side its ``normal`` points
to); they are **not** flipped towards the viewer: ``front_facing`` says which side a ray
hit, and two-sided shading flips ``N`` where it is false.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from .objects import Box, Mesh, Plane, SceneObject, Sphere, face_normals, is_triangle_object, normalised, triangles

__all__ = ["GBuffer", "Hits", "Tracer", "trace"]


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


@dataclass(frozen=True, eq=False)
class Hits:
    """The hits of n rays in the compact layout `shade` reads: the k hit rays' records, in ray order.

    Attributes
    ----------
    mask : numpy.ndarray, (n,) bool
        The ray hit something.
    P, N : numpy.ndarray, (k, 3) float32
        World-space hit point (world units) and unit outward shading normal of each hit ray.
    object_id : numpy.ndarray, (k,) int32
        Index of the hit object in the Tracer's objects.
    front_facing : numpy.ndarray, (k,) bool
        The ray hit the outside / front side.
    """

    mask: np.ndarray
    P: np.ndarray
    N: np.ndarray
    object_id: np.ndarray
    front_facing: np.ndarray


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
    tri_ng, tri_faces, tri_normals, tri_smooth, materials, back_materials, index,
    P, N, Ng, material_id, back_material_id, front_facing, mask,
):
    """Write ray ``i``'s resolved nearest hit into row ``index[i]`` of the G-buffer arrays (none where -1).

    The output arrays may be float32 or float64; every value is computed in float64 and rounded once.
    """
    n = origins.shape[0]
    for i in numba.prange(n):
        j = index[i]
        if j < 0:
            continue
        k = kind[i]
        if k < 0:
            material_id[j] = -1
            back_material_id[j] = -1
            continue
        for c in range(3):
            P[j, c] = origins[i, c] + t[i] * directions[i, c]
        if k == 0:
            p = prim[i]
            gx, gy, gz = tri_ng[p, 0], tri_ng[p, 1], tri_ng[p, 2]
            sx, sy, sz = gx, gy, gz
            if tri_smooth[p]:
                u = np.float64(bary_u[i])
                v = np.float64(bary_v[i])
                w = 1.0 - u - v
                f = tri_faces[p]
                ix = w * tri_normals[f[0], 0] + u * tri_normals[f[1], 0] + v * tri_normals[f[2], 0]
                iy = w * tri_normals[f[0], 1] + u * tri_normals[f[1], 1] + v * tri_normals[f[2], 1]
                iz = w * tri_normals[f[0], 2] + u * tri_normals[f[1], 2] + v * tri_normals[f[2], 2]
                length = math.sqrt(ix * ix + iy * iy + iz * iz)
                if length > 0.0:
                    sx, sy, sz = ix / length, iy / length, iz / length
        else:
            gx, gy, gz = analytic_normal[i, 0], analytic_normal[i, 1], analytic_normal[i, 2]
            sx, sy, sz = gx, gy, gz
        Ng[j, 0], Ng[j, 1], Ng[j, 2] = gx, gy, gz
        N[j, 0], N[j, 1], N[j, 2] = sx, sy, sz
        material_id[j] = materials[obj[i]]
        back_material_id[j] = back_materials[obj[i]]
        front_facing[j] = (gx * directions[i, 0] + gy * directions[i, 1] + gz * directions[i, 2]) < 0.0
        mask[j] = True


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
        self._object_ids = np.arange(max(1, len(objects)), dtype=np.int32)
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
        vertices, faces, normals, geometric, smooth, owner = [], [], [], [], [], []
        offset = 0
        for index, obj in enumerate(self.objects):
            if not is_triangle_object(obj):
                continue
            v, f, vn, is_smooth = triangles(obj)
            world_from_object = obj.transform.matrix
            normal_matrix = obj.transform.normal_matrix
            vertices.append(v @ world_from_object[:3, :3].T + world_from_object[:3, 3])
            normals.append(normalised(vn @ normal_matrix.T))
            geometric.append(normalised(face_normals(v, f) @ normal_matrix.T))
            faces.append(f + offset)
            smooth.append(np.full(len(f), is_smooth))
            owner.append(np.full(len(f), index, dtype=np.int32))
            offset += len(v)
        if faces:
            self._tri_vertices = np.concatenate(vertices)
            self._tri_faces = np.ascontiguousarray(np.concatenate(faces), dtype=np.int32)
            self._tri_normals = np.concatenate(normals)
            self._tri_ng = np.concatenate(geometric)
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

    def _embree(self, origins32: np.ndarray, directions32: np.ndarray):
        """Embree nearest hits of (n, 3) contiguous float32 rays: ``(prim, t, u, v)`` per ray, int32 / float32.

        One call: embreex holds the GIL, so threads around it would only add copies.
        """
        n = len(origins32)
        if self._scene is None or n == 0:
            zeros = np.zeros(n, dtype=np.float32)
            return np.full(n, -1, dtype=np.int32), np.full(n, np.inf, np.float32), zeros, zeros
        result = self._scene.run(origins32, directions32, output=1)
        return result["primID"], result["tfar"], result["u"], result["v"]

    def _nearest(self, o: np.ndarray, d: np.ndarray, o32: np.ndarray, d32: np.ndarray):
        """`_fill`'s first 13 arguments: the rays, and the nearest hit of each (``t``, object, kind ...).

        ``o``, ``d`` are (n, 3) contiguous float64 rays, ``o32``, ``d32`` the same as float32 for Embree.
        """
        n = len(o)
        prim, tri_t, bary_u, bary_v = self._embree(o32, d32)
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
        return (o, d, t, obj, kind, analytic_normal, prim, bary_u, bary_v,
                self._tri_ng, self._tri_faces, self._tri_normals, self._tri_smooth)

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
        nearest = self._nearest(o, d, o.astype(np.float32), d.astype(np.float32))
        t, obj = nearest[2], nearest[3]
        P = np.zeros((n, 3))
        N = np.zeros((n, 3))
        Ng = np.zeros((n, 3))
        material_id = np.empty(n, dtype=np.int32)
        back_material_id = np.empty(n, dtype=np.int32)
        front_facing = np.zeros(n, dtype=bool)
        mask = np.zeros(n, dtype=bool)
        _fill(
            *nearest, self._materials, self._back_materials, np.arange(n, dtype=np.int64),
            P, N, Ng, material_id, back_material_id, front_facing, mask,
        )
        return GBuffer(
            P=P.reshape(shape + (3,)),
            N=N.reshape(shape + (3,)),
            Ng=Ng.reshape(shape + (3,)),
            V=normalised(-d).reshape(shape + (3,)),
            t=t.reshape(shape),
            material_id=material_id.reshape(shape),
            back_material_id=back_material_id.reshape(shape),
            object_id=obj.reshape(shape),
            front_facing=front_facing.reshape(shape),
            mask=mask.reshape(shape),
        )

    def trace_hits(self, origins: np.ndarray, directions: np.ndarray, origins32: np.ndarray,
                   directions32: np.ndarray) -> Hits:
        """The hits of (n, 3) rays in the compact float32 layout `shade` reads (the frame path's trace).

        Parameters
        ----------
        origins, directions
            (n, 3) contiguous float64 world-space rays (unit directions), e.g. from `rays.band_rays`.
        origins32, directions32
            The same rays as contiguous float32 (Embree's input).
        """
        nearest = self._nearest(origins, directions, origins32, directions32)
        mask = nearest[4] >= 0  # kind
        index = np.cumsum(mask, dtype=np.int64) - 1
        index[~mask] = -1
        k = int(np.count_nonzero(mask))
        P, N, Ng = (np.empty((k, 3), np.float32) for _ in range(3))
        object_id, scratch = np.empty(k, np.int32), np.empty(k, np.int32)
        front_facing, hit = np.empty(k, bool), np.empty(k, bool)
        _fill(*nearest, self._object_ids, self._object_ids, index, P, N, Ng, object_id, scratch, front_facing, hit)
        return Hits(mask, P, N, object_id, front_facing)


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

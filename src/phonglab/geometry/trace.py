"""Primary visibility: the nearest hit of every ray over all objects -> `GBuffer`, or `BandHits` for a frame.

How each kind of object is intersected:

- :class:`Sphere` and infinite :class:`Plane`: analytically, in float64, in compiled (numba)
  code. A sphere under a non-uniform scale is an ellipsoid and is still exact.
- :class:`Mesh`, :class:`Box` and rectangular :class:`Plane`: as triangles in one Embree
  BVH (float32; `_embree`, 16 rays at a time, called from the same compiled loop). The
  distance of each triangle hit is then recomputed in float64 against the triangle's plane,
  so hit points are accurate to float64 rounding of that plane.

Normals are transformed with the inverse transpose of ``world_from_object`` and
renormalised. ``N`` and ``Ng`` are the surface's *outward* normals (for a mesh the side
from which its faces wind counter-clockwise, for a plane the side its ``normal`` points
to); they are **not** flipped towards the viewer: ``front_facing`` says which side a ray
hit, and two-sided shading flips ``N`` where it is false.

`Tracer.trace` traces given float64 rays into a `GBuffer`; `Tracer.trace_band` is the frame
path: it generates a band of camera rays in registers (`camera.generate_rays`' formula) and writes the
compact float32 hits `shade` reads. Both release the GIL, so threads can trace bands at once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numba
import numpy as np

from . import _embree
from .camera import Camera, OrthographicCamera, PerspectiveCamera
from .objects import Box, Mesh, Plane, SceneObject, Sphere, face_normals, is_triangle_object, normalised, triangles

__all__ = ["BandHits", "GBuffer", "Tracer", "trace"]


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
class BandHits:
    """The arrays `Tracer.trace_band` writes for a band of rows × width pixels × S samples (n rays).

    Attributes
    ----------
    mask : numpy.ndarray, (n,) bool
        The ray hit something, rays in (row, column, sample) order.
    alpha : numpy.ndarray, (rows · width,) float32
        Each pixel's coverage: the fraction of its S samples that hit something.
    P, N : numpy.ndarray, (≥ k, 3) float32
        World-space hit point (world units) and unit outward shading normal of each of the k hit rays, in ray
        order (the layout `shade` reads); rows from k on are left as they are.
    object_id : numpy.ndarray, (≥ k,) int32
        Index of the hit object in the Tracer's objects.
    front_facing : numpy.ndarray, (≥ k,) bool
        The ray hit the outside / front side.
    """

    mask: np.ndarray
    alpha: np.ndarray
    P: np.ndarray
    N: np.ndarray
    object_id: np.ndarray
    front_facing: np.ndarray


# --------------------------------------------------------------------------------------
# The compiled kernel

_PACKET, _FAR, _INVALID_ID = _embree.PACKET, _embree.FAR, _embree.INVALID_ID
_ORG_X, _ORG_Y, _ORG_Z = (_embree.ORG + c * _embree.PACKET for c in range(3))
_DIR_X, _DIR_Y, _DIR_Z = (_embree.DIR + c * _embree.PACKET for c in range(3))
_TFAR, _U, _V, _PRIM_ID, _GEOM_ID, _INST_ID = (_embree.TFAR, _embree.U, _embree.V, _embree.PRIM_ID, _embree.GEOM_ID,
                                               _embree.INST_ID)
_RAYHIT_BYTES, _ARGS_BYTES = 4 * _embree.RAYHIT, 4 * _embree.ARGS
"""A packet's words (`_embree.new_packet`), as `_trace` indexes them; x, y, z of ray i at ``_ORG_X + i`` …"""


def ray_frame(camera: Camera) -> tuple[np.ndarray, float, float, bool]:
    """The camera as `_trace` reads it.

    Returns
    -------
    frame
        (4, 4) float64 ``world_from_camera`` (columns: right, up, backward, position).
    spread_origin, spread_direction
        Image-plane offset scale of the origins (half an orthographic view's height, world units) and of the
        directions (tan of half a perspective camera's field of view); the other one is 0.
    normalise
        Whether the directions are normalised (perspective).
    """
    frame = np.ascontiguousarray(camera.world_from_camera, dtype=np.float64)
    if isinstance(camera, PerspectiveCamera):
        return frame, 0.0, math.tan(math.radians(camera.fov) / 2.0), True
    if isinstance(camera, OrthographicCamera):
        return frame, camera.height / 2.0, 0.0, False
    raise TypeError(f"camera must be a PerspectiveCamera or OrthographicCamera, got {camera!r}")


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _trace(camera, band, origins, directions, scene, scratch, triangles, analytic,
           mask, alpha, P, N, object_id, front_facing, t, Ng, V):
    """Trace rays 16 at a time: Embree's nearest triangle, then the analytic objects, in float64.

    The rays: with ``origins`` None, the camera rays of a band of rows (``camera``: `ray_frame`'s; ``band``:
    width, height, n, top, rows), generated here by `camera.generate_rays`' formula, in (row, column, sample)
    order; else ``origins``, ``directions`` (n, 3) float64 (``camera`` and ``band`` unused, ``alpha`` None).

    The outputs: ``mask`` for every ray, ``alpha`` (camera rays) each pixel's coverage. With ``t`` None (the
    frame) ``P``, ``N``, ``object_id`` and ``front_facing`` are written for the k hit rays in ray order (``P``,
    ``N`` float32); else (a `GBuffer`) every output has a row per ray, and ``t`` (inf, object -1 where
    missed), ``Ng`` and ``V`` (-d / |d|, 0 for d = 0) are written too, ``P``, ``N``, ``Ng`` only where hit.
    Returns k. The None arguments select what is compiled (numba prunes the branches they rule out).

    ``scene`` is the Embree scene's handle (0: no triangles), ``scratch`` `Tracer._scratch`'s, ``triangles``
    and ``analytic`` `Tracer`'s packed arrays. A triangle's ``t`` is recomputed in float64 against its plane;
    a sphere's object-space origin is computed once for rays that share an origin.
    """
    floats, ints, rays, local, xs, ys = scratch  # local: the spheres' view of the origin (last_x, last_y, last_z)
    tri_planes, tri_object, tri_faces, tri_normals, tri_smooth = triangles
    spheres, sphere_object, planes, plane_object = analytic
    last_x = last_y = last_z = np.nan
    row = column = sx = sy = pixel = sample = covered = k = 0
    if origins is None:
        frame, spread_origin, spread_direction, normalise = camera
        width, height, n, top, rows = band
        per_pixel = n * n
        count = rows * width * per_pixel
        for column in range(width):  # the image-plane coordinates of the band's sample columns and rows
            for sx in range(n):
                xs[column * n + sx] = (2.0 * (column + (sx + 0.5) / n) - width) / height
        for row in range(rows):
            for sy in range(n):
                ys[row * n + sy] = (height - 2.0 * (top + row + (sy + 0.5) / n)) / height
        row = column = sx = sy = 0
    else:
        count = origins.shape[0]
    for start in range(0, count, _PACKET):
        size = _PACKET if count - start > _PACKET else count - start
        for i in range(size):
            if origins is None:
                x = xs[column * n + sx]
                y = ys[row * n + sy]
                plane = x * frame[0, 0] + y * frame[0, 1]
                ox = frame[0, 3] + spread_origin * plane
                dx = spread_direction * plane - frame[0, 2]
                plane = x * frame[1, 0] + y * frame[1, 1]
                oy = frame[1, 3] + spread_origin * plane
                dy = spread_direction * plane - frame[1, 2]
                plane = x * frame[2, 0] + y * frame[2, 1]
                oz = frame[2, 3] + spread_origin * plane
                dz = spread_direction * plane - frame[2, 2]
                if normalise:
                    length = math.sqrt(dx * dx + dy * dy + dz * dz)
                    dx /= length
                    dy /= length
                    dz /= length
                sx += 1
                if sx == n:
                    sx = 0
                    sy += 1
                    if sy == n:
                        sy = 0
                        column += 1
                        if column == width:
                            column = 0
                            row += 1
            else:
                ox = origins[start + i, 0]
                oy = origins[start + i, 1]
                oz = origins[start + i, 2]
                dx = directions[start + i, 0]
                dy = directions[start + i, 1]
                dz = directions[start + i, 2]
            rays[i, 0] = floats[_ORG_X + i] = ox
            rays[i, 1] = floats[_ORG_Y + i] = oy
            rays[i, 2] = floats[_ORG_Z + i] = oz
            rays[i, 3] = floats[_DIR_X + i] = dx
            rays[i, 4] = floats[_DIR_Y + i] = dy
            rays[i, 5] = floats[_DIR_Z + i] = dz
            floats[_TFAR + i] = _FAR
            ints[_GEOM_ID + i] = ints[_INST_ID + i] = ints[i] = _INVALID_ID
        for i in range(size, _PACKET):
            ints[i] = 0
        if scene:
            _embree.rtc_intersect16(floats.ctypes.data, scene, floats.ctypes.data + _RAYHIT_BYTES,
                                    floats.ctypes.data + _ARGS_BYTES)
        for i in range(size):
            ox = rays[i, 0]
            oy = rays[i, 1]
            oz = rays[i, 2]
            dx = rays[i, 3]
            dy = rays[i, 4]
            dz = rays[i, 5]
            if ox != last_x or oy != last_y or oz != last_z:
                for q in range(sphere_object.shape[0]):
                    x = spheres[q, 0] * ox + spheres[q, 1] * oy + spheres[q, 2] * oz + spheres[q, 3] - spheres[q, 12]
                    y = spheres[q, 4] * ox + spheres[q, 5] * oy + spheres[q, 6] * oz + spheres[q, 7] - spheres[q, 13]
                    z = spheres[q, 8] * ox + spheres[q, 9] * oy + spheres[q, 10] * oz + spheres[q, 11] - spheres[q, 14]
                    local[q, 0] = x
                    local[q, 1] = y
                    local[q, 2] = z
                    local[q, 3] = x * x + y * y + z * z - spheres[q, 15] * spheres[q, 15]
                last_x = ox
                last_y = oy
                last_z = oz
            best = np.inf
            best_object = kind = index = -1
            if scene and ints[_GEOM_ID + i] != _INVALID_ID:
                index = np.int64(ints[_PRIM_ID + i])
                kind = 0
                best_object = np.int64(tri_object[index])
                denom = dx * tri_planes[index, 3] + dy * tri_planes[index, 4] + dz * tri_planes[index, 5]
                if denom != 0.0:
                    best = ((tri_planes[index, 0] - ox) * tri_planes[index, 3]
                            + (tri_planes[index, 1] - oy) * tri_planes[index, 4]
                            + (tri_planes[index, 2] - oz) * tri_planes[index, 5]) / denom
                else:
                    best = np.float64(floats[_TFAR + i])
            for q in range(sphere_object.shape[0]):  # nearest positive root of a t² + 2 b t + c = 0
                x = spheres[q, 0] * dx + spheres[q, 1] * dy + spheres[q, 2] * dz
                y = spheres[q, 4] * dx + spheres[q, 5] * dy + spheres[q, 6] * dz
                z = spheres[q, 8] * dx + spheres[q, 9] * dy + spheres[q, 10] * dz
                a = x * x + y * y + z * z
                b = local[q, 0] * x + local[q, 1] * y + local[q, 2] * z
                disc = b * b - a * local[q, 3]
                if disc < 0.0 or a == 0.0:
                    continue
                root = math.sqrt(disc)
                h = -(b + root) if b >= 0.0 else -(b - root)  # the numerically stable pair of roots
                if h == 0.0:
                    continue
                near = h / a
                far = local[q, 3] / h
                if near > far:
                    near, far = far, near
                root = near if near > 0.0 else far if far > 0.0 else np.inf
                if root < best:
                    best = root
                    best_object = np.int64(sphere_object[q])
                    kind = 1
                    index = q
            for q in range(plane_object.shape[0]):
                denom = dx * planes[q, 3] + dy * planes[q, 4] + dz * planes[q, 5]
                if denom != 0.0:
                    root = ((planes[q, 0] - ox) * planes[q, 3] + (planes[q, 1] - oy) * planes[q, 4]
                            + (planes[q, 2] - oz) * planes[q, 5]) / denom
                    if 0.0 < root < best:
                        best = root
                        best_object = np.int64(plane_object[q])
                        kind = 2
                        index = q
            j = k if t is None else start + i
            mask[start + i] = kind >= 0
            if t is not None:
                t[j] = best
                object_id[j] = best_object
                length = math.sqrt(dx * dx + dy * dy + dz * dz)
                if length > 0.0:
                    V[j, 0] = -dx / length
                    V[j, 1] = -dy / length
                    V[j, 2] = -dz / length
            if kind >= 0:
                px = ox + best * dx
                py = oy + best * dy
                pz = oz + best * dz
                if kind == 0:
                    gx = tri_planes[index, 3]
                    gy = tri_planes[index, 4]
                    gz = tri_planes[index, 5]
                    x, y, z = gx, gy, gz
                    if tri_smooth[index]:
                        u = np.float64(floats[_U + i])
                        v = np.float64(floats[_V + i])
                        w = 1.0 - u - v
                        a = tri_faces[index, 0]
                        b = tri_faces[index, 1]
                        c = tri_faces[index, 2]
                        nx = w * tri_normals[a, 0] + u * tri_normals[b, 0] + v * tri_normals[c, 0]
                        ny = w * tri_normals[a, 1] + u * tri_normals[b, 1] + v * tri_normals[c, 1]
                        nz = w * tri_normals[a, 2] + u * tri_normals[b, 2] + v * tri_normals[c, 2]
                        length = math.sqrt(nx * nx + ny * ny + nz * nz)
                        if length > 0.0:
                            x = nx / length
                            y = ny / length
                            z = nz / length
                elif kind == 1:
                    radius = spheres[index, 15]
                    x = (spheres[index, 0] * px + spheres[index, 1] * py + spheres[index, 2] * pz + spheres[index, 3]
                         - spheres[index, 12]) / radius
                    y = (spheres[index, 4] * px + spheres[index, 5] * py + spheres[index, 6] * pz + spheres[index, 7]
                         - spheres[index, 13]) / radius
                    z = (spheres[index, 8] * px + spheres[index, 9] * py + spheres[index, 10] * pz
                         + spheres[index, 11] - spheres[index, 14]) / radius
                    nx = spheres[index, 16] * x + spheres[index, 17] * y + spheres[index, 18] * z
                    ny = spheres[index, 19] * x + spheres[index, 20] * y + spheres[index, 21] * z
                    nz = spheres[index, 22] * x + spheres[index, 23] * y + spheres[index, 24] * z
                    length = math.sqrt(nx * nx + ny * ny + nz * nz)
                    x = gx = nx / length
                    y = gy = ny / length
                    z = gz = nz / length
                else:
                    x = gx = planes[index, 3]
                    y = gy = planes[index, 4]
                    z = gz = planes[index, 5]
                P[j, 0] = px
                P[j, 1] = py
                P[j, 2] = pz
                N[j, 0] = x
                N[j, 1] = y
                N[j, 2] = z
                if Ng is not None:
                    Ng[j, 0] = gx
                    Ng[j, 1] = gy
                    Ng[j, 2] = gz
                object_id[j] = best_object
                front_facing[j] = gx * dx + gy * dy + gz * dz < 0.0
                k += 1
                covered += 1
            if alpha is not None:
                sample += 1
                if sample == per_pixel:
                    alpha[pixel] = covered / per_pixel
                    pixel += 1
                    sample = covered = 0
    return k


# --------------------------------------------------------------------------------------
# Tracer

_CHUNK = 1 << 16
"""Rays per call of `_trace` when `Tracer.trace` spreads given rays over threads."""
_NO_CAMERA, _NO_BAND = (np.zeros((4, 4)), 0.0, 0.0, False), (0, 1, 0, 0, 0)
"""`_trace`'s camera and band for given rays: unused, typed as `ray_frame`'s and a band's."""


class Tracer:
    """Objects prepared for tracing: one Embree BVH of the triangles plus packed analytic objects.

    Build once, trace many ray batches, from any number of threads at once. Not safe to share between
    processes.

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
        self._analytic = self._pack_analytic()
        self._triangles, self._scene = self._pack_triangles()

    def _pack_analytic(self) -> tuple[np.ndarray, ...]:
        """The spheres' and infinite planes' arrays, as `_trace` reads them.

        ``spheres`` (k, 25) float64: object_from_world (3 × 4, row by row), centre, radius and the normal
        matrix (3 × 3, row by row) of each; their object ids (k,) int32; ``planes`` (p, 6) float64: a world point
        and the unit world normal of each; their object ids (p,) int32.
        """
        spheres = [(i, o) for i, o in enumerate(self.objects) if isinstance(o, Sphere)]
        planes = [(i, o) for i, o in enumerate(self.objects) if isinstance(o, Plane) and o.size is None]
        sphere_rows = [np.concatenate([o.transform.object_from_world[:3].ravel(), o.center, [o.radius],
                                       o.transform.normal_matrix.ravel()]) for _, o in spheres]
        plane_rows = []
        for _, o in planes:
            normal = o.transform.normal_matrix @ np.asarray(o.normal)
            plane_rows.append(np.concatenate([(o.transform.matrix @ np.append(o.point, 1.0))[:3],
                                              normal / np.linalg.norm(normal)]))
        return (np.array(sphere_rows, dtype=np.float64).reshape(-1, 25),
                np.array([i for i, _ in spheres], dtype=np.int32),
                np.array(plane_rows, dtype=np.float64).reshape(-1, 6),
                np.array([i for i, _ in planes], dtype=np.int32))

    def _pack_triangles(self) -> tuple[tuple[np.ndarray, ...], _embree.TriangleScene | None]:
        """The triangles' arrays, as `_trace` reads them, and their Embree scene (None without triangles).

        ``planes`` (F, 6) float64: each triangle's first world vertex and unit world face normal; its object id
        (F,) int32, vertex indices (F, 3) int32, the unit world vertex normals (V, 3) float64 and each
        triangle's smooth flag (F,) bool.
        """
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
        if not faces:
            return (np.zeros((0, 6)), np.zeros(0, np.int32), np.zeros((0, 3), np.int32), np.zeros((0, 3)),
                    np.zeros(0, bool)), None
        world = np.concatenate(vertices)
        indices = np.ascontiguousarray(np.concatenate(faces), dtype=np.int32)
        planes = np.concatenate([world[indices[:, 0]], np.concatenate(geometric)], axis=1)
        packed = (planes, np.concatenate(owner), indices, np.concatenate(normals), np.concatenate(smooth))
        return packed, _embree.TriangleScene(world, indices)

    @property
    def triangle_count(self) -> int:
        """Number of triangles in the Embree BVH."""
        return len(self._triangles[1])

    @property
    def _handle(self) -> int:
        """The Embree scene for the kernels (0: none).

        Raises
        ------
        ValueError
            If the Tracer is closed.
        """
        if self._scene is None:
            if self.triangle_count:
                raise ValueError("this Tracer is closed")
            return 0
        return self._scene.handle

    def close(self) -> None:
        """Release the Embree scene now rather than when the Tracer is collected; tracing raises after."""
        if self._scene is not None:
            self._scene.close()
            self._scene = None

    def _scratch(self, band: tuple[int, int, int, int, int]) -> tuple[np.ndarray, ...]:
        """`_trace`'s working arrays, for a ``band`` of camera rays (or `_NO_BAND`).

        A packet, its rays in float64, the spheres' view of their origin, and the image-plane coordinates of
        the band's sample columns and rows.
        """
        width, _, n, _, rows = band
        return (*_embree.new_packet(), np.empty((_embree.PACKET, 6)), np.empty((len(self._analytic[1]), 4)),
                np.empty(width * n), np.empty(rows * n))

    def trace(self, origins, directions) -> GBuffer:
        """Nearest hit of each ray; see :func:`trace`."""
        origins = np.asarray(origins, dtype=np.float64)
        directions = np.asarray(directions, dtype=np.float64)
        if origins.shape[-1:] != (3,) or directions.shape != origins.shape:
            raise ValueError(
                f"origins and directions must both have shape (..., 3), got "
                f"{origins.shape} and {directions.shape}"
            )
        o = np.ascontiguousarray(origins.reshape(-1, 3))
        d = np.ascontiguousarray(directions.reshape(-1, 3))
        return self._gbuffer(_NO_CAMERA, _NO_BAND, o, d, origins.shape[:-1])

    def trace_camera(self, camera: Camera, width: int, height: int, samples: int, top: int, rows: int) -> GBuffer:
        """The `GBuffer` of the primary rays of rows ``top … top + rows − 1``, shape (rows, width, n²).

        The rays are those of `camera.generate_rays` (the same float64 formula), generated in compiled code.

        Parameters
        ----------
        camera, width, height, samples
            The camera, the picture size in pixels and n of its n × n samples per pixel.
        top, rows
            The band: its first row and its number of rows.
        """
        return self._gbuffer(ray_frame(camera), (width, height, samples, top, rows), None, None,
                             (rows, width, samples * samples))

    def _gbuffer(self, camera, band, origins: np.ndarray | None, directions: np.ndarray | None,
                 shape: tuple[int, ...]) -> GBuffer:
        """`_trace` into a new float64 `GBuffer` of leading shape ``shape``."""
        n = math.prod(shape)
        t, mask = np.empty(n), np.empty(n, dtype=bool)
        P, N, Ng, V = (np.zeros((n, 3)) for _ in range(4))
        object_id = np.empty(n, dtype=np.int32)
        front_facing = np.zeros(n, dtype=bool)
        if origins is None:
            _trace(camera, band, None, None, self._handle, self._scratch(band), self._triangles, self._analytic,
                   mask, None, P, N, object_id, front_facing, t, Ng, V)
        else:  # given rays: in chunks, on as many threads as numba's
            def chunk(first: int) -> None:
                rays = slice(first, first + _CHUNK)
                _trace(camera, band, origins[rays], directions[rays], self._handle, self._scratch(band),
                       self._triangles, self._analytic, mask[rays], None, P[rays], N[rays], object_id[rays],
                       front_facing[rays], t[rays], Ng[rays], V[rays])

            with ThreadPoolExecutor(min(numba.get_num_threads(), -(-n // _CHUNK)) or 1) as pool:
                list(pool.map(chunk, range(0, n, _CHUNK)))
        material_id, back_material_id = (np.where(mask, ids[np.maximum(object_id, 0)], -1).astype(np.int32)
                                         for ids in (self._materials, self._back_materials))
        per_ray = {"t": t, "material_id": material_id, "back_material_id": back_material_id,
                   "object_id": object_id, "front_facing": front_facing, "mask": mask}
        return GBuffer(**{name: v.reshape(shape + (3,)) for name, v in (("P", P), ("N", N), ("Ng", Ng), ("V", V))},
                       **{name: v.reshape(shape) for name, v in per_ray.items()})

    def trace_band(self, camera: Camera, width: int, height: int, samples: int, top: int, rows: int,
                   out: BandHits) -> int:
        """Trace the primary rays of rows ``top … top + rows − 1`` into ``out``: the frame path.

        The rays (those of `camera.generate_rays`, the same float64 formula) are generated, traced and
        resolved in one compiled loop, without the GIL, into the compact float32 layout `shade` reads.

        Parameters
        ----------
        camera, width, height, samples
            The camera, the picture size in pixels and n of its n × n samples per pixel.
        top, rows
            The band: its first row and its number of rows.
        out
            The band's arrays, written: see `BandHits`.

        Returns
        -------
        int
            k, the number of hit rays: the rows of ``out.P`` … written.
        """
        band = (width, height, samples, top, rows)
        return _trace(ray_frame(camera), band, None, None, self._handle, self._scratch(band), self._triangles,
                      self._analytic, out.mask, out.alpha, out.P, out.N, out.object_id, out.front_facing, None, None,
                      None)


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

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
compact float32 hits `shade` reads. Both run `_kernel.trace_packets`, which releases the GIL, so threads
can trace bands at once; for a camera's rays it skips the spheres a packet's 16 rays cannot reach.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numba
import numpy as np

from . import _embree
from ._kernel import ray_frame, trace_packets
from .camera import Camera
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
# Tracer

_CHUNK = 1 << 16
"""Rays per call of `trace_packets` when `Tracer.trace` spreads given rays over threads."""
_NO_CAMERA, _NO_BAND = (np.zeros((4, 4)), 0.0, 0.0, False), (0, 1, 0, 0, 0)
"""`trace_packets`'s camera and band for given rays: unused, typed as `ray_frame`'s and a band's."""


def _bound(sphere: Sphere) -> tuple[np.ndarray, list[float]]:
    """A sphere's world bound: its centre and 1.01 × the largest world radius of its (ellipsoid) surface.

    A ray that misses the bound misses the surface by 1 % of its radius in object space, far more than the
    rounding of `trace_packets`'s float64 test, so skipping the test for it changes no hit.
    """
    matrix = sphere.transform.matrix
    centre = matrix[:3, :3] @ np.asarray(sphere.center) + matrix[:3, 3]
    return centre, [1.01 * sphere.radius * float(np.linalg.norm(matrix[:3, :3], 2))]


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
        self._camera: tuple[Camera, tuple[np.ndarray, float, float, bool], np.ndarray] | None = None  # _camera_setup

    def _pack_analytic(self) -> tuple[np.ndarray, ...]:
        """The spheres' and infinite planes' arrays, as `trace_packets` reads them.

        ``spheres`` (k, 25) float64: object_from_world (3 × 4, row by row), centre, radius and the normal
        matrix (3 × 3, row by row) of each; their object ids (k,) int32; ``planes`` (p, 6) float64: a world point
        and the unit world normal of each; their object ids (p,) int32.
        """
        spheres = [(i, o) for i, o in enumerate(self.objects) if isinstance(o, Sphere)]
        planes = [(i, o) for i, o in enumerate(self.objects) if isinstance(o, Plane) and o.size is None]
        sphere_rows = [np.concatenate([o.transform.object_from_world[:3].ravel(), o.center, [o.radius],
                                       o.transform.normal_matrix.ravel(), *_bound(o)]) for _, o in spheres]
        plane_rows = []
        for _, o in planes:
            normal = o.transform.normal_matrix @ np.asarray(o.normal)
            plane_rows.append(np.concatenate([(o.transform.matrix @ np.append(o.point, 1.0))[:3],
                                              normal / np.linalg.norm(normal)]))
        return (np.array(sphere_rows, dtype=np.float64).reshape(-1, 29),
                np.array([i for i, _ in spheres], dtype=np.int32),
                np.array(plane_rows, dtype=np.float64).reshape(-1, 6),
                np.array([i for i, _ in planes], dtype=np.int32))

    def _pack_triangles(self) -> tuple[tuple[np.ndarray, ...], _embree.TriangleScene | None]:
        """The triangles' arrays, as `trace_packets` reads them, and their Embree scene (None without triangles).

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

    def _scratch(self, band: tuple[int, int, int, int, int], cones: np.ndarray | None = None) -> tuple:
        """`trace_packets`' working arrays, for a ``band`` of camera rays (or `_NO_BAND`).

        A packet, its rays in float64, the spheres' view of their origin, their `_cones` from ``origin`` (the
        camera's, for a perspective camera), the indices of the spheres a packet is tested against, and the
        image-plane coordinates of the band's sample columns and rows.
        """
        width, _, n, _, rows = band
        spheres = len(self._analytic[1])
        return (*_embree.new_packet(), np.empty((_embree.PACKET, 6)), np.empty((spheres, 4)),
                self._cones(None) if cones is None else cones, np.empty(spheres, np.int64), np.empty(width * n),
                np.empty(rows * n))

    def _cones(self, origin: np.ndarray | None) -> np.ndarray:
        """The cones of directions from ``origin`` that meet the spheres' bounds (`_bound`).

        (spheres, 5) float64: each cone's unit axis, cosine and sine; sine 0 where the sphere is not to be
        skipped (``origin`` None, inside the bound, or more than 10⁶ radii away in object space, where rounding
        could decide a hit).
        """
        spheres = self._analytic[0]
        cones = np.zeros((len(spheres), 5))
        if origin is None or not len(spheres):
            return cones
        axis = spheres[:, 25:28] - origin
        distance = np.linalg.norm(axis, axis=1)
        local = spheres[:, 0:12].reshape(-1, 3, 4) @ np.append(origin, 1.0) - spheres[:, 12:15]
        sine = spheres[:, 28] / distance
        skip = (sine < 1.0) & (np.sum(local * local, axis=1) < 1e12 * spheres[:, 15] ** 2)
        cones[skip, :3] = axis[skip] / distance[skip, None]
        cones[skip, 3] = np.sqrt(1.0 - sine[skip] ** 2)
        cones[skip, 4] = sine[skip]
        return cones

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
        return self._gbuffer(self._camera_setup(camera)[0], (width, height, samples, top, rows), None, None,
                             (rows, width, samples * samples))

    def _gbuffer(self, camera, band, origins: np.ndarray | None, directions: np.ndarray | None,
                 shape: tuple[int, ...]) -> GBuffer:
        """`trace_packets` into a new float64 `GBuffer` of leading shape ``shape``."""
        n = math.prod(shape)
        t, mask = np.empty(n), np.empty(n, dtype=bool)
        P, N, Ng, V = (np.zeros((n, 3)) for _ in range(4))
        object_id = np.empty(n, dtype=np.int32)
        front_facing = np.zeros(n, dtype=bool)

        def run(rays: slice) -> None:
            trace_packets(camera, band, None if origins is None else origins[rays],
                          None if directions is None else directions[rays], self._handle, self._scratch(band),
                          self._triangles, self._analytic, mask[rays], None, P[rays], N[rays], object_id[rays],
                          front_facing[rays], t[rays], Ng[rays], V[rays])

        if origins is None:
            run(slice(None))
        else:  # given rays: in chunks, on as many threads as numba's
            with ThreadPoolExecutor(min(numba.get_num_threads(), -(-n // _CHUNK)) or 1) as pool:
                list(pool.map(lambda first: run(slice(first, first + _CHUNK)), range(0, n, _CHUNK)))
        material_id, back_material_id = (np.where(mask, ids[np.maximum(object_id, 0)], -1).astype(np.int32)
                                         for ids in (self._materials, self._back_materials))
        per_ray = {"t": t, "material_id": material_id, "back_material_id": back_material_id,
                   "object_id": object_id, "front_facing": front_facing, "mask": mask}
        return GBuffer(**{name: v.reshape(shape + (3,)) for name, v in (("P", P), ("N", N), ("Ng", Ng), ("V", V))},
                       **{name: v.reshape(shape) for name, v in per_ray.items()})

    def _camera_setup(self, camera: Camera) -> tuple[tuple[np.ndarray, float, float, bool], np.ndarray]:
        """`ray_frame` of ``camera`` and the spheres' `_cones` from its position, made once for a frame's bands.

        Kept for the last camera asked about (cameras are frozen: the same object, the same values).
        """
        kept = self._camera
        if kept is None or kept[0] is not camera:
            frame = ray_frame(camera)
            origin = frame[0][:3, 3] if frame[3] else None  # a perspective camera's rays share its position
            kept = self._camera = (camera, frame, self._cones(origin))
        return kept[1], kept[2]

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
        frame, cones = self._camera_setup(camera)
        return trace_packets(frame, band, None, None, self._handle, self._scratch(band, cones), self._triangles,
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
        Arrays with the rays' leading shape ``(...)``. Hits require ``t > 0`` (``t ≥ 0`` on triangles: Embree's
        tnear 0).
    """
    tracer = objects if isinstance(objects, Tracer) else Tracer(objects)
    return tracer.trace(origins, directions)

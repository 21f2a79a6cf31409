"""The compiled kernel of `trace`: rays 16 at a time through Embree, then the analytic objects, in float64.

`trace_packets` is the one loop behind `trace.Tracer.trace` (given rays into a float64 `trace.GBuffer`),
`trace.Tracer.trace_camera` (a band of camera rays into one) and `trace.Tracer.trace_band` (the frame path: a
band of camera rays, generated here, into the compact float32 hits `shade` reads). It releases the GIL.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import _embree
from .camera import Camera, OrthographicCamera, PerspectiveCamera

__all__ = ["ray_frame", "trace_packets"]

_PACKET, _FAR, _INVALID_ID = _embree.PACKET, _embree.FAR, _embree.INVALID_ID
_ORG_X, _ORG_Y, _ORG_Z = (_embree.ORG + c * _embree.PACKET for c in range(3))
_DIR_X, _DIR_Y, _DIR_Z = (_embree.DIR + c * _embree.PACKET for c in range(3))
_TFAR, _U, _V, _PRIM_ID, _GEOM_ID, _INST_ID = (_embree.TFAR, _embree.U, _embree.V, _embree.PRIM_ID, _embree.GEOM_ID,
                                               _embree.INST_ID)
_RAYHIT_BYTES, _ARGS_BYTES = 4 * _embree.RAYHIT, 4 * _embree.ARGS
"""A packet's words (`_embree.new_packet`), as `trace_packets` indexes them; x, y, z of ray i at ``_ORG_X + i`` …"""


def ray_frame(camera: Camera) -> tuple[np.ndarray, float, float, bool]:
    """The camera as `trace_packets` reads it.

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
def trace_packets(camera, band, origins, directions, scene, scratch, triangles, analytic,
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

    ``scene`` is the Embree scene's handle (0: no triangles), ``scratch`` `trace.Tracer._scratch`'s, ``triangles``
    and ``analytic`` `trace.Tracer`'s packed arrays. A triangle's ``t`` is recomputed in float64 against its
    plane; a sphere's object-space origin is computed once for rays that share an origin. For a perspective
    camera's rays (unit, from one origin) a sphere is not tested against a packet whose cone of directions
    misses the sphere's cone (``cones``: `trace.Tracer._cones`) by a margin: no ray of it could hit the sphere.
    """
    floats, ints, rays, local, cones, tested, xs, ys = scratch  # local: the spheres' view of (last_x, last_y, last_z)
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
    cull = origins is None and normalise  # a perspective camera's rays: unit, from one origin
    spheres_tested = sphere_object.shape[0]  # a packet's rays are tested against spheres tested[:spheres_tested]
    for q in range(spheres_tested):
        tested[q] = q
    if cull:  # the one origin (frame[:, 3] + 0 × plane), stored once: Embree leaves a packet's origins as they are
        for i in range(_PACKET):
            rays[i, 0] = floats[_ORG_X + i] = frame[0, 3]
            rays[i, 1] = floats[_ORG_Y + i] = frame[1, 3]
            rays[i, 2] = floats[_ORG_Z + i] = frame[2, 3]
    for start in range(0, count, _PACKET):
        size = _PACKET if count - start > _PACKET else count - start
        ax = ay = az = 0.0  # the packet's mean direction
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
                    inverse = 1.0 / math.sqrt(dx * dx + dy * dy + dz * dz)
                    dx *= inverse
                    dy *= inverse
                    dz *= inverse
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
            if not cull:
                rays[i, 0] = floats[_ORG_X + i] = ox
                rays[i, 1] = floats[_ORG_Y + i] = oy
                rays[i, 2] = floats[_ORG_Z + i] = oz
            rays[i, 3] = floats[_DIR_X + i] = dx
            rays[i, 4] = floats[_DIR_Y + i] = dy
            rays[i, 5] = floats[_DIR_Z + i] = dz
            floats[_TFAR + i] = _FAR
            ints[_GEOM_ID + i] = ints[_INST_ID + i] = ints[i] = _INVALID_ID
            ax += dx
            ay += dy
            az += dz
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
            if i == 0 and cull:  # leave out the spheres no ray of the packet can hit: outside its cone by a margin
                inverse = 1.0 / math.sqrt(ax * ax + ay * ay + az * az)  # the margin covers its rounding
                cosine = 1.0
                for r in range(size):
                    c = (rays[r, 3] * ax + rays[r, 4] * ay + rays[r, 5] * az) * inverse
                    cosine = c if c < cosine else cosine
                sine = math.sqrt(1.0 - cosine * cosine) if cosine < 1.0 else 0.0
                spheres_tested = 0
                for q in range(sphere_object.shape[0]):
                    if not (cosine > 0.0 and cones[q, 4] > 0.0 and (
                            (ax * cones[q, 0] + ay * cones[q, 1] + az * cones[q, 2]) * inverse
                            < cones[q, 3] * cosine - cones[q, 4] * sine - 1e-9)):
                        tested[spheres_tested] = q
                        spheres_tested += 1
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
            for m in range(spheres_tested):  # nearest positive root of a t² + 2 b t + c = 0
                q = tested[m]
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

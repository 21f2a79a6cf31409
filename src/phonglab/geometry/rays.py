"""Primary rays for a band of picture rows, generated in compiled code: the frame path's `camera.generate_rays`.

`band_rays` writes the same rays as `camera.generate_rays` (the same float64 formula, sample by sample) for
rows ``top … top + rows − 1`` only, so a render never holds the whole picture's rays: float64 for the exact
analytic intersections and float32 copies for Embree, in the (row, column, sample) order of the G-buffer.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .camera import Camera, OrthographicCamera, PerspectiveCamera

__all__ = ["band_rays", "ray_frame"]


def ray_frame(camera: Camera) -> tuple[np.ndarray, float, float, bool]:
    """The camera as `band_rays` reads it.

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


@numba.njit(parallel=True, cache=True)
def _band_rays(frame, spread_origin, spread_direction, normalise, width, height, n, top, o64, d64, o32, d32):
    """Write the rays of the band's samples; see `band_rays`."""
    per_row = width * n * n
    for i in numba.prange(o64.shape[0]):
        row = top + i // per_row
        column = (i % per_row) // (n * n)
        s = i % (n * n)
        x = (2.0 * (column + ((s % n) + 0.5) / n) - width) / height
        y = (height - 2.0 * (row + ((s // n) + 0.5) / n)) / height
        for c in range(3):
            plane = x * frame[c, 0] + y * frame[c, 1]
            o64[i, c] = frame[c, 3] + spread_origin * plane
            d64[i, c] = spread_direction * plane - frame[c, 2]
        if normalise:
            length = math.sqrt(d64[i, 0] * d64[i, 0] + d64[i, 1] * d64[i, 1] + d64[i, 2] * d64[i, 2])
            for c in range(3):
                d64[i, c] /= length
        for c in range(3):
            o32[i, c] = o64[i, c]
            d32[i, c] = d64[i, c]


def band_rays(camera: Camera, width: int, height: int, samples: int, top: int, rows: int):
    """Primary rays of rows ``top … top + rows − 1``, as `camera.generate_rays` gives them for those rows.

    Parameters
    ----------
    camera
        The camera.
    width, height
        Picture size in pixels.
    samples
        n of the n × n stratified samples per pixel.
    top, rows
        The band: its first row and its number of rows.

    Returns
    -------
    origins, directions
        (rows · width · n², 3) float64 world-space origins (world units) and unit directions, in
        (row, column, sample) order.
    origins32, directions32
        The same as contiguous float32 arrays (Embree's input).
    """
    frame, spread_origin, spread_direction, normalise = ray_frame(camera)
    count = rows * width * samples * samples
    o64, d64 = np.empty((count, 3)), np.empty((count, 3))
    o32, d32 = np.empty((count, 3), np.float32), np.empty((count, 3), np.float32)
    _band_rays(frame, spread_origin, spread_direction, normalise, width, height, samples, top, o64, d64, o32, d32)
    return o64, d64, o32, d32

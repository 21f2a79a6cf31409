"""Shared helpers of the geometry tests: one traced ray, one triangle."""

from __future__ import annotations

import numpy as np

from phonglab.geometry.objects import Mesh
from phonglab.geometry.trace import GBuffer, trace


def ray(objects, origin, direction) -> GBuffer:
    """Trace one ray; direction is normalised."""
    direction = np.asarray(direction, dtype=np.float64)
    return trace(objects, np.asarray(origin, dtype=np.float64), direction / np.linalg.norm(direction))


def triangle_mesh(**kwargs) -> Mesh:
    """One counter-clockwise triangle in z = 0 facing +z."""
    vertices = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
    return Mesh(vertices, np.array([[0, 1, 2]]), **kwargs)

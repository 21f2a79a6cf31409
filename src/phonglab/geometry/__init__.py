"""Geometry: cameras, objects (transforms, shapes, mesh loading) and tracing to a G-buffer."""

from .camera import PerspectiveCamera, OrthographicCamera, Camera, generate_rays, subpixel_offsets
from .objects import (
    Transform,
    Sphere,
    Plane,
    Box,
    Mesh,
    SceneObject,
    load_mesh,
    GBuffer,
    Tracer,
    trace,
    plane_axes,
)

__all__ = [
    "PerspectiveCamera",
    "OrthographicCamera",
    "Camera",
    "generate_rays",
    "subpixel_offsets",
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

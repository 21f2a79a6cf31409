"""Perspective and orthographic cameras and the primary rays through their pixels.

Camera space follows OpenGL eye space: the camera sits at the origin, looks down
``-z``, ``+y`` is up in the picture and ``+x`` is to the right. ``world_from_camera``
maps camera-space points to world space.

Image conventions: row 0 is the **top** of the picture, column 0 the left edge, pixels
are square and the aspect ratio is ``width / height``.

Rays are returned in **float64** so that hit points and normals computed downstream
are as accurate as the intersection routines allow (the triangle tracer narrows them
to float32 itself).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import as_positive, as_scalar, as_triple
from ..errors import InputError

__all__ = [
    "PerspectiveCamera",
    "OrthographicCamera",
    "Camera",
    "exr_world_to_camera",
    "exr_world_to_ndc",
    "generate_rays",
    "subpixel_offsets",
]


MIN_FOV = 1e-3
"""The narrowest field of view, degrees (and 180 − MIN_FOV the widest): the projection divides by tan(fov/2)."""

_MIN_DISTANCE = 1e-6
"""The least distance from position to look_at, relative to max(1, |position|)."""


def _norm(vector: object) -> float:
    """Euclidean length of a float64 vector, without overflow or underflow in the squares."""
    array = np.asarray(vector, dtype=np.float64)
    largest = float(np.max(np.abs(array)))
    return 0.0 if largest == 0.0 else largest * float(np.linalg.norm(array / largest))


def _unit(vector: np.ndarray) -> np.ndarray | None:
    """``vector`` scaled to unit length, or None for a zero (or non-finite) vector."""
    largest = float(np.max(np.abs(vector)))
    if not 0.0 < largest < math.inf:
        return None
    scaled = vector / largest
    return scaled / np.linalg.norm(scaled)


@dataclass(frozen=True)
class _CameraFrame:
    """The fields and frame construction shared by cameras defined by position, look_at and up."""

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)

    def _validate_frame(self) -> None:
        """Check position, look_at and up; raises `InputError` keyed by the offending parameter."""
        position = as_triple(self.position, "position")
        look_at = as_triple(self.look_at, "look_at")
        up = as_triple(self.up, "up")
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "look_at", look_at)
        object.__setattr__(self, "up", up)
        offset = np.subtract(look_at, position)  # float64: no overflow for float32-range inputs
        forward = _unit(offset)
        if forward is None or _norm(offset) <= _MIN_DISTANCE * max(1.0, _norm(position)):
            raise InputError(f"must be farther from position {position!r} than {_MIN_DISTANCE:g} × max(1, "
                             "|position|) (the view direction is lost to rounding)", key="look_at", value=look_at)
        unit_up = _unit(np.asarray(up))
        if unit_up is None:
            raise InputError("must be a non-zero vector", key="up", value=up)
        if np.linalg.norm(np.cross(forward, unit_up)) < 1e-9:
            raise InputError(f"must not be parallel to the view direction {tuple(float(c) for c in forward)!r}",
                             key="up", value=up)

    @property
    def view_direction(self) -> np.ndarray:
        """Unit world-space direction the camera looks along, shape (3,)."""
        forward = _unit(np.subtract(self.look_at, self.position))
        assert forward is not None  # checked by _validate_frame
        return forward

    @property
    def world_from_camera(self) -> np.ndarray:
        """Rigid 4x4 matrix taking camera-space points (OpenGL eye space) to world space.

        Columns are the world-space right (``+x``), true up (``+y``), backward (``+z``,
        opposite to :attr:`view_direction`) axes and the camera position.
        """
        forward = self.view_direction
        right = np.cross(forward, self.up)
        right /= np.linalg.norm(right)
        true_up = np.cross(right, forward)
        matrix = np.eye(4)
        matrix[:3, 0] = right
        matrix[:3, 1] = true_up
        matrix[:3, 2] = -forward
        matrix[:3, 3] = self.position
        return matrix


@dataclass(frozen=True)
class PerspectiveCamera(_CameraFrame):
    """A pinhole camera.

    Parameters
    ----------
    position : array_like, shape (3,)
        Eye point in world units.
    look_at : array_like, shape (3,)
        World point imaged at the centre of the picture; must differ from ``position``.
    up : array_like, shape (3,)
        World direction that appears upwards; must not be parallel to the view direction.
    fov : float
        Full **vertical** field of view in degrees, in [`MIN_FOV`, 180 − `MIN_FOV`].
    """

    fov: float = 45.0

    def __post_init__(self) -> None:
        self._validate_frame()
        fov = as_scalar(self.fov, "fov")
        if not MIN_FOV <= fov <= 180.0 - MIN_FOV:
            raise InputError(f"must be in [{MIN_FOV:g}, {180 - MIN_FOV:g}] degrees", key="fov", value=self.fov)
        object.__setattr__(self, "fov", fov)


@dataclass(frozen=True)
class OrthographicCamera(_CameraFrame):
    """A parallel-projection camera.

    Parameters
    ----------
    position : array_like, shape (3,)
        Centre of the view rectangle in world units; rays start on this plane.
    look_at : array_like, shape (3,)
        Any world point along the view direction; must differ from ``position``.
    up : array_like, shape (3,)
        World direction that appears upwards; must not be parallel to the view direction.
    height : float
        Height of the view rectangle in world units, more than 1e-6 × max(1, |position|); its width is
        ``height * width / height_px``.
    """

    height: float = 2.0

    def __post_init__(self) -> None:
        self._validate_frame()
        height = as_positive(self.height, "height")
        if height <= _MIN_DISTANCE * max(1.0, _norm(self.position)):
            raise InputError(f"must be more than {_MIN_DISTANCE:g} × max(1, |position|) (the rays would be "
                             "lost to rounding)", key="height", value=self.height)
        object.__setattr__(self, "height", height)


Camera = PerspectiveCamera | OrthographicCamera


def _positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def subpixel_offsets(samples: int) -> np.ndarray:
    """Stratified sub-pixel sample positions: the cell centres of a ``samples`` grid.

    Parameters
    ----------
    samples : int
        Grid resolution ``n`` per axis; ``n * n`` positions are returned.

    Returns
    -------
    numpy.ndarray, shape (n * n, 2), float64
        ``(dx, dy)`` offsets in pixel units from the pixel's top-left corner, each in
        ``(0, 1)``; ``dx`` grows to the right, ``dy`` downwards. Sample ``s`` sits in
        grid row ``s // n`` and column ``s % n``; ``n = 1`` gives the pixel centre
        ``(0.5, 0.5)``.
    """
    n = _positive_int("samples", samples)
    centres = (np.arange(n, dtype=np.float64) + 0.5) / n
    dy, dx = np.meshgrid(centres, centres, indexing="ij")
    return np.stack([dx.ravel(), dy.ravel()], axis=-1)


def _screen_coordinates(width: int, height: int, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Sample positions on the image plane in units of half the picture height.

    Returns ``(x, y)``, each of shape (H, W, S): ``x`` in ``[-aspect, aspect]`` growing
    to the right, ``y`` in ``[-1, 1]`` growing upwards (row 0 is the top).
    """
    offsets = subpixel_offsets(samples)
    columns = np.arange(width, dtype=np.float64)[None, :, None] + offsets[None, None, :, 0]
    rows = np.arange(height, dtype=np.float64)[:, None, None] + offsets[None, None, :, 1]
    x = (2.0 * columns - width) / height
    y = (height - 2.0 * rows) / height
    shape = (height, width, offsets.shape[0])
    return np.broadcast_to(x, shape), np.broadcast_to(y, shape)


def generate_rays(
    camera: Camera, width: int, height: int, samples: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Primary rays through stratified sub-pixel positions of every pixel.

    Parameters
    ----------
    camera : PerspectiveCamera or OrthographicCamera
        The camera.
    width, height : int
        Picture size in pixels; aspect ratio is ``width / height``.
    samples : int, optional
        ``n`` for ``n * n`` stratified samples per pixel at the cell centres of an
        ``n x n`` grid inside the pixel (see :func:`subpixel_offsets`); ``1`` gives one
        ray through each pixel centre.

    Returns
    -------
    origins : numpy.ndarray, shape (height, width, n * n, 3), float64
        World-space ray origins in world units (all equal to the camera position for a
        perspective camera; on the view rectangle for an orthographic one).
    directions : numpy.ndarray, shape (height, width, n * n, 3), float64
        Unit world-space ray directions.
    """
    width = _positive_int("width", width)
    height = _positive_int("height", height)
    x, y = _screen_coordinates(width, height, samples)
    frame = camera.world_from_camera
    right, true_up, backward = frame[:3, 0], frame[:3, 1], frame[:3, 2]
    position = frame[:3, 3]
    x = x[..., None]
    y = y[..., None]
    if isinstance(camera, PerspectiveCamera):
        tan_half = math.tan(math.radians(camera.fov) / 2.0)
        directions = tan_half * (x * right + y * true_up) - backward
        directions *= 1.0 / np.linalg.norm(directions, axis=-1, keepdims=True)  # as the frame path's kernel
        origins = np.broadcast_to(position, directions.shape).copy()
    elif isinstance(camera, OrthographicCamera):
        half = camera.height / 2.0
        origins = position + half * (x * right + y * true_up)
        directions = np.broadcast_to(-backward, origins.shape).copy()
    else:
        raise TypeError(f"camera must be a PerspectiveCamera or OrthographicCamera, got {camera!r}")
    return origins, directions


_RENDERMAN_FROM_GL = np.diag([1.0, 1.0, -1.0, 1.0])
"""OpenGL eye space (looking down −z) → RenderMan camera space (left-handed, looking down +z)."""


def _camera_from_world(camera: Camera) -> np.ndarray:
    """4x4 column-vector matrix: world points → RenderMan camera space (+z along the view direction)."""
    frame = camera.world_from_camera
    rotation = frame[:3, :3].T
    gl = np.eye(4)
    gl[:3, :3] = rotation
    gl[:3, 3] = -rotation @ frame[:3, 3]
    return _RENDERMAN_FROM_GL @ gl


def exr_world_to_camera(camera: Camera) -> np.ndarray:
    """OpenEXR's standard ``worldToCamera`` attribute of a picture taken by ``camera``.

    Returns
    -------
    numpy.ndarray, shape (4, 4), float64
        In Imath's layout (row vectors: ``[x, y, z, 1] @ M``, translation in the last row), taking world
        points to OpenEXR's (RenderMan's) camera space: left-handed, the camera at the origin, ``+x`` right,
        ``+y`` up and ``+z`` the view direction (points in front of the camera have ``z > 0``, their depth).
    """
    return _camera_from_world(camera).T


def exr_world_to_ndc(camera: Camera, width: int, height: int) -> np.ndarray:
    """OpenEXR's standard ``worldToNDC`` attribute of a ``width`` × ``height`` picture taken by ``camera``.

    NDC is the image plane with ``(0, 0)`` at the top-left corner of the picture and ``(1, 1)`` at its
    bottom-right, ``x`` to the right and ``y`` downwards: a world point lands on the pixel of column
    ``floor(x · width)`` and row ``floor(y · height)``.

    Returns
    -------
    numpy.ndarray, shape (4, 4), float64
        In Imath's layout: ``[x, y, z, w] = [X, Y, Z, 1] @ M``, then NDC ``(x / w, y / w)``. ``z / w`` is
        ``1 / depth`` for a perspective camera and the depth for an orthographic one (OpenEXR discards it).
    """
    aspect = _positive_int("width", width) / _positive_int("height", height)
    if isinstance(camera, PerspectiveCamera):
        half = math.tan(math.radians(camera.fov) / 2.0)  # half the picture height at depth 1
        projection = np.array([[0.5 / (half * aspect), 0.0, 0.5, 0.0],
                               [0.0, -0.5 / half, 0.5, 0.0],
                               [0.0, 0.0, 0.0, 1.0],
                               [0.0, 0.0, 1.0, 0.0]])
    elif isinstance(camera, OrthographicCamera):
        half = camera.height / 2.0
        projection = np.array([[0.5 / (half * aspect), 0.0, 0.0, 0.5],
                               [0.0, -0.5 / half, 0.0, 0.5],
                               [0.0, 0.0, 1.0, 0.0],
                               [0.0, 0.0, 0.0, 1.0]])
    else:
        raise TypeError(f"camera must be a PerspectiveCamera or OrthographicCamera, got {camera!r}")
    return (projection @ _camera_from_world(camera)).T

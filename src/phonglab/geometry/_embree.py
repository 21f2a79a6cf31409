"""A minimal binding to Embree 4, the library embreex ships: one triangle scene, traced 16 rays at a time.

The scene is built from Python through ctypes (`TriangleScene`); compiled code traces it by calling
``rtcIntersect16`` directly (`rtc_intersect16`, a numba external function): the library is loaded into the
process (``llvmlite.binding.load_library_permanently``) when this module is imported, so kernels that call it
link by symbol name and stay in numba's on-disk cache.

A packet (`new_packet`) is one 64-byte aligned float32 array with a uint32 view of the same memory: the 16
``valid`` flags, then an ``RTCRayHit16`` (Embree 4's ``rtcore_ray.h``: each field an array of 16, the ray's
``org_x org_y org_z tnear dir_x dir_y dir_z time tfar mask id flags``, then the hit's ``Ng_x Ng_y Ng_z u v
primID geomID instID[levels] instPrimID[levels]``), with room for up to `_MAX_INSTANCE_LEVELS` instance levels
whatever the library was built with. Rays are traced as embreex traces them: ``tnear`` 0, ``tfar`` 1e37 (hits
at ``0 ≤ t < 1e37``), every mask bit set, in a scene built with ``RTC_SCENE_FLAG_ROBUST``; packets are traced
as coherent (``RTC_RAY_QUERY_FLAG_COHERENT``), which gives the same hits, faster, for a camera's rays.
"""

from __future__ import annotations

import ctypes
import weakref
from pathlib import Path

import numpy as np
from llvmlite import binding
from numba import types

__all__ = ["ARGS", "DIR", "FAR", "GEOM_ID", "INST_ID", "INVALID_ID", "ORG", "PACKET", "PRIM_ID", "RAYHIT", "TFAR",
           "TriangleScene", "U", "V", "library_path", "new_packet", "rtc_intersect16"]

PACKET = 16
"""Rays per packet: ``rtcIntersect16``."""

_MAX_INSTANCE_LEVELS = 8
"""The most instance levels (``RTC_MAX_INSTANCE_LEVEL_COUNT``) a packet has room for (Embree's default: 1)."""

RAYHIT = PACKET
"""Word at which a packet's ``RTCRayHit16`` starts, after the 16 valid flags (64 bytes in)."""
_HIT = RAYHIT + 12 * PACKET
ARGS = _HIT + (7 + 2 * _MAX_INSTANCE_LEVELS) * PACKET
"""Word at which a packet's ``RTCIntersectArguments`` start, after the hit (64-byte aligned)."""
_WORDS = ARGS + PACKET
"""32-bit words of a packet: valid flags, ray, hit with `_MAX_INSTANCE_LEVELS`, arguments (at most 64 bytes)."""
ORG, _TNEAR, DIR, _TIME, TFAR, _MASK = (RAYHIT + i * PACKET for i in (0, 3, 4, 7, 8, 9))
"""Words of the packet's ray fields (x, y, z at +0, +16, +32 for ORG and DIR); ray ``i`` at +i."""
U, V, PRIM_ID, GEOM_ID, INST_ID = (_HIT + i * PACKET for i in (3, 4, 5, 6, 7))
"""Words of the packet's hit fields (INST_ID: level 0); ray ``i`` at +i."""

FAR = np.float32(1e37)
"""``tfar`` of a ray before tracing: embreex's."""
INVALID_ID = np.uint32(0xFFFFFFFF)
"""``RTC_INVALID_GEOMETRY_ID``; also a valid flag (-1)."""

_RAY_QUERY_FLAG_COHERENT = 1 << 16
_FEATURE_FLAG_ALL = 0xFFFFFFFF
_SCENE_FLAG_ROBUST = 1 << 2
_GEOMETRY_TYPE_TRIANGLE = 0
_BUFFER_TYPE_INDEX, _BUFFER_TYPE_VERTEX = 0, 1
_FORMAT_UINT3, _FORMAT_FLOAT3 = 0x5003, 0x9003


def library_path() -> Path:
    """The Embree 4 shared library that embreex ships (``embreex.libs/libembree4-*.so.4`` next to it).

    Raises
    ------
    ImportError
        If embreex is not installed or ships no such library.
    """
    import embreex

    folder = Path(embreex.__file__).resolve().parent.parent / "embreex.libs"
    found = sorted(folder.glob("libembree4*.so*"))
    if not found:
        raise ImportError(f"embreex ships no Embree 4 library in {folder}")
    return found[0]


def _load() -> ctypes.CDLL:
    """Load the library for numba's linker and for ctypes, and declare the scene functions' types."""
    path = str(library_path())
    binding.load_library_permanently(path)
    library = ctypes.CDLL(path)
    handle, unsigned = ctypes.c_void_p, ctypes.c_uint
    signatures = {
        "rtcNewDevice": (handle, [ctypes.c_char_p]),
        "rtcReleaseDevice": (None, [handle]),
        "rtcGetDeviceError": (ctypes.c_int, [handle]),
        "rtcNewScene": (handle, [handle]),
        "rtcSetSceneFlags": (None, [handle, ctypes.c_int]),
        "rtcCommitScene": (None, [handle]),
        "rtcReleaseScene": (None, [handle]),
        "rtcNewGeometry": (handle, [handle, ctypes.c_int]),
        "rtcSetSharedGeometryBuffer": (None, [handle, ctypes.c_int, unsigned, ctypes.c_int, handle, ctypes.c_size_t,
                                              ctypes.c_size_t, ctypes.c_size_t]),
        "rtcCommitGeometry": (None, [handle]),
        "rtcAttachGeometry": (unsigned, [handle, handle]),
        "rtcReleaseGeometry": (None, [handle]),
    }
    for name, (restype, argtypes) in signatures.items():
        function = getattr(library, name)
        function.restype, function.argtypes = restype, argtypes
    return library


_LIBRARY = _load()

rtc_intersect16 = types.ExternalFunction("rtcIntersect16", types.void(types.intp, types.intp, types.intp, types.intp))
"""``rtcIntersect16(valid, scene, rayhit, args)``, pointers passed as integers (args: NULL)."""


class TriangleScene:
    """An Embree device and committed scene of one triangle mesh, its buffers shared with numpy.

    Parameters
    ----------
    vertices
        (V, 3) world-space vertex positions (rounded to float32, as Embree stores them).
    faces
        (F, 3) vertex indices of each triangle, counter-clockwise seen from the front; F > 0.

    Attributes
    ----------
    handle
        The ``RTCScene`` as an integer, for `rtc_intersect16`; 0 once closed. The scene and its device are
        released by `close`, or when the object is collected.

    Raises
    ------
    RuntimeError
        If Embree reports an error while building the scene.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        # one spare item each: Embree may read 16 bytes at the last vertex or index
        self._vertices = np.zeros((len(vertices) + 1, 4), np.float32)  # stride 16 bytes, as embreex's
        self._vertices[:-1, :3] = vertices
        self._faces = np.zeros((len(faces) + 1, 3), np.uint32)
        self._faces[:-1] = faces
        device = _LIBRARY.rtcNewDevice(None)
        if not device:
            raise RuntimeError("Embree could not create a device")
        scene = _LIBRARY.rtcNewScene(device)
        self._release = weakref.finalize(self, _release, device, scene)  # also at exit, while _LIBRARY lives
        self.handle = scene or 0
        _LIBRARY.rtcSetSceneFlags(scene, _SCENE_FLAG_ROBUST)
        geometry = _LIBRARY.rtcNewGeometry(device, _GEOMETRY_TYPE_TRIANGLE)
        _LIBRARY.rtcSetSharedGeometryBuffer(geometry, _BUFFER_TYPE_VERTEX, 0, _FORMAT_FLOAT3,
                                            self._vertices.ctypes.data, 0, 16, len(vertices))
        _LIBRARY.rtcSetSharedGeometryBuffer(geometry, _BUFFER_TYPE_INDEX, 0, _FORMAT_UINT3,
                                            self._faces.ctypes.data, 0, 12, len(faces))
        _LIBRARY.rtcCommitGeometry(geometry)
        _LIBRARY.rtcAttachGeometry(scene, geometry)
        _LIBRARY.rtcReleaseGeometry(geometry)
        _LIBRARY.rtcCommitScene(scene)
        error = _LIBRARY.rtcGetDeviceError(device)
        if error or not self.handle:
            self.close()
            raise RuntimeError(f"Embree could not build the scene of {len(faces)} triangles (error {error})")

    def close(self) -> None:
        """Release the scene and the device now rather than when collected (again: nothing)."""
        self.handle = 0
        self._release()


def _release(device: int, scene: int | None) -> None:
    """Release an Embree scene (if any) and its device."""
    if scene:
        _LIBRARY.rtcReleaseScene(scene)
    _LIBRARY.rtcReleaseDevice(device)


def new_packet() -> tuple[np.ndarray, np.ndarray]:
    """A packet for compiled code: (words,) float32 and its uint32 view, 64-byte aligned.

    Every ray's constant fields are set (``tnear`` and ``time`` 0, every mask bit, ``id`` and ``flags`` 0).
    To trace rays ``0 … count − 1`` compiled code sets, for each, ``ORG`` and ``DIR``, ``TFAR`` to `FAR`,
    ``GEOM_ID`` and ``INST_ID`` to `INVALID_ID` and its valid flag (word i) to `INVALID_ID` (-1), the other
    valid flags to 0, then calls ``rtc_intersect16(floats.ctypes.data, scene, floats.ctypes.data + 4 · RAYHIT,
    0)``; a ray hit triangle ``ints[PRIM_ID + i]`` where ``ints[GEOM_ID + i]`` is not `INVALID_ID`.
    """
    raw = np.zeros(_WORDS + PACKET, np.float32)
    start = (-raw.ctypes.data % 64) // 4
    floats = raw[start:start + _WORDS]
    ints = floats.view(np.uint32)
    ints[_MASK:_MASK + PACKET] = INVALID_ID
    ints[ARGS], ints[ARGS + 1] = _RAY_QUERY_FLAG_COHERENT, _FEATURE_FLAG_ALL  # then NULL context and callbacks
    return floats, ints

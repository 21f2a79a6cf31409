"""Geometry: cameras, objects (transforms, shapes), mesh files and tracing to a G-buffer.

`camera`, `objects` and `meshes` import no compiled code; the tracing names (`BandHits`, `GBuffer`, `Tracer`,
`trace`, numba) load on first access (PEP 562), so loading a scene does not import numba.
"""

from importlib import import_module
from typing import Any

from . import camera as _camera
from . import meshes as _meshes
from . import objects as _objects
from .camera import *  # noqa: F403
from .meshes import *  # noqa: F403
from .objects import *  # noqa: F403

_TRACE_NAMES = ("BandHits", "GBuffer", "Tracer", "trace")
"""Names loaded from `trace` on first access (its ``__all__``, which tests/test_layout.py compares)."""

__all__ = [*_camera.__all__, *_objects.__all__, *_meshes.__all__, *_TRACE_NAMES]


def __getattr__(name: str) -> Any:
    """Load the tracing names (and numba) on first use."""
    if name in _TRACE_NAMES:
        value = getattr(import_module(".trace", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_TRACE_NAMES))

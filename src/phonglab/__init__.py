"""phonglab: the Phong illumination model of the slides and of OpenGL's fixed-function pipeline, in linear light.

The value objects (lights, materials, the light model: everything `phonglab.model` exports) import at once;
`shade` and the other shading names load the compiled kernel (numba) on first use, so ``import phonglab`` and
``import phonglab.io`` stay light.
"""

from importlib import import_module
from importlib.metadata import PackageNotFoundError, version
from typing import Any

from . import model as _model
from .model.light_model import *  # noqa: F403  (from the modules: a type checker follows one level of * only)
from .model.lights import *  # noqa: F403
from .model.materials import *  # noqa: F403

try:
    __version__ = version("phonglab")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

_LAZY = {"shade": "shading", "ShadingWeights": "shading", "AOV_NAMES": "shading"}
"""Public name → the subpackage it is loaded from on first access."""

__all__ = [*_model.__all__, *_LAZY, "__version__"]


def __getattr__(name: str) -> Any:
    """Load the shading names on first use (PEP 562)."""
    if name in _LAZY:
        value = getattr(import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))

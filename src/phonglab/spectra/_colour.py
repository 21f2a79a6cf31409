"""colour-science, imported on first use: ``import phonglab.spectra`` (and the scene) must not load it."""

from __future__ import annotations

import functools
import importlib
import warnings
from types import ModuleType

__all__ = ["colour_science"]

_OPTIONAL_API_WARNING = r'".*" related API features are not available'
"""colour-science's warning that an optional dependency (matplotlib …) is missing."""


@functools.cache
def colour_science() -> ModuleType:
    """Return the ``colour`` package, imported once with only its optional-dependency warnings silenced."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=_OPTIONAL_API_WARNING)
        return importlib.import_module("colour")

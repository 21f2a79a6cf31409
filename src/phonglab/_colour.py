"""colour-science and colour-hdri, imported on first use: `import phonglab` (spectra, scene, display) loads neither.

Both packages warn on import when an optional dependency (Matplotlib …) is missing; that warning, and only
that one, is silenced here, so that ``filterwarnings = ["error"]`` and the CLI's "no warning lines" hold.
"""

from __future__ import annotations

import functools
import importlib
import warnings
from types import ModuleType

__all__ = ["colour_hdri", "colour_science"]

_OPTIONAL_API_WARNING = r'".*" related API features are not available'
"""The message of colour-science's and colour-hdri's warning that an optional dependency is missing."""


def _quiet_import(name: str) -> ModuleType:
    """Import ``name`` with only its optional-dependency warnings silenced."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=_OPTIONAL_API_WARNING)
        return importlib.import_module(name)


@functools.cache
def colour_science() -> ModuleType:
    """Return the ``colour`` package (colour-science), imported once."""
    return _quiet_import("colour")


@functools.cache
def colour_hdri() -> ModuleType:
    """Return the ``colour_hdri`` package, imported once (after colour-science, which it imports)."""
    colour_science()
    return _quiet_import("colour_hdri")

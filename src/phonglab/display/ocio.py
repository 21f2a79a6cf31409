"""OpenColorIO display/view transforms (PyOpenColorIO is imported on first use, not with `phonglab.display`).

`apply_view` runs scene-linear RGB of a working space through a display/view of a config (a ``config.ocio``
path or a built-in URI such as :data:`ACES_CONFIG`), checking the display, view and source colour space
against the config first; `display_colour_space` says what colour space its output is in (for the PNG's
tags). `config_path` applies OCIO's convention: where no config is given, ``$OCIO`` names it. Configs and
CPU processors are loaded once per process.
"""

from __future__ import annotations

import functools
import os
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..spaces import WorkingSpace

__all__ = ["ACES_CONFIG", "OCIO_ENVIRONMENT", "apply_view", "config_path", "display_colour_space"]

#: OpenColorIO's built-in CG config (ACES 2.0 output transforms).
ACES_CONFIG = "ocio://cg-config-latest"

OCIO_ENVIRONMENT = "OCIO"
"""The environment variable that names the OCIO config where none is given (OpenColorIO's convention)."""

BUILTIN_DISPLAY_SPACES = {
    "sRGB - Display": "srgb_rec709_display",
    "Display P3 - Display": "srgb_p3d65_display",
    "Gamma 2.2 Rec.709 - Display": "g22_rec709_display",
    "Rec.1886 Rec.709 - Display": "g24_rec709_display",
    "Gamma 2.6 P3-D65 - Display": "g26_p3d65_display",
    "Rec.2100-PQ - Display": "pq_rec2020_display",
    "Rec.2100-HLG - Display": "hlg_rec2020_display",
    "ST2084-P3-D65 - Display": "pq_p3d65_display",
}
"""Display colour-space names of the ACES CG/studio configs → their interop IDs, for config files written
before OCIO 2.5's ``interop_id`` (the built-in configs carry the IDs themselves)."""


@functools.cache
def _ocio_module() -> ModuleType:
    """Return PyOpenColorIO, imported on first use."""
    import PyOpenColorIO

    return PyOpenColorIO


@functools.cache
def _config(path: str) -> Any:
    """Load (once) the OCIO config at ``path`` or a built-in ``ocio://`` URI."""
    ocio = _ocio_module()
    try:
        return ocio.Config.CreateFromFile(path)
    except Exception as error:  # PyOpenColorIO raises its own Exception subclass
        detail = " ".join(str(error).split())
        raise ValueError(f"cannot load OCIO config {path!r} ({detail})") from error


def _source(config: Any, path: str, space: WorkingSpace, source: str | None) -> str:
    """Name of the OCIO colour space the render is in, checked against the config.

    By default the working space's names are tried in turn: its EXR/ACES-config name, its interop ID, its
    canonical name and its other aliases.
    """
    candidates = [source] if source is not None else list(dict.fromkeys((space.exr_name, space.interop_id,
                                                                          *space.names)))
    for name in candidates:
        found = config.getColorSpace(name)
        if found is not None:
            return str(found.getName())
    valid = ", ".join(config.getColorSpaceNames())
    raise ValueError(f"OCIO config {path!r} has no colour space {candidates[0]!r}; pass ocio_source, one of: {valid}")


def _display_view(config: Any, path: str, display: str | None, view: str | None) -> tuple[str, str]:
    """Resolve and check a display and view of ``config`` (defaults: the config's)."""
    displays = list(config.getDisplays())
    display = config.getDefaultDisplay() if display is None else display
    if display not in displays:
        raise ValueError(f"OCIO config {path!r} has no display {display!r}; choose one of: {', '.join(displays)}")
    views = list(config.getViews(display))
    view = config.getDefaultView(display) if view is None else view
    if view not in views:
        raise ValueError(
            f"OCIO display {display!r} of {path!r} has no view {view!r}; choose one of: {', '.join(views)}"
        )
    return str(display), str(view)


def config_path(path: str | os.PathLike[str] | None, default: str | None = None) -> str | None:
    """The config a display uses: ``path`` where given, else ``$OCIO`` where set and not empty, else ``default``."""
    if path is not None:
        return os.fspath(path)
    return os.environ.get(OCIO_ENVIRONMENT) or default


def display_colour_space(path: str, display: str | None, view: str | None) -> tuple[str, str | None]:
    """The colour space a display/view of a config writes, and its interop ID.

    Parameters
    ----------
    path : str
        Config path or ``ocio://`` URI.
    display, view : str or None
        As `apply_view` (``None``: the config's defaults).

    Returns
    -------
    name : str
        The view's colour space (the display's own where the view says ``<USE_DISPLAY_NAME>``).
    interop_id : str or None
        Its ``interop_id`` in the config, else the ID `BUILTIN_DISPLAY_SPACES` gives its name, else ``None``.

    Raises
    ------
    ValueError
        As `apply_view`, for an unreadable config or an unknown display or view.
    """
    config = _config(path)
    display, view = _display_view(config, path, display, view)
    name = str(config.getDisplayViewColorSpaceName(display, view))
    if name == "<USE_DISPLAY_NAME>":
        name = display
    space = config.getColorSpace(name)
    interop_id = str(space.getInteropID()) if space is not None else ""
    return name, interop_id or BUILTIN_DISPLAY_SPACES.get(name)


@functools.cache
def _processor(path: str, source: str, display: str, view: str) -> Any:
    """Return (once) the CPU processor for ``source`` → ``display``/``view``."""
    ocio = _ocio_module()
    processor = _config(path).getProcessor(source, display, view, ocio.TRANSFORM_DIR_FORWARD)
    return processor.getDefaultCPUProcessor()


def apply_view(rgb: NDArray[np.floating], path: str, display: str | None, view: str | None,
               source: str | None, space: WorkingSpace) -> NDArray[np.floating]:
    """Run scene-linear RGB through an OCIO display/view transform.

    Parameters
    ----------
    rgb : numpy.ndarray, shape (..., 3)
        Scene-linear RGB in ``space`` (exposure already applied), finite.
    path : str
        Config path or ``ocio://`` URI.
    display, view : str or None
        Display and view; ``None`` for the config's default display and that display's default view.
    source : str or None
        The config's name (or alias) of the render's colour space; ``None`` to look ``space`` up by its names.
    space : phonglab.spaces.WorkingSpace
        The render's working space.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        OCIO's display-encoded output (computed in float32), clamped to [0, 1], in ``rgb``'s dtype.

    Raises
    ------
    ValueError
        If the config cannot be loaded, or the display, view or source colour space is not in it; the message
        lists the valid names.
    """
    config = _config(path)
    display, view = _display_view(config, path, display, view)
    processor = _processor(path, _source(config, path, space, source), display, view)
    pixels = np.ascontiguousarray(rgb.reshape(-1, 3), dtype=np.float32)
    if pixels.size:
        processor.applyRGB(pixels)
    return np.clip(pixels.reshape(rgb.shape), 0.0, 1.0).astype(rgb.dtype, copy=False)

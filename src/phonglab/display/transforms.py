"""Display transforms: the registry of displays, from scene-linear RGB to display-encoded values.

Pure functions on arrays; nothing here reads or writes files. Scene-linear
values use phonglab's single scale: 1.0 is the slides' unit intensity, and a
display maps 1.0 (after exposure) to full white. Colour channels are on the
last axis; any leading shape is allowed, so a (H, W, 3) image and a (3,) colour
go through the same function.

A display is ``display(rgb, ev=0.0, *, working_space="sRGB",
encoding="srgb", **params)``, chosen by name from :data:`DISPLAYS` (one-line
descriptions in :data:`DISPLAY_DESCRIPTIONS`). ``working_space`` is any name
:func:`phonglab.spaces.working_space` accepts (canonical, alias, interop ID) or
a `phonglab.spaces.WorkingSpace`. Every display does, in order:

1. exposure: ``rgb * 2**ev`` (:func:`exposure`);
2. the working space's linear RGB to the encoding's primaries
   (:func:`display_linear`, with :func:`phonglab.spaces.RGB_to_RGB`: a grey
   stays exactly a grey), identity where they are the same table entry;
3. a tone curve from :mod:`phonglab.display.tonemap` on the non-negative part,
   or, for ``clip``, nothing (the slides' and OpenGL's look); a hue-preserving
   curve's output is brought into [0, 1] by dividing a pixel by its largest
   channel (:func:`phonglab.display.tonemap.fit_peak`), so R:G:B survives;
4. a clamp to [0, 1] per channel and the encoding's transfer function
   (:func:`phonglab.display.encodings.encode`).

``aces`` and ``ocio`` replace steps 2-4 with an OpenColorIO display/view
transform (:mod:`phonglab.display.ocio`: ACES 2.0 SDR 100 nits through the
built-in ``ocio://cg-config-latest``, or any view of a user's config; where
no config is given, ``$OCIO`` names it). :func:`output_colour_space` says
which colour space a display's output is in (the PNG's tags).
:func:`phonglab.display.quantize.quantize` turns encoded values into code values.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._lookup import choose
from ..spaces import DEFAULT_WORKING_SPACE, RGB_to_RGB, WorkingSpace, working_space
from ._arrays import as_float, require_finite
from .encodings import encode, get_encoding
from .ocio import ACES_CONFIG, apply_view, config_path, display_colour_space
from .tonemap import TONEMAPS, fit_peak, tonemap

__all__ = [
    "DISPLAYS",
    "DISPLAY_DESCRIPTIONS",
    "HUE_PRESERVING_DISPLAYS",
    "display_aces",
    "display_agx",
    "display_clip",
    "display_linear",
    "display_ocio",
    "display_pbr_neutral",
    "display_reinhard",
    "exposure",
    "list_displays",
    "ocio_display_view",
    "output_colour_space",
    "to_display",
]

Space = str | WorkingSpace
"""A working space: a name :func:`phonglab.spaces.working_space` accepts, or the entry itself."""


def exposure(rgb: ArrayLike, ev: float) -> NDArray[np.floating]:
    """Scale scene-linear RGB by ``2**ev``.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Scene-linear RGB, 1.0 = unit intensity.
    ev : float
        Exposure adjustment in stops (EV); +1 doubles every value.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``rgb * 2**ev``, float32 if ``rgb`` is float32, else float64.

    Raises
    ------
    ValueError
        If ``rgb`` or ``ev`` holds NaN or infinity.
    """
    array = as_float(rgb)
    require_finite(array, "rgb")
    if not np.isfinite(ev):
        raise ValueError(f"exposure ev must be finite, got {ev!r}")
    return array * array.dtype.type(2.0**ev)


def display_linear(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    working_space: Space = DEFAULT_WORKING_SPACE,
    encoding: str = "srgb",
) -> NDArray[np.floating]:
    """Exposure, then working-space RGB to the display's linear primaries.

    These are the values ``clip`` clamps (what "over 1.0" means on the display).

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Scene-linear RGB in ``working_space``, 1.0 = unit intensity.
    ev : float, optional
        Exposure in stops. Default 0.
    working_space : str or phonglab.spaces.WorkingSpace, optional
        The space of ``rgb``. Default ``"sRGB"`` (linear Rec. 709).
    encoding : str, optional
        See :data:`phonglab.display.encodings.ENCODINGS`; only its primaries matter here. Default ``"srgb"``.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Linear RGB in the encoding's primaries, unclamped; float32 if ``rgb`` is
        float32, else float64. Exact copy of the exposed values when the
        primaries agree; otherwise :func:`phonglab.spaces.RGB_to_RGB` (Bradford
        adaptation, computed in float64), which keeps greys exactly grey.

    Raises
    ------
    ValueError
        If ``rgb`` or ``ev`` holds NaN or infinity; `phonglab.errors.InputError` if a name is unknown.
    """
    space = _space(working_space)
    target = get_encoding(encoding).space
    exposed = exposure(rgb, ev)
    if space is target:
        return exposed
    return RGB_to_RGB(exposed, space, target).astype(exposed.dtype, copy=False)


def _space(name: Space) -> WorkingSpace:
    """The working-space entry a display's ``working_space`` argument names."""
    return working_space(name, key="working_space")


def display_clip(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    working_space: Space = DEFAULT_WORKING_SPACE,
    encoding: str = "srgb",
) -> NDArray[np.floating]:
    """The OpenGL look: exposure, clamp to [0, 1] per channel, encode.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Scene-linear RGB, 1.0 = unit intensity.
    ev : float, optional
        Exposure in stops applied before clamping. Default 0.
    working_space : str or phonglab.spaces.WorkingSpace, optional
        Space of ``rgb``. Default ``"sRGB"`` (linear Rec. 709).
    encoding : str, optional
        Output encoding (:data:`ENCODINGS`). Default ``"srgb"``.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Encoded values in [0, 1], ready for :func:`quantize`.

    Raises
    ------
    ValueError
        If ``rgb`` holds NaN or infinity.
    """
    linear = display_linear(rgb, ev, working_space=working_space, encoding=encoding)
    return encode(linear, encoding)


def _tone_mapped(
    method: str,
    rgb: ArrayLike,
    ev: float,
    working_space: Space,
    encoding: str,
    params: dict[str, object],
) -> NDArray[np.floating]:
    """Exposure, display primaries, tone curve ``method`` on the non-negative part, into [0, 1], encode.

    A hue-preserving curve's output is brought into [0, 1] with `fit_peak` (R:G:B kept); the others' is
    clamped per channel by `encode`.
    """
    linear = display_linear(rgb, ev, working_space=working_space, encoding=encoding)
    mapped = tonemap(np.maximum(linear, 0.0), method, colourspace=get_encoding(encoding).space, **params)
    if TONEMAPS[method].hue_preserving:
        mapped = fit_peak(mapped)
    return encode(mapped.astype(linear.dtype, copy=False), encoding)


def display_reinhard(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    white: float | None = None,
    working_space: Space = DEFAULT_WORKING_SPACE,
    encoding: str = "srgb",
) -> NDArray[np.floating]:
    """Luminance Reinhard (hue-preserving) after exposure, then encode.

    Parameters
    ----------
    rgb, ev
        As :func:`display_clip`: scene-linear RGB of shape (..., 3), exposure in stops.
    white : float, optional
        Luminance (after exposure) mapped to white; default the image's
        largest luminance, at least 1. See :func:`phonglab.tonemap.tonemap_reinhard`.
    working_space, encoding : str, optional
        As :func:`display_clip`. Luminance weights are those of the encoding's
        primaries (Rec. 709 for ``srgb``).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Encoded values in [0, 1].
    """
    return _tone_mapped("reinhard", rgb, ev, working_space, encoding, {"white": white})


def _tone_curve_display(method: str) -> Callable[..., NDArray[np.floating]]:
    """Make the display for tone curve ``method`` of :data:`phonglab.display.tonemap.TONEMAPS`."""

    def display(
        rgb: ArrayLike,
        ev: float = 0.0,
        *,
        working_space: Space = DEFAULT_WORKING_SPACE,
        encoding: str = "srgb",
        **params: object,
    ) -> NDArray[np.floating]:
        return _tone_mapped(method, rgb, ev, working_space, encoding, params)

    display.__name__ = f"display_{method.replace('-', '_')}"
    display.__doc__ = (
        f"Exposure, tone curve {method!r} ({TONEMAPS[method].description}), into [0, 1], encode.\n\n"
        "Keyword parameters go to the curve (phonglab.display.tonemap.tonemap); the other arguments and the "
        "result are as display_clip's."
    )
    return display


#: Khronos PBR Neutral after exposure, then encode (:func:`phonglab.display.tonemap.tonemap_pbr_neutral`).
display_pbr_neutral = _tone_curve_display("pbr-neutral")

#: The AgX base transform (three.js ``AgXToneMapping``) after exposure, then encode
#: (:func:`phonglab.display.tonemap.tonemap_agx`).
display_agx = _tone_curve_display("agx")


def display_ocio(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    ocio_config: str | os.PathLike[str] | None = None,
    ocio_display: str | None = None,
    ocio_view: str | None = None,
    ocio_source: str | None = None,
    working_space: Space = DEFAULT_WORKING_SPACE,
    encoding: str = "srgb",
) -> NDArray[np.floating]:
    """Exposure, then a display/view transform of an OpenColorIO config.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Scene-linear RGB in ``working_space``, 1.0 = unit intensity.
    ev : float, optional
        Exposure in stops, applied before the OCIO transform. Default 0.
    ocio_config : str or os.PathLike, optional
        Path of a ``config.ocio``, or a built-in URI such as
        ``"ocio://cg-config-latest"`` or ``"ocio://studio-config-latest"``.
        Default ``$OCIO``; one of the two is required.
    ocio_display, ocio_view : str, optional
        Display and view; defaults are the config's default display and its
        default view.
    ocio_source : str, optional
        The config's name (or alias) of the render's colour space; default the
        working space's OCIO name (``"Linear Rec.709 (sRGB)"``, ``"ACEScg"``, ...).
    working_space : str or phonglab.spaces.WorkingSpace, optional
        Space of ``rgb``. Default ``"sRGB"``.
    encoding : str, optional
        Not used by a user's config (the OCIO display encodes); accepted so all
        displays share one signature.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        OCIO's display-encoded output (computed in float32), clamped to [0, 1].

    Raises
    ------
    ValueError
        If neither ``ocio_config`` nor ``$OCIO`` names a config, the config is
        unreadable, or the display, view or source colour space is not in it;
        the message lists the valid names.
    """
    path, display, view = ocio_display_view("ocio", encoding=encoding, ocio_config=ocio_config,
                                            ocio_display=ocio_display, ocio_view=ocio_view)
    return apply_view(exposure(rgb, ev), path, display, view, ocio_source, _space(working_space))


def display_aces(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    working_space: Space = DEFAULT_WORKING_SPACE,
    encoding: str = "srgb",
    ocio_config: str | os.PathLike[str] | None = None,
    ocio_display: str | None = None,
    ocio_view: str | None = None,
    ocio_source: str | None = None,
) -> NDArray[np.floating]:
    """ACES 2.0 SDR 100-nit output through OpenColorIO's built-in CG config.

    The source colour space is the render's working space (``"Linear Rec.709
    (sRGB)"`` for ``sRGB``, ``"ACEScg"`` for ``ACEScg``...). The encoding
    picks the OCIO display and the ACES 2.0 view: ``srgb`` -> "sRGB - Display" /
    "ACES 2.0 - SDR 100 nits (Rec.709)", ``gamma2.2`` -> "Gamma 2.2 Rec.709 -
    Display" / the same view, ``display-p3`` -> "Display P3 - Display" /
    "ACES 2.0 - SDR 100 nits (P3 D65)".

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Scene-linear RGB in ``working_space``.
    ev : float, optional
        Exposure in stops, applied before the transform. Default 0.
    working_space, encoding : str, optional
        As :func:`display_clip`.
    ocio_config, ocio_display, ocio_view, ocio_source : optional
        Overrides, as :func:`display_ocio` (default config ``$OCIO`` where
        set, else ``"ocio://cg-config-latest"``; display and view from
        ``encoding``).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Display-encoded values in [0, 1] (OCIO computes in float32).

    Raises
    ------
    ValueError
        For an unknown display, view or colour space (the message lists the
        valid ones), or NaN/infinite input.
    """
    path, display, view = ocio_display_view("aces", encoding=encoding, ocio_config=ocio_config,
                                            ocio_display=ocio_display, ocio_view=ocio_view)
    return apply_view(exposure(rgb, ev), path, display, view, ocio_source, _space(working_space))


def ocio_display_view(
    method: str,
    *,
    encoding: str = "srgb",
    ocio_config: str | os.PathLike[str] | None = None,
    ocio_display: str | None = None,
    ocio_view: str | None = None,
    **params: object,
) -> tuple[str, str | None, str | None] | None:
    """The OpenColorIO config, display and view that display ``method`` runs through.

    Parameters
    ----------
    method : str
        A key of :data:`DISPLAYS`.
    encoding, ocio_config, ocio_display, ocio_view
        As :func:`display_aces` and :func:`display_ocio`; ``params`` (the display's other options) are ignored.

    Returns
    -------
    tuple of (str, str or None, str or None), or None
        Config path or URI (``ocio_config``, else ``$OCIO``, else for ``aces`` the built-in CG config),
        display and view (``None``: the config's defaults); ``None`` for a display without OpenColorIO.

    Raises
    ------
    ValueError
        For ``ocio`` without ``ocio_config`` or ``$OCIO``.
    phonglab.errors.InputError
        For an unknown display or encoding.
    """
    del params
    method = choose(method, DISPLAYS, "display", key="display")
    if method == "aces":
        enc = get_encoding(encoding)
        display = enc.ocio_display if ocio_display is None else ocio_display
        view = enc.aces_view if ocio_view is None and ocio_display is None else ocio_view
        return str(config_path(ocio_config, ACES_CONFIG)), display, view
    if method == "ocio":
        path = config_path(ocio_config)
        if path is None:
            raise ValueError("display 'ocio' needs ocio_config (a config.ocio path or ocio:// URI) or $OCIO")
        return path, ocio_display, ocio_view
    return None


def output_colour_space(method: str, encoding: str = "srgb", **params: object) -> tuple[str, str | None]:
    """The colour space that display ``method`` writes: its name and interop ID (what the PNG is tagged).

    Parameters
    ----------
    method, encoding, **params
        As :func:`to_display` (``params``: the display's own options, such as ``ocio_display``).

    Returns
    -------
    name : str
        The encoding's name, or for an OpenColorIO display the colour space of its display/view.
    interop_id : str or None
        ``srgb_rec709_display``, ``pq_rec2020_display``…; ``None`` where the OCIO config does not say.

    Raises
    ------
    ValueError
        As :func:`ocio_display_view` and :func:`phonglab.display.ocio.display_colour_space`.
    """
    view = ocio_display_view(method, encoding=encoding, **params)  # type: ignore[arg-type]
    if view is None:
        enc = get_encoding(encoding)
        return enc.name, enc.interop_id
    return display_colour_space(*view)


#: Display operators by name. Each takes ``(rgb, ev=0.0, *, working_space,
#: encoding, ...)`` scene-linear RGB of shape (..., 3) and returns encoded
#: values in [0, 1] of the same shape.
DISPLAYS: dict[str, Callable[..., NDArray[np.floating]]] = {
    "clip": display_clip,
    "reinhard": display_reinhard,
    "pbr-neutral": display_pbr_neutral,
    "agx": display_agx,
    "aces": display_aces,
    "ocio": display_ocio,
    **{
        name: _tone_curve_display(name)
        for name in TONEMAPS
        if name not in ("reinhard", "pbr-neutral", "agx")
    },
}

#: One line per display, for a listing.
DISPLAY_DESCRIPTIONS: dict[str, str] = {
    "clip": "clamp each channel to [0, 1], then encode: the slides' / OpenGL look (default)",
    "aces": "ACES 2.0 SDR 100 nits through OpenColorIO's built-in cg-config-latest",
    "ocio": "any display/view of an OpenColorIO config (ocio_config, ocio_display, ocio_view)",
    **{name: entry.description for name, entry in TONEMAPS.items()},
}

#: Displays whose tone curve keeps every pixel's R:G:B ratio (only luminance is
#: compressed, and the result is fitted into [0, 1] by its largest channel),
#: usable as the hue reference in :mod:`phonglab.reports.clamp`.
HUE_PRESERVING_DISPLAYS = frozenset(
    name for name, entry in TONEMAPS.items() if entry.hue_preserving
)


def list_displays() -> dict[str, str]:
    """Return ``{name: one-line description}`` for every display, in registry order."""
    return {name: DISPLAY_DESCRIPTIONS[name] for name in DISPLAYS}


def to_display(
    rgb: ArrayLike, method: str = "clip", **kwargs: object
) -> NDArray[np.floating]:
    """Apply the display operator registered under ``method`` in :data:`DISPLAYS`.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Scene-linear RGB.
    method : str, optional
        A key of :data:`DISPLAYS`. Default ``"clip"``.
    **kwargs
        Passed to the operator (``ev``, ``working_space``, ``encoding`` and the
        operator's own parameters).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Encoded values in [0, 1].

    Raises
    ------
    phonglab.errors.InputError
        If ``method`` is not registered (key ``display``); the reason lists the registered names.
    """
    return DISPLAYS[choose(method, DISPLAYS, "display", key="display")](rgb, **kwargs)

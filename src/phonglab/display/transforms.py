"""Display transforms: scene-linear RGB to display-encoded values.

Pure functions on arrays; nothing here reads or writes files. Scene-linear
values use phonglab's single scale: 1.0 is the slides' unit intensity, and a
display maps 1.0 (after exposure) to full white. Colour channels are on the
last axis; any leading shape is allowed, so a (H, W, 3) image and a (3,) colour
go through the same function.

A display is ``display(rgb, ev=0.0, *, working_space="lin_rec709",
encoding="srgb", **params)``, chosen by name from :data:`DISPLAYS` (one-line
descriptions in :data:`DISPLAY_DESCRIPTIONS`). Every display does, in order:

1. exposure: ``rgb * 2**ev`` (:func:`exposure`);
2. the working space's linear RGB to the encoding's primaries
   (:func:`display_linear`; Rec. 709 for ``srgb`` and ``gamma2.2``, P3-D65 for
   ``display-p3``), identity where they agree;
3. a tone curve from :mod:`phonglab.tonemap` on the non-negative part, or, for
   ``clip``, nothing (the slides' and OpenGL's look);
4. a clamp to [0, 1] per channel and the encoding's transfer function
   (:func:`encode`): piecewise sRGB (IEC 61966-2-1:1999), a pure 2.2 power, or
   Display P3 (P3-D65 primaries with the sRGB curve).

``aces`` and ``ocio`` replace steps 2-4 with an OpenColorIO display/view
transform (ACES 2.0 SDR 100 nits through the built-in
``ocio://cg-config-latest``, or any view of a user's config).
:func:`quantize` turns encoded values into 8- or 16-bit code values, optionally
after a seeded dither (:func:`dither`).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import spaces as _colourspaces
from . import tonemap as _tonemap

__all__ = [
    "ACES_CONFIG",
    "DISPLAYS",
    "DISPLAY_DESCRIPTIONS",
    "ENCODINGS",
    "Encoding",
    "HUE_PRESERVING_DISPLAYS",
    "WORKING_SPACES",
    "WorkingSpace",
    "clip",
    "decode",
    "display_aces",
    "display_agx",
    "display_clip",
    "display_linear",
    "display_ocio",
    "display_pbr_neutral",
    "display_reinhard",
    "dither",
    "encode",
    "exposure",
    "gamma22_decode",
    "gamma22_encode",
    "get_encoding",
    "get_working_space",
    "list_displays",
    "quantize",
    "srgb_decode",
    "srgb_encode",
    "to_display",
]

#: Linear value below which the sRGB curve is the straight segment ``12.92 x``.
SRGB_LINEAR_THRESHOLD = 0.0031308
#: Encoded value below which the sRGB inverse is the straight segment ``V / 12.92``.
SRGB_ENCODED_THRESHOLD = 0.04045
#: Exponent of the pure-power "gamma 2.2" display.
GAMMA_22 = 2.2
#: OpenColorIO's built-in CG config (ACES 2.0 output transforms).
ACES_CONFIG = "ocio://cg-config-latest"

_QUANTIZE_DTYPES = {8: np.uint8, 16: np.uint16}


def _as_float(values: ArrayLike) -> NDArray[np.floating]:
    """Return ``values`` as a floating array, keeping float32/float64 as given."""
    array = np.asarray(values)
    if not np.issubdtype(array.dtype, np.floating):
        array = array.astype(np.float64)
    return array


def _count_label(array: NDArray, mask: NDArray[np.bool_]) -> str:
    """Describe how many pixels (last axis of 3) or values ``mask`` flags."""
    if array.ndim >= 1 and array.shape[-1] == 3:
        count = int(np.count_nonzero(mask.any(axis=-1)))
        return f"{count} pixel{'s' if count != 1 else ''}"
    count = int(np.count_nonzero(mask))
    return f"{count} value{'s' if count != 1 else ''}"


def _require_finite(array: NDArray, name: str) -> None:
    """Raise ValueError naming the number of pixels holding NaN or infinity."""
    bad = ~np.isfinite(array)
    if bad.any():
        raise ValueError(
            f"{name} has {_count_label(array, bad)} with NaN or infinite values"
        )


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
    array = _as_float(rgb)
    _require_finite(array, "rgb")
    if not np.isfinite(ev):
        raise ValueError(f"exposure ev must be finite, got {ev!r}")
    return array * array.dtype.type(2.0**ev)


def clip(rgb: ArrayLike) -> NDArray[np.floating]:
    """Clamp each channel to [0, 1] independently (what a fixed-function pipeline does).

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Linear RGB.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Values clamped to [0, 1]. Hue shifts where one channel saturates
        before the others; that is the point of showing it.

    Raises
    ------
    ValueError
        If ``rgb`` holds NaN or infinity.
    """
    array = _as_float(rgb)
    _require_finite(array, "rgb")
    return np.clip(array, 0.0, 1.0)


def srgb_encode(linear: ArrayLike) -> NDArray[np.floating]:
    """Apply the sRGB transfer function (IEC 61966-2-1) to linear values.

    Parameters
    ----------
    linear : array_like, shape (...)
        Linear values; clipped to [0, 1] first. Applied per element, so any
        shape works (usually (..., 3)).

    Returns
    -------
    numpy.ndarray, shape (...)
        Encoded values ``V`` in [0, 1]: ``12.92 L`` for ``L <= 0.0031308``,
        ``1.055 L**(1/2.4) - 0.055`` above.

    Raises
    ------
    ValueError
        If ``linear`` holds NaN or infinity.
    """
    values = _as_float(linear)
    _require_finite(values, "linear")
    values = np.clip(values, 0.0, 1.0)
    curve = 1.055 * np.power(values, 1.0 / 2.4) - 0.055
    encoded = np.where(values <= SRGB_LINEAR_THRESHOLD, 12.92 * values, curve)
    return encoded.astype(values.dtype, copy=False)


def srgb_decode(encoded: ArrayLike) -> NDArray[np.floating]:
    """Invert :func:`srgb_encode`: sRGB-encoded values to linear.

    Parameters
    ----------
    encoded : array_like, shape (...)
        Encoded values; clipped to [0, 1] first.

    Returns
    -------
    numpy.ndarray, shape (...)
        Linear values in [0, 1]: ``V / 12.92`` for ``V <= 0.04045``,
        ``((V + 0.055) / 1.055)**2.4`` above.

    Raises
    ------
    ValueError
        If ``encoded`` holds NaN or infinity.
    """
    values = _as_float(encoded)
    _require_finite(values, "encoded")
    values = np.clip(values, 0.0, 1.0)
    curve = np.power((values + 0.055) / 1.055, 2.4)
    linear = np.where(values <= SRGB_ENCODED_THRESHOLD, values / 12.92, curve)
    return linear.astype(values.dtype, copy=False)


def gamma22_encode(linear: ArrayLike) -> NDArray[np.floating]:
    """Encode linear values with a pure 2.2 power (a "gamma 2.2" display).

    Parameters
    ----------
    linear : array_like, shape (...)
        Linear values; clipped to [0, 1] first.

    Returns
    -------
    numpy.ndarray, shape (...)
        ``L**(1/2.2)`` in [0, 1].

    Raises
    ------
    ValueError
        If ``linear`` holds NaN or infinity.
    """
    values = _as_float(linear)
    _require_finite(values, "linear")
    return np.power(np.clip(values, 0.0, 1.0), 1.0 / GAMMA_22).astype(values.dtype, copy=False)


def gamma22_decode(encoded: ArrayLike) -> NDArray[np.floating]:
    """Invert :func:`gamma22_encode`: ``V**2.2`` on values clipped to [0, 1].

    Parameters
    ----------
    encoded : array_like, shape (...)
        Encoded values.

    Returns
    -------
    numpy.ndarray, shape (...)
        Linear values in [0, 1].

    Raises
    ------
    ValueError
        If ``encoded`` holds NaN or infinity.
    """
    values = _as_float(encoded)
    _require_finite(values, "encoded")
    return np.power(np.clip(values, 0.0, 1.0), GAMMA_22).astype(values.dtype, copy=False)


@dataclass(frozen=True)
class WorkingSpace:
    """A scene-linear RGB working space a render can be in.

    Attributes
    ----------
    name : str
        phonglab's name (the EXR ``colourSpace`` attribute), e.g. ``"lin_rec709"``.
    colour : str
        The key of ``colour.RGB_COLOURSPACES`` with the same primaries and white.
    ocio : str
        The OpenColorIO colour space name in the CG / studio configs.
    description : str
        One line for a listing.
    """

    name: str
    colour: str
    ocio: str
    description: str


_DISPLAY_NAMES = {"sRGB": "lin_rec709", "ACEScg": "acescg", "Display P3": "lin_p3d65", "Rec.2020": "lin_rec2020"}
"""`phonglab.colourspaces` canonical name -> the name used here (the EXR ``colourSpace`` of older renders)."""

_DESCRIPTIONS = {
    "lin_rec709": "linear Rec. 709 / sRGB primaries, D65 (the default)",
    "acescg": "ACEScg: linear AP1 primaries, ACES white",
    "lin_p3d65": "linear P3 primaries, D65",
    "lin_rec2020": "linear Rec. 2020 primaries, D65",
}

#: Working spaces by phonglab display name, built from :data:`phonglab.colourspaces.WORKING_SPACES` (the one
#: table of primaries, OCIO names and aliases).
WORKING_SPACES: dict[str, WorkingSpace] = {
    _DISPLAY_NAMES[name]: WorkingSpace(_DISPLAY_NAMES[name], colour_key, exr_name,
                                       _DESCRIPTIONS[_DISPLAY_NAMES[name]])
    for name, (colour_key, exr_name) in _colourspaces.WORKING_SPACES.items()
}


def get_working_space(name: str) -> WorkingSpace:
    """Return the :class:`WorkingSpace` called ``name`` (case-insensitive; aliases allowed).

    Parameters
    ----------
    name : str
        A key of :data:`WORKING_SPACES` (``lin_rec709``, ``acescg``,
        ``lin_p3d65``, ``lin_rec2020``), or any name or alias that
        :func:`phonglab.colourspaces.working_space` accepts (``"sRGB"``,
        ``"Display P3"``, the OCIO names written to EXR headers, …).

    Returns
    -------
    WorkingSpace

    Raises
    ------
    ValueError
        If the name is unknown; the message lists the valid ones.
    """
    key = str(name).lower()
    if key in WORKING_SPACES:
        return WORKING_SPACES[key]
    try:
        return WORKING_SPACES[_DISPLAY_NAMES[_colourspaces.working_space(str(name)).name]]
    except ValueError:
        pass
    valid = ", ".join(WORKING_SPACES)
    raise ValueError(f"unknown working space {name!r}; choose one of: {valid}")


@dataclass(frozen=True)
class Encoding:
    """A display encoding: primaries, transfer function, and its OCIO display.

    Attributes
    ----------
    name : str
        Key in :data:`ENCODINGS`.
    colour : str
        Key of ``colour.RGB_COLOURSPACES`` with the display's primaries and white.
    encode, decode : callable
        Transfer function and its inverse on values in [0, 1].
    ocio_display : str
        Matching display in OpenColorIO's CG config.
    aces_view : str
        The ACES 2.0 SDR view for that display.
    description : str
        One line for a listing.
    """

    name: str
    colour: str
    encode: Callable[[ArrayLike], NDArray[np.floating]]
    decode: Callable[[ArrayLike], NDArray[np.floating]]
    ocio_display: str
    aces_view: str
    description: str


#: Output encodings by name.
ENCODINGS: dict[str, Encoding] = {
    enc.name: enc
    for enc in (
        Encoding("srgb", "sRGB", srgb_encode, srgb_decode, "sRGB - Display",
                 "ACES 2.0 - SDR 100 nits (Rec.709)",
                 "Rec. 709 primaries, piecewise sRGB curve (IEC 61966-2-1), the default"),
        Encoding("gamma2.2", "sRGB", gamma22_encode, gamma22_decode,
                 "Gamma 2.2 Rec.709 - Display", "ACES 2.0 - SDR 100 nits (Rec.709)",
                 "Rec. 709 primaries, pure 2.2 power"),
        Encoding("display-p3", "P3-D65", srgb_encode, srgb_decode, "Display P3 - Display",
                 "ACES 2.0 - SDR 100 nits (P3 D65)",
                 "Display P3: P3-D65 primaries, piecewise sRGB curve"),
    )
}


def get_encoding(name: str) -> Encoding:
    """Return the :class:`Encoding` called ``name`` (case-insensitive).

    Raises
    ------
    ValueError
        If the name is unknown; the message lists the valid ones.
    """
    try:
        return ENCODINGS[str(name).lower()]
    except KeyError:
        valid = ", ".join(ENCODINGS)
        raise ValueError(f"unknown display encoding {name!r}; choose one of: {valid}") from None


def display_linear(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    working_space: str = "lin_rec709",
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
    working_space : str, optional
        See :func:`get_working_space`. Default ``"lin_rec709"``.
    encoding : str, optional
        See :data:`ENCODINGS`; only its primaries matter here. Default ``"srgb"``.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Linear RGB in the encoding's primaries, unclamped; float32 if ``rgb`` is
        float32, else float64. Exact copy of the exposed values when the
        primaries agree; otherwise a Bradford-adapted 3x3 matrix is applied.

    Raises
    ------
    ValueError
        If ``rgb`` or ``ev`` holds NaN or infinity, or a name is unknown.
    """
    space, enc = get_working_space(working_space), get_encoding(encoding)
    exposed = exposure(rgb, ev)
    if space.colour == enc.colour:
        return exposed
    matrix = _tonemap._rgb_to_rgb(space.colour, enc.colour)
    return (exposed @ matrix.T.astype(exposed.dtype)).astype(exposed.dtype, copy=False)


def encode(linear: ArrayLike, encoding: str = "srgb") -> NDArray[np.floating]:
    """Clamp display-linear values to [0, 1] and apply the encoding's transfer function.

    Parameters
    ----------
    linear : array_like, shape (..., 3)
        Display-linear RGB in the encoding's primaries.
    encoding : str, optional
        A key of :data:`ENCODINGS`. Default ``"srgb"``.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Encoded values in [0, 1].
    """
    return get_encoding(encoding).encode(clip(linear))


def decode(encoded: ArrayLike, encoding: str = "srgb") -> NDArray[np.floating]:
    """Invert :func:`encode` on [0, 1]: encoded values to display-linear RGB.

    Parameters
    ----------
    encoded : array_like, shape (..., 3)
        Encoded values.
    encoding : str, optional
        A key of :data:`ENCODINGS`. Default ``"srgb"``.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Display-linear RGB in [0, 1], in the encoding's primaries.
    """
    return get_encoding(encoding).decode(encoded)


def display_clip(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    working_space: str = "lin_rec709",
    encoding: str = "srgb",
) -> NDArray[np.floating]:
    """The OpenGL look: exposure, clamp to [0, 1] per channel, encode.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Scene-linear RGB, 1.0 = unit intensity.
    ev : float, optional
        Exposure in stops applied before clamping. Default 0.
    working_space : str, optional
        Space of ``rgb``. Default ``"lin_rec709"``.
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
    working_space: str,
    encoding: str,
    params: dict[str, object],
) -> NDArray[np.floating]:
    """Exposure, display primaries, tone curve ``method`` on the non-negative part, encode."""
    linear = display_linear(rgb, ev, working_space=working_space, encoding=encoding)
    enc = get_encoding(encoding)
    mapped = _tonemap.tonemap(np.maximum(linear, 0.0), method, colourspace=enc.colour, **params)
    return encode(mapped.astype(linear.dtype, copy=False), encoding)


def display_reinhard(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    white: float | None = None,
    working_space: str = "lin_rec709",
    encoding: str = "srgb",
) -> NDArray[np.floating]:
    """Luminance Reinhard (hue-preserving) after exposure, then encode.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Scene-linear RGB, 1.0 = unit intensity.
    ev : float, optional
        Exposure in stops. Default 0.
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


def display_pbr_neutral(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    working_space: str = "lin_rec709",
    encoding: str = "srgb",
) -> NDArray[np.floating]:
    """Khronos PBR Neutral after exposure, then encode.

    See :func:`phonglab.tonemap.tonemap_pbr_neutral`; arguments and result as
    :func:`display_clip`.
    """
    return _tone_mapped("pbr-neutral", rgb, ev, working_space, encoding, {})


def display_agx(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    working_space: str = "lin_rec709",
    encoding: str = "srgb",
) -> NDArray[np.floating]:
    """The AgX base transform (three.js ``AgXToneMapping``) after exposure, then encode.

    See :func:`phonglab.tonemap.tonemap_agx`; arguments and result as
    :func:`display_clip`.
    """
    return _tone_mapped("agx", rgb, ev, working_space, encoding, {})


def _tone_curve_display(method: str) -> Callable[..., NDArray[np.floating]]:
    """Make the display for tone curve ``method`` of :data:`phonglab.tonemap.TONEMAPS`."""

    def display(
        rgb: ArrayLike,
        ev: float = 0.0,
        *,
        working_space: str = "lin_rec709",
        encoding: str = "srgb",
        **params: object,
    ) -> NDArray[np.floating]:
        return _tone_mapped(method, rgb, ev, working_space, encoding, params)

    display.__name__ = f"display_{method.replace('-', '_')}"
    display.__doc__ = (
        f"Exposure, tone curve {method!r} of phonglab.tonemap (keyword parameters "
        "passed to it), clamp, encode; arguments and result as display_clip."
    )
    return display


@functools.cache
def _ocio_module() -> ModuleType:
    """Return PyOpenColorIO, imported on first use."""
    import PyOpenColorIO

    return PyOpenColorIO


@functools.cache
def _ocio_config(path: str):
    """Load (once) the OCIO config at ``path`` or a built-in ``ocio://`` URI."""
    ocio = _ocio_module()
    try:
        return ocio.Config.CreateFromFile(path)
    except Exception as error:  # PyOpenColorIO raises its own Exception subclass
        detail = " ".join(str(error).split())
        raise ValueError(f"cannot load OCIO config {path!r} ({detail})") from error


def _ocio_source(config, path: str, space: WorkingSpace, source: str | None) -> str:
    """Name of the OCIO colour space the render is in, checked against the config."""
    candidates = [source] if source is not None else [space.ocio, space.name]
    for name in candidates:
        found = config.getColorSpace(name)
        if found is not None:
            return found.getName()
    valid = ", ".join(config.getColorSpaceNames())
    raise ValueError(
        f"OCIO config {path!r} has no colour space {candidates[0]!r}; "
        f"pass ocio_source, one of: {valid}"
    )


def _ocio_display_view(config, path: str, display: str | None, view: str | None) -> tuple[str, str]:
    """Resolve and check a display and view of ``config`` (defaults: the config's)."""
    displays = list(config.getDisplays())
    display = config.getDefaultDisplay() if display is None else display
    if display not in displays:
        raise ValueError(
            f"OCIO config {path!r} has no display {display!r}; choose one of: {', '.join(displays)}"
        )
    views = list(config.getViews(display))
    view = config.getDefaultView(display) if view is None else view
    if view not in views:
        raise ValueError(
            f"OCIO display {display!r} of {path!r} has no view {view!r}; "
            f"choose one of: {', '.join(views)}"
        )
    return display, view


@functools.cache
def _ocio_processor(path: str, source: str, display: str, view: str):
    """Return (once) the CPU processor for ``source`` -> ``display``/``view``."""
    ocio = _ocio_module()
    config = _ocio_config(path)
    processor = config.getProcessor(source, display, view, ocio.TRANSFORM_DIR_FORWARD)
    return processor.getDefaultCPUProcessor()


def _apply_ocio(processor, rgb: NDArray[np.floating]) -> NDArray[np.floating]:
    """Run an OCIO CPU processor over (..., 3) values (in float32), clamped to [0, 1]."""
    pixels = np.ascontiguousarray(rgb.reshape(-1, 3), dtype=np.float32)
    if pixels.size:
        processor.applyRGB(pixels)
    return np.clip(pixels.reshape(rgb.shape), 0.0, 1.0).astype(rgb.dtype, copy=False)


def display_ocio(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    ocio_config: str | os.PathLike[str] | None = None,
    ocio_display: str | None = None,
    ocio_view: str | None = None,
    ocio_source: str | None = None,
    working_space: str = "lin_rec709",
    encoding: str = "srgb",
) -> NDArray[np.floating]:
    """Exposure, then a display/view transform of an OpenColorIO config.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Scene-linear RGB in ``working_space``, 1.0 = unit intensity.
    ev : float, optional
        Exposure in stops, applied before the OCIO transform. Default 0.
    ocio_config : str or os.PathLike
        Path of a ``config.ocio``, or a built-in URI such as
        ``"ocio://cg-config-latest"`` or ``"ocio://studio-config-latest"``.
        Required.
    ocio_display, ocio_view : str, optional
        Display and view; defaults are the config's default display and its
        default view.
    ocio_source : str, optional
        The config's name (or alias) of the render's colour space; default the
        working space's OCIO name (``"Linear Rec.709 (sRGB)"``, ``"ACEScg"``, ...).
    working_space : str, optional
        Space of ``rgb``. Default ``"lin_rec709"``.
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
        If ``ocio_config`` is missing or unreadable, or the display, view or
        source colour space is not in the config; the message lists the valid
        names.
    """
    del encoding
    if ocio_config is None:
        raise ValueError("display 'ocio' needs ocio_config (a config.ocio path or ocio:// URI)")
    return _ocio_transform(rgb, ev, os.fspath(ocio_config), ocio_display, ocio_view,
                           ocio_source, working_space)


def _ocio_transform(
    rgb: ArrayLike,
    ev: float,
    path: str,
    display: str | None,
    view: str | None,
    source: str | None,
    working_space: str,
) -> NDArray[np.floating]:
    """Shared body of :func:`display_ocio` and :func:`display_aces`."""
    space = get_working_space(working_space)
    config = _ocio_config(path)
    display, view = _ocio_display_view(config, path, display, view)
    source = _ocio_source(config, path, space, source)
    exposed = exposure(rgb, ev)
    return _apply_ocio(_ocio_processor(path, source, display, view), exposed)


def display_aces(
    rgb: ArrayLike,
    ev: float = 0.0,
    *,
    working_space: str = "lin_rec709",
    encoding: str = "srgb",
    ocio_config: str | os.PathLike[str] = ACES_CONFIG,
    ocio_display: str | None = None,
    ocio_view: str | None = None,
    ocio_source: str | None = None,
) -> NDArray[np.floating]:
    """ACES 2.0 SDR 100-nit output through OpenColorIO's built-in CG config.

    The source colour space is the render's working space (``"Linear Rec.709
    (sRGB)"`` for ``lin_rec709``, ``"ACEScg"`` for ``acescg``...). The encoding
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
        Overrides, as :func:`display_ocio` (default config
        ``"ocio://cg-config-latest"``; display and view from ``encoding``).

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
    enc = get_encoding(encoding)
    display = enc.ocio_display if ocio_display is None else ocio_display
    view = enc.aces_view if ocio_view is None and ocio_display is None else ocio_view
    return _ocio_transform(rgb, ev, os.fspath(ocio_config), display, view, ocio_source,
                           working_space)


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
        for name in _tonemap.TONEMAPS
        if name not in ("reinhard", "pbr-neutral", "agx")
    },
}

#: One line per display, for a listing.
DISPLAY_DESCRIPTIONS: dict[str, str] = {
    "clip": "clamp each channel to [0, 1], then encode: the slides' / OpenGL look (default)",
    "aces": "ACES 2.0 SDR 100 nits through OpenColorIO's built-in cg-config-latest",
    "ocio": "any display/view of an OpenColorIO config (ocio_config, ocio_display, ocio_view)",
    **{name: entry.description for name, entry in _tonemap.TONEMAPS.items()},
}

#: Displays whose tone curve keeps every pixel's R:G:B ratio (only luminance is
#: compressed), usable as the hue reference in :mod:`phonglab.compare`.
HUE_PRESERVING_DISPLAYS = frozenset(
    name for name, entry in _tonemap.TONEMAPS.items() if entry.hue_preserving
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
    ValueError
        If ``method`` is not registered; the message lists the registered names.
    """
    try:
        operator = DISPLAYS[method]
    except KeyError:
        names = ", ".join(DISPLAYS)
        raise ValueError(
            f"unknown display method {method!r}; choose one of: {names}"
        ) from None
    return operator(rgb, **kwargs)


def dither(encoded: ArrayLike, bits: int = 8, seed: int = 0) -> NDArray[np.float64]:
    """Add seeded triangular (TPDF) noise of +-1 code value before quantizing.

    The noise is the sum of two independent uniform variables on [-1/2, 1/2)
    code values, so the mean of the quantized value equals the input (no
    banding on smooth ramps); the same seed gives the same noise.

    Parameters
    ----------
    encoded : array_like, shape (...)
        Display-encoded values in [0, 1].
    bits : int, optional
        Bit depth the result is meant for (8 or 16); sets the code-value size.
        Default 8.
    seed : int, optional
        Seed of :func:`numpy.random.default_rng`. Default 0.

    Returns
    -------
    numpy.ndarray, shape (...)
        ``encoded`` plus noise, clipped to [0, 1], float64.

    Raises
    ------
    ValueError
        If ``bits`` is not 8 or 16 or ``encoded`` holds NaN or infinity.
    """
    if bits not in _QUANTIZE_DTYPES:
        raise ValueError(f"bits must be 8 or 16, got {bits!r}")
    values = np.asarray(_as_float(encoded), dtype=np.float64)
    _require_finite(values, "encoded")
    rng = np.random.default_rng(seed)
    noise = rng.random(values.shape) + rng.random(values.shape) - 1.0
    return np.clip(values + noise / float(2**bits - 1), 0.0, 1.0)


def quantize(
    encoded: ArrayLike, bits: int, *, dither_seed: int | None = None
) -> NDArray[np.unsignedinteger]:
    """Quantize encoded values in [0, 1] to integer code values, rounding half up.

    Parameters
    ----------
    encoded : array_like, shape (...)
        Display-encoded values in [0, 1] (for example from :func:`display_clip`).
    bits : int
        8 or 16.
    dither_seed : int, optional
        If given, :func:`dither` with this seed is applied first (after the
        range check); the same seed gives the same code values. Default
        ``None``: no dither.

    Returns
    -------
    numpy.ndarray, shape (...)
        ``floor(encoded * (2**bits - 1) + 0.5)`` as uint8 (8 bits) or uint16
        (16 bits).

    Raises
    ------
    ValueError
        If ``bits`` is not 8 or 16, or ``encoded`` holds NaN, infinity or values
        outside [0, 1] (a missing display transform, not something to round away).
    """
    if bits not in _QUANTIZE_DTYPES:
        raise ValueError(f"bits must be 8 or 16, got {bits!r}")
    values = _as_float(encoded)
    _require_finite(values, "encoded")
    outside = (values < 0.0) | (values > 1.0)
    if outside.any():
        raise ValueError(
            f"encoded has {_count_label(values, outside)} outside [0, 1]; "
            "apply a display transform before quantizing"
        )
    if dither_seed is not None:
        values = dither(values, bits, dither_seed)
    maxval = float(2**bits - 1)
    codes = np.floor(values.astype(np.float64) * maxval + 0.5)
    return codes.astype(_QUANTIZE_DTYPES[bits])

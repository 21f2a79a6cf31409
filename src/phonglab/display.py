"""Display transforms: scene-linear RGB to display-encoded values.

Pure functions on arrays; nothing here reads or writes files. Scene-linear
values use phonglab's single scale: 1.0 is the slides' unit intensity, and a
display maps 1.0 (after exposure) to full white. Colour channels are on the
last axis; any leading shape is allowed, so a (H, W, 3) image and a (3,) colour
go through the same function.

The encoding is the sRGB transfer function of IEC 61966-2-1:1999. Display
operators are chosen by name from :data:`DISPLAYS`; :func:`display_clip` (the
OpenGL look: exposure, clamp to [0, 1], encode) is the first of them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "DISPLAYS",
    "clip",
    "display_clip",
    "exposure",
    "quantize",
    "srgb_decode",
    "srgb_encode",
    "to_display",
]

#: Linear value below which the sRGB curve is the straight segment ``12.92 x``.
SRGB_LINEAR_THRESHOLD = 0.0031308
#: Encoded value below which the sRGB inverse is the straight segment ``V / 12.92``.
SRGB_ENCODED_THRESHOLD = 0.04045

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


def display_clip(rgb: ArrayLike, ev: float = 0.0) -> NDArray[np.floating]:
    """The OpenGL look: exposure, clamp to [0, 1] per channel, sRGB encode.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Scene-linear RGB, 1.0 = unit intensity.
    ev : float, optional
        Exposure in stops applied before clamping. Default 0.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        sRGB-encoded values in [0, 1], ready for :func:`quantize`.

    Raises
    ------
    ValueError
        If ``rgb`` holds NaN or infinity.
    """
    return srgb_encode(clip(exposure(rgb, ev)))


#: Display operators by name. Each takes ``(rgb, ev=0.0)`` scene-linear RGB of
#: shape (..., 3) and returns encoded values in [0, 1] of the same shape.
DISPLAYS: dict[str, Callable[..., NDArray[np.floating]]] = {
    "clip": display_clip,
}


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
        Passed to the operator (for example ``ev``).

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
        names = ", ".join(sorted(DISPLAYS))
        raise ValueError(
            f"unknown display method {method!r}; choose one of: {names}"
        ) from None
    return operator(rgb, **kwargs)


def quantize(encoded: ArrayLike, bits: int) -> NDArray[np.unsignedinteger]:
    """Quantize encoded values in [0, 1] to integer code values, rounding half up.

    Parameters
    ----------
    encoded : array_like, shape (...)
        Display-encoded values in [0, 1] (for example from :func:`display_clip`).
    bits : int
        8 or 16.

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
    maxval = float(2**bits - 1)
    codes = np.floor(values.astype(np.float64) * maxval + 0.5)
    return codes.astype(_QUANTIZE_DTYPES[bits])

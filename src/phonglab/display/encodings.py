"""Display encodings: the transfer functions and the primaries of the displays phonglab encodes for.

An `Encoding` names its primaries by an entry of THE working-space table (`phonglab.spaces`): Rec. 709 (the
``sRGB`` entry) for ``srgb`` and ``gamma2.2``, P3-D65 (the ``Display P3`` entry) for ``display-p3``. Its
transfer function is the piecewise sRGB curve (IEC 61966-2-1:1999) or a pure 2.2 power. Values are
display-linear in, encoded out, both in [0, 1]; channels on the last axis, any leading shape.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._lookup import choose
from ..spaces import WorkingSpace, working_space
from ._arrays import as_float, require_finite

__all__ = [
    "ENCODINGS",
    "Encoding",
    "clip",
    "decode",
    "encode",
    "gamma22_decode",
    "gamma22_encode",
    "get_encoding",
    "srgb_decode",
    "srgb_encode",
]

#: Linear value below which the sRGB curve is the straight segment ``12.92 x``.
SRGB_LINEAR_THRESHOLD = 0.0031308
#: Encoded value below which the sRGB inverse is the straight segment ``V / 12.92``.
SRGB_ENCODED_THRESHOLD = 0.04045
#: Exponent of the pure-power "gamma 2.2" display.
GAMMA_22 = 2.2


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
    return _unit(rgb, "rgb")


def _unit(values: ArrayLike, name: str) -> NDArray[np.floating]:
    """``values`` as floats (float32 kept), checked finite (`ValueError` naming ``name``), clamped to [0, 1]."""
    array = as_float(values)
    require_finite(array, name)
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
    values = _unit(linear, "linear")
    encoded: NDArray[np.floating] = np.power(values, 1.0 / 2.4)  # in the values' precision, then in place
    encoded *= 1.055
    encoded -= 0.055
    np.multiply(values, 12.92, out=encoded, where=values <= SRGB_LINEAR_THRESHOLD)
    return encoded


def srgb_decode(encoded: ArrayLike) -> NDArray[np.floating]:
    """Invert :func:`srgb_encode` on values clipped to [0, 1].

    ``V / 12.92`` for ``V <= 0.04045``, ``((V + 0.055) / 1.055)**2.4`` above; shapes, dtypes and errors as
    :func:`srgb_encode`.
    """
    values = _unit(encoded, "encoded")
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
    values = _unit(linear, "linear")
    return np.power(values, 1.0 / GAMMA_22).astype(values.dtype, copy=False)


def gamma22_decode(encoded: ArrayLike) -> NDArray[np.floating]:
    """Invert :func:`gamma22_encode`: ``V**2.2`` on values clipped to [0, 1] (shapes, dtypes and errors alike)."""
    values = _unit(encoded, "encoded")
    return np.power(values, GAMMA_22).astype(values.dtype, copy=False)


@dataclass(frozen=True)
class Encoding:
    """A display encoding: primaries, transfer function, and its OCIO display.

    Attributes
    ----------
    name : str
        Key in :data:`ENCODINGS`.
    space : phonglab.spaces.WorkingSpace
        The entry of the working-space table with the display's primaries and white.
    encode, decode : callable
        Transfer function and its inverse on values in [0, 1].
    ocio_display : str
        Matching display in OpenColorIO's CG config.
    aces_view : str
        The ACES 2.0 SDR view for that display.
    description : str
        One line for a listing.
    interop_id : str
        The display colour space's OCIO/Color Interop Forum interop ID (what the PNG's tags say).
    """

    name: str
    space: WorkingSpace
    encode: Callable[[ArrayLike], NDArray[np.floating]]
    decode: Callable[[ArrayLike], NDArray[np.floating]]
    ocio_display: str
    aces_view: str
    description: str
    interop_id: str


#: Output encodings by name.
ENCODINGS: dict[str, Encoding] = {
    enc.name: enc
    for enc in (
        Encoding("srgb", working_space("sRGB"), srgb_encode, srgb_decode, "sRGB - Display",
                 "ACES 2.0 - SDR 100 nits (Rec.709)",
                 "Rec. 709 primaries, piecewise sRGB curve (IEC 61966-2-1), the default", "srgb_rec709_display"),
        Encoding("gamma2.2", working_space("sRGB"), gamma22_encode, gamma22_decode,
                 "Gamma 2.2 Rec.709 - Display", "ACES 2.0 - SDR 100 nits (Rec.709)",
                 "Rec. 709 primaries, pure 2.2 power", "g22_rec709_display"),
        Encoding("display-p3", working_space("Display P3"), srgb_encode, srgb_decode, "Display P3 - Display",
                 "ACES 2.0 - SDR 100 nits (P3 D65)",
                 "Display P3: P3-D65 primaries, piecewise sRGB curve", "srgb_p3d65_display"),
    )
}


def get_encoding(name: str | Encoding) -> Encoding:
    """Return the :class:`Encoding` called ``name`` (case-insensitive); an `Encoding` is returned as is.

    Raises
    ------
    phonglab.errors.InputError
        If the name is unknown (key ``encoding``); the reason lists the valid ones.
    """
    if isinstance(name, Encoding):
        return name
    return ENCODINGS[choose(name, ENCODINGS, "display encoding", key="encoding")]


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
    return get_encoding(encoding).encode(linear)  # each transfer function clamps first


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

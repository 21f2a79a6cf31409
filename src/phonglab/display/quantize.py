"""Quantisation: display-encoded values in [0, 1] to 8- or 16-bit code values (after an optional dither)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._arrays import as_float, count_label, require_finite

__all__ = ["dither", "quantize"]

_QUANTIZE_DTYPES = {8: np.uint8, 16: np.uint16}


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
    values = np.asarray(as_float(encoded), dtype=np.float64)
    require_finite(values, "encoded")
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
    values = as_float(encoded)
    require_finite(values, "encoded")
    if values.size and (values.min() < 0.0 or values.max() > 1.0):
        raise ValueError(
            f"encoded has {count_label(values, (values < 0.0) | (values > 1.0))} outside [0, 1]; "
            "apply a display transform before quantizing"
        )
    if dither_seed is not None:
        values = dither(values, bits, dither_seed)
    scaled = values.astype(np.float64)  # in place from here: one float64 copy, then the code values
    scaled *= float(2**bits - 1)
    scaled += 0.5
    return np.floor(scaled, out=np.empty(scaled.shape, _QUANTIZE_DTYPES[bits]), casting="unsafe")

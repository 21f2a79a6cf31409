"""Array checks shared by the display modules: float promotion and NaN/infinity errors that count pixels."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["as_float", "count_label", "require_finite"]


def as_float(values: ArrayLike) -> NDArray[np.floating]:
    """``values`` as a floating array, keeping float32/float64 as given (integers are promoted to float64)."""
    array = np.asarray(values)
    if not np.issubdtype(array.dtype, np.floating):
        array = array.astype(np.float64)
    return array


def count_label(array: NDArray, mask: NDArray[np.bool_]) -> str:
    """How many pixels (arrays with 3 channels on the last axis) or values ``mask`` flags: ``"2 pixels"``."""
    if array.ndim >= 1 and array.shape[-1] == 3:
        count = int(np.count_nonzero(mask.any(axis=-1)))
        return f"{count} pixel{'s' if count != 1 else ''}"
    count = int(np.count_nonzero(mask))
    return f"{count} value{'s' if count != 1 else ''}"


def require_finite(array: NDArray, name: str) -> None:
    """Raise `ValueError` naming ``name`` and the number of pixels holding NaN or infinity, if any."""
    if not np.isfinite(array).all():
        raise ValueError(f"{name} has {count_label(array, ~np.isfinite(array))} with NaN or infinite values")

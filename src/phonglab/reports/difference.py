"""CIE ΔE2000 between two linear RGB images of one working space (colour-science loads on first use)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._colour import colour_science
from ..spaces import WorkingSpace, working_space

__all__ = ["delta_e2000_linear"]


def delta_e2000_linear(rgb_a: ArrayLike, rgb_b: ArrayLike, space: str | WorkingSpace) -> NDArray[np.float64]:
    """CIE ΔE2000 per pixel between two linear RGB images.

    Parameters
    ----------
    rgb_a, rgb_b : array_like, shape (..., 3)
        Linear RGB in ``space`` (negative channels count as 0); 1.0 is the space's white, so HDR values give
        L* > 100.
    space : str or phonglab.spaces.WorkingSpace
        Their working space: RGB → XYZ with its matrix, CIE L*a*b* relative to its whitepoint.

    Returns
    -------
    numpy.ndarray, shape (...)
        ΔE2000 per pixel, float64.
    """
    colour = colour_science()
    entry = working_space(space, key="space")
    labs = [colour.XYZ_to_Lab(entry.RGB_to_XYZ(np.maximum(np.asarray(rgb, dtype=np.float64), 0.0)),
                              entry.whitepoint) for rgb in (rgb_a, rgb_b)]
    return np.asarray(colour.delta_E(labs[0], labs[1], method="CIE 2000"), dtype=np.float64)

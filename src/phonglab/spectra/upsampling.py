"""RGB → spectrum upsampling of reflectances: Jakob and Hanika (2019) and Mallett and Yuksel (2019).

Each method is ``f(rgb (3,), colorimetry) -> (K,) reflectance`` on the colorimetry's grid, whose colour under
the scene white is ``rgb`` in the working space (`RGB_TO_SPECTRUM_METHODS`); `Colorimetry.reflectance_from_RGB`
chooses one by name and caches its results. colour-science is imported on first use.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from .._colour import colour_science
from .._lookup import choose
from ..errors import InputError
from ..spaces import WorkingSpace
from .spectrum import SpectralGrid

if TYPE_CHECKING:
    from .colorimetry import Colorimetry

__all__ = ["RGB_TO_SPECTRUM_METHODS", "cached_reflectance", "upsampling_method"]


def _sigmoid(coefficients: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Jakob and Hanika's sigmoid polynomial ½ + U / (2√(1 + U²)), U = c₀x² + c₁x + c₂."""
    u = (coefficients[0] * x + coefficients[1]) * x + coefficients[2]
    return 0.5 + u / (2.0 * np.sqrt(1.0 + u * u))


def _polish_Jakob2019(
    coefficients: np.ndarray, target: np.ndarray, weights: np.ndarray, x: np.ndarray
) -> tuple[np.ndarray, float]:
    """Polish the dimensionless coefficients with Newton steps until ``weights.T @ R`` meets ``target`` (3,).

    Returns (coefficients, residual); the residual is at rounding level where a solution exists.
    """
    c = np.array(coefficients, dtype=np.float64)
    best, best_residual = c.copy(), np.inf
    for _ in range(30):
        with np.errstate(over="ignore", invalid="ignore"):
            u = (c[0] * x + c[1]) * x + c[2]
            t = np.sqrt(1.0 + u * u)
            r = 0.5 + u / (2.0 * t)
            residual_vector = r @ weights - target
        residual = float(np.abs(residual_vector).max())
        if not np.isfinite(residual):
            break
        if residual < best_residual:
            best, best_residual = c.copy(), residual
        if residual < 1e-13:
            break
        d_r = 0.5 / (t * t * t)
        jacobian = (np.stack([x * x, x, np.ones_like(x)], axis=1) * d_r[:, None]).T @ weights  # (3 coeff, 3)
        try:
            step = np.linalg.solve(jacobian.T, residual_vector)
        except np.linalg.LinAlgError:
            break
        c = c - step
    return best, best_residual


_JAKOB_TOLERANCE = 1e-6
"""Largest working-space round-trip error accepted for a Jakob 2019 reflectance."""

_JAKOB_FLOOR = 1e-4
"""Smallest channel value a Jakob 2019 reflectance is solved for."""


def _reflectance_Jakob2019(rgb: np.ndarray, colorimetry: Colorimetry) -> np.ndarray:
    """Jakob and Hanika (2019): a sigmoid-polynomial reflectance whose colour under the white is ``rgb``.

    colour-science's ``find_coefficients_Jakob2019`` solves (in CIELAB, under the working space's white
    illuminant); a few Newton steps in the working space then make the round trip exact to ~1e-12.
    A sigmoid spectrum is never exactly 0, so channels below `_JAKOB_FLOOR` are solved as `_JAKOB_FLOOR`
    (an RGB error of at most 1e-4: red plastic's (0.5, 0, 0) works).
    """
    if np.any(rgb < 0) or np.any(rgb > 1):
        raise ValueError(f"RGB {tuple(float(v) for v in rgb)}: Jakob 2019 needs reflectances in [0, 1] per channel")
    rgb = np.maximum(rgb, _JAKOB_FLOOR)
    grid = colorimetry.grid
    colour = colour_science()
    from colour.recovery import find_coefficients_Jakob2019

    cmfs = colour.MultiSpectralDistributions(grid.cmfs, grid.wavelengths)
    white = colour.SpectralDistribution(colorimetry.white.values, grid.wavelengths)
    XYZ = colorimetry.RGB_to_XYZ(rgb)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        coefficients, _ = find_coefficients_Jakob2019(XYZ, cmfs, white, max_error=1e-3, dimensionalise=False)
    # target in the working space: RGB = R @ (W ⊙ cmfs) M^T / Σȳ
    weights = (colorimetry.white.values[:, None] * grid.cmfs / grid.cmfs[:, 1].sum()) @ colorimetry.matrix_XYZ_to_RGB.T
    x = np.linspace(0.0, 1.0, len(grid))
    coefficients, residual = _polish_Jakob2019(coefficients, rgb, weights, x)
    if residual > _JAKOB_TOLERANCE:
        raise ValueError(f"RGB {tuple(float(v) for v in rgb)}: no Jakob 2019 reflectance reproduces it in "
                         f"{colorimetry.space.name} (round-trip error {residual:.2g}); it lies outside the "
                         "colours of reflectances in (0, 1)")
    return _sigmoid(coefficients, x)


def _reflectance_Mallett2019(rgb: np.ndarray, colorimetry: Colorimetry) -> np.ndarray:
    """Mallett and Yuksel (2019): r·B_r + g·B_g + b·B_b with their sRGB basis spectra (sRGB only)."""
    _require_srgb(colorimetry.space)
    if np.any(rgb < 0) or np.any(rgb > 1):
        raise ValueError(f"RGB {tuple(float(v) for v in rgb)}: Mallett 2019 needs reflectances in [0, 1] per channel")
    return rgb @ _mallett_basis(colorimetry.grid)


@functools.lru_cache(maxsize=8)
def _mallett_basis(grid: SpectralGrid) -> np.ndarray:
    """(3, K) Mallett and Yuksel's red, green and blue basis spectra on ``grid``."""
    colour_science()
    from colour.recovery import MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019

    basis = MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019.copy().align(grid.shape)
    return np.array(basis.values, dtype=np.float64).T  # (3, K)


def _require_srgb(space: WorkingSpace) -> None:
    """Raise `InputError` unless ``space`` is sRGB, the only space of Mallett and Yuksel's basis."""
    if space.name != "sRGB":
        raise InputError(f"'Mallett 2019' works in sRGB only, not in {space.name!r}; use 'Jakob 2019'",
                         key="upsampling", value="Mallett 2019")


RGB_TO_SPECTRUM_METHODS: dict[str, Callable[[np.ndarray, Colorimetry], np.ndarray]] = {
    "Jakob 2019": _reflectance_Jakob2019,
    "Mallett 2019": _reflectance_Mallett2019,
}
"""Reflectance upsampling methods: name -> f(rgb (3,), colorimetry) -> (K,) reflectance."""


def upsampling_method(name: object, space: WorkingSpace) -> str:
    """Return the canonical name of the upsampling method ``name`` (a key of `RGB_TO_SPECTRUM_METHODS`).

    Raises
    ------
    InputError
        For an unknown method (with close matches), or a method that does not work in ``space``.
    """
    method = choose(name, RGB_TO_SPECTRUM_METHODS, "upsampling method", key="upsampling")
    if method == "Mallett 2019":
        _require_srgb(space)
    return method


_UPSAMPLED: dict[tuple[object, ...], np.ndarray] = {}
"""Upsampled reflectances, (colorimetry key, RGB) -> (K,) values: each distinct colour is solved once per
process."""
_UPSAMPLED_MAX = 4096


def cached_reflectance(triple: np.ndarray, colorimetry: Colorimetry, key: tuple[object, ...]) -> np.ndarray:
    """Return the (K,) read-only reflectance of ``colorimetry.upsampling`` for the RGB ``triple`` (3,).

    Black and greys (g, g, g) in [0, 1] become constant spectra (the exact solution of every method's round
    trip). ``key`` identifies the colorimetry (grid, white, matrix, method); results are cached per colour.
    """
    entry = (key, tuple(triple))
    values = _UPSAMPLED.get(entry)
    if values is None:
        if triple[0] == triple[1] == triple[2] and 0.0 <= triple[0] <= 1.0:
            values = np.full(len(colorimetry.grid), triple[0])
        else:
            values = RGB_TO_SPECTRUM_METHODS[colorimetry.upsampling](triple, colorimetry)
        values.setflags(write=False)
        if len(_UPSAMPLED) >= _UPSAMPLED_MAX:
            _UPSAMPLED.clear()
        _UPSAMPLED[entry] = values
    return values

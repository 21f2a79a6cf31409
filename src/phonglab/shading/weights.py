"""What the shading kernel is fed: the packed light table and the per-(material, light, term) weights.

The kernel never sees RGB products directly: it takes per-(material, light, term) weights W[m, i] (R ⊙ I in
RGB mode, `rgb_weights`; an integrated product spectrum in spectral mode, `phonglab.spectra.spectral_weights`),
so the same loop serves both. This module imports no compiled code.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import InputError
from ..model.light_model import LightModel
from ..model.lights import AmbientLight, DirectionalLight, PointLight, SpotLight
from ..model.materials import Material

__all__ = ["AOV_NAMES", "LIGHT_COLUMNS", "WEIGHT_NAMES", "ShadingWeights", "checked_weights", "coordinate_limit",
           "first_non_finite", "in_dtype", "pack_lights", "rgb_weights"]

AOV_NAMES = ("emission", "ambient", "diffuse", "specular")
"""Per-term buffers returned by ``shade(..., aovs=True)``, in this order; they sum to the unclamped total."""

# Columns of the packed light table (one row per non-ambient light), read by the kernel.
POSITIONAL, X, Y, Z, SX, SY, SZ, COS_CUTOFF, EXPONENT, KC, KL, KQ, HAS_SPOT = range(13)
LIGHT_COLUMNS = 13
"""Number of columns of the table `pack_lights` returns."""

WEIGHT_NAMES = ("ambient", "diffuse", "specular", "emission", "global_ambient", "shininess")
"""The `ShadingWeights` fields, in the order the kernel takes them."""


@dataclass(frozen=True)
class ShadingWeights:
    """Per-(material, light, term) weights fed to the kernel, in the working space.

    ``M`` materials (front ones first, then their back materials), ``L`` non-ambient lights.

    Attributes
    ----------
    ambient, diffuse, specular
        (M, L, 3): R_a ⊙ I_a, R_d ⊙ I_d, R_s ⊙ I_s for each material and light.
    emission
        (M, 3): E.
    global_ambient
        (M, 3): R_a ⊙ (global ambient + Σ ambient lights).
    shininess
        (M,): σ.
    """

    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    emission: np.ndarray
    global_ambient: np.ndarray
    shininess: np.ndarray


def pack_lights(
    lights: Sequence[object], dtype: npt.DTypeLike = np.float64
) -> tuple[np.ndarray, list[Any], list[AmbientLight]]:
    """Split lights into the kernel's geometry table and the ambient lights.

    Parameters
    ----------
    lights
        `AmbientLight`, `DirectionalLight`, `PointLight` and `SpotLight` objects, in any order.
    dtype
        The table's floating-point type (the samples' dtype).

    Returns
    -------
    table
        (L, 13) array: positional flag, position (or unit direction towards the light), unit spot axis,
        cos δ, τ, k_c, k_l, k_q, has-spot flag.
    shaded
        The L non-ambient lights, in table order.
    ambient
        The `AmbientLight` instances.

    Raises
    ------
    TypeError
        For an entry that is not a light.
    """
    rows, shaded, ambient = [], [], []
    for index, light in enumerate(lights):
        if isinstance(light, AmbientLight):
            ambient.append(light)
            continue
        row = np.zeros(LIGHT_COLUMNS)
        if isinstance(light, DirectionalLight):
            row[X : Z + 1] = [-c for c in light.direction]
            row[KC] = 1.0
        elif isinstance(light, (PointLight, SpotLight)):
            row[POSITIONAL] = 1.0
            row[X : Z + 1] = light.position
            row[KC : KQ + 1] = light.attenuation
            if isinstance(light, SpotLight) and light.cutoff != 180.0:
                row[HAS_SPOT] = 1.0
                row[SX : SZ + 1] = light.direction
                row[COS_CUTOFF] = light.cos_cutoff
                row[EXPONENT] = light.exponent
        else:
            raise TypeError(f"lights[{index}]: expected a light, got {light!r}")
        rows.append(row)
        shaded.append(light)
    table = np.array(rows, dtype=dtype).reshape(len(rows), LIGHT_COLUMNS)
    return table, shaded, ambient


def _colours(objects: Sequence[object], name: str) -> np.ndarray:
    """(len(objects), 3) float64: attribute ``name`` (an RGB triple) of each object."""
    return np.array([getattr(o, name) for o in objects], dtype=np.float64).reshape(len(objects), 3)


def rgb_weights(
    materials: Sequence[Material], shaded: Sequence[object], ambient: Sequence[AmbientLight], model: LightModel
) -> ShadingWeights:
    """Return the RGB weights: each term's material reflectance times the light intensity, per channel.

    Parameters
    ----------
    materials
        The M materials (front ones, then back ones).
    shaded
        The L non-ambient lights, in `pack_lights` order.
    ambient
        The ambient lights, added to ``model.global_ambient``.
    model
        The light model (its global ambient).

    Returns
    -------
    ShadingWeights
        The products R ⊙ I per (material, light, term), RGB mode's weights.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # overflowing products become inf: `first_non_finite`
        ambient_total = np.asarray(model.global_ambient) + _colours(ambient, "colour").sum(axis=0)
        r_a = _colours(materials, "ambient")
        return ShadingWeights(
            ambient=r_a[:, None, :] * _colours(shaded, "ambient")[None],
            diffuse=_colours(materials, "diffuse")[:, None, :] * _colours(shaded, "diffuse")[None],
            specular=_colours(materials, "specular")[:, None, :] * _colours(shaded, "specular")[None],
            emission=_colours(materials, "emission"),
            global_ambient=r_a * ambient_total,
            shininess=np.array([m.shininess for m in materials], dtype=np.float64),
        )


def _weight_shapes(materials: int, lights: int) -> dict[str, tuple[int, ...]]:
    """The shape of each `ShadingWeights` field for ``materials`` rows (front, then back) and ``lights``."""
    per_light = (materials, lights, 3)
    return dict(ambient=per_light, diffuse=per_light, specular=per_light, emission=(materials, 3),
                global_ambient=(materials, 3), shininess=(materials,))


def checked_weights(weights: object, materials: int, lights: int) -> dict[str, np.ndarray]:
    """Check user-given weights against the materials and lights they are for.

    Parameters
    ----------
    weights
        A `ShadingWeights`.
    materials
        M, the number of material rows: the front materials, then as many back materials.
    lights
        L, the number of non-ambient lights.

    Returns
    -------
    dict of str to ndarray
        The `WEIGHT_NAMES` fields as float64 arrays of their documented shapes (not yet checked for range:
        `first_non_finite` does that in the kernel's dtype).

    Raises
    ------
    TypeError
        If ``weights`` is not a `ShadingWeights`.
    InputError
        With key ``weights.<field>``: a field that is not a real array of its shape, or a negative shininess.
    """
    if not isinstance(weights, ShadingWeights):
        raise TypeError(f"weights: expected a ShadingWeights, got {type(weights).__name__}")
    arrays = {}
    for name, shape in _weight_shapes(materials, lights).items():
        value = getattr(weights, name)
        try:
            array = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError("expected an array of real numbers", key=f"weights.{name}", value=value) from None
        if array.shape != shape:
            raise InputError(f"shape must be {shape} for {materials // 2} materials (front, then back) and "
                             f"{lights} non-ambient lights", key=f"weights.{name}", value=array.shape)
        arrays[name] = array
    if (arrays["shininess"] < 0).any():  # NaN is left to first_non_finite
        raise InputError("must be >= 0", key="weights.shininess", value=arrays["shininess"])
    return arrays


def in_dtype(arrays: dict[str, np.ndarray], dtype: npt.DTypeLike) -> dict[str, np.ndarray]:
    """The arrays, C-contiguous in ``dtype``; values beyond its range become ±inf (no warning)."""
    with np.errstate(over="ignore"):
        return {name: np.ascontiguousarray(array, dtype=dtype) for name, array in arrays.items()}


def coordinate_limit(dtype: npt.DTypeLike) -> float:
    """Largest |coordinate| of a sample, light or eye whose squared distances (up to 12 c²) fit ``dtype``."""
    return float(np.sqrt(np.finfo(dtype).max / 12))


def first_non_finite(arrays: dict[str, np.ndarray]) -> tuple[str, tuple[int, ...]] | None:
    """The name and index of the first NaN or infinite entry of ``arrays``, or None where all are finite."""
    for name, array in arrays.items():
        if not np.isfinite(array).all():
            return name, tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
    return None

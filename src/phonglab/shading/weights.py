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

from ..model.light_model import LightModel
from ..model.lights import AmbientLight, DirectionalLight, PointLight, SpotLight
from ..model.materials import Material

__all__ = ["AOV_NAMES", "LIGHT_COLUMNS", "ShadingWeights", "pack_lights", "rgb_weights"]

AOV_NAMES = ("emission", "ambient", "diffuse", "specular")
"""Per-term buffers returned by ``shade(..., aovs=True)``, in this order; they sum to the unclamped total."""

# Columns of the packed light table (one row per non-ambient light), read by the kernel.
POSITIONAL, X, Y, Z, SX, SY, SZ, COS_CUTOFF, EXPONENT, KC, KL, KQ, HAS_SPOT = range(13)
LIGHT_COLUMNS = 13
"""Number of columns of the table `pack_lights` returns."""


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

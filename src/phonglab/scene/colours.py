"""Colour values in scene files: an RGB triple, or a spectrum (spectral mode, and its naive RGB stand-in).

A colour key accepts
- ``[r, g, b]``: linear RGB in the working space (upsampled in spectral mode: Jakob 2019 or Mallett 2019 for
  reflectances, an illuminant-shaped spectrum for lights);
- a string: a named illuminant for light-like keys (``"D65"``, ``"A"``, ``"FL2"``, ``"LED-B1"`` …) or a named
  reflectance for material reflectances (``"BabelColor Average/dark skin"``);
- a table with one source and an optional ``intensity`` scale: ``{illuminant = "A"}``,
  ``{blackbody = 3200}``, ``{reflectance = "…"}``, ``{csv = "file.csv"}`` (rows of wavelength nm, value;
  relative to the scene file), ``{samples = [[nm, value], …]}``, ``{rgb = [r, g, b]}``; ``normalise = true``
  scales a CSV or inline light spectrum to unit luminance (named illuminants and blackbodies always are).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..spectra import colorimetry as spectra
from .._validate import as_scalar, as_triple
from ..spectra.colorimetry import SpectralGrid, Spectrum

__all__ = ["SpectrumSpec", "parse_colour", "resolve_colour", "SOURCES"]

SOURCES = ("illuminant", "blackbody", "reflectance", "csv", "samples", "rgb")
_OPTIONS = ("intensity", "normalise")


@dataclass(frozen=True)
class SpectrumSpec:
    """A colour key's value that is not a plain triple, kept until the wavelength grid is known."""

    raw: Any


def parse_colour(value: object) -> SpectrumSpec:
    """Check the shape of a colour value that is a name or a source table; its numbers are checked when it is
    resolved."""
    if isinstance(value, str):
        return SpectrumSpec(value)
    if isinstance(value, Mapping):
        sources = [key for key in value if key in SOURCES]
        unknown = [key for key in value if key not in SOURCES and key not in _OPTIONS]
        if unknown:
            raise ValueError(f"unknown key {unknown[0]!r} in a colour table (sources: {', '.join(SOURCES)}; "
                             f"options: {', '.join(_OPTIONS)})")
        if len(sources) != 1:
            raise ValueError(f"a colour table needs exactly one of {', '.join(SOURCES)}, got {dict(value)!r}")
        return SpectrumSpec(dict(value))
    raise TypeError(f"expected [r, g, b], a spectrum name or a table like {{illuminant = \"D65\"}}, got {value!r}")


def resolve_colour(value, role: str, grid: SpectralGrid, folder: Path) -> tuple[float, float, float] | Spectrum:
    """Turn a parsed colour into an RGB triple or a `Spectrum` on ``grid``.

    ``role`` is ``"reflectance"`` (material ambient/diffuse/specular: names are reflectances) or ``"light"``
    (everything else: names are illuminants).
    """
    if not isinstance(value, SpectrumSpec):
        return value
    raw = value.raw
    if isinstance(raw, str):
        return spectra.reflectance(raw, grid) if role == "reflectance" else spectra.illuminant(raw, grid)
    intensity = raw.get("intensity", 1.0)
    normalise = raw.get("normalise", False)
    if "rgb" in raw:
        scale = as_scalar(intensity, "intensity")
        return tuple(scale * c for c in as_triple(raw["rgb"], "rgb"))
    if "illuminant" in raw:
        return spectra.illuminant(raw["illuminant"], grid, intensity=intensity)
    if "blackbody" in raw:
        return spectra.blackbody(raw["blackbody"], grid, intensity=intensity)
    if "reflectance" in raw:
        return spectra.reflectance(raw["reflectance"], grid, intensity=intensity)
    if "csv" in raw:
        path = Path(raw["csv"])
        return spectra.read_csv(path if path.is_absolute() else folder / path, grid, intensity, normalise)
    return spectra.from_samples(raw["samples"], grid, intensity, normalise)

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

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import spectra
from .._lookup import suggest
from .._validate import as_scalar, as_triple
from ..errors import InputError
from ..spectra import SpectralGrid, Spectrum

__all__ = ["SOURCES", "SpectrumSpec", "parse_colour", "resolve_colour"]

SOURCES = ("illuminant", "blackbody", "reflectance", "csv", "samples", "rgb")
_OPTIONS = ("intensity", "normalise")


@dataclass(frozen=True)
class SpectrumSpec:
    """A colour key's value that is not a plain triple, kept until the wavelength grid is known."""

    raw: Any


def parse_colour(value: object) -> SpectrumSpec:
    """Check the shape of a colour value that is a name or a source table.

    Its numbers are checked when it is resolved (`resolve_colour`).

    Raises
    ------
    InputError
        Keyed by the table's offending key (``"bogus"``), or unkeyed for the value as a whole.
    """
    if isinstance(value, str):
        return SpectrumSpec(value)
    if isinstance(value, Mapping):
        for key in value:
            if key not in SOURCES and key not in _OPTIONS:
                raise InputError(f"unknown key in a colour table{suggest(str(key), SOURCES + _OPTIONS)} "
                                 f"(sources: {', '.join(SOURCES)}; options: {', '.join(_OPTIONS)})", key=str(key))
        if sum(key in SOURCES for key in value) != 1:
            raise InputError(f"a colour table needs exactly one of {', '.join(SOURCES)}", value=dict(value))
        return SpectrumSpec(dict(value))
    raise InputError('expected [r, g, b], a spectrum name or a table like {illuminant = "D65"}', value=value)


def resolve_colour(value: Sequence[float] | SpectrumSpec, role: str, grid: SpectralGrid,
                   folder: Path) -> tuple[float, float, float] | Spectrum:
    """Turn a parsed colour into an RGB triple or a `Spectrum` on ``grid``.

    Parameters
    ----------
    value
        Three numbers (checked), or the `SpectrumSpec` of `parse_colour`.
    role
        ``"reflectance"`` (material ambient/diffuse/specular: names are reflectances) or ``"light"``
        (everything else: names are illuminants).
    grid
        The wavelengths to sample spectra on.
    folder
        The folder a ``csv`` path is relative to.

    Raises
    ------
    InputError
        Keyed by the table's source key (``"blackbody"``), or unkeyed for a name.
    """
    if not isinstance(value, SpectrumSpec):
        r, g, b = value
        return (float(r), float(g), float(b))
    raw = value.raw
    if isinstance(raw, str):
        source = "reflectance" if role == "reflectance" else "illuminant"
        return _from_source(None, lambda: getattr(spectra, source)(raw, grid))
    intensity = raw.get("intensity", 1.0)
    normalise = raw.get("normalise", False)
    if "rgb" in raw:
        scale = as_scalar(intensity, "intensity")
        r, g, b = as_triple(raw["rgb"], "rgb")
        return (scale * r, scale * g, scale * b)
    if "csv" in raw:
        path = Path(raw["csv"])
        path = path if path.is_absolute() else folder / path
        return _from_source("csv", lambda: spectra.read_csv(path, grid, intensity, normalise))
    if "samples" in raw:
        return _from_source("samples", lambda: spectra.from_samples(raw["samples"], grid, intensity, normalise))
    source = next(key for key in ("illuminant", "blackbody", "reflectance") if key in raw)
    return _from_source(source, lambda: getattr(spectra, source)(raw[source], grid, intensity=intensity))


def _from_source(key: str | None, build: Callable[[], Spectrum]) -> Spectrum:
    """Return ``build()``, its errors keyed for the colour value.

    An `InputError` is keyed ``key`` (the colour table's source key, ``None`` for a name); any other error's
    message becomes the reason for the colour as a whole.
    """
    try:
        return build()
    except InputError as error:
        raise InputError(error.reason, key=key, value=error.value) from None
    except ValueError as error:
        raise InputError(str(error)) from None

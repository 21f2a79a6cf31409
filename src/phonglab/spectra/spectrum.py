"""Spectra and where they come from.

The wavelength grid, sampled spectra, named illuminants and reflectances, blackbodies, CSV files and inline
samples.

Normalisation
-------------
On a grid λ_k with colour matching functions x̄, ȳ, z̄ (`SpectralGrid`), a spectrum S has

    XYZ[S] = Σ_k S(λ_k) (x̄, ȳ, z̄)(λ_k) / Σ_k ȳ(λ_k),

so the equal-energy spectrum S = 1 has luminance Y = 1. Light spectra are used at *unit luminance* times
their ``intensity`` (named illuminants and blackbodies by default; see ``normalise``).

Resampling
----------
colour-science's data (illuminants, ColorChecker reflectances, colour matching functions) are aligned to the
grid with colour-science's interpolators and its constant extrapolation (e.g. BabelColor's 380–730 nm data on
the default 360–780 nm grid). User data (CSV files, inline samples) are interpolated linearly and must cover
the grid: no extrapolation is invented for them. colour-science is imported on first use.
"""

from __future__ import annotations

import csv
import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._colour import colour_science
from .._lookup import choose, suggest
from .._validate import as_nonnegative, as_scalar
from ..errors import InputError
from ..io.files import read_limited

# ILLUMINANT_NAMES and REFLECTANCE_NAMES (`_LAZY_NAMES`, read from colour-science on first access) are public
# but not listed, so that ``import *`` does not load colour-science.
__all__ = [
    "DEFAULT_GRID",
    "DEFAULT_OBSERVER",
    "MAX_BLACKBODY",
    "MIN_STEP",
    "OBSERVERS",
    "SpectralGrid",
    "Spectrum",
    "blackbody",
    "constant",
    "from_samples",
    "illuminant",
    "read_csv",
    "reflectance",
]

DEFAULT_OBSERVER = "CIE 1931 2 Degree Standard Observer"

OBSERVERS = {
    "CIE 1931 2 Degree Standard Observer": "CIE 1931 2 Degree Standard Observer",
    "CIE 1964 10 Degree Standard Observer": "CIE 1964 10 Degree Standard Observer",
    "CIE 1931 2°": "CIE 1931 2 Degree Standard Observer",
    "CIE 1964 10°": "CIE 1964 10 Degree Standard Observer",
    "1931": "CIE 1931 2 Degree Standard Observer",
    "1964": "CIE 1964 10 Degree Standard Observer",
    "2°": "CIE 1931 2 Degree Standard Observer",
    "10°": "CIE 1964 10 Degree Standard Observer",
}
"""Observer name or alias -> colour-science ``MSDS_CMFS`` key."""

_OBSERVER_ALIASES = {alias: name for alias, name in OBSERVERS.items() if alias != name}


# --------------------------------------------------------------------------------------------------------------
# The grid


@functools.lru_cache(maxsize=16)
def _cmfs(start: float, end: float, step: float, observer: str) -> np.ndarray:
    colour = colour_science()
    msds = colour.MSDS_CMFS[observer].copy().align(colour.SpectralShape(start, end, step))
    values = np.array(msds.values, dtype=np.float64)
    values.setflags(write=False)
    return values


MIN_STEP = 0.1
"""The finest wavelength step, nm: at most 4,701 samples from 360 to 830 nm (finer grids only cost memory)."""

MAX_BLACKBODY = 1e15
"""The hottest blackbody, K: beyond it ``exp(hc/λkT) − 1`` loses its digits to rounding in Planck's law."""


@dataclass(frozen=True)
class SpectralGrid:
    """The wavelengths spectra are sampled on, and the observer they are integrated against.

    Parameters
    ----------
    start, end
        First and last wavelength, nm; within the colour matching functions' 360–830 nm.
    step
        Interval size in nm, at least `MIN_STEP`; (end − start) must be a whole number of steps.
    observer
        ``"CIE 1931 2 Degree Standard Observer"`` (default) or ``"CIE 1964 10 Degree Standard Observer"``, or
        an alias from `OBSERVERS` (``"1931"``, ``"10°"`` …); stored as colour-science's name.
    """

    start: float = 360.0
    end: float = 780.0
    step: float = 5.0
    observer: str = DEFAULT_OBSERVER

    def __post_init__(self) -> None:
        start = as_scalar(self.start, "start")
        end = as_scalar(self.end, "end")
        step = as_scalar(self.step, "step")
        if step < MIN_STEP:
            raise InputError(f"must be >= {MIN_STEP:g} nm", key="step", value=self.step)
        if not 360.0 <= start < 830.0:
            raise InputError("must satisfy 360 <= start < 830 nm", key="start", value=self.start)
        if not start < end <= 830.0:
            raise InputError(f"must satisfy start = {start:g} < end <= 830 nm", key="end", value=self.end)
        count = (end - start) / step
        if abs(count - round(count)) > 1e-9 * max(1.0, count):
            raise InputError(f"(end - start) / step must be whole, but ({end:g} - {start:g}) / {step:g} is not",
                             key="step", value=self.step)
        observer = choose(self.observer, dict.fromkeys(set(OBSERVERS.values())), "observer", key="observer",
                          aliases=_OBSERVER_ALIASES)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "end", end)
        object.__setattr__(self, "step", step)
        object.__setattr__(self, "observer", observer)

    @property
    def shape(self) -> Any:
        """colour-science's ``SpectralShape`` of the grid."""
        return colour_science().SpectralShape(self.start, self.end, self.step)

    @property
    def wavelengths(self) -> np.ndarray:
        """(K,) wavelengths, nm."""
        return self.start + self.step * np.arange(len(self))

    def __len__(self) -> int:
        return int(round((self.end - self.start) / self.step)) + 1

    @property
    def cmfs(self) -> np.ndarray:
        """(K, 3) colour matching functions x̄, ȳ, z̄ of the observer on the grid (read-only)."""
        return _cmfs(self.start, self.end, self.step, self.observer)

    def XYZ(self, values) -> np.ndarray:
        """(..., K) spectra -> (..., 3) XYZ, normalised so that the constant spectrum 1 has Y = 1."""
        cmfs = self.cmfs
        return np.asarray(values, dtype=np.float64) @ cmfs / cmfs[:, 1].sum()

    def luminance(self, values) -> np.ndarray:
        """(..., K) spectra -> (...) luminance Y on the same scale as `XYZ`."""
        cmfs = self.cmfs
        return np.asarray(values, dtype=np.float64) @ cmfs[:, 1] / cmfs[:, 1].sum()

    def sample(self, spectrum: Spectrum) -> Spectrum:
        """``spectrum`` if it is sampled on this grid; otherwise a ValueError naming it."""
        if not isinstance(spectrum, Spectrum):
            raise TypeError(f"expected a Spectrum, got {spectrum!r}")
        if spectrum.values.shape != (len(self),) or not np.allclose(spectrum.wavelengths, self.wavelengths):
            raise ValueError(
                f"{spectrum.name}: sampled on {_describe_wavelengths(spectrum.wavelengths)}, "
                f"not on the grid {self.start:g}–{self.end:g} nm at {self.step:g} nm"
            )
        return spectrum


def _describe_wavelengths(wavelengths: np.ndarray) -> str:
    if len(wavelengths) == 0:
        return "no wavelengths"
    return f"{len(wavelengths)} wavelengths {wavelengths[0]:g}–{wavelengths[-1]:g} nm"


DEFAULT_GRID = SpectralGrid()


# --------------------------------------------------------------------------------------------------------------
# Spectra


@dataclass(frozen=True, eq=False)
class Spectrum:
    """A spectrum sampled on a grid: reflectance (dimensionless) or relative spectral power.

    Parameters
    ----------
    wavelengths
        (K,) increasing wavelengths, nm.
    values
        (K,) finite values at those wavelengths (stored read-only, float64).
    name
        Where it came from, used in error messages (``"illuminant 'D65'"``, ``"file.csv"`` …).
    """

    wavelengths: np.ndarray
    values: np.ndarray
    name: str = "spectrum"

    def __post_init__(self) -> None:
        wavelengths = np.array(self.wavelengths, dtype=np.float64).reshape(-1)
        values = np.array(self.values, dtype=np.float64).reshape(-1)
        if wavelengths.shape != values.shape:
            raise ValueError(f"{self.name}: {len(wavelengths)} wavelengths but {len(values)} values")
        if not np.all(np.isfinite(values)):
            raise ValueError(f"{self.name}: values must be finite")
        wavelengths.setflags(write=False)
        values.setflags(write=False)
        object.__setattr__(self, "wavelengths", wavelengths)
        object.__setattr__(self, "values", values)

    def scaled(self, factor: float, name: str | None = None) -> Spectrum:
        """Return this spectrum times ``factor``."""
        return Spectrum(self.wavelengths, self.values * as_scalar(factor, f"{self.name}: factor"),
                        self.name if name is None else name)

    def __repr__(self) -> str:
        return f"Spectrum({self.name!r}, {_describe_wavelengths(self.wavelengths)})"


def _from_colour(sd, grid: SpectralGrid, intensity: float, normalise: bool, name: str) -> Spectrum:
    """Return a colour-science spectral distribution aligned to the grid, at unit luminance if ``normalise``.

    The alignment is colour-science's interpolation and constant extrapolation; ``intensity`` scales last.
    """
    values = np.array(sd.copy().align(grid.shape).values, dtype=np.float64)
    return _finish(values, grid, intensity, normalise, name)


def _finish(values: np.ndarray, grid: SpectralGrid, intensity: float, normalise: bool, name: str) -> Spectrum:
    intensity = as_nonnegative(intensity, f"{name}: intensity")
    if normalise:
        luminance = float(grid.luminance(values))
        if not luminance > 0:
            raise ValueError(f"{name}: luminance is {luminance:g}, cannot scale to unit luminance")
        values = values / luminance
    return Spectrum(grid.wavelengths, values * intensity, name)




def illuminant(
    name: str, grid: SpectralGrid = DEFAULT_GRID, intensity: float = 1.0, normalise: bool = True
) -> Spectrum:
    """A named illuminant from colour-science's ``SDS_ILLUMINANTS``.

    Parameters
    ----------
    name
        E.g. ``"D65"``, ``"A"``, ``"FL2"``, ``"LED-B1"`` (see `ILLUMINANT_NAMES`).
    grid
        The grid to sample on.
    intensity
        Scale ≥ 0 applied last.
    normalise
        Scale to unit luminance on ``grid`` first (default), so that ``intensity`` is the luminance.

    Raises
    ------
    ValueError
        For an unknown name (the message lists close matches).
    """
    illuminants = colour_science().SDS_ILLUMINANTS
    if not isinstance(name, str) or name not in illuminants:
        raise InputError(f"unknown illuminant{suggest(str(name), illuminants)}", key="illuminant", value=name)
    return _from_colour(illuminants[name], grid, intensity, normalise, f"illuminant {name!r}")


def blackbody(temperature: float, grid: SpectralGrid = DEFAULT_GRID, intensity: float = 1.0,
              normalise: bool = True) -> Spectrum:
    """Planck's law at ``temperature`` K (colour-science's ``sd_blackbody``), at unit luminance by default."""
    kelvin = as_scalar(temperature, "blackbody: temperature")
    if not 0 < kelvin <= MAX_BLACKBODY:
        raise InputError(f"temperature must be > 0 K and at most {MAX_BLACKBODY:g} K", key="blackbody",
                         value=temperature)
    sd = colour_science().sd_blackbody(kelvin, grid.shape)
    values = np.array(sd.values, dtype=np.float64)
    if normalise:  # the absolute spectral radiance (W sr⁻¹ m⁻³) spans many orders of magnitude
        values = values / values.max()
    return _finish(values, grid, intensity, normalise, f"blackbody {kelvin:g} K")


@functools.cache
def _reflectance_names() -> tuple[str, ...]:
    """``"<chart>/<patch>"`` for every patch of colour-science's ``SDS_COLOURCHECKERS``."""
    charts = colour_science().SDS_COLOURCHECKERS
    return tuple(f"{chart}/{patch}" for chart, patches in charts.items() for patch in patches)


_LAZY_NAMES = {
    "ILLUMINANT_NAMES": lambda: tuple(colour_science().SDS_ILLUMINANTS),
    "REFLECTANCE_NAMES": _reflectance_names,
}
"""Module attributes read from colour-science's data on first access (PEP 562), so that importing this module
does not import colour-science:

- ``ILLUMINANT_NAMES``: the names `illuminant` accepts, colour-science's ``SDS_ILLUMINANTS`` (CIE A, D-series,
  FL, HP, LED …);
- ``REFLECTANCE_NAMES``: the names `reflectance` accepts, ``"<chart>/<patch>"`` for colour-science's
  ``SDS_COLOURCHECKERS``, e.g. ``"BabelColor Average/dark skin"``.
"""


def __getattr__(name: str) -> Any:
    """Return ``ILLUMINANT_NAMES`` or ``REFLECTANCE_NAMES``, read from colour-science on first access."""
    if name in _LAZY_NAMES:
        value = _LAZY_NAMES[name]()
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def reflectance(name: str, grid: SpectralGrid = DEFAULT_GRID, intensity: float = 1.0) -> Spectrum:
    """Return a named reflectance, ``"<chart>/<patch>"`` from colour-science's ColorChecker data.

    It is scaled by ``intensity``.

    Raises
    ------
    ValueError
        For an unknown name (the message lists close matches).
    """
    chart, _, patch = name.partition("/") if isinstance(name, str) else ("", "", "")
    charts = colour_science().SDS_COLOURCHECKERS
    if chart not in charts or patch not in charts[chart]:
        names = _reflectance_names()
        patches = [n for n in names if n.partition("/")[2].casefold() == str(name).casefold()]
        hint = (f" (did you mean {', '.join(repr(p) for p in patches)}? names are '<chart>/<patch>')" if patches
                else suggest(str(name), names))
        raise InputError(f"unknown reflectance{hint}", key="reflectance", value=name)
    return _from_colour(charts[chart][patch], grid, intensity, False, f"reflectance {name!r}")


def constant(value: float, grid: SpectralGrid = DEFAULT_GRID, name: str | None = None) -> Spectrum:
    """Return the constant spectrum ``value``.

    That is a grey reflectance, or the equal-energy illuminant E at luminance ``value``.
    """
    number = as_scalar(value, "constant: value")
    return Spectrum(grid.wavelengths, np.full(len(grid), number), name or f"constant {number:g}")


def _resample(wavelengths: np.ndarray, values: np.ndarray, grid: SpectralGrid, name: str) -> np.ndarray:
    """Check user samples and interpolate them linearly onto the grid (which they must cover)."""
    if len(wavelengths) < 2:
        raise ValueError(f"{name}: needs at least two samples, got {len(wavelengths)}")
    for index in range(1, len(wavelengths)):
        if not wavelengths[index] > wavelengths[index - 1]:
            raise ValueError(f"{name}: wavelengths must increase, but sample {index + 1} has "
                             f"{wavelengths[index]:g} nm after {wavelengths[index - 1]:g} nm")
    tolerance = 1e-9
    if wavelengths[0] > grid.start + tolerance or wavelengths[-1] < grid.end - tolerance:
        raise ValueError(f"{name}: covers {wavelengths[0]:g}–{wavelengths[-1]:g} nm, "
                         f"the grid needs {grid.start:g}–{grid.end:g} nm")
    return np.interp(grid.wavelengths, wavelengths, values)


def _check_sample(wavelength: object, value: object, where: str) -> tuple[float, float]:
    numbers = []
    for what, item in (("wavelength", wavelength), ("value", value)):
        try:
            number = float(item)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise ValueError(f"{where}: {what} is not a number: {item!r}") from None
        if isinstance(item, bool) or not math.isfinite(number):
            raise ValueError(f"{where}: {what} must be a finite number, got {item!r}")
        numbers.append(number)
    if numbers[1] < 0:
        raise ValueError(f"{where}: value must be >= 0, got {value!r}")
    return numbers[0], numbers[1]


def read_csv(path: str | Path, grid: SpectralGrid = DEFAULT_GRID, intensity: float = 1.0,
             normalise: bool = False) -> Spectrum:
    """A spectrum from a CSV file of ``wavelength_nm, value`` rows.

    One header row whose first field is not a number is skipped; blank lines and lines starting with ``#``
    are ignored. Wavelengths must increase and cover the grid; values must be ≥ 0. The samples are
    interpolated linearly onto the grid.

    Parameters
    ----------
    path
        The CSV file.
    grid
        The grid to sample on.
    intensity
        Scale ≥ 0 applied last.
    normalise
        Scale to unit luminance on ``grid`` first (for a light's relative spectral power).

    Raises
    ------
    ValueError
        Naming the file and row for a non-numeric field, a row without two fields, non-increasing
        wavelengths, a negative value, or samples that do not cover the grid; naming the file where it is
        missing, not a regular file, larger than `phonglab.io.files.MAX_TEXT_BYTES` or not UTF-8.
    """
    path = Path(path)
    try:  # a regular file of at most MAX_TEXT_BYTES: a FIFO or /dev/zero neither blocks nor fills memory
        text = read_limited(path, "spectrum", ValueError).decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a UTF-8 text file") from None
    wavelengths, values, rows = [], [], []
    for row_number, row in enumerate(csv.reader(text.splitlines()), start=1):
        fields = [f.strip() for f in row]
        if not any(fields) or fields[0].startswith("#"):
            continue
        if not wavelengths and not rows and not _is_number(fields[0]):
            rows.append(row_number)  # header
            continue
        where = f"{path}, row {row_number}"
        if len([f for f in fields if f]) != 2:
            raise ValueError(f"{where}: expected 'wavelength_nm, value', got {','.join(row)!r}")
        wavelength, value = _check_sample(fields[0], fields[1], where)
        if wavelengths and not wavelength > wavelengths[-1]:
            raise ValueError(f"{where}: wavelengths must increase, got {wavelength:g} nm after {wavelengths[-1]:g} nm")
        wavelengths.append(wavelength)
        values.append(value)
    resampled = _resample(np.array(wavelengths), np.array(values), grid, str(path))
    return _finish(resampled, grid, intensity, normalise, str(path))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def from_samples(samples: Mapping[float, float] | Sequence[Sequence[float]], grid: SpectralGrid = DEFAULT_GRID,
                 intensity: float = 1.0, normalise: bool = False, name: str = "samples") -> Spectrum:
    """A spectrum from inline samples: ``[[nm, value], …]`` or ``{nm: value, …}``.

    Same rules as `read_csv` (increasing wavelengths covering the grid, values ≥ 0, linear interpolation);
    errors name ``name`` and the sample's index.
    """
    if isinstance(samples, Mapping):
        pairs = list(samples.items())
    elif isinstance(samples, (str, bytes)) or not isinstance(samples, Sequence):
        raise ValueError(f"{name}: expected [[wavelength_nm, value], ...] or {{wavelength_nm: value}}, got {samples!r}")
    else:
        pairs = list(samples)
    wavelengths, values = [], []
    for index, pair in enumerate(pairs):
        where = f"{name}[{index}]"
        if isinstance(pair, (str, bytes)) or not isinstance(pair, Sequence) or len(pair) != 2:
            raise ValueError(f"{where}: expected [wavelength_nm, value], got {pair!r}")
        wavelength, value = _check_sample(pair[0], pair[1], where)
        wavelengths.append(wavelength)
        values.append(value)
    resampled = _resample(np.array(wavelengths), np.array(values), grid, name)
    return _finish(resampled, grid, intensity, normalise, name)

"""Spectral mode: spectrum sources, RGB upsampling and the per-term weights fed to `shade`.

Phong's geometric factors (n·d, (r·v)^σ, attenuation, spot factor) do not depend on wavelength, so the
spectral radiance at a sample is Σ_terms g_term · R_term(λ) · I_term(λ), and its tristimulus values are
Σ_terms g_term · ∫ R_term(λ) I_term(λ) c̄(λ) dλ: each (material, light, term) product spectrum integrates
*once* to a working-space triple, and the kernel is the RGB kernel (`spectral_weights`).

Normalisation (the one scale of spectral mode)
----------------------------------------------
On a grid λ_k with colour matching functions x̄, ȳ, z̄ (`SpectralGrid`), a spectrum S has

    XYZ[S] = Σ_k S(λ_k) (x̄, ȳ, z̄)(λ_k) / Σ_k ȳ(λ_k),

so the equal-energy spectrum S = 1 has luminance Y = 1. Light spectra are used at *unit luminance* times
their ``intensity`` (named illuminants and blackbodies by default; see ``normalise``), the working space's
white illuminant W is scaled to Y[W] = 1, and an RGB light colour c is upsampled to a spectrum whose XYZ is
that of c: RGB (1, 1, 1) becomes W. XYZ relative to W (Y = 1) is taken to the working space with chromatic
adaptation from XYZ[W] to the space's whitepoint (`Colorimetry`), so:

    a light of RGB (1, 1, 1), or any light spectrum at unit luminance, on a perfect white Lambertian reflector
    (R = 1) seen head-on (n·d = 1) gives Y = 1; W itself gives RGB (1, 1, 1) in the working space.

Hence a spectral render of white lights on grey materials equals the RGB render, and the 1.0 of spectral
mode is the slides' unit intensity as in RGB mode.

Resampling
----------
colour-science's data (illuminants, ColorChecker reflectances, colour matching functions) are aligned to the
grid with colour-science's interpolators and its constant extrapolation (e.g. BabelColor's 380–730 nm data on
the default 360–780 nm grid). User data (CSV files, inline samples) are interpolated linearly and must cover
the grid: no extrapolation is invented for them.
"""

from __future__ import annotations

import csv
import difflib
import functools
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # colour warns that matplotlib is missing
    import colour
    from colour.recovery import (
        MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019,
        find_coefficients_Jakob2019,
    )

from .._validate import as_nonnegative, as_scalar, as_triple
from ..spaces import CHROMATIC_ADAPTATION_TRANSFORMS, WorkingSpace, working_space
from ..model.lights import AmbientLight, DirectionalLight, PointLight, SpotLight
from ..model.materials import Material
from ..model.light_model import LightModel
from ..shading.shade import ShadingWeights, pack_lights

__all__ = [
    "OBSERVERS",
    "DEFAULT_OBSERVER",
    "SpectralGrid",
    "Spectrum",
    "illuminant",
    "blackbody",
    "reflectance",
    "read_csv",
    "from_samples",
    "constant",
    "ILLUMINANT_NAMES",
    "REFLECTANCE_NAMES",
    "rgb_of",
    "RGB_TO_SPECTRUM_METHODS",
    "Colorimetry",
    "SpectralMaterial",
    "SpectralLight",
    "spectral_weights",
    "SpectralInputs",
    "spectral_inputs",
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


def _unknown(kind: str, name: object, valid: Sequence[str], listed: bool = True) -> ValueError:
    """A ValueError for an unknown name, with difflib's close matches (and the valid names if short)."""
    close = difflib.get_close_matches(str(name), list(valid), n=5, cutoff=0.5)
    if not close:
        lowered = {v.lower(): v for v in valid}
        close = [lowered[c] for c in difflib.get_close_matches(str(name).lower(), list(lowered), n=5, cutoff=0.5)]
    message = f"{kind}: unknown name {name!r}"
    if close:
        message += f"; close matches: {', '.join(repr(c) for c in close)}"
    if listed:
        message += f"; valid: {', '.join(repr(v) for v in valid)}"
    return ValueError(message)


# --------------------------------------------------------------------------------------------------------------
# The grid


@functools.lru_cache(maxsize=16)
def _cmfs(start: float, end: float, step: float, observer: str) -> np.ndarray:
    shape = colour.SpectralShape(start, end, step)
    msds = colour.MSDS_CMFS[observer].copy().align(shape)
    values = np.array(msds.values, dtype=np.float64)
    values.setflags(write=False)
    return values


@dataclass(frozen=True)
class SpectralGrid:
    """The wavelengths spectra are sampled on, and the observer they are integrated against.

    Parameters
    ----------
    start, end
        First and last wavelength, nm; within the colour matching functions' 360–830 nm.
    step
        Interval size in nm; (end − start) must be a whole number of steps.
    observer
        ``"CIE 1931 2 Degree Standard Observer"`` (default) or ``"CIE 1964 10 Degree Standard Observer"``, or
        an alias from `OBSERVERS` (``"1931"``, ``"10°"`` …); stored as colour-science's name.
    """

    start: float = 360.0
    end: float = 780.0
    step: float = 5.0
    observer: str = DEFAULT_OBSERVER

    def __post_init__(self) -> None:
        start = as_scalar(self.start, "grid.start")
        end = as_scalar(self.end, "grid.end")
        step = as_scalar(self.step, "grid.step")
        if step <= 0:
            raise ValueError(f"grid.step: must be > 0 nm, got {self.step!r}")
        if not 360.0 <= start < end <= 830.0:
            raise ValueError(f"grid: start and end must satisfy 360 <= start < end <= 830 nm, got {start:g}–{end:g}")
        count = (end - start) / step
        if abs(count - round(count)) > 1e-9 * max(1.0, count):
            raise ValueError(f"grid: (end - start) / step must be whole, got ({end:g} - {start:g}) / {step:g}")
        if self.observer not in OBSERVERS:
            raise _unknown("grid.observer", self.observer, list(OBSERVERS))
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "end", end)
        object.__setattr__(self, "step", step)
        object.__setattr__(self, "observer", OBSERVERS[self.observer])

    @property
    def shape(self) -> colour.SpectralShape:
        """colour-science's ``SpectralShape`` of the grid."""
        return colour.SpectralShape(self.start, self.end, self.step)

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

    def sample(self, spectrum: "Spectrum") -> "Spectrum":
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

    def scaled(self, factor: float, name: str | None = None) -> "Spectrum":
        """This spectrum times ``factor``."""
        return Spectrum(self.wavelengths, self.values * as_scalar(factor, f"{self.name}: factor"),
                        self.name if name is None else name)

    def __repr__(self) -> str:
        return f"Spectrum({self.name!r}, {_describe_wavelengths(self.wavelengths)})"


def _from_colour(sd, grid: SpectralGrid, intensity: float, normalise: bool, name: str) -> Spectrum:
    """A colour-science spectral distribution aligned to the grid (colour's interpolation and constant
    extrapolation), at unit luminance if ``normalise``, times ``intensity``."""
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


ILLUMINANT_NAMES = tuple(colour.SDS_ILLUMINANTS)
"""Names `illuminant` accepts: colour-science's ``SDS_ILLUMINANTS`` (CIE A, D-series, FL, HP, LED …)."""


def illuminant(name: str, grid: SpectralGrid = DEFAULT_GRID, intensity: float = 1.0, normalise: bool = True) -> Spectrum:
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
    if not isinstance(name, str) or name not in colour.SDS_ILLUMINANTS:
        raise _unknown("illuminant", name, ILLUMINANT_NAMES, listed=False)
    return _from_colour(colour.SDS_ILLUMINANTS[name], grid, intensity, normalise, f"illuminant {name!r}")


def blackbody(temperature: float, grid: SpectralGrid = DEFAULT_GRID, intensity: float = 1.0,
              normalise: bool = True) -> Spectrum:
    """Planck's law at ``temperature`` K (colour-science's ``sd_blackbody``), at unit luminance by default."""
    kelvin = as_scalar(temperature, "blackbody: temperature")
    if not kelvin > 0:
        raise ValueError(f"blackbody: temperature must be > 0 K, got {temperature!r}")
    sd = colour.sd_blackbody(kelvin, grid.shape)
    values = np.array(sd.values, dtype=np.float64)
    if normalise:  # the absolute spectral radiance (W sr⁻¹ m⁻³) spans many orders of magnitude
        values = values / values.max()
    return _finish(values, grid, intensity, normalise, f"blackbody {kelvin:g} K")


def _reflectance_names() -> tuple[str, ...]:
    names = []
    for chart, patches in colour.SDS_COLOURCHECKERS.items():
        names.extend(f"{chart}/{patch}" for patch in patches)
    return tuple(names)


REFLECTANCE_NAMES = _reflectance_names()
"""Names `reflectance` accepts: ``"<chart>/<patch>"`` for colour-science's ``SDS_COLOURCHECKERS``, e.g.
``"BabelColor Average/dark skin"``."""


def reflectance(name: str, grid: SpectralGrid = DEFAULT_GRID, intensity: float = 1.0) -> Spectrum:
    """A named reflectance, ``"<chart>/<patch>"`` from colour-science's ColorChecker data, times
    ``intensity``.

    Raises
    ------
    ValueError
        For an unknown name (the message lists close matches).
    """
    chart, _, patch = name.partition("/") if isinstance(name, str) else ("", "", "")
    charts = colour.SDS_COLOURCHECKERS
    if chart not in charts or patch not in charts[chart]:
        patches = [n for n in REFLECTANCE_NAMES if n.partition("/")[2].lower() == str(name).lower()]
        if patches:
            raise ValueError(f"reflectance: unknown name {name!r}; close matches: "
                             f"{', '.join(repr(p) for p in patches)} (names are '<chart>/<patch>')")
        raise _unknown("reflectance", name, REFLECTANCE_NAMES, listed=False)
    return _from_colour(charts[chart][patch], grid, intensity, False, f"reflectance {name!r}")


def constant(value: float, grid: SpectralGrid = DEFAULT_GRID, name: str | None = None) -> Spectrum:
    """The constant spectrum ``value`` (a grey reflectance, or the equal-energy illuminant E at luminance
    ``value``)."""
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
        wavelengths, a negative value, or samples that do not cover the grid.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as error:
        raise ValueError(f"{path}: cannot read spectrum file: {error.strerror or error}") from None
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


# --------------------------------------------------------------------------------------------------------------
# RGB upsampling


def _sigmoid(coefficients: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Jakob and Hanika's sigmoid polynomial ½ + U / (2√(1 + U²)), U = c₀x² + c₁x + c₂."""
    u = (coefficients[0] * x + coefficients[1]) * x + coefficients[2]
    return 0.5 + u / (2.0 * np.sqrt(1.0 + u * u))


def _polish_Jakob2019(coefficients: np.ndarray, target: np.ndarray, weights: np.ndarray, x: np.ndarray):
    """Newton steps on the dimensionless coefficients so that ``weights.T @ R`` meets ``target`` (3,) to
    rounding; returns (coefficients, residual)."""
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


def _reflectance_Jakob2019(rgb: np.ndarray, colorimetry: "Colorimetry") -> np.ndarray:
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


def _reflectance_Mallett2019(rgb: np.ndarray, colorimetry: "Colorimetry") -> np.ndarray:
    """Mallett and Yuksel (2019): r·B_r + g·B_g + b·B_b with their sRGB basis spectra (sRGB only)."""
    if colorimetry.space.name != "sRGB":
        raise ValueError(f"upsampling: 'Mallett 2019' works in sRGB only, not in {colorimetry.space.name!r}; "
                         "use 'Jakob 2019'")
    if np.any(rgb < 0) or np.any(rgb > 1):
        raise ValueError(f"RGB {tuple(float(v) for v in rgb)}: Mallett 2019 needs reflectances in [0, 1] per channel")
    return rgb @ _mallett_basis(colorimetry.grid)


@functools.lru_cache(maxsize=8)
def _mallett_basis(grid: SpectralGrid) -> np.ndarray:
    basis = MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019.copy().align(grid.shape)
    return np.array(basis.values, dtype=np.float64).T  # (3, K)


_UPSAMPLED: dict = {}
"""Upsampled reflectances, (colorimetry key, RGB) -> (K,) values: each distinct colour is solved once per
process."""
_UPSAMPLED_MAX = 4096

RGB_TO_SPECTRUM_METHODS = {
    "Jakob 2019": _reflectance_Jakob2019,
    "Mallett 2019": _reflectance_Mallett2019,
}
"""Reflectance upsampling methods: name -> f(rgb (3,), colorimetry) -> (K,) reflectance."""


def _white_illuminant(space: WorkingSpace, grid: SpectralGrid) -> Spectrum:
    """The working space's white illuminant on the grid at unit luminance: CIE D65 for the D65 spaces, the
    CIE daylight at the ACES whitepoint (≈ D60) for ACEScg."""
    if space.whitepoint_name in colour.SDS_ILLUMINANTS:
        return illuminant(space.whitepoint_name, grid)
    sd = colour.sd_CIE_illuminant_D_series(space.whitepoint)
    return _from_colour(sd, grid, 1.0, True, f"daylight at the {space.name} whitepoint")


@dataclass(frozen=True, eq=False)
class Colorimetry:
    """Everything that turns spectra into working-space triples: grid, observer, working space, white,
    chromatic adaptation and the RGB upsampling method.

    Parameters
    ----------
    grid
        Wavelengths and observer (`SpectralGrid`); default 360–780 nm at 5 nm, CIE 1931 2°.
    space
        Working space name or `WorkingSpace` (default ``"sRGB"``, linear Rec.709).
    adaptation
        ``"Bradford"`` (default) or ``"CAT02"``: the chromatic adaptation from the scene white to the space's
        whitepoint.
    upsampling
        Reflectance upsampling method, a key of `RGB_TO_SPECTRUM_METHODS` (default ``"Jakob 2019"``).
    white
        The scene white: the illuminant an RGB light colour (1, 1, 1) stands for, whose XYZ is adapted to the
        space's whitepoint. Default: the space's white illuminant (`_white_illuminant`). Scaled to unit
        luminance.
    """

    grid: SpectralGrid = DEFAULT_GRID
    space: WorkingSpace | str = "sRGB"
    adaptation: str = "Bradford"
    upsampling: str = "Jakob 2019"
    white: Spectrum | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.grid, SpectralGrid):
            raise TypeError(f"grid: expected a SpectralGrid, got {self.grid!r}")
        object.__setattr__(self, "space", working_space(self.space))
        if self.adaptation not in CHROMATIC_ADAPTATION_TRANSFORMS:
            listed = ", ".join(repr(t) for t in CHROMATIC_ADAPTATION_TRANSFORMS)
            raise ValueError(f"adaptation: must be one of {listed}, got {self.adaptation!r}")
        if self.upsampling not in RGB_TO_SPECTRUM_METHODS:
            raise _unknown("upsampling", self.upsampling, list(RGB_TO_SPECTRUM_METHODS))
        if self.upsampling == "Mallett 2019" and self.space.name != "sRGB":
            raise ValueError(f"upsampling: 'Mallett 2019' works in sRGB only, not in {self.space.name!r}; "
                             "use 'Jakob 2019'")
        white = _white_illuminant(self.space, self.grid) if self.white is None else self.grid.sample(self.white)
        luminance = float(self.grid.luminance(white.values))
        if not luminance > 0:
            raise ValueError(f"white: {white.name} has luminance {luminance:g}")
        object.__setattr__(self, "white", white.scaled(1.0 / luminance))
        white_XYZ = self.grid.XYZ(self.white.values)
        to_rgb = self.space.matrix_XYZ_to_RGB(white_XYZ, self.adaptation)
        to_rgb.setflags(write=False)
        white_XYZ.setflags(write=False)
        object.__setattr__(self, "white_XYZ", white_XYZ)
        object.__setattr__(self, "matrix_XYZ_to_RGB", to_rgb)
        object.__setattr__(self, "_key", (self.upsampling, self.grid, self.white.values.tobytes(), to_rgb.tobytes()))

    white_XYZ: np.ndarray = field(init=False, repr=False)
    """(3,) XYZ of the scene white, Y = 1."""
    matrix_XYZ_to_RGB: np.ndarray = field(init=False, repr=False)
    """(3, 3) XYZ (relative to the scene white) -> working-space RGB, chromatic adaptation included."""
    _key: tuple = field(init=False, repr=False)

    def XYZ_to_RGB(self, XYZ) -> np.ndarray:
        """(..., 3) XYZ relative to the scene white -> (..., 3) working-space RGB."""
        return np.asarray(XYZ, dtype=np.float64) @ self.matrix_XYZ_to_RGB.T

    def RGB_to_XYZ(self, RGB) -> np.ndarray:
        """(..., 3) working-space RGB -> (..., 3) XYZ relative to the scene white."""
        return np.asarray(RGB, dtype=np.float64) @ np.linalg.inv(self.matrix_XYZ_to_RGB).T

    def RGB(self, values) -> np.ndarray:
        """(..., K) spectra on the grid -> (..., 3) working-space RGB (the integration of spectral mode)."""
        return self.XYZ_to_RGB(self.grid.XYZ(values))

    def reflectance_from_RGB(self, rgb, name: str | None = None) -> Spectrum:
        """Upsample a reflectance-like RGB triple with the `upsampling` method.

        Black (0, 0, 0) and greys (g, g, g) become constant spectra (the exact solution of every method's
        round trip). Results are cached per colour.

        Raises
        ------
        ValueError
            For values outside the method's range, naming the value.
        """
        triple = np.array(as_triple(rgb, name or "RGB"))
        key = (self._key, tuple(triple))
        values = _UPSAMPLED.get(key)
        if values is None:
            if triple[0] == triple[1] == triple[2] and 0.0 <= triple[0] <= 1.0:
                values = np.full(len(self.grid), triple[0])
            else:
                values = RGB_TO_SPECTRUM_METHODS[self.upsampling](triple, self)
            values.setflags(write=False)
            if len(_UPSAMPLED) >= _UPSAMPLED_MAX:
                _UPSAMPLED.clear()
            _UPSAMPLED[key] = values
        label = name or f"RGB {tuple(float(v) for v in triple)} ({self.upsampling} reflectance)"
        return Spectrum(self.grid.wavelengths, values, label)

    def light_from_RGB(self, rgb, name: str | None = None) -> Spectrum:
        """Upsample a light colour: s · shape(c / s) · W with s = 2·max(c) (pbrt-v4's RGBIlluminantSpectrum),
        W the unit-luminance white; RGB (1, 1, 1) gives W, and on a white reflector the colour is ``rgb``.

        Raises
        ------
        ValueError
            For a negative component, naming the value.
        """
        triple = np.array(as_triple(rgb, name or "RGB"))
        if np.any(triple < 0):
            raise ValueError(f"{name or 'light'}: RGB {tuple(float(v) for v in triple)} has a negative component; "
                             "spectral mode needs light colours >= 0")
        label = name or f"RGB {tuple(float(v) for v in triple)} (light)"
        peak = float(triple.max())
        if triple[0] == triple[1] == triple[2]:
            return self.white.scaled(peak, label)
        scale = 2.0 * peak
        try:
            shape = self.reflectance_from_RGB(triple / scale).values
        except ValueError as error:
            raise ValueError(f"{name or 'light'}: RGB {tuple(float(v) for v in triple)} cannot be upsampled as a "
                             f"light (its shape c / 2max(c) is a reflectance): {error}") from None
        return Spectrum(self.grid.wavelengths, scale * shape * self.white.values, label)


# --------------------------------------------------------------------------------------------------------------
# Spectral scene objects and weights


@dataclass(frozen=True, eq=False)
class SpectralMaterial:
    """A Phong material whose terms are spectra (an RGB triple is upsampled when the weights are built).

    Parameters
    ----------
    ambient, diffuse, specular
        R_a, R_d, R_s: reflectance `Spectrum` (dimensionless) or RGB triple (upsampled as a reflectance).
    emission
        E: `Spectrum` (relative spectral radiance, on the scale of the normalisation above) or RGB triple
        (upsampled as a light).
    shininess
        σ ≥ 0.
    """

    ambient: object = (0.2, 0.2, 0.2)
    diffuse: object = (0.8, 0.8, 0.8)
    specular: object = (0.0, 0.0, 0.0)
    emission: object = (0.0, 0.0, 0.0)
    shininess: float = 0.0

    def __post_init__(self) -> None:
        for name in ("ambient", "diffuse", "specular", "emission"):
            object.__setattr__(self, name, _check_term(getattr(self, name), f"SpectralMaterial.{name}"))
        object.__setattr__(self, "shininess", as_nonnegative(self.shininess, "SpectralMaterial.shininess"))

    @classmethod
    def from_material(cls, material: Material, **spectra: object) -> "SpectralMaterial":
        """``material``'s terms, with the ones named in ``spectra`` replaced."""
        terms = {name: getattr(material, name) for name in ("ambient", "diffuse", "specular", "emission", "shininess")}
        terms.update(spectra)
        return cls(**terms)


@dataclass(frozen=True, eq=False)
class SpectralLight:
    """A light's geometry (an RGB light object) with spectral intensities.

    Parameters
    ----------
    light
        `AmbientLight`, `DirectionalLight`, `PointLight` or `SpotLight`: position, direction, attenuation and
        spot parameters are taken from it.
    ambient, diffuse, specular
        I_a, I_d, I_s as `Spectrum` (relative spectral power, see the normalisation) or RGB triple
        (upsampled as a light); None takes the light's own RGB value. For an `AmbientLight` only ``ambient``
        is used (default: its ``colour``).
    """

    light: object
    ambient: object = None
    diffuse: object = None
    specular: object = None

    def __post_init__(self) -> None:
        if not isinstance(self.light, (AmbientLight, DirectionalLight, PointLight, SpotLight)):
            raise TypeError(f"SpectralLight.light: expected a light, got {self.light!r}")
        for name in ("ambient", "diffuse", "specular"):
            value = getattr(self, name)
            if value is None:
                value = self.light.colour if isinstance(self.light, AmbientLight) and name == "ambient" else (
                    (0.0, 0.0, 0.0) if isinstance(self.light, AmbientLight) else getattr(self.light, name))
            object.__setattr__(self, name, _check_term(value, f"SpectralLight.{name}"))


def _check_term(value: object, name: str) -> object:
    if isinstance(value, Spectrum):
        return value
    return as_triple(value, name)


def _term_values(term: object, colorimetry: Colorimetry, role: str, name: str) -> np.ndarray:
    """(K,) values of a material or light term on the grid; RGB triples upsampled for their ``role``."""
    if isinstance(term, Spectrum):
        return colorimetry.grid.sample(term).values
    try:
        if role == "reflectance":
            return colorimetry.reflectance_from_RGB(term).values
        return colorimetry.light_from_RGB(term).values
    except ValueError as error:
        raise ValueError(f"{name}: {error}") from None


def _as_spectral_material(material: object, index: int) -> SpectralMaterial:
    if isinstance(material, SpectralMaterial):
        return material
    if isinstance(material, Material):
        return SpectralMaterial.from_material(material)
    raise TypeError(f"materials[{index}]: expected a SpectralMaterial or Material, got {material!r}")


def _as_spectral_light(light: object, index: int) -> SpectralLight:
    if isinstance(light, SpectralLight):
        return light
    if isinstance(light, (AmbientLight, DirectionalLight, PointLight, SpotLight)):
        return SpectralLight(light)
    raise TypeError(f"lights[{index}]: expected a SpectralLight or light, got {light!r}")


def _material_spectra(materials: Sequence[SpectralMaterial], colorimetry: Colorimetry, owner: str):
    """(4, M, K) spectra of the ambient, diffuse, specular and emission terms."""
    k = len(colorimetry.grid)
    out = np.zeros((4, len(materials), k))
    for m, material in enumerate(materials):
        for t, (term, role) in enumerate((("ambient", "reflectance"), ("diffuse", "reflectance"),
                                          ("specular", "reflectance"), ("emission", "light"))):
            out[t, m] = _term_values(getattr(material, term), colorimetry, role, f"{owner}[{m}].{term}")
    return out


def _light_spectra(lights: Sequence[SpectralLight], colorimetry: Colorimetry, owner: str):
    """(3, L, K) spectra of the ambient, diffuse and specular intensities."""
    out = np.zeros((3, len(lights), len(colorimetry.grid)))
    for i, light in enumerate(lights):
        for t, term in enumerate(("ambient", "diffuse", "specular")):
            out[t, i] = _term_values(getattr(light, term), colorimetry, "light", f"{owner}[{i}].{term}")
    return out


def spectral_weights(
    materials: Sequence[SpectralMaterial | Material],
    shaded_lights: Sequence[SpectralLight | object],
    ambient_lights: Sequence[SpectralLight | AmbientLight] = (),
    global_ambient: object = (0.0, 0.0, 0.0),
    colorimetry: Colorimetry | None = None,
    back_materials: Sequence[SpectralMaterial | Material] | None = None,
) -> ShadingWeights:
    """The kernel's weights from spectra: each (material, light, term) product spectrum integrated once.

    Parameters
    ----------
    materials
        The M front materials (`SpectralMaterial`; a `Material` is upsampled term by term).
    shaded_lights
        The L non-ambient lights in `pack_lights` order (`SpectralLight`, or a plain light upsampled).
    ambient_lights
        Ambient lights (`SpectralLight` of an `AmbientLight`, or an `AmbientLight`).
    global_ambient
        Global ambient intensity: `Spectrum` or RGB triple (upsampled as a light).
    colorimetry
        Grid, observer, working space, white, adaptation and upsampling; default `Colorimetry()`.
    back_materials
        The back materials, one per front material; default: the front materials (as `shade` does).

    Returns
    -------
    ShadingWeights
        ``ambient``, ``diffuse``, ``specular``: (2M, L, 3) = RGB(R_t,m ⊙ I_t,i); ``emission``: (2M, 3) =
        RGB(E_m); ``global_ambient``: (2M, 3) = RGB(R_a,m ⊙ (G + Σ ambient lights)); ``shininess``: (2M,).
        Rows: the front materials, then the back ones (the layout `shade` expects).
    """
    colorimetry = Colorimetry() if colorimetry is None else colorimetry
    front = [_as_spectral_material(m, i) for i, m in enumerate(materials)]
    back = front if back_materials is None else [_as_spectral_material(m, i) for i, m in enumerate(back_materials)]
    if len(back) != len(front):
        raise ValueError(f"back_materials: expected {len(front)} materials, got {len(back)}")
    table = front + back
    shaded = [_as_spectral_light(light, i) for i, light in enumerate(shaded_lights)]
    for i, light in enumerate(shaded):
        if isinstance(light.light, AmbientLight):
            raise TypeError(f"shaded_lights[{i}]: an AmbientLight belongs in ambient_lights")
    ambient = [_as_spectral_light(light, i) for i, light in enumerate(ambient_lights)]
    for i, light in enumerate(ambient):
        if not isinstance(light.light, AmbientLight):
            raise TypeError(f"ambient_lights[{i}]: expected an AmbientLight, got {light.light!r}")
    r_a, r_d, r_s, emission = _material_spectra(table, colorimetry, "materials")
    i_a, i_d, i_s = _light_spectra(shaded, colorimetry, "lights")
    ambient_total = _term_values(_check_term(global_ambient, "global_ambient"), colorimetry, "light", "global_ambient")
    if ambient:
        ambient_total = ambient_total + _light_spectra(ambient, colorimetry, "ambient_lights")[0].sum(axis=0)
    # one (M, L, K) product per term, integrated against the CMFs: (M, L, K) @ (K, 3) -> (M, L, 3)
    to_rgb = (colorimetry.grid.cmfs / colorimetry.grid.cmfs[:, 1].sum()) @ colorimetry.matrix_XYZ_to_RGB.T
    product = lambda r, i: (r[:, None, :] * i[None, :, :]) @ to_rgb  # noqa: E731
    return ShadingWeights(
        ambient=product(r_a, i_a),
        diffuse=product(r_d, i_d),
        specular=product(r_s, i_s),
        emission=emission @ to_rgb,
        global_ambient=(r_a * ambient_total) @ to_rgb,
        shininess=np.array([m.shininess for m in table], dtype=np.float64),
    )


@dataclass(frozen=True)
class SpectralInputs:
    """What `shade` takes for a spectral scene.

    ``shade(points, normals, inputs.lights, inputs.material, model, back_material=inputs.back_material,
    weights=inputs.weights, material_ids=...)``. ``lights`` and the materials are RGB stand-ins: the geometry
    of the spectral lights, with each spectrum replaced by its working-space colour (on a white reflector,
    for lights; under the scene white, for reflectances). They give the kernel its light table and σ, and
    shading them *without* ``weights`` is the naive RGB render of the same scene.
    """

    lights: list
    material: list
    back_material: list | None
    weights: ShadingWeights


def spectral_inputs(
    lights: Sequence[SpectralLight | object],
    material: SpectralMaterial | Material | Sequence[SpectralMaterial | Material],
    back_material: SpectralMaterial | Material | Sequence[SpectralMaterial | Material] | None = None,
    global_ambient: object = None,
    colorimetry: Colorimetry | None = None,
    model: LightModel | None = None,
) -> SpectralInputs:
    """Convert a spectral scene's lights and materials into `shade(..., weights=...)` inputs.

    Parameters
    ----------
    lights
        `SpectralLight` (or plain lights, upsampled), in any order and mix of types.
    material, back_material
        As for `shade`, with `SpectralMaterial` (or `Material`) entries.
    global_ambient
        `Spectrum` or RGB triple; default: ``model.global_ambient`` (upsampled), or black without a model.
    colorimetry
        Default `Colorimetry()`.
    model
        Only read for the default global ambient.
    """
    colorimetry = Colorimetry() if colorimetry is None else colorimetry
    spectral = [_as_spectral_light(light, i) for i, light in enumerate(lights)]
    table, _, _ = pack_lights([s.light for s in spectral])
    del table
    shaded = [s for s in spectral if not isinstance(s.light, AmbientLight)]
    ambient = [s for s in spectral if isinstance(s.light, AmbientLight)]
    front = [material] if isinstance(material, (SpectralMaterial, Material)) else list(material)
    if back_material is None:
        back = None
    elif isinstance(back_material, (SpectralMaterial, Material)):
        back = [back_material] * len(front)
    else:
        back = list(back_material)
    if global_ambient is None:
        global_ambient = model.global_ambient if model is not None else (0.0, 0.0, 0.0)
    weights = spectral_weights(front, shaded, ambient, global_ambient, colorimetry, back)
    front_s = [_as_spectral_material(m, i) for i, m in enumerate(front)]
    back_s = None if back is None else [_as_spectral_material(m, i) for i, m in enumerate(back)]
    return SpectralInputs(
        lights=[_rgb_light(s, colorimetry) for s in spectral],
        material=[_rgb_material(m, colorimetry) for m in front_s],
        back_material=None if back_s is None else [_rgb_material(m, colorimetry) for m in back_s],
        weights=weights,
    )


def rgb_of(term: object, colorimetry: Colorimetry, role: str) -> tuple[float, float, float]:
    """The working-space colour of a term: an RGB triple as is; a spectrum integrated on the grid (a
    ``"reflectance"`` under the scene white, a ``"light"`` on a white reflector)."""
    if not isinstance(term, Spectrum):
        return term  # type: ignore[return-value]
    values = colorimetry.grid.sample(term).values
    if role == "reflectance":
        values = values * colorimetry.white.values
    return tuple(float(v) for v in colorimetry.RGB(values))  # type: ignore[return-value]


def _rgb_material(material: SpectralMaterial, colorimetry: Colorimetry) -> Material:
    return Material(
        ambient=rgb_of(material.ambient, colorimetry, "reflectance"),
        diffuse=rgb_of(material.diffuse, colorimetry, "reflectance"),
        specular=rgb_of(material.specular, colorimetry, "reflectance"),
        emission=rgb_of(material.emission, colorimetry, "light"),
        shininess=material.shininess,
    )


def _rgb_light(spectral: SpectralLight, colorimetry: Colorimetry):
    light = spectral.light
    if isinstance(light, AmbientLight):
        return light.replace(colour=rgb_of(spectral.ambient, colorimetry, "light"))
    return light.replace(**{t: rgb_of(getattr(spectral, t), colorimetry, "light") for t in ("ambient", "diffuse", "specular")})

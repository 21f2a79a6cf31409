"""Spectra: sampled distributions, RGB upsampling, colorimetry and the per-term weights they give the kernel.

- `spectrum`: the wavelength grid, `Spectrum` and its sources (named illuminants and reflectances,
  blackbodies, CSV files, inline samples);
- `upsampling`: RGB → reflectance spectrum (Jakob 2019, Mallett 2019);
- `colorimetry`: `Colorimetry`, spectra ↔ working-space RGB;
- `weights`: `SpectralMaterial`, `SpectralLight` and the kernel's weights from them.

colour-science is imported only when a spectral feature is used; ``ILLUMINANT_NAMES`` and
``REFLECTANCE_NAMES`` are read from it on first access.
"""

from typing import Any

from . import spectrum as _spectrum
from .colorimetry import Colorimetry
from .spectrum import (
    DEFAULT_GRID,
    DEFAULT_OBSERVER,
    OBSERVERS,
    SpectralGrid,
    Spectrum,
    blackbody,
    constant,
    from_samples,
    illuminant,
    read_csv,
    reflectance,
)
from .upsampling import RGB_TO_SPECTRUM_METHODS
from .weights import SpectralInputs, SpectralLight, SpectralMaterial, rgb_of, spectral_inputs, spectral_weights

__all__ = [
    "DEFAULT_GRID",
    "DEFAULT_OBSERVER",
    "ILLUMINANT_NAMES",
    "OBSERVERS",
    "REFLECTANCE_NAMES",
    "RGB_TO_SPECTRUM_METHODS",
    "Colorimetry",
    "SpectralGrid",
    "SpectralInputs",
    "SpectralLight",
    "SpectralMaterial",
    "Spectrum",
    "blackbody",
    "constant",
    "from_samples",
    "illuminant",
    "read_csv",
    "reflectance",
    "rgb_of",
    "spectral_inputs",
    "spectral_weights",
]


def __getattr__(name: str) -> Any:
    """Return ``ILLUMINANT_NAMES`` or ``REFLECTANCE_NAMES`` (read from colour-science on first access)."""
    if name in ("ILLUMINANT_NAMES", "REFLECTANCE_NAMES"):
        return getattr(_spectrum, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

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

from . import colorimetry as _colorimetry
from . import spectrum as _spectrum
from . import upsampling as _upsampling
from . import weights as _weights
from .colorimetry import *  # noqa: F403
from .spectrum import *  # noqa: F403
from .upsampling import *  # noqa: F403
from .weights import *  # noqa: F403

__all__ = [*_spectrum.__all__, *_spectrum._LAZY_NAMES, *_upsampling.__all__, *_colorimetry.__all__, *_weights.__all__]


def __getattr__(name: str) -> Any:
    """Return ``ILLUMINANT_NAMES`` or ``REFLECTANCE_NAMES`` (read from colour-science on first access)."""
    if name in _spectrum._LAZY_NAMES:
        return getattr(_spectrum, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

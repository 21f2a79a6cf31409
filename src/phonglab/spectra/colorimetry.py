"""`Colorimetry`: everything that turns spectra into working-space triples, and RGB back into spectra.

An RGB light colour c is upsampled to a spectrum whose XYZ is that of c: RGB (1, 1, 1) becomes the scene white
W, scaled to Y[W] = 1 (the normalisation of `phonglab.spectra.spectrum`). XYZ relative to W (Y = 1) is taken
to the working space with chromatic adaptation from XYZ[W] to the space's whitepoint, so

    a light of RGB (1, 1, 1), or any light spectrum at unit luminance, on a perfect white Lambertian reflector
    (R = 1) seen head-on (n·d = 1) gives Y = 1; W itself gives RGB (1, 1, 1) in the working space.

Hence a spectral render of white lights on grey materials equals the RGB render, and the 1.0 of spectral
mode is the slides' unit intensity as in RGB mode.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._colour import colour_science
from .._lookup import choose
from .._validate import as_triple
from ..errors import InputError
from ..spaces import CHROMATIC_ADAPTATION_TRANSFORMS, WorkingSpace, working_space
from .spectrum import DEFAULT_GRID, SpectralGrid, Spectrum, _from_colour, illuminant
from .upsampling import cached_reflectance, upsampling_method

__all__ = ["Colorimetry"]


def _white_illuminant(space: WorkingSpace, grid: SpectralGrid) -> Spectrum:
    """Return the working space's white illuminant on the grid at unit luminance.

    That is CIE D65 for the D65 spaces, and the CIE daylight at the ACES whitepoint (≈ D60) for ACEScg.
    """
    colour = colour_science()
    if space.whitepoint_name in colour.SDS_ILLUMINANTS:
        return illuminant(space.whitepoint_name, grid)
    sd = colour.sd_CIE_illuminant_D_series(space.whitepoint)
    return _from_colour(sd, grid, 1.0, True, f"daylight at the {space.name} whitepoint")


@dataclass(frozen=True, eq=False)
class Colorimetry:
    """Everything that turns spectra into working-space triples.

    That is the grid, observer, working space, white, chromatic adaptation and RGB upsampling method.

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
        object.__setattr__(self, "adaptation", choose(self.adaptation, dict.fromkeys(CHROMATIC_ADAPTATION_TRANSFORMS),
                                                      None, key="adaptation"))
        object.__setattr__(self, "upsampling", upsampling_method(self.upsampling, self.space))
        white = _white_illuminant(self.space, self.grid) if self.white is None else self.grid.sample(self.white)
        luminance = float(self.grid.luminance(white.values))
        if not luminance > 0:
            raise InputError(f"{white.name} has luminance {luminance:g}", key="white")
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
        values = cached_reflectance(triple, self, self._key)
        label = name or f"RGB {tuple(float(v) for v in triple)} ({self.upsampling} reflectance)"
        return Spectrum(self.grid.wavelengths, values, label)

    def light_from_RGB(self, rgb, name: str | None = None) -> Spectrum:
        """Upsample a light colour: s · shape(c / s) · W with s = 2·max(c) (pbrt-v4's RGBIlluminantSpectrum).

        W is the unit-luminance white; RGB (1, 1, 1) gives W, and on a white reflector the colour is ``rgb``.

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

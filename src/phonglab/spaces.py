"""Working colour spaces: linear RGB spaces by name, XYZ <-> RGB with chromatic adaptation, EXR metadata.

A working space is where the renderer's triples live: the kernel multiplies and adds them, and the EXR writer
stores them with the space's ``chromaticities``. All spaces here are *linear* (scene-referred, no transfer
function); 1.0 is the slides' unit intensity and the space's white is RGB (1, 1, 1).

XYZ values are relative: the adopted white has Y = 1 (not 100). When the white of the XYZ values (the scene
white, e.g. the XYZ of the illuminant the scene was integrated under) differs from the space's whitepoint, a
von Kries chromatic adaptation transform (Bradford by default, CAT02 selectable) maps the scene white onto
the space's white before the RGB matrix, so the scene white becomes RGB (1, 1, 1) exactly.
"""

from __future__ import annotations

import difflib
import warnings
from dataclasses import dataclass

import numpy as np

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # colour warns that matplotlib is missing
    import colour

__all__ = [
    "matrix_RGB_to_RGB",
    "WorkingSpace",
    "working_space",
    "WORKING_SPACES",
    "WORKING_SPACE_ALIASES",
    "CHROMATIC_ADAPTATION_TRANSFORMS",
    "DEFAULT_WORKING_SPACE",
    "matrix_chromatic_adaptation",
]

DEFAULT_WORKING_SPACE = "sRGB"

WORKING_SPACES = {
    "sRGB": ("sRGB", "Linear Rec.709 (sRGB)"),
    "ACEScg": ("ACEScg", "ACEScg"),
    "Rec.2020": ("ITU-R BT.2020", "Linear Rec.2020"),
    "Display P3": ("Display P3", "Linear P3-D65"),
}
"""Canonical working-space name -> (colour-science ``RGB_COLOURSPACES`` key, colour-space name written to the
EXR header; the names the ACES OpenColorIO configurations use for these linear spaces)."""

WORKING_SPACE_ALIASES = {
    "srgb": "sRGB",
    "linear srgb": "sRGB",
    "lin_srgb": "sRGB",
    "rec.709": "sRGB",
    "rec709": "sRGB",
    "bt.709": "sRGB",
    "itu-r bt.709": "sRGB",
    "linear rec.709 (srgb)": "sRGB",
    "acescg": "ACEScg",
    "ap1": "ACEScg",
    "aces ap1": "ACEScg",
    "rec.2020": "Rec.2020",
    "rec2020": "Rec.2020",
    "bt.2020": "Rec.2020",
    "itu-r bt.2020": "Rec.2020",
    "linear rec.2020": "Rec.2020",
    "display p3": "Display P3",
    "p3": "Display P3",
    "p3-d65": "Display P3",
    "linear p3-d65": "Display P3",
}
"""Lower-case alias -> canonical working-space name (lookup is case-insensitive)."""

CHROMATIC_ADAPTATION_TRANSFORMS = ("Bradford", "CAT02")
"""The von Kries cone spaces offered for chromatic adaptation (colour-science names)."""


def matrix_chromatic_adaptation(source_white, target_white, transform: str = "Bradford") -> np.ndarray:
    """The 3×3 von Kries matrix taking XYZ relative to ``source_white`` to XYZ relative to ``target_white``.

    Parameters
    ----------
    source_white, target_white
        (3,) XYZ of the two whites (any common scale; only their ratio per cone matters).
    transform
        ``"Bradford"`` or ``"CAT02"``.

    Returns
    -------
    ndarray
        (3, 3) matrix A with A @ source_white ∝ target_white; the identity when the whites are equal.
    """
    if transform not in CHROMATIC_ADAPTATION_TRANSFORMS:
        listed = ", ".join(repr(t) for t in CHROMATIC_ADAPTATION_TRANSFORMS)
        raise ValueError(f"adaptation: must be one of {listed}, got {transform!r}")
    source = _white_XYZ(source_white, "source_white")
    target = _white_XYZ(target_white, "target_white")
    if np.array_equal(source, target):
        return np.eye(3)
    return np.asarray(colour.adaptation.matrix_chromatic_adaptation_VonKries(source, target, transform))


def _white_XYZ(value, name: str) -> np.ndarray:
    white = np.asarray(value, dtype=np.float64)
    if white.shape != (3,) or not np.all(np.isfinite(white)) or white[1] <= 0:
        raise ValueError(f"{name}: expected the XYZ of a white with Y > 0, got {value!r}")
    return white


@dataclass(frozen=True, eq=False)
class WorkingSpace:
    """A linear RGB working space.

    Parameters
    ----------
    name
        Canonical name: one of `WORKING_SPACES`.
    colourspace
        The colour-science ``RGB_Colourspace`` (primaries, whitepoint, matrices).
    exr_name
        The colour-space name string for the EXR header.
    """

    name: str
    colourspace: colour.RGB_Colourspace
    exr_name: str

    @property
    def whitepoint(self) -> np.ndarray:
        """(2,) CIE xy of the space's white."""
        return np.asarray(self.colourspace.whitepoint, dtype=np.float64)

    @property
    def whitepoint_name(self) -> str:
        """colour-science's name of the whitepoint illuminant: ``"D65"`` or ``"ACES"`` (≈ D60)."""
        return str(self.colourspace.whitepoint_name)

    @property
    def white_XYZ(self) -> np.ndarray:
        """(3,) XYZ of the whitepoint with Y = 1."""
        return np.asarray(colour.xy_to_XYZ(self.whitepoint), dtype=np.float64)

    @property
    def chromaticities(self) -> tuple[float, float, float, float, float, float, float, float]:
        """The EXR ``chromaticities`` attribute: (red x, red y, green x, green y, blue x, blue y, white x,
        white y)."""
        values = np.concatenate([np.asarray(self.colourspace.primaries, dtype=np.float64).ravel(), self.whitepoint])
        return tuple(float(v) for v in values)  # type: ignore[return-value]

    def matrix_XYZ_to_RGB(self, white=None, adaptation: str = "Bradford") -> np.ndarray:
        """(3, 3) matrix from XYZ relative to ``white`` to this space's RGB.

        Parameters
        ----------
        white
            (3,) XYZ of the white the XYZ values are relative to (the scene white); it maps to
            RGB (1, 1, 1)·Y_white. Default: the space's own whitepoint (no adaptation).
        adaptation
            Chromatic adaptation transform when ``white`` differs from the whitepoint: ``"Bradford"`` or
            ``"CAT02"``.
        """
        to_rgb = np.linalg.inv(self.matrix_RGB_to_XYZ())
        if white is None:
            return to_rgb
        white = _white_XYZ(white, "white")
        target = self.white_XYZ * white[1]
        return to_rgb @ matrix_chromatic_adaptation(white, target, adaptation)

    def matrix_RGB_to_XYZ(self, white=None, adaptation: str = "Bradford") -> np.ndarray:
        """(3, 3) inverse of `matrix_XYZ_to_RGB` with the same arguments.

        Without ``white`` this is the normalised primary matrix derived from the primaries and whitepoint
        (not a standard's rounded published matrix, e.g. IEC 61966-2-1's four decimals for sRGB), so that the
        whitepoint maps to RGB (1, 1, 1) to rounding error.
        """
        if white is None:
            return np.asarray(
                colour.normalised_primary_matrix(self.colourspace.primaries, self.whitepoint), dtype=np.float64
            )
        return np.linalg.inv(self.matrix_XYZ_to_RGB(white, adaptation))

    def XYZ_to_RGB(self, XYZ, white=None, adaptation: str = "Bradford") -> np.ndarray:
        """Convert (..., 3) XYZ (relative to ``white``, Y = 1 for a perfect white) to (..., 3) linear RGB."""
        return np.asarray(XYZ, dtype=np.float64) @ self.matrix_XYZ_to_RGB(white, adaptation).T

    def RGB_to_XYZ(self, RGB, white=None, adaptation: str = "Bradford") -> np.ndarray:
        """Convert (..., 3) linear RGB to (..., 3) XYZ relative to ``white``."""
        return np.asarray(RGB, dtype=np.float64) @ self.matrix_RGB_to_XYZ(white, adaptation).T

    def __repr__(self) -> str:
        return f"WorkingSpace({self.name!r})"


_SPACES: dict[str, WorkingSpace] = {}


def working_space(name: str | WorkingSpace = DEFAULT_WORKING_SPACE) -> WorkingSpace:
    """The working space called ``name`` (canonical or alias, case-insensitive); a `WorkingSpace` is
    returned as is.

    Raises
    ------
    ValueError
        For an unknown name; the message lists the valid names and the closest aliases.
    """
    if isinstance(name, WorkingSpace):
        return name
    if not isinstance(name, str):
        raise TypeError(f"space: expected a working-space name, got {name!r}")
    canonical = name if name in WORKING_SPACES else WORKING_SPACE_ALIASES.get(name.strip().lower())
    if canonical is None:
        close = difflib.get_close_matches(name.strip().lower(), list(WORKING_SPACE_ALIASES), n=5, cutoff=0.5)
        suggestions = list(dict.fromkeys(WORKING_SPACE_ALIASES[c] for c in close))
        hint = f" (did you mean {', '.join(repr(c) for c in suggestions)}?)" if suggestions else ""
        listed = ", ".join(repr(n) for n in WORKING_SPACES)
        raise ValueError(f"space: unknown working space {name!r}{hint}; valid: {listed}")
    if canonical not in _SPACES:
        key, exr_name = WORKING_SPACES[canonical]
        _SPACES[canonical] = WorkingSpace(canonical, colour.RGB_COLOURSPACES[key], exr_name)
    return _SPACES[canonical]


def matrix_RGB_to_RGB(source: str | WorkingSpace, target: str | WorkingSpace = "sRGB",
                      adaptation: str = "Bradford") -> np.ndarray:
    """(3, 3) matrix from linear ``source`` RGB to linear ``target`` RGB, adapting the source's white to the
    target's (identity when both are the same space)."""
    source, target = working_space(source), working_space(target)
    if source.name == target.name:
        return np.eye(3)
    return target.matrix_XYZ_to_RGB(source.white_XYZ, adaptation) @ source.matrix_RGB_to_XYZ()

"""THE table of working colour spaces: one object per space, from which every name, tag and matrix is read.

A working space is where the renderer's triples live: the kernel multiplies and adds them, the display
converts them to a display's primaries, and the EXR writer tags them. All spaces here are *linear*
(scene-referred, no transfer function); 1.0 is the slides' unit intensity and the space's white is RGB (1, 1, 1).

Each `WorkingSpace` holds its canonical name, aliases, OCIO/OIIO interop ID (``lin_rec709_scene``…), the
colour-science key of the same space, its primaries and whitepoint, and the name written to EXR headers (the
name the ACES OpenColorIO configurations use). Every matrix is derived here, in numpy, from those primaries:

- RGB → XYZ is the normalised primary matrix (SMPTE RP 177), so the whitepoint is RGB (1, 1, 1);
- XYZ values are relative (the adopted white has Y = 1); when their white differs from the space's, a von Kries
  transform (Bradford by default, CAT02 selectable) adapts it onto the space's white first;
- RGB → RGB matrices (`matrix_RGB_to_RGB`) take the source white to the target white, and their rows are
  normalised to sum to 1, so a grey stays exactly a grey through any chain of conversions.

Nothing else in phonglab keeps a table of spaces: the display encodings' primaries are entries of this table
(sRGB for ``srgb`` and ``gamma2.2``, Display P3 for ``display-p3``).
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._lookup import choose
from .errors import InputError

__all__ = [
    "CHROMATIC_ADAPTATION_TRANSFORMS",
    "DEFAULT_WORKING_SPACE",
    "CHROMATICITY_TOLERANCE",
    "HEADER_SPACE_ATTRIBUTES",
    "RGB_to_RGB",
    "WORKING_SPACES",
    "WorkingSpace",
    "matrix_RGB_to_RGB",
    "matrix_chromatic_adaptation",
    "space_of_chromaticities",
    "space_of_header",
    "working_space",
]

Matrix = NDArray[np.float64]

DEFAULT_WORKING_SPACE: Final = "sRGB"
"""Canonical name of the default working space: linear Rec. 709 / sRGB primaries, D65."""

_CONE_RESPONSES: Final[dict[str, Matrix]] = {
    "Bradford": np.array([[0.8951, 0.2664, -0.1614], [-0.7502, 1.7135, 0.0367], [0.0389, -0.0685, 1.0296]]),
    "CAT02": np.array([[0.7328, 0.4296, -0.1624], [-0.7036, 1.6975, 0.0061], [0.0030, 0.0136, 0.9834]]),
}
"""XYZ → cone-response matrices of the von Kries transforms (Lam 1985 / Bradford; CIECAM02's CAT02)."""

CHROMATIC_ADAPTATION_TRANSFORMS: Final = tuple(_CONE_RESPONSES)
"""The chromatic adaptation transforms offered (colour-science's names)."""


def _readonly(values: ArrayLike) -> Matrix:
    """``values`` as a new float64 array that cannot be written to."""
    array = np.array(values, dtype=np.float64)
    array.setflags(write=False)
    return array


def _xy_to_XYZ(xy: Matrix) -> Matrix:
    """(..., 2) CIE xy chromaticities → (..., 3) XYZ with Y = 1."""
    x, y = xy[..., 0], xy[..., 1]
    return np.stack([x / y, np.ones_like(x), (1.0 - x - y) / y], axis=-1)


def _white_XYZ(value: object, name: str) -> Matrix:
    """``value`` as the (3,) XYZ of a white (finite, Y > 0), else an `InputError` keyed ``name``."""
    try:
        white = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("expected the XYZ of a white with Y > 0", key=name, value=value) from None
    if white.shape != (3,) or not np.all(np.isfinite(white)) or white[1] <= 0:
        raise InputError("expected the XYZ of a white with Y > 0", key=name, value=value)
    return white


def matrix_chromatic_adaptation(source_white: ArrayLike, target_white: ArrayLike,
                                transform: str = "Bradford") -> Matrix:
    """The 3×3 von Kries matrix taking XYZ relative to ``source_white`` to XYZ relative to ``target_white``.

    Parameters
    ----------
    source_white, target_white
        (3,) XYZ of the two whites (any common scale; only their ratio per cone matters).
    transform
        One of `CHROMATIC_ADAPTATION_TRANSFORMS` (case-insensitive).

    Returns
    -------
    ndarray
        (3, 3) matrix A = M⁻¹ diag(M t / M s) M with A @ source_white = target_white; the identity when the
        whites are equal.

    Raises
    ------
    InputError
        For an unknown transform (key ``adaptation``) or a white that is not three finite numbers with Y > 0.
    """
    cones = _CONE_RESPONSES[choose(transform, _CONE_RESPONSES, None, key="adaptation")]
    source = _white_XYZ(source_white, "source_white")
    target = _white_XYZ(target_white, "target_white")
    if np.array_equal(source, target):
        return np.eye(3)
    gains = (cones @ target) / (cones @ source)
    return np.asarray(np.linalg.inv(cones) @ (gains[:, np.newaxis] * cones), dtype=np.float64)


@dataclass(frozen=True, eq=False)
class WorkingSpace:
    """A linear RGB working space: its names, its tags and the matrices derived from its primaries.

    Parameters
    ----------
    name
        Canonical name (a key of `WORKING_SPACES`), e.g. ``"sRGB"``.
    interop_id
        The OCIO / OpenImageIO colour interop ID (``"lin_rec709_scene"``), for EXR ``colorInteropID``.
    exr_name
        The colour-space name written to EXR headers (``colourSpace``): the name of the space in the ACES
        OpenColorIO configurations (``"Linear Rec.709 (sRGB)"``).
    colour_key
        The key of colour-science's ``RGB_COLOURSPACES`` with the same primaries and white (for tests and
        interop; phonglab does not read colour-science's matrices).
    primaries
        (3, 2) CIE xy of the red, green and blue primaries.
    whitepoint
        (2,) CIE xy of the white.
    whitepoint_name
        Name of the white illuminant: ``"D65"``, or ``"ACES"`` (≈ D60).
    description
        One line for a listing.
    aliases
        Further names accepted by `working_space` (case-insensitively), besides ``name``, ``interop_id``,
        ``exr_name`` and ``colour_key``.
    """

    name: str
    interop_id: str
    exr_name: str
    colour_key: str
    primaries: Matrix
    whitepoint: Matrix
    whitepoint_name: str
    description: str
    aliases: tuple[str, ...] = ()
    _npm: Matrix = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "primaries", _readonly(self.primaries))
        object.__setattr__(self, "whitepoint", _readonly(self.whitepoint))
        columns = _xy_to_XYZ(self.primaries).T  # column i: XYZ of primary i with Y = 1
        scale = np.linalg.solve(columns, _xy_to_XYZ(self.whitepoint))
        object.__setattr__(self, "_npm", _readonly(columns * scale))

    @property
    def names(self) -> tuple[str, ...]:
        """Every name `working_space` accepts for this space: canonical first, then the others."""
        return tuple(dict.fromkeys((self.name, self.interop_id, self.exr_name, self.colour_key, *self.aliases)))

    @property
    def white_XYZ(self) -> Matrix:
        """(3,) XYZ of the whitepoint with Y = 1."""
        return _xy_to_XYZ(self.whitepoint)

    @property
    def luminance_weights(self) -> Matrix:
        """(3,) weights giving relative luminance Y from RGB: the Y row of RGB → XYZ (they sum to 1)."""
        weights: Matrix = self._npm[1]
        return weights

    @property
    def chromaticities(self) -> tuple[float, float, float, float, float, float, float, float]:
        """The EXR ``chromaticities`` attribute.

        (red x, red y, green x, green y, blue x, blue y, white x, white y).
        """
        rx, ry, gx, gy, bx, by = (float(v) for v in self.primaries.ravel())
        wx, wy = (float(v) for v in self.whitepoint)
        return (rx, ry, gx, gy, bx, by, wx, wy)

    def matrix_RGB_to_XYZ(self, white: ArrayLike | None = None, adaptation: str = "Bradford") -> Matrix:
        """(3, 3) matrix from this space's RGB to XYZ relative to ``white``.

        Parameters
        ----------
        white
            (3,) XYZ of the white the XYZ values are to be relative to (the scene white); RGB (1, 1, 1)
            maps to it divided by its Y. Default: the space's own whitepoint, i.e. the normalised primary
            matrix (derived from the primaries, not a standard's rounded published matrix such as
            IEC 61966-2-1's four decimals for sRGB).
        adaptation
            Chromatic adaptation transform when ``white`` differs from the whitepoint: ``"Bradford"`` or
            ``"CAT02"``.
        """
        if white is None:
            return self._npm
        return np.asarray(np.linalg.inv(self.matrix_XYZ_to_RGB(white, adaptation)), dtype=np.float64)

    def matrix_XYZ_to_RGB(self, white: ArrayLike | None = None, adaptation: str = "Bradford") -> Matrix:
        """(3, 3) matrix from XYZ relative to ``white`` to this space's RGB.

        The inverse of `matrix_RGB_to_XYZ` with the same arguments: ``white`` maps to RGB (1, 1, 1)·Y_white.
        """
        to_rgb = np.asarray(np.linalg.inv(self._npm), dtype=np.float64)
        if white is None:
            return to_rgb
        source = _white_XYZ(white, "white")
        return to_rgb @ matrix_chromatic_adaptation(source, self.white_XYZ * source[1], adaptation)

    def XYZ_to_RGB(self, XYZ: ArrayLike, white: ArrayLike | None = None, adaptation: str = "Bradford") -> Matrix:
        """Convert (..., 3) XYZ (relative to ``white``, Y = 1 for a perfect white) to (..., 3) linear RGB."""
        return np.asarray(XYZ, dtype=np.float64) @ self.matrix_XYZ_to_RGB(white, adaptation).T

    def RGB_to_XYZ(self, RGB: ArrayLike, white: ArrayLike | None = None, adaptation: str = "Bradford") -> Matrix:
        """Convert (..., 3) linear RGB to (..., 3) XYZ relative to ``white``."""
        return np.asarray(RGB, dtype=np.float64) @ self.matrix_RGB_to_XYZ(white, adaptation).T

    def __repr__(self) -> str:
        return f"WorkingSpace({self.name!r})"


_D65: Final = (0.3127, 0.3290)

WORKING_SPACES: Final[dict[str, WorkingSpace]] = {
    space.name: space
    for space in (
        WorkingSpace("sRGB", "lin_rec709_scene", "Linear Rec.709 (sRGB)", "sRGB",
                     np.array([[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]]), np.array(_D65), "D65",
                     "linear Rec. 709 / sRGB primaries, D65 (the default)",
                     ("linear sRGB", "lin_srgb", "lin_rec709", "Rec.709", "rec709", "BT.709", "ITU-R BT.709")),
        WorkingSpace("ACEScg", "lin_ap1_scene", "ACEScg", "ACEScg",
                     np.array([[0.713, 0.293], [0.165, 0.830], [0.128, 0.044]]), np.array((0.32168, 0.33767)), "ACES",
                     "ACEScg: linear AP1 primaries, ACES white (≈ D60)",
                     ("AP1", "ACES AP1", "lin_ap1")),
        WorkingSpace("Rec.2020", "lin_rec2020_scene", "Linear Rec.2020", "ITU-R BT.2020",
                     np.array([[0.708, 0.292], [0.170, 0.797], [0.131, 0.046]]), np.array(_D65), "D65",
                     "linear Rec. 2020 primaries, D65",
                     ("lin_rec2020", "rec2020", "BT.2020")),
        WorkingSpace("Display P3", "lin_p3d65_scene", "Linear P3-D65", "Display P3",
                     np.array([[0.680, 0.320], [0.265, 0.690], [0.150, 0.060]]), np.array(_D65), "D65",
                     "linear P3 primaries, D65",
                     ("lin_p3d65", "P3", "P3-D65")),
    )
}
"""Canonical name → working space: THE table."""

_ALIASES: Final = {alias: space.name for space in WORKING_SPACES.values() for alias in space.names[1:]}


def working_space(name: str | WorkingSpace = DEFAULT_WORKING_SPACE, *, key: str | None = None) -> WorkingSpace:
    """The working space called ``name``; a `WorkingSpace` is returned as is.

    Parameters
    ----------
    name
        A canonical name (``"sRGB"``, ``"ACEScg"``, ``"Rec.2020"``, ``"Display P3"``), an interop ID
        (``"lin_ap1_scene"``), the EXR header name, the colour-science key or an alias; case-insensitive.
    key
        Key path of ``name`` in its input, carried by the error.

    Raises
    ------
    InputError
        For an unknown name or a value that is not a name; the reason lists the close matches and the
        canonical names.
    """
    if isinstance(name, WorkingSpace):
        return name
    return WORKING_SPACES[choose(name, WORKING_SPACES, "working space", key=key, aliases=_ALIASES)]


@functools.cache
def _rgb_to_rgb(source: WorkingSpace, target: WorkingSpace, adaptation: str) -> Matrix:
    """The cached, read-only `matrix_RGB_to_RGB` of two spaces."""
    if source is target:
        return _readonly(np.eye(3))
    matrix = target.matrix_XYZ_to_RGB(source.white_XYZ, adaptation) @ source.matrix_RGB_to_XYZ()
    # White goes to white in exact arithmetic; remove the rounding so that (1, 1, 1) maps to (1, 1, 1).
    return _readonly(matrix / matrix.sum(axis=1, keepdims=True))


def matrix_RGB_to_RGB(source: str | WorkingSpace, target: str | WorkingSpace = DEFAULT_WORKING_SPACE,
                      adaptation: str = "Bradford") -> Matrix:
    """(3, 3) matrix from linear ``source`` RGB to linear ``target`` RGB.

    The source white is adapted to the target white (``"Bradford"`` or ``"CAT02"``), so RGB (1, 1, 1) maps
    to RGB (1, 1, 1): every row sums to 1 (to the last bit of its normalisation). The identity when both are
    the same space. The result is read-only (cached).
    """
    canonical = choose(adaptation, _CONE_RESPONSES, None, key="adaptation")
    return _rgb_to_rgb(working_space(source, key="source"), working_space(target, key="target"), canonical)


def RGB_to_RGB(RGB: ArrayLike, source: str | WorkingSpace, target: str | WorkingSpace = DEFAULT_WORKING_SPACE,
               adaptation: str = "Bradford") -> Matrix:
    """Convert (..., 3) linear ``source`` RGB to (..., 3) linear ``target`` RGB with `matrix_RGB_to_RGB`.

    Computed as ``(RGB - G) @ M.T + G`` with G the green channel, which equals ``RGB @ M.T`` because M's rows
    sum to 1, and gives a grey back bit for bit (its ``RGB - G`` is exactly 0). Returns float64; a copy of
    ``RGB`` when both spaces are the same.
    """
    values = np.array(RGB, dtype=np.float64)
    source, target = working_space(source, key="source"), working_space(target, key="target")
    if source is target:
        return values
    green = values[..., 1:2]
    converted: Matrix = (values - green) @ matrix_RGB_to_RGB(source, target, adaptation).T + green
    return converted


CHROMATICITY_TOLERANCE: Final = 5e-4
"""Largest difference of a CIE x or y coordinate for EXR ``chromaticities`` to name a space of the table (the
published primaries are given to 3-4 decimals; OpenEXR stores them as float32)."""

HEADER_SPACE_ATTRIBUTES: Final = ("colorInteropID", "chromaticities", "phonglab:working_space", "colourSpace")
"""The EXR attributes `space_of_header` consults, in order: the OCIO/OIIO interop ID, the standard primaries
attribute, phonglab's own key, and the ``colourSpace`` string of files written before the interop ID."""


def space_of_chromaticities(values: object) -> WorkingSpace | None:
    """The working space whose primaries and white match an EXR ``chromaticities`` attribute, if any.

    Parameters
    ----------
    values
        Eight numbers: red x, y, green x, y, blue x, y, white x, y (or anything else, which matches nothing).

    Returns
    -------
    WorkingSpace or None
        The entry whose eight coordinates are all within `CHROMATICITY_TOLERANCE`.
    """
    try:
        xy = np.asarray(values, dtype=np.float64).reshape(8)
    except (TypeError, ValueError):
        return None
    for space in WORKING_SPACES.values():
        if np.all(np.abs(xy - np.asarray(space.chromaticities)) <= CHROMATICITY_TOLERANCE):
            return space
    return None


def space_of_header(header: Mapping[str, object]) -> tuple[WorkingSpace, str | None]:
    """The working space an EXR header says its RGB is in, and the attribute that said so.

    Parameters
    ----------
    header
        The header attributes (as `phonglab.io.exr.read_exr` returns them).

    Returns
    -------
    space : WorkingSpace
        From the first of `HEADER_SPACE_ATTRIBUTES` that names a space of the table; the default working space
        (linear Rec. 709, the EXR format's own default primaries) when none does.
    attribute : str or None
        The attribute used, or ``None`` when the default was assumed.
    """
    for attribute in HEADER_SPACE_ATTRIBUTES:
        if attribute not in header:
            continue
        if attribute == "chromaticities":
            space = space_of_chromaticities(header[attribute])
            if space is not None:
                return space, attribute
            continue
        with contextlib.suppress(InputError):
            return working_space(header[attribute]), attribute  # type: ignore[arg-type]
    return WORKING_SPACES[DEFAULT_WORKING_SPACE], None

"""Tone curves: linear RGB of any range to display-linear RGB.

Each operator is a pure function ``operator(rgb, *, colourspace="sRGB",
**params)`` on non-negative linear RGB of shape (..., 3) (channels on the last
axis, any leading shape) and returns display-linear RGB of the same shape,
roughly in [0, 1]; :mod:`phonglab.display` fits the result into [0, 1] and
encodes it. ``colourspace`` is the RGB space of the values: a name or entry of
the working-space table (:func:`phonglab.spaces.working_space`); operators that
need luminance take its weights from that entry (the Y row of its RGB-to-XYZ
matrix), colour-hdri's operators are given the entry itself (they read its
primaries and whitepoint), and AgX converts from it to Rec. 709 and back.
Exposure is not applied here: it is the display's job.

Operators are chosen by name from :data:`TONEMAPS`:

- ``reinhard``: luminance Reinhard with a white point (Reinhard et al. 2002,
  eq. 4), hue-preserving.
- ``pbr-neutral``: Khronos PBR Neutral, the specification's reference GLSL.
- ``agx``: the AgX base transform as three.js's ``AgXToneMapping``.
- the global operators of colour-hdri, called as they are (not rewritten),
  under their own names: ``reinhard2004``, ``filmic``, ``schlick1994``,
  ``tumblin1999``, ``simple``, ``normalisation``, ``logarithmic``,
  ``exponential``, ``logarithmic-mapping``, ``exponentiation-mapping``.
  colour-hdri's ``gamma`` operator (exposure and a power) is left out: those
  are the display's exposure and encoding.

Several operators (``reinhard`` with its default white, most colour-hdri ones)
are image-global: they read the maximum or the log-average luminance of the
whole array, so a pixel's result depends on the image it is part of.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._colour import colour_hdri
from .._lookup import choose
from ..errors import InputError
from ..spaces import RGB_to_RGB, WorkingSpace, working_space

__all__ = [
    "TONEMAPS",
    "ToneMap",
    "fit_peak",
    "luminance",
    "luminance_weights",
    "tonemap",
    "tonemap_agx",
    "tonemap_pbr_neutral",
    "tonemap_reinhard",
]

def luminance_weights(colourspace: str | WorkingSpace = "sRGB") -> NDArray[np.float64]:
    """Return the weights giving relative luminance Y from linear RGB.

    Parameters
    ----------
    colourspace : str or phonglab.spaces.WorkingSpace, optional
        The space of the RGB values. Default ``"sRGB"`` (Rec. 709 primaries, D65: 0.2126, 0.7152, 0.0722).

    Returns
    -------
    numpy.ndarray, shape (3,)
        The Y row of the space's RGB-to-XYZ matrix (read-only); the weights sum to 1.
    """
    return working_space(colourspace, key="colourspace").luminance_weights


def luminance(rgb: ArrayLike, colourspace: str | WorkingSpace = "sRGB") -> NDArray[np.float64]:
    """Relative luminance Y of linear RGB.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Linear RGB in ``colourspace``.
    colourspace : str or phonglab.spaces.WorkingSpace, optional
        The space of ``rgb``. Default ``"sRGB"``.

    Returns
    -------
    numpy.ndarray, shape (...)
        ``rgb @ weights`` (float64), same scale as ``rgb``.
    """
    return np.asarray(rgb, dtype=np.float64) @ luminance_weights(colourspace)


def tonemap_reinhard(
    rgb: ArrayLike, *, white: float | None = None, colourspace: str | WorkingSpace = "sRGB"
) -> NDArray[np.float64]:
    """Luminance Reinhard with a white point, scaling RGB so hue is kept.

    ``L_out = L (1 + L / white**2) / (1 + L)`` (Reinhard, Stark, Shirley and
    Ferwerda 2002, "Photographic tone reproduction for digital images", eq. 4,
    without the key-value scaling, which is the display's exposure). Each pixel's
    RGB is multiplied by ``L_out / L``; where that pushes a channel above 1 the
    triple is divided by its largest channel, so the ratio R:G:B (hue and
    saturation) survives and only luminance is given up.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Non-negative linear RGB in ``colourspace``, 1.0 = unit intensity.
    white : float, optional
        ``L_white``, the smallest luminance mapped to 1 (same units as ``rgb``).
        Default ``None``: the largest luminance in ``rgb`` (at least 1), the
        paper's choice, which makes the operator image-global.
    colourspace : str, optional
        Space whose luminance weights are used. Default ``"sRGB"`` (Rec. 709).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Display-linear RGB in [0, 1], float64. Black stays black.

    Raises
    ------
    ValueError
        If ``white`` is not finite and positive.
    """
    values = np.asarray(rgb, dtype=np.float64)
    lum = luminance(values, colourspace)
    if white is None:
        white = max(float(lum.max(initial=0.0)), 1.0)
    if not (np.isfinite(white) and white > 0.0):
        raise ValueError(f"reinhard white must be finite and positive, got {white!r}")
    # L / white**2 written as (L / white) / white so that 1e30-sized values stay finite.
    lum_out = lum * (1.0 + (lum / white) / white) / (1.0 + lum)
    safe = np.where(lum > 0.0, lum, 1.0)
    return fit_peak(values * (np.where(lum > 0.0, lum_out / safe, 0.0))[..., np.newaxis])


def fit_peak(rgb: ArrayLike) -> NDArray[np.float64]:
    """Divide each pixel whose largest channel exceeds 1 by that channel; others are returned unchanged.

    The hue-preserving way into [0, 1] for non-negative RGB: R:G:B is kept, only luminance is given up
    (a per-channel clamp would shift the hue towards the secondaries and white).

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Non-negative linear RGB.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        float64, largest channel at most 1.
    """
    values = np.asarray(rgb, dtype=np.float64)
    peak = values.max(axis=-1, keepdims=True)
    return np.where(peak > 1.0, values / np.maximum(peak, 1.0), values)


#: PBR Neutral: the highlight compression starts at ``0.8 - 0.04`` (after the
#: 0.04 toe offset) and desaturates towards white with strength 0.15.
PBR_NEUTRAL_START_COMPRESSION = 0.8 - 0.04
PBR_NEUTRAL_DESATURATION = 0.15


def tonemap_pbr_neutral(rgb: ArrayLike, *, colourspace: str | WorkingSpace = "sRGB") -> NDArray[np.float64]:
    """Khronos PBR Neutral tone mapping, as the specification's GLSL defines it.

    With ``x = min(r, g, b)``: subtract ``offset = x - 6.25 x**2`` if
    ``x < 0.08`` else ``0.04``; if the peak ``p = max(r, g, b)`` is below
    ``startCompression = 0.8 - 0.04`` stop there; otherwise scale the colour by
    ``p' / p`` with ``p' = 1 - d**2 / (p + d - startCompression)``,
    ``d = 1 - startCompression``, and mix it towards ``(p', p', p')`` by
    ``g = 1 - 1 / (0.15 (p - p') + 1)``. (Khronos "PBR Neutral" tone mapper,
    KhronosGroup/ToneMapping, reference implementation ``PBRNeutralToneMapping``.)

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Non-negative linear RGB (the specification uses linear Rec. 709 / sRGB
        primaries; the curve itself does not depend on them).
    colourspace : str, optional
        Accepted for a uniform operator signature; unused.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Display-linear RGB in [0, 1], float64.
    """
    del colourspace
    color = np.asarray(rgb, dtype=np.float64)
    x = color.min(axis=-1, keepdims=True)
    offset = np.where(x < 0.08, x - 6.25 * x * x, 0.04)
    color = color - offset
    peak = color.max(axis=-1, keepdims=True)
    start = PBR_NEUTRAL_START_COMPRESSION
    d = 1.0 - start
    new_peak = 1.0 - d * d / (np.maximum(peak, start) + d - start)
    compressed = color * (new_peak / np.where(peak > 0.0, peak, 1.0))
    g = 1.0 - 1.0 / (PBR_NEUTRAL_DESATURATION * (peak - new_peak) + 1.0)
    mixed = compressed * (1.0 - g) + new_peak * g
    return np.where(peak < start, color, mixed)


def _glsl_mat3(*columns: tuple[float, float, float]) -> NDArray[np.float64]:
    """Return the row-major matrix of a GLSL ``mat3(col0, col1, col2)``."""
    matrix = np.array(columns, dtype=np.float64).T
    matrix.setflags(write=False)
    return matrix


# three.js AgXToneMapping constants (GLSL column-major, transposed here so that
# ``matrix @ rgb`` does what ``mat3 * vec3`` does in the shader).
AGX_REC709_TO_REC2020 = _glsl_mat3(
    (0.6274, 0.0691, 0.0164), (0.3293, 0.9195, 0.0880), (0.0433, 0.0113, 0.8956)
)
AGX_REC2020_TO_REC709 = _glsl_mat3(
    (1.6605, -0.1246, -0.0182), (-0.5876, 1.1329, -0.1006), (-0.0728, -0.0083, 1.1187)
)
AGX_INSET = _glsl_mat3(
    (0.856627153315983, 0.137318972929847, 0.11189821299995),
    (0.0951212405381588, 0.761241990602591, 0.0767994186031903),
    (0.0482516061458583, 0.101439036467562, 0.811302368396859),
)
AGX_OUTSET = _glsl_mat3(
    (1.1271005818144368, -0.1413297634984383, -0.14132976349843826),
    (-0.11060664309660323, 1.157823702216272, -0.11060664309660294),
    (-0.016493938717834573, -0.016493938717834257, 1.2519364065950405),
)
#: log2 of the encoding range: log2(2**-10 * 0.18) and log2(2**6.5 * 0.18).
AGX_MIN_EV = -12.47393
AGX_MAX_EV = 4.026069


def _agx_contrast(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The 6th-order polynomial fit of AgX's default sigmoid, on [0, 1]."""
    x2 = x * x
    x4 = x2 * x2
    return (
        15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4
        - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232
    )


def _agx_rec709(rgb: NDArray[np.float64]) -> NDArray[np.float64]:
    """three.js ``AgXToneMapping`` on linear Rec. 709 (exposure already applied)."""
    v = rgb @ AGX_REC709_TO_REC2020.T
    v = v @ AGX_INSET.T
    v = np.log2(np.maximum(v, 1e-10))
    v = np.clip((v - AGX_MIN_EV) / (AGX_MAX_EV - AGX_MIN_EV), 0.0, 1.0)
    v = _agx_contrast(v)
    v = v @ AGX_OUTSET.T
    v = np.power(np.maximum(v, 0.0), 2.2)
    v = v @ AGX_REC2020_TO_REC709.T
    return np.clip(v, 0.0, 1.0)


def tonemap_agx(rgb: ArrayLike, *, colourspace: str | WorkingSpace = "sRGB") -> NDArray[np.float64]:
    """The AgX base transform, as three.js's ``AgXToneMapping``.

    Follows three.js ``src/renderers/shaders/ShaderChunk/tonemapping_pars_fragment.glsl.js``
    in the form with an explicit ``AgXOutsetMatrix`` and a final clamp (three.js
    added AgX in PR #27366, r160, after Filament's port of Blender's AgX): linear
    Rec. 709 to Rec. 2020 (BT.2407 matrix), the inset matrix, ``log2`` encoding
    between -12.47393 and 4.026069 EV, the 6th-order sigmoid polynomial, the
    outset matrix, a 2.2 power back to linear, Rec. 2020 to Rec. 709 and a
    clamp to [0, 1]. No look (the "base" transform).

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Non-negative linear RGB in ``colourspace``.
    colourspace : str, optional
        Space of ``rgb``. Default ``"sRGB"`` (three.js's linear sRGB, exact).
        Other spaces are converted to Rec. 709 first and back afterwards.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Display-linear RGB in ``colourspace``, float64, in [0, 1] for sRGB.
    """
    space = working_space(colourspace, key="colourspace")
    return RGB_to_RGB(_agx_rec709(RGB_to_RGB(rgb, space, "sRGB")), "sRGB", space)


def _colour_hdri_operator(
    suffix: str, takes_colourspace: bool
) -> Callable[..., NDArray[np.float64]]:
    """Wrap ``colour_hdri.tonemapping_operator_<suffix>`` as a tone curve.

    The wrapper calls the colour-hdri function unchanged, passing ``colourspace``
    where it takes one, and sets black pixels (all channels 0) to 0: the
    luminance-ratio operators compute ``0 / 0`` there. Where a finite picture
    still maps to NaN or infinite values (``logarithmic`` on a picture whose
    luminance is below ~1e-16 throughout: ``log10(1 + L)`` rounds to 0, and it
    divides 0 by 0), it raises `InputError` keyed ``display`` with the
    operator's name rather than pass them on.
    """
    name = suffix.lower().replace("_", "-")

    def operator(
        rgb: ArrayLike, *, colourspace: str | WorkingSpace = "sRGB", **params: float
    ) -> NDArray[np.float64]:
        function = getattr(colour_hdri(), f"tonemapping_operator_{suffix}")
        values = np.asarray(rgb, dtype=np.float64)
        if takes_colourspace:
            params["colourspace"] = working_space(colourspace, key="colourspace")
        with np.errstate(divide="ignore", invalid="ignore"):
            mapped = np.asarray(function(values, **params), dtype=np.float64)
        black = ~(values > 0.0).any(axis=-1, keepdims=True)
        mapped = np.where(black, 0.0, mapped)
        bad = ~np.isfinite(mapped).all(axis=-1)
        if bad.any() and np.isfinite(values).all():
            raise InputError(f"colour-hdri's operator gives NaN or infinite values at {int(bad.sum())} of "
                             f"{bad.size} pixels of this finite picture (a division 0 / 0 or by 0 in its formula, "
                             "e.g. a luminance too small for its logarithm)", key="display", value=name)
        return mapped

    operator.__name__ = f"tonemap_{suffix}"
    operator.__doc__ = (
        f"colour-hdri ``tonemapping_operator_{suffix}`` on (..., 3) linear RGB; "
        "keyword parameters are passed through, black stays black."
    )
    return operator


@dataclass(frozen=True)
class ToneMap:
    """A registered tone curve.

    Attributes
    ----------
    function : callable
        ``function(rgb, *, colourspace="sRGB", **params)`` -> (..., 3) display-linear RGB.
    description : str
        One line for a listing.
    hue_preserving : bool
        Whether every pixel's R:G:B ratio is kept (a luminance scale), so that
        the curve shows overexposure without clamping's hue shift. The display
        brings such a curve's output into [0, 1] with :func:`fit_peak`, not with
        a per-channel clamp.
    """

    function: Callable[..., NDArray[np.float64]]
    description: str
    hue_preserving: bool


#: colour-hdri's operators that map each channel on its own: ``tonemapping_operator_<suffix>`` → one line. The
#: registry name of each is its suffix in lower case, ``-`` for ``_``.
_COLOUR_HDRI_PER_CHANNEL = {
    "Reinhard2004": "colour-hdri Reinhard and Devlin 2004 photoreceptor model, per channel, image-global",
    "filmic": "colour-hdri filmic curve (Hable 2010, Uncharted 2), per channel",
    "simple": "colour-hdri x / (1 + x) per channel",
}

#: colour-hdri's operators that scale RGB by a ratio of luminances (hue-preserving), as above.
_COLOUR_HDRI_LUMINANCE = {
    "Schlick1994": "colour-hdri Schlick 1994 rational mapping of luminance, image-global",
    "Tumblin1999": "colour-hdri Tumblin, Hodgins and Guenter 1999 brightness-preserving mapping, image-global",
    "normalisation": "colour-hdri division by the image's maximum luminance",
    "logarithmic": "colour-hdri logarithmic mapping of luminance, image-global",
    "exponential": "colour-hdri exponential mapping of luminance about its log-average",
    "logarithmic_mapping": "colour-hdri Schlick 1994 logarithmic mapping, image-global",
    "exponentiation_mapping": "colour-hdri Schlick 1994 exponentiation mapping, image-global",
}

#: The colour-hdri operators without a ``colourspace`` argument.
_COLOUR_HDRI_WITHOUT_SPACE = frozenset({"filmic", "simple"})


def _colour_hdri_tonemaps() -> dict[str, ToneMap]:
    """The registry entries of the colour-hdri operators, per-channel ones first."""
    return {
        suffix.lower().replace("_", "-"): ToneMap(
            _colour_hdri_operator(suffix, suffix not in _COLOUR_HDRI_WITHOUT_SPACE), description,
            suffix in _COLOUR_HDRI_LUMINANCE)
        for suffix, description in (_COLOUR_HDRI_PER_CHANNEL | _COLOUR_HDRI_LUMINANCE).items()
    }


#: Tone curves by name.
TONEMAPS: dict[str, ToneMap] = {
    "reinhard": ToneMap(
        tonemap_reinhard,
        "Reinhard 2002 on luminance with a white point (default: the image's brightest), hue-preserving",
        True,
    ),
    "pbr-neutral": ToneMap(
        tonemap_pbr_neutral,
        "Khronos PBR Neutral: base colours kept up to 0.76, highlights compressed towards white",
        False,
    ),
    "agx": ToneMap(
        tonemap_agx,
        "AgX base transform (three.js AgXToneMapping: Rec.2020 inset, log2 sigmoid, outset)",
        False,
    ),
    **_colour_hdri_tonemaps(),
}


def tonemap(
    rgb: ArrayLike, method: str = "reinhard", *, colourspace: str | WorkingSpace = "sRGB", **params: object
) -> NDArray[np.float64]:
    """Apply the tone curve registered under ``method`` in :data:`TONEMAPS`.

    Parameters
    ----------
    rgb : array_like, shape (..., 3)
        Non-negative linear RGB in ``colourspace``.
    method : str, optional
        A key of :data:`TONEMAPS`. Default ``"reinhard"``.
    colourspace : str or phonglab.spaces.WorkingSpace, optional
        The space of ``rgb`` (see :func:`phonglab.spaces.working_space`). Default ``"sRGB"``.
    **params
        Passed to the operator (for example ``white`` for ``reinhard``).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        Display-linear RGB, float64.

    Raises
    ------
    phonglab.errors.InputError
        If ``method`` is not registered (key ``method``); the reason lists the registered names.
    """
    entry = TONEMAPS[choose(method, TONEMAPS, "tone curve", key="method")]
    return entry.function(rgb, colourspace=colourspace, **params)

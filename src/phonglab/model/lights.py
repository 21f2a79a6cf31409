"""Light sources of the slides and their OpenGL (``glLightfv``) form.

Every light carries the three intensities of the slides, I_a (ambient), I_d (diffuse) and I_s (specular), as
linear RGB triples where 1.0 is the slides' unit intensity. Angles are in degrees; the spot cut-off is the
cone's half-angle δ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Union

from .._validate import as_direction, as_nonnegative, as_scalar, as_triple

__all__ = [
    "AmbientLight",
    "DirectionalLight",
    "PointLight",
    "SpotLight",
    "Light",
    "light_from_gl",
    "gl_spot_factor",
    "GL_SPOT_EXPONENT_MAX",
    "NO_CUTOFF",
]

GL_SPOT_EXPONENT_MAX = 128.0
"""Largest spot exponent ``glLightf(GL_SPOT_EXPONENT)`` accepts."""

NO_CUTOFF = 180.0
"""The cut-off value meaning "no cone" (GL's default ``GL_SPOT_CUTOFF``)."""

_BLACK = (0.0, 0.0, 0.0)
_WHITE = (1.0, 1.0, 1.0)


def _check_attenuation(value: object, owner: str) -> tuple[float, float, float]:
    k_c, k_l, k_q = as_triple(value, f"{owner}.attenuation")
    for symbol, k in (("k_c", k_c), ("k_l", k_l), ("k_q", k_q)):
        if k < 0.0:
            raise ValueError(f"{owner}.attenuation: {symbol} must be >= 0, got {value!r}")
    if k_c == 0.0 and k_l == 0.0 and k_q == 0.0:
        raise ValueError(f"{owner}.attenuation: k_c + k_l d + k_q d^2 is zero everywhere, got {value!r}")
    return (k_c, k_l, k_q)


def _check_cutoff(value: object, name: str) -> float:
    cutoff = as_scalar(value, name)
    if not (0.0 <= cutoff <= 90.0 or cutoff == NO_CUTOFF):
        raise ValueError(f"{name}: must be in [0, 90] or 180, got {value!r}")
    return cutoff


def _check_intensities(light: object, owner: str) -> None:
    for name in ("ambient", "diffuse", "specular"):
        object.__setattr__(light, name, as_triple(getattr(light, name), f"{owner}.{name}"))


class _Replaceable:
    def replace(self, **changes: object):
        """Return a copy with ``changes`` applied (validated again)."""
        return replace(self, **changes)


@dataclass(frozen=True)
class AmbientLight(_Replaceable):
    """Light arriving equally from everywhere: contributes R_a · I_a, with no position or attenuation.

    Parameters
    ----------
    colour
        Ambient intensity I_a, linear RGB.
    """

    colour: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "colour", as_triple(self.colour, "AmbientLight.colour"))


@dataclass(frozen=True)
class DirectionalLight(_Replaceable):
    """A light at infinity: parallel rays, no attenuation.

    Parameters
    ----------
    direction
        The direction the light *travels* (world units, any non-zero length; stored normalised). The unit
        vector towards the light, d of the slides, is its negation.
    ambient, diffuse, specular
        I_a, I_d, I_s, linear RGB.
    """

    direction: tuple[float, float, float]
    ambient: tuple[float, float, float] = _BLACK
    diffuse: tuple[float, float, float] = _WHITE
    specular: tuple[float, float, float] = _WHITE

    def __post_init__(self) -> None:
        object.__setattr__(self, "direction", as_direction(self.direction, "DirectionalLight.direction"))
        _check_intensities(self, "DirectionalLight")


@dataclass(frozen=True)
class PointLight(_Replaceable):
    """A light at a point, attenuated by 1 / (k_c + k_l‖p−l‖ + k_q‖p−l‖²).

    Parameters
    ----------
    position
        Light position l, world units.
    ambient, diffuse, specular
        I_a, I_d, I_s at unit attenuation, linear RGB.
    attenuation
        (k_c, k_l, k_q): constant, linear (per world unit) and quadratic (per world unit²) coefficients,
        each ≥ 0 and not all zero.
    """

    position: tuple[float, float, float]
    ambient: tuple[float, float, float] = _BLACK
    diffuse: tuple[float, float, float] = _WHITE
    specular: tuple[float, float, float] = _WHITE
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", as_triple(self.position, "PointLight.position"))
        _check_intensities(self, "PointLight")
        object.__setattr__(self, "attenuation", _check_attenuation(self.attenuation, "PointLight"))


@dataclass(frozen=True)
class SpotLight(_Replaceable):
    """A point light restricted to a cone, with the spot factor (s·(p−l)/‖p−l‖)^τ inside it.

    Parameters
    ----------
    position
        Light position l, world units.
    direction
        Spot axis s, the direction the light points (any non-zero length; stored normalised).
    cutoff
        Cone half-angle δ in degrees, in [0, 90], or 180 for no cone (then the spot factor is 1).
    exponent
        Spot exponent τ ≥ 0 (OpenGL accepts at most 128, enforced by ``LightModel.opengl()``).
    attenuation
        (k_c, k_l, k_q), as for `PointLight`.
    ambient, diffuse, specular
        I_a, I_d, I_s, linear RGB.
    """

    position: tuple[float, float, float]
    direction: tuple[float, float, float] = (0.0, 0.0, -1.0)
    cutoff: float = 45.0
    exponent: float = 0.0
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)
    ambient: tuple[float, float, float] = _BLACK
    diffuse: tuple[float, float, float] = _WHITE
    specular: tuple[float, float, float] = _WHITE

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", as_triple(self.position, "SpotLight.position"))
        object.__setattr__(self, "direction", as_direction(self.direction, "SpotLight.direction"))
        object.__setattr__(self, "cutoff", _check_cutoff(self.cutoff, "SpotLight.cutoff"))
        object.__setattr__(self, "exponent", as_nonnegative(self.exponent, "SpotLight.exponent"))
        object.__setattr__(self, "attenuation", _check_attenuation(self.attenuation, "SpotLight"))
        _check_intensities(self, "SpotLight")

    @property
    def cos_cutoff(self) -> float:
        """cos δ; -1 for the 180° "no cone" value."""
        return -1.0 if self.cutoff == NO_CUTOFF else math.cos(math.radians(self.cutoff))


Light = Union[AmbientLight, DirectionalLight, PointLight, SpotLight]


def _gl_range(value: float, name: str, low: float, high: float) -> float:
    number = as_scalar(value, name)
    if not low <= number <= high:
        raise ValueError(f"{name}: must be in [{low:g}, {high:g}] (GL_INVALID_VALUE), got {value!r}")
    return number


def light_from_gl(
    position: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 0.0),
    spot_direction: tuple[float, float, float] = (0.0, 0.0, -1.0),
    spot_exponent: float = 0.0,
    spot_cutoff: float = NO_CUTOFF,
    constant_attenuation: float = 1.0,
    linear_attenuation: float = 0.0,
    quadratic_attenuation: float = 0.0,
    ambient: tuple[float, float, float] = _BLACK,
    diffuse: tuple[float, float, float] | None = None,
    specular: tuple[float, float, float] | None = None,
    index: int = 0,
) -> DirectionalLight | PointLight | SpotLight:
    """Build the light that ``glLightfv(GL_LIGHTi, …)`` with these parameters describes.

    Defaults are OpenGL's: position (0, 0, 1, 0), spot direction (0, 0, −1), exponent 0, cut-off 180,
    attenuation (1, 0, 0), ambient black; diffuse and specular white for ``GL_LIGHT0`` (``index=0``) and black
    for the other lights. Positions are taken as given, i.e. already in the frame the shading happens in
    (GL transforms them by the modelview matrix at the time of the call).

    Parameters
    ----------
    position
        Homogeneous (x, y, z, w). w = 0: a directional light and (x, y, z) points *towards* the light;
        otherwise a positional light at (x, y, z) / w.
    spot_direction, spot_exponent, spot_cutoff
        ``GL_SPOT_DIRECTION``, ``GL_SPOT_EXPONENT`` (in [0, 128]) and ``GL_SPOT_CUTOFF`` (degrees, in
        [0, 90] or 180).
    constant_attenuation, linear_attenuation, quadratic_attenuation
        k_c, k_l, k_q (each ≥ 0). Ignored by GL for w = 0 lights (attenuation 1).
    ambient, diffuse, specular
        ``GL_AMBIENT``, ``GL_DIFFUSE``, ``GL_SPECULAR`` (RGB; alpha is not modelled).
    index
        The light number i of ``GL_LIGHTi`` (≥ 0), which only selects the diffuse/specular defaults.

    Returns
    -------
    DirectionalLight | PointLight | SpotLight
        A `DirectionalLight` for w = 0; a `PointLight` for w ≠ 0 and cut-off 180; a `SpotLight` otherwise.

    Notes
    -----
    For a w = 0 light with a cut-off other than 180, OpenGL 2.1 §2.14.1 still applies the spot factor with
    P_pli V = −(x, y, z)/‖(x, y, z)‖: the same at every point. It is folded into the returned light's
    intensities (0 outside the cone, (−d·s)^τ inside).
    """
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise ValueError(f"index: must be an integer >= 0, got {index!r}")
    default = _WHITE if index == 0 else _BLACK
    diffuse = default if diffuse is None else diffuse
    specular = default if specular is None else specular
    x, y, z, w = _homogeneous(position)
    exponent = _gl_range(spot_exponent, "spot_exponent", 0.0, GL_SPOT_EXPONENT_MAX)
    cutoff = _check_cutoff(spot_cutoff, "spot_cutoff")
    attenuation = tuple(
        as_nonnegative(k, name)
        for k, name in (
            (constant_attenuation, "constant_attenuation"),
            (linear_attenuation, "linear_attenuation"),
            (quadratic_attenuation, "quadratic_attenuation"),
        )
    )
    if w == 0.0:
        towards = as_direction((x, y, z), "position")
        factor = gl_spot_factor(position, spot_direction, cutoff, exponent)
        scale = lambda c: tuple(factor * v for v in as_triple(c, "colour"))  # noqa: E731
        return DirectionalLight(
            direction=tuple(-c for c in towards),
            ambient=scale(ambient),
            diffuse=scale(diffuse),
            specular=scale(specular),
        )
    where = (x / w, y / w, z / w)
    if cutoff == NO_CUTOFF:
        return PointLight(where, ambient, diffuse, specular, attenuation)
    return SpotLight(where, spot_direction, cutoff, exponent, attenuation, ambient, diffuse, specular)


def _homogeneous(position: object) -> tuple[float, float, float, float]:
    try:
        values = tuple(position)  # type: ignore[arg-type]
    except TypeError:
        raise TypeError(f"position: expected (x, y, z, w), got {position!r}") from None
    if len(values) != 4:
        raise TypeError(f"position: expected (x, y, z, w), got {position!r}")
    return tuple(as_scalar(v, "position") for v in values)  # type: ignore[return-value]


def gl_spot_factor(position, spot_direction, spot_cutoff: float, spot_exponent: float) -> float:
    """The factor `light_from_gl` folds into the colours of a w = 0 light: GL 2.1's spot factor with
    P_pli V = −(x, y, z), the same at every point (1 for a positional light or cut-off 180, whose spot is
    evaluated per sample)."""
    x, y, z, w = _homogeneous(position)
    if w != 0.0 or spot_cutoff == NO_CUTOFF:
        return 1.0
    towards = as_direction((x, y, z), "position")
    s = as_direction(spot_direction, "spot_direction")
    cosine = -sum(a * b for a, b in zip(towards, s))
    if cosine < math.cos(math.radians(spot_cutoff)):
        return 0.0
    return max(cosine, 0.0) ** spot_exponent

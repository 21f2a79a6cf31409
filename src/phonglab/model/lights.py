"""Light sources of the slides and their OpenGL (``glLightfv``) form.

Every light carries the three intensities of the slides, I_a (ambient), I_d (diffuse) and I_s (specular), as
linear RGB triples where 1.0 is the slides' unit intensity. Angles are in degrees; the spot cut-off is the
cone's half-angle δ.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Self

from .._validate import as_direction, as_integer, as_nonnegative, as_scalar, as_triple
from ..errors import InputError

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
    "gl_range_error",
]

GL_SPOT_EXPONENT_MAX = 128.0
"""Largest spot exponent ``glLightf(GL_SPOT_EXPONENT)`` accepts."""

NO_CUTOFF = 180.0
"""The cut-off value meaning "no cone" (GL's default ``GL_SPOT_CUTOFF``)."""

_BLACK = (0.0, 0.0, 0.0)
_WHITE = (1.0, 1.0, 1.0)


def gl_range_error(key: str, value: object, maximum: float) -> InputError:
    """The error OpenGL's ``GL_INVALID_VALUE`` stands for: ``key`` outside [0, ``maximum``]."""
    return InputError(f"must be in [0, {maximum:g}] for OpenGL (GL_INVALID_VALUE)", key=key, value=value)


def _check_attenuation(value: object) -> tuple[float, float, float]:
    k_c, k_l, k_q = as_triple(value, "attenuation")
    for symbol, k in (("k_c", k_c), ("k_l", k_l), ("k_q", k_q)):
        if k < 0.0:
            raise InputError(f"{symbol} must be >= 0", key="attenuation", value=value)
    if k_c == 0.0 and k_l == 0.0 and k_q == 0.0:
        raise InputError("k_c + k_l d + k_q d^2 is zero everywhere", key="attenuation", value=value)
    return (k_c, k_l, k_q)


def _check_cutoff(value: object, name: str) -> float:
    cutoff = as_scalar(value, name)
    if not (0.0 <= cutoff <= 90.0 or cutoff == NO_CUTOFF):
        raise InputError("must be in [0, 90] or 180", key=name, value=value)
    return cutoff


def _check_intensities(light: object) -> None:
    for name in ("ambient", "diffuse", "specular"):
        object.__setattr__(light, name, as_triple(getattr(light, name), name))


class _Replaceable:
    def replace(self, **changes: object) -> Self:
        """Return a copy with ``changes`` applied (validated again)."""
        return replace(self, **changes)  # type: ignore[type-var]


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
        object.__setattr__(self, "colour", as_triple(self.colour, "colour"))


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
        object.__setattr__(self, "direction", as_direction(self.direction, "direction"))
        _check_intensities(self)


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
        object.__setattr__(self, "position", as_triple(self.position, "position"))
        _check_intensities(self)
        object.__setattr__(self, "attenuation", _check_attenuation(self.attenuation))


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
        Cone half-angle δ in degrees, in [0, 90], or 180 for no cone (then the spot factor is 1): the range
        ``glLightf(GL_SPOT_CUTOFF)`` accepts, so it holds under every light model.
    exponent
        Spot exponent τ ≥ 0 (OpenGL accepts at most 128, which `LightModel.check_light` enforces under
        ``gl_limits``).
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
        object.__setattr__(self, "position", as_triple(self.position, "position"))
        object.__setattr__(self, "direction", as_direction(self.direction, "direction"))
        object.__setattr__(self, "cutoff", _check_cutoff(self.cutoff, "cutoff"))
        object.__setattr__(self, "exponent", as_nonnegative(self.exponent, "exponent"))
        object.__setattr__(self, "attenuation", _check_attenuation(self.attenuation))
        _check_intensities(self)

    @property
    def cos_cutoff(self) -> float:
        """The cosine of δ; -1 for the 180° "no cone" value."""
        return -1.0 if self.cutoff == NO_CUTOFF else math.cos(math.radians(self.cutoff))


Light = AmbientLight | DirectionalLight | PointLight | SpotLight


def _gl_range(value: object, name: str, maximum: float) -> float:
    number = as_scalar(value, name)
    if not 0.0 <= number <= maximum:
        raise gl_range_error(name, value, maximum)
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
    default = _WHITE if as_integer(index, "index", minimum=0) == 0 else _BLACK
    colours = {"ambient": ambient, "diffuse": default if diffuse is None else diffuse,
               "specular": default if specular is None else specular}
    x, y, z, w = _homogeneous(position)
    exponent = _gl_range(spot_exponent, "spot_exponent", GL_SPOT_EXPONENT_MAX)
    cutoff = _check_cutoff(spot_cutoff, "spot_cutoff")
    attenuation = (
        as_nonnegative(constant_attenuation, "constant_attenuation"),
        as_nonnegative(linear_attenuation, "linear_attenuation"),
        as_nonnegative(quadratic_attenuation, "quadratic_attenuation"),
    )
    if w == 0.0:
        tx, ty, tz = as_direction((x, y, z), "position")
        factor = gl_spot_factor(position, spot_direction, cutoff, exponent)
        scaled = {name: _scaled(as_triple(colour, name), factor) for name, colour in colours.items()}
        return DirectionalLight(direction=(-tx, -ty, -tz), **scaled)
    where = (x / w, y / w, z / w)
    ambient, diffuse, specular = colours["ambient"], colours["diffuse"], colours["specular"]
    if cutoff == NO_CUTOFF:
        return PointLight(where, ambient, diffuse, specular, attenuation)
    return SpotLight(where, spot_direction, cutoff, exponent, attenuation, ambient, diffuse, specular)


def _scaled(colour: tuple[float, float, float], factor: float) -> tuple[float, float, float]:
    return (factor * colour[0], factor * colour[1], factor * colour[2])


def _homogeneous(position: object) -> tuple[float, float, float, float]:
    if isinstance(position, (str, bytes)) or not isinstance(position, Iterable):
        raise InputError("expected (x, y, z, w)", key="position", value=position)
    values = tuple(position)
    if len(values) != 4:
        raise InputError("expected (x, y, z, w)", key="position", value=position)
    x, y, z, w = (as_scalar(v, "position") for v in values)
    return (x, y, z, w)


def gl_spot_factor(position: object, spot_direction: object, spot_cutoff: float, spot_exponent: float) -> float:
    """Return the factor `light_from_gl` folds into the colours of a w = 0 light.

    That is GL 2.1's spot factor with P_pli V = −(x, y, z), the same at every point; 1 for a positional light
    or cut-off 180, whose spot is evaluated per sample. Arguments as for `light_from_gl`.
    """
    x, y, z, w = _homogeneous(position)
    if w != 0.0 or spot_cutoff == NO_CUTOFF:
        return 1.0
    towards = as_direction((x, y, z), "position")
    s = as_direction(spot_direction, "spot_direction")
    cosine = -sum(a * b for a, b in zip(towards, s, strict=True))
    if cosine < math.cos(math.radians(spot_cutoff)):
        return 0.0
    return float(max(cosine, 0.0) ** spot_exponent)

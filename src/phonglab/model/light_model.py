"""The light model: which variant of the Phong equation is evaluated, its two presets and OpenGL's limits."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace

from .._validate import as_choice, as_flag, as_triple
from ..errors import InputError
from .lights import GL_SPOT_EXPONENT_MAX, SpotLight, gl_range_error
from .materials import GL_SHININESS_MAX, Material

__all__ = ["LIGHT_MODEL_PRESETS", "LightModel"]

SPECULAR_MODELS = ("phong", "blinn")
CLAMP_MODES = ("none", "final")


@dataclass(frozen=True)
class LightModel:
    """Global lighting settings (``glLightModel*`` plus the slides' choices).

    Parameters
    ----------
    global_ambient
        Global ambient intensity, linear RGB; contributes global_ambient × R_a at every sample
        (``GL_LIGHT_MODEL_AMBIENT``).
    specular
        ``"phong"``: (r·v)^σ with r the reflection of d about n (the slides). ``"blinn"``: (n·ĥ)^σ with
        h = d + v (OpenGL).
    local_viewer
        True: v is the unit vector from the sample to the eye position. False: v is the constant
        ``view_direction`` given to `shade` (``GL_LIGHT_MODEL_LOCAL_VIEWER``).
    two_sided
        True: back-facing samples are lit with the back material and −n (``GL_LIGHT_MODEL_TWO_SIDE``).
    separate_specular
        True: the specular sum is kept apart from the rest and each is clamped on its own before they are
        added (``GL_SEPARATE_SPECULAR_COLOR``). Only changes the result when clamping.
    clamp
        ``"none"``: scene-linear HDR output. ``"final"``: the colour is clamped to [0, 1], as OpenGL does.
    gl_limits
        True: shininess above `GL_SHININESS_MAX` and spot exponents above `GL_SPOT_EXPONENT_MAX` are errors
        (`check_material`, `check_light`), as ``glMaterialf``/``glLightf`` raise ``GL_INVALID_VALUE``. The
        spot cut-off's GL range ([0, 90] or 180) is `SpotLight`'s own, under every model.

    Raises
    ------
    InputError
        Keyed by the parameter name (``"two_sided"``) for a value of the wrong type or outside its range.
    """

    global_ambient: tuple[float, float, float] = (0.0, 0.0, 0.0)
    specular: str = "phong"
    local_viewer: bool = True
    two_sided: bool = False
    separate_specular: bool = False
    clamp: str = "none"
    gl_limits: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "global_ambient", as_triple(self.global_ambient, "global_ambient"))
        object.__setattr__(self, "specular", as_choice(self.specular, "specular", SPECULAR_MODELS))
        object.__setattr__(self, "clamp", as_choice(self.clamp, "clamp", CLAMP_MODES))
        for name in ("local_viewer", "two_sided", "separate_specular", "gl_limits"):
            as_flag(getattr(self, name), name)

    @classmethod
    def slides(cls, **changes: object) -> LightModel:
        """Return the slide model exactly, with ``changes`` applied.

        Phong reflection vector, viewer at the eye position, no clamp (HDR), no global ambient unless given.
        """
        return replace(cls(), **changes)  # type: ignore[arg-type]

    @classmethod
    def opengl(cls, **changes: object) -> LightModel:
        """Return OpenGL 2.1 fixed-function lighting (§2.14.1) with GL's defaults, with ``changes`` applied.

        Blinn half vector, infinite viewer, one-sided, single colour, global ambient 0.2, final clamp to
        [0, 1], GL parameter limits.
        """
        preset = cls(
            global_ambient=(0.2, 0.2, 0.2),
            specular="blinn",
            local_viewer=False,
            two_sided=False,
            separate_specular=False,
            clamp="final",
            gl_limits=True,
        )
        return replace(preset, **changes)  # type: ignore[arg-type]

    def replace(self, **changes: object) -> LightModel:
        """Return a copy with ``changes`` applied (validated again)."""
        return replace(self, **changes)  # type: ignore[arg-type]

    def check_material(self, material: Material) -> None:
        """Check ``material`` against OpenGL's limits where ``gl_limits`` is set.

        Raises
        ------
        InputError
            With ``key="shininess"``, for a shininess above `GL_SHININESS_MAX`.
        """
        if self.gl_limits and material.shininess > GL_SHININESS_MAX:
            raise gl_range_error("shininess", material.shininess, GL_SHININESS_MAX)

    def check_light(self, light: object) -> None:
        """Check ``light`` against OpenGL's limits where ``gl_limits`` is set.

        Raises
        ------
        InputError
            With ``key="exponent"``, for a `SpotLight` whose exponent is above `GL_SPOT_EXPONENT_MAX`.
        """
        if self.gl_limits and isinstance(light, SpotLight) and light.exponent > GL_SPOT_EXPONENT_MAX:
            raise gl_range_error("exponent", light.exponent, GL_SPOT_EXPONENT_MAX)

    def check_limits(self, materials: Iterable[Material], lights: Iterable[object]) -> None:
        """Apply `check_material` and `check_light` to every one of ``materials`` and ``lights``.

        Raises
        ------
        InputError
            Keyed ``materials[i].shininess`` or ``lights[i].exponent``.
        """
        for index, material in enumerate(materials):
            try:
                self.check_material(material)
            except InputError as error:
                raise error.within(f"materials[{index}]") from None
        for index, light in enumerate(lights):
            try:
                self.check_light(light)
            except InputError as error:
                raise error.within(f"lights[{index}]") from None

    @property
    def flags(self) -> dict[str, object]:
        """The settings as a plain dict (for provenance metadata)."""
        return {
            "global_ambient": list(self.global_ambient),
            "specular": self.specular,
            "local_viewer": self.local_viewer,
            "two_sided": self.two_sided,
            "separate_specular": self.separate_specular,
            "clamp": self.clamp,
            "gl_limits": self.gl_limits,
        }


LIGHT_MODEL_PRESETS: dict[str, Callable[..., LightModel]] = {"slides": LightModel.slides, "opengl": LightModel.opengl}
"""The presets by name (a scene's ``render.model``); each takes the changes to apply as keyword arguments."""

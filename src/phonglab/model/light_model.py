"""The light model: which variant of the Phong equation is evaluated, and its two presets."""

from __future__ import annotations

from dataclasses import dataclass, replace

from .._validate import as_choice, as_flag, as_triple

__all__ = ["LightModel"]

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
        True: shininess and spot exponents above 128 raise ``ValueError`` when shading, as
        ``glMaterialf``/``glLightf`` raise ``GL_INVALID_VALUE``.
    """

    global_ambient: tuple[float, float, float] = (0.0, 0.0, 0.0)
    specular: str = "phong"
    local_viewer: bool = True
    two_sided: bool = False
    separate_specular: bool = False
    clamp: str = "none"
    gl_limits: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "global_ambient", as_triple(self.global_ambient, "LightModel.global_ambient"))
        as_choice(self.specular, "LightModel.specular", SPECULAR_MODELS)
        as_choice(self.clamp, "LightModel.clamp", CLAMP_MODES)
        for name in ("local_viewer", "two_sided", "separate_specular", "gl_limits"):
            as_flag(getattr(self, name), f"LightModel.{name}")

    @classmethod
    def slides(cls, **changes: object) -> "LightModel":
        """The slide model exactly: Phong reflection vector, viewer at the eye position, no clamp (HDR),
        no global ambient unless given."""
        return replace(cls(), **changes)

    @classmethod
    def opengl(cls, **changes: object) -> "LightModel":
        """OpenGL 2.1 fixed-function lighting (§2.14.1) with GL's defaults: Blinn half vector, infinite
        viewer, one-sided, single colour, global ambient 0.2, final clamp to [0, 1], GL parameter limits."""
        preset = cls(
            global_ambient=(0.2, 0.2, 0.2),
            specular="blinn",
            local_viewer=False,
            two_sided=False,
            separate_specular=False,
            clamp="final",
            gl_limits=True,
        )
        return replace(preset, **changes)

    def replace(self, **changes: object) -> "LightModel":
        """Return a copy with ``changes`` applied (validated again)."""
        return replace(self, **changes)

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

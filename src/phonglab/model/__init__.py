"""The Phong model's value objects: lights, materials and the global light model (presets, GL limits)."""

from .light_model import LIGHT_MODEL_PRESETS, LightModel
from .lights import (
    GL_SPOT_EXPONENT_MAX,
    NO_CUTOFF,
    AmbientLight,
    DirectionalLight,
    Light,
    PointLight,
    SpotLight,
    gl_spot_factor,
    light_from_gl,
)
from .materials import GL_MATERIALS, GL_SHININESS_MAX, Material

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
    "Material",
    "GL_SHININESS_MAX",
    "GL_MATERIALS",
    "LightModel",
    "LIGHT_MODEL_PRESETS",
]

"""The Phong model's value objects: lights, materials and the global light model (presets, GL limits)."""

from .lights import (
    AmbientLight,
    DirectionalLight,
    PointLight,
    SpotLight,
    Light,
    light_from_gl,
    gl_spot_factor,
    GL_SPOT_EXPONENT_MAX,
    NO_CUTOFF,
)
from .materials import Material, GL_SHININESS_MAX, GL_MATERIALS
from .light_model import LightModel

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
]

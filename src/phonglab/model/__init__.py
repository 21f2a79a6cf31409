"""The Phong model's value objects: lights, materials and the global light model (presets, GL limits)."""

from . import light_model as _light_model
from . import lights as _lights
from . import materials as _materials
from .light_model import *  # noqa: F403
from .lights import *  # noqa: F403
from .materials import *  # noqa: F403

__all__ = [*_lights.__all__, *_materials.__all__, *_light_model.__all__]

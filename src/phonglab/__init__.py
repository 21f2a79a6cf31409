"""phonglab: the Phong illumination model of the slides and of OpenGL's fixed-function pipeline, in linear light."""

from importlib.metadata import PackageNotFoundError, version

from .lights import AmbientLight, DirectionalLight, Light, PointLight, SpotLight, light_from_gl
from .materials import Material
from .model import LightModel
from .shading import AOV_NAMES, ShadingWeights, shade

try:
    __version__ = version("phonglab")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = [
    "AmbientLight",
    "DirectionalLight",
    "PointLight",
    "SpotLight",
    "Light",
    "light_from_gl",
    "Material",
    "LightModel",
    "shade",
    "ShadingWeights",
    "AOV_NAMES",
    "__version__",
]

"""phonglab: the Phong illumination model of the slides and of OpenGL's fixed-function pipeline, in linear light.

Every public name loads on first use (PEP 562): the value objects (lights, materials, the light model:
everything `phonglab.model` exports) with numpy, `shade` and the other shading names with the compiled kernel
(numba), the scene, camera and object types and `write_outputs` with their modules. So ``import phonglab``
(and ``phonglab --version``) imports neither numpy nor anything after it.
"""

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # what the names below resolve to, for type checkers
    from .geometry import Box, OrthographicCamera, PerspectiveCamera, Plane, Sphere, Transform, load_mesh  # noqa: F401
    from .model.light_model import *  # noqa: F403  (from the modules: a type checker follows one level of * only)
    from .model.lights import *  # noqa: F403
    from .model.materials import *  # noqa: F403
    from .output import write_outputs  # noqa: F401
    from .render import RenderResult  # noqa: F401
    from .scene import OutputSettings, RenderSettings, Scene, load_scene, scene_from_dict  # noqa: F401
    from .shading import AOV_NAMES, ShadingWeights, shade  # noqa: F401

from ._version import __version__ as __version__

_LAZY = {"shade": "shading", "ShadingWeights": "shading", "AOV_NAMES": "shading",
         **dict.fromkeys(("Scene", "RenderSettings", "OutputSettings", "load_scene", "scene_from_dict"), "scene"),
         **dict.fromkeys(("PerspectiveCamera", "OrthographicCamera", "Sphere", "Plane", "Box", "Transform",
                          "load_mesh"), "geometry"),
         "RenderResult": "render", "write_outputs": "output"}
"""Public names not in `phonglab.model` → the subpackage each is loaded from on first access. (The renderer
keeps its module's name, so ``from phonglab.render import render``: an attribute ``phonglab.render`` is the
module once anything imports it.)"""


def _public() -> list[str]:
    """``__all__``: `phonglab.model`'s names, the shading names and ``__version__``."""
    return [*import_module(".model", __name__).__all__, *_LAZY, "__version__"]


def __getattr__(name: str) -> Any:
    """Load a public name on first use (PEP 562); ``__all__`` too (``from phonglab import *``)."""
    if name == "__all__":
        value: Any = _public()
    elif name in _LAZY:
        value = getattr(import_module(f".{_LAZY[name]}", __name__), name)
    elif not name.startswith("_") and name in (model := import_module(".model", __name__)).__all__:
        value = getattr(model, name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_public()))

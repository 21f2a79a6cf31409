"""Scenes: what a scene file becomes and how.

`types`: the value objects; `schema`: the file format and its defaults; `colours`: colour values (triples and
spectra); `load`: the loader; `dump`: a scene written back (`Scene.to_dict`, `Scene.to_toml`).
"""

from ..errors import SceneError
from .colours import SOURCES, SpectrumSpec, parse_colour, resolve_colour
from .load import DEFAULT_SCENE, load_scene, scene_from_dict, scene_from_toml
from .schema import SCHEMA, json_schema
from .types import OutputSettings, RenderSettings, Scene, SpectralScene

__all__ = [
    "DEFAULT_SCENE",
    "SCHEMA",
    "SOURCES",
    "OutputSettings",
    "RenderSettings",
    "Scene",
    "SceneError",
    "SpectralScene",
    "SpectrumSpec",
    "json_schema",
    "load_scene",
    "parse_colour",
    "resolve_colour",
    "scene_from_dict",
    "scene_from_toml",
]

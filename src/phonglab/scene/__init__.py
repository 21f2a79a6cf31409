"""Scenes: the value objects a scene file becomes, its schema and the loader."""

from .load import (
    SceneError,
    Scene,
    RenderSettings,
    OutputSettings,
    load_scene,
    scene_from_dict,
    json_schema,
    SCHEMA,
    DEFAULT_SCENE,
)
from .colours import SpectrumSpec, parse_colour, resolve_colour, SOURCES

__all__ = [
    "SceneError",
    "Scene",
    "RenderSettings",
    "OutputSettings",
    "load_scene",
    "scene_from_dict",
    "json_schema",
    "SCHEMA",
    "DEFAULT_SCENE",
    "SpectrumSpec",
    "parse_colour",
    "resolve_colour",
    "SOURCES",
]

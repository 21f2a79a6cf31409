"""Scene files (TOML, or a dict through the API) → validated value objects.

Every error is a `SceneError` whose message names the file, the key path and the offending value, e.g.
``scene.toml: lights[2].cutoff: must be in [0, 90] or 180, got 120``. The accepted keys are declared once, in
`SCHEMA` below; the parser and the JSON Schema printed by ``phonglab schema`` are both built from it.
"""

from __future__ import annotations

import difflib
import hashlib
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..io.toml import read_toml
from ..geometry.camera import OrthographicCamera, PerspectiveCamera
from ..geometry.objects import Box, Mesh, Plane, Sphere, Transform, load_mesh
from ..model.lights import AmbientLight, DirectionalLight, PointLight, SpotLight, gl_spot_factor, light_from_gl
from ..spaces import working_space
from ..display.transforms import DISPLAYS, ENCODINGS
from ..model.materials import GL_MATERIALS, Material
from ..model.light_model import CLAMP_MODES, SPECULAR_MODELS, LightModel
from .colours import SpectrumSpec, parse_colour, resolve_colour
from ..spectra.colorimetry import Colorimetry, SpectralGrid, SpectralLight, SpectralMaterial, Spectrum, rgb_of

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
]

DEFAULT_SCENE = Path(__file__).parent.parent / "data" / "scenes" / "default.toml"
"""The built-in default scene (``phonglab render`` with no scene file)."""


class SceneError(ValueError):
    """A malformed scene: the message is ``FILE: KEY.PATH: what is wrong, got VALUE``."""


# ---------------------------------------------------------------------------------------------------------
# Field kinds: each checks a raw TOML value and returns the Python value, or raises ValueError/TypeError
# with a message that does not repeat the key (the caller prefixes "FILE: KEY: ").


@dataclass(frozen=True)
class Field:
    """One key of a table: its kind, default (``REQUIRED`` if none) and a one-line description."""

    kind: str
    default: Any
    description: str
    choices: tuple[str, ...] = ()
    minimum: float | None = None
    role: str = "light"


REQUIRED = object()


def _number(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"expected a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"must be finite, got {value!r}")
    return value


def _vector(length: int) -> Callable[[object], tuple[float, ...]]:
    def check(value: object) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)) or len(value) != length:
            raise TypeError(f"expected an array of {length} numbers, got {value!r}")
        return tuple(_number(v) for v in value)

    return check


def _integer(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"expected an integer, got {value!r}")
    return value


def _boolean(value: object) -> bool:
    if not isinstance(value, bool):
        raise TypeError(f"expected true or false, got {value!r}")
    return value


def _string(value: object) -> str:
    if not isinstance(value, str):
        raise TypeError(f"expected a string, got {value!r}")
    return value


def _scale(value: object) -> float | tuple[float, ...]:
    return _number(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else _vector(3)(value)


def _colour(value: object) -> tuple[float, ...] | SpectrumSpec:
    return _vector(3)(value) if isinstance(value, (list, tuple)) else parse_colour(value)


KINDS: dict[str, Callable[[object], Any]] = {
    "number": _number,
    "integer": _integer,
    "boolean": _boolean,
    "string": _string,
    "vec2": _vector(2),
    "vec3": _vector(3),
    "vec4": _vector(4),
    "colour": _colour,
    "scale": _scale,
}

_JSON_KINDS: dict[str, dict[str, Any]] = {
    "number": {"type": "number"},
    "integer": {"type": "integer"},
    "boolean": {"type": "boolean"},
    "string": {"type": "string"},
    "vec2": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
    "vec3": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
    "vec4": {"type": "array", "items": {"type": "number"}, "minItems": 4, "maxItems": 4},
    "colour": {"oneOf": [
        {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
        {"type": "string", "description": "named illuminant (lights) or reflectance (materials)"},
        {"type": "object", "properties": {
            "illuminant": {"type": "string"}, "blackbody": {"type": "number"}, "reflectance": {"type": "string"},
            "csv": {"type": "string"}, "samples": {"type": "array", "items": {"type": "array"}},
            "rgb": {"type": "array", "items": {"type": "number"}}, "intensity": {"type": "number"},
            "normalise": {"type": "boolean"}}, "additionalProperties": False}]},
    "scale": {"oneOf": [{"type": "number"}, {"type": "array", "items": {"type": "number"},
                                              "minItems": 3, "maxItems": 3}]},
}

F = Field
_MODEL_FLAGS = {
    "global_ambient": F("colour", None, "Global ambient intensity (default: the preset's)"),
    "specular": F("string", None, "phong (r·v)^σ or blinn (n·ĥ)^σ (default: the preset's)", SPECULAR_MODELS),
    "local_viewer": F("boolean", None, "v towards the camera position (true) or along its view axis (false)"),
    "two_sided": F("boolean", None, "Light back faces with back_material and the flipped normal"),
    "separate_specular": F("boolean", None, "Clamp the specular sum separately (GL_SEPARATE_SPECULAR_COLOR)"),
    "clamp": F("string", None, "none (HDR) or final ([0, 1] per sample, as OpenGL)", CLAMP_MODES),
}
_TRANSFORM = {
    "translate": F("vec3", (0.0, 0.0, 0.0), "Offset, world units"),
    "rotate": F("vec3", (0.0, 0.0, 0.0), "Degrees about the fixed X, then Y, then Z axes"),
    "scale": F("scale", 1.0, "Scale factor, or one per axis (non-zero)"),
}
_OBJECT_COMMON = {
    "type": F("string", REQUIRED, "sphere | plane | box | mesh"),
    "material": F("string", REQUIRED, "Name of a [materials.NAME] table"),
    "back_material": F("string", None, "Material of the back faces when render.two_sided"),
    **_TRANSFORM,
}
_INTENSITIES = {
    "ambient": F("colour", (0.0, 0.0, 0.0), "I_a, linear RGB"),
    "diffuse": F("colour", (1.0, 1.0, 1.0), "I_d, linear RGB"),
    "specular": F("colour", (1.0, 1.0, 1.0), "I_s, linear RGB"),
}
_ATTENUATION = {"attenuation": F("vec3", (1.0, 0.0, 0.0), "(k_c, k_l, k_q): 1/(k_c + k_l d + k_q d²)")}

SCHEMA: dict[str, Any] = {
    "render": {
        "width": F("integer", 640, "Picture width in pixels", minimum=1),
        "height": F("integer", 360, "Picture height in pixels", minimum=1),
        "samples": F("integer", 2, "n: n×n stratified samples per pixel", minimum=1),
        "model": F("string", "slides", "Light model preset", ("slides", "opengl")),
        "background": F("colour", (0.0, 0.0, 0.0), "Radiance where no object is hit, linear RGB"),
        "colour_space": F("string", "sRGB", "Working colour space: sRGB (linear Rec.709), ACEScg, Rec.2020, "
                          "Display P3"),
        "mode": F("string", "rgb", "rgb, or spectral: colours as sampled spectra", ("rgb", "spectral")),
        **_MODEL_FLAGS,
        "spectral": {
            "start": F("number", 360.0, "First wavelength, nm"),
            "end": F("number", 780.0, "Last wavelength, nm"),
            "step": F("number", 5.0, "Wavelength step, nm"),
            "observer": F("string", "CIE 1931 2°", "CIE 1931 2° or CIE 1964 10°"),
            "upsampling": F("string", "Jakob 2019", "RGB reflectance upsampling", ("Jakob 2019", "Mallett 2019")),
            "adaptation": F("string", "Bradford", "Chromatic adaptation to the working space's white",
                            ("Bradford", "CAT02")),
            "white": F("colour", None, "Scene white that RGB (1, 1, 1) lights stand for (default: the "
                       "working space's white)"),
        },
    },
    "camera": {
        "type": F("string", "perspective", "perspective or orthographic", ("perspective", "orthographic")),
        "position": F("vec3", REQUIRED, "Eye position, world units"),
        "look_at": F("vec3", (0.0, 0.0, 0.0), "Point imaged at the picture's centre"),
        "up": F("vec3", (0.0, 1.0, 0.0), "World direction shown upwards"),
        "fov": F("number", 45.0, "Vertical field of view in degrees (perspective)"),
        "height": F("number", 2.0, "View height in world units (orthographic)"),
    },
    "material": {
        "preset": F("string", None, "Start from a classic OpenGL material", tuple(GL_MATERIALS)),
        "ambient": F("colour", None, "R_a (default 0.2 or the preset's)", role="reflectance"),
        "diffuse": F("colour", None, "R_d (default 0.8 or the preset's)", role="reflectance"),
        "specular": F("colour", None, "R_s (default 0 or the preset's)", role="reflectance"),
        "emission": F("colour", None, "E (default 0 or the preset's)"),
        "shininess": F("number", None, "σ ≥ 0 (default 0 or the preset's)"),
    },
    "lights": {
        "ambient": {"type": F("string", REQUIRED, "ambient"),
                    "colour": F("colour", REQUIRED, "I_a, linear RGB")},
        "directional": {"type": F("string", REQUIRED, "directional"),
                        "direction": F("vec3", REQUIRED, "Where the light travels"), **_INTENSITIES},
        "point": {"type": F("string", REQUIRED, "point"), "position": F("vec3", REQUIRED, "World units"),
                  **_INTENSITIES, **_ATTENUATION},
        "spot": {"type": F("string", REQUIRED, "spot"), "position": F("vec3", REQUIRED, "World units"),
                 "direction": F("vec3", REQUIRED, "Spot axis s"),
                 "cutoff": F("number", 45.0, "Cone half-angle δ in degrees, [0, 90] or 180"),
                 "exponent": F("number", 0.0, "Spot exponent τ ≥ 0"), **_INTENSITIES, **_ATTENUATION},
        "gl": {"type": F("string", REQUIRED, "gl"),
               "position": F("vec4", (0.0, 0.0, 1.0, 0.0), "GL_POSITION (x, y, z, w); w = 0: towards the light"),
               "spot_direction": F("vec3", (0.0, 0.0, -1.0), "GL_SPOT_DIRECTION"),
               "spot_exponent": F("number", 0.0, "GL_SPOT_EXPONENT, [0, 128]"),
               "spot_cutoff": F("number", 180.0, "GL_SPOT_CUTOFF, [0, 90] or 180"),
               "constant_attenuation": F("number", 1.0, "GL_CONSTANT_ATTENUATION"),
               "linear_attenuation": F("number", 0.0, "GL_LINEAR_ATTENUATION"),
               "quadratic_attenuation": F("number", 0.0, "GL_QUADRATIC_ATTENUATION"),
               "ambient": F("colour", (0.0, 0.0, 0.0), "GL_AMBIENT"),
               "diffuse": F("colour", None, "GL_DIFFUSE (default white for index 0, else black)"),
               "specular": F("colour", None, "GL_SPECULAR (default white for index 0, else black)"),
               "index": F("integer", 0, "i of GL_LIGHTi (selects the defaults)", minimum=0)},
    },
    "objects": {
        "sphere": {**_OBJECT_COMMON, "center": F("vec3", (0.0, 0.0, 0.0), "Centre, object units"),
                   "radius": F("number", 1.0, "Radius > 0, object units")},
        "plane": {**_OBJECT_COMMON, "point": F("vec3", (0.0, 0.0, 0.0), "A point of the plane"),
                  "normal": F("vec3", (0.0, 1.0, 0.0), "Front-side normal"),
                  "size": F("vec2", None, "Rectangle size (along u, v); absent: infinite plane")},
        "box": {**_OBJECT_COMMON, "center": F("vec3", (0.0, 0.0, 0.0), "Centre, object units"),
                "size": F("vec3", (1.0, 1.0, 1.0), "Edge lengths, object units")},
        "mesh": {**_OBJECT_COMMON, "path": F("string", REQUIRED, "OBJ/PLY/STL file, relative to the scene file"),
                 "smooth": F("boolean", True, "Interpolated vertex normals (true) or flat faces (false)")},
    },
    "output": {
        "name": F("string", "render", "Base name of the output files"),
        "exposure": F("number", 0.0, "Exposure of the PNG in EV (stops)"),
        "display": F("string", "clip", "Display transform of the PNG (phonglab displays lists them)",
                     tuple(DISPLAYS)),
        "encoding": F("string", "srgb", "PNG encoding: srgb (piecewise sRGB curve), gamma2.2, display-p3",
                      tuple(ENCODINGS)),
        "dither_seed": F("integer", None, "Seeded dither before quantisation (same seed, same bytes)",
                         minimum=0),
        "white": F("number", None, "reinhard: luminance shown as white (default: the picture's maximum)"),
        "ocio_config": F("string", None, "OpenColorIO config for the aces and ocio displays "
                         "(default ocio://cg-config-latest)"),
        "ocio_display": F("string", None, "OpenColorIO display"),
        "ocio_view": F("string", None, "OpenColorIO view"),
        "exr": {"half": F("boolean", False, "Write half floats (values beyond ±65504 are clamped)"),
                "compression": F("string", "zip", "OpenEXR compression",
                                 ("none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"))},
        "png": {"bits": F("integer", 8, "8 or 16 bits per channel"),
                "exposure": F("number", None, "Exposure in EV (overrides output.exposure)")},
    },
}
_TOP_LEVEL = ("render", "camera", "materials", "lights", "objects", "output")


# ---------------------------------------------------------------------------------------------------------
# Value objects


@dataclass(frozen=True)
class RenderSettings:
    """``[render]``: picture size, supersampling (n×n per pixel), light model, background (linear RGB)."""

    width: int
    height: int
    samples: int
    model_name: str
    model: LightModel
    background: tuple[float, float, float]
    colour_space: str
    mode: str = "rgb"


@dataclass(frozen=True)
class SpectralScene:
    """The spectral side of a ``mode = "spectral"`` scene, parallel to `Scene`'s RGB stand-ins.

    ``materials`` and ``lights`` have the order of `Scene.materials` and `Scene.lights`; ``global_ambient`` is
    a `Spectrum` or triple; ``colorimetry`` holds the grid, observer, working space, white and upsampling.
    """

    colorimetry: Colorimetry
    materials: tuple[SpectralMaterial, ...]
    lights: tuple[SpectralLight, ...]
    global_ambient: object


@dataclass(frozen=True)
class OutputSettings:
    """``[output]``: file base name, EXR options, PNG bit depth, exposure (EV), display transform, encoding,
    dither seed, and the display's own options (``white``, ``ocio_config``, ``ocio_display``, ``ocio_view``)."""

    name: str
    exr_half: bool
    exr_compression: str
    png_bits: int
    exposure: float
    display: str = "clip"
    encoding: str = "srgb"
    dither_seed: int | None = None
    display_options: tuple[tuple[str, object], ...] = ()


@dataclass(frozen=True)
class Scene:
    """A validated scene.

    ``objects`` carry indices into ``materials`` (a tuple of (name, `Material`)); ``source`` is the scene
    file (None for a dict) and ``sha256`` its hex digest (of the canonical dict for a dict). Materials and
    lights are in RGB; where the file gives spectra they are the spectra's working-space colours (the naive RGB
    render), and in spectral mode ``spectral`` holds the spectra themselves.
    """

    render: RenderSettings
    camera: PerspectiveCamera | OrthographicCamera
    materials: tuple[tuple[str, Material], ...]
    lights: tuple[Any, ...]
    objects: tuple[Any, ...]
    output: OutputSettings
    source: Path | None
    sha256: str
    spectral: SpectralScene | None = None


# ---------------------------------------------------------------------------------------------------------
# Parsing


class _Context:
    """Where errors are reported from: the file name and the folder relative paths resolve against."""

    def __init__(self, label: str, folder: Path) -> None:
        self.label = label
        self.folder = folder
        self.colorimetry = Colorimetry()
        self.spectral = False

    def error(self, key: str, message: str) -> SceneError:
        return SceneError(f"{self.label}: {key}: {message}" if key else f"{self.label}: {message}")

    def colour(self, value: object, role: str, where: str) -> object:
        """A parsed colour as a triple or `Spectrum`; in spectral mode a triple is also checked to upsample."""
        try:
            resolved = resolve_colour(value, role, self.colorimetry.grid, self.folder)
            if self.spectral and not isinstance(resolved, Spectrum):
                if role == "reflectance":
                    self.colorimetry.reflectance_from_RGB(resolved)
                else:
                    self.colorimetry.light_from_RGB(resolved)
        except (TypeError, ValueError) as error:
            raise self.error(where, str(error)) from None
        return resolved

    def rgb(self, value: object, role: str) -> tuple[float, float, float]:
        """The working-space triple of a resolved colour (the naive RGB stand-in of a spectrum)."""
        return rgb_of(value, self.colorimetry, role)


def _suggest(key: str, valid) -> str:
    close = difflib.get_close_matches(key, list(valid), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _read_table(table: object, fields: Mapping[str, Field], path: str, context: _Context) -> dict[str, Any]:
    """Check ``table`` against ``fields``: unknown keys, missing required keys, kinds, choices, minima."""
    if not isinstance(table, Mapping):
        raise context.error(path, f"expected a table, got {table!r}")
    for key in table:
        if key not in fields:
            raise context.error(_join(path, key), f"unknown key{_suggest(key, fields)}")
    values: dict[str, Any] = {}
    for key, field in fields.items():
        if isinstance(field, Mapping):
            if key in table and not isinstance(table[key], Mapping):
                raise context.error(_join(path, key), f"expected a table, got {table[key]!r}")
            continue
        where = _join(path, key)
        if key not in table:
            if field.default is REQUIRED:
                raise context.error(where, "required key is missing")
            values[key] = field.default
            continue
        try:
            value = KINDS[field.kind](table[key])
        except (TypeError, ValueError) as error:
            raise context.error(where, str(error)) from None
        if field.choices and value not in field.choices:
            listed = ", ".join(repr(c) for c in field.choices)
            raise context.error(where, f"must be one of {listed}, got {value!r}")
        if field.minimum is not None and value < field.minimum:
            raise context.error(where, f"must be >= {field.minimum:g}, got {value!r}")
        values[key] = value
    return values


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _build(factory: Callable[..., Any], where: str, context: _Context, **kwargs: Any) -> Any:
    """Call ``factory(**kwargs)``, turning its ValueError/TypeError into a SceneError naming the key.

    The value objects word their errors as ``Owner.field: …`` or ``field …``; the field becomes the key."""
    try:
        return factory(**kwargs)
    except (TypeError, ValueError) as error:
        message = str(error)
        match = re.match(r"^(?:[A-Z]\w*\.)?(\w+)(?::\s*|\s+)(.*)$", message, re.S)
        if match and match.group(1) in kwargs:
            raise context.error(f"{where}.{match.group(1)}", match.group(2)) from None
        raise context.error(where, message) from None


def _render_settings(raw: object, context: _Context) -> tuple[RenderSettings, object]:
    """[render]; also sets up ``context``'s colorimetry. Returns the settings and the global ambient as
    given (a triple or `Spectrum`, or None for the preset's)."""
    raw = {} if raw is None else raw
    values = _read_table(raw, SCHEMA["render"], "render", context)
    _colorimetry(raw.get("spectral", {}), values, context)
    context.spectral = values["mode"] == "spectral"
    background = context.colour(values["background"], "light", "render.background")
    global_ambient = values["global_ambient"]
    if global_ambient is not None:
        global_ambient = context.colour(global_ambient, "light", "render.global_ambient")
    preset = LightModel.slides if values["model"] == "slides" else LightModel.opengl
    flags = {key: values[key] for key in _MODEL_FLAGS if values[key] is not None}
    if global_ambient is not None:
        flags["global_ambient"] = context.rgb(global_ambient, "light")
    model = _build(preset, "render", context, **flags)
    settings = RenderSettings(values["width"], values["height"], values["samples"], values["model"], model,
                              context.rgb(background, "light"), context.colorimetry.space.name, values["mode"])
    return settings, global_ambient


def _colorimetry(raw: object, render: dict[str, Any], context: _Context) -> None:
    """[render.spectral] and render.colour_space → ``context.colorimetry``."""
    values = _read_table(raw, SCHEMA["render"]["spectral"], "render.spectral", context)
    try:
        space = working_space(render["colour_space"])
    except ValueError as error:
        raise context.error("render.colour_space", str(error)) from None
    grid = _build(SpectralGrid, "render.spectral", context, start=values["start"], end=values["end"],
                  step=values["step"], observer=values["observer"])
    white = None
    if values["white"] is not None:
        white = resolve_colour(values["white"], "light", grid, context.folder) if isinstance(
            values["white"], SpectrumSpec) else None
        if white is None:
            raise context.error("render.spectral.white", f"expected a spectrum, got {raw['white']!r}")
    context.colorimetry = _build(Colorimetry, "render.spectral", context, grid=grid, space=space,
                                 adaptation=values["adaptation"], upsampling=values["upsampling"], white=white)


def _camera(raw: object, context: _Context):
    if raw is None:
        raise context.error("camera", "required table is missing")
    values = _read_table(raw, SCHEMA["camera"], "camera", context)
    common = {"position": values["position"], "look_at": values["look_at"], "up": values["up"]}
    if values["type"] == "perspective":
        return _build(PerspectiveCamera, "camera", context, **common, fov=values["fov"])
    return _build(OrthographicCamera, "camera", context, **common, height=values["height"])


_MATERIAL_TERMS = (("ambient", "reflectance"), ("diffuse", "reflectance"), ("specular", "reflectance"),
                   ("emission", "light"))


def _materials(raw: object, context: _Context) -> tuple[tuple[tuple[str, Material], ...], tuple]:
    """[materials.NAME] → ((name, RGB `Material`), …) and the parallel `SpectralMaterial`s."""
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise context.error("materials", f"expected a table of [materials.NAME] tables, got {raw!r}")
    materials, spectral = [], []
    for name, table in raw.items():
        where = f"materials.{name}"
        values = _read_table(table, SCHEMA["material"], where, context)
        base = GL_MATERIALS[values["preset"]] if values["preset"] is not None else Material()
        terms = {}
        for term, role in _MATERIAL_TERMS:
            given = values[term]
            terms[term] = getattr(base, term) if given is None else context.colour(given, role, f"{where}.{term}")
        shininess = base.shininess if values["shininess"] is None else values["shininess"]
        rgb = {term: context.rgb(terms[term], role) for term, role in _MATERIAL_TERMS}
        materials.append((name, _build(Material, where, context, **rgb, shininess=shininess)))
        spectral.append(SpectralMaterial(**terms, shininess=shininess))
    return tuple(materials), tuple(spectral)


_LIGHT_FACTORIES: dict[str, Callable[..., Any]] = {
    "ambient": AmbientLight,
    "directional": DirectionalLight,
    "point": PointLight,
    "spot": SpotLight,
    "gl": light_from_gl,
}


def _typed_entries(raw: object, section: str, context: _Context):
    """Yield (index, key path, type name, table) for an array of tables with a ``type`` key."""
    if raw is None:
        return
    if not isinstance(raw, list):
        raise context.error(section, f"expected an array of tables ([[{section}]]), got {raw!r}")
    kinds = SCHEMA[section]
    for index, table in enumerate(raw):
        where = f"{section}[{index}]"
        if not isinstance(table, Mapping):
            raise context.error(where, f"expected a table, got {table!r}")
        kind = table.get("type")
        if kind not in kinds:
            listed = " | ".join(kinds)
            raise context.error(f"{where}.type", f"must be {listed}, got {kind!r}")
        yield index, where, kind, table


_LIGHT_COLOURS = ("colour", "ambient", "diffuse", "specular")


def _lights(raw: object, context: _Context) -> tuple[tuple[Any, ...], tuple[SpectralLight, ...]]:
    """[[lights]] → RGB light objects and the parallel `SpectralLight`s."""
    lights, spectral = [], []
    for _, where, kind, table in _typed_entries(raw, "lights", context):
        values = _read_table(table, SCHEMA["lights"][kind], where, context)
        del values["type"]
        if kind == "gl":
            values = {key: value for key, value in values.items() if value is not None}
        given = {key: context.colour(values[key], "light", f"{where}.{key}")
                 for key in _LIGHT_COLOURS if key in values}
        rgb = {key: context.rgb(value, "light") for key, value in given.items()}
        light = _build(_LIGHT_FACTORIES[kind], where, context, **{**values, **rgb})
        lights.append(light)
        spectral.append(_spectral_light(light, given, values, kind))
    return tuple(lights), tuple(spectral)


def _spectral_light(light, given: dict[str, object], values: dict[str, Any], kind: str) -> SpectralLight:
    """The spectral counterpart of ``light``. A ``gl`` light with w = 0 has its constant spot factor folded
    into its colours (`gl_spot_factor`); its spectra get the same factor."""
    if isinstance(light, AmbientLight):
        return SpectralLight(light, ambient=given["colour"])
    factor = 1.0
    if kind == "gl":
        factor = gl_spot_factor(values.get("position", (0.0, 0.0, 1.0, 0.0)),
                                values.get("spot_direction", (0.0, 0.0, -1.0)),
                                values.get("spot_cutoff", 180.0), values.get("spot_exponent", 0.0))
    terms = {key: value.scaled(factor) if isinstance(value, Spectrum) and factor != 1.0 else value
             for key, value in given.items()}
    return SpectralLight(light, **terms)


def _objects(raw: object, materials: tuple[tuple[str, Material], ...], context: _Context) -> tuple[Any, ...]:
    index_of = {name: i for i, (name, _) in enumerate(materials)}
    objects = []
    for _, where, kind, table in _typed_entries(raw, "objects", context):
        values = _read_table(table, SCHEMA["objects"][kind], where, context)
        ids = {}
        for key, id_key in (("material", "material_id"), ("back_material", "back_material_id")):
            name = values.pop(key)
            if name is None:
                ids[id_key] = -1
            elif name not in index_of:
                raise context.error(f"{where}.{key}", f"no material named {name!r}{_suggest(name, index_of)}")
            else:
                ids[id_key] = index_of[name]
        transform = _build(Transform, where, context, translate=values.pop("translate"),
                           rotate=values.pop("rotate"), scale=values.pop("scale"))
        del values["type"]
        objects.append(_object(kind, values, ids, transform, where, context))
    return tuple(objects)


def _object(kind: str, values: dict[str, Any], ids: dict[str, int], transform: Transform, where: str,
            context: _Context):
    if kind == "mesh":
        path = Path(values["path"])
        path = path if path.is_absolute() else context.folder / path
        if not path.is_file():
            raise context.error(f"{where}.path", f"no such mesh file, got {values['path']!r}")
        return _build(lambda path, smooth: load_mesh(path, smooth, transform=transform, **ids),
                      where, context, path=path, smooth=values["smooth"])
    factory = {"sphere": Sphere, "plane": Plane, "box": Box}[kind]
    return _build(factory, where, context, **values, **ids, transform=transform)


def _output(raw: object, context: _Context) -> OutputSettings:
    raw = {} if raw is None else raw
    values = _read_table(raw, SCHEMA["output"], "output", context)
    exr = _read_table(raw.get("exr", {}), SCHEMA["output"]["exr"], "output.exr", context)
    png = _read_table(raw.get("png", {}), SCHEMA["output"]["png"], "output.png", context)
    if png["bits"] not in (8, 16):
        raise context.error("output.png.bits", f"must be 8 or 16, got {png['bits']!r}")
    name = values["name"]
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]*", name):
        raise context.error("output.name", f"must be a plain file name (letters, digits, . _ -), got {name!r}")
    exposure = png["exposure"] if png["exposure"] is not None else values["exposure"]
    options = tuple((key, values[key]) for key in _DISPLAY_OPTIONS if values[key] is not None)
    return OutputSettings(name, exr["half"], exr["compression"], png["bits"], exposure, values["display"],
                          values["encoding"], values["dither_seed"], options)


_DISPLAY_OPTIONS = ("white", "ocio_config", "ocio_display", "ocio_view")


def scene_from_dict(data: Mapping[str, Any], *, label: str = "<scene>", folder: Path | None = None,
                    sha256: str | None = None, source: Path | None = None) -> Scene:
    """Validate a scene given as a dict (the TOML document's structure).

    Parameters
    ----------
    data
        The scene tables.
    label
        Name used at the start of error messages (the file name for files).
    folder
        Folder that relative mesh paths resolve against (default: the current folder).
    """
    context = _Context(label, folder or Path.cwd())
    if not isinstance(data, Mapping):
        raise context.error("", f"expected a table of sections, got {data!r}")
    for key in data:
        if key not in _TOP_LEVEL:
            raise context.error(key, f"unknown section{_suggest(key, _TOP_LEVEL)}")
    render, global_ambient = _render_settings(data.get("render"), context)
    camera = _camera(data.get("camera"), context)
    materials, spectral_materials = _materials(data.get("materials"), context)
    lights, spectral_lights = _lights(data.get("lights"), context)
    objects = _objects(data.get("objects"), materials, context)
    output = _output(data.get("output"), context)
    if sha256 is None:
        sha256 = hashlib.sha256(repr(sorted(data.items(), key=lambda kv: kv[0])).encode()).hexdigest()
    spectral = None
    if render.mode == "spectral":
        ambient = global_ambient if global_ambient is not None else render.model.global_ambient
        spectral = SpectralScene(context.colorimetry, spectral_materials, spectral_lights, ambient)
    return Scene(render, camera, materials, lights, objects, output, source, sha256, spectral)


def load_scene(path: str | Path, overrides: Mapping[tuple[str, ...], object] | None = None) -> Scene:
    """Read and validate a TOML scene file; relative paths in it resolve against its folder.

    ``overrides`` maps key paths such as ``("render", "width")`` to values set on the document before it is
    validated (the command line's options); errors then say so after the file name.
    """
    path = Path(path)
    data, content = read_toml(path, "scene", SceneError)
    for keys, value in (overrides or {}).items():
        table = data
        for name in keys[:-1]:
            table = table.setdefault(name, {})
        table[keys[-1]] = value
    label = f"{path.name} (with command-line options)" if overrides else path.name
    return scene_from_dict(data, label=label, folder=path.resolve().parent,
                           sha256=hashlib.sha256(content).hexdigest(), source=path)


# ---------------------------------------------------------------------------------------------------------
# JSON Schema


def _json_table(fields: Mapping[str, Any]) -> dict[str, Any]:
    properties, required = {}, []
    for key, field in fields.items():
        if isinstance(field, Mapping):
            properties[key] = _json_table(field)
            continue
        entry = dict(_JSON_KINDS[field.kind], description=field.description)
        if field.choices:
            entry["enum"] = list(field.choices)
        if field.minimum is not None:
            entry["minimum"] = field.minimum
        if field.default is REQUIRED:
            required.append(key)
        elif field.default is not None:
            entry["default"] = list(field.default) if isinstance(field.default, tuple) else field.default
        properties[key] = entry
    schema = {"type": "object", "properties": properties, "additionalProperties": False}
    if required:
        schema["required"] = required
    return schema


def _json_variants(variants: Mapping[str, Mapping[str, Field]]) -> dict[str, Any]:
    options = []
    for kind, fields in variants.items():
        table = _json_table(fields)
        table["properties"]["type"] = {"const": kind, "description": fields["type"].description}
        options.append(table)
    return {"type": "array", "items": {"oneOf": options}}


def json_schema() -> dict[str, Any]:
    """The scene file format as a JSON Schema (draft 2020-12), for editors."""
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "phonglab scene",
        "type": "object",
        "additionalProperties": False,
        "required": ["camera"],
        "properties": {
            "render": _json_table(SCHEMA["render"]),
            "camera": _json_table(SCHEMA["camera"]),
            "materials": {"type": "object", "additionalProperties": _json_table(SCHEMA["material"])},
            "lights": _json_variants(SCHEMA["lights"]),
            "objects": _json_variants(SCHEMA["objects"]),
            "output": _json_table(SCHEMA["output"]),
        },
    }

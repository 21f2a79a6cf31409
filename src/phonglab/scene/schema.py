"""The scene file format, declared once: every table's keys, their kinds, defaults and descriptions.

The loader (`phonglab.scene.load`) checks tables against `SCHEMA` with `read_table`, and ``phonglab schema``
prints `json_schema`, built from the same table. A default that belongs to a value object is read from the
field of that object (`field_of`), so it is written once, next to its meaning and unit; ``None`` means "not
given" (the preset's or the value object's own choice applies).
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Final

import numpy as np

from .._lookup import suggest
from .._validate import FLOAT32_MAX, as_choice, as_flag, as_integer, as_numbers, as_scalar, as_string
from ..display import DISPLAYS, ENCODINGS
from ..errors import InputError
from ..geometry.camera import MIN_FOV, OrthographicCamera, PerspectiveCamera
from ..geometry.meshes import load_mesh
from ..geometry.objects import Plane, Transform
from ..model.light_model import CLAMP_MODES, LIGHT_MODEL_PRESETS, SPECULAR_MODELS
from ..model.lights import GL_SPOT_EXPONENT_MAX, NO_CUTOFF, DirectionalLight, PointLight, SpotLight, light_from_gl
from ..model.materials import GL_MATERIALS, Material
from ..spaces import CHROMATIC_ADAPTATION_TRANSFORMS
from ..spectra import OBSERVERS, RGB_TO_SPECTRUM_METHODS, Colorimetry, SpectralGrid
from ..spectra.spectrum import MAX_BLACKBODY, MIN_STEP
from .colours import parse_colour
from .types import OutputSettings, RenderSettings

__all__ = ["AOV_LAYOUTS", "MAX_COLOUR", "MAX_DEPTH", "MAX_EXPOSURE", "MIN_WHITE", "REQUIRED", "SCHEMA", "SECTIONS",
           "Field", "default_of", "field_of", "json_schema", "read_table"]

REQUIRED: Final = object()
"""The default of a key that must be given."""

MAX_COLOUR: Final = 1e18
"""The largest magnitude of a colour component or spectrum value: the product of a light's and a material's
stays far inside float32's range (3.4e38), with room for sums over many lights."""

MAX_EXPOSURE: Final = 64.0
"""The largest exposure magnitude, EV: 2⁶⁴ ≈ 1.8e19, far beyond any picture's needs."""

MIN_WHITE: Final = float(np.finfo(np.float32).tiny)
"""The least ``output.white`` (≈ 1.2e-38, float32's smallest normal): Reinhard divides by it twice."""

MAX_DEPTH: Final = 32
"""The deepest nesting of tables and arrays in a scene (its own keys go 5 levels down)."""

_POSITIVE: Final = {"exclusiveMinimum": 0.0}
_NONNEGATIVE: Final = {"minimum": 0.0}
_CUTOFF: Final = {"anyOf": [{"minimum": 0.0, "maximum": 90.0}, {"const": NO_CUTOFF}]}
_EXPOSURE: Final = {"minimum": -MAX_EXPOSURE, "maximum": MAX_EXPOSURE}


@dataclass(frozen=True)
class Field:
    """One key of a table.

    Parameters
    ----------
    kind
        A key of `KINDS`: what the value must look like.
    default
        The value where the key is absent; `REQUIRED` if it must be given; ``None`` for "not given".
    description
        One line for the JSON Schema.
    choices
        The values allowed (matched case-insensitively, stored as written here); empty for any.
    minimum
        The smallest value allowed (``integer`` keys only).
    bounds
        JSON Schema range keywords (``minimum``, ``maximum``, ``exclusiveMinimum``, ``exclusiveMaximum``) for a
        number, or for each number of a vector; the loader checks them and the JSON Schema states them.
    constraints
        Further JSON Schema keywords, stated for editors only (the value object checks them), e.g. the
        cut-off's ``anyOf`` of [0, 90] and 180.
    """

    kind: str
    default: Any
    description: str
    choices: tuple[str, ...] = ()
    minimum: int | None = None
    bounds: Mapping[str, float] = dataclasses.field(default_factory=dict)
    constraints: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def check(self, value: object, key: str) -> Any:
        """Return ``value`` checked against this field (as given, or canonical for a choice).

        Raises
        ------
        InputError
            Keyed ``key``, or a key below it for a colour table.
        """
        if self.kind == "integer":
            as_integer(value, key, self.minimum)
            return value
        checked = KINDS[self.kind](value, key)
        if self.bounds and self.kind != "colour":
            _check_bounds(checked, key, self.bounds)
        return as_choice(checked, key, self.choices) if self.choices else checked


_BOUND_TESTS: dict[str, tuple[str, Callable[[float, float], bool]]] = {
    "minimum": (">=", lambda x, b: x >= b), "maximum": ("<=", lambda x, b: x <= b),
    "exclusiveMinimum": (">", lambda x, b: x > b), "exclusiveMaximum": ("<", lambda x, b: x < b),
}


def _check_bounds(value: Any, key: str, bounds: Mapping[str, float]) -> None:
    """Raise `InputError` keyed ``key`` unless the number ``value`` (or each number of it) is within ``bounds``."""
    numbers = [value] if isinstance(value, (int, float)) else list(value)
    for keyword, bound in bounds.items():
        symbol, test = _BOUND_TESTS[keyword]
        if not all(test(float(number), bound) for number in numbers):
            each = "" if isinstance(value, (int, float)) else "each number "
            raise InputError(f"{each}must be {symbol} {bound:g}", key=key, value=value)


def default_of(owner: Callable[..., Any], name: str) -> Any:
    """Return the default of parameter ``name`` of ``owner`` (a dataclass or a function).

    Raises
    ------
    TypeError
        Where the parameter has no plain default.
    """
    if dataclasses.is_dataclass(owner):
        default = {field.name: field.default for field in dataclasses.fields(owner)}[name]
    else:
        default = inspect.signature(owner).parameters[name].default
    if default is dataclasses.MISSING or default is inspect.Parameter.empty:
        raise TypeError(f"{owner.__qualname__}.{name} has no default")
    return default


def field_of(owner: Callable[..., Any], name: str, kind: str, description: str, **options: Any) -> Field:
    """A `Field` whose default is that of parameter ``name`` of ``owner`` (see `default_of`)."""
    return Field(kind, default_of(owner, name), description, **options)


# ---------------------------------------------------------------------------------------------------------
# Kinds: (value, key) → the value to use (as written, so that errors further in show it so), or an
# InputError keyed ``key``.


def _number(value: object, key: str) -> object:
    as_scalar(value, key)
    return value


def _vector(length: int) -> Callable[[object, str], object]:
    def check(value: object, key: str) -> object:
        as_numbers(value, key, length)
        return value

    return check


def _scale(value: object, key: str) -> object:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return _number(value, key)
    return _vector(3)(value, key)


def _colour(value: object, key: str) -> object:
    if isinstance(value, (list, tuple)):
        return _vector(3)(value, key)
    try:
        return parse_colour(value)
    except InputError as error:
        raise error.within(key) from None


AOV_LAYOUTS: Final = ("layers", "parts")
"""``output.aovs`` as a string: write the AOV layers, as layers of the one part or in a second part."""


def _aovs(value: object, key: str) -> object:
    """``output.aovs``: ``true``/``false``, or a layout of `AOV_LAYOUTS` (which writes them too)."""
    if isinstance(value, bool):
        return value
    if isinstance(value, str):
        return as_choice(value, key, AOV_LAYOUTS)
    raise InputError(f"expected true, false or one of {', '.join(map(repr, AOV_LAYOUTS))}", key=key, value=value)


KINDS: dict[str, Callable[[object, str], Any]] = {
    "number": _number,
    "boolean": as_flag,
    "string": as_string,
    "vec2": _vector(2),
    "vec3": _vector(3),
    "vec4": _vector(4),
    "colour": _colour,
    "scale": _scale,
    "aovs": _aovs,
}
"""Every kind but ``integer`` (whose check also needs the field's minimum, see `Field.check`)."""


def read_table(table: object, fields: Mapping[str, Any]) -> dict[str, Any]:
    """Check ``table`` against ``fields``: unknown keys, missing required keys, kinds, choices, minima.

    Parameters
    ----------
    table
        The table as read (a mapping, or anything else, which is an error).
    fields
        Key → `Field`, or → a mapping for a nested table (checked by its own call).

    Returns
    -------
    dict
        Key → the checked value or the default, for every `Field` (nested tables are left out).

    Raises
    ------
    InputError
        Keyed relative to ``table`` (``"width"``), or unkeyed where ``table`` is not a table.
    """
    if not isinstance(table, Mapping):
        raise InputError("expected a table", value=table)
    for key in table:
        if key not in fields:
            raise InputError(f"unknown key{suggest(str(key), fields)}", key=str(key))
    values: dict[str, Any] = {}
    for key, field in fields.items():
        if isinstance(field, Mapping):
            if key in table and not isinstance(table[key], Mapping):
                raise InputError("expected a table", key=key, value=table[key])
        elif key in table:
            values[key] = field.check(table[key], key)
        elif field.default is REQUIRED:
            raise InputError("required key is missing", key=key)
        else:
            values[key] = field.default
    return values


# ---------------------------------------------------------------------------------------------------------
# The tables

F = Field
_MODEL_FLAGS = {
    "global_ambient": F("colour", None, "Global ambient intensity (default: the preset's)"),
    "specular": F("string", None, "phong (r·v)^σ or blinn (n·ĥ)^σ (default: the preset's)", SPECULAR_MODELS),
    "local_viewer": F("boolean", None, "v towards the camera position (true) or along its view axis (false)"),
    "two_sided": F("boolean", None, "Light back faces with back_material and the flipped normal"),
    "separate_specular": F("boolean", None, "Clamp the specular sum separately (GL_SEPARATE_SPECULAR_COLOR)"),
    "clamp": F("string", None, "none (HDR) or final ([0, 1] per sample, as OpenGL)", CLAMP_MODES),
}
MODEL_FLAGS: Final = tuple(_MODEL_FLAGS)
"""The ``[render]`` keys that change the light model preset."""

_TRANSFORM = {
    "translate": field_of(Transform, "translate", "vec3", "Offset, world units"),
    "rotate": field_of(Transform, "rotate", "vec3", "Degrees about the fixed X, then Y, then Z axes"),
    "scale": field_of(Transform, "scale", "scale", "Scale factor, or one per axis (non-zero)"),
}
_OBJECT_COMMON = {
    "type": F("string", REQUIRED, "sphere | plane | box | mesh"),
    "material": F("string", REQUIRED, "Name of a [materials.NAME] table"),
    "back_material": F("string", None, "Material of the back faces when render.two_sided"),
    **_TRANSFORM,
}


def _intensities(light: Callable[..., Any]) -> dict[str, Field]:
    return {term: field_of(light, term, "colour", f"I_{term[0]}, linear RGB")
            for term in ("ambient", "diffuse", "specular")}


def _material_term(term: str, symbol: str) -> Field:
    default = default_of(Material, term)
    return F("colour", None, f"{symbol} (default: the preset's, else {list(default)})")


_ATTENUATION = {"attenuation": field_of(PointLight, "attenuation", "vec3",
                                        "(k_c, k_l, k_q): 1/(k_c + k_l d + k_q d²)", bounds=_NONNEGATIVE)}


def _gl_light() -> dict[str, Field]:
    def gl(name: str, kind: str, description: str, **options: Any) -> Field:
        return field_of(light_from_gl, name, kind, description, **options)

    return {
        "type": F("string", REQUIRED, "gl"),
        "position": gl("position", "vec4", "GL_POSITION (x, y, z, w); w = 0: towards the light"),
        "spot_direction": gl("spot_direction", "vec3", "GL_SPOT_DIRECTION"),
        "spot_exponent": gl("spot_exponent", "number", "GL_SPOT_EXPONENT, [0, 128]",
                            constraints={"minimum": 0.0, "maximum": GL_SPOT_EXPONENT_MAX}),
        "spot_cutoff": gl("spot_cutoff", "number", "GL_SPOT_CUTOFF, [0, 90] or 180", constraints=_CUTOFF),
        "constant_attenuation": gl("constant_attenuation", "number", "GL_CONSTANT_ATTENUATION",
                                   bounds=_NONNEGATIVE),
        "linear_attenuation": gl("linear_attenuation", "number", "GL_LINEAR_ATTENUATION", bounds=_NONNEGATIVE),
        "quadratic_attenuation": gl("quadratic_attenuation", "number", "GL_QUADRATIC_ATTENUATION",
                                    bounds=_NONNEGATIVE),
        "ambient": gl("ambient", "colour", "GL_AMBIENT"),
        "diffuse": gl("diffuse", "colour", "GL_DIFFUSE (default white for index 0, else black)"),
        "specular": gl("specular", "colour", "GL_SPECULAR (default white for index 0, else black)"),
        "index": gl("index", "integer", "i of GL_LIGHTi (selects the defaults)", minimum=0),
    }


def _render() -> dict[str, Any]:
    def render(name: str, kind: str, description: str, **options: Any) -> Field:
        return field_of(RenderSettings, name, kind, description, **options)

    def grid(name: str, description: str, **bounds: float) -> Field:
        return field_of(SpectralGrid, name, "number", description, bounds=bounds)

    return {
        "width": render("width", "integer", "Picture width in pixels", minimum=1),
        "height": render("height", "integer", "Picture height in pixels", minimum=1),
        "samples": render("samples", "integer", "n: n×n stratified samples per pixel", minimum=1),
        "model": render("model_name", "string", "Light model preset", choices=tuple(LIGHT_MODEL_PRESETS)),
        "background": render("background", "colour", "Radiance where no object is hit, linear RGB"),
        "colour_space": field_of(Colorimetry, "space", "string", "Working colour space: sRGB (linear Rec.709), "
                                 "ACEScg, Rec.2020, Display P3"),
        "mode": render("mode", "string", "rgb, or spectral: colours as sampled spectra", choices=("rgb", "spectral")),
        **_MODEL_FLAGS,
        "spectral": {
            "start": grid("start", "First wavelength, nm", minimum=360.0, exclusiveMaximum=830.0),
            "end": grid("end", "Last wavelength, nm", exclusiveMinimum=360.0, maximum=830.0),
            "step": grid("step", "Wavelength step, nm", minimum=MIN_STEP),
            "observer": field_of(SpectralGrid, "observer", "string", "CIE 1931 2° or CIE 1964 10°",
                                 choices=tuple(OBSERVERS)),
            "upsampling": field_of(Colorimetry, "upsampling", "string", "RGB reflectance upsampling",
                                   choices=tuple(RGB_TO_SPECTRUM_METHODS)),
            "adaptation": field_of(Colorimetry, "adaptation", "string",
                                   "Chromatic adaptation to the working space's white",
                                   choices=tuple(CHROMATIC_ADAPTATION_TRANSFORMS)),
            "white": F("colour", None, "Scene white that RGB (1, 1, 1) lights stand for (default: the "
                       "working space's white)"),
        },
    }


def _output() -> dict[str, Any]:
    def output(name: str, kind: str, description: str, **options: Any) -> Field:
        return field_of(OutputSettings, name, kind, description, **options)

    return {
        "name": output("name", "string", "Base name of the output files"),
        "aovs": output("aovs", "aovs", "Write the AOV layers (as render --aovs): true or \"layers\", layers of "
                       "the one EXR part; \"parts\", a second part (beauty R, G, B, A, then aovs)"),
        "exposure": output("exposure", "number", "Exposure of the PNG in EV (stops)", bounds=_EXPOSURE),
        "display": output("display", "string", "Display transform of the PNG (phonglab displays lists them)",
                          choices=tuple(DISPLAYS)),
        "encoding": output("encoding", "string", "PNG encoding: srgb (piecewise sRGB curve), gamma2.2, "
                           "display-p3", choices=tuple(ENCODINGS)),
        "dither_seed": output("dither_seed", "integer", "Seeded dither before quantisation (same seed, same "
                              "bytes)", minimum=0),
        "white": F("number", None, "reinhard: luminance shown as white (default: the picture's maximum)",
                   bounds={"minimum": MIN_WHITE}),
        "ocio_config": F("string", None, "OpenColorIO config for the aces and ocio displays "
                         "(default ocio://cg-config-latest)"),
        "ocio_display": F("string", None, "OpenColorIO display"),
        "ocio_view": F("string", None, "OpenColorIO view"),
        "exr": {"half": output("exr_half", "boolean", "Write half floats (values beyond ±65504 are clamped)"),
                "compression": output("exr_compression", "string", "OpenEXR compression",
                                      choices=("none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a",
                                               "dwaa", "dwab"))},
        "png": {"bits": output("png_bits", "integer", "8 or 16 bits per channel", constraints={"enum": [8, 16]}),
                "exposure": F("number", None, "Exposure in EV (overrides output.exposure)", bounds=_EXPOSURE)},
    }


SCHEMA: dict[str, Any] = {
    "render": _render(),
    "camera": {
        "type": F("string", "perspective", "perspective or orthographic", ("perspective", "orthographic")),
        "position": F("vec3", REQUIRED, "Eye position, world units"),
        "look_at": F("vec3", (0.0, 0.0, 0.0), "Point imaged at the picture's centre"),
        "up": field_of(PerspectiveCamera, "up", "vec3", "World direction shown upwards"),
        "fov": field_of(PerspectiveCamera, "fov", "number", "Vertical field of view in degrees (perspective)",
                        bounds={"minimum": MIN_FOV, "maximum": 180.0 - MIN_FOV}),
        "height": field_of(OrthographicCamera, "height", "number", "View height in world units (orthographic)",
                           bounds=_POSITIVE),
    },
    "material": {
        "preset": F("string", None, "Start from a classic OpenGL material", tuple(GL_MATERIALS)),
        "ambient": _material_term("ambient", "R_a"),
        "diffuse": _material_term("diffuse", "R_d"),
        "specular": _material_term("specular", "R_s"),
        "emission": _material_term("emission", "E"),
        "shininess": F("number", None, f"σ ≥ 0 (default: the preset's, else {default_of(Material, 'shininess')})",
                       bounds=_NONNEGATIVE),
    },
    "lights": {
        "ambient": {"type": F("string", REQUIRED, "ambient"),
                    "colour": F("colour", REQUIRED, "I_a, linear RGB")},
        "directional": {"type": F("string", REQUIRED, "directional"),
                        "direction": F("vec3", REQUIRED, "Where the light travels"),
                        **_intensities(DirectionalLight)},
        "point": {"type": F("string", REQUIRED, "point"), "position": F("vec3", REQUIRED, "World units"),
                  **_intensities(PointLight), **_ATTENUATION},
        "spot": {"type": F("string", REQUIRED, "spot"), "position": F("vec3", REQUIRED, "World units"),
                 "direction": F("vec3", REQUIRED, "Spot axis s"),
                 "cutoff": field_of(SpotLight, "cutoff", "number", "Cone half-angle δ in degrees, [0, 90] or 180",
                                    constraints=_CUTOFF),
                 "exponent": field_of(SpotLight, "exponent", "number", "Spot exponent τ ≥ 0", bounds=_NONNEGATIVE),
                 **_intensities(SpotLight), **_ATTENUATION},
        "gl": _gl_light(),
    },
    "objects": {
        "sphere": {**_OBJECT_COMMON, "center": F("vec3", (0.0, 0.0, 0.0), "Centre, object units"),
                   "radius": F("number", 1.0, "Radius > 0, object units", bounds=_POSITIVE)},
        "plane": {**_OBJECT_COMMON, "point": F("vec3", (0.0, 0.0, 0.0), "A point of the plane"),
                  "normal": F("vec3", (0.0, 1.0, 0.0), "Front-side normal"),
                  "size": field_of(Plane, "size", "vec2", "Rectangle size (along u, v); absent: infinite plane",
                                   bounds=_POSITIVE)},
        "box": {**_OBJECT_COMMON, "center": F("vec3", (0.0, 0.0, 0.0), "Centre, object units"),
                "size": F("vec3", (1.0, 1.0, 1.0), "Edge lengths, object units", bounds=_POSITIVE)},
        "mesh": {**_OBJECT_COMMON,
                 "material": F("string", None, "Name of a [materials.NAME] table, for the faces no OBJ usemtl "
                               "names (required where there are such faces)"),
                 "path": F("string", REQUIRED, "OBJ/PLY/STL file, relative to the scene file; an OBJ's usemtl "
                           "groups take their MTL material, or the [materials.NAME] table of that name"),
                 "smooth": field_of(load_mesh, "smooth", "boolean",
                                    "Interpolated vertex normals (true) or flat faces (false)")},
    },
    "output": _output(),
}
"""Table → key → `Field` (or a nested table). ``lights`` and ``objects`` map each ``type`` to its table."""

SECTIONS: Final = ("render", "camera", "materials", "lights", "objects", "output")
"""The top-level tables of a scene."""


# ---------------------------------------------------------------------------------------------------------
# JSON Schema

_NUMBER = {"type": "number", "minimum": -FLOAT32_MAX, "maximum": FLOAT32_MAX}
_NUMBERS = {"type": "array", "items": _NUMBER}
_COLOUR_NUMBERS = {"type": "array", "items": {"type": "number", "minimum": -MAX_COLOUR, "maximum": MAX_COLOUR}}
_JSON_KINDS: dict[str, dict[str, Any]] = {
    "number": _NUMBER,
    "integer": {"type": "integer"},
    "boolean": {"type": "boolean"},
    "string": {"type": "string"},
    "vec2": {**_NUMBERS, "minItems": 2, "maxItems": 2},
    "vec3": {**_NUMBERS, "minItems": 3, "maxItems": 3},
    "vec4": {**_NUMBERS, "minItems": 4, "maxItems": 4},
    "colour": {"oneOf": [
        {**_COLOUR_NUMBERS, "minItems": 3, "maxItems": 3},
        {"type": "string", "description": "named illuminant (lights) or reflectance (materials)"},
        {"type": "object", "properties": {
            "illuminant": {"type": "string"},
            "blackbody": {"type": "number", "exclusiveMinimum": 0, "maximum": MAX_BLACKBODY},
            "reflectance": {"type": "string"}, "csv": {"type": "string"},
            "samples": {"type": "array", "minItems": 2, "items": {**_NUMBERS, "minItems": 2, "maxItems": 2}},
            "rgb": {**_COLOUR_NUMBERS, "minItems": 3, "maxItems": 3},
            "intensity": {"type": "number", "minimum": 0, "maximum": MAX_COLOUR},
            "normalise": {"type": "boolean"}}, "additionalProperties": False,
            "minProperties": 1}]},
    "scale": {"oneOf": [_NUMBER, {**_NUMBERS, "minItems": 3, "maxItems": 3}]},
    "aovs": {"oneOf": [{"type": "boolean"}, {"type": "string", "enum": list(AOV_LAYOUTS)}]},
}


def _json_table(fields: Mapping[str, Any]) -> dict[str, Any]:
    properties, required = {}, []
    for key, field in fields.items():
        if isinstance(field, Mapping):
            properties[key] = _json_table(field)
            continue
        entry = dict(_JSON_KINDS[field.kind], description=field.description)
        if "items" in entry:
            entry["items"] = {**entry["items"], **field.bounds}
        else:
            entry.update(field.bounds)
        entry.update(field.constraints)
        if field.choices:
            entry["enum"] = list(field.choices)
        if field.minimum is not None:
            entry["minimum"] = field.minimum
        if field.default is REQUIRED:
            required.append(key)
        elif field.default is not None:
            entry["default"] = list(field.default) if isinstance(field.default, tuple) else field.default
        properties[key] = entry
    schema: dict[str, Any] = {"type": "object", "properties": properties, "additionalProperties": False}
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
    """Return the scene file format as a JSON Schema (draft 2020-12), for editors."""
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

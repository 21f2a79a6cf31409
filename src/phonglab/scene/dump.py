"""A `Scene` written back as a scene document (`scene_to_dict`) or TOML text (`scene_to_toml`).

The document spells every value out, so that the loader reads it back to an equal scene: presets are resolved
(a material's four terms and shininess, the light model's flags), a light is written as the type it is (a
``gl`` light as the point, spot or directional light it became), a spectrum as its samples on the scene's
grid (``{samples = [[nm, value], …]}``, exact at the grid's wavelengths), a mesh as the file it was read from
(its absolute path). Numbers are written as Python's shortest round-tripping repr, which TOML keeps.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InputError
from ..geometry.camera import PerspectiveCamera
from ..geometry.objects import Box, Mesh, Plane, Sphere, Transform
from ..model.light_model import LIGHT_MODEL_PRESETS
from ..model.lights import AmbientLight, DirectionalLight, PointLight, SpotLight
from ..spectra import SpectralLight, Spectrum
from .schema import MODEL_FLAGS
from .types import OutputSettings, Scene

__all__ = ["scene_digest", "scene_to_dict", "scene_to_toml"]

_TERMS = ("ambient", "diffuse", "specular", "emission")
_LIGHT_TERMS = ("ambient", "diffuse", "specular")


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """The document `phonglab.scene.scene_from_dict` reads back to a scene equal to ``scene``.

    Raises
    ------
    InputError
        For what a scene file cannot say: a mesh built from arrays (keyed ``objects[i]``), a light model
        whose ``gl_limits`` is not its preset's (keyed ``render.model``).
    """
    return _document(scene, _mesh_file)


def scene_to_toml(scene: Scene) -> str:
    """`scene_to_dict` as TOML text: a scene file equal to ``scene`` when loaded."""
    lines: list[str] = []
    _toml_table(scene_to_dict(scene), (), None, lines)
    return "\n".join(lines).lstrip("\n") + "\n"


def scene_digest(scene: Scene) -> str:
    """The sha256 of a scene built in code: that of its `scene_to_dict` as a dict (`load.dict_digest`).

    A mesh built from arrays enters by the digest of its arrays and flags instead of a file.
    """
    from .load import dict_digest

    return dict_digest(_document(scene, _mesh_arrays))


def _document(scene: Scene, mesh: Any) -> dict[str, Any]:
    spectral = scene.spectral
    materials: Sequence[Any] = spectral.materials if spectral is not None else [m for _, m in scene.materials]
    lights: Sequence[Any] = spectral.lights if spectral is not None else scene.lights
    names = [name for name, _ in scene.materials]
    return {
        "render": _render(scene),
        "camera": _camera(scene.camera),
        "materials": {name: {**{term: _colour(getattr(material, term)) for term in _TERMS},
                             "shininess": material.shininess}
                      for name, material in zip(names, materials, strict=True)},
        "lights": [_light(light) for light in lights],
        "objects": _objects(scene.objects, names, mesh),
        "output": _output(scene.output),
    }


def _colour(value: object) -> object:
    """A triple as a list, a `Spectrum` as its samples."""
    if isinstance(value, Spectrum):
        return {"samples": [[float(nm), float(v)] for nm, v in zip(value.wavelengths, value.values, strict=True)]}
    return [float(c) for c in value]  # type: ignore[attr-defined]


def _render(scene: Scene) -> dict[str, Any]:
    settings = scene.render
    model = settings.model
    if LIGHT_MODEL_PRESETS[settings.model_name]().gl_limits != model.gl_limits:
        raise InputError(f"a scene file's {settings.model_name!r} model has gl_limits = "
                         f"{not model.gl_limits}; this light model cannot be written", key="render.model",
                         value=settings.model_name)
    flags = {key: getattr(model, key) for key in MODEL_FLAGS}
    flags["global_ambient"] = _colour(scene.spectral.global_ambient if scene.spectral is not None
                                      else model.global_ambient)
    table: dict[str, Any] = {"width": settings.width, "height": settings.height, "samples": settings.samples,
                             "model": settings.model_name, "mode": settings.mode,
                             "colour_space": settings.colour_space, "background": _colour(settings.background),
                             **flags}
    if scene.spectral is not None:
        colorimetry = scene.spectral.colorimetry
        grid = colorimetry.grid
        table["spectral"] = {"start": grid.start, "end": grid.end, "step": grid.step, "observer": grid.observer,
                             "upsampling": colorimetry.upsampling, "adaptation": colorimetry.adaptation,
                             "white": _colour(colorimetry.white)}
    return table


def _camera(camera: Any) -> dict[str, Any]:
    frame = {"position": list(camera.position), "look_at": list(camera.look_at), "up": list(camera.up)}
    if isinstance(camera, PerspectiveCamera):
        return {"type": "perspective", **frame, "fov": camera.fov}
    return {"type": "orthographic", **frame, "height": camera.height}


def _light(light: Any) -> dict[str, Any]:
    """A light (or a `SpectralLight`: its spectra where it has them) as a ``[[lights]]`` table."""
    spectra = {}
    if isinstance(light, SpectralLight):
        spectra = {term: getattr(light, term) for term in _LIGHT_TERMS if getattr(light, term) is not None}
        light = light.light
    if isinstance(light, AmbientLight):
        return {"type": "ambient", "colour": _colour(spectra.get("ambient", light.colour))}
    terms = {term: _colour(spectra.get(term, getattr(light, term))) for term in _LIGHT_TERMS}
    if isinstance(light, DirectionalLight):
        return {"type": "directional", "direction": list(light.direction), **terms}
    if isinstance(light, SpotLight):
        return {"type": "spot", "position": list(light.position), "direction": list(light.direction),
                "cutoff": light.cutoff, "exponent": light.exponent, "attenuation": list(light.attenuation), **terms}
    if isinstance(light, PointLight):
        return {"type": "point", "position": list(light.position), "attenuation": list(light.attenuation), **terms}
    raise InputError("not a light a scene file can hold", value=light)


def _objects(objects: tuple[Any, ...], names: list[str], mesh: Any) -> list[dict[str, Any]]:
    """The ``[[objects]]`` tables; the parts of one mesh file (one per MTL material) are one entry."""
    tables: list[dict[str, Any]] = []
    last_origin = None
    for index, shape in enumerate(objects):
        if isinstance(shape, Mesh) and shape.origin is not None and shape.origin is last_origin:
            continue
        table = _shape(shape, index, names, mesh)
        table.update(_transform(shape.transform))
        tables.append(table)
        last_origin = shape.origin if isinstance(shape, Mesh) else None
    return tables


def _shape(shape: Any, index: int, names: list[str], mesh: Any) -> dict[str, Any]:
    table: dict[str, Any]
    if isinstance(shape, Sphere):
        table = {"type": "sphere", "center": list(shape.center), "radius": shape.radius}
    elif isinstance(shape, Plane):
        table = {"type": "plane", "point": list(shape.point), "normal": list(shape.normal)}
        if shape.size is not None:
            table["size"] = list(shape.size)
    elif isinstance(shape, Box):
        table = {"type": "box", "center": list(shape.center), "size": list(shape.size)}
    elif isinstance(shape, Mesh):
        table = mesh(shape, f"objects[{index}]")
    else:
        raise InputError("not an object a scene file can hold", key=f"objects[{index}]", value=shape)
    material = shape.origin.material_id if isinstance(shape, Mesh) and shape.origin is not None \
        else shape.material_id
    if material is not None:
        table["material"] = names[material]
    if shape.back_material_id >= 0:
        table["back_material"] = names[shape.back_material_id]
    return table


def _mesh_file(shape: Mesh, key: str) -> dict[str, Any]:
    if shape.origin is None:
        raise InputError("a mesh built from arrays has no file a scene file can name (read it with load_mesh)",
                         key=key)
    return {"type": "mesh", "path": str(shape.origin.path), "smooth": shape.smooth}


def _mesh_arrays(shape: Mesh, key: str) -> dict[str, Any]:
    if shape.origin is not None:
        return _mesh_file(shape, key)
    digest = hashlib.sha256()
    for array in (shape.vertices, shape.faces, shape.vertex_normals):
        digest.update(np.asarray(array).tobytes())
    return {"type": "mesh", "arrays_sha256": digest.hexdigest(), "smooth": shape.smooth}


def _transform(transform: Transform) -> dict[str, Any]:
    return {"translate": list(transform.translate), "rotate": list(transform.rotate), "scale": list(transform.scale)}


def _output(output: OutputSettings) -> dict[str, Any]:
    table: dict[str, Any] = {"name": output.name, "aovs": output.aov_layout if output.aovs else False,
                             "exposure": output.exposure, "display": output.display, "encoding": output.encoding}
    if output.dither_seed is not None:
        table["dither_seed"] = output.dither_seed
    table.update(output.display_options)
    table["exr"] = {"half": output.exr_half, "compression": output.exr_compression}
    table["png"] = {"bits": output.png_bits}
    return table


# ---------------------------------------------------------------------------------------------------------
# TOML text: every table a [section] (an array of tables [[…]]), scalars and arrays on one line each, an
# array of arrays (a spectrum's samples) one inner array per line.

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _toml_table(table: dict[str, Any], path: tuple[str, ...], header: str | None, lines: list[str]) -> None:
    """Append ``table`` at key ``path`` under ``header`` (``None``: the document; said once it has keys)."""
    values = [(key, value) for key, value in table.items() if not isinstance(value, dict) and not _tables(value)]
    if header is not None and (values or not table or header.startswith("[[")):
        lines.extend(["", header])
    lines.extend(f"{_toml_key(key)} = {_toml_value(value)}" for key, value in values)
    for key, value in table.items():
        dotted = ".".join(map(_toml_key, (*path, key)))
        if isinstance(value, dict):
            _toml_table(value, (*path, key), f"[{dotted}]", lines)
        elif _tables(value):
            for item in value:
                _toml_table(item, (*path, key), f"[[{dotted}]]", lines)


def _tables(value: object) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(item, dict) for item in value)


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml_string(key)


def _toml_string(text: str) -> str:
    """A TOML basic string (JSON's escapes, which TOML shares, and DEL, which TOML does not allow bare)."""
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # shortest round-tripping; a scene's numbers are finite
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list) and value and all(isinstance(item, list) for item in value):
        return "[\n" + "".join(f"    {_toml_value(item)},\n" for item in value) + "]"
    if isinstance(value, list):
        return f"[{', '.join(map(_toml_value, value))}]"
    raise TypeError(f"no TOML form for {value!r}")

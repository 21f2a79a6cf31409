"""Scene files (TOML, or a dict through the API) → a validated `Scene`.

Every error is a `SceneError` that carries the file (``source``), the key path (``key``), the offending value
and the reason as data; its one line reads ``scene.toml: lights[2].cutoff: must be in [0, 90] or 180, got
120``. The value objects key their errors by their parameter names, and the loader, which knows where it
built each object, adds the table's key path and the file (`InputError.within`). The accepted keys and their
defaults are in `phonglab.scene.schema`.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._keys import set_key
from .._lookup import choose, suggest
from .._validate import PLAIN_NAME
from ..errors import NO_VALUE, InputError, SceneError
from ..geometry.camera import OrthographicCamera, PerspectiveCamera
from ..geometry.meshes import load_mesh, load_mesh_parts, mesh_materials
from ..geometry.mtl import MtlMaterial
from ..geometry.objects import Box, Plane, Sphere, Transform
from ..io.files import read_limited
from ..io.toml import parse_toml
from ..model.light_model import LIGHT_MODEL_PRESETS, LightModel
from ..model.lights import AmbientLight, DirectionalLight, PointLight, SpotLight, gl_spot_factor, light_from_gl
from ..model.materials import GL_MATERIALS, Material
from ..spaces import working_space
from ..spectra import Colorimetry, SpectralGrid, SpectralLight, SpectralMaterial, Spectrum, rgb_of
from .colours import SpectrumSpec, resolve_colour
from .schema import MAX_COLOUR, MAX_DEPTH, MODEL_FLAGS, SCHEMA, SECTIONS, json_schema, read_table
from .types import OutputSettings, RenderSettings, Scene, SpectralScene

__all__ = ["DEFAULT_SCENE", "SCHEMA", "Scene", "SceneError", "json_schema", "load_scene", "scene_from_dict",
           "scene_from_toml", "scene_with_output"]
# SCHEMA and json_schema are defined in .schema; callers that import them from here keep working.

DEFAULT_SCENE = Path(__file__).parent.parent / "data" / "scenes" / "default.toml"
"""The built-in default scene (``phonglab render`` with no scene file)."""


class _Context:
    """What the loader knows while it reads one scene: its label, its folder, its colorimetry."""

    def __init__(self, label: str, folder: Path) -> None:
        self.label = label
        self.folder = folder
        self.grid = SpectralGrid()
        self._colorimetry: Colorimetry | Callable[[], Colorimetry] = Colorimetry
        self.spectral = False

    @property
    def colorimetry(self) -> Colorimetry:
        """The scene's `Colorimetry`, built on first use: an RGB scene without spectra loads no colour-science."""
        if not isinstance(self._colorimetry, Colorimetry):
            self._colorimetry = self._colorimetry()
        return self._colorimetry

    def use_colorimetry(self, build: Callable[[], Colorimetry], *, now: bool) -> None:
        """Take the colorimetry ``build`` returns, built now or on first use of `colorimetry`."""
        self._colorimetry = build() if now else build

    def error(self, key: str | None, reason: str, value: object = NO_VALUE) -> SceneError:
        """A `SceneError` from this scene's file."""
        return SceneError(reason, key=key or None, value=value, source=self.label)

    def located(self, error: Exception, where: str | None) -> SceneError:
        """Return ``error``, raised by something built from the table at ``where``, as a `SceneError`.

        An `InputError`'s key is relative to that table and gets ``where`` in front; any other error (from
        code that does not raise `InputError`) is reported at ``where`` with its message as the reason.
        """
        if isinstance(error, InputError):
            return error.within(where, source=self.label, cls=SceneError)
        return self.error(where, str(error))

    def about(self, error: Exception, key: str) -> SceneError:
        """Return ``error``, raised for the single value at ``key``, as a `SceneError` keyed ``key``."""
        if isinstance(error, InputError):
            return self.error(key, error.reason, error.value)
        return self.error(key, str(error))

    def read(self, table: object, fields: Mapping[str, Any], where: str) -> dict[str, Any]:
        """`read_table` for the table at ``where``."""
        try:
            return read_table(table, fields)
        except InputError as error:
            raise self.located(error, where) from None

    def build(self, factory: Callable[..., Any], where: str, **kwargs: Any) -> Any:
        """Return ``factory(**kwargs)``, its errors keyed below ``where`` (the factory's parameter names)."""
        try:
            return factory(**kwargs)
        except (TypeError, ValueError) as error:
            raise self.located(error, where) from None

    def colour(self, value: Any, role: str, where: str) -> tuple[float, float, float] | Spectrum:
        """A checked colour value as a triple or `Spectrum`; in spectral mode a triple is also checked to upsample."""
        try:
            resolved = resolve_colour(value, role, self.grid, self.folder)
        except InputError as error:
            raise self.located(error, where) from None
        largest = float(np.max(np.abs(resolved.values if isinstance(resolved, Spectrum) else resolved)))
        if largest > MAX_COLOUR:
            raise self.error(where, f"must be at most {MAX_COLOUR:g} in magnitude (a light's and a material's "
                             "product must fit float32)", largest)
        if self.spectral and not isinstance(resolved, Spectrum):
            upsample = self.colorimetry.reflectance_from_RGB if role == "reflectance" else \
                self.colorimetry.light_from_RGB
            try:
                upsample(resolved)
            except (TypeError, ValueError) as error:
                raise self.about(error, where) from None
        return resolved

    def rgb(self, value: tuple[float, float, float] | Spectrum, role: str) -> tuple[float, float, float]:
        """The working-space triple of a resolved colour (the naive RGB stand-in of a spectrum)."""
        return value if not isinstance(value, Spectrum) else rgb_of(value, self.colorimetry, role)


def _render_settings(raw: object, context: _Context) -> tuple[RenderSettings, object]:
    """Read ``[render]`` and set up ``context``'s colorimetry.

    Returns the settings and the global ambient as given (a triple or `Spectrum`, or None for the preset's).
    """
    values = context.read({} if raw is None else raw, SCHEMA["render"], "render")
    colour_space = _colorimetry(raw.get("spectral", {}) if isinstance(raw, Mapping) else {}, values, context)
    context.spectral = values["mode"] == "spectral"
    background = context.colour(values["background"], "light", "render.background")
    flags = {key: values[key] for key in MODEL_FLAGS if values[key] is not None}
    global_ambient = None
    if values["global_ambient"] is not None:
        global_ambient = context.colour(values["global_ambient"], "light", "render.global_ambient")
        flags["global_ambient"] = context.rgb(global_ambient, "light")
    model = context.build(LIGHT_MODEL_PRESETS[values["model"]], "render", **flags)
    settings = RenderSettings(colour_space=colour_space, width=values["width"],
                              height=values["height"], samples=values["samples"], model_name=values["model"],
                              model=model, background=context.rgb(background, "light"), mode=values["mode"])
    return settings, global_ambient


def _colorimetry(raw: object, render: dict[str, Any], context: _Context) -> str:
    """Read ``[render.spectral]`` and ``render.colour_space`` into ``context.colorimetry``.

    Returns the working space's canonical name.
    """
    where = "render.spectral"
    values = context.read(raw, SCHEMA["render"]["spectral"], where)
    try:
        space = working_space(render["colour_space"])
    except (TypeError, ValueError) as error:
        raise context.about(error, "render.colour_space") from None
    grid = context.build(SpectralGrid, where, start=values["start"], end=values["end"], step=values["step"],
                         observer=values["observer"])
    white = None
    if values["white"] is not None:
        if not isinstance(values["white"], SpectrumSpec):
            raise context.error(f"{where}.white", "expected a spectrum", values["white"])
        try:
            white = resolve_colour(values["white"], "light", grid, context.folder)
        except InputError as error:
            raise context.located(error, f"{where}.white") from None
    context.grid = grid

    def build() -> Colorimetry:
        colorimetry: Colorimetry = context.build(Colorimetry, where, grid=grid, space=space, white=white,
                                                 adaptation=values["adaptation"], upsampling=values["upsampling"])
        return colorimetry

    # Defaults in an RGB scene cannot fail: built when a spectrum needs it. Anything given is checked now.
    context.use_colorimetry(build, now=bool(raw) or render["mode"] == "spectral")
    return space.name


def _camera(raw: object, context: _Context) -> PerspectiveCamera | OrthographicCamera:
    if raw is None:
        raise context.error("camera", "required table is missing")
    values = context.read(raw, SCHEMA["camera"], "camera")
    common = {"position": values["position"], "look_at": values["look_at"], "up": values["up"]}
    if values["type"] == "perspective":
        return context.build(PerspectiveCamera, "camera", **common, fov=values["fov"])  # type: ignore[no-any-return]
    return context.build(OrthographicCamera, "camera", **common, height=values["height"])  # type: ignore[no-any-return]


_MATERIAL_TERMS = (("ambient", "reflectance"), ("diffuse", "reflectance"), ("specular", "reflectance"),
                   ("emission", "light"))


def _materials(raw: object, context: _Context) -> tuple[tuple[tuple[str, Material], ...],
                                                        tuple[SpectralMaterial, ...]]:
    """Read ``[materials.NAME]``: ((name, RGB `Material`), …) and the parallel `SpectralMaterial`s."""
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise context.error("materials", "expected a table of [materials.NAME] tables", raw)
    materials, spectral = [], []
    for name, table in raw.items():
        where = f"materials.{name}"
        values = context.read(table, SCHEMA["material"], where)
        base = GL_MATERIALS[values["preset"]] if values["preset"] is not None else Material()
        terms = {term: getattr(base, term) if values[term] is None else context.colour(values[term], role,
                                                                                       f"{where}.{term}")
                 for term, role in _MATERIAL_TERMS}
        shininess = base.shininess if values["shininess"] is None else values["shininess"]
        rgb = {term: context.rgb(terms[term], role) for term, role in _MATERIAL_TERMS}
        materials.append((name, context.build(Material, where, **rgb, shininess=shininess)))
        spectral.append(context.build(SpectralMaterial, where, **terms, shininess=shininess))
    return tuple(materials), tuple(spectral)


_LIGHT_FACTORIES: dict[str, Callable[..., Any]] = {
    "ambient": AmbientLight,
    "directional": DirectionalLight,
    "point": PointLight,
    "spot": SpotLight,
    "gl": light_from_gl,
}


def _typed_entries(raw: object, section: str, context: _Context) -> Iterator[tuple[str, str, Mapping[str, Any]]]:
    """Yield (key path, type, table) for each table of an array of tables with a ``type`` key."""
    if raw is None:
        return
    if not isinstance(raw, list):
        raise context.error(section, f"expected an array of tables ([[{section}]])", raw)
    for index, table in enumerate(raw):
        where = f"{section}[{index}]"
        if not isinstance(table, Mapping):
            raise context.error(where, "expected a table", table)
        if "type" not in table:
            raise context.error(f"{where}.type", "required key is missing")
        try:
            kind = choose(table["type"], SCHEMA[section], None, key=f"{where}.type")
        except InputError as error:
            raise context.located(error, None) from None
        yield where, kind, table


_LIGHT_COLOURS = ("colour", "ambient", "diffuse", "specular")


def _lights(raw: object, context: _Context) -> tuple[tuple[Any, ...], tuple[SpectralLight, ...]]:
    """Read ``[[lights]]``: the RGB light objects and the parallel `SpectralLight`s."""
    lights, spectral = [], []
    for where, kind, table in _typed_entries(raw, "lights", context):
        values = context.read(table, SCHEMA["lights"][kind], where)
        del values["type"]
        given = {key: context.colour(values[key], "light", f"{where}.{key}")
                 for key in _LIGHT_COLOURS if values.get(key) is not None}
        rgb = {key: context.rgb(value, "light") for key, value in given.items()}
        light = context.build(_LIGHT_FACTORIES[kind], where, **{**values, **rgb})
        lights.append(light)
        spectral.append(_spectral_light(light, kind, given, values))
    return tuple(lights), tuple(spectral)


def _spectral_light(light: Any, kind: str, given: dict[str, Any], values: dict[str, Any]) -> SpectralLight:
    """Return the spectral counterpart of ``light``.

    A ``gl`` light with w = 0 has its constant spot factor folded into its colours (`gl_spot_factor`); its
    spectra get the same factor.
    """
    if isinstance(light, AmbientLight):
        return SpectralLight(light, ambient=given["colour"])
    factor = 1.0
    if kind == "gl":
        factor = gl_spot_factor(values["position"], values["spot_direction"], values["spot_cutoff"],
                                values["spot_exponent"])
    terms = {key: value.scaled(factor) if isinstance(value, Spectrum) and factor != 1.0 else value
             for key, value in given.items()}
    return SpectralLight(light, **terms)


class _MaterialTable:
    """The scene's materials while its objects are read.

    First the ``[materials]`` tables, then each MTL material a mesh uses (once per name), unless a
    ``[materials.NAME]`` table of its name overrides it.
    """

    def __init__(self, materials: tuple[tuple[str, Material], ...], spectral: tuple[SpectralMaterial, ...],
                 model: LightModel, context: _Context) -> None:
        self.materials, self.spectral = list(materials), list(spectral)
        self.index = {name: i for i, (name, _) in enumerate(materials)}
        self.given = dict(self.index)  # the [materials.NAME] tables alone
        self.read: dict[str, MtlMaterial] = {}
        self.model, self.context = model, context

    def id_of(self, name: str, key: str) -> int:
        """The id of the ``[materials.NAME]`` table ``name``, or a `SceneError` keyed ``key``."""
        try:
            return self.index[choose(name, self.given, "material", key=key)]
        except InputError as error:
            raise self.context.located(error, None) from None

    def usemtl_id(self, name: str, library: Mapping[str, MtlMaterial], where: str) -> int:
        """The id of an OBJ's ``usemtl name`` at ``where`` (``FILE:LINE``): the scene's table, else the MTL's."""
        if name in self.given:
            return self.index[name]
        if name not in library:
            raise SceneError("no such material in the OBJ's MTL files or the scene's [materials]", key="usemtl",
                             value=name, source=where)
        mtl = library[name]
        if name in self.read:
            if self.read[name] != mtl:
                raise SceneError(f"differs from the material of this name at {self.read[name].location()}; a "
                                 f"[materials.{name!r}] table would replace both", key="newmtl", value=name,
                                 source=mtl.location())
            return self.index[name]
        material, spectral = _mtl_material(mtl, self.model, self.context)
        self.read[name], self.index[name] = mtl, len(self.materials)
        self.materials.append((name, material))
        self.spectral.append(spectral)
        return self.index[name]


def _mtl_material(mtl: MtlMaterial, model: LightModel, context: _Context) -> tuple[Material, SpectralMaterial]:
    """``mtl``'s terms as a `Material` and a `SpectralMaterial` (its colours upsampled like any RGB triple)."""
    terms: dict[str, Any] = mtl.terms()
    try:
        for term, role in _MATERIAL_TERMS:
            terms[term] = context.colour(terms[term], role, term)
        material = Material(**{term: context.rgb(terms[term], role) for term, role in _MATERIAL_TERMS},
                            shininess=terms["shininess"])
        model.check_material(material)
        return material, SpectralMaterial(**terms)
    except InputError as error:  # keyed by the term: name the MTL statement and its line instead
        term = error.key or ""
        raise SceneError(error.reason, key=mtl.statement(term), value=error.value,
                         source=mtl.location(term)) from None


def _objects(raw: object, table: _MaterialTable, context: _Context) -> tuple[Any, ...]:
    objects: list[Any] = []
    for where, kind, entry in _typed_entries(raw, "objects", context):
        values = context.read(entry, SCHEMA["objects"][kind], where)
        names = {"material_id": values.pop("material"), "back_material_id": values.pop("back_material")}
        ids = {id_key: None if name is None else table.id_of(name, f"{where}.{id_key.removesuffix('_id')}")
               for id_key, name in names.items()}
        transform = context.build(Transform, where, translate=values.pop("translate"),
                                  rotate=values.pop("rotate"), scale=values.pop("scale"))
        del values["type"]
        if kind == "mesh":
            objects.extend(_mesh(values, ids, transform, where, table, context))
            continue
        factory = {"sphere": Sphere, "plane": Plane, "box": Box}[kind]
        back = -1 if ids["back_material_id"] is None else ids["back_material_id"]
        objects.append(context.build(factory, where, **values, material_id=ids["material_id"],
                                     back_material_id=back, transform=transform))
    return tuple(objects)


def _mesh(values: dict[str, Any], ids: dict[str, int | None], transform: Transform, where: str,
          table: _MaterialTable, context: _Context) -> tuple[Any, ...]:
    """A mesh entry's `Mesh` objects: one, or one per material its OBJ's ``usemtl`` groups use."""
    path = Path(values["path"])
    path = path if path.is_absolute() else context.folder / path
    if not path.is_file():
        raise context.error(f"{where}.path", "no such mesh file", values["path"])
    back = -1 if ids["back_material_id"] is None else ids["back_material_id"]
    common = {"smooth": values["smooth"], "back_material_id": back, "transform": transform}
    statements = None
    if path.suffix.lower() == ".obj":
        try:
            statements = mesh_materials(path)
        except ValueError as error:
            raise context.located(error, where) from None
    if not statements or not statements.uses:
        if ids["material_id"] is None:
            raise context.error(f"{where}.material", "required key is missing")
        return (context.build(load_mesh, where, path=path, material_id=ids["material_id"], **common),)
    try:
        library = statements.read_libraries(path.parent, values["path"])
    except InputError as error:
        raise error.within(None, cls=SceneError) from None
    materials = {name: table.usemtl_id(name, library, f"{values['path']}:{line}")
                 for name, line in statements.uses}
    try:
        return load_mesh_parts(path, materials, material_id=ids["material_id"], **common)
    except InputError as error:
        if error.key == "material_id":
            raise context.error(f"{where}.material", "required key is missing (faces come before the first "
                                "usemtl)") from None
        raise context.located(error, where) from None
    except ValueError as error:
        raise context.located(error, where) from None


_DISPLAY_OPTIONS = ("white", "ocio_config", "ocio_display", "ocio_view")


def _output(raw: object, context: _Context) -> OutputSettings:
    raw = {} if raw is None else raw
    values = context.read(raw, SCHEMA["output"], "output")
    assert isinstance(raw, Mapping)  # read() raised otherwise
    exr = context.read(raw.get("exr", {}), SCHEMA["output"]["exr"], "output.exr")
    png = context.read(raw.get("png", {}), SCHEMA["output"]["png"], "output.png")
    if png["bits"] not in (8, 16):
        raise context.error("output.png.bits", "must be 8 or 16", png["bits"])
    name = values["name"]
    if not PLAIN_NAME.fullmatch(name):
        raise context.error("output.name", "must be a plain file name (letters, digits, . _ -)", name)
    return OutputSettings(
        name=name, exr_half=exr["half"], exr_compression=exr["compression"], aovs=values["aovs"] is not False,
        aov_layout=values["aovs"] if isinstance(values["aovs"], str) else "layers",
        png_bits=png["bits"],
        exposure=values["exposure"] if png["exposure"] is None else png["exposure"], display=values["display"],
        encoding=values["encoding"], dither_seed=values["dither_seed"],
        display_options=tuple((key, values[key]) for key in _DISPLAY_OPTIONS if values[key] is not None))


def output_settings(table: object, *, label: str) -> OutputSettings:
    """Validate an ``[output]`` table alone (``phonglab display``'s options); errors name ``label``."""
    return _output(table, _Context(label, Path.cwd()))


def _check_gl_limits(model: LightModel, materials: tuple[tuple[str, Material], ...], lights: tuple[Any, ...],
                     context: _Context) -> None:
    """OpenGL's parameter limits (`LightModel.check_material`, `LightModel.check_light`), at load time."""
    for name, material in materials:
        context.build(model.check_material, f"materials.{name}", material=material)
    for index, light in enumerate(lights):
        context.build(model.check_light, f"lights[{index}]", light=light)


def _check_depth(data: Mapping[str, Any], context: _Context) -> None:
    """Refuse tables and arrays nested deeper than `MAX_DEPTH` (the deepest scene key is 5 levels down)."""
    pending: list[tuple[object, str, int]] = [(data, "", 0)]
    while pending:
        value, where, depth = pending.pop()
        if depth > MAX_DEPTH:
            raise context.error(where, f"tables and arrays nested more than {MAX_DEPTH} deep")
        if isinstance(value, Mapping):
            pending.extend((item, f"{where}.{key}" if where else str(key), depth + 1) for key, item in value.items())
        elif isinstance(value, (list, tuple)):
            pending.extend((item, f"{where}[{index}]", depth + 1) for index, item in enumerate(value))


def _canonical(value: object) -> object:
    """``value`` with every table's keys sorted (a dict's hash must not depend on its key order)."""
    if isinstance(value, Mapping):
        return [(str(key), _canonical(item)) for key, item in sorted(value.items(), key=lambda kv: str(kv[0]))]
    if isinstance(value, (list, tuple)):
        return [_canonical(item) for item in value]
    return value


def dict_digest(data: Mapping[str, Any]) -> str:
    """The sha256 a scene given as a dict records: hex digest of its canonical (key-sorted) form."""
    return hashlib.sha256(repr(_canonical(data)).encode()).hexdigest()


def scene_from_dict(data: Mapping[str, Any], *, label: str = "<scene>", folder: Path | None = None,
                    sha256: str | None = None, source: Path | None = None) -> Scene:
    """Validate a scene given as a dict (the TOML document's structure).

    Parameters
    ----------
    data
        The scene tables.
    label
        Where the scene came from, the ``source`` of its errors (the file name for files).
    folder
        Folder that relative mesh and CSV paths resolve against (default: the current folder).
    sha256
        Hex digest to record (default: that of the canonical dict).
    source
        The scene file to record, if any.

    Raises
    ------
    SceneError
        For anything wrong, with ``source=label``, the key path and the value.
    """
    context = _Context(label, folder or Path.cwd())
    if not isinstance(data, Mapping):
        raise context.error(None, "expected a table of sections", data)
    _check_depth(data, context)
    for key in data:
        if key not in SECTIONS:
            raise context.error(key, f"unknown section{suggest(key, SECTIONS)}")
    render, global_ambient = _render_settings(data.get("render"), context)
    camera = _camera(data.get("camera"), context)
    materials, spectral_materials = _materials(data.get("materials"), context)
    lights, spectral_lights = _lights(data.get("lights"), context)
    _check_gl_limits(render.model, materials, lights, context)
    table = _MaterialTable(materials, spectral_materials, render.model, context)
    objects = _objects(data.get("objects"), table, context)
    materials, spectral_materials = tuple(table.materials), tuple(table.spectral)
    output = _output(data.get("output"), context)
    if sha256 is None:
        sha256 = dict_digest(data)
    spectral = None
    if render.mode == "spectral":
        ambient = global_ambient if global_ambient is not None else render.model.global_ambient
        spectral = SpectralScene(context.colorimetry, spectral_materials, spectral_lights, ambient)
    return Scene(camera, materials, lights, objects, render, output, source, sha256, spectral)


def scene_with_output(scene: Scene, data: Mapping[str, Any], *, label: str = "<scene>",
                      sha256: str | None = None, source: Path | None = None) -> Scene:
    """`scene_from_dict` of ``data``, a document equal to the one ``scene`` was read from but for its ``[output]``.

    Only that table is read (the rest is ``scene``'s, valid already): the same scene, or for a bad ``[output]``
    the same error, as ``scene_from_dict(data, label=label, sha256=sha256, source=source)`` at a small part of
    its cost (the jobs of an exposure or display sweep).

    Raises
    ------
    SceneError
        For anything wrong in ``data``'s ``[output]``, with ``source=label``, the key path and the value.
    """
    context = _Context(label, Path.cwd())
    raw = data.get("output")
    _check_depth({} if raw is None else {"output": raw}, context)
    output = _output(raw, context)
    return dataclasses.replace(scene, output=output, source=source,
                               sha256=dict_digest(data) if sha256 is None else sha256)


def load_scene(path: str | Path, overrides: Mapping[tuple[str | int, ...], object] | None = None) -> Scene:
    """Read and validate a TOML scene file; relative paths in it resolve against its folder.

    ``overrides`` maps key paths such as ``("render", "width")`` or ``("lights", 0, "diffuse")`` to values set
    on the document before it is validated (the command line's options); errors then say so after the file
    name.
    """
    path = Path(path)
    return scene_from_toml(read_limited(path, "scene", SceneError), label=path.name,
                           folder=path.resolve().parent, source=path, overrides=overrides)


def scene_from_toml(content: bytes, *, label: str, folder: Path | None = None, source: Path | None = None,
                    overrides: Mapping[tuple[str | int, ...], object] | None = None) -> Scene:
    """Validate a scene given as TOML text (a file's, or standard input's).

    Parameters
    ----------
    content
        The UTF-8 TOML text.
    label
        What to call it in errors (the file name, ``<stdin>``).
    folder
        Folder that relative mesh and CSV paths resolve against (default: the current folder).
    source
        The scene file to record, if any.
    overrides
        Key path → value, as for `load_scene`; missing tables are made, array elements must exist.

    Raises
    ------
    SceneError
        For anything wrong; ``sha256`` is that of ``content``.
    """
    data = parse_toml(content, label, SceneError)
    label = f"{label} (with command-line options)" if overrides else label
    for keys, value in (overrides or {}).items():
        try:
            set_key(data, tuple(keys), value)
        except InputError as error:
            raise error.within(source=label, cls=SceneError) from None
    return scene_from_dict(data, label=label, folder=folder, sha256=hashlib.sha256(content).hexdigest(),
                           source=source)

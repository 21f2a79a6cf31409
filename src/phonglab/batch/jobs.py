r"""Jobs files: scenes, overrides, sweeps and name templates, read into validated `Job` values.

A *jobs file* (TOML) names scenes and the changes to make to them; every job is one scene document with
overrides applied, validated by `scene_from_dict` and rendered to ``OUTDIR/<name>.exr`` and
``OUTDIR/<name>.png``::

    scenes = ["default", "desk.toml"]        # relative to the jobs file; "default": the built-in scene
    name = "{scene}-s{materials.teapot.shininess}-ev{output.exposure}"
    aovs = false                             # EXR AOV layers, as `phonglab render --aovs`

    [set]                                    # applied to every job
    render.width = 320
    render.height = 180

    [grid]                                   # every combination (first key varies slowest)
    materials.teapot.shininess = [4, 16, 64, 128]
    output.exposure = [-1, 0, 1]

    [zip]                                    # the i-th values together (equal lengths)
    "camera.position" = [[0, 4, 9], [3, 4, 8]]
    "lights[0].diffuse" = [[1, 1, 1], [2, 2, 2]]

    [[jobs]]                                 # more bases, each with its own overrides
    scene = "default"
    name = "closeup-{index}"                 # optional, replaces the top-level template
    sweep = false                            # optional: this entry is one job, not swept
    set = { "camera.fov" = 20 }

The jobs are: for each base (every entry of ``scenes``, then every ``[[jobs]]`` entry), for each point of
``grid`` × ``zip``, the base scene with ``set``, then the entry's ``set``, then the point's values applied.
Keys are dotted paths into the scene document, with ``[i]`` for array elements (``lights[0].diffuse``,
``objects[2].radius``, ``camera.position[1]``); bare TOML dotted keys and quoted keys mean the same.

Names: the template substitutes ``{scene}`` (the scene file's stem, or ``default``), ``{index}`` (the job's
position in the batch, zero-padded) and ``{KEY}`` (the job's value of any dotted key, written as file-name-safe
text: ``4``, ``0.5``, ``-1``, arrays joined by ``_``, other characters replaced by ``_``). There is no other
syntax: nothing in a jobs file is ever evaluated. A template or name that could leave OUTDIR (``/``, ``\``,
``..``, anything but letters, digits, ``.``, ``_``, ``-`` and placeholders) is rejected, and so is a template
that gives two jobs the same file.

Every problem with the jobs file, or with a job's scene (GL limits included), is found before anything renders
and raised as a `JobsError` (an `InputError`) carrying the file, the key and the value as data; the command
line prints it on one line and exits 2.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import itertools
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from .._lookup import suggest
from .._validate import as_flag
from ..errors import NO_VALUE, InputError, JobsError
from ..io.toml import read_toml
from .keys import flatten_keys, format_key, parse_key
from .names import DEFAULT_TEMPLATE, Template, job_name, parse_template, sanitise

if TYPE_CHECKING:  # the scene loader loads with the first job
    from ..scene import Scene

__all__ = ["MAX_JOBS", "Job", "JobsError", "canonical_json", "load_jobs", "sanitise"]

_TOP_KEYS = ("scenes", "name", "aovs", "set", "grid", "zip", "jobs")
_ENTRY_KEYS = ("scene", "name", "set", "sweep")
_SHADING_TABLES, _OBJECT_MATERIAL_KEYS = ("output", "materials", "lights"), ("material", "back_material")
_TRACED_RENDER_KEYS = ("width", "height", "samples")  # what Job.trace_key keeps of [render]
_SCENES_KEPT = 16
"""Validated scenes `load_jobs` keeps for the jobs after them (one of the default scene is about 160 kB)."""
MAX_JOBS = 100_000
"""The most jobs a batch may have (each is validated before anything renders: a sweep of 10¹² points would
never start)."""


@dataclasses.dataclass(frozen=True)
class Job:
    """One render of a batch.

    Attributes
    ----------
    index
        Position in the batch, from 0.
    name
        Base name of the output files, ``OUTDIR/<name>.exr`` and ``OUTDIR/<name>.png``.
    scene
        The scene reference as the jobs file gives it (``"default"`` or a path).
    doc
        The scene document (the TOML tables) with the job's overrides applied and ``output.name`` set.
    folder
        Absolute folder that relative paths in ``doc`` resolve against; None for the built-in scene's
        folder (resolved where the job runs, so cluster workers use their own installation).
    source_name
        The scene file's name, recorded in the files' provenance.
    overrides
        Every override applied, dotted key → value (``set``, the entry's ``set``, then the sweep point).
    sweep
        The sweep point's values alone, dotted key → value.
    aovs
        Write the EXR AOV layers.
    id
        SHA-256 of the document, the options and the phonglab version: what resume matches records by.
    """

    index: int
    name: str
    scene: str
    doc: dict[str, Any]
    folder: str | None
    source_name: str
    overrides: dict[str, Any]
    sweep: dict[str, Any]
    aovs: bool
    id: str

    @functools.cached_property
    def scene_sha256(self) -> str:
        """SHA-256 of the job's canonical scene document (recorded as the files' ``scene_sha256``)."""
        return hashlib.sha256(canonical_json(self.doc).encode()).hexdigest()

    @functools.cached_property
    def render_key(self) -> str:
        """SHA-256 of what the job's render depends on: its document without ``[output]``, folder and AOVs.

        Jobs with the same key differ only in how their files are written (names, exposure, display,
        encoding, PNG bits, dither, EXR options): a batch renders them once (`phonglab.batch.run.render_groups`).
        """
        doc = {key: value for key, value in self.doc.items() if key != "output"}
        text = canonical_json({"doc": doc, "folder": self.folder, "aovs": self.aovs})
        return hashlib.sha256(text.encode()).hexdigest()

    @functools.cached_property
    def trace_key(self) -> str:
        """SHA-256 of what the job's primary hits depend on: camera, objects' geometry, picture size, folder.

        That is its document without ``[output]``, ``[materials]``, ``[[lights]]``, the objects' ``material``
        and ``back_material`` and ``[render]`` but for ``width``, ``height`` and ``samples``; and its folder.
        A batch traces jobs with one key once and shades that per render key (`phonglab.batch.run.render_groups`).
        """
        doc = {key: value for key, value in self.doc.items() if key not in _SHADING_TABLES}
        if isinstance(doc.get("render"), dict):
            doc["render"] = {key: doc["render"][key] for key in _TRACED_RENDER_KEYS if key in doc["render"]}
        if isinstance(doc.get("objects"), list):
            doc["objects"] = [{key: value for key, value in entry.items() if key not in _OBJECT_MATERIAL_KEYS}
                              if isinstance(entry, dict) else entry for entry in doc["objects"]]
        text = canonical_json({"doc": doc, "folder": self.folder})
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def scene_folder(self) -> Path:
        """The folder relative paths in `doc` resolve against, where this process runs."""
        return Path(self.folder) if self.folder is not None else builtin_folder()

    def load_scene(self, label: str, like: Scene | None = None) -> Scene:
        """The job's scene (`doc` validated, errors naming ``label``), recording `scene_sha256` and `source_name`.

        ``like``: the scene of a job with the same `render_key`, whose document differs from this one's in
        ``[output]`` alone: only that table is read then (`phonglab.scene.load.scene_with_output`), to the same
        scene or the same error.

        Raises
        ------
        SceneError
            For anything wrong with the scene, with ``source=label``.
        """
        from ..scene.load import scene_from_dict, scene_with_output

        provenance = {"label": label, "sha256": self.scene_sha256, "source": Path(self.source_name)}
        if like is not None:
            return scene_with_output(like, self.doc, **provenance)
        return scene_from_dict(self.doc, folder=self.scene_folder, **provenance)


_Change = tuple[str, str, tuple[str | int, ...], Any]
"""One override: where the jobs file gives it, its dotted key, the key's path and the value."""


@dataclasses.dataclass(frozen=True)
class _SceneFile:
    """A scene reference of the jobs file, read and validated."""

    ref: str
    doc: dict[str, Any]
    folder: str | None
    source_name: str
    stem: str


@dataclasses.dataclass(frozen=True)
class _Base:
    """A scene and the overrides of one ``scenes`` or ``[[jobs]]`` entry, before the sweep."""

    scene: _SceneFile
    overrides: tuple[_Change, ...]
    template: Template
    swept: bool


def canonical_json(value: Any) -> str:
    """Compact JSON with sorted keys: the text that job ids and scene hashes are computed from."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False, default=str)


def builtin_folder() -> Path:
    """The folder of the built-in scene, where its relative paths resolve."""
    from ..scene import DEFAULT_SCENE

    return DEFAULT_SCENE.resolve().parent


# ---------------------------------------------------------------------------------------------------------
# Reading the document


class _Reader:
    """Reads one jobs document, raising `JobsError` with its label as the source."""

    def __init__(self, label: str, folder: Path) -> None:
        self.label = label
        self.folder = folder
        self._scenes: dict[str, _SceneFile] = {}

    def error(self, where: str, reason: str, value: Any = NO_VALUE) -> JobsError:
        return JobsError(reason, key=where or None, value=value, source=self.label)

    def table(self, value: Any, where: str, allowed: Sequence[str]) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.error(where, "expected a table", value)
        for key in value:
            if key not in allowed:
                raise self.error(f"{where}.{key}" if where else key, f"unknown key{suggest(key, allowed, n=1)}")
        return value

    def array(self, value: Any, where: str, what: str) -> list[Any]:
        if not isinstance(value, list):
            raise self.error(where, f"expected an array of {what}", value)
        return value

    def flag(self, value: Any, where: str) -> bool:
        try:
            return as_flag(value, where)
        except InputError as error:
            raise error.within(source=self.label, cls=JobsError) from None

    def key(self, text: str, where: str) -> tuple[str | int, ...]:
        try:
            path = parse_key(text)
        except InputError as error:
            raise error.within(where, source=self.label, cls=JobsError) from None
        if path == ("output", "name"):
            raise self.error(where, "output.name is set by the name template; use name = \"...\"")
        return path

    def overrides(self, value: Any, where: str) -> list[_Change]:
        """``(where, dotted key, path, value)`` for each leaf of a ``set`` table."""
        if value is None:
            return []
        if not isinstance(value, Mapping):
            raise self.error(where, "expected a table of dotted keys", value)
        return [(f"{where}.{dotted}", dotted, self.key(dotted, f"{where}.{dotted}"), leaf)
                for dotted, leaf in flatten_keys(value)]

    def scene(self, ref: Any, where: str) -> _SceneFile:
        """The scene ``ref`` names, read and validated once per batch."""
        cache_key = ref if isinstance(ref, str) else repr(ref)
        if cache_key not in self._scenes:
            self._scenes[cache_key] = _read_scene(self, ref, where)
        return self._scenes[cache_key]


def _read_document(jobs: str | os.PathLike[str] | Mapping[str, Any],
                   base_folder: str | os.PathLike[str] | None) -> tuple[Mapping[str, Any], _Reader]:
    if isinstance(jobs, Mapping):
        folder = Path(base_folder) if base_folder is not None else Path.cwd()
        return jobs, _Reader("<jobs>", folder.resolve())
    path = Path(jobs)
    data, _ = read_toml(path, "jobs", JobsError)
    return data, _Reader(path.name, path.resolve().parent)


# ---------------------------------------------------------------------------------------------------------
# Scenes and overrides


def _validate_scene(doc: dict[str, Any], source: str, folder: Path) -> None:
    """Validate a scene document as `scene_from_dict` does (GL limits included).

    Its errors become `JobsError` whose source is ``source``: the jobs file and where in it the scene is.
    """
    from ..scene import scene_from_dict

    try:
        scene_from_dict(doc, label=source, folder=folder)
    except InputError as error:
        raise error.within(cls=JobsError) from None


def _read_scene(reader: _Reader, ref: Any, where: str) -> _SceneFile:
    """Read and validate the scene file ``ref`` (or the built-in scene for ``"default"``)."""
    from ..scene import DEFAULT_SCENE

    if not isinstance(ref, str) or not ref:
        raise reader.error(where, "expected a scene file path or \"default\"", ref)
    builtin = ref == "default"
    path = DEFAULT_SCENE if builtin else reader.folder / ref
    try:
        doc, _ = read_toml(path, "scene", JobsError)
    except JobsError as error:
        raise error.within(where, source=reader.label) from None
    folder = path.resolve().parent
    _validate_scene(doc, f"{reader.label}: {where}: {path.name}", folder)
    return _SceneFile(ref, doc, None if builtin else str(folder), path.name, "default" if builtin else path.stem)


def _fixed_tables() -> frozenset[tuple[str, ...]]:
    """Scene tables that may be created when an override names a key the scene leaves at its default."""
    from ..scene import SCHEMA

    tables = set()
    for section in ("render", "camera", "output"):
        tables.add((section,))
        tables.update((section, key) for key, field in SCHEMA[section].items() if isinstance(field, Mapping))
    return frozenset(tables)


def _missing(reader: _Reader, where: str, scene: _SceneFile, path: tuple[str | int, ...], depth: int,
             node: Any) -> JobsError:
    prefix = format_key(path[: depth + 1])
    hint = ""
    if isinstance(path[depth], int) and isinstance(node, list):
        hint = f" (it has {len(node)})"
    elif isinstance(node, Mapping):
        hint = suggest(str(path[depth]), node, n=1)
    return reader.error(where, f"the scene {scene.ref!r} has no {prefix}{hint}")


def _apply(reader: _Reader, scene: _SceneFile, doc: dict[str, Any], change: _Change,
           fixed: frozenset[tuple[str, ...]]) -> None:
    """Set the change's key path to its value in ``doc``.

    The tables and array elements on the way must exist, except the fixed sections (``render``, ``camera``,
    ``output``, ``output.exr``, ``output.png``).
    """
    where, _, path, value = change
    node: Any = doc
    for depth, segment in enumerate(path):
        last = depth == len(path) - 1
        if isinstance(segment, int):
            if not isinstance(node, list) or not 0 <= segment < len(node):
                raise _missing(reader, where, scene, path, depth, node)
        elif not isinstance(node, dict):
            raise reader.error(where, f"{format_key(path[:depth])} is not a table in the scene {scene.ref!r}")
        elif segment not in node and not last:
            if tuple(path[: depth + 1]) not in fixed:
                raise _missing(reader, where, scene, path, depth, node)
            node[segment] = {}
        if last:
            node[segment] = copy.deepcopy(value)
        else:
            node = node[segment]


# ---------------------------------------------------------------------------------------------------------
# Sweeps


def _sweep_table(reader: _Reader, raw: Any, section: str) -> list[tuple[str, tuple[str | int, ...], list]]:
    """``(dotted key, path, values)`` for each key of a ``[grid]`` or ``[zip]`` table."""
    if raw is None:
        return []
    if not isinstance(raw, Mapping):
        raise reader.error(section, "expected a table of dotted keys = [values]", raw)
    sweeps = []
    for dotted, values in flatten_keys(raw):
        where = f"{section}.{dotted}"
        path = reader.key(dotted, where)
        reader.array(values, where, "values to sweep over")
        if not values:
            raise reader.error(where, "empty sweep: give at least one value")
        sweeps.append((dotted, path, values))
    return sweeps


def _sweep_points(reader: _Reader, grid, zipped) -> list[list[_Change]]:
    """The sweep points: every combination of ``grid`` × the rows of ``zip``."""
    grid_keys = {dotted for dotted, _, _ in grid}
    for dotted, _, _ in zipped:
        if dotted in grid_keys:
            raise reader.error(f"zip.{dotted}", "also swept in [grid]; sweep a key in one of them")
    if zipped:
        lengths = {dotted: len(values) for dotted, _, values in zipped}
        if len(set(lengths.values())) > 1:
            listed = ", ".join(f"{k} has {n}" for k, n in lengths.items())
            raise reader.error("zip", f"zipped sweeps need the same number of values ({listed})")
    count = math.prod(len(values) for _, _, values in grid) * (len(zipped[0][2]) if zipped else 1)
    if count > MAX_JOBS:
        raise reader.error("grid" if grid else "zip", f"the sweep has {count} points, more than the {MAX_JOBS} "
                           "jobs a batch may have")
    grid_points = itertools.product(*[[(f"grid.{d}", d, p, v) for v in values] for d, p, values in grid])
    zip_rows = list(zip(*[[(f"zip.{d}", d, p, v) for v in values] for d, p, values in zipped], strict=True)) or [()]
    return [list(g) + list(z) for g, z in itertools.product(grid_points, zip_rows)]


# ---------------------------------------------------------------------------------------------------------
# Name templates


# ---------------------------------------------------------------------------------------------------------
# Bases and jobs


def _entry_base(reader: _Reader, entry: Any, where: str, common: list[_Change], template: Template) -> _Base:
    """The base of one ``[[jobs]]`` entry."""
    entry = reader.table(entry, where, _ENTRY_KEYS)
    if "scene" not in entry:
        raise reader.error(f"{where}.scene", "required key is missing")
    scene = reader.scene(entry["scene"], f"{where}.scene")
    own = reader.overrides(entry.get("set"), f"{where}.set")
    if "name" in entry:
        template = parse_template(reader, entry["name"], f"{where}.name")
    swept = reader.flag(entry.get("sweep", True), f"{where}.sweep")
    return _Base(scene, tuple(common + own), template, swept)


def _bases(reader: _Reader, data: Mapping[str, Any]) -> list[_Base]:
    """Every base of the batch: the ``scenes``, then the ``[[jobs]]`` entries."""
    common = reader.overrides(data.get("set"), "set")
    template = parse_template(reader, data.get("name", DEFAULT_TEMPLATE), "name")
    scenes = reader.array(data.get("scenes", []), "scenes", "scene files")
    entries = reader.array(data.get("jobs", []), "jobs", "tables ([[jobs]])")
    if not scenes and not entries:
        raise reader.error("", "no jobs: give scenes = [\"default\", ...] or [[jobs]] tables")
    bases = [_Base(reader.scene(ref, f"scenes[{i}]"), tuple(common), template, True) for i, ref in enumerate(scenes)]
    return bases + [_entry_base(reader, entry, f"jobs[{i}]", common, template) for i, entry in enumerate(entries)]


def _make_job(reader: _Reader, base: _Base, point: list[_Change], index: int, width: int, aovs: bool,
              fixed: frozenset[tuple[str, ...]], validated: dict[str, Scene]) -> Job:
    """Job ``index``: the base's scene with its overrides and the sweep point applied, validated.

    ``validated`` holds the scenes of the last `_SCENES_KEPT` render keys validated (`Job.render_key`): a job
    with one of those keys has its ``[output]`` alone validated (the rest of its document is that scene's).
    """
    scene = base.scene
    doc = copy.deepcopy(scene.doc)
    changes = [*base.overrides, *point]
    for change in changes:
        _apply(reader, scene, doc, change, fixed)
    name = job_name(reader, base.template, base.scene, doc, index, width)
    doc.setdefault("output", {})["name"] = name
    job_id = hashlib.sha256(canonical_json({"doc": doc, "aovs": aovs, "phonglab": __version__,
                                            "folder": scene.folder}).encode()).hexdigest()
    job = Job(index, name, scene.ref, doc, scene.folder, scene.source_name, {d: v for _, d, _, v in changes},
              {d: v for _, d, _, v in point}, aovs, job_id)
    try:
        loaded = job.load_scene(f"{reader.label}: job {index} ({name}, scene {scene.ref!r})",
                                like=validated.get(job.render_key))
    except InputError as error:
        raise error.within(cls=JobsError) from None
    if job.render_key not in validated and len(validated) >= _SCENES_KEPT:
        del validated[next(iter(validated))]  # the oldest
    validated[job.render_key] = loaded
    return job


def _claim(reader: _Reader, owners: dict[str, tuple[int, str]], job: Job, where: str) -> None:
    """Record that ``job`` writes its files; two jobs writing the same file (case ignored) is an error."""
    lowered = job.name.lower()
    if lowered in owners:
        other, other_name = owners[lowered]
        same = "" if other_name == job.name else f" (and {other_name!r}: the same file where case is ignored)"
        raise reader.error(where, f"jobs {other} and {job.index} would both write {job.name!r}{same}: "
                           "put the swept keys or {index} in the name template")
    owners[lowered] = (job.index, job.name)


def load_jobs(jobs: str | os.PathLike[str] | Mapping[str, Any], *,
              base_folder: str | os.PathLike[str] | None = None) -> list[Job]:
    """Read a jobs file (or a jobs document as a dict) and return its validated jobs.

    Parameters
    ----------
    jobs
        Path of a TOML jobs file, or the same document as a dict.
    base_folder
        For a dict: the folder scene paths are relative to (default: the current folder).

    Returns
    -------
    list of Job
        The jobs in batch order.

    Raises
    ------
    JobsError
        For anything wrong with the jobs file or a job's scene, before anything is rendered: unknown keys,
        sweeps over keys the scene lacks, empty sweeps, missing scenes, unsafe or colliding names, values
        the scene schema (or, under OpenGL with ``gl_limits``, the GL limits) rejects. It carries the file,
        the key and the value.
    """
    data, reader = _read_document(jobs, base_folder)
    reader.table(data, "", _TOP_KEYS)
    aovs = reader.flag(data.get("aovs", False), "aovs")
    bases = _bases(reader, data)
    points = _sweep_points(reader, _sweep_table(reader, data.get("grid"), "grid"),
                           _sweep_table(reader, data.get("zip"), "zip"))
    plan = [(base, point) for base in bases for point in (points if base.swept else [[]])]
    if len(plan) > MAX_JOBS:
        raise reader.error("", f"{len(plan)} jobs ({len(bases)} scenes and [[jobs]] entries × the sweep), more "
                           f"than the {MAX_JOBS} a batch may have")
    width = len(str(max(len(plan) - 1, 0)))
    fixed = _fixed_tables()
    owners: dict[str, tuple[int, str]] = {}
    validated: dict[str, Scene] = {}
    made = []
    for index, (base, point) in enumerate(plan):
        job = _make_job(reader, base, point, index, width, aovs, fixed, validated)
        _claim(reader, owners, job, base.template.where)
        made.append(job)
    return made

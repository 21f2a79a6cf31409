"""Batches of renders: jobs files, sweeps, parallel workers, resume after a crash, Dask clusters.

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
syntax: nothing in a jobs file is ever evaluated. A template or name that could leave OUTDIR (``/``, ``\\``,
``..``, anything but letters, digits, ``.``, ``_``, ``-`` and placeholders) is rejected, and so is a template
that gives two jobs the same file.

Every problem with the jobs file is found before anything renders and raised as a `JobsError` (a
`ValueError`) whose message names the file and the key; the command line prints it on one line and exits 2.

Resume
------
``OUTDIR/manifest.jsonl`` gets one JSON line per finished job (flushed and fsynced): the job's index, id,
name, scene, overrides, sweep values, status, error, output files with their SHA-256, timings and worker.
A job is *done* when its latest record is ``ok`` and each output file exists, has the recorded SHA-256 and
a readable EXR/PNG header; anything else (no record, a partial or foreign file, a changed file) is rendered
again. A job's id hashes its final scene document, its options and the phonglab version, so editing the
jobs or scene file makes the changed jobs new jobs. A run renders the jobs that are neither done nor failed;
``retry_failed`` renders only the failed ones, ``overwrite`` all of them.

Where the work happens
----------------------
Workers (local processes, or Dask workers) render a job and return the encoded EXR and PNG as bytes; this
process alone writes the files (temporary name, then rename) and the manifest, so a local run and a cluster
run produce the same files and the same manifest, and a cluster needs no shared file system. Dask workers
need phonglab (the same version: provenance is part of the files) and, for scenes other than the built-in
one, the scene's mesh files at the same paths.

Renders are deterministic and the files carry no time stamps, so the bytes do not depend on the number of
workers, their threads or the order the jobs finish in.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import dataclasses
import difflib
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import re
import sys
import threading
import time
import tomllib
import traceback
import uuid
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from .. import __version__
from ..io.toml import read_toml

__all__ = [
    "JobsError",
    "Job",
    "BatchResult",
    "load_jobs",
    "run",
    "render_job",
    "add_command",
    "run_command",
    "main",
    "MANIFEST_NAME",
    "EXIT_OK",
    "EXIT_FAILED",
    "EXIT_BAD_JOBS",
]

MANIFEST_NAME = "manifest.jsonl"
"""The manifest's file name inside OUTDIR."""

EXIT_OK, EXIT_FAILED, EXIT_BAD_JOBS = 0, 1, 2
"""Exit codes: every job done, some job failed, the jobs file (or a scene) is invalid."""

DEFAULT_RECYCLE_AFTER = 100
"""Jobs a local worker process renders before it is replaced by a fresh one."""

_OUTPUT_KINDS = ("exr", "png")
_TOP_KEYS = ("scenes", "name", "aovs", "set", "grid", "zip", "jobs")
_ENTRY_KEYS = ("scene", "name", "set", "sweep")
_DEFAULT_TEMPLATE = "{scene}-{index}"
_SPECIAL_FIELDS = ("scene", "index")
_SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
_UNSAFE_RUN = re.compile(r"[^A-Za-z0-9._-]+")
_KEY_SEGMENT = re.compile(r"([A-Za-z0-9_-]+)((?:\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")
_MAX_NAME = 200


class JobsError(ValueError):
    """An invalid jobs file: the message is ``FILE: KEY: what is wrong``."""


# ---------------------------------------------------------------------------------------------------------
# Jobs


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

    @property
    def scene_sha256(self) -> str:
        """SHA-256 of the job's canonical scene document (recorded as the files' ``scene_sha256``)."""
        return hashlib.sha256(_canonical(self.doc).encode()).hexdigest()


_Change = tuple[str, str, tuple[str | int, ...], Any]
"""One override: where the jobs file gives it, its dotted key, the key's path and the value."""


@dataclasses.dataclass(frozen=True)
class _Base:
    """A scene and the overrides of one ``scenes`` or ``[[jobs]]`` entry, before the sweep."""

    ref: str
    where: str
    doc: dict[str, Any]
    folder: str | None
    source_name: str
    stem: str
    overrides: tuple[_Change, ...]
    template: tuple[Any, ...]
    template_where: str
    swept: bool


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False, default=str)


def _suggest(key: str, valid: Iterable[str]) -> str:
    close = difflib.get_close_matches(key, list(valid), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def parse_key(text: str) -> tuple[str | int, ...]:
    """Split a dotted key such as ``lights[0].diffuse`` into its path, ``("lights", 0, "diffuse")``.

    Raises
    ------
    ValueError
        If ``text`` is not a dotted key (names of letters, digits, ``_`` and ``-``, each with optional
        ``[i]`` indices).
    """
    path: list[str | int] = []
    for segment in text.split("."):
        match = _KEY_SEGMENT.fullmatch(segment)
        if match is None:
            raise ValueError(f"not a dotted key such as materials.gold.shininess or lights[0].diffuse, "
                             f"got {text!r}")
        path.append(match.group(1))
        path.extend(int(i) for i in _INDEX.findall(match.group(2)))
    return tuple(path)


def format_key(path: Sequence[str | int]) -> str:
    """The dotted text of a key path: ``("lights", 0, "diffuse")`` → ``lights[0].diffuse``."""
    text = ""
    for segment in path:
        text += f"[{segment}]" if isinstance(segment, int) else (f".{segment}" if text else segment)
    return text


def _flatten(table: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """Yield (dotted key, value) for the leaves of nested tables (TOML dotted keys nest)."""
    for key, value in table.items():
        dotted = f"{prefix}.{key}" if prefix else key
        if isinstance(value, Mapping):
            yield from _flatten(value, dotted)
        else:
            yield dotted, value


class _Reader:
    """Reads one jobs document, raising `JobsError` prefixed with its label."""

    def __init__(self, label: str, folder: Path) -> None:
        self.label = label
        self.folder = folder

    def error(self, where: str, message: str) -> JobsError:
        return JobsError(f"{self.label}: {where}: {message}" if where else f"{self.label}: {message}")

    def table(self, value: Any, where: str, allowed: Sequence[str]) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.error(where, f"expected a table, got {value!r}")
        for key in value:
            if key not in allowed:
                raise self.error(f"{where}.{key}" if where else key, f"unknown key{_suggest(key, allowed)}")
        return value

    def key(self, text: str, where: str) -> tuple[str | int, ...]:
        try:
            path = parse_key(text)
        except ValueError as error:
            raise self.error(where, str(error)) from None
        if path == ("output", "name"):
            raise self.error(where, "output.name is set by the name template; use name = \"...\"")
        return path

    def overrides(self, value: Any, where: str) -> list[_Change]:
        """``(where, dotted key, path, value)`` for each leaf of a ``set`` table."""
        if value is None:
            return []
        if not isinstance(value, Mapping):
            raise self.error(where, f"expected a table of dotted keys, got {value!r}")
        return [(f"{where}.{dotted}", dotted, self.key(dotted, f"{where}.{dotted}"), leaf)
                for dotted, leaf in _flatten(value)]


# ---------------------------------------------------------------------------------------------------------
# Scenes and overrides


def _fixed_tables() -> frozenset[tuple[str, ...]]:
    """Scene tables that may be created when an override names a key the scene leaves at its default."""
    from ..scene.load import SCHEMA

    tables = set()
    for section in ("render", "camera", "output"):
        tables.add((section,))
        tables.update((section, key) for key, field in SCHEMA[section].items() if isinstance(field, Mapping))
    return frozenset(tables)


def _load_base_scene(reader: _Reader, ref: Any, where: str) -> tuple[dict[str, Any], str | None, str, str]:
    """Read and validate one scene reference: (document, folder or None, file name, stem)."""
    from ..scene.load import DEFAULT_SCENE, SceneError, scene_from_dict

    if not isinstance(ref, str) or not ref:
        raise reader.error(where, f"expected a scene file path or \"default\", got {ref!r}")
    builtin = ref == "default"
    path = DEFAULT_SCENE if builtin else reader.folder / ref
    try:
        content = path.read_bytes()
    except FileNotFoundError:
        raise reader.error(where, f"no such scene file {ref!r} (looked for {path})") from None
    except OSError as error:
        raise reader.error(where, f"cannot read the scene file {ref!r} ({error.strerror})") from None
    try:
        doc = tomllib.loads(content.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise reader.error(where, f"{path.name} is not a valid TOML scene file ({error})") from None
    folder = path.resolve().parent
    try:
        scene_from_dict(doc, label=f"{reader.label}: {where}: {path.name}", folder=folder)
    except SceneError as error:
        raise JobsError(str(error)) from None
    return doc, None if builtin else str(folder), path.name, "default" if builtin else path.stem


def _missing(reader: _Reader, where: str, base: _Base, path: tuple[str | int, ...], depth: int,
             node: Any) -> JobsError:
    prefix = format_key(path[: depth + 1])
    hint = ""
    if isinstance(path[depth], int) and isinstance(node, list):
        hint = f" (it has {len(node)})"
    elif isinstance(node, Mapping):
        hint = _suggest(str(path[depth]), node)
    return reader.error(where, f"the scene {base.ref!r} has no {prefix}{hint}")


def _apply(reader: _Reader, base: _Base, doc: dict[str, Any], where: str, path: tuple[str | int, ...],
           value: Any, fixed: frozenset[tuple[str, ...]]) -> None:
    """Set ``path`` to ``value`` in ``doc``; the tables and array elements on the way must exist, except
    the fixed sections (``render``, ``camera``, ``output``, ``output.exr``, ``output.png``)."""
    node: Any = doc
    for depth, segment in enumerate(path):
        last = depth == len(path) - 1
        if isinstance(segment, int):
            if not isinstance(node, list) or not 0 <= segment < len(node):
                raise _missing(reader, where, base, path, depth, node)
        elif not isinstance(node, dict):
            raise reader.error(where, f"{format_key(path[:depth])} is not a table in the scene {base.ref!r}")
        elif segment not in node and not last:
            if tuple(path[: depth + 1]) not in fixed:
                raise _missing(reader, where, base, path, depth, node)
            node[segment] = {}
        if last:
            node[segment] = copy.deepcopy(value)
        else:
            node = node[segment]


def _lookup(doc: Any, path: tuple[str | int, ...]) -> Any:
    node = doc
    for segment in path:
        if isinstance(segment, int):
            if not isinstance(node, list) or not 0 <= segment < len(node):
                raise KeyError(segment)
        elif not isinstance(node, dict) or segment not in node:
            raise KeyError(segment)
        node = node[segment]
    return node


# ---------------------------------------------------------------------------------------------------------
# Sweeps


def _sweep_table(reader: _Reader, raw: Any, section: str) -> list[tuple[str, tuple[str | int, ...], list]]:
    """``(dotted key, path, values)`` for each key of a ``[grid]`` or ``[zip]`` table."""
    if raw is None:
        return []
    if not isinstance(raw, Mapping):
        raise reader.error(section, f"expected a table of dotted keys = [values], got {raw!r}")
    sweeps = []
    for dotted, values in _flatten(raw):
        where = f"{section}.{dotted}"
        path = reader.key(dotted, where)
        if not isinstance(values, list):
            raise reader.error(where, f"expected an array of values to sweep over, got {values!r}")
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
    grid_points = itertools.product(*[[(f"grid.{d}", d, p, v) for v in values] for d, p, values in grid])
    zip_rows = list(zip(*[[(f"zip.{d}", d, p, v) for v in values] for d, p, values in zipped])) or [()]
    return [list(g) + list(z) for g, z in itertools.product(grid_points, zip_rows)]


# ---------------------------------------------------------------------------------------------------------
# Name templates


def _parse_template(reader: _Reader, text: Any, where: str) -> tuple[Any, ...]:
    """Split a name template into literal text and fields (``("special", "scene" | "index")`` or
    ``("key", path)``)."""
    if not isinstance(text, str) or not text:
        raise reader.error(where, f"expected a name template such as \"{{scene}}-{{index}}\", got {text!r}")
    parts: list[Any] = []
    rest = text
    while rest:
        literal, brace, rest = rest.partition("{")
        if "}" in literal:
            raise reader.error(where, f"unbalanced '}}' in the name template {text!r}")
        _check_literal(reader, literal, text, where)
        if literal:
            parts.append(literal)
        if not brace:
            break
        field, closing, rest = rest.partition("}")
        if not closing or "{" in field:
            raise reader.error(where, f"unbalanced '{{' in the name template {text!r}")
        field = field.strip()
        parts.append(("special", field) if field in _SPECIAL_FIELDS else ("key", reader.key(field, where)))
    return tuple(parts)


def _check_literal(reader: _Reader, literal: str, template: str, where: str) -> None:
    if "/" in literal or "\\" in literal or ".." in literal or literal.startswith("~"):
        raise reader.error(where, f"the name template {template!r} would leave OUTDIR (no '/', '\\' or '..')")
    bad = _UNSAFE_RUN.search(literal)
    if bad:
        raise reader.error(where, f"the name template {template!r} has {bad.group(0)!r}: use letters, "
                           "digits, '.', '_', '-' and {placeholders}")


def sanitise(value: Any) -> str:
    """File-name-safe text for a value: ``4``, ``0.5``, ``-1``, ``true``; arrays joined by ``_``; runs of
    characters other than letters, digits, ``.``, ``_`` and ``-`` become ``_``; ``..`` becomes ``_``."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, int):
        text = str(value)
    elif isinstance(value, float):
        text = str(int(value)) if value.is_integer() and abs(value) < 1e16 else repr(value)
    elif isinstance(value, (list, tuple)):
        text = "_".join(sanitise(v) for v in value)
    elif isinstance(value, str):
        text = value
    else:
        raise TypeError(f"cannot write a {type(value).__name__} in a file name, got {value!r}")
    text = _UNSAFE_RUN.sub("_", text)
    while ".." in text:
        text = text.replace("..", "_")
    return text


def _job_name(reader: _Reader, base: _Base, doc: dict[str, Any], index: int, width: int) -> str:
    pieces = []
    for part in base.template:
        if isinstance(part, str):
            pieces.append(part)
        elif part == ("special", "scene"):
            pieces.append(sanitise(base.stem))
        elif part == ("special", "index"):
            pieces.append(str(index).zfill(width))
        else:
            try:
                value = _lookup(doc, part[1])
            except KeyError:
                raise reader.error(base.template_where, f"{{{format_key(part[1])}}}: job {index} "
                                   f"(scene {base.ref!r}) has no such key") from None
            try:
                pieces.append(sanitise(value))
            except TypeError as error:
                raise reader.error(base.template_where, f"{{{format_key(part[1])}}}: {error}") from None
    name = "".join(pieces)
    if not _SAFE_NAME.fullmatch(name) or ".." in name or len(name) > _MAX_NAME:
        raise reader.error(base.template_where, f"job {index} would be named {name!r}: a name must start "
                           f"with a letter or digit, use only letters, digits, '.', '_', '-' and be at most "
                           f"{_MAX_NAME} characters")
    return name


# ---------------------------------------------------------------------------------------------------------
# Reading a jobs file


def _read_document(jobs: str | os.PathLike[str] | Mapping[str, Any],
                   base_folder: str | os.PathLike[str] | None) -> tuple[Mapping[str, Any], _Reader]:
    if isinstance(jobs, Mapping):
        folder = Path(base_folder) if base_folder is not None else Path.cwd()
        return jobs, _Reader("<jobs>", folder.resolve())
    path = Path(jobs)
    data, _ = read_toml(path, "jobs", JobsError)
    return data, _Reader(path.name, path.resolve().parent)


def _bases(reader: _Reader, data: Mapping[str, Any]) -> list[_Base]:
    common = reader.overrides(data.get("set"), "set")
    template_text = data.get("name", _DEFAULT_TEMPLATE)
    template = _parse_template(reader, template_text, "name")
    scenes = data.get("scenes", [])
    if isinstance(scenes, str) or not isinstance(scenes, list):
        raise reader.error("scenes", f"expected an array of scene files, got {scenes!r}")
    entries = data.get("jobs", [])
    if not isinstance(entries, list):
        raise reader.error("jobs", f"expected an array of tables ([[jobs]]), got {entries!r}")
    if not scenes and not entries:
        raise reader.error("", "no jobs: give scenes = [\"default\", ...] or [[jobs]] tables")
    cache: dict[str, tuple] = {}

    def scene(ref: Any, where: str):
        key = ref if isinstance(ref, str) else repr(ref)
        if key not in cache:
            cache[key] = _load_base_scene(reader, ref, where)
        return cache[key]

    bases = []
    for i, ref in enumerate(scenes):
        doc, folder, source_name, stem = scene(ref, f"scenes[{i}]")
        bases.append(_Base(ref, f"scenes[{i}]", doc, folder, source_name, stem, tuple(common), template,
                           "name", True))
    for i, entry in enumerate(entries):
        where = f"jobs[{i}]"
        entry = reader.table(entry, where, _ENTRY_KEYS)
        if "scene" not in entry:
            raise reader.error(f"{where}.scene", "required key is missing")
        doc, folder, source_name, stem = scene(entry["scene"], f"{where}.scene")
        own = reader.overrides(entry.get("set"), f"{where}.set")
        entry_template = template
        template_where = "name"
        if "name" in entry:
            template_where = f"{where}.name"
            entry_template = _parse_template(reader, entry["name"], template_where)
        swept = entry.get("sweep", True)
        if not isinstance(swept, bool):
            raise reader.error(f"{where}.sweep", f"expected true or false, got {swept!r}")
        bases.append(_Base(entry["scene"], where, doc, folder, source_name, stem, tuple(common + own),
                           entry_template, template_where, swept))
    return bases


def load_jobs(jobs: str | os.PathLike[str] | Mapping[str, Any], *,
              base_folder: str | os.PathLike[str] | None = None) -> list[Job]:
    """Read a jobs file (or a jobs document as a dict) and return its validated jobs.

    Parameters
    ----------
    jobs
        Path of a TOML jobs file, or the same document as a dict.
    base_folder
        For a dict: the folder scene paths are relative to (default: the current folder).

    Raises
    ------
    JobsError
        For anything wrong with the jobs file or a job's scene, before anything is rendered: unknown keys,
        sweeps over keys the scene lacks, empty sweeps, missing scenes, unsafe or colliding names, values
        the scene schema rejects. The message names the file and the key.
    """
    from ..scene.load import SceneError, scene_from_dict

    data, reader = _read_document(jobs, base_folder)
    reader.table(data, "", _TOP_KEYS)
    aovs = data.get("aovs", False)
    if not isinstance(aovs, bool):
        raise reader.error("aovs", f"expected true or false, got {aovs!r}")
    bases = _bases(reader, data)
    points = _sweep_points(reader, _sweep_table(reader, data.get("grid"), "grid"),
                           _sweep_table(reader, data.get("zip"), "zip"))
    plan = [(base, point) for base in bases for point in (points if base.swept else [[]])]
    width = len(str(max(len(plan) - 1, 0)))
    fixed = _fixed_tables()
    jobs_out, owners = [], {}
    for index, (base, point) in enumerate(plan):
        doc = copy.deepcopy(base.doc)
        changes = list(base.overrides) + point
        for where, _, path, value in changes:
            _apply(reader, base, doc, where, path, value, fixed)
        name = _job_name(reader, base, doc, index, width)
        doc.setdefault("output", {})["name"] = name
        folder = Path(base.folder) if base.folder is not None else None
        try:
            scene_from_dict(doc, label=f"{reader.label}: job {index} ({name}, scene {base.ref!r})",
                            folder=folder if folder is not None else _builtin_folder())
        except SceneError as error:
            raise JobsError(str(error)) from None
        lowered = name.lower()
        if lowered in owners:
            other, other_name = owners[lowered]
            same = "" if other_name == name else f" (and {other_name!r}: the same file where case is ignored)"
            raise reader.error(base.template_where, f"jobs {other} and {index} would both write {name!r}{same}: "
                               "put the swept keys or {index} in the name template")
        owners[lowered] = (index, name)
        overrides = {d: v for _, d, _, v in changes}
        job_id = hashlib.sha256(_canonical({"doc": doc, "aovs": aovs, "phonglab": __version__,
                                            "folder": base.folder}).encode()).hexdigest()
        jobs_out.append(Job(index, name, base.ref, doc, base.folder, base.source_name, overrides,
                            {d: v for _, d, _, v in point}, aovs, job_id))
    return jobs_out


def _builtin_folder() -> Path:
    from ..scene.load import DEFAULT_SCENE

    return DEFAULT_SCENE.resolve().parent


# ---------------------------------------------------------------------------------------------------------
# Manifest


class Manifest:
    """``OUTDIR/manifest.jsonl``: one JSON object per line, appended, each line flushed and fsynced.

    Reading skips lines that are not complete JSON objects (a crash can cut the last line short); opening
    for appending first cuts such a partial last line off, so every line stays a whole record.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._stream = None

    def records(self) -> list[dict[str, Any]]:
        """Every complete record, in file order."""
        try:
            data = self.path.read_bytes()
        except FileNotFoundError:
            return []
        records = []
        for line in data.split(b"\n"):
            try:
                record = json.loads(line)
            except ValueError:
                continue
            if isinstance(record, dict):
                records.append(record)
        return records

    def latest(self) -> dict[str, dict[str, Any]]:
        """The last job record of each job id."""
        return {r["id"]: r for r in self.records() if r.get("record") == "job" and isinstance(r.get("id"), str)}

    def __enter__(self) -> Manifest:
        new = not self.path.exists()
        self._stream = open(self.path, "ab")
        self._repair()
        if new:
            _fsync_directory(self.path.parent)
        return self

    def __exit__(self, *exc_info: object) -> None:
        self._stream.close()
        self._stream = None

    def _repair(self) -> None:
        size = self._stream.seek(0, os.SEEK_END)
        if size == 0:
            return
        with open(self.path, "rb") as reader:
            data = reader.read()
        if data.endswith(b"\n"):
            return
        self._stream.truncate(data.rfind(b"\n") + 1)
        self._stream.seek(0, os.SEEK_END)
        self._sync()

    def append(self, record: Mapping[str, Any]) -> None:
        """Write one record as a line and make it durable."""
        self._stream.write((_canonical_line(record) + "\n").encode("utf-8"))
        self._sync()

    def _sync(self) -> None:
        self._stream.flush()
        os.fsync(self._stream.fileno())


def _canonical_line(record: Mapping[str, Any]) -> str:
    return json.dumps(record, sort_keys=True, ensure_ascii=False, allow_nan=False, default=str)


def _fsync_directory(directory: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


# ---------------------------------------------------------------------------------------------------------
# Verifying outputs


def _sha256_file(path: Path) -> str | None:
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as stream:
            for block in iter(lambda: stream.read(1 << 20), b""):
                digest.update(block)
    except OSError:
        return None
    return digest.hexdigest()


def _header_readable(kind: str, path: Path) -> bool:
    """Whether the EXR or PNG reader accepts the file's header."""
    try:
        if kind == "exr":
            import OpenEXR

            return bool(OpenEXR.isOpenExrFile(str(path))) and bool(
                OpenEXR.File(str(path), header_only=True).header())
        import png as pypng

        with open(path, "rb") as stream:
            pypng.Reader(file=stream).preamble()
        return True
    except Exception:  # the readers raise assorted errors on truncated or foreign files
        return False


def _verified(job: Job, record: Mapping[str, Any] | None, outdir: Path) -> bool:
    """Whether ``record`` says ``job`` succeeded and its files are there, unchanged and readable."""
    if not record or record.get("status") != "ok" or record.get("name") != job.name:
        return False
    outputs = record.get("outputs")
    if not isinstance(outputs, Mapping):
        return False
    for kind in _OUTPUT_KINDS:
        entry = outputs.get(kind)
        expected = f"{job.name}.{kind}"
        if not isinstance(entry, Mapping) or entry.get("file") != expected:
            return False
        path = outdir / expected
        if _sha256_file(path) != entry.get("sha256") or not _header_readable(kind, path):
            return False
    return True


# ---------------------------------------------------------------------------------------------------------
# Rendering one job (runs in a worker)


_RENDER_LOCK = threading.Lock()


def _init_worker(threads: int, batch_pid: int) -> None:
    """Local worker start-up: limit the compiled kernels' threads so workers × threads ≤ cores, and end
    this process when the batch process is gone (killed, say), instead of waiting for work forever."""
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    threading.Thread(target=_exit_with, args=(batch_pid,), name="phonglab-batch-watch", daemon=True).start()


def _exit_with(pid: int, interval: float = 0.5) -> None:
    while True:
        time.sleep(interval)
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            os._exit(0)
        except PermissionError:  # the pid was reused by someone else's process: ours is gone
            os._exit(0)


def render_job(job: Job) -> dict[str, Any]:
    """Render ``job`` and return its encoded files, or the error it raised.

    Runs wherever the job runs (a local worker process, a Dask worker, or this process); it writes nothing
    outside a private temporary folder. Renders are serialised within a process (a Dask worker's threads
    would otherwise launch the parallel kernels concurrently).

    Returns
    -------
    dict
        ``status`` (``"ok"`` or ``"failed"``), ``files`` (kind → bytes, when ok), ``error`` and
        ``traceback`` (when failed), ``warnings``, ``timings`` (seconds: ``scene``, ``render``,
        ``encode``), ``worker`` (host and process id) and ``phonglab_version``.
    """
    import socket
    import tempfile

    from ..output import write_outputs
    from ..render import render
    from ..scene.load import scene_from_dict

    result: dict[str, Any] = {"worker": {"host": socket.gethostname(), "pid": os.getpid()},
                              "phonglab_version": __version__, "warnings": [], "timings": {}}
    timings = result["timings"]
    with _RENDER_LOCK, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            start = time.perf_counter()
            folder = Path(job.folder) if job.folder is not None else _builtin_folder()
            scene = scene_from_dict(job.doc, label=f"job {job.index} ({job.name})", folder=folder,
                                    sha256=job.scene_sha256, source=Path(job.source_name))
            timings["scene"] = time.perf_counter() - start
            start = time.perf_counter()
            rendered = render(scene, aovs=job.aovs)
            timings["render"] = time.perf_counter() - start
            start = time.perf_counter()
            with tempfile.TemporaryDirectory(prefix="phonglab-batch-") as tmp:
                paths = dict(zip(_OUTPUT_KINDS, write_outputs(scene, rendered, tmp)))
                result["files"] = {kind: paths[kind].read_bytes() for kind in _OUTPUT_KINDS}
            timings["encode"] = time.perf_counter() - start
            result["status"] = "ok"
        except Exception as error:
            result.update(status="failed", error=_one_line(error), traceback=traceback.format_exc())
        result["warnings"] = [str(w.message) for w in caught]
    return result


_ANSI_ESCAPE = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


def _one_line(error: BaseException) -> str:
    """``Type: message`` on one line, without terminal colour codes (numba colours its errors)."""
    return f"{type(error).__name__}: {' '.join(_ANSI_ESCAPE.sub('', str(error)).split())}"


def _failure(message: str) -> dict[str, Any]:
    return {"status": "failed", "error": message, "warnings": [], "timings": {}}


# ---------------------------------------------------------------------------------------------------------
# Executors: each yields (job, result) as jobs finish


def _in_process(jobs: Sequence[Job]) -> Iterator[tuple[Job, dict[str, Any]]]:
    for job in jobs:
        yield job, render_job(job)


def _mp_context(name: str | None):
    """The worker start method: forkserver where the platform has it (the forkserver imports phonglab
    once), else spawn; never fork, which the compiled kernels' thread pools do not survive."""
    if name is None:
        name = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    if name == "fork":
        raise ValueError("the fork start method is not supported (use forkserver or spawn)")
    context = multiprocessing.get_context(name)
    if name == "forkserver":
        context.set_forkserver_preload(["phonglab.batch", "phonglab.render", "phonglab.output"])
    return context


def _local_pool(jobs: Sequence[Job], workers: int, threads: int, recycle_after: int | None,
                start_method: str | None) -> Iterator[tuple[Job, dict[str, Any]]]:
    """Render in ``workers`` processes, replaced by fresh ones every ``workers × recycle_after`` jobs.

    Each *generation* of workers is one process pool that renders up to ``workers × recycle_after`` jobs
    (the workers share them as they come free, one job each at a time) and is then shut down; the next
    generation starts fresh processes. (The executor's own ``max_tasks_per_child`` is not used: in CPython
    before the late-2025/2026 patch releases it stops scheduling when a worker retires, gh-115634.) A
    worker that dies (killed, out of memory, crashed) breaks its pool: the jobs that were running are
    rendered again one per pool, so that a job that kills its worker by itself is recorded as failed, and
    the jobs not yet started go on in a new generation."""
    context = _mp_context(start_method)
    size = workers * recycle_after if recycle_after is not None else len(jobs)
    queue = list(jobs)
    while queue:
        generation, queue = queue[:size], queue[size:]
        broken, unstarted = yield from _generation(generation, workers, threads, context)
        queue = unstarted + queue
        for job in broken:
            lost, _ = yield from _generation([job], 1, threads, context)
            if lost:
                yield job, _failure("its worker process died (killed, out of memory or crashed)")


def _generation(jobs: Sequence[Job], workers: int, threads: int, context):
    """Render ``jobs`` in one pool of fresh processes, keeping one job per worker in flight.

    Yields (job, result); returns ``(broken, unstarted)``: the jobs in flight when a worker died, and
    those not yet submitted then."""
    executor = ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=context,
                                   initializer=_init_worker, initargs=(threads, os.getpid()))
    waiting = list(reversed(jobs))
    running: dict[Any, Job] = {}
    try:
        while waiting or running:
            while waiting and len(running) < workers:
                job = waiting.pop()
                running[executor.submit(render_job, job)] = job
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in sorted(done, key=lambda f: running[f].index):
                job = running.pop(future)
                try:
                    result = future.result()
                except BrokenProcessPool:
                    broken = sorted([job, *running.values()], key=lambda j: j.index)
                    return broken, list(reversed(waiting))
                yield job, result
    finally:
        _shutdown(executor)
    return [], []


def _shutdown(executor: ProcessPoolExecutor) -> None:
    """Shut the pool down and make sure none of its processes outlives it.

    (When a worker dies, CPython 3.11's executor can start a replacement just as it terminates the broken
    pool's processes; that one would wait for work forever.)"""
    processes = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=True, cancel_futures=True)
    for process in processes + list((getattr(executor, "_processes", None) or {}).values()):
        if process.is_alive():
            process.terminate()
            process.join(5)


def _dask(jobs: Sequence[Job], scheduler: str | None, client: Any) -> Iterator[tuple[Job, dict[str, Any]]]:
    """Render on a Dask distributed cluster; results come back to this process as bytes."""
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError:
        raise RuntimeError("--scheduler needs dask[distributed] (pip install \"dask[distributed]\")") from None
    own = client is None
    if own:
        client = Client(scheduler, set_as_default=False)
    run_key = uuid.uuid4().hex[:12]
    futures = {}
    try:
        for job in jobs:
            future = client.submit(render_job, job, key=f"phonglab-batch-{run_key}-{job.index}", pure=False)
            futures[future] = job
        for future in dask_completed(list(futures), loop=client.loop):
            job = futures[future]
            try:
                result = future.result()
            except Exception as error:  # the worker died, or the task could not run there
                result = _failure(f"on the cluster: {_one_line(error)}")
            future.release()
            yield job, result
    finally:
        client.cancel([f for f in futures if not f.done()])
        if own:
            client.close()


# ---------------------------------------------------------------------------------------------------------
# Running a batch


@dataclasses.dataclass
class BatchResult:
    """What a batch did.

    Attributes
    ----------
    jobs
        Every job of the batch.
    actions
        Job name → what this run did or (dry run) would do: ``"run"``, ``"done"`` (already done, skipped),
        ``"failed"`` (failed before, skipped without ``retry_failed``) or ``"pending"`` (not done, skipped by
        ``retry_failed``).
    records
        Job name → the job's latest manifest record, after this run.
    outdir
        The output folder.
    """

    jobs: list[Job]
    actions: dict[str, str]
    records: dict[str, dict[str, Any]]
    outdir: Path

    def status(self, job: Job) -> str:
        """``"ok"``, ``"failed"`` or ``"pending"`` (never finished) for ``job`` after this run."""
        record = self.records.get(job.name)
        return record["status"] if record else "pending"

    @property
    def failed(self) -> list[Job]:
        """Jobs whose latest record is a failure."""
        return [job for job in self.jobs if self.status(job) == "failed"]

    @property
    def exit_code(self) -> int:
        """0 when no job is failed, 1 otherwise."""
        return EXIT_FAILED if self.failed else EXIT_OK


def _usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _plan(jobs: Sequence[Job], latest: Mapping[str, dict[str, Any]], outdir: Path, retry_failed: bool,
          overwrite: bool) -> dict[str, str]:
    actions = {}
    for job in jobs:
        record = latest.get(job.id)
        failed = bool(record) and record.get("status") == "failed"
        if overwrite:
            actions[job.name] = "run"
        elif retry_failed:
            actions[job.name] = "run" if failed else ("done" if _verified(job, record, outdir) else "pending")
        elif failed:
            actions[job.name] = "failed"
        else:
            actions[job.name] = "done" if _verified(job, record, outdir) else "run"
    return actions


def _remove_stale_temporaries(outdir: Path, jobs: Iterable[Job]) -> None:
    """Delete the temporary files an interrupted write of these jobs' outputs left behind."""
    for job in jobs:
        for kind in _OUTPUT_KINDS:
            for leftover in outdir.glob(f".{glob_escape(job.name)}.{kind}.tmp-*"):
                with contextlib.suppress(OSError):
                    leftover.unlink()


def glob_escape(text: str) -> str:
    return re.sub(r"([*?\[])", r"[\1]", text)


def _write_files(outdir: Path, job: Job, files: Mapping[str, bytes]) -> dict[str, dict[str, Any]]:
    from ..io.atomic import atomic_output

    outputs = {}
    for kind in _OUTPUT_KINDS:
        data = files[kind]
        with atomic_output(outdir / f"{job.name}.{kind}") as tmp:
            tmp.write_bytes(data)
        outputs[kind] = {"file": f"{job.name}.{kind}", "sha256": hashlib.sha256(data).hexdigest(),
                         "bytes": len(data)}
    return outputs


def _record(job: Job, result: dict[str, Any], outdir: Path, started: float) -> dict[str, Any]:
    """Write the job's files (when it succeeded) and return its manifest record."""
    timings = dict(result.get("timings", {}))
    record: dict[str, Any] = {
        "record": "job", "index": job.index, "id": job.id, "name": job.name, "scene": job.scene,
        "overrides": job.overrides, "sweep": job.sweep, "aovs": job.aovs, "status": result["status"],
        "error": result.get("error"), "warnings": result.get("warnings", []), "worker": result.get("worker"),
        "phonglab_version": result.get("phonglab_version"), "outputs": None,
    }
    if result.get("traceback"):
        record["traceback"] = result["traceback"]
    if record["status"] == "ok" and result.get("phonglab_version") != __version__:
        record.update(status="failed", error=f"the worker runs phonglab {result.get('phonglab_version')}, "
                      f"this process {__version__}: the files' provenance would differ")
    if record["status"] == "ok":
        start = time.perf_counter()
        try:
            record["outputs"] = _write_files(outdir, job, result["files"])
        except OSError as error:
            record.update(status="failed", error=f"writing the outputs: {_one_line(error)}")
        timings["write"] = time.perf_counter() - start
    timings["wall"] = time.time() - started
    record["timings"] = {key: round(value, 6) for key, value in timings.items()}
    record["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    return record


def run(
    jobs: str | os.PathLike[str] | Mapping[str, Any],
    outdir: str | os.PathLike[str],
    *,
    workers: int | None = None,
    threads_per_worker: int | None = None,
    recycle_after: int | None = DEFAULT_RECYCLE_AFTER,
    scheduler: str | None = None,
    client: Any = None,
    retry_failed: bool = False,
    overwrite: bool = False,
    dry_run: bool = False,
    progress: Callable[[int, int, dict[str, Any]], None] | None = None,
    base_folder: str | os.PathLike[str] | None = None,
    start_method: str | None = None,
) -> BatchResult:
    """Render a batch into ``outdir``, resuming where an earlier run stopped.

    Parameters
    ----------
    jobs
        A jobs file (TOML) or the same document as a dict (see the module docstring), or a list of `Job`
        from `load_jobs`.
    outdir
        Output folder (created if needed): ``<name>.exr``, ``<name>.png`` and ``manifest.jsonl``.
    workers
        Local worker processes (default: the usable cores); 0 renders in this process. Ignored with
        ``scheduler`` or ``client``.
    threads_per_worker
        Threads of the compiled kernels in each local worker (default: cores // workers, at least 1).
    recycle_after
        Jobs a local worker renders before a fresh process replaces it (None: never).
    scheduler
        Address of a Dask scheduler (``tcp://HOST:PORT``): render there instead.
    client
        An existing ``distributed.Client`` to render with (instead of ``scheduler``).
    retry_failed
        Render only the jobs whose latest record is a failure.
    overwrite
        Render every job, done or not.
    dry_run
        Plan only: return what would be done, render and write nothing.
    progress
        Called as ``progress(finished, to_run, record)`` after each job this run renders.
    base_folder
        For a dict ``jobs``: the folder scene paths are relative to (default: the current folder).
    start_method
        ``"forkserver"`` or ``"spawn"`` for the local workers (default: forkserver where available).

    Returns
    -------
    BatchResult
        The jobs, what was done with each and their latest records; ``exit_code`` is 1 if any job failed.

    Raises
    ------
    JobsError
        If the jobs file or a scene is invalid (nothing is rendered or written).
    """
    job_list = list(jobs) if isinstance(jobs, list) else load_jobs(jobs, base_folder=base_folder)
    outdir = Path(outdir)
    manifest = Manifest(outdir / MANIFEST_NAME)
    by_id = manifest.latest()
    actions = _plan(job_list, by_id, outdir, retry_failed, overwrite)
    records = {job.name: by_id[job.id] for job in job_list if job.id in by_id}
    result = BatchResult(job_list, actions, records, outdir)
    to_run = [job for job in job_list if actions[job.name] == "run"]
    if dry_run or not to_run:
        return result
    outdir.mkdir(parents=True, exist_ok=True)
    _remove_stale_temporaries(outdir, to_run)
    executor = _executor(to_run, workers, threads_per_worker, recycle_after, scheduler, client, start_method)
    with manifest:
        manifest.append({"record": "run", "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                         "phonglab_version": __version__, "jobs": len(job_list), "to_run": len(to_run),
                         "executor": executor[0], "retry_failed": retry_failed, "overwrite": overwrite})
        started = time.time()
        for done, (job, outcome) in enumerate(executor[1], start=1):
            record = _record(job, outcome, outdir, started)
            manifest.append(record)
            records[job.name] = record
            if progress is not None:
                progress(done, len(to_run), record)
    return result


def _executor(jobs: Sequence[Job], workers: int | None, threads: int | None, recycle_after: int | None,
              scheduler: str | None, client: Any, start_method: str | None) -> tuple[str, Iterator]:
    """A description of the executor and its (job, result) iterator."""
    if scheduler is not None or client is not None:
        where = scheduler if scheduler is not None else "a dask client"
        return f"dask {where}", _dask(jobs, scheduler, client)
    cores = _usable_cores()
    workers = cores if workers is None else workers
    if workers < 0:
        raise ValueError(f"workers must be >= 0, got {workers}")
    if recycle_after is not None and recycle_after < 1:
        raise ValueError(f"recycle_after must be >= 1 or None, got {recycle_after}")
    if workers == 0:
        return "this process", _in_process(jobs)
    workers = min(workers, len(jobs))
    threads = threads if threads is not None else max(1, cores // workers)
    return (f"{workers} local workers × {threads} threads",
            _local_pool(jobs, workers, threads, recycle_after, start_method))


# ---------------------------------------------------------------------------------------------------------
# Command line


class _Progress:
    """Progress on a stream: a bar with the ETA when it is a terminal, one plain line per job otherwise.

    Failures are always reported (unless quiet), one line each."""

    def __init__(self, stream, quiet: bool) -> None:
        self.stream = stream
        self.quiet = quiet
        self.bar = not quiet and stream.isatty()
        self.start = time.perf_counter()
        self.failed = 0

    def __call__(self, done: int, total: int, record: dict[str, Any]) -> None:
        if self.quiet:
            return
        failed = record["status"] != "ok"
        self.failed += failed
        elapsed = time.perf_counter() - self.start
        eta = elapsed / done * (total - done)
        if self.bar:
            if failed:
                self.stream.write(f"\r\x1b[Kphonglab: job {record['name']} failed: {record['error']}\n")
            width = 30
            filled = width * done // total
            self.stream.write(f"\r\x1b[K[{'#' * filled}{'.' * (width - filled)}] {done}/{total} jobs"
                              f"{f', {self.failed} failed' if self.failed else ''}, "
                              f"{done / elapsed:.2f} jobs/s, ETA {_clock(eta)}")
            if done == total:
                self.stream.write("\n")
        else:
            status = f"failed: {record['error']}" if failed else "ok"
            self.stream.write(f"phonglab: [{done}/{total}] {record['name']} {status} "
                              f"({record['timings'].get('wall', 0):.1f} s, ETA {_clock(eta)})\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    seconds = int(math.ceil(seconds))
    hours, rest = divmod(seconds, 3600)
    return f"{hours}:{rest // 60:02d}:{rest % 60:02d}" if hours else f"{rest // 60}:{rest % 60:02d}"


def add_command(subparsers) -> argparse.ArgumentParser:
    """Add the ``batch`` subcommand to an argparse ``subparsers`` object; its ``func`` is `run_command`."""
    parser = subparsers.add_parser(
        "batch",
        help="render the jobs of a jobs file (sweeps, resume, parallel or on a Dask cluster)",
        description="Render every job of a TOML jobs file to OUTDIR/<name>.exr and OUTDIR/<name>.png, "
        "recording each job in OUTDIR/manifest.jsonl. Jobs already done (files present with the recorded "
        "SHA-256) are skipped, so an interrupted batch resumes where it stopped. Exit codes: 0 every job "
        "done, 1 some job failed, 2 invalid jobs file.",
    )
    parser.add_argument("jobs", type=Path, help="jobs file (TOML)")
    parser.add_argument("-o", "--output", type=Path, default=Path("out"), metavar="OUTDIR",
                        help="output folder, created if needed (default: ./out)")
    parser.add_argument("-j", "--workers", type=int, metavar="N",
                        help="local worker processes (default: the machine's cores; 0: this process)")
    parser.add_argument("--threads-per-worker", type=int, metavar="T",
                        help="kernel threads per local worker (default: cores // workers)")
    parser.add_argument("--recycle-after", type=int, default=DEFAULT_RECYCLE_AFTER, metavar="JOBS",
                        help=f"replace a local worker after this many jobs (default: {DEFAULT_RECYCLE_AFTER})")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="render on this Dask distributed scheduler's workers (they need phonglab)")
    parser.add_argument("-n", "--dry-run", action="store_true", help="list the jobs and what would be done")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--retry-failed", action="store_true", help="render only the jobs that failed before")
    again.add_argument("--overwrite", action="store_true", help="render every job, even those already done")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress and no summary line")
    parser.set_defaults(func=run_command)
    return parser


def _print_plan(result: BatchResult, stream) -> None:
    for job in result.jobs:
        values = " ".join(f"{key}={_canonical(value)}" for key, value in job.overrides.items())
        stream.write(f"{result.actions[job.name]:<8} {job.name:<40} {job.scene}  {values}".rstrip() + "\n")
    counts = {action: list(result.actions.values()).count(action) for action in ("run", "done", "failed",
                                                                                  "pending")}
    stream.write(f"{len(result.jobs)} jobs: " + ", ".join(f"{n} {a}" for a, n in counts.items() if n) + "\n")


def _summary(result: BatchResult, elapsed: float) -> str:
    ran = [job for job in result.jobs if result.actions[job.name] == "run"]
    ran_ok = sum(result.status(job) == "ok" for job in ran)
    skipped = len(result.jobs) - len(ran)
    rate = f", {len(ran) / elapsed:.2f} jobs/s" if ran and elapsed > 0 else ""
    return (f"phonglab: {len(result.jobs)} jobs in {result.outdir}: {ran_ok} rendered, {skipped} skipped, "
            f"{len(result.failed)} failed ({elapsed:.1f} s{rate})")


def _check_arguments(args: argparse.Namespace) -> None:
    for option, value, least in (("--workers", args.workers, 0), ("--threads-per-worker", args.threads_per_worker, 1),
                                 ("--recycle-after", args.recycle_after, 1)):
        if value is not None and value < least:
            raise JobsError(f"{option} must be >= {least}, got {value}")


def run_command(args: argparse.Namespace) -> int:
    """Run ``phonglab batch`` from parsed arguments; returns the exit code (0, 1 or 2)."""
    try:
        _check_arguments(args)
        if args.dry_run:
            result = run(args.jobs, args.output, retry_failed=args.retry_failed, overwrite=args.overwrite,
                         dry_run=True)
            _print_plan(result, sys.stdout)
            return EXIT_OK
        start = time.perf_counter()
        result = run(args.jobs, args.output, workers=args.workers, threads_per_worker=args.threads_per_worker,
                     recycle_after=args.recycle_after, scheduler=args.scheduler,
                     retry_failed=args.retry_failed, overwrite=args.overwrite,
                     progress=_Progress(sys.stderr, args.quiet))
    except JobsError as error:
        print(f"phonglab: error: {error}", file=sys.stderr)
        return EXIT_BAD_JOBS
    except KeyboardInterrupt:
        print("phonglab: interrupted; run the same command again to resume", file=sys.stderr)
        return 130
    except Exception as error:  # the cluster or the output folder failed: report on one line
        print(f"phonglab: error: {_one_line(error)}", file=sys.stderr)
        return EXIT_FAILED
    if not args.quiet:
        print(_summary(result, time.perf_counter() - start), file=sys.stderr)
    return result.exit_code


def main(argv: Sequence[str] | None = None) -> int:
    """The batch command on its own: ``main(["JOBS.toml", "-o", "OUTDIR"])`` returns the exit code.

    (Run it through ``phonglab batch`` or ``python -c``; ``python -m phonglab.batch`` would make every
    worker process execute this module a second time as its ``__main__``.)"""
    parser = argparse.ArgumentParser(prog="phonglab")
    commands = parser.add_subparsers(dest="command", required=True)
    add_command(commands)
    args = parser.parse_args(["batch", *(sys.argv[1:] if argv is None else argv)])
    return args.func(args)


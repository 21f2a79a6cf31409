"""Hostile scene files: generated from the JSON Schema and mutated from the shipped scenes, run through the CLI.

Every case runs ``phonglab render`` in-process on a tiny picture and must end in one of two ways:

- exit 0, stderr empty (``-q``), the output folder holding exactly the EXR and the PNG;
- exit 2, stderr exactly one line ``phonglab: error: …`` naming the scene file, no traceback, no warning
  line, nothing in the output folder (not even a temporary).

Anything else fails with the case's TOML text (hypothesis prints it with the falsifying example, and a
``@reproduce_failure`` blob). The budget is fixed and derandomised (same cases on every run); ``pytest
--hypothesis-show-statistics tests/fuzz`` shows how many cases were accepted and how many rejected.
A few real subprocesses cover what only a process shows (a FIFO, ``/dev/zero``, the exit status).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import tomllib
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, note, settings
from hypothesis import strategies as st

from helpers.scenes import MINIMAL_SPHERE
from phonglab.cli import main
from phonglab.scene import json_schema

DATA = Path(__file__).resolve().parents[2] / "data"
TEAPOT = DATA / "meshes" / "teapot.obj"

SIZE = ("--width", "3", "--height", "2", "--samples", "1")
"""The overrides that keep accepted renders tiny."""

CASES = {"schema": 450, "mutated": 650, "damaged": 150}
"""The fixed budget: 1,250 scene cases."""


def fuzz(cases: int) -> settings:
    """Derandomised (the same cases on every run), no example database, no deadline."""
    return settings(max_examples=cases, derandomize=True, database=None, deadline=None, print_blob=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


def _base(name: str) -> dict:
    """A shipped scene as a dict, its mesh path made absolute (cases run in their own folders)."""
    text = MINIMAL_SPHERE if name == "minimal" else (DATA / "scenes" / f"{name}.toml").read_text()
    document = tomllib.loads(text)
    for item in document.get("objects", []):
        if item.get("type") == "mesh":
            item["path"] = str(TEAPOT)
    return document


BASES = {name: _base(name) for name in ("default", "default_spectral", "minimal")}

# ---------------------------------------------------------------------------------------------------------
# TOML writing (tomllib only reads): everything as inline tables and arrays, which TOML allows at the top level


def _key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key, ensure_ascii=False)


def to_toml(value: object) -> str:
    """One TOML value (inline tables, arrays, strings, numbers, booleans)."""
    if isinstance(value, Deep):
        return "[" * value + "]" * value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(str(k))} = {to_toml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(to_toml(v) for v in value) + "]"
    raise TypeError(value)


def document_text(document: dict) -> str:
    return "".join(f"{_key(str(key))} = {to_toml(value)}\n" for key, value in document.items())


# ---------------------------------------------------------------------------------------------------------
# Hostile values

HOSTILE_NUMBERS = [math.nan, math.inf, -math.inf, -0.0, 0.0, 1e308, -1e308, 1e-320, 1e38, 3.5e38, 1e19, 1e30,
                   10**400, 2**63, -(2**63), 2**40, -1, 0, 1e-45, 180.0, 90.0001, 830.5, 359.0]
HOSTILE = st.one_of(
    st.sampled_from(HOSTILE_NUMBERS),
    st.sampled_from(["", "x" * 300, "nan", "../../etc/passwd", "/dev/zero", "\u00e9\u00e8", "CON", True, False,
                     [], {}, [1, 2], [1, 2, 3, 4], [[1, 2, 3]], {"illuminant": "nope"}, {"blackbody": -5},
                     {"samples": [[780, 1], [360, 1]]}, {"samples": [[360, 1], [360, 1], [830, 1]]},
                     {"csv": "/dev/zero"}, {"rgb": [1e300, 0, 0]}, "D65", "BabelColor Average/dark skin"]),
    st.lists(st.sampled_from(HOSTILE_NUMBERS), min_size=3, max_size=3),
    st.integers(min_value=-5, max_value=5),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=20),
)


class Deep(int):
    """An array nested this many levels deep (written as text: too deep to build and write recursively)."""


# ---------------------------------------------------------------------------------------------------------
# Documents from the JSON Schema

SCHEMA = json_schema()
MATERIAL_NAMES = ("m0", "m1")


def mostly(valid: st.SearchStrategy) -> st.SearchStrategy:
    """``valid`` nine times in ten, else a hostile value."""
    return st.one_of(*[valid] * 9, HOSTILE)


def _number(entry: dict, hostile: bool = True) -> st.SearchStrategy:
    low = entry.get("minimum", entry.get("exclusiveMinimum", -10.0))
    high = entry.get("maximum", entry.get("exclusiveMaximum", 10.0))
    low, high = max(low, -10.0), min(high, 10.0)
    valid = st.floats(min_value=min(low, high), max_value=max(low, high), allow_nan=False) if low <= high \
        else st.just(low)
    return mostly(valid) if hostile else valid


def from_schema(entry: dict, name: str = "") -> st.SearchStrategy:
    """Values for one JSON Schema entry: mostly valid, sometimes hostile."""
    if name in ("material", "back_material"):
        return st.sampled_from([*MATERIAL_NAMES, "missing"])
    if name in ("path", "csv"):
        return st.sampled_from([str(TEAPOT), "absent.obj", "", "/", "/dev/zero", "bad.obj", "inf.obj", "sub"])
    if "const" in entry:
        return st.just(entry["const"])
    if "enum" in entry:
        return mostly(st.sampled_from(entry["enum"]))
    if "oneOf" in entry or "anyOf" in entry:
        options = entry.get("oneOf", entry.get("anyOf"))
        if "type" in entry and entry["type"] == "number":
            return _number(entry)
        return st.one_of(*(from_schema(option, name) for option in options))
    kind = entry.get("type")
    if kind == "object":
        return _object(entry)
    if kind == "array":
        items = entry.get("items", {})
        size = entry.get("minItems", 0), entry.get("maxItems", 3)
        item = _number(items, hostile=False) if items.get("type") == "number" else from_schema(items)
        return mostly(st.lists(item, min_size=size[0], max_size=max(size)))
    if kind == "number":
        return _number(entry)
    if kind == "integer":
        return st.one_of(*[st.integers(min_value=max(entry.get("minimum", 0), 0), max_value=4)] * 9,
                         st.sampled_from([-1, 0, 2**40, 10**400, 2**63, 1.5]))
    if kind == "boolean":
        return mostly(st.booleans())
    if kind == "string":
        return mostly(st.text(max_size=12))
    return HOSTILE


@st.composite
def _object(draw, entry: dict) -> dict:
    properties = entry.get("properties", {})
    required = set(entry.get("required", ()))
    result = {}
    for key, sub in properties.items():
        if key in required or draw(st.integers(0, 3)) == 2:
            result[key] = draw(from_schema(sub, key))
    extra = entry.get("additionalProperties")
    if isinstance(extra, dict):  # [materials.NAME]
        for name in draw(st.lists(st.sampled_from(MATERIAL_NAMES), max_size=2, unique=True)):
            result[name] = draw(from_schema(extra))
    if draw(st.integers(0, 30)) == 17:
        result[draw(st.sampled_from(["bogus", "Width", "colour_spaces"]))] = 1
    return result


SCHEMA_DOCUMENTS = _object(SCHEMA)

# ---------------------------------------------------------------------------------------------------------
# Mutations of the shipped scenes


def _paths(value: object, prefix: tuple = ()) -> list[tuple]:
    """Every key path in a document (tuples of keys and indices)."""
    found = [prefix] if prefix else []
    if isinstance(value, dict):
        for key, item in value.items():
            found += _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            found += _paths(item, (*prefix, index))
    return found


def _parent(document: dict, path: tuple):
    node = document
    for step in path[:-1]:
        node = node[step]
    return node


@st.composite
def mutated_documents(draw) -> tuple[str, dict, tuple]:
    """(base name, mutated copy, the path of the last mutation)."""
    name = draw(st.sampled_from(sorted(BASES)))
    document = json.loads(json.dumps(BASES[name]))  # a deep copy
    path: tuple = ()
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(document)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = _parent(document, path)
        operation = draw(st.sampled_from(["delete", "replace", "replace", "replace", "unknown", "deep"]))
        if operation == "delete":
            del parent[path[-1]]
        elif operation == "replace":
            parent[path[-1]] = draw(HOSTILE)
        elif operation == "unknown" and isinstance(parent, dict):
            parent[f"{path[-1]}_x"] = 1
        elif operation == "deep":
            parent[path[-1]] = Deep(draw(st.sampled_from([40, 200, 2000])))
            break  # nothing to walk into
    return name, document, path


TEXT_DAMAGE = ["truncate", "delete_char", "duplicate_line", "garbage", "nul", "bom", "latin1", "huge_comment",
               "duplicate_table", "unclosed"]


class Blob(bytes):
    """Bytes whose repr stays short (a 17 MB case is shown by its size and start)."""

    def __repr__(self) -> str:
        return repr(bytes(self)) if len(self) <= 4000 else f"Blob({len(self)} bytes: {bytes(self[:200])!r} …)"


@st.composite
def damaged_texts(draw) -> bytes:
    """The shipped scene files' text, damaged: syntax errors, binary garbage, duplicate keys and tables."""
    name = draw(st.sampled_from(["default", "default_spectral"]))
    text = (DATA / "scenes" / f"{name}.toml").read_text().replace("../meshes/teapot.obj", str(TEAPOT))
    data = text.encode()
    damage = draw(st.sampled_from(TEXT_DAMAGE))
    at = draw(st.integers(0, len(data) - 1))
    if damage == "truncate":
        return data[:at]
    if damage == "delete_char":
        return data[:at] + data[at + 1:]
    if damage == "duplicate_line":
        lines = text.splitlines(keepends=True)
        index = draw(st.integers(0, len(lines) - 1))
        return "".join(lines[:index + 1] + lines[index:]).encode()
    if damage == "garbage":
        return data[:at] + draw(st.binary(min_size=1, max_size=64)) + data[at:]
    if damage == "nul":
        return data[:at] + b"\x00" + data[at:]
    if damage == "bom":
        return b"\xef\xbb\xbf" + data
    if damage == "latin1":
        return data[:at] + "é".encode("latin-1") + data[at:]
    if damage == "huge_comment":
        return Blob(data + b"# " + b"x" * (17 * 2**20) + b"\n")
    if damage == "duplicate_table":
        return data + b"\n[camera]\nposition = [0, 0, 1]\n"
    return data + b'\n[output]\nname = "unclosed\n'


# ---------------------------------------------------------------------------------------------------------
# Running one case


def _support_files(folder: Path) -> None:
    """The files the schema's path values refer to: a bad mesh, one with an inf vertex, a folder."""
    (folder / "bad.obj").write_bytes(b"\x00\xff\xfe garbage\n" * 10)
    (folder / "inf.obj").write_text("v inf 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (folder / "sub").mkdir()


def run_case(content: bytes, overrides: tuple[str, ...] = SIZE) -> int:
    """Render ``content`` as ``scene.toml``; assert the contract; return the exit code."""
    note(f"scene.toml = {Blob(content)!r}")
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        _support_files(folder)
        scene, out = folder / "scene.toml", folder / "out"
        scene.write_bytes(content)
        stderr = io.StringIO()
        with contextlib.redirect_stderr(stderr), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            code = main(["render", str(scene), "-o", str(out), "-q", *overrides])
        lines = stderr.getvalue().splitlines()
        written = sorted(p.name for p in out.iterdir()) if out.exists() else []
        assert not caught, [str(w.message) for w in caught]
        if code == 0:
            event("accepted")
            assert lines == []
            assert len(written) == 2 and {Path(n).suffix for n in written} == {".exr", ".png"}, written
        else:
            event("rejected")
            assert code == 2, (code, lines)
            assert len(lines) == 1 and lines[0].startswith("phonglab: error: ") and "scene.toml" in lines[0], lines
            assert written == [], written
        return code


def _encode(document: dict) -> bytes:
    return document_text(document).encode("utf-8", "surrogatepass")


@fuzz(CASES["schema"])
@given(SCHEMA_DOCUMENTS)
def test_documents_from_the_schema(document):
    run_case(_encode(document))


@fuzz(CASES["mutated"])
@given(mutated_documents())
def test_mutated_shipped_scenes(case):
    name, document, path = case
    note(f"base {name}, last mutation at {path}")
    # a mutated picture size is tested as written; the other sizes stay tiny
    size = [arg for key, value in zip(SIZE[::2], SIZE[1::2], strict=True)
            if path[:2] != ("render", key[2:]) for arg in (key, value)]
    run_case(_encode(document), tuple(size))


@fuzz(CASES["damaged"])
@given(damaged_texts())
def test_damaged_scene_texts(content):
    run_case(content)




# ---------------------------------------------------------------------------------------------------------
# Real processes: what only a process shows


def _process(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "phonglab", "render", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=120, env={**os.environ, "PYTHONWARNINGS": "default"})


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs mkfifo")
def test_process_fifo_scene_is_refused_without_blocking(tmp_path):
    os.mkfifo(tmp_path / "scene.toml")
    done = _process("scene.toml", "-o", "out", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        "phonglab: error: scene.toml: not a regular file (a FIFO): cannot read it as a scene file"]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/null"])
def test_process_device_scene_is_refused(tmp_path, device):
    if not os.path.exists(device):
        pytest.skip(f"no {device}")
    done = _process(device, "-o", "out", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        f"phonglab: error: {device}: not a regular file (a character device): cannot read it as a scene file"]


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("a = " + "[" * 3000 + "]" * 3000 + "\n" + MINIMAL_SPHERE, None),
        (MINIMAL_SPHERE.replace('material = "red"', 'material = "red"\nradius = 1' + "0" * 400), "objects[0].radius"),
        (MINIMAL_SPHERE + '[output]\nexposure = 1e308\ndisplay = "reinhard"\n', "output.exposure"),
        (MINIMAL_SPHERE.replace("diffuse = [1, 0, 0]", "emission = [1e6, 1e30, 1e300]"), "materials.red.emission"),
    ],
    ids=["deep-nesting", "radius-10**400", "exposure-1e308", "emission-1e300"],
)
def test_process_hostile_values_exit_2_with_one_line(tmp_path, text, key):
    (tmp_path / "scene.toml").write_text(text)
    done = _process("scene.toml", "-o", "out", *SIZE, cwd=tmp_path)
    assert (done.returncode, done.stdout) == (2, "")
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("phonglab: error: scene.toml"), lines
    assert key is None or f": {key}: " in lines[0]
    assert not (tmp_path / "out").exists()


def test_process_huge_picture_is_refused_before_allocating(tmp_path):
    (tmp_path / "scene.toml").write_text(MINIMAL_SPHERE)
    done = _process("scene.toml", "-o", "out", "--width", "100000", "--height", "100000", cwd=tmp_path)
    assert done.returncode == 2
    [line] = done.stderr.splitlines()
    assert re.match(r"phonglab: error: scene.toml: render: width × height × samples² needs about [\d,.]+ GiB", line)

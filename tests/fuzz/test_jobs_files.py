"""``phonglab batch`` on jobs files a hostile user would write, generated from ``shininess_exposure.toml``.

Each example starts from the shipped sweep (made tiny: 4 × 3 pixels, one sample) and mutates it: top-level
keys deleted, given the wrong type or unknown names; name templates with unsafe characters, unbalanced
braces, missing keys, colliding or overlong names; sweeps over missing keys, with empty, mismatched or
hostile values (NaN, ±inf, 1e308, 10**30, nested arrays, tables); ``set`` overrides of hostile values;
scene references that are missing, ``/dev/zero``, a FIFO or a folder; ``[[jobs]]`` entries; the TOML text
truncated, deeply nested or garbled; and special jobs paths. The batch runs in this process (``--workers 0``)
with a bounded time, and its outcome must be one of

- exit 0, every job's ``NAME.exr`` and ``NAME.png`` and ``manifest.jsonl`` in OUTDIR and nothing else;
- exit 2, exactly one stderr line ``phonglab: error: …`` naming the jobs file (with the key and value where
  there is one), OUTDIR not created.

Never a traceback, another exit code, a warning line, a left-over temporary or a hang. The seed is fixed
(derandomized, no example database), so a failure reproduces with the same pytest command; hypothesis prints
the falsifying example (the mutation, as data).
"""

from __future__ import annotations

import contextlib
import copy
import datetime
import json
import math
import os
import re
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, seed, settings
from hypothesis import strategies as st

from helpers.limits import time_limit
from phonglab.cli.main import main

EXAMPLES = 230
"""Examples (the issue asks for at least 200)."""
CASE_SECONDS = 120
"""The most one example may take before it counts as a hang."""

SOURCE = Path(__file__).parents[2] / "src" / "phonglab" / "data" / "jobs" / "shininess_exposure.toml"
BASE = tomllib.loads(SOURCE.read_text(encoding="utf-8"))
BASE["set"]["render"] = {"width": 4, "height": 3, "samples": 1}
BASE["grid"]["materials"]["teapot"]["shininess"] = [4, 64]

_HOSTILE = st.one_of(
    st.sampled_from([0, -1, 1, 2, 3.5, -0.0, 1e-320, 1e308, -1e308, math.nan, math.inf, -math.inf, 10**30,
                     -(2**63), 2**64, True, "", "x", "default", "../x", "a/b", [], [1], [[1, 2]], {}, {"a": 1},
                     datetime.date(2024, 1, 1)]),
    st.text(max_size=12),
    st.integers(-10, 10),
    st.floats(allow_nan=True, allow_infinity=True),
)
_KEYS = st.sampled_from(["render.width", "render.height", "render.samples", "output.exposure",
                         "materials.teapot.shininess", "materials.teapot.diffuse", "lights[0].diffuse",
                         "lights[99].diffuse", "camera.fov", "camera.position", "camera.position[1]",
                         "output.name", "nosuch.key", "render..width", "render.width[0]", "lights[x]",
                         "materials.teapot", "objects[0].radius", "render.model", "output.display"])
_TEMPLATES = st.one_of(
    st.sampled_from(["{scene}-{index}", "{index}", "x", "{scene}", "job-{materials.teapot.shininess}",
                     "{output.exposure}", "{nosuch}", "a/{index}", "..{index}", "~{index}", "{index", "index}",
                     "{}", "{{index}}", "-{index}", ".{index}", "{camera.position}-{index}", "a" * 240,
                     "a" * 195 + "{index}", "\u00e9{index}", "a b{index}", "{materials.teapot}",
                     "{lights[0].diffuse}-{index}", "x{render.width}"]),
    st.text(max_size=20),
)
_SCENES = st.sampled_from(["default", "missing.toml", "/dev/zero", "fifo.toml", "folder", "", "scene.toml",
                           "bad.toml", "../outside.toml", 5, ["default"], {"a": 1}])


def _at(doc: dict, dotted: str) -> dict:
    """The (created) table ``doc[a][b]`` for ``"a.b"``."""
    for part in dotted.split(".") if dotted else []:
        doc = doc.setdefault(part, {}) if isinstance(doc.get(part, {}), dict) else doc
    return doc


def _mutate(case: tuple) -> dict:
    """The jobs document a structural mutation gives."""
    doc = copy.deepcopy(BASE)
    kind = case[0]
    if kind == "delete":
        doc.pop(case[1], None)
    elif kind == "top_value":
        doc[case[1]] = case[2]
    elif kind == "unknown_key":
        doc[case[1]] = 1
    elif kind == "name":
        doc["name"] = case[1]
    elif kind == "grid":
        _, key, values = case
        doc["grid"][key] = values
    elif kind == "zip":
        _, key, values, other = case
        doc["zip"] = {key: values, "output.display": other}
    elif kind == "set":
        _, key, value = case
        doc["set"][key] = value
    elif kind == "scenes":
        doc["scenes"] = list(case[1])
    elif kind == "entry":
        _, scene, entry_set, sweep, name = case
        entry = {"scene": scene, "set": entry_set, "sweep": sweep}
        if name is not None:
            entry["name"] = name
        doc["jobs"] = [{k: v for k, v in entry.items() if v is not None}]
    elif kind == "aovs":
        doc["aovs"] = case[1]
    elif kind == "valid":
        _, shininess, exposures, template, aovs, displays = case
        doc["grid"] = {"materials.teapot.shininess": shininess, "output.exposure": exposures}
        doc["name"], doc["aovs"] = template, aovs
        if displays:
            doc["zip"] = {"output.display": displays, "output.png.bits": [8, 16, 8][: len(displays)]}
    return doc


_VALID = st.tuples(
    st.just("valid"), st.lists(st.integers(1, 128), min_size=1, max_size=2, unique=True),
    st.lists(st.sampled_from([-2, -0.5, 0, 0.25, 1, 3]), min_size=1, max_size=2, unique=True),
    st.sampled_from(["{index}", "j-{index}", "{scene}-{index}-{materials.teapot.shininess}", "run.{index}",
                     "x_{index}-ev{output.exposure}", "a" * 190 + "{index}"]),
    st.booleans(), st.lists(st.sampled_from(["clip", "reinhard", "agx"]), max_size=2))
MUTATIONS = st.one_of(
    _VALID,
    _VALID,
    st.tuples(st.just("delete"), st.sampled_from(["scenes", "name", "set", "grid"])),
    st.tuples(st.just("top_value"), st.sampled_from(["scenes", "name", "set", "grid", "zip", "jobs", "aovs"]),
              _HOSTILE),
    st.tuples(st.just("unknown_key"), st.sampled_from(["scene", "Grid", "sets", "jobs_", "x"])),
    st.tuples(st.just("name"), _TEMPLATES),
    st.tuples(st.just("grid"), _KEYS, st.one_of(st.lists(_HOSTILE, max_size=3), _HOSTILE)),
    st.tuples(st.just("zip"), _KEYS, st.lists(_HOSTILE, max_size=3),
              st.lists(st.sampled_from(["clip", "reinhard", "nope"]), min_size=1, max_size=3)),
    st.tuples(st.just("set"), _KEYS, _HOSTILE),
    st.tuples(st.just("scenes"), st.lists(_SCENES, max_size=3)),
    st.tuples(st.just("entry"), _SCENES, st.one_of(st.none(), st.dictionaries(_KEYS, _HOSTILE, max_size=2)),
              st.one_of(st.none(), _HOSTILE), st.one_of(st.none(), _TEMPLATES)),
    st.tuples(st.just("aovs"), _HOSTILE),
    st.tuples(st.just("text"), st.sampled_from(["truncate", "insert", "deep", "binary", "latin1", "empty",
                                                "huge_key"]),
              st.floats(0.0, 1.0), st.binary(min_size=1, max_size=8)),
    st.tuples(st.just("path"), st.sampled_from(["dev_zero", "fifo", "folder", "missing", "link_dev_zero"])),
    st.tuples(st.just("outdir"), st.sampled_from(["file", "below_file", "name_is_folder", "manifest_deep",
                                                  "manifest_garbage"])),
)


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, (int, datetime.date)):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def to_toml(doc: dict) -> str:
    """A TOML document of ``doc``: every top-level key as ``key = value`` (inline tables)."""
    return "".join(f"{json.dumps(key)} = {_toml_value(value)}\n" for key, value in doc.items())


def _text(case: tuple) -> bytes:
    _, how, where, noise = case
    text = to_toml(BASE).encode()
    at = int(len(text) * where)
    return {
        "truncate": text[:at],
        "insert": text[:at] + noise + text[at:],
        "deep": text + b"x = " + b"[" * 3000 + b"]" * 3000 + b"\n",
        "binary": noise * 50,
        "latin1": text + "# caf\u00e9\n".encode("latin-1"),
        "empty": b"",
        "huge_key": text + b"[set]\n" + b"a." * 3000 + b"b = 1\n",
    }[how]


def _prepare(case: tuple, folder: Path) -> tuple[Path, Path]:
    """Create the jobs file (and what it refers to) in ``folder``; returns (jobs path, OUTDIR)."""
    (folder / "scene.toml").write_text((SOURCE.parents[1] / "scenes" / "default.toml").read_text())
    (folder / "bad.toml").write_text("[render]\nwidth = -1\n")
    (folder / "folder").mkdir()
    os.mkfifo(folder / "fifo.toml")
    jobs = folder / "jobs.toml"
    outdir = folder / "out"
    kind = case[0]
    if kind == "text":
        jobs.write_bytes(_text(case))
    elif kind == "path":
        special = case[1]
        jobs = {"dev_zero": Path("/dev/zero"), "fifo": folder / "fifo.toml", "folder": folder / "folder",
                "missing": folder / "missing.toml", "link_dev_zero": jobs}[special]
        if special == "link_dev_zero":
            jobs.symlink_to("/dev/zero")
    elif kind == "outdir":
        jobs.write_text(to_toml(BASE))
        outdir = _hostile_outdir(case[1], folder)
    else:
        jobs.write_text(to_toml(_mutate(case)))
    return jobs, outdir


def _hostile_outdir(how: str, folder: Path) -> Path:
    """An OUTDIR that is a file, lies below one, or holds a folder in a job's place or a corrupt manifest."""
    if how == "file":
        (folder / "out").write_text("a file")
        return folder / "out"
    if how == "below_file":
        (folder / "plain").write_text("a file")
        return folder / "plain" / "out"
    outdir = folder / "out"
    outdir.mkdir()
    if how == "name_is_folder":
        (outdir / "teapot-s4-ev0.png").mkdir()
    elif how == "manifest_deep":
        (outdir / "manifest.jsonl").write_text("[" * 100_000 + "\n")
    else:
        (outdir / "manifest.jsonl").write_bytes(b"{\"record\": \"job\", \"id\": 5}\n\xff\xfe garbage\n{]\n")
    return outdir




def _listing(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def _records(manifest: Path) -> list[dict]:
    """The job records of a manifest (skipping the lines a hostile OUTDIR put there before)."""
    records = []
    for line in manifest.read_bytes().splitlines():
        with contextlib.suppress(ValueError, RecursionError):
            record = json.loads(line)
            if isinstance(record, dict) and record.get("record") == "job" and "name" in record:
                records.append(record)
    return records


def _what(line: str) -> str:
    """The kind of a rejection: the key it names (indices dropped), or the start of its reason."""
    parts = line.removeprefix("phonglab: error: ").split(": ")
    key = parts[1] if len(parts) > 2 else parts[-1][:30]
    return re.sub(r"\[\d+\]", "[i]", key.split(" (")[0])[:40]


def _check_case(case: tuple, folder: Path, capfd, note=lambda text: None) -> None:
    jobs, outdir = _prepare(case, folder)
    before = _listing(folder)
    capfd.readouterr()
    with time_limit(CASE_SECONDS):
        code = main(["batch", str(jobs), "-o", str(outdir), "--workers", "0", "-q"])
    captured = capfd.readouterr()
    lines = captured.err.splitlines()
    assert "Traceback" not in captured.err, captured.err
    assert not [line for line in lines if "warning" in line.lower()], captured.err
    assert all(line.startswith("phonglab: ") for line in lines), captured.err
    assert code in (0, 1, 2), (code, captured.err)
    after = _listing(folder)
    if code in (1, 2):
        note(f"exit {code}: {_what(lines[0]) if lines else ''}")
        assert len(lines) == 1 and lines[0].startswith("phonglab: error: "), captured.err
        assert jobs.name in lines[0] or outdir.name in lines[0], lines[0]
        assert after == before, f"left behind: {sorted(after - before)}"
        if code == 1:  # only an unusable OUTDIR is a failure rather than bad input
            assert case[0] == "outdir", (case, lines)
        return
    note("exit 0")
    assert lines == [], captured.err
    names = {r["name"] for r in _records(outdir / "manifest.jsonl") if r.get("status") == "ok"}
    made = {p.name for p in outdir.iterdir()}
    assert made == {"manifest.jsonl"} | {f"{n}.{kind}" for n in names for kind in ("exr", "png")}, made


@seed(20260614)
@settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True, print_blob=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(case=MUTATIONS)
def test_jobs_file_runs_or_is_rejected_on_one_line(case, tmp_path_factory, capfd):
    event(f"mutation: {case[0]}")
    _check_case(case, tmp_path_factory.mktemp("case"), capfd, note=event)


@pytest.mark.parametrize("how", ["file", "below_file"])
def test_unusable_outdir_is_one_line_and_writes_nothing(how, tmp_path, capfd):
    _check_case(("outdir", how), tmp_path, capfd)

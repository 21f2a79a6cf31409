"""The small sweep the batch and batch command-line tests render, and helpers that read what a batch wrote.

Every render is tiny (the default scene at 32×24 pixels, one sample per pixel) so the tests stay fast on two
cores.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from phonglab.batch import MANIFEST_NAME, Job, load_jobs, run
from phonglab.batch.keys import flatten_keys

TINY = {"render": {"width": 32, "height": 24, "samples": 1}}
SWEEP = {
    "scenes": ["default"],
    "name": "{scene}-s{materials.teapot.shininess}-ev{output.exposure}",
    "set": TINY,
    "grid": {"materials.teapot.shininess": [4, 16, 64, 128], "output.exposure": [-1, 1]},
}
NAMES = sorted(f"default-s{s}-ev{e}" for s in (4, 16, 64, 128) for e in (-1, 1))

SWEEP_TOML = """
scenes = ["default"]
name = "{scene}-s{materials.teapot.shininess}-ev{output.exposure}"
[set]
render.width = 32
render.height = 24
render.samples = 1
[grid]
materials.teapot.shininess = [4, 16, 64, 128]
output.exposure = [-1, 1]
"""
"""`SWEEP` as a TOML jobs file."""

OVERFLOW = {"scene": "default", "name": "overflow", "sweep": False,
            "set": {**{f"render.{k}": v for k, v in TINY["render"].items()},
                    "render.width": 10**6, "render.height": 10**6}}
"""A ``[[jobs]]`` entry that fails when it renders: a valid scene whose picture overflows memory (about 60 TiB,
refused by `phonglab.render.check_memory` before anything is allocated; values that would overflow float32
are refused when the jobs file is read)."""


def outputs(folder: Path) -> dict[str, bytes]:
    """Every EXR and PNG in ``folder``, file name → bytes."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.suffix in (".exr", ".png")}


def manifest(folder: Path) -> list[dict]:
    """The records of ``folder``'s manifest; every line must be a complete record."""
    lines = (folder / MANIFEST_NAME).read_text(encoding="utf-8").splitlines()
    return [json.loads(line) for line in lines]


def job_records(folder: Path) -> list[dict]:
    """The manifest's job records, in file order."""
    return [r for r in manifest(folder) if r["record"] == "job"]


def complete_records(folder: Path) -> list[dict]:
    """The manifest's complete records (a killed run may leave a partial last line)."""
    try:
        data = (folder / MANIFEST_NAME).read_bytes()
    except FileNotFoundError:
        return []
    records = []
    for line in data.split(b"\n"):
        try:
            records.append(json.loads(line))
        except ValueError:
            pass
    return records


def assert_consistent(folder: Path, names) -> None:
    """Every job's latest record is ok and its hashes are those of the files; no temporary files."""
    latest = {r["name"]: r for r in job_records(folder)}
    assert sorted(latest) == sorted(names)
    for name, record in latest.items():
        assert record["status"] == "ok", record
        for kind in ("exr", "png"):
            entry = record["outputs"][kind]
            data = (folder / f"{name}.{kind}").read_bytes()
            assert entry == {"file": f"{name}.{kind}", "sha256": hashlib.sha256(data).hexdigest(),
                             "bytes": len(data)}
    assert not [p.name for p in folder.iterdir() if p.name.startswith(".")]


def write_toml(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` (creating its folder); returns ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def jobs_file(folder: Path, doc: dict) -> Path:
    """Write ``doc`` as ``folder/jobs.toml`` (only the shapes these tests use: ``scenes``, ``name``, tables
    of dotted keys and ``[[jobs]]`` entries with an inline ``set``)."""
    lines = [f"{key} = {json.dumps(doc[key])}" for key in ("scenes", "name") if key in doc]
    for section in ("set", "grid", "zip"):
        if section in doc:
            lines.append(f"[{section}]")
            lines += [f"{json.dumps(k)} = {json.dumps(v)}" for k, v in flatten_keys(doc[section])]
    for entry in doc.get("jobs", []):
        lines.append("[[jobs]]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in entry.items() if k != "set"]
        if "set" in entry:
            pairs = ", ".join(f"{json.dumps(k)} = {json.dumps(v)}" for k, v in entry["set"].items())
            lines.append(f"set = {{{pairs}}}")
    return write_toml(folder / "jobs.toml", "\n".join(lines) + "\n")


class KillsItsWorker:
    """Unpickling this in a worker process ends that process at once, as a crash would."""

    def __reduce__(self):
        return (os._exit, (3,))


def crash_scenario(outdir: str) -> None:
    """Run the sweep plus a job that kills its worker (run as a script: see the executors tests); print the
    failed names and the crashed job's error as JSON."""
    jobs = load_jobs(SWEEP)
    bomb = Job(len(jobs), "crash", "default", dict(jobs[0].doc, bomb=KillsItsWorker()), None, "default.toml", {}, {},
               False, "0" * 64)
    result = run([bomb, *jobs], outdir, workers=2)
    print(json.dumps({"failed": [j.name for j in result.failed], "error": result.records["crash"]["error"]}))

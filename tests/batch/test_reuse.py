"""Sweeps that reuse work: jobs with one camera, geometry and size are traced once and shaded per job.

The 12-job ``data/jobs/shininess_exposure.toml`` (4 shininess values × 3 exposures at 480×270, 2×2 samples) is
one trace and 4 shadings; every file is byte for byte the one its job gets rendered alone.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from helpers.batch_sweep import (
    NAMES,
    SWEEP,
    assert_consistent,
    complete_records,
    job_records,
    manifest,
    outputs,
)
from phonglab.batch import load_jobs, render_job, run
from phonglab.batch.run import render_groups

SHININESS_EXPOSURE = Path(__file__).resolve().parents[2] / "data" / "jobs" / "shininess_exposure.toml"


@pytest.fixture(scope="module")
def alone(reference) -> dict[str, bytes]:
    """The 12 jobs' files, each job rendered by itself (a group of one) in this process, name → bytes.

    (``reference`` warms numba's on-disk cache first, see the batch tests' conftest.)"""
    files = {}
    for job in load_jobs(SHININESS_EXPOSURE):
        result = render_job(job)
        assert result["status"] == "ok" and "reused_trace" not in result, result.get("error")
        files.update({f"{job.name}.{kind}": data for kind, data in result["files"].items()})
    assert len(files) == 24
    return files


def _count(monkeypatch) -> dict[str, int]:
    """Count the calls of phonglab.render.trace_scene and shade_scene (the batch imports them per job)."""
    import phonglab.render

    calls = {"trace_scene": 0, "shade_scene": 0}
    for name in calls:
        real = getattr(phonglab.render, name)

        def counting(*args, _real=real, _name=name, **kwargs):
            calls[_name] += 1
            return _real(*args, **kwargs)

        monkeypatch.setattr(phonglab.render, name, counting)
    return calls


class TestTraceKey:
    def test_a_shininess_and_exposure_sweep_has_one_trace_key_and_one_render_key_per_shininess(self):
        jobs = load_jobs(SHININESS_EXPOSURE)
        assert len(jobs) == 12 and len({job.trace_key for job in jobs}) == 1
        assert len({job.render_key for job in jobs}) == 4

    @pytest.mark.parametrize("key, value", [
        ("lights[0].diffuse", [1, 0, 0]), ("render.model", "opengl"), ("render.background", [1, 1, 1]),
        ("render.two_sided", True), ("objects[1].material", "gold"), ("output.exposure", 2),
    ])
    def test_shading_and_output_changes_keep_the_trace_key(self, key, value):
        jobs = load_jobs({"scenes": ["default"], "zip": {key: [value]}})
        assert jobs[0].trace_key == load_jobs({"scenes": ["default"]})[0].trace_key
        assert jobs[0].render_key != load_jobs({"scenes": ["default"]})[0].render_key or key.startswith("output")

    @pytest.mark.parametrize("key, value", [
        ("camera.fov", 20), ("camera.position", [0, 4, 8]), ("render.width", 100), ("render.samples", 1),
        ("objects[2].radius", 0.3), ("objects[1].scale", 0.5), ("objects[1].translate", [0, 0.1, 0]),
    ])
    def test_camera_geometry_and_size_changes_change_it(self, key, value):
        jobs = load_jobs({"scenes": ["default"], "zip": {key: [value]}})
        assert jobs[0].trace_key != load_jobs({"scenes": ["default"]})[0].trace_key

    def test_an_unknown_part_of_the_document_changes_it(self):
        job = load_jobs({"scenes": ["default"]})[0]
        assert dataclasses.replace(job, doc=dict(job.doc, extra=1)).trace_key != job.trace_key


@pytest.mark.parametrize("workers, shininess", [
    (1, [[4, 16, 64, 128]]), (2, [[4, 16], [64, 128]]), (3, [[4], [16], [64, 128]]),
    (8, [[4], [16], [64], [128]]),  # a render key is never split
])
def test_a_trace_group_is_split_among_more_workers_by_render_key(workers, shininess):
    jobs = load_jobs(SHININESS_EXPOSURE)
    groups = render_groups(jobs, workers=workers)
    assert [sorted({j.sweep["materials.teapot.shininess"] for j in g}) for g in groups] == shininess
    assert [job for group in groups for job in group] == jobs  # every job once, in batch order
    assert render_groups(jobs, reuse=False, workers=workers) == [(job,) for job in jobs]


def test_the_12_job_sweep_is_one_trace_four_shadings_and_the_bytes_of_each_job_alone(alone, tmp_path, monkeypatch):
    calls = _count(monkeypatch)
    outdir = tmp_path / "out"
    assert run(SHININESS_EXPOSURE, outdir, workers=0).exit_code == 0
    assert calls == {"trace_scene": 1, "shade_scene": 4}
    assert outputs(outdir) == alone
    records = job_records(outdir)
    assert [r["reused_trace"] for r in records] == [None] + ["teapot-s4-ev-1"] * 11
    assert {r["name"]: r["reused_render"] for r in records} == {
        f"teapot-s{s}-ev{e}": None if e == -1 else f"teapot-s{s}-ev-1" for s in (4, 16, 64, 128) for e in (-1, 0, 1)}
    assert ["trace" in r["timings"] for r in records] == [True] + [False] * 11
    assert [r["name"] for r in records if "shade" in r["timings"]] == [f"teapot-s{s}-ev-1" for s in (4, 16, 64, 128)]
    assert [(r["traces"], r["renders"]) for r in manifest(outdir) if r["record"] == "run"] == [(1, 4)]


def test_no_reuse_renders_every_job_alone_and_writes_the_same_bytes(alone, tmp_path, monkeypatch):
    calls = _count(monkeypatch)
    outdir = tmp_path / "out"
    assert run(SHININESS_EXPOSURE, outdir, workers=0, reuse=False).exit_code == 0
    assert calls == {"trace_scene": 12, "shade_scene": 12}
    assert outputs(outdir) == alone
    assert [(r["traces"], r["renders"]) for r in manifest(outdir) if r["record"] == "run"] == [(12, 12)]
    records = job_records(outdir)
    assert [(r["reused_trace"], r["reused_render"]) for r in records] == [(None, None)] * 12
    assert all("trace" in r["timings"] and "shade" in r["timings"] for r in records)


def test_sigkill_while_a_shared_trace_is_shaded_then_resume(alone, tmp_path):
    """Kill the batch (parent and worker) while its one group renders; the rerun traces again and writes the
    bytes of each job alone, and the manifest is consistent."""
    outdir = tmp_path / "out"
    command = [sys.executable, "-m", "phonglab", "batch", str(SHININESS_EXPOSURE), "-o", str(outdir), "-j", "1",
               "-q"]
    process = subprocess.Popen(command, start_new_session=True, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and process.poll() is None and \
                not any(r.get("record") == "run" for r in complete_records(outdir)):
            time.sleep(0.002)
        time.sleep(0.2)  # the worker is loading, tracing or shading the group (about 2 s of work)
    finally:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
        process.stderr.close()
    assert process.returncode == -signal.SIGKILL, "the batch finished before it could be killed"
    assert not [r for r in complete_records(outdir) if r.get("record") == "job"]
    finished = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert finished.returncode == 0, finished.stderr
    assert outputs(outdir) == alone
    assert_consistent(outdir, [name.removesuffix(".exr") for name in alone if name.endswith(".exr")])
    assert [r["traces"] for r in manifest(outdir) if r["record"] == "run"] == [1, 1]


def test_a_resumed_sweep_traces_once_for_the_jobs_left(reference, tmp_path, monkeypatch):
    outdir = tmp_path / "out"
    assert run(SWEEP, outdir, workers=0).exit_code == 0
    for name in ("default-s16-ev1", "default-s64-ev-1"):
        (outdir / f"{name}.png").unlink()
    calls = _count(monkeypatch)
    result = run(SWEEP, outdir, workers=0)
    assert calls == {"trace_scene": 1, "shade_scene": 2}
    assert sorted(n for n, a in result.actions.items() if a == "run") == ["default-s16-ev1", "default-s64-ev-1"]
    assert [r["reused_trace"] for r in job_records(outdir)[len(NAMES):]] == [None, "default-s16-ev1"]
    assert outputs(outdir) == reference
    assert_consistent(outdir, NAMES)

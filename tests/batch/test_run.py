"""phonglab.batch.run: the files and their provenance, failures, overwrite, dry runs, the result."""

from __future__ import annotations

import hashlib
import sys
import tempfile
from pathlib import Path

import phonglab
import phonglab.batch
import phonglab.errors
from helpers.batch_sweep import NAMES, OVERFLOW, SWEEP, TINY, job_records, manifest, outputs
from helpers.calls import record_calls
from phonglab.batch import BatchResult, load_jobs, run
from phonglab.cli.exit_codes import ExitCode
from phonglab.io.exr import read_exr
from phonglab.io.png import read_png


def read_exr_bytes(data: bytes):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "x.exr"
        path.write_bytes(data)
        return read_exr(path)


def test_public_names():
    assert callable(run) and run.__module__ == "phonglab.batch.run"  # the function, not its module
    assert {"run", "load_jobs", "Job", "BatchResult", "JobsError", "MANIFEST_NAME"} <= set(phonglab.batch.__all__)
    assert phonglab.batch.JobsError is phonglab.errors.JobsError and phonglab.batch.MANIFEST_NAME == "manifest.jsonl"


def test_outputs_are_the_renders_with_provenance(reference):
    rgb, header, _ = read_exr_bytes(reference["default-s16-ev1.exr"])
    assert rgb.shape == (24, 32, 3)
    assert header["phonglab:scene"] == "default.toml" and header["phonglab:version"] == phonglab.__version__
    assert not any("time" in key.lower() or "date" in key.lower() for key in header if key not in
                   ("lineOrder",))
    jobs = {j.name: j for j in load_jobs(SWEEP)}
    assert header["phonglab:scene_sha256"] == jobs["default-s16-ev1"].scene_sha256
    # exposure changes the PNG's pixels only; the shininess changes the EXR's
    assert (read_exr_bytes(reference["default-s16-ev-1.exr"])[0] == rgb).all()
    assert not (read_exr_bytes(reference["default-s64-ev1.exr"])[0] == rgb).all()
    assert reference["default-s16-ev1.png"] != reference["default-s16-ev-1.png"]


def test_png_outputs_are_readable(reference, tmp_path):
    path = tmp_path / "x.png"
    path.write_bytes(reference["default-s4-ev1.png"])
    image, text, srgb = read_png(path)
    assert image.shape == (24, 32, 3) and srgb and text["phonglab:exposure_ev"] == "1"


def _assert_consistent_subset(outdir: Path, names) -> None:
    latest = {r["name"]: r for r in job_records(outdir) if r["status"] == "ok"}
    assert sorted(latest) == sorted(names)
    for name in names:
        for kind in ("exr", "png"):
            data = (outdir / f"{name}.{kind}").read_bytes()
            assert latest[name]["outputs"][kind]["sha256"] == hashlib.sha256(data).hexdigest()


def test_failing_job_is_recorded_and_the_others_finish(tmp_path):
    doc = dict(SWEEP, jobs=[OVERFLOW])
    outdir = tmp_path / "out"
    result = run(doc, outdir, workers=2)
    assert result.exit_code == ExitCode.FAILURE == 1 and [j.name for j in result.failed] == ["overflow"]
    record = result.records["overflow"]
    assert record["status"] == "failed" and record["outputs"] is None
    assert "GiB of memory" in record["error"] and "Traceback" in record["traceback"]
    assert not (outdir / "overflow.exr").exists() and not (outdir / "overflow.png").exists()
    _assert_consistent_subset(outdir, NAMES)
    # a plain rerun leaves the failure alone; retry_failed reruns only it
    again = run(doc, outdir, workers=0)
    assert again.actions["overflow"] == "failed" and again.exit_code == 1
    before = len(job_records(outdir))
    retried = run(doc, outdir, workers=0, retry_failed=True)
    assert [r["name"] for r in job_records(outdir)[before:]] == ["overflow"]
    assert retried.actions["overflow"] == "run" and set(retried.actions.values()) == {"run", "done"}


def test_overwrite_renders_everything_again(reference, tmp_path):
    outdir = tmp_path / "out"
    assert run(SWEEP, outdir, workers=0).exit_code == ExitCode.OK == 0
    result = run(SWEEP, outdir, workers=0, overwrite=True)
    assert set(result.actions.values()) == {"run"} and len(job_records(outdir)) == 16
    assert outputs(outdir) == reference


def test_dry_run_plans_and_writes_nothing(tmp_path):
    result = run(SWEEP, tmp_path / "out", dry_run=True)
    assert isinstance(result, BatchResult) and set(result.actions.values()) == {"run"}
    assert [result.status(job) for job in result.jobs] == ["pending"] * 8 and result.exit_code == 0
    assert not (tmp_path / "out").exists()


def test_progress_is_called_once_per_rendered_job(tmp_path):
    calls = []
    doc = dict(SWEEP, grid={"materials.teapot.shininess": [4, 16], "output.exposure": [0]})
    run(doc, tmp_path / "out", workers=0, progress=lambda done, total, record: calls.append(
        (done, total, record["name"], record["status"])))
    assert calls == [(1, 2, "default-s4-ev0", "ok"), (2, 2, "default-s16-ev0", "ok")]


DISPLAY_SWEEP = {
    "scenes": ["default"], "name": "{scene}-{index}", "set": {**TINY, "output.png.bits": 16},
    "zip": {"output.exposure": [-1, 0, 1.5, 0], "output.display": ["clip", "reinhard", "agx", "clip"],
            "output.encoding": ["srgb", "display-p3", "gamma2.2", "srgb"], "output.dither_seed": [0, 7, 7, 3]},
}
"""Four jobs that differ only in their PNG: one render."""


def _count_renders(monkeypatch) -> list:
    """Count the renders: calls of phonglab.render.shade_scene (the batch imports it when a job runs)."""
    import phonglab.render

    return record_calls(monkeypatch, phonglab.render, "shade_scene")


def test_jobs_differing_only_in_output_settings_render_once(tmp_path, monkeypatch):
    doc = DISPLAY_SWEEP
    jobs = load_jobs(doc)
    assert len({job.render_key for job in jobs}) == 1 and len({job.id for job in jobs}) == 4
    alone = {job.name: phonglab.batch.render_job(job)["files"] for job in jobs}  # each rendered by itself
    calls = _count_renders(monkeypatch)
    outdir = tmp_path / "out"
    assert run(doc, outdir, workers=0).exit_code == 0
    assert len(calls) == 1
    for name, files in alone.items():
        for kind in ("exr", "png"):
            assert (outdir / f"{name}.{kind}").read_bytes() == files[kind], (name, kind)
    records = job_records(outdir)
    first = jobs[0].name
    assert [r["reused_render"] for r in records] == [None, first, first, first]
    assert "shade" in records[0]["timings"] and not any("shade" in r["timings"] for r in records[1:])
    assert [r["renders"] for r in manifest(outdir) if r["record"] == "run"] == [1]
    # resume: everything is done, nothing renders again
    again = run(doc, outdir, workers=0)
    assert set(again.actions.values()) == {"done"} and len(calls) == 1


def test_an_exposure_sweep_over_several_scenes_renders_each_scene_once(reference, tmp_path, monkeypatch):
    calls = _count_renders(monkeypatch)
    assert run(SWEEP, tmp_path / "out", workers=0).exit_code == 0
    assert len(calls) == 4  # 4 shininess values × 2 exposures
    assert outputs(tmp_path / "out") == reference
    reused = {r["name"]: r["reused_render"] for r in job_records(tmp_path / "out")}
    assert reused == {f"default-s{s}-ev{e}": None if e == -1 else f"default-s{s}-ev-1"
                      for s in (4, 16, 64, 128) for e in (-1, 1)}


def test_a_failed_shared_render_fails_every_job_of_the_group(tmp_path):
    entry = dict(OVERFLOW, set={**OVERFLOW["set"], "output.exposure": 0})
    doc = {"jobs": [entry, dict(entry, name="overflow-ev1", set={**OVERFLOW["set"], "output.exposure": 1})]}
    result = run(doc, tmp_path / "out", workers=0)
    assert [job.name for job in result.failed] == ["overflow", "overflow-ev1"]
    errors = {name: record["error"] for name, record in result.records.items()}
    assert errors["overflow"] == errors["overflow-ev1"] and "GiB of memory" in errors["overflow"]
    assert result.records["overflow-ev1"]["reused_render"] == "overflow"


def test_folder_where_a_job_file_must_go_fails_before_anything_renders(tmp_path):
    import errno

    import pytest

    outdir = tmp_path / "out"
    (outdir / f"{NAMES[3]}.png").mkdir(parents=True)
    with pytest.raises(IsADirectoryError) as info:
        run(SWEEP, outdir, workers=0)
    assert (info.value.errno, info.value.filename) == (errno.EISDIR, str(outdir / f"{NAMES[3]}.png"))
    assert sorted(p.name for p in outdir.iterdir()) == [f"{NAMES[3]}.png"]  # no manifest, no other job's files


def test_a_job_whose_png_cannot_be_written_keeps_no_exr_either(tmp_path, monkeypatch):
    import errno
    import importlib
    import os

    batch_run = importlib.import_module("phonglab.batch.run")  # (phonglab.batch.run is also the function)
    real = batch_run.atomic_files

    def png_full(folder, writers):
        def failing(tmp):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        return real(folder, {name: failing if name.endswith(".png") else write for name, write in writers.items()})

    monkeypatch.setattr(batch_run, "atomic_files", png_full)
    outdir = tmp_path / "out"
    result = run({**SWEEP, "grid": {"materials.teapot.shininess": [4], "output.exposure": [1]}}, outdir, workers=0)
    assert result.exit_code == ExitCode.FAILURE
    assert "No space left on device" in job_records(outdir)[-1]["error"]
    assert sorted(p.name for p in outdir.iterdir()) == ["manifest.jsonl"]


def test_a_groups_files_are_written_several_jobs_at_once_and_recorded_in_batch_order(reference, tmp_path,
                                                                                     monkeypatch):
    import threading

    run_module = sys.modules["phonglab.batch.run"]
    writers = []
    real = run_module._write_files

    def recording(*args):
        writers.append(threading.current_thread().name)
        return real(*args)

    monkeypatch.setattr(run_module, "_write_files", recording)
    outdir = tmp_path / "out"
    assert run(SWEEP, outdir, workers=0).exit_code == 0  # one group of 8 jobs
    assert len(writers) == 8 and len(set(writers)) > 1 and all(n.startswith("phonglab-batch-write") for n in writers)
    assert [r["index"] for r in job_records(outdir)] == list(range(8))
    assert outputs(outdir) == reference


def test_in_this_process_a_jobs_files_are_written_while_the_jobs_after_it_render(reference, tmp_path, monkeypatch):
    import threading

    import phonglab.output

    run_module = sys.modules["phonglab.batch.run"]
    last = load_jobs(SWEEP)[-1].name
    first_written, seen = threading.Event(), []
    real_record, real_png = run_module._record, phonglab.output._display_png

    def record(job, *args):
        made = real_record(job, *args)
        if job.index == 0:
            first_written.set()
        return made

    def png(rgb, space, settings, attributes, tag):
        if settings.name == last:  # the last job's PNG waits for the first job's files
            seen.append(first_written.wait(60))
        return real_png(rgb, space, settings, attributes, tag)

    monkeypatch.setattr(run_module, "_record", record)
    monkeypatch.setattr(phonglab.output, "_display_png", png)
    result = run(SWEEP, tmp_path, workers=0)
    assert result.exit_code == 0 and outputs(tmp_path) == reference
    assert seen == [True]

"""phonglab.batch.manifest: resume after a crash, output verification, partial lines, SIGKILL at any point."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from helpers.batch_sweep import (
    NAMES,
    SWEEP,
    SWEEP_TOML,
    assert_consistent,
    complete_records,
    job_records,
    manifest,
    outputs,
    write_toml,
)
from phonglab.batch import MANIFEST_NAME, run
from phonglab.batch.manifest import Manifest


class TestManifest:
    def test_appends_whole_lines_and_cuts_a_partial_last_line(self, tmp_path):
        path = tmp_path / MANIFEST_NAME
        with Manifest(path) as m:
            m.append({"record": "job", "id": "a", "status": "ok"})
        with open(path, "ab") as stream:
            stream.write(b'{"record": "job", "id": "b", "sta')  # cut short by a crash
        assert [r["id"] for r in Manifest(path).records()] == ["a"]
        with Manifest(path) as m:
            m.append({"record": "job", "id": "a", "status": "failed"})
        assert path.read_bytes().count(b"\n") == 2 and path.read_bytes().endswith(b"\n")
        assert Manifest(path).latest() == {"a": {"record": "job", "id": "a", "status": "failed"}}

    def test_a_missing_manifest_has_no_records(self, tmp_path):
        assert Manifest(tmp_path / MANIFEST_NAME).records() == []

    def test_a_line_not_made_durable_is_handed_to_the_os_at_once_and_synced_on_closing(self, tmp_path,
                                                                                      monkeypatch):
        path = tmp_path / MANIFEST_NAME
        synced = _count_syncs(monkeypatch)
        with Manifest(path) as m:
            m.append({"record": "job", "id": "a"}, durable=False)
            assert [r["id"] for r in Manifest(path).records()] == ["a"] and synced == []
            m.append({"record": "job", "id": "b"})
            assert synced == [2]
        assert synced == [2, 2]


def _count_syncs(monkeypatch) -> list[int]:
    """Patch `Manifest` to list, at each fsync of the manifest, how many lines the file holds then."""
    synced: list[int] = []
    real = Manifest._sync

    def counting(self):
        real(self)
        synced.append(self.path.read_bytes().count(b"\n"))

    monkeypatch.setattr(Manifest, "_sync", counting)
    return synced


def test_a_render_groups_records_are_fsynced_together_after_its_last_job(reference, tmp_path, monkeypatch):
    synced = _count_syncs(monkeypatch)
    assert run(SWEEP, tmp_path / "shared", workers=0).exit_code == 0  # one group: the run record, 8 jobs
    assert synced == [1, 9, 9]  # the run record, the group after its last job, and on closing
    synced.clear()
    assert run(SWEEP, tmp_path / "alone", workers=0, reuse=False).exit_code == 0  # 8 groups of one job
    assert synced == [1, 2, 3, 4, 5, 6, 7, 8, 9, 9]


def test_resume_skips_verified_outputs_and_redoes_the_rest(reference, tmp_path):
    outdir = tmp_path / "out"
    run(SWEEP, outdir, workers=0)
    first = len(job_records(outdir))
    truncated, foreign, missing, tampered = (outdir / f"{n}" for n in (
        "default-s4-ev-1.exr", "default-s16-ev1.png", "default-s64-ev-1.exr", "default-s128-ev1.png"))
    truncated.write_bytes(truncated.read_bytes()[:100])            # a partial file
    foreign.write_bytes(reference["default-s4-ev1.png"])           # a valid PNG, but not this job's
    missing.unlink()
    tampered.write_bytes(tampered.read_bytes() + b"\0")            # readable header, wrong hash
    stale = outdir / ".default-s4-ev-1.exr.tmp-abc123"             # what a crash mid-write leaves
    stale.write_bytes(b"partial")
    result = run(SWEEP, outdir, workers=0)
    rerun = sorted(r["name"] for r in job_records(outdir)[first:])
    assert rerun == ["default-s128-ev1", "default-s16-ev1", "default-s4-ev-1", "default-s64-ev-1"]
    assert sum(a == "done" for a in result.actions.values()) == 4
    assert outputs(outdir) == reference
    assert_consistent(outdir, NAMES)
    # everything verified: nothing runs, the manifest is unchanged
    size = (outdir / MANIFEST_NAME).stat().st_size
    assert set(run(SWEEP, outdir, workers=0).actions.values()) == {"done"}
    assert (outdir / MANIFEST_NAME).stat().st_size == size


def test_foreign_file_without_a_record_is_replaced(reference, tmp_path):
    outdir = tmp_path / "out"
    outdir.mkdir()
    (outdir / "default-s4-ev1.exr").write_bytes(reference["default-s64-ev1.exr"])
    assert run(SWEEP, outdir, workers=0).actions["default-s4-ev1"] == "run"
    assert outputs(outdir) == reference


def test_partial_manifest_line_is_repaired(reference, tmp_path):
    outdir = tmp_path / "out"
    run(dict(SWEEP, grid={"materials.teapot.shininess": [4], "output.exposure": [-1, 1]}), outdir, workers=0)
    with open(outdir / MANIFEST_NAME, "ab") as stream:
        stream.write(b'{"record": "job", "name": "default-s16-ev-1", "sta')  # cut short by a crash
    run(SWEEP, outdir, workers=0)
    assert_consistent(outdir, NAMES)
    assert outputs(outdir) == reference


_SLOWER_SWEEP_TOML = SWEEP_TOML.replace("render.width = 32", "render.width = 320").replace(
    "render.height = 24", "render.height = 240").replace("render.samples = 1", "render.samples = 2")
"""`SWEEP_TOML` at 320×240 × 4 samples: jobs of tens of milliseconds, so that a kill lands between them even
when the machine is loaded (tiny jobs can all finish between two looks at the manifest)."""


def test_sigkill_at_several_points_then_resume(reference, tmp_path):
    """Kill the whole batch (parent and workers) with SIGKILL after 0, 2 and 2 more finished jobs; each rerun
    resumes; the final outputs are the uninterrupted run's bytes and the manifest is consistent.

    Without reuse, so that the 8 jobs finish one by one (with reuse the sweep is one group: see
    `test_sigkill_while_a_shared_trace_is_shaded_then_resume`), in steps small enough that the last kill comes
    before all 8 are done. (``reference`` warms numba's cache first, so every process runs the same kernels.)"""
    jobs = write_toml(tmp_path / "jobs.toml", _SLOWER_SWEEP_TOML)
    uninterrupted = tmp_path / "uninterrupted"
    assert run(jobs, uninterrupted, workers=0, reuse=False).exit_code == 0
    outdir = tmp_path / "out"
    command = [sys.executable, "-m", "phonglab", "batch", str(jobs), "-o", str(outdir), "--workers", "2", "-q",
               "--no-reuse"]
    done_before: set[str] = set()
    for kill_after in (0, 2, 2):
        process = subprocess.Popen(command, start_new_session=True, stderr=subprocess.PIPE)
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and process.poll() is None:
                records = complete_records(outdir)
                if any(r.get("record") == "run" for r in records) and \
                        sum(r.get("record") == "job" for r in records) >= len(done_before) + kill_after:
                    break
                time.sleep(0.002)
        finally:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
            process.stderr.close()
        assert process.returncode == -signal.SIGKILL, "the batch finished before it could be killed"
        ok = {r["name"] for r in complete_records(outdir) if r.get("record") == "job" and r.get("status") == "ok"}
        assert done_before <= ok
        done_before = ok
    assert len(done_before) < len(NAMES)
    finished = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert finished.returncode == 0, finished.stderr
    assert outputs(outdir) == outputs(uninterrupted)
    assert_consistent(outdir, NAMES)
    last_run = max(i for i, r in enumerate(manifest(outdir)) if r["record"] == "run")
    rendered_last = {r["name"] for r in manifest(outdir)[last_run:] if r["record"] == "job"}
    assert not rendered_last & done_before  # what was recorded done was not rendered again


def test_deeply_nested_manifest_line_is_skipped_not_a_recursion_error(tmp_path):
    path = tmp_path / MANIFEST_NAME
    good = '{"record": "job", "id": "a", "name": "x", "status": "ok"}'
    path.write_text(good + "\n" + "[" * 100_000 + "]" * 100_000 + "\n" + good.replace('"a"', '"b"') + "\n")
    assert [r["id"] for r in Manifest(path).records()] == ["a", "b"]

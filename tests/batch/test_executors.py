"""phonglab.batch.executors: this process, local worker generations, a worker that dies, Dask."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from helpers.batch_sweep import NAMES, SWEEP, assert_consistent, job_records, outputs
from phonglab.batch import run
from phonglab.batch.executors import WORKER_OPTIONS, check_worker_options
from phonglab.errors import InputError


def test_one_and_two_workers_give_identical_bytes(reference, tmp_path):
    for workers in (1, 2):
        for reuse in (True, False):
            outdir = tmp_path / f"w{workers}-{reuse}"
            result = run(SWEEP, outdir, workers=workers, recycle_after=3, reuse=reuse)
            assert result.exit_code == 0 and set(result.actions.values()) == {"run"}
            assert outputs(outdir) == reference
            assert_consistent(outdir, NAMES)
    pids = {r["worker"]["pid"] for r in job_records(tmp_path / "w1-False")}
    assert len(pids) == 3 and os.getpid() not in pids  # 8 jobs rendered alone, a fresh process after every 3


def test_a_job_that_kills_its_worker_is_recorded_and_the_others_finish(reference, tmp_path):
    # In a subprocess with a time limit, so that a pool that failed to notice its dead worker fails the
    # test instead of hanging the suite.
    tests = Path(__file__).resolve().parents[1]
    driver = (f"import sys; sys.path.insert(0, {str(tests)!r}); from helpers.batch_sweep import crash_scenario; "
              f"crash_scenario({str(tmp_path / 'out')!r})")
    finished = subprocess.run([sys.executable, "-c", driver], capture_output=True, text=True, timeout=90)
    assert finished.returncode == 0, finished.stderr
    outcome = json.loads(finished.stdout.splitlines()[-1])
    assert outcome["failed"] == ["crash"] and "worker process died" in outcome["error"]
    assert outputs(tmp_path / "out") == reference


@pytest.mark.parametrize(("option", "value"), [("workers", -1), ("threads_per_worker", 0), ("recycle_after", 0),
                                               ("workers", 1.5)])
def test_worker_options_below_their_least_value_are_bad_input(tmp_path, option, value):
    with pytest.raises(InputError) as info:
        run(SWEEP, tmp_path / "out", **{option: value})
    assert (info.value.key, info.value.value) == (option, value)
    assert not (tmp_path / "out").exists()


def test_worker_options_are_spelled_as_the_caller_names_them():
    with pytest.raises(InputError) as info:
        check_worker_options({"threads_per_worker": 0}, spell=lambda name: name.upper())
    assert str(info.value) == f"THREADS_PER_WORKER: must be >= {WORKER_OPTIONS['threads_per_worker']}, got 0"
    check_worker_options({"workers": 0, "threads_per_worker": None, "recycle_after": 1})


_FORKSERVER_CHECK = """
import threading
from multiprocessing import forkserver
import numba.np.ufunc.parallel as parallel
from helpers.batch_sweep import SWEEP
from phonglab.batch import run

import phonglab.batch._warm  # what the forkserver imports before it forks the workers
assert threading.active_count() == 1 and not parallel._is_initialized  # no thread: forking stays safe
for options in ({"dry_run": True}, {"workers": 0}):
    run(SWEEP, OUTDIR, **options)
    assert forkserver._forkserver._forkserver_pid is None, options  # nothing to start a forkserver for
print("ok")
"""


def test_the_forkserver_preparation_starts_no_thread_and_no_forkserver_starts_without_local_workers(tmp_path):
    tests = Path(__file__).resolve().parents[1]
    script = _FORKSERVER_CHECK.replace("OUTDIR", repr(str(tmp_path / "out")))
    finished = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, cwd=tests)
    assert finished.stdout.strip() == "ok", finished.stderr


def _dask_run(tmp_path: Path, processes: bool, workers: int) -> Path:
    distributed = pytest.importorskip("distributed")
    outdir = tmp_path / f"dask-{processes}"
    with distributed.LocalCluster(processes=processes, n_workers=workers, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        result = run(SWEEP, outdir, scheduler=cluster.scheduler_address)
    assert result.exit_code == 0
    return outdir


@pytest.mark.parametrize("processes, workers", [(False, 1), (True, 2)])
def test_dask_renders_the_same_bytes_and_manifest(reference, tmp_path, processes, workers):
    outdir = _dask_run(tmp_path, processes, workers)
    assert outputs(outdir) == reference
    assert_consistent(outdir, NAMES)
    local = tmp_path / "local"
    run(SWEEP, local, workers=0)
    strip = ("timings", "worker", "finished")

    def view(folder):
        return sorted(({k: v for k, v in r.items() if k not in strip} for r in job_records(folder)),
                      key=lambda r: r["index"])

    assert view(outdir) == view(local)
    if processes:
        assert {r["worker"]["pid"] for r in job_records(outdir)} - {os.getpid()}
    # resuming a cluster run locally finds everything done
    assert set(run(SWEEP, outdir, workers=0).actions.values()) == {"done"}


def _session(sid: int) -> list[int]:
    """The live (not zombie) processes of session ``sid``, from /proc."""
    members = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = Path(f"/proc/{entry}/stat").read_text().rpartition(")")[2].split()
            except OSError:
                continue
            if int(fields[3]) == sid and fields[0] not in ("Z", "X"):
                members.append(int(entry))
    return members


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to list a session's processes")
def test_sigkilled_batch_leaves_no_forkserver_tracker_or_worker_running(tmp_path):
    jobs = tmp_path / "jobs.toml"
    jobs.write_text('scenes = ["default"]\nname = "k-{index}"\n[set]\nrender.width = 64\nrender.height = 48\n'
                    "[grid]\nmaterials.teapot.shininess = [1, 2, 3, 4, 5, 6, 7, 8]\n")
    batch = subprocess.Popen([sys.executable, "-m", "phonglab", "batch", str(jobs), "-o", str(tmp_path / "out"),
                              "-j", "2", "-q", "--no-reuse"],  # 8 renders, not 1 trace: two workers
                             start_new_session=True, stderr=subprocess.DEVNULL)
    try:
        for _ in range(1200):  # the batch, its forkserver, resource tracker and two workers
            if len(_session(batch.pid)) >= 5:
                break
            time.sleep(0.05)
        assert len(_session(batch.pid)) >= 5, "the workers did not start"
        os.kill(batch.pid, signal.SIGKILL)  # and not reaped (no wait) until the end: a zombie meanwhile
        for _ in range(100):
            left = [pid for pid in _session(batch.pid) if pid != batch.pid]
            if not left:
                break
            time.sleep(0.1)
        assert left == [], f"still running 10 s after the batch was killed: {left}"
    finally:
        for pid in _session(batch.pid):
            os.kill(pid, signal.SIGKILL)
        batch.wait(10)


def test_scheduler_on_a_closed_port_fails_at_once_and_writes_nothing(tmp_path):
    pytest.importorskip("distributed")
    with socket.socket() as probe:  # a port nothing listens on once this socket is closed
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    with pytest.raises(ConnectionError) as info:
        run(SWEEP, tmp_path / "out", scheduler=address)
    assert info.value.filename == address
    assert info.value.strerror == "cannot connect to the Dask scheduler (Connection refused)"
    assert not (tmp_path / "out").exists()


def test_scheduler_that_is_not_an_address_is_a_connection_error(tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(ConnectionError, match="missing port number"):
        run(SWEEP, tmp_path / "out", scheduler="nonsense")
    assert not (tmp_path / "out").exists()


def test_one_line_of_an_error_without_a_message_has_no_dangling_colon():
    from phonglab.batch.executors import one_line

    assert (one_line(MemoryError()), one_line(ValueError("a\n  b"))) == ("MemoryError", "ValueError: a b")


def test_pool_broken_between_results_and_the_next_submit_is_a_broken_generation(monkeypatch):
    """A worker that dies just before a submit makes submit raise: the groups go to the next generation."""
    from concurrent.futures import Future
    from concurrent.futures.process import BrokenProcessPool
    from types import SimpleNamespace

    import phonglab.batch.executors as executors

    class DyingPool:
        def __init__(self, **kwargs):
            self.submitted = 0

        def submit(self, fn, group):
            self.submitted += 1
            if self.submitted > 1:  # the first group's worker has died meanwhile
                raise BrokenProcessPool("A child process terminated abruptly")
            future = Future()
            future.set_exception(BrokenProcessPool("A child process terminated abruptly"))
            return future

        def shutdown(self, wait, cancel_futures):
            pass

    monkeypatch.setattr(executors, "ProcessPoolExecutor", DyingPool)
    groups = [(SimpleNamespace(index=i),) for i in range(3)]
    generation = executors._generation(groups, 2, 1, None)
    with pytest.raises(StopIteration) as stop:
        next(generation)
    assert stop.value.value == ([groups[0]], groups[1:])


def test_each_job_records_its_own_warnings_while_the_next_jobs_render(reference, tmp_path, monkeypatch):
    # A job's EXR and PNG are made on other threads while the next jobs shade: what they warn is still its own.
    import warnings

    import phonglab.output

    real_png, real_arguments = phonglab.output._display_png, phonglab.output._Encoder.exr_arguments

    def warning_png(rgb, space, settings, attributes, tag):
        warnings.warn(f"the PNG of {settings.name}", UserWarning, stacklevel=2)
        return real_png(rgb, space, settings, attributes, tag)

    def warning_arguments(encoder):
        warnings.warn(f"the EXR of {encoder.scene.output.name}", UserWarning, stacklevel=2)
        return real_arguments(encoder)

    monkeypatch.setattr(phonglab.output, "_display_png", warning_png)
    monkeypatch.setattr(phonglab.output._Encoder, "exr_arguments", warning_arguments)
    result = run(SWEEP, tmp_path, workers=0)
    assert result.exit_code == 0 and outputs(tmp_path) == reference
    assert {name: sorted(record["warnings"]) for name, record in result.records.items()} == {
        name: [f"the EXR of {name}", f"the PNG of {name}"] for name in NAMES}

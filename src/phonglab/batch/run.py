"""Running a batch: plan what to render from the manifest, render it, write the files and the records.

A run renders the jobs that are neither done nor failed (see `phonglab.batch.manifest`); ``retry_failed``
renders only the failed ones, ``overwrite`` all of them. Kill a run at any point and start it again: it
resumes where it stopped. Jobs of one run with the same camera, geometry and picture size (a sweep of
materials, lights, light model, exposure or display) are traced once, and jobs that differ only in their
``[output]`` are shaded once (`render_groups`; with more local workers than such groups, a group is split so
that each worker has a part, each part traced once); each job's files are still its own, byte for byte those it
gets rendered alone, and its record names the jobs whose trace and render it reused (``reused_trace``,
``reused_render``). ``reuse=False`` renders every job alone instead (traced, shaded and written by itself,
sharing nothing with any other job).
"""

from __future__ import annotations

import dataclasses
import errno
import hashlib
import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence, Set
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

from .. import __version__
from ..io.atomic import atomic_files
from .executors import (
    DEFAULT_RECYCLE_AFTER,
    Group,
    check_worker_options,
    choose_executor,
    one_line,
    start_local_workers,
    usable_cores,
)
from .jobs import Job, load_jobs
from .manifest import MANIFEST_NAME, OUTPUT_KINDS, Manifest, verified

__all__ = ["BatchResult", "ProgressCallback", "render_groups", "run"]

ProgressCallback = Callable[[int, int, dict[str, Any]], None]
"""A progress callback: ``progress(finished, to_run, record)`` after each job a run renders."""

_WRITERS = 4
"""Jobs of a render group whose files the batch process writes at once."""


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
        """The exit code ``phonglab batch`` gives this result: 0 when no job is failed, 1 otherwise.

        (The values come from the command line's one table, `phonglab.cli.exit_codes.ExitCode`.)
        """
        from ..cli.exit_codes import ExitCode

        return ExitCode.FAILURE if self.failed else ExitCode.OK


def _plan(jobs: Sequence[Job], latest: Mapping[str, dict[str, Any]], outdir: Path, retry_failed: bool,
          overwrite: bool) -> dict[str, str]:
    """Job name → ``"run"``, ``"done"``, ``"failed"`` or ``"pending"`` (see `BatchResult.actions`)."""
    actions = {}
    for job in jobs:
        record = latest.get(job.id)
        failed = bool(record) and record.get("status") == "failed"
        if overwrite:
            actions[job.name] = "run"
        elif retry_failed:
            actions[job.name] = "run" if failed else ("done" if verified(job, record, outdir) else "pending")
        elif failed:
            actions[job.name] = "failed"
        else:
            actions[job.name] = "done" if verified(job, record, outdir) else "run"
    return actions


def render_groups(jobs: Sequence[Job], reuse: bool = True, workers: int = 1) -> list[Group]:
    """The jobs grouped by `Job.trace_key`; without ``reuse``, each job a group of its own.

    Where that makes fewer groups than ``workers``, groups are split, the one with the most render keys
    first, into two of about as many render keys each, until every worker has a group or every group is one
    render key: each part is traced again, but the jobs' shading and encoding (most of a sweep's work once
    the trace is shared) then run in parallel. Each group is in batch order, the groups in order of their
    first job.
    """
    if not reuse:
        return [(job,) for job in jobs]
    by_trace: dict[str, list[Job]] = {}
    for job in jobs:
        by_trace.setdefault(job.trace_key, []).append(job)
    groups = [tuple(group) for group in by_trace.values()]
    while len(groups) < workers:
        keys = [list(dict.fromkeys(job.render_key for job in group)) for group in groups]
        widest = max(range(len(groups)), key=lambda i: len(keys[i]))
        if len(keys[widest]) < 2:
            break
        first = set(keys[widest][: len(keys[widest]) // 2])
        group = groups.pop(widest)
        groups += [tuple(job for job in group if job.render_key in first),
                   tuple(job for job in group if job.render_key not in first)]
    return sorted(groups, key=lambda group: group[0].index)


def _check_destinations(outdir: Path, jobs: Sequence[Job]) -> None:
    """Refuse, before anything renders, a run where a folder stands where a job's file must go.

    Raises
    ------
    IsADirectoryError
        About the first such folder.
    """
    for job in jobs:
        for kind in OUTPUT_KINDS:
            path = outdir / f"{job.name}.{kind}"
            if path.is_dir():
                raise IsADirectoryError(errno.EISDIR, "a folder is where this job's file must go", str(path))


def _write_files(outdir: Path, job: Job, files: Mapping[str, bytes]) -> dict[str, dict[str, Any]]:
    """Write the job's encoded files into ``outdir``, both or neither; returns each one's manifest entry."""
    def writer(data: bytes) -> Callable[[Path], object]:
        return lambda tmp: tmp.write_bytes(data)

    atomic_files(outdir, {f"{job.name}.{kind}": writer(files[kind]) for kind in OUTPUT_KINDS})
    return {kind: {"file": f"{job.name}.{kind}", "sha256": hashlib.sha256(files[kind]).hexdigest(),
                   "bytes": len(files[kind])} for kind in OUTPUT_KINDS}


def _record(job: Job, result: dict[str, Any], outdir: Path, started: float) -> dict[str, Any]:
    """Write the job's files (when it succeeded) and return its manifest record."""
    timings = dict(result.get("timings", {}))
    record: dict[str, Any] = {
        "record": "job", "index": job.index, "id": job.id, "name": job.name, "scene": job.scene,
        "overrides": job.overrides, "sweep": job.sweep, "aovs": job.aovs, "status": result["status"],
        "error": result.get("error"), "warnings": result.get("warnings", []), "worker": result.get("worker"),
        "phonglab_version": result.get("phonglab_version"), "reused_trace": result.get("reused_trace"),
        "reused_render": result.get("reused_render"),
        "outputs": None,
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
            record.update(status="failed", error=f"writing the outputs: {one_line(error)}")
        timings["write"] = time.perf_counter() - start
    timings["wall"] = time.time() - started
    record["timings"] = {key: round(value, 6) for key, value in timings.items()}
    record["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    return record


def run(
    jobs: str | os.PathLike[str] | Mapping[str, Any] | list[Job],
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
    progress: ProgressCallback | None = None,
    base_folder: str | os.PathLike[str] | None = None,
    start_method: str | None = None,
    reuse: bool = True,
) -> BatchResult:
    """Render a batch into ``outdir``, resuming where an earlier run stopped.

    Parameters
    ----------
    jobs
        A jobs file (TOML) or the same document as a dict (see `phonglab.batch.jobs`), or a list of `Job`
        from `load_jobs`.
    outdir
        Output folder (created if needed): ``<name>.exr``, ``<name>.png`` and ``manifest.jsonl``.
    workers
        Local worker processes (default: the usable cores); 0 renders in this process. Ignored with
        ``scheduler`` or ``client``.
    threads_per_worker
        Threads of the compiled kernels in each local worker (default: cores // workers, at least 1).
    recycle_after
        Renders (groups of jobs sharing one) a local worker makes before a fresh process replaces it (None:
        never).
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
    reuse
        Trace jobs with the same camera, geometry and picture size once (once per part where a group is split
        among local workers) and shade that trace once per render key (False: render every job alone, one trace
        and one shading per job). The files are the same.

    Returns
    -------
    BatchResult
        The jobs, what was done with each and their latest records.

    Raises
    ------
    JobsError
        If the jobs file or a scene is invalid (nothing is rendered or written).
    InputError
        For worker options below their least values (`phonglab.batch.executors.WORKER_OPTIONS`); nothing is
        rendered or written.
    """
    check_worker_options({"workers": workers, "threads_per_worker": threads_per_worker,
                          "recycle_after": recycle_after})
    if not dry_run and workers != 0 and scheduler is None and client is None:
        start_local_workers(start_method)  # it prepares itself while the jobs are read and planned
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
    local = workers if workers is not None else usable_cores()
    groups = render_groups(to_run, reuse, local if scheduler is None and client is None else 1)
    _check_destinations(outdir, to_run)
    executor, outcomes = choose_executor(groups, workers, threads_per_worker, recycle_after, scheduler, client,
                                         start_method)  # connects to a cluster: fails before anything is written
    outdir.mkdir(parents=True, exist_ok=True)
    with manifest:
        manifest.append({"record": "run", "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                         "phonglab_version": __version__, "jobs": len(job_list), "to_run": len(to_run),
                         "traces": len(groups), "renders": sum(len({job.render_key for job in group})
                                                               for group in groups),
                         "executor": executor, "retry_failed": retry_failed, "overwrite": overwrite})
        started = time.time()
        last_of_group = {group[-1].name for group in groups}
        done = 0
        with ThreadPoolExecutor(max_workers=_WRITERS, thread_name_prefix="phonglab-batch-write") as writers:
            for written in _written_groups(outcomes, last_of_group, writers, outdir, started):
                for record in written:
                    done += 1
                    manifest.append(record, durable=record["name"] in last_of_group)  # a group's records together
                    records[record["name"]] = record
                    if progress is not None:
                        progress(done, len(to_run), record)
    return result


def _written_groups(outcomes: Iterator[tuple[Job, dict[str, Any]]], last_of_group: Set[str],
                    writers: ThreadPoolExecutor, outdir: Path, started: float) -> Iterator[list[dict[str, Any]]]:
    """Write each job's files as its outcome comes (on ``writers``); yield a render group's records together.

    Each job's two files are still written atomically, both or neither (`_record`); several jobs at once let
    their fsyncs wait for the disk together instead of one after another, and a job's files are written while
    the jobs after it in this process still render (`phonglab.batch.executors`). The records of a group come
    in its order once all of its files are written.
    """
    writing: list[Future[dict[str, Any]]] = []
    for job, outcome in outcomes:
        writing.append(writers.submit(_record, job, outcome, outdir, started))
        if job.name in last_of_group:
            yield [future.result() for future in writing]
            writing = []
    if writing:
        yield [future.result() for future in writing]

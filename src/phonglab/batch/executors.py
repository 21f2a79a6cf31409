"""Where a batch's jobs render: this process, generations of local worker processes, or a Dask cluster.

The unit of work is a *render group*: jobs that share one traced G-buffer (their
`phonglab.batch.jobs.Job.trace_key` is the same: a sweep of materials, lights or exposure, say) or, without
reuse, one job alone. Workers (local processes, or Dask workers)
trace a group's camera rays once (`phonglab.render.trace_scene`), shade that trace once per render key
(`phonglab.render.shade_scene`) and return each job's encoded EXR and PNG as bytes; the batch process alone
writes the files (temporary name, then rename) and the manifest, so a local run and a cluster run produce the
same files and the same manifest, and a cluster needs no shared file system. Dask workers need phonglab (the
same version: provenance is part of the files) and, for scenes other than the built-in one, the scene's mesh
files at the same paths.

Renders are deterministic and the files carry no time stamps, so the bytes do not depend on the number of
workers, their threads or the order the jobs finish in, nor on whether a job's trace or render was shared
(``render`` is ``shade_scene(trace_scene(...))``), nor on whether an EXR was compressed for the job or made from
one of its render's other jobs (`phonglab.output.OutputEncoder`). Every executor yields ``(job, result)`` pairs
as groups finish (this process: as jobs finish), where ``result`` is what `render_job` returns.
"""

from __future__ import annotations

import collections
import contextlib
import contextvars
import errno
import multiprocessing
import os
import re
import socket
import threading
import time
import traceback
import uuid
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from multiprocessing.context import BaseContext
from typing import TYPE_CHECKING, Any

from .. import __version__
from .._batch_defaults import DEFAULT_RECYCLE_AFTER
from .._validate import as_integer
from .jobs import Job
from .manifest import OUTPUT_KINDS

if TYPE_CHECKING:
    from ..scene import Scene

__all__ = ["DEFAULT_RECYCLE_AFTER", "WORKER_OPTIONS", "Group", "Outcomes", "check_worker_options", "choose_executor",
           "one_line", "render_group", "render_job", "start_local_workers", "usable_cores"]

Group = tuple[Job, ...]
"""A render group: jobs with one `Job.trace_key` (or one job alone), in batch order; the first one's trace
serves them all, the first of each render key's shading serves that key's jobs."""

Outcomes = Iterator[tuple[Job, dict[str, Any]]]
"""What an executor yields: each job with its `render_job` result, as the jobs finish."""

_RENDER_LOCK = threading.Lock()
_ANSI_ESCAPE = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


def one_line(error: BaseException) -> str:
    """``Type: message`` on one line, without terminal colour codes (numba colours its errors).

    An error without a message (a bare MemoryError) gives ``Type`` alone.
    """
    message = " ".join(_ANSI_ESCAPE.sub("", str(error)).split())
    return f"{type(error).__name__}: {message}" if message else type(error).__name__


def _failure(message: str) -> dict[str, Any]:
    return {"status": "failed", "error": message, "warnings": [], "timings": {}}


# ---------------------------------------------------------------------------------------------------------
# Rendering one job (runs in a worker)


def render_job(job: Job) -> dict[str, Any]:
    """Render ``job`` and return its encoded files, or the error it raised: `render_group` of ``(job,)``."""
    return render_group((job,))[0]


def render_group(group: Group) -> list[dict[str, Any]]:
    """Trace a group's scene once, shade it once per render key; return each job's encoded files (or the error).

    Runs wherever the group runs (a local worker process, a Dask worker, or this process); it writes no file
    but a scratch file while it encodes an EXR (`phonglab.output.OutputEncoder`). Renders are serialised
    within a process (a Dask worker's threads would otherwise launch the parallel kernels concurrently). Each
    job's files are those it would get rendered alone: its own scene (provenance, output settings) and its
    render key's one radiance.

    Parameters
    ----------
    group
        Jobs with one `Job.trace_key` (jobs with one `Job.render_key` have one trace key too).

    Returns
    -------
    list of dict
        Per job: ``status`` (``"ok"`` or ``"failed"``), ``files`` (kind → bytes, when ok), ``error`` and
        ``traceback`` (when failed; a failed trace fails every job of the group, a failed shading every job of
        its render key), ``warnings``, ``timings`` (seconds: ``scene``, ``trace`` for the job that traced,
        ``shade`` for each job that shaded, ``encode`` from the submission of its files until they were made
        and collected: they are made while the later jobs render), ``reused_trace`` and ``reused_render`` (the
        names of the jobs whose trace and whose render it reused, for the others), ``worker`` (host and process
        id) and ``phonglab_version``.
    """
    return list(_group_results(group))


def _group_results(group: Group) -> Iterator[dict[str, Any]]:
    """`render_group`'s results in its order, each as soon as it and those before it are finished.

    Jobs are started one after another (shaded where their render is new, their EXR and PNG submitted to the
    group's encoder); between two starts, the results finished by then are yielded, so the caller's code runs while
    the group's later jobs render, under the group's render lock and its capture of warnings. The last result
    comes after the group is done.
    """
    import socket

    worker = {"host": socket.gethostname(), "pid": os.getpid()}
    shared = _Shared(group)
    started: collections.deque[_Started] = collections.deque()
    with _RENDER_LOCK, _JobWarnings() as warned, shared.encoder:
        for job in group:
            started.append(_start_job(job, shared, worker, warned))
            while len(started) > 1 and started[0].ready():
                yield started.popleft().finish()
        while len(started) > 1:
            yield started.popleft().finish()
        last = started.popleft().finish()
    yield last


class _Shared:
    """A group's one trace and its renders (one per render key), or the errors they raised, made on demand.

    The scene of each render key's first job serves its other jobs too: only their ``[output]`` is read
    (`Job.load_scene`).

    And the encoder of the group's files (`phonglab.output.OutputEncoder`: each job's EXR and PNG are made on
    its threads while the next jobs shade, and the jobs of one render key whose EXRs differ only in their
    provenance strings share one compression of the pixels).
    """

    def __init__(self, group: Group) -> None:
        from ..output import OutputEncoder

        self.encoder = OutputEncoder()
        self.first = group[0]
        self.aovs = any(job.aovs for job in group)
        self.firsts: dict[str, Job] = {}
        for job in group:
            self.firsts.setdefault(job.render_key, job)
        self.made: dict[str, Any] = {}
        self.scenes: dict[str, Scene] = {}  # render key → the scene of its first job

    def get(self, key: str, make: Callable[[], Any], timings: dict[str, float], timing: str) -> Any:
        """``make()``'s value under ``key``, made (and timed as ``timing``) the first time; its error every time."""
        if key not in self.made:
            start = time.perf_counter()
            try:
                self.made[key] = make()
            except Exception as error:
                self.made[key] = error
                raise
            timings[timing] = time.perf_counter() - start
        made = self.made[key]
        if isinstance(made, Exception):
            raise made
        return made


_JOB_WARNINGS: contextvars.ContextVar[list[str]] = contextvars.ContextVar("phonglab_batch_job_warnings")


class _JobWarnings:
    """Every warning of a render group, each recorded for its job (a context manager: while rendering a group).

    A job's files are still being made on other threads while the next jobs render, so a warning goes to the
    job of the `contextvars` context it is raised in: the one `job` sets, which the job's files are made in
    too (`phonglab.output.OutputEncoder`). A warning raised where no job is set (a thread of the renderer's
    pool, which works for the calling thread) goes to the job the calling thread is on.
    """

    def __enter__(self) -> _JobWarnings:
        self._catch = warnings.catch_warnings()
        self._catch.__enter__()
        warnings.simplefilter("always")
        warnings.showwarning = self._show
        self._current: list[str] = []
        return self

    def __exit__(self, *exc: object) -> None:
        self._catch.__exit__(*exc)

    def _show(self, message: Warning | str, *args: object) -> None:
        _JOB_WARNINGS.get(self._current).append(str(message))

    @contextlib.contextmanager
    def job(self, caught: list[str]) -> Iterator[None]:
        """Record the warnings raised in the block (and in the threads it submits work to) in ``caught``."""
        self._current = caught
        token = _JOB_WARNINGS.set(caught)
        try:
            yield
        finally:
            _JOB_WARNINGS.reset(token)


def _start_job(job: Job, shared: _Shared, worker: dict[str, Any], warned: _JobWarnings) -> _Started:
    """Start one job: trace and shade into ``shared`` what it does not hold yet, submit its EXR and PNG."""
    result: dict[str, Any] = {"worker": worker, "phonglab_version": __version__, "warnings": [], "timings": {}}
    if job is not shared.first:
        result["reused_trace"] = shared.first.name
    if job is not shared.firsts[job.render_key]:
        result["reused_render"] = shared.firsts[job.render_key].name
    with warned.job(result["warnings"]):
        try:
            return _Started(result, _encode_files(job, shared, result["timings"]))
        except Exception as error:
            _failed(result, error)
    return _Started(result, None)


class _Started:
    """A started job: its result so far and its files, the PNG still on its way (None where the job failed).

    ``files``: the future EXR and PNG files and when their encoding started (`time.perf_counter`; `finish` times
    it as ``encode``).
    """

    def __init__(self, result: dict[str, Any],
                 files: tuple[Future[bytes], Future[bytes], float] | None) -> None:
        self.result = result
        self.files = files

    def ready(self) -> bool:
        """Whether `finish` would return at once."""
        return self.files is None or (self.files[0].done() and self.files[1].done())

    def finish(self) -> dict[str, Any]:
        """The job's result, once its files are made (``files`` when it succeeded)."""
        if self.files is not None:
            exr, png, start = self.files
            try:
                made = (exr.result(), png.result())
                self.result.update(files=dict(zip(OUTPUT_KINDS, made, strict=True)), status="ok")
                self.result["timings"]["encode"] = time.perf_counter() - start
            except Exception as error:
                _failed(self.result, error)
        return self.result


def _failed(result: dict[str, Any], error: Exception) -> None:
    """Record in a job's ``result`` that it failed with ``error`` (call where it is being handled)."""
    result.update(status="failed", error=one_line(error), traceback=traceback.format_exc())


def _encode_files(job: Job, shared: _Shared,
                  timings: dict[str, float]) -> tuple[Future[bytes], Future[bytes], float]:
    """Validate ``job``, trace and shade it unless ``shared`` holds that (or its error), submit its files.

    Returns the future EXR and PNG files and when their encoding started; fills in ``timings`` (s).
    """
    from ..render import shade_scene, trace_scene

    start = time.perf_counter()
    scene = job.load_scene(f"job {job.index} ({job.name})", like=shared.scenes.get(job.render_key))
    shared.scenes.setdefault(job.render_key, scene)
    timings["scene"] = time.perf_counter() - start
    traced = shared.get("trace", lambda: trace_scene(scene, aovs=shared.aovs), timings, "trace")
    rendered = shared.get(job.render_key, lambda: shade_scene(scene, traced, aovs=job.aovs), timings,
                          "shade")
    start = time.perf_counter()
    return (*shared.encoder.submit(scene, rendered), start)


# ---------------------------------------------------------------------------------------------------------
# Choosing an executor


def usable_cores() -> int:
    """The CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


WORKER_OPTIONS = {"workers": 0, "threads_per_worker": 1, "recycle_after": 1}
"""The least value of each worker option of `phonglab.batch.run` (None always means its default)."""


def check_worker_options(values: Mapping[str, int | None], spell: Callable[[str], str] = str) -> None:
    """Check worker options against `WORKER_OPTIONS`.

    Parameters
    ----------
    values
        Option name (a key of `WORKER_OPTIONS`) → value, or None for the default.
    spell
        How the error names an option (the command line: ``"--threads-per-worker"``).

    Raises
    ------
    InputError
        For a value that is not an integer or is below the option's least value.
    """
    for option, value in values.items():
        if value is not None:
            as_integer(value, spell(option), minimum=WORKER_OPTIONS[option])


def choose_executor(groups: Sequence[Group], workers: int | None, threads: int | None, recycle_after: int | None,
                    scheduler: str | None, client: Any, start_method: str | None) -> tuple[str, Outcomes]:
    """A description of the executor for the render ``groups`` and its ``(job, result)`` iterator.

    Parameters are those of `phonglab.batch.run`, checked by `check_worker_options`.
    """
    if scheduler is not None or client is not None:
        where = scheduler if scheduler is not None else "a dask client"
        return f"dask {where}", _dask(groups, client or _connect(scheduler), own=client is None)
    cores = usable_cores()
    workers = cores if workers is None else workers
    if workers == 0:
        return "this process", _in_process(groups)
    workers = min(workers, len(groups))
    threads = threads if threads is not None else max(1, cores // workers)
    return (f"{workers} local workers × {threads} threads",
            _local_pool(groups, workers, threads, recycle_after, start_method))


def _pairs(group: Group, results: Sequence[dict[str, Any]]) -> Outcomes:
    """``(job, result)`` for each job of a rendered group."""
    yield from zip(group, results, strict=True)


def _in_process(groups: Sequence[Group]) -> Outcomes:
    """Render in this process, each job's result as soon as it is finished (`_group_results`)."""
    for group in groups:
        yield from zip(group, _group_results(group), strict=True)


# ---------------------------------------------------------------------------------------------------------
# Local worker processes


def _init_worker(threads: int, batch_pid: int) -> None:
    """Start a local worker.

    Limits the compiled kernels' threads so that workers × threads ≤ cores, and ends this process when the
    batch process is gone (killed, say), instead of waiting for work forever.
    """
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    threading.Thread(target=_exit_with, args=(batch_pid, os.getppid()), name="phonglab-batch-watch",
                     daemon=True).start()


def _exit_with(pid: int, parent: int, interval: float = 0.5) -> None:
    """End this process once the batch process ``pid`` has ended, checking every ``interval`` seconds.

    The batch process counts as ended when it is gone, a zombie (killed, and not yet reaped by its own parent:
    it still answers ``kill(pid, 0)``), or when this process's parent is no longer ``parent`` (the forkserver
    or the batch process itself; the OS gives orphans a new parent when theirs ends, reaped or not).
    """
    while True:
        time.sleep(interval)
        if os.getppid() != parent or not _running(pid):
            os._exit(0)


def _running(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie (where ``/proc`` tells)."""
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, PermissionError):  # gone, or the pid reused by someone else's process
        return False
    try:
        with open(f"/proc/{pid}/stat", "rb") as stat:
            state = stat.read().rpartition(b")")[2].split()[0]
    except (OSError, IndexError):
        return True
    return state not in (b"Z", b"X")


_PRELOAD = ["phonglab.batch", "phonglab.batch._warm"]
"""What the forkserver imports once, before it forks the workers (`phonglab.batch._warm`)."""


def worker_context(name: str | None) -> BaseContext:
    """The worker start method.

    Forkserver where the platform has it (the forkserver imports phonglab and prepares numba once,
    `phonglab.batch._warm`), else spawn; never fork, which the compiled kernels' thread pools do not survive.

    Raises
    ------
    ValueError
        For the fork start method.
    """
    if name is None:
        name = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    if name == "fork":
        raise ValueError("the fork start method is not supported (use forkserver or spawn)")
    context = multiprocessing.get_context(name)
    if name == "forkserver":
        context.set_forkserver_preload(_PRELOAD)
    return context


def start_local_workers(start_method: str | None) -> None:
    """Start the forkserver of the local workers now, so that it prepares itself while this process goes on.

    (The batch starts it before reading the jobs file: the forkserver's imports and numba's preparation, about
    1 s, then run beside the validation of every job on a second core.) Does nothing for the spawn start
    method, nor when the forkserver runs already.

    Raises
    ------
    ValueError
        For the fork start method (`worker_context`).
    """
    if worker_context(start_method).get_start_method() == "forkserver":
        from multiprocessing import forkserver

        forkserver.ensure_running()


def _local_pool(groups: Sequence[Group], workers: int, threads: int, recycle_after: int | None,
                start_method: str | None) -> Outcomes:
    """Render in ``workers`` processes, replaced by fresh ones every ``workers × recycle_after`` groups.

    Each *generation* of workers is one process pool that renders up to ``workers × recycle_after`` groups
    (the workers share them as they come free, one group each at a time) and is then shut down; the next
    generation starts fresh processes. (The executor's own ``max_tasks_per_child`` is not used: in CPython
    before the late-2025/2026 patch releases it stops scheduling when a worker retires, gh-115634.) A
    worker that dies (killed, out of memory, crashed) breaks its pool: the groups that were running are
    rendered again one per pool, so that a job that kills its worker by itself is recorded as failed (with
    the jobs that share its render), and the groups not yet started go on in a new generation.
    """
    context = worker_context(start_method)
    size = workers * recycle_after if recycle_after is not None else len(groups)
    queue = list(groups)
    while queue:
        generation, queue = queue[:size], queue[size:]
        broken, unstarted = yield from _generation(generation, workers, threads, context)
        queue = unstarted + queue
        for group in broken:
            lost, _ = yield from _generation([group], 1, threads, context)
            if lost:
                for job in group:
                    yield job, _failure("its worker process died (killed, out of memory or crashed)")


def _generation(groups: Sequence[Group], workers: int, threads: int, context):
    """Render ``groups`` in one pool of fresh processes, keeping one group per worker in flight.

    Yields (job, result); returns ``(broken, unstarted)``: the groups in flight when a worker died, and
    those not yet submitted then.
    """
    executor = ProcessPoolExecutor(max_workers=min(workers, len(groups)), mp_context=context,
                                   initializer=_init_worker, initargs=(threads, os.getpid()))
    waiting = list(reversed(groups))
    running: dict[Any, Group] = {}
    try:
        while waiting or running:
            while waiting and len(running) < workers:
                try:
                    running[executor.submit(render_group, waiting[-1])] = waiting[-1]
                except BrokenProcessPool:  # a worker died since the last results: those in flight say which
                    if not running:
                        return [], list(reversed(waiting))
                    break
                waiting.pop()
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in sorted(done, key=lambda f: running[f][0].index):
                group = running.pop(future)
                try:
                    results = future.result()
                except BrokenProcessPool:
                    broken = sorted([group, *running.values()], key=lambda g: g[0].index)
                    return broken, list(reversed(waiting))
                yield from _pairs(group, results)
    finally:
        _shutdown(executor)
    return [], []


def _shutdown(executor: ProcessPoolExecutor) -> None:
    """Shut the pool down and make sure none of its processes outlives it.

    (When a worker dies, CPython 3.11's executor can start a replacement just as it terminates the broken
    pool's processes; that one would wait for work forever.)
    """
    processes = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=True, cancel_futures=True)
    for process in processes + list((getattr(executor, "_processes", None) or {}).values()):
        if process.is_alive():
            process.terminate()
            process.join(5)


# ---------------------------------------------------------------------------------------------------------
# Dask


CONNECT_TIMEOUT = 10.0
"""Seconds to wait for a Dask scheduler to answer (distributed's own default is 30)."""


def _connect(scheduler: str | None) -> Any:
    """A ``distributed.Client`` of the scheduler at ``scheduler`` (``tcp://HOST:PORT``), connected now.

    A TCP address is tried first with a plain socket, so that a closed port is reported at once instead of
    after the client's retries; any other failure ends after `CONNECT_TIMEOUT` seconds. (Something that
    accepts the connection but is no Dask scheduler can make the client fail in any way, a MemoryError
    decoding its bytes included: every failure is reported the same way.)

    Raises
    ------
    ConnectionError
        About ``scheduler``, with the reason (``Connection refused``, a timeout), before anything is written.
    """
    try:
        from distributed import Client
        from distributed.comm.addressing import parse_address, parse_host_port
    except ImportError:
        raise RuntimeError("--scheduler needs dask[distributed] (pip install \"dask[distributed]\")") from None

    class _Client(Client):  # type: ignore[misc]
        def __del__(self) -> None:
            # one whose connection failed in __init__ would otherwise wait 20 s to close and print a traceback
            with contextlib.suppress(Exception):
                self.close(timeout=1)

    try:
        protocol, location = parse_address(str(scheduler))
        if protocol in ("tcp", "tls"):
            socket.create_connection(parse_host_port(location), timeout=CONNECT_TIMEOUT).close()
        return _Client(scheduler, set_as_default=False, timeout=CONNECT_TIMEOUT)
    except Exception as error:  # refused, unreachable, timed out, not an address, not a Dask scheduler
        known = isinstance(error, OSError) and error.errno is not None
        reason = error.strerror if isinstance(error, OSError) and error.strerror else one_line(error)
        raise ConnectionError(error.errno if known else errno.ETIMEDOUT,  # type: ignore[union-attr]
                              f"cannot connect to the Dask scheduler ({reason})", scheduler) from None


def _dask(groups: Sequence[Group], client: Any, own: bool) -> Outcomes:
    """Render on a Dask distributed cluster; results come back to this process as bytes.

    ``own``: close ``client`` at the end (a client `_connect` made).
    """
    from distributed import as_completed as dask_completed

    run_key = uuid.uuid4().hex[:12]
    futures = {}
    try:
        for group in groups:
            future = client.submit(render_group, group, key=f"phonglab-batch-{run_key}-{group[0].index}",
                                   pure=False)
            futures[future] = group
        for future in dask_completed(list(futures), loop=client.loop):
            group = futures[future]
            try:
                results = future.result()
            except Exception as error:  # the worker died, or the task could not run there
                results = [_failure(f"on the cluster: {one_line(error)}") for _ in group]
            future.release()
            yield from _pairs(group, results)
    finally:
        client.cancel([f for f in futures if not f.done()])
        if own:
            client.close()

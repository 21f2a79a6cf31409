"""``phonglab batch``: its options, the plan of a dry run, progress and the summary line.

The work is `phonglab.batch.run`'s; errors are reported and mapped to exit codes by `phonglab.cli.main`.
The batch machinery (numpy, the executors) is imported when the command runs, not when the parser is built.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from .._batch_defaults import DEFAULT_RECYCLE_AFTER
from .exit_codes import ExitCode
from .progress import Progress

if TYPE_CHECKING:
    from ..batch import BatchResult
    from ..batch.run import ProgressCallback

__all__ = ["INTERRUPTED", "add_command", "print_plan", "run_command", "summary"]

INTERRUPTED = "interrupted; run the same command again to resume"
"""What ``phonglab batch`` says when Ctrl-C stops it."""

_ACTIONS = ("run", "done", "failed", "pending")
"""The actions of `BatchResult.actions`, in the order the plan's last line counts them."""


def add_command(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``batch`` subcommand to an argparse ``subparsers`` object; its ``func`` is `run_command`."""
    parser = subparsers.add_parser(
        "batch",
        help="render the jobs of a jobs file (sweeps, resume, parallel or on a Dask cluster)",
        description="Render every job of a TOML jobs file to OUTDIR/<name>.exr and OUTDIR/<name>.png, "
        "recording each job in OUTDIR/manifest.jsonl. Jobs already done (files present with the recorded "
        "SHA-256) are skipped, so an interrupted batch resumes where it stopped. Exit codes: "
        f"{ExitCode.OK} every job done, {ExitCode.FAILURE} some job failed, {ExitCode.BAD_INPUT} invalid jobs "
        "file.",
    )
    parser.add_argument("jobs", type=Path, help="jobs file (TOML)")
    parser.add_argument("-o", "--output", type=Path, default=Path("out"), metavar="OUTDIR",
                        help="output folder, created if needed (default: ./out)")
    parser.add_argument("-j", "--workers", type=int, metavar="N",
                        help="local worker processes (default: the machine's cores; 0: this process)")
    parser.add_argument("--threads-per-worker", type=int, metavar="T",
                        help="kernel threads per local worker (default: cores // workers)")
    parser.add_argument("--recycle-after", type=int, default=DEFAULT_RECYCLE_AFTER, metavar="JOBS",
                        help=f"replace a local worker after this many renders (default: {DEFAULT_RECYCLE_AFTER})")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="render on this Dask distributed scheduler's workers (they need phonglab)")
    parser.add_argument("--no-reuse", dest="reuse", action="store_false",
                        help="render every job alone: its own trace, shading and files, nothing shared with "
                        "another job (default: jobs with the same camera, geometry and size share one trace, "
                        "shaded once per distinct shading; the files are the same)")
    parser.add_argument("-n", "--dry-run", action="store_true", help="list the jobs and what would be done")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--retry-failed", action="store_true", help="render only the jobs that failed before")
    again.add_argument("--overwrite", action="store_true", help="render every job, even those already done")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress and no summary line")
    parser.set_defaults(func=run_command)
    return parser


def print_plan(result: BatchResult, stream: TextIO) -> None:
    """One line per job (action, name, scene, overrides), then the count of each action."""
    from ..batch.jobs import canonical_json

    for job in result.jobs:
        values = " ".join(f"{key}={canonical_json(value)}" for key, value in job.overrides.items())
        stream.write(f"{result.actions[job.name]:<8} {job.name:<40} {job.scene}  {values}".rstrip() + "\n")
    actions = list(result.actions.values())
    counts = ", ".join(f"{actions.count(action)} {action}" for action in _ACTIONS if action in actions)
    stream.write(f"{len(result.jobs)} jobs: {counts}\n")


def summary(result: BatchResult, elapsed: float) -> str:
    """The line printed after a batch: jobs rendered, skipped and failed, the time and the rate."""
    ran = [job for job in result.jobs if result.actions[job.name] == "run"]
    ran_ok = sum(result.status(job) == "ok" for job in ran)
    skipped = len(result.jobs) - len(ran)
    rate = f", {len(ran) / elapsed:.2f} jobs/s" if ran and elapsed > 0 else ""
    return (f"phonglab: {len(result.jobs)} jobs in {result.outdir}: {ran_ok} rendered, {skipped} skipped, "
            f"{len(result.failed)} failed ({elapsed:.1f} s{rate})")


def _report_jobs(progress: Progress) -> ProgressCallback:
    """The `phonglab.batch.run` progress callback that reports each finished job to ``progress``."""

    def report(done: int, total: int, record: dict[str, Any]) -> None:
        error = None if record["status"] == "ok" else str(record["error"])
        progress.job(done, total, record["name"], error=error, seconds=record["timings"].get("wall", 0.0))

    return report


def _option(name: str) -> str:
    """The option for a `phonglab.batch.run` keyword: ``threads_per_worker`` → ``--threads-per-worker``."""
    return "--" + name.replace("_", "-")


def run_command(args: argparse.Namespace) -> int:
    """Run ``phonglab batch`` from parsed arguments; returns the exit code (`ExitCode`).

    Raises
    ------
    InputError
        For an invalid jobs file, scene or option (`phonglab.cli.main` prints it and exits 2).
    """
    from ..batch import run
    from ..batch.executors import check_worker_options

    check_worker_options({"workers": args.workers, "threads_per_worker": args.threads_per_worker,
                          "recycle_after": args.recycle_after}, spell=_option)
    if args.dry_run:
        result = run(args.jobs, args.output, retry_failed=args.retry_failed, overwrite=args.overwrite,
                     dry_run=True)
        print_plan(result, sys.stdout)
        return ExitCode.OK
    start = time.perf_counter()
    result = run(args.jobs, args.output, workers=args.workers, threads_per_worker=args.threads_per_worker,
                 recycle_after=args.recycle_after, scheduler=args.scheduler, retry_failed=args.retry_failed,
                 overwrite=args.overwrite, reuse=args.reuse,
                 progress=_report_jobs(Progress(sys.stderr, quiet=args.quiet)))
    if not args.quiet:
        print(summary(result, time.perf_counter() - start), file=sys.stderr)
    return ExitCode.FAILURE if result.failed else ExitCode.OK


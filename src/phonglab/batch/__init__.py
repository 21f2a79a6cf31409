"""Batch renders: jobs files, the manifest, worker pools and `run`."""

from .jobs import (
    JobsError,
    Job,
    BatchResult,
    load_jobs,
    run,
    render_job,
    add_command,
    run_command,
    main,
    MANIFEST_NAME,
    EXIT_OK,
    EXIT_FAILED,
    EXIT_BAD_JOBS,
)

__all__ = [
    "JobsError",
    "Job",
    "BatchResult",
    "load_jobs",
    "run",
    "render_job",
    "add_command",
    "run_command",
    "main",
    "MANIFEST_NAME",
    "EXIT_OK",
    "EXIT_FAILED",
    "EXIT_BAD_JOBS",
]

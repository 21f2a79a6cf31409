"""Batches of renders.

Jobs files (`jobs`), the manifest (`manifest`), where jobs render (`executors`) and `run`, which plans,
renders and writes a batch. The command line is `phonglab.cli.batch`.
"""

from ..errors import JobsError
from .executors import DEFAULT_RECYCLE_AFTER, render_job
from .jobs import Job, load_jobs
from .manifest import MANIFEST_NAME
from .run import BatchResult, run

__all__ = [
    "DEFAULT_RECYCLE_AFTER",
    "MANIFEST_NAME",
    "BatchResult",
    "Job",
    "JobsError",
    "load_jobs",
    "render_job",
    "run",
]

"""How the local worker processes of a batch start: the multiprocessing context, and starting its forkserver early.

Imports nothing beyond `multiprocessing`, so that ``phonglab batch`` can start the forkserver before it imports
the batch machinery (numpy, the jobs and scene readers): the forkserver's own imports and preparation (about
0.6–0.9 s) then overlap this process's. Re-exported by `phonglab.batch.executors`.
"""

from __future__ import annotations

import multiprocessing
from multiprocessing.context import BaseContext

__all__ = ["start_local_workers", "worker_context"]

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

    (The batch starts it before reading the jobs file, the command line before importing the batch machinery:
    the forkserver's imports and numba's preparation, about 1 s, then run beside this process's on a second
    core.) Does nothing for the spawn start method, nor when the forkserver runs already.

    Raises
    ------
    ValueError
        For the fork start method (`worker_context`).
    """
    if worker_context(start_method).get_start_method() == "forkserver":
        from multiprocessing import forkserver

        forkserver.ensure_running()

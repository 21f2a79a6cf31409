"""The threads that run the shading's compiled loops: numba's thread count, in a pool of Python threads.

The loops are compiled serial and release the GIL (``nogil``); `map_ranges` splits their work into ranges and
runs them on a pool of ``numba.get_num_threads()`` threads (``NUMBA_NUM_THREADS`` unless
``numba.set_num_threads`` said otherwise in the calling thread). numba's own ``parallel=True`` would compile
each loop in about twice the time.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

import numba

__all__ = ["map_ranges"]

_R = TypeVar("_R")

_TASKS_PER_THREAD = 4
"""Ranges per thread, so that a thread the system holds up delays the others less."""


class _Pool:
    """A thread pool of a given size, made on first use and made again for another size or after a fork."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._executor: ThreadPoolExecutor | None = None
        self._threads = 0
        os.register_at_fork(after_in_child=self._forget)  # a forked child has none of its parent's threads

    def _forget(self) -> None:
        self._lock = threading.Lock()
        self._executor, self._threads = None, 0

    def executor(self, threads: int) -> ThreadPoolExecutor:
        """The pool of ``threads`` threads (replacing one of another size)."""
        with self._lock:
            if self._executor is None or self._threads != threads:
                if self._executor is not None:
                    self._executor.shutdown(wait=False)
                self._executor = ThreadPoolExecutor(threads, thread_name_prefix="phonglab-shading")
                self._threads = threads
            return self._executor


_POOL = _Pool()


def map_ranges(run: Callable[[int, int], _R], count: int) -> list[_R]:
    """``run(first, last)`` for consecutive ranges covering [0, ``count``), on numba's number of threads.

    Returns the results in range order; one call in the calling thread where one thread (or one item) is all
    there is.
    """
    threads = numba.get_num_threads()
    tasks = min(count, threads * _TASKS_PER_THREAD)
    if threads == 1 or tasks <= 1:
        return [run(0, count)]
    bounds = [count * t // tasks for t in range(tasks + 1)]
    return list(_POOL.executor(threads).map(run, bounds[:-1], bounds[1:]))

"""Fill numba's on-disk cache from a child process, beside this process's own compiling.

numba compiles one function at a time per process (its compiler lock), so a first render that needs both
the tracer and a shading variant compiles them one after the other on one core. `start_aside` runs a
function in a child Python process, where its kernels compile on the other core into the shared on-disk
cache, from which this process then loads them. It is worth a process only where numba's cache is empty
(`cache_is_empty`): the first run after an install or an upgrade.

The child is started as ``python -m phonglab._aside`` and reads ``(function, args)`` pickled on its standard
input; ``function`` must be importable by name (a module-level function) and ``args`` picklable.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any, cast

_TIMEOUT_S = 300.0
"""Longest wait for a child, seconds: past it the child is killed and this process compiles for itself."""


def cache_is_empty(dispatcher: Any) -> bool:
    """Whether numba's on-disk cache holds no machine code for ``dispatcher`` (a ``cache=True`` njit function).

    False where the dispatcher has no on-disk cache (caching off) or where numba's cache internals are not the
    ones read here, so that an unknown case never starts a child.
    """
    try:
        return not dispatcher._cache._cache_file._load_index()
    except (AttributeError, OSError, pickle.UnpicklingError):
        return False


class Aside:
    """A child Python process calling ``function(*args)`` (`start_aside`), until `wait` says how it ended."""

    def __init__(self, function: Callable[..., object], *args: object) -> None:
        package_root = str(Path(__file__).resolve().parents[1])
        path = os.pathsep.join(p for p in (package_root, os.environ.get("PYTHONPATH")) if p)
        self._child = subprocess.Popen([sys.executable, "-m", "phonglab._aside"], stdin=subprocess.PIPE,
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                       env={**os.environ, "PYTHONPATH": path})
        stdin = cast(IO[bytes], self._child.stdin)
        try:
            with stdin:
                stdin.write(pickle.dumps((function, args)))
        except OSError:  # the child ended before reading: wait() reports it
            pass

    def wait(self) -> bool:
        """Wait for the child to end (killing it after `_TIMEOUT_S`); return whether it succeeded."""
        try:
            return self._child.wait(_TIMEOUT_S) == 0
        except subprocess.TimeoutExpired:
            self._child.kill()
            self._child.wait()
            return False


def start_aside(function: Callable[..., object], *args: object) -> Aside | None:
    """Start calling ``function(*args)`` in a child Python process; None where no child could be started.

    The child imports this very copy of phonglab (its folder leads ``PYTHONPATH``) with this process's
    environment, so that numba keys its cache entries as this process does. Its output is discarded and its
    failure is not an error: whatever it did not compile, this process compiles when it calls the kernels.
    """
    try:
        return Aside(function, *args)
    except (OSError, subprocess.SubprocessError):
        return None


def _main() -> None:
    """The child: call the pickled ``(function, args)`` read from standard input."""
    function, args = pickle.loads(sys.stdin.buffer.read())  # read whole first: unpickling imports modules
    function(*args)


if __name__ == "__main__":
    _main()

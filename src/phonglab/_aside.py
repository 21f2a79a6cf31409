"""Fill numba's on-disk cache from a child process, beside this process's own compiling.

numba compiles one function at a time per process (its compiler lock), so a first render that needs both
the tracer and a shading variant compiles them one after the other on one core. `call_aside` runs a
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
from typing import Any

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


def call_aside(function: Callable[..., object], *args: object) -> bool:
    """Call ``function(*args)`` in a child Python process and wait for it to end; return whether it succeeded.

    The child imports this very copy of phonglab (its folder leads ``PYTHONPATH``) with this process's
    environment, so that numba keys its cache entries as this process does. Its output is discarded and its
    failure is not an error: whatever it did not compile, this process compiles when it calls the kernels.
    """
    package_root = str(Path(__file__).resolve().parents[1])
    path = os.pathsep.join(p for p in (package_root, os.environ.get("PYTHONPATH")) if p)
    try:
        child = subprocess.run([sys.executable, "-m", "phonglab._aside"], input=pickle.dumps((function, args)),
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               env={**os.environ, "PYTHONPATH": path}, timeout=_TIMEOUT_S, check=False)
    except (OSError, subprocess.SubprocessError):
        return False
    return child.returncode == 0


def _main() -> None:
    """The child: call the pickled ``(function, args)`` read from standard input."""
    function, args = pickle.load(sys.stdin.buffer)
    function(*args)


if __name__ == "__main__":
    _main()

"""Start-up and first-run times of the ``phonglab`` command, each a fresh process (issue 12).

- ``version``: ``phonglab --version``;
- ``render_64x36``: the default scene at 64×36, numba's cache warm (one unmeasured run first);
- ``first_render_1080p``: the default scene at 1920×1080 with an empty numba cache (``NUMBA_CACHE_DIR`` a new
  folder each run): imports, compiling every kernel the scene uses, rendering, writing EXR and PNG.

`measure` returns the median wall seconds of each; ``scripts/bench.py`` calls it. ``--compile`` also prints
the seconds numba spends compiling each function in a cold 1080p render (exclusive of the functions it calls
that compile on their own). Run from the repository root::

    python scripts/bench_startup.py --repeat 5 [--cold-repeat 1] [--compile]

Times on a shared machine are noisy: compare rows measured in one run, side by side.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

_CLI = "import sys; from phonglab.cli import main; sys.exit(main())"
"""What the ``phonglab`` console script runs (without depending on PATH)."""

_COMPILE_TIMES = """
import sys, time
import numba.core.dispatcher as dispatcher
compile_, times, stack = dispatcher.Dispatcher.compile, {}, []
def timed(self, sig):
    start = time.perf_counter()
    stack.append(0.0)
    try:
        return compile_(self, sig)
    finally:
        took, inner = time.perf_counter() - start, stack.pop()
        if stack:
            stack[-1] += took
        times[self.py_func.__qualname__] = times.get(self.py_func.__qualname__, 0.0) + took - inner
dispatcher.Dispatcher.compile = timed
from phonglab.cli import main
main(sys.argv[1:])
for name, seconds in sorted(times.items(), key=lambda item: -item[1]):
    print(f"{seconds:8.2f} s  {name}")
print(f"{sum(times.values()):8.2f} s  total")
"""
"""A cold render with `numba.core.dispatcher.Dispatcher.compile` timed per function."""


def _seconds(code: str, args: list[str], env: dict[str, str] | None = None) -> float:
    """Wall seconds of ``python -c code args…`` (its output discarded; a failure raises)."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code, *args], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, env=env)
    return time.perf_counter() - start


def _render_args(width: int, height: int, outdir: str) -> list[str]:
    return ["render", "--width", str(width), "--height", str(height), "-o", outdir, "-q"]


def _cold_env(cache: str) -> dict[str, str]:
    return {**os.environ, "NUMBA_CACHE_DIR": cache}


def measure(repeat: int = 5, cold_repeat: int = 1) -> dict[str, float]:
    """Median wall seconds of ``phonglab --version``, a warm 64×36 render and a cold 1080p render.

    Parameters
    ----------
    repeat
        Runs of the version and 64×36 rows.
    cold_repeat
        Runs of the cold 1080p row (each compiles everything: tens of seconds).

    Returns
    -------
    dict
        ``{"version": s, "render_64x36": s, "first_render_1080p": s}``.
    """
    with tempfile.TemporaryDirectory() as outdir:
        small = _render_args(64, 36, outdir)
        _seconds(_CLI, small)  # fills numba's cache for the warm rows
        version = [_seconds(_CLI, ["--version"]) for _ in range(repeat)]
        render = [_seconds(_CLI, small) for _ in range(repeat)]
        cold = []
        for _ in range(cold_repeat):
            with tempfile.TemporaryDirectory() as cache:
                cold.append(_seconds(_CLI, _render_args(1920, 1080, outdir), _cold_env(cache)))
    return {"version": statistics.median(version), "render_64x36": statistics.median(render),
            "first_render_1080p": statistics.median(cold)}


def compile_times() -> str:
    """The per-function compile seconds of a cold 1080p default-scene render, one line each."""
    with tempfile.TemporaryDirectory() as outdir, tempfile.TemporaryDirectory() as cache:
        return subprocess.run([sys.executable, "-c", _COMPILE_TIMES, *_render_args(1920, 1080, outdir)],
                              check=True, capture_output=True, text=True, env=_cold_env(cache)).stdout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs of the version and 64x36 rows (median)")
    parser.add_argument("--cold-repeat", type=int, default=1, help="runs of the cold 1080p row (median)")
    parser.add_argument("--compile", action="store_true", help="also print numba's compile time per function")
    args = parser.parse_args()
    for name, seconds in measure(args.repeat, args.cold_repeat).items():
        print(f"{name:<20} {seconds:7.3f} s")
    if args.compile:
        print(compile_times(), end="")


if __name__ == "__main__":
    main()

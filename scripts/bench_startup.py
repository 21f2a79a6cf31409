"""Start-up and first-run times of the ``phonglab`` command, each a fresh process (issue 12).

- ``version``: ``phonglab --version``;
- ``render_64x36``: the default scene at 64×36, numba's cache warm (one unmeasured run first);
- ``first_render_1080p``: the default scene at 1920×1080 with an empty numba cache (``NUMBA_CACHE_DIR`` a new
  folder each run): imports, compiling every kernel the scene uses, rendering, writing EXR and PNG.

`measure` returns the median wall seconds of each; ``scripts/bench.py`` calls it. The processes keep their
bytecode in a private cache (``PYTHONPYCACHEPREFIX``, filled by the unmeasured run) whatever
``PYTHONDONTWRITEBYTECODE`` says, as an installed package has its ``.pyc`` files: otherwise every run would
compile phonglab's edited modules again. ``--compile`` also prints the seconds numba spends compiling each
function in a cold 1080p render (exclusive of the functions it calls that compile on their own).

``--against SRC`` measures another source tree side by side (``PYTHONPATH=SRC``, e.g. a ``git worktree`` of an
earlier commit under /tmp), interleaved run by run, and prints both medians and their ratio; ``--output``
adds ``write_outputs_1080p``: the seconds from a 1920×1080 `RenderResult` to its EXR and PNG written
(`phonglab.output.write_outputs`, median of 5 in one process). Run from the repository root::

    python scripts/bench_startup.py --repeat 5 [--cold-repeat 1] [--compile] [--against SRC] [--output]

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
from collections.abc import Callable
from pathlib import Path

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

_WRITE_OUTPUTS = """
import statistics, sys, tempfile, time
from phonglab.output import write_outputs
from phonglab.render import render
from phonglab.scene.load import DEFAULT_SCENE, load_scene
scene = load_scene(DEFAULT_SCENE, {("render", "width"): 1920, ("render", "height"): 1080})
result = render(scene)
with tempfile.TemporaryDirectory() as folder:
    write_outputs(scene, result, folder)
    times = []
    for _ in range(5):
        start = time.perf_counter()
        write_outputs(scene, result, folder)
        times.append(time.perf_counter() - start)
print(statistics.median(times))
"""
"""Seconds from a 1080p default-scene `RenderResult` to its two files (median of 5, after one unmeasured)."""


def _environment(bytecode: str, source: str | None, cache: str | None = None) -> dict[str, str]:
    """The children's environment: a private bytecode cache, ``source`` first on the path, a numba cache."""
    env = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = bytecode
    if source is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, (source, os.environ.get("PYTHONPATH"))))
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    return env


def _seconds(code: str, args: list[str], env: dict[str, str]) -> float:
    """Wall seconds of ``python -c code args…`` (its output discarded; a failure raises)."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code, *args], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, env=env)
    return time.perf_counter() - start


def _printed(code: str, env: dict[str, str]) -> float:
    """The number the last line of ``python -c code`` prints."""
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, env=env)
    return float(done.stdout.splitlines()[-1])


def _render_args(width: int, height: int, outdir: str) -> list[str]:
    return ["render", "--width", str(width), "--height", str(height), "-o", outdir, "-q"]


def _rows(env: Callable[[str | None], dict[str, str]], outdir: str, output: bool) -> dict[str, Callable[[], float]]:
    """Each row's one measured run (``env(cache)``: the environment with that numba cache, None: the warm one)."""
    small = _render_args(64, 36, outdir)

    def cold() -> float:
        with tempfile.TemporaryDirectory() as cache:
            return _seconds(_CLI, _render_args(1920, 1080, outdir), env(cache))

    rows = {"version": lambda: _seconds(_CLI, ["--version"], env(None)),
            "render_64x36": lambda: _seconds(_CLI, small, env(None)), "first_render_1080p": cold}
    if output:
        rows["write_outputs_1080p"] = lambda: _printed(_WRITE_OUTPUTS, env(None))
    return rows


def _measured(sources: dict[str, str | None], repeat: int, cold_repeat: int, output: bool) -> dict[str, dict]:
    """{source name: {row: median seconds}}, the sources' runs of each row interleaved."""
    with tempfile.TemporaryDirectory() as scratch:
        rows = {}
        for name, source in sources.items():
            bytecode, warm, outdir = (os.path.join(scratch, name, part) for part in ("pyc", "numba", "out"))
            os.makedirs(outdir)

            def env(cache: str | None, bytecode: str = bytecode, source: str | None = source,
                    warm: str = warm) -> dict[str, str]:
                return _environment(bytecode, source, cache or warm)

            _seconds(_CLI, _render_args(64, 36, outdir), env(None))  # fills the bytecode and numba caches
            rows[name] = _rows(env, outdir, output)
        times: dict[str, dict[str, list[float]]] = {name: {} for name in sources}
        for row in rows[next(iter(sources))]:
            for _ in range(cold_repeat if row == "first_render_1080p" else repeat):
                for name in sources:
                    times[name].setdefault(row, []).append(rows[name][row]())
    return {name: {row: statistics.median(samples) for row, samples in rows_.items()}
            for name, rows_ in times.items()}


def measure(repeat: int = 5, cold_repeat: int = 1, output: bool = False) -> dict[str, float]:
    """Median wall seconds of ``phonglab --version``, a warm 64×36 render and a cold 1080p render.

    Parameters
    ----------
    repeat
        Runs of the version and 64×36 rows (and of ``write_outputs_1080p``).
    cold_repeat
        Runs of the cold 1080p row (each compiles everything: tens of seconds).
    output
        Also measure ``write_outputs_1080p`` (seconds from a 1080p `RenderResult` to its files written).

    Returns
    -------
    dict
        ``{"version": s, "render_64x36": s, "first_render_1080p": s}`` (and ``"write_outputs_1080p"``).
    """
    return _measured({"this": None}, repeat, cold_repeat, output)["this"]


def compile_times() -> str:
    """The per-function compile seconds of a cold 1080p default-scene render, one line each."""
    with tempfile.TemporaryDirectory() as outdir, tempfile.TemporaryDirectory() as cache, \
            tempfile.TemporaryDirectory() as bytecode:
        return subprocess.run([sys.executable, "-c", _COMPILE_TIMES, *_render_args(1920, 1080, outdir)],
                              check=True, capture_output=True, text=True,
                              env=_environment(bytecode, None, cache)).stdout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs of the version and 64x36 rows (median)")
    parser.add_argument("--cold-repeat", type=int, default=1, help="runs of the cold 1080p row (median)")
    parser.add_argument("--compile", action="store_true", help="also print numba's compile time per function")
    parser.add_argument("--against", type=Path, metavar="SRC",
                        help="also measure this source tree (its src folder), interleaved, and print ratios")
    parser.add_argument("--output", action="store_true", help="also time write_outputs of a 1080p render")
    args = parser.parse_args()
    if args.against is None:
        for name, seconds in measure(args.repeat, args.cold_repeat, args.output).items():
            print(f"{name:<20} {seconds:7.3f} s")
    else:
        sources = {"against": str(args.against.resolve()), "this": str(Path(__file__).resolve().parents[1] / "src")}
        medians = _measured(sources, args.repeat, args.cold_repeat, args.output)
        print(f"{'':<20} {'against':>9} {'this':>9} {'this/against':>13}")
        for row, before in medians["against"].items():
            after = medians["this"][row]
            print(f"{row:<20} {before:8.3f}s {after:8.3f}s {after / before:12.2f}×")
    if args.compile:
        print(compile_times(), end="")


if __name__ == "__main__":
    main()

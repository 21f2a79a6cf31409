"""Throughput of ``phonglab.batch.run`` with 1 and 2 local workers: jobs per second, median of a few runs.

Every run renders the same batch (the default scene swept over the teapot's shininess and the exposure, small
pictures) into a fresh folder, so nothing is skipped; the time is the whole `run` call: starting the worker
processes, rendering, writing the files and the manifest.

    python scripts/bench_batch.py [--jobs 24] [--size 160x90] [--repeats 3] [--workers 1 2]

``--sweep`` instead times the 12-job ``data/jobs/shininess_exposure.toml`` as a user runs it (``phonglab batch
… -j N``, a fresh process each time, imports included) with the trace shared against ``--no-reuse`` (every job
rendered alone), the two alternating, for ``-j 1`` and ``-j 2``, and in one warm process (``run(...,
workers=0)``; `measure_sweep`, which ``scripts/bench.py`` calls too). The processes run this checkout's phonglab
(its ``src`` first on ``PYTHONPATH``); ``--baseline SRC`` times another checkout's ``src`` (an older commit's
``git worktree``) the same way, interleaved with it:

    python scripts/bench_batch.py --sweep [--repeats 5] [--baseline /tmp/base/src]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from phonglab.batch import run

SWEEP = Path(__file__).resolve().parents[1] / "data" / "jobs" / "shininess_exposure.toml"
"""The 12-job sweep `measure_sweep` times: 4 shininess values × 3 exposures of the default scene at 480×270."""
SOURCE = Path(__file__).resolve().parents[1] / "src"
"""This checkout's package folder: what `measure_sweep`'s processes import."""


def _jobs(count: int, width: int, height: int) -> dict:
    exposures = [-1, 0, 1]
    shininess = [2 ** (i + 1) for i in range(-(-count // len(exposures)))]
    return {
        "scenes": ["default"],
        "name": "bench-s{materials.teapot.shininess}-ev{output.exposure}",
        "set": {"render": {"width": width, "height": height, "samples": 1}},
        "grid": {"materials.teapot.shininess": shininess, "output.exposure": exposures},
    }


def _time_run(jobs: dict, workers: int) -> tuple[float, int]:
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as outdir:
        start = time.perf_counter()
        result = run(jobs, outdir, workers=workers)
        elapsed = time.perf_counter() - start
    if result.exit_code:
        raise SystemExit(f"bench: {len(result.failed)} jobs failed")
    return elapsed, len(result.jobs)


def _env(source: Path) -> dict[str, str]:
    """The environment of this process with ``source`` (a checkout's ``src``) first on ``PYTHONPATH``."""
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(source), *filter(None, [os.environ.get("PYTHONPATH")])]))


def _time_sweep(outdir: Path, workers: int, reuse: bool, source: Path = SOURCE) -> float:
    """Wall seconds of one ``phonglab batch`` process (the phonglab in ``source``) rendering `SWEEP` into ``outdir``."""
    command = [sys.executable, "-m", "phonglab", "batch", str(SWEEP), "-o", str(outdir), "-j", str(workers), "-q"]
    start = time.perf_counter()
    subprocess.run(command + ([] if reuse else ["--no-reuse"]), check=True, env=_env(source))
    return time.perf_counter() - start


_IN_PROCESS = """
import json, sys, time
from pathlib import Path
from phonglab.batch import run
sweep, root, times = Path(sys.argv[1]), Path(sys.argv[2]), {}
for reuse in (True, False):
    run(sweep, root / f"warm-{reuse}", workers=0, reuse=reuse)
for reuse in (True, False):
    wall, cpu = time.perf_counter(), time.process_time()
    run(sweep, root / f"timed-{reuse}", workers=0, reuse=reuse)
    times[reuse] = [time.perf_counter() - wall, time.process_time() - cpu]
print(json.dumps([times[True], times[False]]))
"""
"""A process that runs `SWEEP` in itself (``workers=0``) once with reuse and once without to warm up, then
prints the wall and CPU seconds (all threads) of one more run of each: ``[[wall, cpu], [wall, cpu]]``."""


def _time_in_process(outdir: Path, source: Path = SOURCE) -> dict[bool, tuple[float, float]]:
    """Reuse → (wall s, CPU s) of `run` rendering `SWEEP` in a process of the phonglab in ``source``, warm."""
    printed = subprocess.run([sys.executable, "-c", _IN_PROCESS, str(SWEEP), str(outdir)], check=True,
                             env=_env(source), capture_output=True, text=True).stdout
    reuse, no_reuse = json.loads(printed.splitlines()[-1])
    return {True: tuple(reuse), False: tuple(no_reuse)}


def measure_sweep(repeat: int = 5, baseline: Path | None = None) -> dict:
    """Time `SWEEP` with the trace shared and with ``--no-reuse``, ``repeat`` times each per worker count.

    The two alternate within each repeat (so machine noise falls on both alike), after one untimed run of each
    that fills numba's cache. Returns, per ``"j1"`` and ``"j2"`` (processes) and ``"j0"`` (`run` in one
    process, warm, a fresh one per repeat, with CPU seconds too): both lists of wall seconds, their medians and
    ``speedup`` (no-reuse median / reuse median); ``identical_bytes``: whether the two wrote the same files.
    With ``baseline`` (another checkout's ``src``), ``"j0 baseline"``, ``"j1 baseline"`` and ``"j2 baseline"``
    too, its processes alternating with this checkout's, and ``identical_bytes_baseline`` (its two runs' files;
    its pixels may differ from this checkout's in the last bits where the renderer changed since).
    """
    result: dict = {"jobs": str(SWEEP.relative_to(SWEEP.parents[2])), "repeat": repeat, "runs": {},
                    "what": "wall s of one `phonglab batch SWEEP -j N` process (imports, workers, 12 EXR + PNG)"}
    sources = {"": SOURCE, **({" baseline": baseline} if baseline is not None else {})}
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as folder:
        root = Path(folder)
        for label, source in sources.items():
            written = []
            for reuse in (True, False):
                warm = root / f"warm{label.strip()}-{reuse}"
                _time_sweep(warm, 1, reuse, source)
                written.append({p.name: p.read_bytes() for p in warm.iterdir() if p.suffix != ".jsonl"})
            result[f"identical_bytes{label.replace(' ', '_')}"] = written[0] == written[1] and len(written[0]) == 24
        in_process: dict[str, dict[bool, list[tuple[float, float]]]] = {label: {True: [], False: []}
                                                                         for label in sources}
        for i in range(repeat):
            for label, source in sources.items():
                for reuse, times in _time_in_process(root / f"j0{label.strip()}-{i}", source).items():
                    in_process[label][reuse].append(times)
        for label in sources:
            runs = in_process[label]
            result["runs"][f"j0{label}"] = _row({r: [w for w, _ in runs[r]] for r in runs})
            result["runs"][f"j0{label}"]["cpu"] = _row({r: [c for _, c in runs[r]] for r in runs})
        for workers in (1, 2):
            times: dict[str, dict[bool, list[float]]] = {label: {True: [], False: []} for label in sources}
            for i in range(repeat):
                for label, source in sources.items():
                    for reuse in (True, False):
                        outdir = root / f"j{workers}{label.strip()}-{reuse}-{i}"
                        times[label][reuse].append(_time_sweep(outdir, workers, reuse, source))
            for label in sources:
                result["runs"][f"j{workers}{label}"] = _row(times[label])
    return result


def _row(times: dict[bool, list[float]]) -> dict:
    reuse_s, no_reuse_s = statistics.median(times[True]), statistics.median(times[False])
    return {"reuse_s": times[True], "no_reuse_s": times[False], "reuse_median_s": reuse_s,
            "no_reuse_median_s": no_reuse_s, "speedup": no_reuse_s / reuse_s}


def _print_sweep(result: dict) -> None:
    baseline = f" (baseline: {result['identical_bytes_baseline']})" if "identical_bytes_baseline" in result else ""
    print(f"{result['jobs']}: {result['what']}, median of {result['repeat']}; "
          f"identical bytes: {result['identical_bytes']}{baseline}")
    runs = result["runs"]
    for name, row in runs.items():
        pairs = " ".join(f"{a:.3f}/{b:.3f}" for a, b in zip(row["reuse_s"], row["no_reuse_s"], strict=True))
        print(f"-{name[0]} {name[1:]:<10}: reuse {row['reuse_median_s']:.3f} s, --no-reuse "
              f"{row['no_reuse_median_s']:.3f} s → {row['speedup']:.2f}× faster  (reuse/no-reuse: {pairs})")
        if "cpu" in row:
            cpu = row["cpu"]
            print(f"     CPU: reuse {cpu['reuse_median_s']:.3f} s, --no-reuse {cpu['no_reuse_median_s']:.3f} s → "
                  f"{cpu['speedup']:.2f}× less")
    for name in ("j0", "j1", "j2"):
        if f"{name} baseline" in runs:
            mine, base = runs[name], runs[f"{name} baseline"]
            print(f"-{name[0]} {name[1:]}: reuse {mine['reuse_median_s']:.3f} s → "
                  f"{base['no_reuse_median_s'] / mine['reuse_median_s']:.2f}× faster than the baseline's --no-reuse, "
                  f"{base['reuse_median_s'] / mine['reuse_median_s']:.2f}× than its reuse")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=24, help="jobs per batch (rounded up to a multiple of 3)")
    parser.add_argument("--size", default="160x90", help="picture size WIDTHxHEIGHT (default 160x90)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per worker count (the median is shown)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="worker counts to compare")
    parser.add_argument("--sweep", action="store_true", help="time the 12-job sweep against --no-reuse instead")
    parser.add_argument("--baseline", type=Path, metavar="SRC",
                        help="with --sweep: also time the phonglab in this src folder (another checkout's)")
    args = parser.parse_args()
    if args.sweep:
        _print_sweep(measure_sweep(args.repeats, args.baseline))
        return
    width, height = (int(v) for v in args.size.lower().split("x"))
    jobs = _jobs(args.jobs, width, height)
    _time_run(jobs, 0)  # warm the compiled kernels' cache and the file system once
    rates = {}
    for workers in args.workers:
        times = []
        for _ in range(args.repeats):
            elapsed, count = _time_run(jobs, workers)
            times.append(elapsed)
        median = statistics.median(times)
        rates[workers] = count / median
        runs = ", ".join(f"{t:.2f}" for t in times)
        print(f"{workers} worker{'s' if workers != 1 else ' '}: {count} jobs of {width}×{height}, "
              f"median {median:.2f} s ({runs}) → {rates[workers]:.2f} jobs/s")
    first = args.workers[0]
    for workers in args.workers[1:]:
        print(f"ratio {workers} / {first} workers: {rates[workers] / rates[first]:.2f}")


if __name__ == "__main__":
    main()

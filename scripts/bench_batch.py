"""Throughput of ``phonglab.batch.run`` with 1 and 2 local workers: jobs per second, median of a few runs.

Every run renders the same batch (the default scene swept over the teapot's shininess and the exposure, small
pictures) into a fresh folder, so nothing is skipped; the time is the whole `run` call: starting the worker
processes, rendering, writing the files and the manifest.

    python scripts/bench_batch.py [--jobs 24] [--size 160x90] [--repeats 3] [--workers 1 2]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from phonglab.batch import run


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=24, help="jobs per batch (rounded up to a multiple of 3)")
    parser.add_argument("--size", default="160x90", help="picture size WIDTHxHEIGHT (default 160x90)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per worker count (the median is shown)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="worker counts to compare")
    args = parser.parse_args()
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

"""Benchmark phonglab side by side with its peers: the frame, processes, start-up, sweeps and the kernel.

Writes ``bench.json`` (every measurement), ``bench.md`` (the tables) and ``bench-scaling.png`` (the scaling
series) into ``--out`` (default ``bench-results/``).

    python scripts/bench.py [--out bench-results] [--threads 2] [--smoke] [--only SECTION ...]

Sections
--------
frame, processes, start_up, sweep, kernel
    Issue 12's targets, in `_bench_speed` (see its docstring): the default scene's frame in-process against
    the rasterising peer (`_raster_peer`: Mesa llvmpipe drawing the same 2×2 samples with the slide model
    per fragment, checked to agree), whole ``phonglab render`` processes against the peer's process,
    ``--version``, a 64×36 render and the first render with an empty numba cache (`bench_startup.measure`), the
    12-job sweep against ``--no-reuse`` (`bench_batch.measure_sweep`), and ``shade()`` against a GLSL shader
    specialised for the same 8 point lights (`bench_shade.measure_shade`).
peer, spectral, scaling, memory
    The shading kernel on one G-buffer, in `_bench_shading`: against llvmpipe's generic GLSL shader and naive
    numpy, factorised spectral weights against brute force per wavelength, the scaling of ``shade()`` with
    pixels and lights, and its peak memory in fresh processes.
batch
    Jobs per second of ``phonglab.batch.run()`` with 1 and 2 local workers (and 1 worker at 1 thread), each in
    a fresh process, on a 12-job shininess × exposure sweep of the default scene at 480×270 (or the jobs file
    given with ``--batch-jobs``).

Timings are medians. Implementations compared with each other run in the same rounds (interleaved), and every
timed call starts after a short idle gap, so that the previous call's threads have stopped spinning; ratios are
given of the medians and as the median of same-round ratios. In this process numba and llvmpipe get
``--threads`` threads each (``NUMBA_NUM_THREADS``, ``LP_NUM_THREADS``) and numpy's BLAS one; every process the
benchmark starts (``phonglab``, the peer) runs under the environment the benchmark was started with.

``--smoke`` runs all of it at tiny sizes (start-up without the first render, a small sweep). Without OSMesa
the llvmpipe peers are skipped with a note, unless ``PHONGLAB_REQUIRE_MESA`` is set.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench_report import evaluate_targets, markdown, plot
from _bench_timing import USER_ENVIRONMENT, finite_or_null, write_atomic

SCRIPTS = Path(__file__).resolve().parent
SCHEMA_VERSION = 2
SECTIONS = ("frame", "processes", "start_up", "sweep", "kernel", "peer", "spectral", "scaling", "memory", "batch")


# ---------------------------------------------------------------------------------------------------------------
# Settings


def full_settings() -> dict:
    return {
        "frame": {"width": 1920, "height": 1080, "repeats": 5},
        "processes": {"width": 1920, "height": 1080, "repeats": 5},
        "start_up": {"width": 64, "height": 36, "repeats": 7, "first_render": True, "first_render_repeats": 3},
        "sweep": {"workers": 1, "repeats": 3, "measure_sweep": True},
        "kernel": {"width": 1920, "height": 1080, "lights": 8, "repeats": 9},
        "peer": {"width": 1920, "height": 1080, "lights": 8, "repeats": 9, "numpy_repeats": 3},
        "spectral": {"width": 1920, "height": 1080, "lights": 8, "repeats": 3},
        "scaling": {"megapixels": [0.25, 0.5, 1.0, 2.0, 4.0], "lights_at": 8,
                    "light_counts": [1, 2, 4, 8, 16, 32, 64], "megapixels_at": 1.0, "repeats": 5},
        "memory": {"megapixels": [0.25, 1.0, 2.0, 4.0], "lights": 8},
        "batch": {"jobs": 12, "width": 480, "height": 270, "shininess": [4, 16, 64, 128], "exposure": [-1, 0, 1]},
    }


def smoke_settings() -> dict:
    return {
        "frame": {"width": 96, "height": 54, "repeats": 2},
        "processes": {"width": 64, "height": 36, "repeats": 1},
        "start_up": {"width": 64, "height": 36, "repeats": 1},
        "sweep": {"workers": 1, "repeats": 1, "width": 48, "height": 27},
        "kernel": {"width": 96, "height": 54, "lights": 8, "repeats": 2},
        "peer": {"width": 96, "height": 54, "lights": 8, "repeats": 2, "numpy_repeats": 1},
        "spectral": {"width": 48, "height": 27, "lights": 8, "repeats": 1},
        "scaling": {"megapixels": [0.002, 0.004, 0.008], "lights_at": 8,
                    "light_counts": [1, 2, 4, 8, 16, 32, 64], "megapixels_at": 0.002, "repeats": 1},
        "memory": {"megapixels": [0.01, 0.02], "lights": 8},
        "batch": {"jobs": 4, "width": 48, "height": 27, "shininess": [4, 64], "exposure": [0, 1],
                  "configurations": [(1, 0), (2, 0)]},
    }


BATCH_JOBS = """# written by scripts/bench.py: {jobs} jobs of the default scene
scenes = ["default"]
name = "bench-s{{materials.teapot.shininess}}-ev{{output.exposure}}"

[set]
render.width = {width}
render.height = {height}

[grid]
materials.teapot.shininess = {shininess}
output.exposure = {exposure}
"""


def batch_child(jobs_file: str, outdir: str, workers: int, threads: int) -> dict:
    """Run in a fresh process: one `phonglab.batch.run` into an empty folder, timed."""
    import phonglab.batch as batch

    start = time.perf_counter()
    result = batch.run(jobs_file, outdir, workers=workers, threads_per_worker=threads or None)
    wall = time.perf_counter() - start
    ran = [job for job in result.jobs if result.actions[job.name] == "run"]
    timings = []
    manifest = Path(outdir) / getattr(batch, "MANIFEST_NAME", "manifest.jsonl")
    if manifest.exists():
        for line in manifest.read_text(encoding="utf-8").splitlines():
            record = json.loads(line)
            if record.get("record") == "job" and isinstance(record.get("timings"), dict):
                timings.append(record["timings"])
    in_jobs = {key: sum(t.get(key, 0.0) for t in timings) for key in ("scene", "render", "encode", "write")}
    return {"jobs": len(ran), "failed": len(result.failed), "run_s": wall, "summed_job_timings_s": in_jobs}


def bench_batch(settings: dict, jobs_file: Path | None) -> dict:
    import importlib.util

    if importlib.util.find_spec("phonglab.batch") is None:
        return {"skipped": "phonglab.batch does not exist yet"}
    import phonglab.batch as batch

    if not hasattr(batch, "run"):
        return {"skipped": "phonglab.batch has no run()"}
    # (workers, kernel threads per worker; 0 = batch's default)
    configurations = [tuple(c) for c in settings.get("configurations", [(1, 0), (2, 0), (1, 1)])]
    rates: dict = {}
    with tempfile.TemporaryDirectory(prefix="phonglab-batch-") as folder:
        if jobs_file is None:
            jobs_file = Path(folder) / "jobs.toml"
            jobs_file.write_text(BATCH_JOBS.format(**settings), encoding="utf-8")
            source = (f"{settings['jobs']} jobs of the default scene at {settings['width']}×{settings['height']}: "
                      f"teapot shininess {settings['shininess']} × exposure {settings['exposure']}")
        else:
            source = str(jobs_file)
        for workers, threads in configurations:
            outdir = Path(folder) / f"out-{workers}x{threads}"
            start = time.perf_counter()
            done = subprocess.run(
                [sys.executable, str(Path(__file__).resolve()), "--batch-child", str(jobs_file), str(outdir),
                 str(workers), str(threads)], capture_output=True, text=True, env=dict(USER_ENVIRONMENT))
            wall = time.perf_counter() - start
            if done.returncode != 0:
                tail = done.stderr.strip().splitlines()[-1:] or [""]
                return {"skipped": f"phonglab.batch.run failed ({done.returncode}): {tail[0][:300]}"}
            row = json.loads(done.stdout.strip().splitlines()[-1])
            if row["failed"] or not row["jobs"]:
                return {"skipped": f"phonglab.batch.run: {row['failed']} of {row['jobs']} jobs failed"}
            row.update(workers=workers, threads_per_worker=threads or "default", process_wall_s=wall,
                       jobs_per_s=row["jobs"] / row["run_s"])
            rates[f"{workers}x{threads or 'default'}"] = row
    one, two = rates["1xdefault"], rates["2xdefault"]
    work = {name: sum(row["summed_job_timings_s"].values()) for name, row in rates.items()}
    return {"skipped": None, "jobs": source, "runs": rates,
            "speedup_2_over_1": two["jobs_per_s"] / one["jobs_per_s"],
            "start_up_s_1_worker": one["run_s"] - work["1xdefault"],
            "steady_state_speedup_2_over_1": (work["1xdefault"] / (work["2xdefault"] / 2)
                                              if work["2xdefault"] > 0 else None),
            "speedup_2_over_1_single_thread": (two["jobs_per_s"] / rates["1x1"]["jobs_per_s"]
                                               if "1x1" in rates else None),
            "what": "jobs/s = jobs / wall time of phonglab.batch.run() in a fresh process, worker start-up "
                    "included; 'default' threads are batch's own (cores // workers)"}



def machine(threads: int) -> dict:
    import numba
    import numpy as np

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as stream:
            for line in stream:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": cpu, "cpus": os.cpu_count(), "threads": threads, "numba_threads": numba.config.NUMBA_NUM_THREADS,
            "python": platform.python_version(), "numpy": np.__version__, "numba": numba.__version__,
            "platform": platform.platform(),
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench-results"),
                        help="output folder (default bench-results/)")
    parser.add_argument("--smoke", action="store_true", help="tiny sizes, a few seconds (for CI)")
    parser.add_argument("--threads", type=int, default=2,
                        help="threads for numba and llvmpipe (NUMBA_NUM_THREADS, LP_NUM_THREADS; default 2)")
    parser.add_argument("--batch-jobs", type=Path,
                        help="a phonglab batch jobs file for the batch section (default: a shininess × exposure "
                             "sweep of the default scene)")
    parser.add_argument("--tables-from", type=Path, metavar="BENCH_JSON",
                        help="measure nothing: write bench.md and the plot into --out from an earlier bench.json")
    parser.add_argument("--only", nargs="+", choices=SECTIONS, metavar="SECTION",
                        help=f"run only these sections (of {', '.join(SECTIONS)})")
    parser.add_argument("--memory-child", nargs=3, type=int, metavar=("W", "H", "LIGHTS"), help=argparse.SUPPRESS)
    parser.add_argument("--batch-child", nargs=4, metavar=("JOBS", "OUTDIR", "WORKERS", "THREADS"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(argv)

    if args.batch_child:  # under the user's environment, untouched
        jobs, outdir, workers, threads = args.batch_child
        print(json.dumps(batch_child(jobs, outdir, int(workers), int(threads))))
        return 0

    # Before numpy, numba or OpenGL is imported. numpy's BLAS (used only by the brute-force integration) gets one
    # thread: its workers busy-wait after each call and would take the cores from the kernels being timed.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ["NUMBA_NUM_THREADS"] = str(args.threads)
    os.environ["LP_NUM_THREADS"] = str(args.threads)
    os.environ.setdefault("GALLIUM_DRIVER", "llvmpipe")
    os.environ["PYOPENGL_PLATFORM"] = "osmesa"
    if str(SCRIPTS) not in sys.path:
        sys.path.insert(0, str(SCRIPTS))

    if args.memory_child:
        from _bench_shading import memory_child

        print(json.dumps(memory_child(*args.memory_child)))
        return 0

    args.out.mkdir(parents=True, exist_ok=True)
    if args.tables_from:
        results = json.loads(args.tables_from.read_text(encoding="utf-8"))
        results["targets"] = evaluate_targets(results)
        write_outputs(results, args.out)
        return 0
    settings = smoke_settings() if args.smoke else full_settings()
    command = "python scripts/bench.py" + (" --smoke" if args.smoke else "") + (
        f" --threads {args.threads}" if args.threads != 2 else "") + (
        f" --only {' '.join(args.only)}" if args.only else "")
    results: dict = {"schema": SCHEMA_VERSION, "smoke": args.smoke, "command": command,
                     "machine": machine(args.threads), "settings": settings}
    import _bench_shading as shading
    import _bench_speed as speed

    sections = {
        "frame": lambda: speed.bench_frame(settings["frame"]),
        "processes": lambda: speed.bench_processes(settings["processes"]),
        "start_up": lambda: speed.bench_start_up(settings["start_up"]),
        "sweep": lambda: speed.bench_sweep(settings["sweep"]),
        "kernel": lambda: speed.bench_kernel(settings["kernel"]),
        "peer": lambda: shading.bench_peer(settings["peer"]),
        "spectral": lambda: shading.bench_spectral(settings["spectral"]),
        "scaling": lambda: shading.bench_scaling(settings["scaling"]),
        "memory": lambda: shading.bench_memory(settings["memory"]),
        "batch": lambda: bench_batch(settings["batch"], args.batch_jobs),
    }
    started = time.perf_counter()
    for name, run in sections.items():
        if args.only and name not in args.only:
            continue
        start = time.perf_counter()
        print(f"bench: {name} ...", file=sys.stderr, flush=True)
        results[name] = run()
        results.setdefault("section_s", {})[name] = time.perf_counter() - start
        print(f"bench: {name} done in {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)
    results["total_s"] = time.perf_counter() - started
    results["finished"] = time.strftime("%Y-%m-%d %H:%M %Z")
    results["targets"] = evaluate_targets(results)
    write_outputs(results, args.out)
    return 0


def write_outputs(results: dict, out: Path) -> None:
    """The plot, bench.json and bench.md into ``out``; the table also goes to stdout."""
    plot_path = out / "bench-scaling.png"
    why = plot(results, plot_path)
    results["plot"] = None if why else plot_path.name
    results["plot_skipped"] = why
    write_atomic(out / "bench.json", json.dumps(finite_or_null(results), indent=2, allow_nan=False).encode())
    table = markdown(results)
    write_atomic(out / "bench.md", table.encode())
    print(table)


if __name__ == "__main__":
    sys.exit(main())

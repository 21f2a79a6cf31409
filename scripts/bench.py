"""Benchmark phonglab side by side with its peers: speed, scaling and memory.

Writes ``bench.json`` (every measurement), ``bench.md`` (the tables) and ``bench-scaling.png`` (the scaling
series) into ``--out`` (default ``bench-results/``).

    python scripts/bench.py [--out bench-results] [--threads 2] [--smoke]

Sections
--------
peer
    One 1920×1080 float32 G-buffer (P, N) and 8 point and spot lights (`_bench_setup.make_gbuffer`,
    `_bench_setup.make_lights`), shaded with the slide model by: Mesa llvmpipe running a per-pixel GLSL
    fragment shader through OSMesa (float textures in, float framebuffer out, ``LP_NUM_THREADS`` threads);
    phonglab ``shade()`` in RGB and, where `phonglab.spectra` exists, with spectral weights; and a naive numpy
    implementation. Runs are interleaved (one of each per round) so background load hits all alike; medians
    and ratios to llvmpipe are reported with the largest difference of each image from phonglab's.
spectral
    Factorised spectral weights against a brute-force per-wavelength evaluation (81 samples, 380–780 nm at
    5 nm): time ratio and agreement.
scaling
    ``shade()`` over 0.25–8 Mpx (8 lights) and over 1–64 lights (1 Mpx), at the benchmark's thread count and
    at one thread; the exponent of a log-log least squares fit of time against pixels·lights, and an affine fit
    t = c + α·pixels + β·pixels·lights that separates the fixed per-pixel work α from the per-light work β.
memory
    Peak resident memory of one ``shade()`` per size, each in a fresh subprocess: VmHWM (reset with
    /proc/self/clear_refs after the G-buffer is built) minus the resident size after imports and compilation.
end_to_end
    ``python -m phonglab render --width 1920 --height 1080 -o TMP`` of the default scene (EXR and PNG): cold
    (fresh ``NUMBA_CACHE_DIR``, compilation included) and warm.
batch
    Jobs per second of ``phonglab.batch.run()`` with 1 and 2 local workers (and 1 worker at 1 thread), each in
    a fresh process, on a 12-job shininess × exposure sweep of the default scene at 480×270 (or the jobs file
    given with ``--batch-jobs``); skipped where `phonglab.batch` does not exist.

Timings are medians. Implementations compared with each other run in the same rounds, and every timed call
starts after a short idle gap, so that the previous call's threads have stopped spinning. numba and llvmpipe
get ``--threads`` threads each (``NUMBA_NUM_THREADS``, ``LP_NUM_THREADS``) and numpy's BLAS one; `phonglab
render` and `phonglab batch` run under the environment the benchmark was started with.

``--smoke`` runs all of it at tiny sizes in seconds (the cold end-to-end run then reuses the normal numba
cache). Without OSMesa the llvmpipe peer is skipped with a note, unless ``PHONGLAB_REQUIRE_MESA`` is set.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench_report import evaluate_targets, loglog_fit, markdown, plot

SCRIPTS = Path(__file__).resolve().parent
SCHEMA_VERSION = 1
USER_ENVIRONMENT = dict(os.environ)
"""The environment the benchmark was started with: what `phonglab render` and `phonglab batch` run under."""
SPECTRAL_GRID = (380.0, 780.0, 5.0)  # 81 samples
GLOBAL_AMBIENT = (0.02, 0.02, 0.02)



# ---------------------------------------------------------------------------------------------------------------
# Settings


def full_settings() -> dict:
    return {
        "peer": {"width": 1920, "height": 1080, "lights": 8, "repeats": 9, "numpy_repeats": 3},
        "spectral": {"width": 1920, "height": 1080, "lights": 8, "repeats": 3},
        "scaling": {"megapixels": [0.25, 0.5, 1.0, 2.0, 4.0, 8.0], "lights_at": 8,
                    "light_counts": [1, 2, 4, 8, 16, 32, 64], "megapixels_at": 1.0, "repeats": 7},
        "memory": {"megapixels": [0.25, 1.0, 2.0, 4.0, 8.0], "lights": 8},
        "end_to_end": {"width": 1920, "height": 1080, "warm_runs": 2, "fresh_cache": True},
        "batch": {"jobs": 12, "width": 480, "height": 270, "shininess": [4, 16, 64, 128], "exposure": [-1, 0, 1]},
    }


def smoke_settings() -> dict:
    return {
        "peer": {"width": 96, "height": 54, "lights": 8, "repeats": 2, "numpy_repeats": 1},
        "spectral": {"width": 48, "height": 27, "lights": 8, "repeats": 1},
        "scaling": {"megapixels": [0.002, 0.004, 0.008], "lights_at": 8,
                    "light_counts": [1, 2, 4, 8, 16, 32, 64], "megapixels_at": 0.002, "repeats": 1},
        "memory": {"megapixels": [0.01, 0.02], "lights": 8},
        "end_to_end": {"width": 64, "height": 36, "warm_runs": 1, "fresh_cache": False},
        "batch": {"jobs": 4, "width": 48, "height": 27, "shininess": [4, 64], "exposure": [0, 1],
                  "configurations": [(1, 0), (2, 0)]},
    }


def size_for(megapixels: float) -> tuple[int, int]:
    """A 16:9 (width, height) with about ``megapixels`` million pixels."""
    height = max(1, round(math.sqrt(megapixels * 1e6 * 9 / 16)))
    return max(1, round(megapixels * 1e6 / height)), height


# ---------------------------------------------------------------------------------------------------------------
# Small helpers


def median(values) -> float:
    return float(statistics.median(values))


GAP_S = 0.02
"""Idle time before each timed call, so that the threads of the previous call (OpenMP workers spin for a while
after a parallel region) have gone to sleep and do not compete with the next one."""


def interleaved(calls: dict, repeats: dict | int, warm_up: bool = True) -> dict[str, list[float]]:
    """Time each callable ``repeats[name]`` times, one of each per round.

    Each is called once untimed first, unless the caller has warmed them up.
    """
    counts = {name: repeats if isinstance(repeats, int) else repeats[name] for name in calls}
    if warm_up:
        for call in calls.values():
            call()
    times: dict[str, list[float]] = {name: [] for name in calls}
    for round_ in range(max(counts.values(), default=0)):
        for name, call in calls.items():
            if round_ < counts[name]:
                time.sleep(GAP_S)
                start = time.perf_counter()
                call()
                times[name].append(time.perf_counter() - start)
    return times


def paired_ratio(numerator: list[float], denominator: list[float]) -> float:
    """Median over rounds of numerator/denominator measured in the same round."""
    return median([a / b for a, b in zip(numerator, denominator, strict=True)])


def difference(image, reference) -> dict:
    """Largest and mean absolute difference of two images, and the largest relative to the reference's peak."""
    import numpy as np

    delta = np.abs(np.asarray(image, np.float64) - np.asarray(reference, np.float64))
    peak = float(np.max(np.abs(reference)))
    return {"max_abs": float(delta.max()), "mean_abs": float(delta.mean()),
            "max_rel_to_peak": float(delta.max() / peak) if peak > 0 else float("nan"), "reference_peak": peak}


def finite_or_null(value):
    """``value`` with every NaN or infinity replaced by None (strict JSON has neither)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: finite_or_null(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_null(item) for item in value]
    return value


def write_atomic(path: Path, data: bytes) -> None:
    """Write to a temporary file in the same folder, then rename into place."""
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def scene_objects(count: int):
    """The benchmark's lights, material and model (the slide model with a little global ambient)."""
    from _bench_setup import MATERIAL, make_lights
    from phonglab import LightModel

    return make_lights(count), MATERIAL, LightModel.slides(global_ambient=GLOBAL_AMBIENT)


def gbuffer(width: int, height: int):
    import numpy as np

    from _bench_setup import make_gbuffer

    return make_gbuffer(width, height, np.float32)


def spectral_support():
    """(phonglab.spectra, None), or (None, why not)."""
    try:
        from phonglab import spectra
    except ImportError as error:
        return None, f"phonglab.spectra cannot be imported ({error})"
    missing = [name for name in ("spectral_inputs", "Colorimetry", "SpectralGrid") if not hasattr(spectra, name)]
    if missing:
        return None, f"phonglab.spectra has no {', '.join(missing)}"
    return spectra, None


def colorimetry(spectra):
    start, end, step = SPECTRAL_GRID
    return spectra.Colorimetry(grid=spectra.SpectralGrid(start, end, step))


def mesa_required() -> bool:
    return os.environ.get("PHONGLAB_REQUIRE_MESA", "") not in ("", "0")


# ---------------------------------------------------------------------------------------------------------------
# Sections


def bench_peer(settings: dict) -> dict:
    from _numpy_phong import shade_numpy
    from phonglab import shade

    width, height, count = settings["width"], settings["height"], settings["lights"]
    points, normals = gbuffer(width, height)
    lights, material, model = scene_objects(count)
    eye = (0.0, 0.0, 0.0)
    result: dict = {"width": width, "height": height, "lights": count, "repeats": settings["repeats"],
                    "model": "slides (Phong r·v, local viewer, attenuation, spot cone and exponent, no clamp)",
                    "implementations": {}, "notes": []}
    calls = {"phonglab_rgb": lambda: shade(points, normals, lights, material, model, eye=eye)}
    repeats = {"phonglab_rgb": settings["repeats"]}

    spectra, why = spectral_support()
    if spectra is not None:
        inputs = spectra.spectral_inputs(lights, material, model=model, colorimetry=colorimetry(spectra))
        calls["phonglab_spectral"] = lambda: shade(points, normals, inputs.lights, inputs.material, model,
                                                   eye=eye, weights=inputs.weights)
        repeats["phonglab_spectral"] = settings["repeats"]
    else:
        result["notes"].append(f"phonglab spectral skipped: {why}")

    peer = None
    try:
        from _glsl_phong import GlslPhong, MesaUnavailable

        try:
            peer = GlslPhong(width, height)
        except MesaUnavailable as error:
            if mesa_required():
                raise
            result["notes"].append(f"llvmpipe skipped: {error}")
    except ImportError as error:
        if mesa_required():
            raise
        result["notes"].append(f"llvmpipe skipped: {error}")
    if peer is not None:
        start = time.perf_counter()
        peer.set_gbuffer(points, normals)
        upload = time.perf_counter() - start
        peer.set_lighting(lights, material, model, eye)
        calls["llvmpipe"] = peer.draw
        repeats["llvmpipe"] = settings["repeats"]
        result["llvmpipe"] = {"renderer": peer.renderer, "version": peer.version,
                              "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS"), "upload_s": upload}
    calls["numpy"] = lambda: shade_numpy(points, normals, lights, material, model, eye)
    repeats["numpy"] = settings["numpy_repeats"]

    # The images, which also warm every path up (compilation, shader JIT, first-touch page faults).
    images = {name: call() for name, call in calls.items() if name != "llvmpipe"}
    reference = images["phonglab_rgb"]
    if peer is not None:
        peer.draw()
        start = time.perf_counter()
        images["llvmpipe"] = peer.read()
        result["llvmpipe"]["readback_s"] = time.perf_counter() - start
    times = interleaved(calls, repeats, warm_up=False)
    if peer is not None:
        peer.close()
    pixel_lights = width * height * count
    for name, samples in times.items():
        entry = {"median_s": median(samples), "times_s": samples,
                 "pixel_lights_per_s": pixel_lights / median(samples)}
        if name in images and name != "phonglab_rgb":
            entry["difference_to_phonglab_rgb"] = difference(images[name], reference)
        if "llvmpipe" in times:
            entry["ratio_to_llvmpipe"] = median(samples) / median(times["llvmpipe"])
            if len(samples) == len(times["llvmpipe"]):
                entry["paired_ratio_to_llvmpipe"] = paired_ratio(samples, times["llvmpipe"])
        result["implementations"][name] = entry
    if "phonglab_spectral" in times:
        result["spectral_to_rgb"] = paired_ratio(times["phonglab_spectral"], times["phonglab_rgb"])
    if "phonglab_spectral" in images:
        result["notes"].append("phonglab spectral is compared with phonglab RGB for reference only: upsampled "
                               "spectra need not reproduce RGB products, so the two images differ by design")
    return result


def bench_spectral(settings: dict) -> dict:
    from _spectral_brute import BruteForceSpectral
    from phonglab import shade

    spectra, why = spectral_support()
    if spectra is None:
        return {"skipped": why}
    width, height, count = settings["width"], settings["height"], settings["lights"]
    points, normals = gbuffer(width, height)
    lights, material, model = scene_objects(count)
    space = colorimetry(spectra)
    start = time.perf_counter()
    inputs = spectra.spectral_inputs(lights, material, model=model, colorimetry=space)
    weights_s = time.perf_counter() - start
    brute = BruteForceSpectral(lights, material, model, space)
    calls = {
        "factorised": lambda: shade(points, normals, inputs.lights, inputs.material, model, weights=inputs.weights),
        "brute_force": lambda: brute.shade(points, normals),
    }
    factorised, brute_rgb = calls["factorised"](), calls["brute_force"]()  # and warm up
    times = interleaved(calls, settings["repeats"], warm_up=False)
    return {
        "skipped": None, "width": width, "height": height, "lights": count,
        "wavelengths": brute.count, "grid_nm": list(SPECTRAL_GRID), "repeats": settings["repeats"],
        "weights_first_build_s": weights_s,
        "factorised_median_s": median(times["factorised"]), "brute_force_median_s": median(times["brute_force"]),
        "brute_to_factorised": median(times["brute_force"]) / median(times["factorised"]),
        "times_s": times,
        "difference": difference(factorised, brute_rgb),
    }


def affine_fit(points: list[dict]) -> dict:
    """Fit t = c + α·pixels + β·pixels·lights by least squares.

    α is the fixed per-pixel cost and β the cost of one light at one pixel, both in ns; ``alpha_in_lights`` =
    α/β says how many lights' work the fixed part is worth.
    """
    import numpy as np

    design = np.array([[1.0, p["pixels"], p["pixels"] * p["lights"]] for p in points])
    times = np.array([p["median_s"] for p in points])
    (c, alpha, beta), *_ = np.linalg.lstsq(design, times, rcond=None)
    return {"constant_ms": float(c) * 1e3, "alpha_ns_per_pixel": float(alpha) * 1e9,
            "beta_ns_per_pixel_light": float(beta) * 1e9, "alpha_in_lights": float(alpha / beta)}


def bench_scaling(settings: dict) -> dict:
    import numba

    from phonglab import shade

    repeats = settings["repeats"]
    threads = numba.get_num_threads()
    points_out = []

    def measure(width: int, height: int, count: int, series: str) -> None:
        points, normals = gbuffer(width, height)
        lights, material, model = scene_objects(count)
        samples = interleaved({"shade": lambda: shade(points, normals, lights, material, model)}, repeats)["shade"]
        points_out.append({"series": series, "threads": numba.get_num_threads(), "width": width, "height": height,
                           "pixels": width * height, "lights": count, "median_s": median(samples),
                           "times_s": samples, "pixel_lights_per_s": width * height * count / median(samples)})

    # The series at the benchmark's thread count, then (a diagnostic: no barrier to wait at, so a core taken
    # by another process costs only its share) at one thread.
    for suffix, count in (("", threads), ("_1_thread", 1)):
        if suffix and threads == 1:
            continue
        numba.set_num_threads(count)
        try:
            for megapixels in settings["megapixels"]:
                measure(*size_for(megapixels), settings["lights_at"], "resolution" + suffix)
            for lights in settings["light_counts"]:
                measure(*size_for(settings["megapixels_at"]), lights, "lights" + suffix)
        finally:
            numba.set_num_threads(threads)
    main = [p for p in points_out if p["threads"] == threads]
    exponent, prefactor = loglog_fit([p["pixels"] * p["lights"] for p in main], [p["median_s"] for p in main])
    by_series = {}
    for series in sorted({p["series"] for p in points_out}):
        chosen = [p for p in points_out if p["series"] == series]
        key = "pixels" if series.startswith("resolution") else "lights"
        by_series[series], _ = loglog_fit([p[key] for p in chosen], [p["median_s"] for p in chosen])
    one = [p for p in points_out if p["threads"] == 1]
    return {"points": points_out, "threads": threads, "exponent": exponent, "prefactor_s": prefactor,
            "exponent_by_series": by_series,
            "exponent_1_thread": (loglog_fit([p["pixels"] * p["lights"] for p in one], [p["median_s"] for p in one])[0]
                                  if one and threads != 1 else None),
            "affine": affine_fit(main), "affine_1_thread": affine_fit(one) if one and threads != 1 else None,
            "repeats": repeats, "resolution_series_lights": settings["lights_at"],
            "lights_series_size": list(size_for(settings["megapixels_at"]))}


def _status_kb(field: str) -> int | None:
    try:
        with open("/proc/self/status", encoding="ascii") as stream:
            for line in stream:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def memory_child(width: int, height: int, count: int) -> dict:
    """Run in a fresh process: peak resident memory of one shade() at this size (see the module doc)."""
    import numpy as np

    from phonglab import shade

    lights, material, model = scene_objects(count)
    small = np.ones((16, 16, 3), np.float32)
    shade(small, small, lights, material, model)  # load or compile the kernel, start its threads
    baseline = _status_kb("VmRSS")
    baseline_hwm = _status_kb("VmHWM")
    # The G-buffer, built in bands so that building it leaves no float64 temporaries behind.
    points = np.empty((height, width, 3), np.float32)
    normals = np.empty((height, width, 3), np.float32)
    x = ((np.arange(width, dtype=np.float32) + 0.5) / width * 2 - 1)
    for top in range(0, height, 64):
        rows = np.arange(top, min(top + 64, height), dtype=np.float32)
        v = ((rows + 0.5) / height * 2 - 1)[:, None]
        u = np.broadcast_to(x[None, :], (len(rows), width))
        points[top : top + len(rows)] = np.stack([u * 4, np.broadcast_to(v * 2.25, u.shape),
                                                  -6 - 0.5 * u + 0.1 * np.sin(7 * v)], axis=-1)
        normals[top : top + len(rows)] = np.stack([0.3 * np.sin(5 * u), np.broadcast_to(0.3 * np.cos(3 * v), u.shape),
                                                   np.ones_like(u)], axis=-1)
    reset = False
    try:
        with open("/proc/self/clear_refs", "w", encoding="ascii") as stream:
            stream.write("5")  # reset VmHWM to the current resident size
        reset = True
    except OSError:
        pass
    before = _status_kb("VmRSS")
    shade(points, normals, lights, material, model)
    peak = _status_kb("VmHWM") if reset else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"width": width, "height": height, "pixels": width * height, "lights": count,
            "baseline_kb": baseline, "baseline_hwm_kb": baseline_hwm, "before_shade_kb": before, "peak_kb": peak,
            "hwm_reset": reset}


def bench_memory(settings: dict) -> dict:
    rows = []
    for megapixels in settings["megapixels"]:
        width, height = size_for(megapixels)
        output = subprocess.run(
            [sys.executable, str(Path(__file__).resolve()), "--memory-child", str(width), str(height),
             str(settings["lights"])],
            check=True, capture_output=True, text=True, env=os.environ.copy(),
        )
        row = json.loads(output.stdout.strip().splitlines()[-1])
        pixels = row["pixels"]
        row["peak_mb"] = row["peak_kb"] / 1024
        row["baseline_mb"] = row["baseline_kb"] / 1024
        row["bytes_per_pixel_above_baseline"] = (row["peak_kb"] - row["baseline_kb"]) * 1024 / pixels
        row["shade_bytes_per_pixel"] = (row["peak_kb"] - row["before_shade_kb"]) * 1024 / pixels
        row["allowed_mb"] = 300 + 100 * pixels / 2**20
        rows.append(row)
    import numpy as np

    pixels = np.array([r["pixels"] for r in rows], float)
    peaks = np.array([r["peak_kb"] * 1024 for r in rows], float)
    slope, intercept = np.polyfit(pixels, peaks, 1) if len(rows) > 1 else (float("nan"), float("nan"))
    return {"sizes": rows, "lights": settings["lights"], "fitted_bytes_per_pixel": float(slope),
            "fitted_intercept_mb": float(intercept) / 2**20,
            "what": "peak resident set (VmHWM) of the process while shade() runs on a G-buffer it holds, "
                    "above the resident size after imports and compilation; G-buffer inputs (24 B/px) included"}


_SUMMARY = re.compile(r"\(([^()]*), ([0-9.]+) s\)\s*$")


def bench_end_to_end(settings: dict) -> dict:
    width, height = settings["width"], settings["height"]
    env = dict(USER_ENVIRONMENT)
    cache = tempfile.mkdtemp(prefix="phonglab-numba-") if settings["fresh_cache"] else None
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    runs = []
    try:
        with tempfile.TemporaryDirectory(prefix="phonglab-render-") as folder:
            for _ in range(1 + settings["warm_runs"]):
                start = time.perf_counter()
                done = subprocess.run(
                    [sys.executable, "-m", "phonglab", "render", "--width", str(width), "--height", str(height),
                     "-o", folder],
                    capture_output=True, text=True, env=env,
                )
                wall = time.perf_counter() - start
                if done.returncode != 0:
                    raise RuntimeError(f"phonglab render failed ({done.returncode}): {done.stderr.strip()}")
                match = _SUMMARY.search(done.stderr.strip())
                outputs = sorted(p.name for p in Path(folder).iterdir())
                runs.append({"wall_s": wall, "render_and_write_s": float(match.group(2)) if match else None,
                             "outputs": outputs,
                             "bytes": {p.name: p.stat().st_size for p in Path(folder).iterdir()}})
                missing = {".exr", ".png"} - {Path(name).suffix for name in outputs}
                if missing:
                    raise RuntimeError(f"phonglab render wrote no {', '.join(sorted(missing))} file")
    finally:
        if cache is not None:
            shutil.rmtree(cache, ignore_errors=True)
    warm = runs[1:]
    return {"width": width, "height": height, "command": f"python -m phonglab render --width {width} "
            f"--height {height} -o TMP", "fresh_cache": settings["fresh_cache"],
            "cold_s": runs[0]["wall_s"], "cold_render_and_write_s": runs[0]["render_and_write_s"],
            "warm_s": median([r["wall_s"] for r in warm]),
            "warm_render_and_write_s": (median([r["render_and_write_s"] for r in warm])
                                        if all(r["render_and_write_s"] is not None for r in warm) else None),
            "runs": runs}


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
    parser.add_argument("--only", nargs="+", choices=("peer", "spectral", "scaling", "memory", "end_to_end", "batch"),
                        help=argparse.SUPPRESS)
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
        f" --threads {args.threads}" if args.threads != 2 else "")
    results: dict = {"schema": SCHEMA_VERSION, "smoke": args.smoke, "command": command,
                     "machine": machine(args.threads), "settings": settings}
    sections = {
        "peer": lambda: bench_peer(settings["peer"]),
        "spectral": lambda: bench_spectral(settings["spectral"]),
        "scaling": lambda: bench_scaling(settings["scaling"]),
        "memory": lambda: bench_memory(settings["memory"]),
        "end_to_end": lambda: bench_end_to_end(settings["end_to_end"]),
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
    if args.only:
        write_atomic(args.out / "bench.json", json.dumps(finite_or_null(results), indent=2).encode())
        return 0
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

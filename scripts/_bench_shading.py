"""The shading sections of scripts/bench.py: peer (same G-buffer), spectral, scaling and memory.

See bench.py's module docstring for what each measures. Imported by bench.py after it has set the thread
counts (numba, llvmpipe) in the environment.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

from _bench_report import loglog_fit
from _bench_timing import difference, interleaved, median, mesa_required, paired_ratio, size_for

BENCH = Path(__file__).resolve().parent / "bench.py"
SPECTRAL_GRID = (380.0, 780.0, 5.0)  # 81 samples
GLOBAL_AMBIENT = (0.02, 0.02, 0.02)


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
            [sys.executable, str(BENCH), "--memory-child", str(width), str(height),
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

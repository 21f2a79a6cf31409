"""The sections of scripts/bench.py that measure where users feel speed (issue 12's targets).

frame
    The default scene at width × height with its 2×2 samples: `phonglab.render` in this process against the
    rasterising peer's steady frame (`_raster_peer.RasterPeer.frame`: llvmpipe draws the same samples and
    resolves them, the picture read back), interleaved; the peer's picture checked against phonglab's.
processes
    Whole processes that read the scene and write EXR + PNG, warm: ``python -m phonglab render`` interleaved
    with the peer process (``python scripts/_raster_peer.py``).
start_up
    ``python -m phonglab --version``, a 64×36 render of the default scene, warm, and the first 1080p render with
    an empty numba cache: `bench_startup.measure`.
sweep
    ``python -m phonglab batch`` of ``data/jobs/shininess_exposure.toml`` (12 jobs) against the same with
    ``--no-reuse`` (each job rendered alone), each run into a fresh folder: `bench_batch.measure_sweep`.

The smoke run (and a run where those functions do not exist yet) times start-up and the sweep here instead,
more cheaply: no first render, one worker, small pictures.
kernel
    `phonglab.shade` on a viewer-facing 1920×1080 G-buffer with 8 point lights against llvmpipe running a GLSL
    shader specialised for those lights: `bench_shade.measure_shade`, where it exists.

Every process runs under the environment the benchmark was started with (`_bench_timing.USER_ENVIRONMENT`).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _bench_timing import USER_ENVIRONMENT, interleaved, median, mesa_required, paired_ratio

SCRIPTS = Path(__file__).resolve().parent
ROOT = SCRIPTS.parent
SWEEP = ROOT / "data" / "jobs" / "shininess_exposure.toml"


def _timings(samples: list[float]) -> dict:
    return {"median_s": median(samples), "times_s": samples}


def _ratio(times: dict[str, list[float]], numerator: str, denominator: str) -> dict:
    """The ratio of medians and the median of same-round ratios of two interleaved series."""
    return {"ratio": median(times[numerator]) / median(times[denominator]),
            "paired_ratio": paired_ratio(times[numerator], times[denominator])}


def _run(command: list[str], env: dict | None = None) -> float:
    """Wall seconds of one process; raises RuntimeError with its last stderr line if it fails."""
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env=env or dict(USER_ENVIRONMENT), cwd=ROOT)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or [""])[-1]
        raise RuntimeError(f"{' '.join(command[1:4])} … failed ({done.returncode}): {tail[:300]}")
    return wall


def _fresh(folder: Path, calls: dict) -> dict:
    """Each call wrapped to write into a new sub-folder of ``folder`` (so that nothing is ever skipped)."""
    counter = iter(range(10**9))
    return {name: (lambda call=call: call(folder / f"run-{next(counter)}")) for name, call in calls.items()}


def _peer(scene) -> tuple[object | None, str | None]:
    """(RasterPeer, None), or (None, why not) where OSMesa is missing and PHONGLAB_REQUIRE_MESA is not set."""
    try:
        from _raster_peer import MesaUnavailable, RasterPeer
    except ImportError as error:
        if mesa_required():
            raise
        return None, f"llvmpipe skipped: {error}"
    try:
        return RasterPeer(scene), None
    except MesaUnavailable as error:
        if mesa_required():
            raise
        return None, f"llvmpipe skipped: {error}"


def default_scene(width: int, height: int):
    from phonglab.scene.load import DEFAULT_SCENE, load_scene

    return load_scene(DEFAULT_SCENE, {("render", "width"): width, ("render", "height"): height})


def bench_frame(settings: dict) -> dict:
    from _raster_peer import agreement
    from phonglab.render import render

    width, height = settings["width"], settings["height"]
    scene = default_scene(width, height)
    result: dict = {"width": width, "height": height, "samples": scene.render.samples ** 2,
                    "repeats": settings["repeats"], "notes": []}
    picture = render(scene)  # and warm up
    calls = {"phonglab": lambda: render(scene)}
    calls.update(_render_halves(scene))
    peer, why = _peer(scene)
    if peer is None:
        result["notes"].append(why)
    else:
        rgb, alpha = peer.frame()  # and warm up (shader JIT, first touch)
        result["llvmpipe"] = {"renderer": peer.renderer, "version": peer.version}
        result["agreement"] = agreement(rgb, picture.rgb)
        result["coverage_agreement"] = agreement(alpha, picture.alpha)
        calls["llvmpipe"] = peer.frame
    times = interleaved(calls, settings["repeats"], warm_up=False)
    if peer is not None:
        peer.close()
        result.update(_ratio(times, "phonglab", "llvmpipe"))
    result["times"] = {name: _timings(samples) for name, samples in times.items()}
    return result


def _render_halves(scene) -> dict:
    """The profile of `render`: its tracing and shading halves timed alone, where render.py has them."""
    import phonglab.render as module

    if not hasattr(module, "trace_scene") or not hasattr(module, "shade_scene"):
        return {}
    traced = module.trace_scene(scene)
    module.shade_scene(scene, traced)  # warm up
    return {"phonglab_trace": lambda: module.trace_scene(scene),
            "phonglab_shade": lambda: module.shade_scene(scene, traced)}


def _render_command(width: int, height: int, outdir: Path) -> list[str]:
    return [sys.executable, "-m", "phonglab", "render", "--width", str(width), "--height", str(height), "-q",
            "-o", str(outdir)]


def _written(outdir: Path) -> list[str]:
    names = sorted(path.name for path in outdir.iterdir())
    if {".exr", ".png"} - {Path(name).suffix for name in names}:
        raise RuntimeError(f"{outdir} holds {names}, not an EXR and a PNG")
    return names


def bench_processes(settings: dict) -> dict:
    width, height = settings["width"], settings["height"]
    result: dict = {"width": width, "height": height, "repeats": settings["repeats"], "notes": [],
                    "command": f"python -m phonglab render --width {width} --height {height} -q -o TMP",
                    "peer_command": f"python scripts/_raster_peer.py --width {width} --height {height} -o TMP"}
    with tempfile.TemporaryDirectory(prefix="phonglab-bench-") as folder:
        root = Path(folder)
        calls = {"phonglab": lambda out: _run(_render_command(width, height, out))}
        peer, why = _peer(default_scene(8, 8))
        if peer is None:
            result["notes"].append(why)
        else:
            peer.close()
            calls["llvmpipe"] = lambda out: _run([sys.executable, str(SCRIPTS / "_raster_peer.py"), "--width",
                                                  str(width), "--height", str(height), "-o", str(out)])
        times = interleaved(_fresh(root, calls), settings["repeats"])
        result["outputs"] = _written(root / "run-0")  # the warm-up rounds: phonglab's, then the peer's
        if "llvmpipe" in calls:
            result["peer_outputs"] = _written(root / "run-1")
    if "llvmpipe" in times:
        result.update(_ratio(times, "phonglab", "llvmpipe"))
    result["times"] = {name: _timings(samples) for name, samples in times.items()}
    return result


def bench_start_up(settings: dict) -> dict:
    """``--version``, the 64×36 render and the first 1080p render with an empty numba cache.

    The first render's median is of ``settings["first_render_repeats"]`` runs (default 1), each with a new cache.

    From `bench_startup.measure` where it exists and ``settings`` ask for it (``first_render``); else
    ``--version`` and the small render timed here, interleaved, without the first render.
    """
    measure = _measure("bench_startup", "measure") if settings.get("first_render") else None
    if measure is not None:
        cold_repeats = settings.get("first_render_repeats", 1)
        medians = measure(settings["repeats"], cold_repeats)
        return {"width": 64, "height": 36, "repeats": settings["repeats"], "source": "bench_startup.measure",
                "first_render_s": medians["first_render_1080p"], "first_render_size": [1920, 1080],
                "first_render_repeats": cold_repeats,
                "times": {"version": {"median_s": medians["version"]},
                          "small_render": {"median_s": medians["render_64x36"]}}}
    width, height = settings["width"], settings["height"]
    with tempfile.TemporaryDirectory(prefix="phonglab-bench-") as folder:
        calls = {"version": lambda out: _run([sys.executable, "-m", "phonglab", "--version"]),
                 "small_render": lambda out: _run(_render_command(width, height, out))}
        times = interleaved(_fresh(Path(folder), calls), settings["repeats"])
    return {"width": width, "height": height, "repeats": settings["repeats"], "source": "scripts/_bench_speed.py",
            "times": {name: _timings(samples) for name, samples in times.items()}}


def _batch_options() -> str:
    done = subprocess.run([sys.executable, "-m", "phonglab", "batch", "--help"], capture_output=True, text=True,
                          env=dict(USER_ENVIRONMENT), cwd=ROOT)
    return done.stdout


def _sweep_file(folder: Path, settings: dict) -> Path:
    """`SWEEP` itself, or a copy at ``settings``' width and height (the smoke run's)."""
    if "width" not in settings:
        return SWEEP
    text = SWEEP.read_text(encoding="utf-8")
    for key in ("width", "height"):
        line = next(line for line in text.splitlines() if line.startswith(f"render.{key} = "))
        text = text.replace(line, f"render.{key} = {settings[key]}")
    path = folder / SWEEP.name
    path.write_text(text, encoding="utf-8")
    return path


def _sweep_from(measured: dict) -> dict:
    """`bench_batch.measure_sweep`'s result in this module's layout (its ``-j 1`` row as the target's)."""
    one = measured["runs"]["j1"]
    times = {"reuse": _timings(one["reuse_s"]), "no_reuse": _timings(one["no_reuse_s"])}
    return {"jobs_file": measured["jobs"], "size": [None, None], "workers": 1, "repeats": measured["repeat"],
            "notes": [] if measured["identical_bytes"] else ["reuse and --no-reuse wrote different bytes"],
            "source": "bench_batch.measure_sweep", "identical_bytes": measured["identical_bytes"], "files": 12,
            "times": times, "speedup": one["speedup"],
            "paired_speedup": 1.0 / paired_ratio(one["reuse_s"], one["no_reuse_s"]),
            "by_workers": {name: {key: row[key] for key in ("reuse_median_s", "no_reuse_median_s", "speedup")}
                           for name, row in measured["runs"].items()}}


def bench_sweep(settings: dict) -> dict:
    """`bench_batch.measure_sweep` where it exists and ``settings`` ask for it; else the sweep timed here."""
    measure_sweep = _measure("bench_batch", "measure_sweep") if settings.get("measure_sweep") else None
    if measure_sweep is not None:
        return _sweep_from(measure_sweep(settings["repeats"]))
    result: dict = {"jobs_file": str(SWEEP.relative_to(ROOT)), "size": [settings.get("width"), settings.get("height")],
                    "workers": settings["workers"], "repeats": settings["repeats"], "notes": [],
                    "source": "scripts/_bench_speed.py"}
    with tempfile.TemporaryDirectory(prefix="phonglab-bench-") as folder:
        jobs = _sweep_file(Path(folder), settings)
        command = [sys.executable, "-m", "phonglab", "batch", str(jobs), "-j", str(settings["workers"]), "-q"]
        calls = {"reuse": lambda out: _run([*command, "-o", str(out)])}
        if "--no-reuse" in _batch_options():
            calls["no_reuse"] = lambda out: _run([*command, "--no-reuse", "-o", str(out)])
        else:
            result["notes"].append("phonglab batch has no --no-reuse yet: the sweep is timed alone")
        times = interleaved(_fresh(Path(folder), calls), settings["repeats"])
        result["files"] = len(list((Path(folder) / "run-0").glob("*.exr")))
    if "no_reuse" in times:
        result["speedup"] = 1.0 / _ratio(times, "reuse", "no_reuse")["ratio"]
        result["paired_speedup"] = 1.0 / _ratio(times, "reuse", "no_reuse")["paired_ratio"]
    result["times"] = {name: _timings(samples) for name, samples in times.items()}
    return result


def _measure(module: str, function: str):
    """``module.function`` of another benchmark script, or None where it does not exist (yet)."""
    import importlib

    try:
        return getattr(importlib.import_module(module), function, None)
    except ImportError:
        return None


def bench_kernel(settings: dict) -> dict:
    """`bench_shade.measure_shade` (8 point lights), reduced to phonglab against the specialised GLSL shader."""
    measure_shade = _measure("bench_shade", "measure_shade")
    if measure_shade is None:
        return {"skipped": "scripts/bench_shade.py has no measure_shade (the specialised GLSL shader) yet"}
    measured = measure_shade(settings["repeats"], settings["width"], settings["height"], settings["lights"], "point")
    if mesa_required() and "glsl_specialised" not in measured["implementations"]:
        raise RuntimeError(f"PHONGLAB_REQUIRE_MESA is set but llvmpipe did not run: {measured['notes']}")
    result = {"skipped": None, **measured}
    implementations = measured["implementations"]
    if "glsl_specialised" in implementations:
        result["ratio"] = implementations["phonglab"]["median_s"] / implementations["glsl_specialised"]["median_s"]
        result["paired_ratio"] = paired_ratio(implementations["phonglab"]["times_s"],
                                              implementations["glsl_specialised"]["times_s"])
    return result

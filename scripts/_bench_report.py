"""The report of scripts/bench.py: targets met or missed, the Markdown tables and the scaling plot.

Reads only the results dictionary `bench.py` builds (or an earlier ``bench.json``); measures nothing.
"""

from __future__ import annotations

import math
import os
import tempfile
import types
from pathlib import Path

from _bench_report_speed import SPEED_TARGETS, speed_markdown, speed_targets

TARGETS = {
    "shading": "phonglab RGB ≤ 0.5× llvmpipe's time",
    "spectral": "spectral ≤ 1.05× RGB frame time",
    "exponent": "time ∝ (pixels·lights)^b with 0.95 ≤ b ≤ 1.05",
    "memory": "peak ≤ 300 MB baseline + 100 bytes per pixel",
    "batch": "2 workers ≥ 1.8× the jobs/s of 1",
}


def loglog_fit(x, y) -> tuple[float, float]:
    """(exponent b, prefactor a) of y ≈ a·x^b by least squares on logarithms."""
    import numpy as np

    b, log_a = np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)
    return float(b), float(math.exp(log_a))


def evaluate_targets(results: dict) -> list[dict]:
    """Issue 12's rows (`speed_targets`), then the shading kernel's; ``pass`` None where not measured."""
    def target(key, value, passed, shown):
        return {"name": key, "goal": TARGETS[key], "value": value, "shown": shown,
                "pass": None if passed is None else bool(passed)}

    rows = speed_targets(results)
    peer = results.get("peer", {})
    impls = peer.get("implementations", {})
    if "llvmpipe" in impls:
        ratio = impls["phonglab_rgb"]["ratio_to_llvmpipe"]
        rows.append(target("shading", ratio, ratio <= 0.5, f"{ratio:.2f}×"))
    else:
        rows.append(target("shading", None, None, "llvmpipe skipped" if peer else "not measured"))
    ratio = peer.get("spectral_to_rgb")
    rows.append(target("spectral", ratio, None if ratio is None else ratio <= 1.05,
                       "spectral skipped" if ratio is None else f"{ratio:.3f}×"))
    if "scaling" in results:
        b = results["scaling"]["exponent"]
        rows.append(target("exponent", b, 0.95 <= b <= 1.05, f"b = {b:.3f}"))
    else:
        rows.append(target("exponent", None, None, "not measured"))
    if "memory" in results:
        sizes = results["memory"]["sizes"]
        ok = all(r["peak_mb"] <= r["allowed_mb"] for r in sizes)
        per_pixel = max(r["bytes_per_pixel_above_baseline"] for r in sizes)
        baseline = max(r["baseline_mb"] for r in sizes)
        rows.append(target("memory", per_pixel, ok,
                           f"baseline ≤ {baseline:.0f} MB, ≤ {per_pixel:.1f} B/px above it"))
    else:
        rows.append(target("memory", None, None, "not measured"))
    batch = results.get("batch", {"skipped": "not measured"})
    if batch.get("skipped"):
        rows.append(target("batch", None, None, batch["skipped"]))
    else:
        speedup = batch["speedup_2_over_1"]
        rows.append(target("batch", speedup, speedup >= 1.8, f"{speedup:.2f}×"))
    return rows


def _ms(seconds: float | None) -> str:
    return "–" if seconds is None else f"{seconds * 1e3:,.1f}"


def markdown(results: dict) -> str:
    m = results["machine"]
    llvmpipe = next((results[name]["llvmpipe"] for name in ("frame", "peer")
                     if "llvmpipe" in results.get(name, {})), None)
    lines = [f"# phonglab benchmark{' (smoke)' if results['smoke'] else ''}", "",
             f"`{results['command']}` on {m['cpu']} ({m['cpus']} CPUs), {m['threads']} threads for numba and "
             f"llvmpipe; Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}"
             + (f", {llvmpipe['renderer']} / {llvmpipe['version']}" if llvmpipe else "")
             + f". {results['finished']}.", "", *speed_markdown(results)]
    for name, section in (("peer", _peer_md), ("spectral", _spectral_md), ("scaling", _scaling_md),
                          ("memory", _memory_md), ("batch", _batch_md)):
        if name in results:
            lines += section(results)
    lines += ["", "## Shading kernel targets", "", "| target | measured | result |", "|---|---|---|"]
    for t in results["targets"]:
        if t["name"] in SPEED_TARGETS:
            continue
        verdict = "skipped" if t["pass"] is None else ("pass" if t["pass"] else "**miss**")
        lines.append(f"| {t['goal']} | {t['shown']} | {verdict} |")
    if results.get("plot"):
        lines += ["", f"![scaling]({results['plot']})"]
    else:
        lines += ["", f"No plot: {results.get('plot_skipped')}."]
    return "\n".join(lines) + "\n"




def _peer_md(results: dict) -> list[str]:
    lines: list[str] = []
    peer = results["peer"]
    lines += [f"## Shading, same G-buffer ({peer['width']}×{peer['height']}, {peer['lights']} point and spot "
              "lights, slide model, float32)", "",
              "| implementation | median ms | runs | M pixel·lights/s | × llvmpipe (medians) | × llvmpipe (same "
              "round, median) | max abs diff vs phonglab RGB | max diff / peak |",
              "|---|---:|---:|---:|---:|---:|---:|---:|"]
    labels = {"llvmpipe": "Mesa llvmpipe, GLSL fragment shader", "phonglab_rgb": "phonglab `shade()` RGB",
              "phonglab_spectral": "phonglab `shade()` spectral weights", "numpy": "naive numpy"}
    for name, entry in peer["implementations"].items():
        diff = entry.get("difference_to_phonglab_rgb")
        ratio = entry.get("ratio_to_llvmpipe")
        shown_ratio = "–" if ratio is None else f"{ratio:.2f}"
        paired = entry.get("paired_ratio_to_llvmpipe")
        shown_paired = "–" if paired is None else f"{paired:.2f}"
        shown_diff = "(reference)" if diff is None else f"{diff['max_abs']:.2e}"
        shown_rel = "" if diff is None else f"{diff['max_rel_to_peak']:.1e}"
        lines.append(f"| {labels[name]} | {_ms(entry['median_s'])} | {len(entry['times_s'])} | "
                     f"{entry['pixel_lights_per_s'] / 1e6:,.0f} | {shown_ratio} | {shown_paired} | {shown_diff} | "
                     f"{shown_rel} |")
    for note in peer["notes"]:
        lines.append(f"\n- {note}")
    lines.append("")
    return lines


def _spectral_md(results: dict) -> list[str]:
    lines: list[str] = []
    spectral = results["spectral"]
    lines += ["## Spectral: factorised weights vs brute force per wavelength", ""]
    if spectral.get("skipped"):
        lines.append(f"Skipped: {spectral['skipped']}.")
    else:
        d = spectral["difference"]
        lines += [f"{spectral['width']}×{spectral['height']}, {spectral['lights']} lights, {spectral['wavelengths']} "
                  "wavelengths ({:g}–{:g} nm at {:g} nm).".format(*spectral["grid_nm"]), "",
                  "| path | median ms | × factorised |", "|---|---:|---:|",
                  "| factorised (one weight triple per material·light·term) | "
                  f"{_ms(spectral['factorised_median_s'])} | 1 |",
                  f"| brute force (kernel per wavelength, then integrated) | {_ms(spectral['brute_force_median_s'])} | "
                  f"{spectral['brute_to_factorised']:.1f} |", "",
                  f"Agreement: max abs diff {d['max_abs']:.2e} (peak {d['reference_peak']:.3f}, "
                  f"{d['max_rel_to_peak']:.1e} of it). Weights built once in "
                  f"{spectral['weights_first_build_s'] * 1e3:.0f} ms (RGB upsampling included)."]
    peer = results.get("peer", {})
    if "spectral_to_rgb" in peer:
        lines.append(f"Spectral frame / RGB frame (paired, {peer['width']}×{peer['height']}): "
                     f"{peer['spectral_to_rgb']:.3f}.")
    lines.append("")
    return lines


def _scaling_md(results: dict) -> list[str]:
    lines: list[str] = []
    scaling = results["scaling"]
    series = scaling["exponent_by_series"]
    affine = scaling["affine"]
    lines += ["## Scaling of `shade()`", "",
              f"Fit over the {scaling['threads']}-thread points: time ∝ (pixels·lights)^**{scaling['exponent']:.3f}**"
              f"; exponent of each series alone: " + ", ".join(f"{k} {v:.3f}" for k, v in series.items()) + ".",
              f"Affine fit t = c + α·pixels + β·pixels·lights ({scaling['threads']} threads): α = "
              f"{affine['alpha_ns_per_pixel']:.1f} ns per pixel, β = {affine['beta_ns_per_pixel_light']:.2f} ns per "
              f"pixel·light, c = {affine['constant_ms']:.1f} ms: the fixed per-pixel work is worth "
              f"{affine['alpha_in_lights']:.1f} lights."]
    if scaling.get("affine_1_thread"):
        one = scaling["affine_1_thread"]
        lines.append(f"At 1 thread: exponent {scaling['exponent_1_thread']:.3f}, "
                     f"α = {one['alpha_ns_per_pixel']:.1f} ns, "
                     f"β = {one['beta_ns_per_pixel_light']:.2f} ns ({one['alpha_in_lights']:.1f} lights).")
    lines += ["", "| series | threads | size | Mpx | lights | median ms | M pixel·lights/s |",
              "|---|---:|---|---:|---:|---:|---:|"]
    for p in scaling["points"]:
        lines.append(f"| {p['series']} | {p['threads']} | {p['width']}×{p['height']} | {p['pixels'] / 1e6:.2f} | "
                     f"{p['lights']} | {_ms(p['median_s'])} | {p['pixel_lights_per_s'] / 1e6:,.0f} |")
    lines.append("")
    return lines


def _memory_md(results: dict) -> list[str]:
    lines: list[str] = []
    memory = results["memory"]
    lines += ["## Peak memory of one `shade()` (fresh process per size)", "",
              "| size | Mpx | baseline MB | peak MB | bytes/px above baseline | of which shade() adds | allowed MB |",
              "|---|---:|---:|---:|---:|---:|---:|"]
    for r in memory["sizes"]:
        lines.append(f"| {r['width']}×{r['height']} | {r['pixels'] / 1e6:.2f} | {r['baseline_mb']:.0f} | "
                     f"{r['peak_mb']:.0f} | {r['bytes_per_pixel_above_baseline']:.1f} | "
                     f"{r['shade_bytes_per_pixel']:.1f} | {r['allowed_mb']:.0f} |")
    lines += ["", f"Linear fit of peak against pixels: {memory['fitted_bytes_per_pixel']:.1f} B/px + "
              f"{memory['fitted_intercept_mb']:.0f} MB. The G-buffer the process holds (P and N, float32) is "
              "24 B/px of it.", ""]
    return lines


def _batch_md(results: dict) -> list[str]:
    lines: list[str] = []
    batch = results["batch"]
    lines += ["## Batch", ""]
    if batch.get("skipped"):
        lines.append(f"Skipped: {batch['skipped']}.")
    else:
        lines += [f"{batch['jobs']}; {batch['what']}.", "",
                  "| workers | kernel threads each | jobs | run() s | jobs/s | Σ per-job scene+render+encode+write s |",
                  "|---:|---:|---:|---:|---:|---:|"]
        for r in batch["runs"].values():
            work = sum(r["summed_job_timings_s"].values())
            lines.append(f"| {r['workers']} | {r['threads_per_worker']} | {r['jobs']} | {r['run_s']:.2f} | "
                         f"{r['jobs_per_s']:.2f} | {work:.2f} |")
        single = batch.get("speedup_2_over_1_single_thread")
        lines += ["", f"2 workers / 1 worker: {batch['speedup_2_over_1']:.2f}×"
                  + ("" if single is None else f" (against 1 worker with 1 thread: {single:.2f}×)")
                  + f". With 1 worker, {batch['start_up_s_1_worker']:.2f} s "
                  "of run() is outside the jobs (worker start-up: imports, loading the compiled kernels); from the "
                  "jobs' own timings alone, 2 workers would be "
                  + ("–" if batch["steady_state_speedup_2_over_1"] is None
                     else f"{batch['steady_state_speedup_2_over_1']:.2f}×") + " faster."]
    return lines


def plot(results: dict, path: Path) -> str | None:
    """The scaling series as a PNG; returns why not if matplotlib is missing."""
    try:
        import matplotlib

        if not isinstance(matplotlib, types.ModuleType):  # colour-hdri puts a mock in its place when missing
            raise ImportError("only a stand-in module is present")
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.ticker import NullFormatter
    except ImportError:
        return "matplotlib is not installed (pip install '.[bench]')"
    import numpy as np

    if "scaling" not in results or "memory" not in results:
        return "the scaling and memory sections were not run"
    scaling = results["scaling"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
    panels = ((axes[0], "resolution", "pixels", "pixels"), (axes[1], "lights", "lights", "lights"))
    for ax, series, key, label in panels:
        for suffix, marker in (("_1_thread", "s-"), ("", "o-")):
            chosen = [p for p in scaling["points"] if p["series"] == series + suffix]
            if not chosen:
                continue
            x = np.array([p[key] for p in chosen], float)
            y = np.array([p["median_s"] for p in chosen], float) * 1e3
            b, a = loglog_fit(x, y)
            line, = ax.loglog(x, y, marker, ms=4, label=f"shade(), {chosen[0]['threads']} thread(s): ∝ {label}^{b:.3f}")
            fit_x = np.geomspace(x.min(), x.max(), 50)
            ax.loglog(fit_x, a * fit_x ** b, "--", color=line.get_color(), lw=0.8)
        ax.loglog(fit_x, y[0] * fit_x / x[0], ":", color="black", lw=0.8, label="linear (from the first point)")
        ax.set_xlabel(label)
        ax.set_ylabel("median time, ms")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_title(f"resolution ({scaling['resolution_series_lights']} lights)")
    axes[1].set_title("lights ({}×{})".format(*scaling["lights_series_size"]))
    peer = results.get("peer", {})
    impls = peer.get("implementations", {})
    for name, marker, label in (("llvmpipe", "s", "llvmpipe GLSL"), ("numpy", "^", "naive numpy")):
        if name in impls:
            axes[0].loglog([peer["width"] * peer["height"]], [impls[name]["median_s"] * 1e3], marker, label=label)
    axes[0].legend(fontsize=8)
    axes[1].legend(fontsize=8)
    memory = results["memory"]["sizes"]
    x = np.array([r["pixels"] for r in memory], float) / 1e6
    axes[2].plot(x, [r["bytes_per_pixel_above_baseline"] for r in memory], "o-", label="peak above baseline")
    axes[2].plot(x, [r["shade_bytes_per_pixel"] for r in memory], "o-", label="added by shade()")
    axes[2].axhline(100, color="red", ls="--", lw=0.8, label="target 100 B/px")
    axes[2].set_xscale("log")
    axes[2].set_xlabel("Mpx")
    axes[2].set_ylabel("bytes per pixel")
    axes[2].set_title("peak resident memory (8 lights)")
    axes[2].grid(True, which="both", alpha=0.3)
    for ax in axes:
        ax.xaxis.set_minor_formatter(NullFormatter())
    axes[2].legend(fontsize=8)
    fig.suptitle(f"phonglab shade(), {results['machine']['threads']} threads"
                 + (" (smoke)" if results["smoke"] else ""))
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".png")
    os.close(handle)
    try:
        fig.savefig(temporary, dpi=110)
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    finally:
        Path(temporary).unlink(missing_ok=True)
        plt.close(fig)
    return None


# ---------------------------------------------------------------------------------------------------------------

"""The report of scripts/bench.py's speed sections (`_bench_speed`): issue 12's targets and their tables.

Reads only the results dictionary (or an earlier ``bench.json``); measures nothing.
"""

from __future__ import annotations

SPEED_TARGETS = {
    "frame": ("default scene ×4 samples, in-process frame vs llvmpipe's steady frame of the same picture",
              "5.7–8.5×", "≤ 0.6×"),
    "process": ("one `phonglab render` process vs one llvmpipe peer process (both write EXR + PNG)",
                "2.9–3.5×", "≤ 0.6×"),
    "first_render": ("first render of the default scene with an empty numba cache", "18.9 s", "≤ 6 s"),
    "start_up": ("`phonglab --version` / 64×36 render", "0.36 s / 1.4 s", "≤ 0.15 s / ≤ 0.8 s"),
    "sweep": ("12-job `shininess_exposure` sweep vs `--no-reuse`", "1×", "≥ 3× faster"),
    "kernel": ("`shade()` × 8 point lights vs a GLSL shader specialised for those lights", "1.15×", "≤ 0.5×"),
}
"""name → (what, issue 12's "today", target)."""


def _row(name: str, value, passed, shown: str) -> dict:
    what, today, goal = SPEED_TARGETS[name]
    return {"name": name, "goal": f"{what}: {goal}", "what": what, "today": today, "target": goal, "value": value,
            "shown": shown, "pass": None if passed is None else bool(passed)}


def _ratio_row(name: str, section: dict | None, limit: float, size: str = "") -> dict:
    if not section:
        return _row(name, None, None, "not measured")
    if section.get("skipped") or "ratio" not in section:
        return _row(name, None, None, section.get("skipped") or "; ".join(section.get("notes", [])) or "no peer")
    ratio, paired = section["ratio"], section["paired_ratio"]
    return _row(name, ratio, ratio <= limit, f"{ratio:.2f}× (same-round {paired:.2f}×){size}")


def _size(section: dict | None) -> str:
    return f" at {section['width']}×{section['height']}" if section and "width" in section else ""


def speed_targets(results: dict) -> list[dict]:
    """Issue 12's rows, in its order; ``pass`` None where a section was not run or its feature is missing."""
    frame, processes = results.get("frame"), results.get("processes")
    agrees = (f"; the pictures differ by {frame['agreement']['p99_9_abs']:.1e} at the 99.9th percentile"
              if frame and "agreement" in frame else "")
    rows = [_ratio_row("frame", frame, 0.6, _size(frame) + agrees),
            _ratio_row("process", processes, 0.6, _size(processes))]
    start_up = results.get("start_up")
    if start_up and "first_render_s" in start_up:
        first = start_up["first_render_s"]
        rows.append(_row("first_render", first, first <= 6.0, "{:.2f} s at {}×{}".format(
            first, *start_up["first_render_size"])))
    else:
        rows.append(_row("first_render", None, None, "not measured (smoke run or section not run)"))
    if start_up:
        version, small = (start_up["times"][name]["median_s"] for name in ("version", "small_render"))
        rows.append(_row("start_up", [version, small], version <= 0.15 and small <= 0.8,
                         f"{version:.2f} s / {small:.2f} s"))
    else:
        rows.append(_row("start_up", None, None, "not measured"))
    sweep = results.get("sweep")
    if sweep and "speedup" in sweep:
        rows.append(_row("sweep", sweep["speedup"], sweep["speedup"] >= 3.0,
                         f"{sweep['speedup']:.2f}× (same-round {sweep['paired_speedup']:.2f}×); "
                         f"{_s(sweep['times']['reuse'])} s vs {_s(sweep['times']['no_reuse'])} s"))
    elif sweep:
        rows.append(_row("sweep", None, None, f"{_s(sweep['times']['reuse'])} s; " + "; ".join(sweep["notes"])))
    else:
        rows.append(_row("sweep", None, None, "not measured"))
    rows.append(_ratio_row("kernel", results.get("kernel"), 0.5, _size(results.get("kernel"))))
    return rows


def _s(entry: dict | None) -> str:
    return "–" if entry is None else f"{entry['median_s']:.3f}"


def speed_markdown(results: dict) -> list[str]:
    """The table of issue 12's targets, then one short table per speed section that ran."""
    lines = ["## Issue 12 targets", "", "| what | issue 12 (before) | target | measured | result |",
             "|---|---|---|---|---|"]
    for t in results["targets"]:
        if t["name"] in SPEED_TARGETS:
            verdict = "–" if t["pass"] is None else ("met" if t["pass"] else "**missed**")
            lines.append(f"| {t['what']} | {t['today']} | {t['target']} | {t['shown']} | {verdict} |")
    lines += ["", "Medians; ratios are phonglab's median over the peer's, and in brackets the median of the ratios "
              "measured in the same round.", ""]
    frame = results.get("frame")
    if frame:
        times = frame["times"]
        lines += [f"### Frame: the default scene at {frame['width']}×{frame['height']}, {frame['samples']} samples "
                  "per pixel", "", "| implementation | median s | runs |", "|---|---:|---:|",
                  f"| phonglab `render()` (in this process, warm) | {_s(times['phonglab'])} | "
                  f"{len(times['phonglab']['times_s'])} |"]
        for name, label in (("phonglab_trace", "of which tracing (`trace_scene`), alone"),
                            ("phonglab_shade", "of which shading and supersampling (`shade_scene`), alone")):
            if name in times:
                lines.append(f"| {label} | {_s(times[name])} | {len(times[name]['times_s'])} |")
        if "llvmpipe" in times:
            a = frame["agreement"]
            lines += [f"| llvmpipe (`scripts/_raster_peer.py`): draw the samples, resolve, read back | "
                      f"{_s(times['llvmpipe'])} | {len(times['llvmpipe']['times_s'])} |", "",
                      f"The peer's picture against phonglab's: |difference| 99.9th percentile {a['p99_9_abs']:.1e}, "
                      f"99th {a['p99_abs']:.1e}, largest {a['max_abs']:.1e} (peak {a['peak']:.1f}); "
                      f"{a['fraction_above_1e-4'] * 100:.3f} % of channel values differ by more than 1e-4; "
                      f"coverage: largest difference {frame['coverage_agreement']['max_abs']:.1e}."]
        lines += ["", *(f"- {note}" for note in frame["notes"]), ""]
    processes = results.get("processes")
    if processes:
        lines += [f"### Processes: scene file to EXR + PNG at {processes['width']}×{processes['height']}", "",
                  "| process | median s | runs |", "|---|---:|---:|"]
        times = processes["times"]
        lines.append(f"| `{processes['command']}` | {_s(times['phonglab'])} | {len(times['phonglab']['times_s'])} |")
        if "llvmpipe" in times:
            lines.append(f"| `{processes['peer_command']}` | {_s(times['llvmpipe'])} | "
                         f"{len(times['llvmpipe']['times_s'])} |")
        lines += ["", *(f"- {note}" for note in processes["notes"]), ""]
    start_up = results.get("start_up")
    if start_up:
        lines += [f"### Start-up (`{start_up['source']}`)", "", "| command | median s | runs |", "|---|---:|---:|",
                  f"| `python -m phonglab --version` | {_s(start_up['times']['version'])} | {start_up['repeats']} |",
                  f"| `python -m phonglab render --width {start_up['width']} --height {start_up['height']}` | "
                  f"{_s(start_up['times']['small_render'])} | {start_up['repeats']} |"]
        if "first_render_s" in start_up:
            lines.append("| `python -m phonglab render --width {} --height {}`, empty numba cache (first render) | "
                         "{:.3f} | {} |".format(*start_up["first_render_size"], start_up["first_render_s"],
                                                start_up.get("first_render_repeats", 1)))
        lines.append("")
    sweep = results.get("sweep")
    if sweep:
        size = "" if sweep["size"][0] is None else " at {}×{}".format(*sweep["size"])
        lines += [f"### Sweep: `phonglab batch {sweep['jobs_file']} -j {sweep['workers']}`{size} "
                  f"(`{sweep['source']}`)", "",
                  "| path | median s | runs |", "|---|---:|---:|",
                  f"| reuse (default) | {_s(sweep['times']['reuse'])} | {sweep['repeats']} |"]
        if "no_reuse" in sweep["times"]:
            lines.append(f"| `--no-reuse` | {_s(sweep['times']['no_reuse'])} | {sweep['repeats']} |")
        for name, row in sweep.get("by_workers", {}).items():
            lines.append(f"| `-j {name[1:]}`: reuse / `--no-reuse` | {row['reuse_median_s']:.3f} / "
                         f"{row['no_reuse_median_s']:.3f} ({row['speedup']:.2f}× faster) | {sweep['repeats']} |")
        if "identical_bytes" in sweep:
            lines += ["", f"Reuse and `--no-reuse` wrote identical bytes: {sweep['identical_bytes']}."]
        lines += ["", *(f"- {note}" for note in sweep["notes"]), ""]
    kernel = results.get("kernel")
    if kernel and not kernel.get("skipped"):
        lines += [f"### Kernel: `shade()` on {kernel['width']}×{kernel['height']} samples, {kernel['lights']} "
                  f"{kernel['kinds']} lights (`bench_shade.measure_shade`)", "",
                  "| implementation | median ms | largest difference / peak |", "|---|---:|---:|"]
        for name, entry in kernel["implementations"].items():
            shown = entry.get("difference_to_phonglab")
            lines.append(f"| {name} | {entry['median_s'] * 1e3:.1f} | {'–' if shown is None else f'{shown:.1e}'} |")
        lines += ["", *(f"- {note}" for note in kernel.get("notes", [])), ""]
    return lines

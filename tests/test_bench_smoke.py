"""scripts/bench.py keeps working: ``--smoke`` runs every section at tiny sizes and writes complete results.

No timing is asserted (the numbers depend on the machine and its load); what is asserted is that every section
ran and produced finite numbers, and that the images it compares agree, so the benchmark stays honest.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "bench.py"
SECTIONS = ("frame", "processes", "start_up", "sweep", "kernel", "peer", "spectral", "scaling", "memory", "batch")
TARGETS = ("frame", "process", "first_render", "start_up", "sweep", "kernel",
           "shading", "spectral", "exponent", "memory", "batch")


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    done = subprocess.run([sys.executable, str(SCRIPT), "--smoke", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-4000:]
    return out, json.loads((out / "bench.json").read_text(encoding="utf-8"))


def _numbers(value, path="bench"):
    """Every number in a JSON value, with its key path."""
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        yield path, value
    elif isinstance(value, dict):
        for key, item in value.items():
            yield from _numbers(item, f"{path}.{key}")
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _numbers(item, f"{path}[{index}]")


def _positive(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0


def test_every_section_is_present(bench):
    _, results = bench
    assert results["smoke"] is True
    for name in ("schema", "command", "machine", "settings", "targets", "total_s", *SECTIONS):
        assert name in results, name
    assert [t["name"] for t in results["targets"]] == list(TARGETS)
    for target in results["targets"]:
        assert target["pass"] in (True, False, None)


def test_every_number_is_finite(bench):
    _, results = bench
    numbers = list(_numbers(results))
    assert len(numbers) > 100
    bad = [(path, value) for path, value in numbers if not math.isfinite(value)]
    assert not bad


def test_peer_section(bench):
    _, results = bench
    peer = results["peer"]
    implementations = peer["implementations"]
    for name in ("phonglab_rgb", "numpy"):
        entry = implementations[name]
        assert _positive(entry["median_s"]) and _positive(entry["pixel_lights_per_s"])
        assert len(entry["times_s"]) >= 1 and all(_positive(t) for t in entry["times_s"])
    # The naive numpy floor evaluates the same model: its picture must match phonglab's to float32 rounding.
    assert implementations["numpy"]["difference_to_phonglab_rgb"]["max_rel_to_peak"] < 1e-4


def test_llvmpipe_peer(bench):
    _, results = bench
    peer = results["peer"]
    implementations = peer["implementations"]
    if "llvmpipe" not in implementations:
        assert not os.environ.get("PHONGLAB_REQUIRE_MESA"), "PHONGLAB_REQUIRE_MESA is set but llvmpipe did not run"
        assert any(note.startswith("llvmpipe skipped") for note in peer["notes"])
        pytest.skip("OSMesa is not available: " + "; ".join(peer["notes"]))
    entry = implementations["llvmpipe"]
    assert "llvmpipe" in peer["llvmpipe"]["renderer"]
    assert _positive(entry["median_s"])
    assert _positive(implementations["phonglab_rgb"]["ratio_to_llvmpipe"])
    # Mesa's GLSL shader and phonglab shade the same G-buffer with the same model: same picture.
    difference = entry["difference_to_phonglab_rgb"]
    assert difference["reference_peak"] > 0.1  # the lights reach the surface
    assert difference["max_rel_to_peak"] < 1e-4


def test_spectral_section(bench):
    _, results = bench
    spectral = results["spectral"]
    if spectral.get("skipped"):
        assert "phonglab_spectral" not in results["peer"]["implementations"]
        pytest.skip(spectral["skipped"])
    assert spectral["wavelengths"] == 81
    assert _positive(spectral["factorised_median_s"]) and _positive(spectral["brute_force_median_s"])
    assert _positive(results["peer"]["spectral_to_rgb"])
    # Factorised weights and the per-wavelength evaluation are the same sum, ordered differently.
    assert spectral["difference"]["max_rel_to_peak"] < 1e-5


def test_scaling_and_memory_sections(bench):
    _, results = bench
    scaling = results["scaling"]
    lights = [p["lights"] for p in scaling["points"] if p["series"] == "lights"]
    assert lights == [1, 2, 4, 8, 16, 32, 64]
    assert len([p for p in scaling["points"] if p["series"] == "resolution"]) >= 2
    assert math.isfinite(scaling["exponent"])
    assert {"resolution", "lights"} <= set(scaling["exponent_by_series"])
    affine = scaling["affine"]
    assert set(affine) == {"constant_ms", "alpha_ns_per_pixel", "beta_ns_per_pixel_light", "alpha_in_lights"}
    sizes = results["memory"]["sizes"]
    assert len(sizes) >= 2
    for row in sizes:
        assert _positive(row["baseline_mb"]) and row["peak_kb"] >= row["before_shade_kb"]
        # the process holds the G-buffer (24 bytes per pixel) while it shades
        assert row["peak_kb"] - row["baseline_kb"] > 0


def _timed(entry) -> bool:
    return _positive(entry["median_s"]) and len(entry["times_s"]) >= 1 and all(map(_positive, entry["times_s"]))


def _mesa_ran(section: dict) -> bool:
    """Whether the llvmpipe peer ran in ``section``; where it did not, a note says why (and Mesa is optional)."""
    if "llvmpipe" in section["times"]:
        return True
    assert not os.environ.get("PHONGLAB_REQUIRE_MESA"), "PHONGLAB_REQUIRE_MESA is set but llvmpipe did not run"
    assert any(note.startswith("llvmpipe skipped") for note in section["notes"])
    return False


def test_frame_section_and_the_rasterising_peer(bench):
    _, results = bench
    frame = results["frame"]
    assert _timed(frame["times"]["phonglab"])
    if not _mesa_ran(frame):
        pytest.skip("OSMesa is not available")
    assert "llvmpipe" in frame["llvmpipe"]["renderer"] and _timed(frame["times"]["llvmpipe"])
    assert _positive(frame["ratio"]) and _positive(frame["paired_ratio"])
    # llvmpipe rasterising the scene and phonglab tracing it shade the same samples: the same picture except
    # for a few samples on silhouettes, where a facet edge and the exact outline pass a sample differently.
    agreement = frame["agreement"]
    assert agreement["peak"] > 1.0  # the bulb's emission: the picture is lit, not black
    assert agreement["p99_9_abs"] < 1e-4
    assert agreement["fraction_above_1e-4"] < 1e-3
    assert frame["coverage_agreement"]["p99_abs"] == 0.0


def test_processes_start_up_and_sweep_sections(bench):
    _, results = bench
    processes = results["processes"]
    assert _timed(processes["times"]["phonglab"])
    assert {name.rsplit(".", 1)[-1] for name in processes["outputs"]} == {"exr", "png"}
    if _mesa_ran(processes):
        assert _timed(processes["times"]["llvmpipe"]) and _positive(processes["ratio"])
        assert processes["peer_outputs"] == processes["outputs"]  # the same two files, default.exr and .png
    start_up = results["start_up"]
    assert _timed(start_up["times"]["version"]) and _timed(start_up["times"]["small_render"])
    sweep = results["sweep"]
    assert sweep["files"] == 12  # data/jobs/shininess_exposure.toml: 4 shininess × 3 exposures
    assert _timed(sweep["times"]["reuse"])
    if "no_reuse" in sweep["times"]:
        assert _timed(sweep["times"]["no_reuse"]) and _positive(sweep["speedup"])
    else:
        assert any("--no-reuse" in note for note in sweep["notes"])


def test_kernel_section(bench):
    _, results = bench
    kernel = results["kernel"]
    if kernel.get("skipped"):
        pytest.skip(kernel["skipped"])
    implementations = kernel["implementations"]
    assert _timed(implementations["phonglab"])
    if "glsl_specialised" not in implementations:
        assert not os.environ.get("PHONGLAB_REQUIRE_MESA")
        pytest.skip("OSMesa is not available")
    # the shader specialised for the lights evaluates the same model: the same picture to float32 rounding
    assert implementations["glsl_specialised"]["difference_to_phonglab"] < 1e-4
    assert _positive(kernel["ratio"])


def test_batch_section(bench):
    _, results = bench
    batch = results["batch"]
    if batch.get("skipped"):
        pytest.skip(batch["skipped"])
    assert _positive(batch["speedup_2_over_1"])
    for run in batch["runs"].values():
        assert run["jobs"] > 0 and _positive(run["jobs_per_s"])


def test_table_and_plot(bench):
    out, results = bench
    table = (out / "bench.md").read_text(encoding="utf-8")
    for heading in ("## Issue 12 targets", "### Frame", "### Processes", "### Start-up", "### Sweep", "## Shading",
                    "## Spectral", "## Scaling", "## Peak memory", "## Batch", "## Shading kernel targets"):
        assert heading in table
    if results["plot"] is None:
        assert "matplotlib" in results["plot_skipped"]
    else:
        assert (out / results["plot"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_tables_from_an_earlier_run(bench, tmp_path):
    out, _ = bench
    done = subprocess.run([sys.executable, str(SCRIPT), "--tables-from", str(out / "bench.json"), "--out",
                           str(tmp_path)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-4000:]
    assert (tmp_path / "bench.md").read_text(encoding="utf-8") == (out / "bench.md").read_text(encoding="utf-8")

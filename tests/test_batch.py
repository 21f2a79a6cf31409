"""Tests for phonglab.batch.jobs: jobs files, sweeps, names, workers, resume after SIGKILL, manifest, Dask.

Every render is tiny (the default scene at 32×24 or 40×30 pixels, one sample per pixel) so the module stays
fast on two cores.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from phonglab.batch import jobs as batch
from phonglab.batch.jobs import JobsError, load_jobs, run
from phonglab.io.exr import read_exr
from phonglab.io.png import read_png

TINY = {"render": {"width": 32, "height": 24, "samples": 1}}
SWEEP = {
    "scenes": ["default"],
    "name": "{scene}-s{materials.teapot.shininess}-ev{output.exposure}",
    "set": TINY,
    "grid": {"materials.teapot.shininess": [4, 16, 64, 128], "output.exposure": [-1, 1]},
}
NAMES = sorted(f"default-s{s}-ev{e}" for s in (4, 16, 64, 128) for e in (-1, 1))


def _outputs(folder: Path) -> dict[str, bytes]:
    """Every EXR and PNG in ``folder``, file name → bytes."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.suffix in (".exr", ".png")}


def _manifest(folder: Path) -> list[dict]:
    lines = (folder / batch.MANIFEST_NAME).read_text(encoding="utf-8").splitlines()
    return [json.loads(line) for line in lines]  # every line must be a complete record


def _job_records(folder: Path) -> list[dict]:
    return [r for r in _manifest(folder) if r["record"] == "job"]


def _assert_consistent(folder: Path, names) -> None:
    """Every job's latest record is ok and its hashes are those of the files; no temporary files."""
    latest = {r["name"]: r for r in _job_records(folder)}
    assert sorted(latest) == sorted(names)
    for name, record in latest.items():
        assert record["status"] == "ok", record
        for kind in ("exr", "png"):
            entry = record["outputs"][kind]
            data = (folder / f"{name}.{kind}").read_bytes()
            assert entry == {"file": f"{name}.{kind}", "sha256": hashlib.sha256(data).hexdigest(),
                             "bytes": len(data)}
    assert not [p.name for p in folder.iterdir() if p.name.startswith(".")]


def _write_toml(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


SWEEP_TOML = """
scenes = ["default"]
name = "{scene}-s{materials.teapot.shininess}-ev{output.exposure}"
[set]
render.width = 32
render.height = 24
render.samples = 1
[grid]
materials.teapot.shininess = [4, 16, 64, 128]
output.exposure = [-1, 1]
"""


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[str, bytes]:
    """The sweep rendered uninterrupted in this process.

    A subprocess renders one job first so that numba's on-disk cache of the shading kernel exists before
    this process or any worker needs it: a freshly compiled ``_shade_kernel`` and one loaded from the cache
    differ in the last bits of some pixels (seen with numba 0.68), so processes must agree on which one
    they run for their bytes to agree. That is a shading-kernel property, not the batch's."""
    warm = tmp_path_factory.mktemp("warm")
    subprocess.run([sys.executable, "-c", "import sys; from phonglab.batch.jobs import main; "
                    "sys.exit(main(sys.argv[1:]))", str(_write_toml(warm / "jobs.toml", SWEEP_TOML.replace(
                        "[4, 16, 64, 128]", "[4]").replace("[-1, 1]", "[0]"))), "-o", str(warm / "out"),
                    "--workers", "0", "-q"], check=True, timeout=120)
    outdir = tmp_path_factory.mktemp("reference")
    result = run(SWEEP, outdir, workers=0)
    assert result.exit_code == 0
    outputs = _outputs(outdir)
    assert sorted(outputs) == sorted(f"{n}.{k}" for n in NAMES for k in ("exr", "png"))
    return outputs


# ---------------------------------------------------------------------------------------------------------
# Jobs files


class TestJobs:
    def test_grid_is_every_combination_first_key_slowest(self):
        jobs = load_jobs(SWEEP)
        assert [(j.sweep["materials.teapot.shininess"], j.sweep["output.exposure"]) for j in jobs] == [
            (s, e) for s in (4, 16, 64, 128) for e in (-1, 1)]
        assert [j.index for j in jobs] == list(range(8))
        assert all(j.doc["render"]["width"] == 32 and j.doc["output"]["name"] == j.name for j in jobs)
        assert jobs[5].doc["materials"]["teapot"]["shininess"] == 64
        assert jobs[5].doc["materials"]["teapot"]["preset"] == "white plastic"  # the rest of the table kept

    def test_zip_pairs_values_and_combines_with_grid(self):
        doc = {"scenes": ["default"], "set": TINY, "name": "z-{index}",
               "grid": {"output.exposure": [0, 1]},
               "zip": {"camera.position": [[0, 4, 9], [3, 4, 8], [-3, 4, 8]], "lights[0].diffuse": [
                   [1, 1, 1], [2, 2, 2], [3, 3, 3]]}}
        jobs = load_jobs(doc)
        assert len(jobs) == 6
        assert [j.name for j in jobs] == [f"z-{i}" for i in range(6)]
        assert [(j.doc["camera"]["position"], j.doc["lights"][0]["diffuse"][0], j.doc["output"]["exposure"])
                for j in jobs[:3]] == [([0, 4, 9], 1, 0), ([3, 4, 8], 2, 0), ([-3, 4, 8], 3, 0)]

    def test_toml_dotted_quoted_and_indexed_keys(self, tmp_path):
        path = _write_toml(tmp_path / "jobs.toml", """
scenes = ["default"]
name = "k-{lights[0].diffuse}-{camera.position[1]}"
[set]
"render.width" = 32
render.height = 24
[grid]
"lights[0].diffuse" = [[1, 2, 3]]
"camera.position[1]" = [2.5, 3]
""")
        jobs = load_jobs(path)
        assert [j.name for j in jobs] == ["k-1_2_3-2.5", "k-1_2_3-3"]
        assert jobs[0].doc["camera"]["position"] == [0.0, 2.5, 9.5]

    def test_per_job_entries(self, tmp_path):
        scene = _write_toml(tmp_path / "scenes" / "ball.toml", """
[render]
width = 16
height = 12
samples = 1
[camera]
position = [0, 0, 5]
[materials.m]
diffuse = [0.5, 0.5, 0.5]
[[lights]]
type = "directional"
direction = [0, 0, -1]
[[objects]]
type = "sphere"
material = "m"
""")
        doc = {"scenes": ["scenes/ball.toml"], "name": "{scene}-ev{output.exposure}",
               "grid": {"output.exposure": [0, 1]},
               "jobs": [{"scene": "scenes/ball.toml", "name": "wide", "sweep": False,
                         "set": {"camera.fov": 80}},
                        {"scene": "default", "set": TINY, "name": "lamp-{index}"}]}
        jobs = load_jobs(doc, base_folder=tmp_path)
        assert [j.name for j in jobs] == ["ball-ev0", "ball-ev1", "wide", "lamp-3", "lamp-4"]
        assert jobs[2].doc["camera"]["fov"] == 80 and "exposure" not in jobs[2].doc.get("output", {})
        assert jobs[0].folder == str(scene.parent.resolve()) and jobs[3].folder is None
        assert jobs[2].overrides == {"camera.fov": 80}

    def test_ids_depend_on_the_scene_not_the_order(self):
        a = {j.name: j.id for j in load_jobs(SWEEP)}
        flipped = dict(SWEEP, grid={"output.exposure": [1, -1], "materials.teapot.shininess": [128, 64, 16, 4]})
        b = {j.name: j.id for j in load_jobs(flipped)}
        assert a == b and len(set(a.values())) == 8
        changed = dict(SWEEP, set={"render": {"width": 33, "height": 24, "samples": 1}})
        assert not set(a.values()) & {j.id for j in load_jobs(changed)}


class TestNames:
    @pytest.mark.parametrize("value, text", [
        (4, "4"), (4.0, "4"), (-1, "-1"), (0.5, "0.5"), (True, "true"), ([0, 4.2, -9.5], "0_4.2_-9.5"),
        ("red plastic", "red_plastic"), ("../../etc", "____etc"), ("a/b\\c", "a_b_c"), (1e20, "1e_20"),
        (1e-5, "1e-05"), (1.5e300, "1.5e_300"),
    ])
    def test_sanitise(self, value, text):
        assert batch.sanitise(value) == text
        assert "/" not in text and ".." not in text

    def test_parse_and_format_keys(self):
        assert batch.parse_key("lights[0].diffuse") == ("lights", 0, "diffuse")
        assert batch.parse_key("camera.position[1]") == ("camera", "position", 1)
        assert batch.format_key(("objects", 2, "radius")) == "objects[2].radius"
        for bad in ("", "a..b", "a.b()", "__import__('os')", "a[b]", "[0]", "a.b!r", "a b"):
            with pytest.raises(ValueError):
                batch.parse_key(bad)

    def test_string_values_are_sanitised_into_names(self):
        doc = {"scenes": ["default"], "set": TINY, "name": "{scene}-{render.model}",
               "grid": {"render.model": ["slides", "opengl"]}}
        assert [j.name for j in load_jobs(doc)] == ["default-slides", "default-opengl"]


# ---------------------------------------------------------------------------------------------------------
# Bad input: exit 2, one line naming the file and the key, nothing written


BAD = {
    "unknown-key": ('scenes = ["default"]\nscnes = 1\n', "jobs.toml: scnes: unknown key (did you mean 'scenes'?)"),
    "lacking-key": ('scenes = ["default"]\n[grid]\nmaterials.glod.shininess = [1, 2]\n',
                    "jobs.toml: grid.materials.glod.shininess: the scene 'default' has no materials.glod"),
    "lacking-light": ('scenes = ["default"]\n[grid]\n"lights[7].diffuse" = [[1, 1, 1]]\n',
                      "jobs.toml: grid.lights[7].diffuse: the scene 'default' has no lights[7] (it has 4)"),
    "unknown-leaf": ('scenes = ["default"]\n[set]\nmaterials.teapot.shinyness = 3\n',
                     "materials.teapot.shinyness: unknown key (did you mean 'shininess'?)"),
    "bad-value": ('scenes = ["default"]\n[grid]\nmaterials.teapot.shininess = ["x"]\n',
                  "jobs.toml: job 0 (default-0, scene 'default'): materials.teapot.shininess: expected a number"),
    "empty-sweep": ('scenes = ["default"]\n[grid]\noutput.exposure = []\n',
                    "jobs.toml: grid.output.exposure: empty sweep"),
    "not-a-sweep": ('scenes = ["default"]\n[grid]\noutput.exposure = 1\n',
                    "jobs.toml: grid.output.exposure: expected an array of values"),
    "zip-lengths": ('scenes = ["default"]\n[zip]\noutput.exposure = [1, 2]\nrender.samples = [1]\n',
                    "jobs.toml: zip: zipped sweeps need the same number of values"),
    "collision": ('scenes = ["default"]\nname = "x-{output.exposure}"\n[grid]\noutput.exposure = [1, 1.0]\n',
                  "jobs.toml: name: jobs 0 and 1 would both write 'x-1'"),
    "case-collision": ('scenes = ["default"]\nname = "x-{render.model}"\n[grid]\n'
                       'render.model = ["slides", "opengl"]\n[[jobs]]\nscene = "default"\nname = "X-slides"\n'
                       'sweep = false\n', "jobs.toml: jobs[0].name: jobs 0 and 2 would both write 'X-slides'"),
    "missing-scene": ('scenes = ["nowhere.toml"]\n', "jobs.toml: scenes[0]: no such scene file 'nowhere.toml'"),
    "missing-entry-scene": ('[[jobs]]\nname = "a"\n', "jobs.toml: jobs[0].scene: required key is missing"),
    "parent-dir": ('scenes = ["default"]\nname = "../up-{index}"\n', "jobs.toml: name: the name template "
                   "'../up-{index}' would leave OUTDIR"),
    "absolute": ('scenes = ["default"]\nname = "/tmp/abs-{index}"\n', "would leave OUTDIR"),
    "separator": ('scenes = ["default"]\nname = "sub/dir-{index}"\n', "would leave OUTDIR"),
    "backslash": ('scenes = ["default"]\nname = "sub\\\\dir-{index}"\n', "would leave OUTDIR"),
    "space": ('scenes = ["default"]\nname = "a b{index}"\n', "jobs.toml: name: the name template 'a b{index}' has"),
    "leading-dash": ('scenes = ["default"]\nname = "{output.exposure}"\n[grid]\noutput.exposure = [-1]\n',
                     "jobs.toml: name: job 0 would be named '-1'"),
    "attribute-access": ('scenes = ["default"]\nname = "{materials.teapot.shininess.real}"\n',
                         "jobs.toml: name: {materials.teapot.shininess.real}: job 0 (scene 'default') has no "
                         "such key"),
    "format-spec": ('scenes = ["default"]\nname = "{index!r}"\n', "jobs.toml: name: not a dotted key"),
    "braces": ('scenes = ["default"]\nname = "a{index"\n', "jobs.toml: name: unbalanced '{'"),
    "output-name": ('scenes = ["default"]\n[set]\noutput.name = "x"\n', "jobs.toml: set.output.name: output.name "
                    "is set by the name template"),
    "no-jobs": ('name = "x"\n', "jobs.toml: no jobs"),
    "toml-syntax": ('scenes = [\n', "jobs.toml: TOML syntax error"),
    "grid-and-zip": ('scenes = ["default"]\n[grid]\noutput.exposure = [1]\n[zip]\noutput.exposure = [2]\n',
                     "jobs.toml: zip.output.exposure: also swept in [grid]"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_jobs_file_exits_2_with_one_line(case, tmp_path, capsys):
    text, message = BAD[case]
    jobs = _write_toml(tmp_path / "jobs.toml", text)
    outdir = tmp_path / "out"
    assert batch.main([str(jobs), "-o", str(outdir), "--workers", "0"]) == batch.EXIT_BAD_JOBS
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("phonglab: error: ")
    assert message in err
    assert not outdir.exists()


def test_bad_scene_file_names_the_scene(tmp_path, capsys):
    _write_toml(tmp_path / "broken.toml", '[camera]\nposition = [0, 0]\n')
    jobs = _write_toml(tmp_path / "jobs.toml", 'scenes = ["broken.toml"]\n')
    assert batch.main([str(jobs), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "jobs.toml: scenes[0]: broken.toml: camera.position: expected an array of 3 numbers" in err


def test_missing_jobs_file(tmp_path, capsys):
    assert batch.main([str(tmp_path / "none.toml")]) == 2
    assert "none.toml: no such jobs file" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------------------
# Running, workers, bytes


def test_outputs_are_the_renders_with_provenance(reference):
    rgb, header, _ = read_exr_bytes(reference["default-s16-ev1.exr"])
    assert rgb.shape == (24, 32, 3)
    assert header["scene"] == "default.toml" and header["phonglab_version"] == batch.__version__
    assert not any("time" in key.lower() or "date" in key.lower() for key in header if key not in
                   ("lineOrder",))
    jobs = {j.name: j for j in load_jobs(SWEEP)}
    assert header["scene_sha256"] == jobs["default-s16-ev1"].scene_sha256
    # exposure changes the PNG's pixels only; the shininess changes the EXR's
    assert (read_exr_bytes(reference["default-s16-ev-1.exr"])[0] == rgb).all()
    assert not (read_exr_bytes(reference["default-s64-ev1.exr"])[0] == rgb).all()
    assert reference["default-s16-ev1.png"] != reference["default-s16-ev-1.png"]


def read_exr_bytes(data: bytes):
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "x.exr"
        path.write_bytes(data)
        return read_exr(path)


def test_one_and_two_workers_give_identical_bytes(reference, tmp_path):
    for workers in (1, 2):
        outdir = tmp_path / f"w{workers}"
        result = run(SWEEP, outdir, workers=workers, recycle_after=3)
        assert result.exit_code == 0 and set(result.actions.values()) == {"run"}
        assert _outputs(outdir) == reference
        _assert_consistent(outdir, NAMES)
    pids = {r["worker"]["pid"] for r in _job_records(tmp_path / "w1")}
    assert len(pids) == 3 and os.getpid() not in pids  # 8 jobs, a fresh process after every 3


def test_failing_job_is_recorded_and_the_others_finish(tmp_path, capsys):
    doc = dict(SWEEP, jobs=[{"scene": "default", "name": "overflow", "sweep": False,
                             "set": {**{f"render.{k}": v for k, v in TINY["render"].items()},
                                     "materials.bulb.emission": [1e39, 0, 0]}}])
    outdir = tmp_path / "out"
    result = run(doc, outdir, workers=2)
    assert result.exit_code == 1 and [j.name for j in result.failed] == ["overflow"]
    record = result.records["overflow"]
    assert record["status"] == "failed" and record["outputs"] is None
    assert "NaN or infinite" in record["error"] and "Traceback" in record["traceback"]
    assert not (outdir / "overflow.exr").exists() and not (outdir / "overflow.png").exists()
    _assert_consistent_subset(outdir, NAMES)
    # a plain rerun leaves the failure alone; --retry-failed reruns only it
    again = run(doc, outdir, workers=0)
    assert again.actions["overflow"] == "failed" and again.exit_code == 1
    before = len(_job_records(outdir))
    assert batch.main([_jobs_file(tmp_path, doc), "-o", str(outdir), "--workers", "0", "--retry-failed"]) == 1
    records = _job_records(outdir)
    assert [r["name"] for r in records[before:]] == ["overflow"]
    err = capsys.readouterr().err
    assert "overflow failed: ValueError: rgb has" in err and "1 failed" in err


def _assert_consistent_subset(outdir: Path, names) -> None:
    latest = {r["name"]: r for r in _job_records(outdir) if r["status"] == "ok"}
    assert sorted(latest) == sorted(names)
    for name in names:
        for kind in ("exr", "png"):
            data = (outdir / f"{name}.{kind}").read_bytes()
            assert latest[name]["outputs"][kind]["sha256"] == hashlib.sha256(data).hexdigest()


def _jobs_file(folder: Path, doc: dict) -> str:
    """Write ``doc`` as a TOML jobs file (only the shapes these tests use)."""
    lines = []

    def value(v):
        return json.dumps(v)

    for key in ("scenes", "name"):
        if key in doc:
            lines.append(f"{key} = {value(doc[key])}")
    for section in ("set", "grid", "zip"):
        if section in doc:
            lines.append(f"[{section}]")
            lines += [f"{value(k)} = {value(v)}" for k, v in batch._flatten(doc[section])]
    for entry in doc.get("jobs", []):
        lines.append("[[jobs]]")
        lines += [f"{k} = {value(v)}" for k, v in entry.items() if k != "set"]
        if "set" in entry:
            lines.append("set = {" + ", ".join(f"{value(k)} = {value(v)}" for k, v in entry["set"].items()) + "}")
    path = folder / "jobs.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return str(path)


# ---------------------------------------------------------------------------------------------------------
# Resume


def test_resume_skips_verified_outputs_and_redoes_the_rest(reference, tmp_path):
    outdir = tmp_path / "out"
    run(SWEEP, outdir, workers=0)
    first = len(_job_records(outdir))
    truncated, foreign, missing, tampered = (outdir / f"{n}" for n in (
        "default-s4-ev-1.exr", "default-s16-ev1.png", "default-s64-ev-1.exr", "default-s128-ev1.png"))
    truncated.write_bytes(truncated.read_bytes()[:100])            # a partial file
    foreign.write_bytes(reference["default-s4-ev1.png"])           # a valid PNG, but not this job's
    missing.unlink()
    tampered.write_bytes(tampered.read_bytes() + b"\0")            # readable header, wrong hash
    stale = outdir / ".default-s4-ev-1.exr.tmp-abc123"             # what a crash mid-write leaves
    stale.write_bytes(b"partial")
    result = run(SWEEP, outdir, workers=0)
    rerun = sorted(r["name"] for r in _job_records(outdir)[first:])
    assert rerun == ["default-s128-ev1", "default-s16-ev1", "default-s4-ev-1", "default-s64-ev-1"]
    assert sum(a == "done" for a in result.actions.values()) == 4
    assert _outputs(outdir) == reference
    _assert_consistent(outdir, NAMES)
    # everything verified: nothing runs, the manifest is unchanged
    size = (outdir / batch.MANIFEST_NAME).stat().st_size
    assert set(run(SWEEP, outdir, workers=0).actions.values()) == {"done"}
    assert (outdir / batch.MANIFEST_NAME).stat().st_size == size


def test_foreign_file_without_a_record_is_replaced(reference, tmp_path):
    outdir = tmp_path / "out"
    outdir.mkdir()
    (outdir / "default-s4-ev1.exr").write_bytes(reference["default-s64-ev1.exr"])
    assert run(SWEEP, outdir, workers=0).actions["default-s4-ev1"] == "run"
    assert _outputs(outdir) == reference


def test_partial_manifest_line_is_repaired(reference, tmp_path):
    outdir = tmp_path / "out"
    run(dict(SWEEP, grid={"materials.teapot.shininess": [4], "output.exposure": [-1, 1]}), outdir, workers=0)
    with open(outdir / batch.MANIFEST_NAME, "ab") as stream:
        stream.write(b'{"record": "job", "name": "default-s16-ev-1", "sta')  # cut short by a crash
    run(SWEEP, outdir, workers=0)
    _assert_consistent(outdir, NAMES)
    assert _outputs(outdir) == reference


def test_overwrite_renders_everything_again(reference, tmp_path):
    outdir = tmp_path / "out"
    run(SWEEP, outdir, workers=0)
    result = run(SWEEP, outdir, workers=0, overwrite=True)
    assert set(result.actions.values()) == {"run"} and len(_job_records(outdir)) == 16
    assert _outputs(outdir) == reference


def test_dry_run_lists_jobs_and_writes_nothing(tmp_path, capsys):
    jobs = _write_toml(tmp_path / "jobs.toml", SWEEP_TOML)
    outdir = tmp_path / "out"
    assert batch.main([str(jobs), "-o", str(outdir), "--dry-run"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 9 and out[-1] == "8 jobs: 8 run"
    assert out[0].split()[:2] == ["run", "default-s4-ev-1"] and "materials.teapot.shininess=4" in out[0]
    assert not outdir.exists()


def test_sigkill_at_several_points_then_resume(reference, tmp_path):
    """Kill the whole batch (parent and workers) with SIGKILL after 0, 2 and 5 finished jobs; each rerun
    resumes; the final outputs are the uninterrupted run's bytes and the manifest is consistent."""
    jobs = _write_toml(tmp_path / "jobs.toml", SWEEP_TOML)
    outdir = tmp_path / "out"
    command = [sys.executable, "-c", "import sys; from phonglab.batch.jobs import main; sys.exit(main(sys.argv[1:]))",
               str(jobs), "-o", str(outdir), "--workers", "2", "-q"]
    done_before = set()
    for kill_after in (0, 2, 5):
        process = subprocess.Popen(command, start_new_session=True, stderr=subprocess.PIPE)
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and process.poll() is None:
                records = _lines(outdir)
                if any(r.get("record") == "run" for r in records[-len(records):]) and \
                        sum(r.get("record") == "job" for r in records) >= len(done_before) + kill_after:
                    break
                time.sleep(0.002)
        finally:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
            process.stderr.close()
        assert process.returncode == -signal.SIGKILL, "the batch finished before it could be killed"
        ok = {r["name"] for r in _lines(outdir) if r.get("record") == "job" and r.get("status") == "ok"}
        assert done_before <= ok
        done_before = ok
    assert len(done_before) < len(NAMES)
    finished = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert finished.returncode == 0, finished.stderr
    assert _outputs(outdir) == reference
    _assert_consistent(outdir, NAMES)
    last_run = max(i for i, r in enumerate(_manifest(outdir)) if r["record"] == "run")
    rendered_last = {r["name"] for r in _manifest(outdir)[last_run:] if r["record"] == "job"}
    assert not rendered_last & done_before  # what was recorded done was not rendered again


def _lines(outdir: Path) -> list[dict]:
    """The manifest's complete records (a killed run may leave a partial last line)."""
    try:
        data = (outdir / batch.MANIFEST_NAME).read_bytes()
    except FileNotFoundError:
        return []
    records = []
    for line in data.split(b"\n"):
        try:
            records.append(json.loads(line))
        except ValueError:
            pass
    return records


# ---------------------------------------------------------------------------------------------------------
# Dask


def _dask_run(tmp_path: Path, processes: bool, workers: int) -> Path:
    distributed = pytest.importorskip("distributed")
    outdir = tmp_path / f"dask-{processes}"
    with distributed.LocalCluster(processes=processes, n_workers=workers, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        result = run(SWEEP, outdir, scheduler=cluster.scheduler_address)
    assert result.exit_code == 0
    return outdir


@pytest.mark.parametrize("processes, workers", [(False, 1), (True, 2)])
def test_dask_renders_the_same_bytes_and_manifest(reference, tmp_path, processes, workers):
    outdir = _dask_run(tmp_path, processes, workers)
    assert _outputs(outdir) == reference
    _assert_consistent(outdir, NAMES)
    local = tmp_path / "local"
    run(SWEEP, local, workers=0)
    strip = ("timings", "worker", "finished")
    view = lambda folder: sorted(({k: v for k, v in r.items() if k not in strip} for r in _job_records(folder)),
                                 key=lambda r: r["index"])
    assert view(outdir) == view(local)
    if processes:
        assert {r["worker"]["pid"] for r in _job_records(outdir)} - {os.getpid()}
    # resuming a cluster run locally finds everything done
    assert set(run(SWEEP, outdir, workers=0).actions.values()) == {"done"}


# ---------------------------------------------------------------------------------------------------------
# Command line and progress


def test_add_command_wires_a_subparser(tmp_path):
    parser = argparse.ArgumentParser(prog="phonglab")
    batch.add_command(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["batch", "jobs.toml", "-o", str(tmp_path), "--workers", "3", "--retry-failed"])
    assert args.func is batch.run_command and args.workers == 3 and args.retry_failed and not args.overwrite
    with pytest.raises(SystemExit):
        parser.parse_args(["batch", "jobs.toml", "--retry-failed", "--overwrite"])


def test_negative_workers_is_bad_input(tmp_path, capsys):
    jobs = _write_toml(tmp_path / "jobs.toml", SWEEP_TOML)
    assert batch.main([str(jobs), "-o", str(tmp_path / "o"), "--workers", "-1"]) == 2
    assert "--workers must be >= 0" in capsys.readouterr().err


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_plain_lines_and_terminal_bar():
    record = {"name": "a", "status": "ok", "error": None, "timings": {"wall": 1.0}}
    plain = io.StringIO()
    progress = batch._Progress(plain, quiet=False)
    progress(1, 4, record)
    progress(2, 4, dict(record, name="b", status="failed", error="ValueError: x"))
    lines = plain.getvalue().splitlines()
    assert lines[0].startswith("phonglab: [1/4] a ok (1.0 s, ETA ") and "\r" not in plain.getvalue()
    assert lines[1].startswith("phonglab: [2/4] b failed: ValueError: x")
    terminal = _Terminal()
    bar = batch._Progress(terminal, quiet=False)
    bar(1, 2, record)
    bar(2, 2, record)
    text = terminal.getvalue()
    assert text.startswith("\r") and "[###############...............] 1/2 jobs" in text and "ETA " in text
    assert text.endswith("\n")
    quiet = io.StringIO()
    batch._Progress(quiet, quiet=True)(1, 1, record)
    assert quiet.getvalue() == ""


def test_example_jobs_file_is_a_twelve_job_sweep():
    path = Path(batch.__file__).parents[1] / "data" / "jobs" / "shininess_exposure.toml"
    jobs = load_jobs(path)
    assert len(jobs) == 12 and len({j.name for j in jobs}) == 12
    assert {j.sweep["materials.teapot.shininess"] for j in jobs} == {4, 16, 64, 128}
    assert {j.sweep["output.exposure"] for j in jobs} == {-1, 0, 1}
    assert jobs[0].name == "teapot-s4-ev-1"


def test_png_outputs_are_readable(reference, tmp_path):
    path = tmp_path / "x.png"
    path.write_bytes(reference["default-s4-ev1.png"])
    image, text, srgb = read_png(path)
    assert image.shape == (24, 32, 3) and srgb and text["exposure_ev"] == "1"


class _KillsItsWorker:
    """Unpickling this in a worker process ends that process at once, as a crash would."""

    def __reduce__(self):
        return (os._exit, (3,))


def _crash_scenario(outdir: str) -> None:
    """Run the sweep plus a job that kills its worker; print the failed names and the error."""
    jobs = load_jobs(SWEEP)
    bomb = batch.Job(len(jobs), "crash", "default", dict(jobs[0].doc, bomb=_KillsItsWorker()), None,
                     "default.toml", {}, {}, False, "0" * 64)
    result = run([bomb, *jobs], outdir, workers=2)
    print(json.dumps({"failed": [j.name for j in result.failed], "error": result.records["crash"]["error"]}))


def test_a_job_that_kills_its_worker_is_recorded_and_the_others_finish(reference, tmp_path):
    # In a subprocess with a time limit, so that a pool that failed to notice its dead worker fails the
    # test instead of hanging the suite.
    driver = (f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import test_batch; "
              f"test_batch._crash_scenario({str(tmp_path / 'out')!r})")
    finished = subprocess.run([sys.executable, "-c", driver], capture_output=True, text=True, timeout=90)
    assert finished.returncode == 0, finished.stderr
    outcome = json.loads(finished.stdout.splitlines()[-1])
    assert outcome["failed"] == ["crash"] and "worker process died" in outcome["error"]
    assert _outputs(tmp_path / "out") == reference

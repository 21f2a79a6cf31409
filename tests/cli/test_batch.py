"""``phonglab batch``: options, bad input (exit 2, one line naming the file and the key, nothing written),
the dry-run plan, failures and their exit code."""

from __future__ import annotations

import argparse

import pytest

from helpers.batch_sweep import OVERFLOW, SWEEP, SWEEP_TOML, TINY, job_records, jobs_file, write_toml
from phonglab.cli import batch
from phonglab.cli.exit_codes import ExitCode
from phonglab.cli.main import main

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
                    "jobs.toml: grid.output.exposure: expected an array of values to sweep over, got 1"),
    "zip-lengths": ('scenes = ["default"]\n[zip]\noutput.exposure = [1, 2]\nrender.samples = [1]\n',
                    "jobs.toml: zip: zipped sweeps need the same number of values"),
    "collision": ('scenes = ["default"]\nname = "x-{output.exposure}"\n[grid]\noutput.exposure = [1, 1.0]\n',
                  "jobs.toml: name: jobs 0 and 1 would both write 'x-1'"),
    "case-collision": ('scenes = ["default"]\nname = "x-{render.model}"\n[grid]\n'
                       'render.model = ["slides", "opengl"]\n[[jobs]]\nscene = "default"\nname = "X-slides"\n'
                       'sweep = false\n', "jobs.toml: jobs[0].name: jobs 0 and 2 would both write 'X-slides'"),
    "missing-scene": ('scenes = ["nowhere.toml"]\n', "jobs.toml: scenes[0]: "),
    "missing-entry-scene": ('[[jobs]]\nname = "a"\n', "jobs.toml: jobs[0].scene: required key is missing"),
    "parent-dir": ('scenes = ["default"]\nname = "../up-{index}"\n', "jobs.toml: name: the name template "
                   "would leave OUTDIR (no '/', '\\' or '..'), got '../up-{index}'"),
    "absolute": ('scenes = ["default"]\nname = "/tmp/abs-{index}"\n', "would leave OUTDIR"),
    "separator": ('scenes = ["default"]\nname = "sub/dir-{index}"\n', "would leave OUTDIR"),
    "backslash": ('scenes = ["default"]\nname = "sub\\\\dir-{index}"\n', "would leave OUTDIR"),
    "space": ('scenes = ["default"]\nname = "a b{index}"\n', "jobs.toml: name: the name template has ' '"),
    "leading-dash": ('scenes = ["default"]\nname = "{output.exposure}"\n[grid]\noutput.exposure = [-1]\n',
                     "jobs.toml: name: job 0 would be named '-1'"),
    "attribute-access": ('scenes = ["default"]\nname = "{materials.teapot.shininess.real}"\n',
                         "jobs.toml: name: {materials.teapot.shininess.real}: job 0 (scene 'default') has no "
                         "such key"),
    "format-spec": ('scenes = ["default"]\nname = "{index!r}"\n', "jobs.toml: name: not a dotted key"),
    "braces": ('scenes = ["default"]\nname = "a{index"\n', "jobs.toml: name: unbalanced '{' in the name template, "
               "got 'a{index'"),
    "output-name": ('scenes = ["default"]\n[set]\noutput.name = "x"\n', "jobs.toml: set.output.name: output.name "
                    "is set by the name template"),
    "no-jobs": ('name = "x"\n', "jobs.toml: no jobs"),
    "toml-syntax": ('scenes = [\n', "jobs.toml: TOML syntax error"),
    "grid-and-zip": ('scenes = ["default"]\n[grid]\noutput.exposure = [1]\n[zip]\noutput.exposure = [2]\n',
                     "jobs.toml: zip.output.exposure: also swept in [grid]"),
    "gl-limit": ('scenes = ["default"]\n[set]\nrender.model = "opengl"\nrender.width = 32\nrender.height = 24\n'
                 '[grid]\nmaterials.teapot.shininess = [64, 200]\n',
                 "jobs.toml: job 1 (default-1, scene 'default'): materials.teapot.shininess: "),
}


def _batch(*args: str) -> int:
    return main(["batch", *args])


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_jobs_file_exits_2_with_one_line(case, tmp_path, capsys):
    text, message = BAD[case]
    jobs = write_toml(tmp_path / "jobs.toml", text)
    outdir = tmp_path / "out"
    assert _batch(str(jobs), "-o", str(outdir), "--workers", "0") == ExitCode.BAD_INPUT == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("phonglab: error: ")
    assert message in err
    assert not outdir.exists()


def test_gl_limit_violation_in_a_sweep_is_refused_at_load(tmp_path, capsys):
    """Under OpenGL (whose preset has gl_limits) a shininess above 128 is GL_INVALID_VALUE: the jobs file
    is refused before the first job renders, not recorded as a failure half-way through."""
    text = BAD["gl-limit"][0]
    outdir = tmp_path / "out"
    assert _batch(str(write_toml(tmp_path / "jobs.toml", text)), "-o", str(outdir), "--workers", "0") == 2
    err = capsys.readouterr().err
    assert "128" in err and "200" in err
    assert not outdir.exists()


def test_bad_scene_file_names_the_scene(tmp_path, capsys):
    write_toml(tmp_path / "broken.toml", '[camera]\nposition = [0, 0]\n')
    jobs = write_toml(tmp_path / "jobs.toml", 'scenes = ["broken.toml"]\n')
    assert _batch(str(jobs), "-o", str(tmp_path / "out")) == 2
    err = capsys.readouterr().err
    assert "jobs.toml: scenes[0]: broken.toml: camera.position: expected an array of 3 numbers" in err


def test_missing_scene_file_names_the_jobs_file_and_the_path(tmp_path, capsys):
    jobs = write_toml(tmp_path / "jobs.toml", 'scenes = ["nowhere.toml"]\n')
    assert _batch(str(jobs), "-o", str(tmp_path / "out")) == 2
    err = capsys.readouterr().err
    assert err.startswith("phonglab: error: jobs.toml: scenes[0]: ") and "nowhere.toml: no such scene file" in err


def test_missing_jobs_file(tmp_path, capsys):
    assert _batch(str(tmp_path / "none.toml")) == 2
    assert "none.toml: no such jobs file" in capsys.readouterr().err


def test_dry_run_lists_jobs_and_writes_nothing(tmp_path, capsys):
    jobs = write_toml(tmp_path / "jobs.toml", SWEEP_TOML)
    outdir = tmp_path / "out"
    assert _batch(str(jobs), "-o", str(outdir), "--dry-run") == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 9 and out[-1] == "8 jobs: 8 run"
    assert out[0].split()[:3] == ["run", "default-s4-ev-1", "default"]
    assert "materials.teapot.shininess=4" in out[0] and "render.width=32" in out[0]


def test_failed_job_exits_1_and_retry_failed_renders_only_it(tmp_path, capsys):
    doc = {"scenes": ["default"], "set": TINY, "name": "ok-{index}", "jobs": [OVERFLOW]}
    jobs, outdir = str(jobs_file(tmp_path, doc)), tmp_path / "out"
    assert _batch(jobs, "-o", str(outdir), "--workers", "0") == ExitCode.FAILURE == 1
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("phonglab: [1/2] ok-0 ok (") and "ETA " in err[0]
    assert err[1].startswith("phonglab: [2/2] overflow failed: SceneError: ") and "GiB of memory" in err[1]
    assert err[2].startswith(f"phonglab: 2 jobs in {outdir}: 1 rendered, 0 skipped, 1 failed (")
    before = len(job_records(outdir))
    assert _batch(jobs, "-o", str(outdir), "--workers", "0", "--retry-failed", "-q") == 1
    assert [r["name"] for r in job_records(outdir)[before:]] == ["overflow"]
    assert capsys.readouterr().err == ""


def test_add_command_wires_a_subparser(tmp_path):
    parser = argparse.ArgumentParser(prog="phonglab")
    batch.add_command(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["batch", "jobs.toml", "-o", str(tmp_path), "--workers", "3", "--retry-failed"])
    assert args.func is batch.run_command and args.workers == 3 and args.retry_failed and not args.overwrite
    with pytest.raises(SystemExit):
        parser.parse_args(["batch", "jobs.toml", "--retry-failed", "--overwrite"])


@pytest.mark.parametrize(("option", "value", "least"), [("--workers", "-1", 0), ("--threads-per-worker", "0", 1),
                                                        ("--recycle-after", "0", 1)])
def test_option_below_its_least_value_is_bad_input(tmp_path, capsys, option, value, least):
    jobs = write_toml(tmp_path / "jobs.toml", SWEEP_TOML)
    assert _batch(str(jobs), "-o", str(tmp_path / "o"), option, value) == 2
    assert capsys.readouterr().err == f"phonglab: error: {option}: must be >= {least}, got {value}\n"
    assert not (tmp_path / "o").exists()


def test_run_command_returns_the_exit_code_of_the_result(tmp_path):
    args = argparse.Namespace(jobs=jobs_file(tmp_path, dict(SWEEP, grid={"output.exposure": [0]},
                                                            name="{scene}-{index}")),
                              output=tmp_path / "out", workers=0, threads_per_worker=None, recycle_after=1,
                              scheduler=None, dry_run=False, retry_failed=False, overwrite=False, quiet=True,
                              reuse=True)
    assert batch.run_command(args) == ExitCode.OK
    assert [r["name"] for r in job_records(tmp_path / "out")] == ["default-0"]

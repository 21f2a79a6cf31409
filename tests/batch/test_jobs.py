"""phonglab.batch.jobs: jobs files, sweeps, names, and errors that carry the file, key and value."""

from __future__ import annotations

from pathlib import Path

import pytest

import phonglab.errors
from helpers.batch_sweep import SWEEP, TINY, write_toml
from phonglab.batch import JobsError, load_jobs
from phonglab.batch.names import sanitise
from phonglab.errors import NO_VALUE, InputError


class TestLoadJobs:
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
        path = write_toml(tmp_path / "jobs.toml", """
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
        scene = write_toml(tmp_path / "scenes" / "ball.toml", """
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
        assert jobs[0].scene_folder == scene.parent.resolve()
        assert jobs[2].overrides == {"camera.fov": 80}

    def test_ids_depend_on_the_scene_not_the_order(self):
        a = {j.name: j.id for j in load_jobs(SWEEP)}
        flipped = dict(SWEEP, grid={"output.exposure": [1, -1], "materials.teapot.shininess": [128, 64, 16, 4]})
        b = {j.name: j.id for j in load_jobs(flipped)}
        assert a == b and len(set(a.values())) == 8
        changed = dict(SWEEP, set={"render": {"width": 33, "height": 24, "samples": 1}})
        assert not set(a.values()) & {j.id for j in load_jobs(changed)}

    def test_example_jobs_file_is_a_twelve_job_sweep(self):
        path = Path(phonglab.__file__).parent / "data" / "jobs" / "shininess_exposure.toml"
        jobs = load_jobs(path)
        assert len(jobs) == 12 and len({j.name for j in jobs}) == 12
        assert {j.sweep["materials.teapot.shininess"] for j in jobs} == {4, 16, 64, 128}
        assert {j.sweep["output.exposure"] for j in jobs} == {-1, 0, 1}
        assert jobs[0].name == "teapot-s4-ev-1"


class TestNames:
    @pytest.mark.parametrize("value, text", [
        (4, "4"), (4.0, "4"), (-1, "-1"), (0.5, "0.5"), (True, "true"), ([0, 4.2, -9.5], "0_4.2_-9.5"),
        ("red plastic", "red_plastic"), ("../../etc", "____etc"), ("a/b\\c", "a_b_c"), (1e20, "1e_20"),
        (1e-5, "1e-05"), (1.5e300, "1.5e_300"),
    ])
    def test_sanitise(self, value, text):
        assert sanitise(value) == text
        assert "/" not in text and ".." not in text

    def test_sanitise_refuses_a_table(self):
        with pytest.raises(InputError) as info:
            sanitise({"a": 1})
        assert info.value.value == {"a": 1} and info.value.reason == "cannot write a dict in a file name"

    def test_string_values_are_sanitised_into_names(self):
        doc = {"scenes": ["default"], "set": TINY, "name": "{scene}-{render.model}",
               "grid": {"render.model": ["slides", "opengl"]}}
        assert [j.name for j in load_jobs(doc)] == ["default-slides", "default-opengl"]


class TestErrorsAsData:
    """A `JobsError` is THE `phonglab.errors.JobsError`; its source, key and value are attributes."""

    @pytest.mark.parametrize(("text", "key", "value", "reason"), [
        ('scenes = ["default"]\nscnes = 1\n', "scnes", NO_VALUE, "unknown key (did you mean 'scenes'?)"),
        ('scenes = ["default"]\n[grid]\noutput.exposure = 1\n', "grid.output.exposure", 1,
         "expected an array of values to sweep over"),
        ('scenes = ["default"]\naovs = "yes"\n', "aovs", "yes", "expected true or false"),
        ('scenes = "default"\n', "scenes", "default", "expected an array of scene files"),
        ('[[jobs]]\nscene = "default"\nsweep = 1\n', "jobs[0].sweep", 1, "expected true or false"),
        ('scenes = ["default"]\nname = "a b{index}"\n', "name", "a b{index}",
         "the name template has ' ': use letters, digits, '.', '_', '-' and {placeholders}"),
        ('scenes = ["default"]\nname = "{index!r}"\n', "name", "index!r",
         "not a dotted key such as materials.gold.shininess or lights[0].diffuse"),
    ])
    def test_source_key_value_reason(self, tmp_path, text, key, value, reason):
        with pytest.raises(JobsError) as info:
            load_jobs(write_toml(tmp_path / "jobs.toml", text))
        error = info.value
        assert type(error) is phonglab.errors.JobsError and isinstance(error, InputError)
        assert (error.source, error.key, error.value, error.reason) == ("jobs.toml", key, value, reason)

    def test_a_dict_is_named_jobs(self):
        with pytest.raises(JobsError) as info:
            load_jobs({"scenes": ["default"], "grid": {"output.exposure": []}})
        assert (info.value.source, info.value.key) == ("<jobs>", "grid.output.exposure")
        assert str(info.value) == "<jobs>: grid.output.exposure: empty sweep: give at least one value"

    def test_a_scene_error_names_the_job_and_keeps_the_scene_key_and_value(self):
        with pytest.raises(JobsError) as info:
            load_jobs({"scenes": ["default"], "set": TINY, "grid": {"materials.teapot.shininess": ["x"]}})
        error = info.value
        assert (error.source, error.key, error.value) == ("<jobs>: job 0 (default-0, scene 'default')",
                                                          "materials.teapot.shininess", "x")
        assert str(error).startswith("<jobs>: job 0 (default-0, scene 'default'): materials.teapot.shininess: "
                                     "expected a number")

    def test_a_bad_output_of_a_job_whose_render_an_earlier_job_shares_names_that_job(self):
        # job 1's scene is job 0's but for [output], so only that table is read again (Job.load_scene)
        with pytest.raises(JobsError) as info:
            load_jobs({"scenes": ["default"], "set": TINY, "name": "j{output.png.bits}",
                       "grid": {"output.png.bits": [8, 12]}})
        error = info.value
        assert (error.source, error.key, error.value) == ("<jobs>: job 1 (j12, scene 'default')", "output.png.bits", 12)
        assert str(error) == "<jobs>: job 1 (j12, scene 'default'): output.png.bits: must be 8 or 16, got 12"

    def test_jobs_sharing_a_render_get_the_scene_each_one_alone_gets(self):
        jobs = load_jobs({"scenes": ["default"], "set": TINY,
                          "grid": {"materials.teapot.shininess": [4, 8], "output.exposure": [0, 1]}})
        assert len({job.render_key for job in jobs}) == 2
        shared = {}
        for job in jobs:
            scene = job.load_scene("x", like=shared.get(job.render_key))
            shared.setdefault(job.render_key, scene)
            assert repr(scene) == repr(job.load_scene("x"))
            assert (scene.sha256, scene.source.name, scene.output.name) == (job.scene_sha256, "default.toml", job.name)


class TestHostileJobsFiles:
    def test_sweep_of_a_million_points_is_refused_before_any_job_is_made(self):
        doc = {"scenes": ["default"], "name": "{index}",
               "grid": {"materials.teapot.shininess": list(range(1, 101)), "lights[0].diffuse[0]": list(range(100)),
                        "lights[0].diffuse[1]": list(range(100))}}
        with pytest.raises(JobsError, match=r"^<jobs>: grid: the sweep has 1000000 points, more than the 100000"):
            load_jobs(doc)

    def test_many_scenes_times_the_sweep_is_refused(self):
        doc = {"scenes": ["default"] * 11, "name": "{index}", "grid": {"output.exposure": list(range(10_000))}}
        with pytest.raises(JobsError, match=r"^<jobs>: 110000 jobs \(11 scenes and \[\[jobs\]\] entries"):
            load_jobs(doc)

    def test_deeply_nested_jobs_file_is_a_syntax_error(self, tmp_path):
        path = write_toml(tmp_path / "jobs.toml", "x = " + "[" * 4000 + "]" * 4000 + "\n")
        with pytest.raises(JobsError, match=r"^jobs\.toml: TOML syntax error: .*nested too deeply"):
            load_jobs(path)

    def test_jobs_file_that_is_a_fifo_does_not_block(self, tmp_path):
        import os

        os.mkfifo(tmp_path / "jobs.toml")
        with pytest.raises(JobsError, match=r"jobs\.toml: not a regular file \(a FIFO\)"):
            load_jobs(tmp_path / "jobs.toml")

    def test_scene_of_a_job_that_is_dev_zero_is_refused(self, tmp_path):
        with pytest.raises(JobsError, match=r"^<jobs>: scenes\[0\]: /dev/zero: not a regular file"):
            load_jobs({"scenes": ["/dev/zero"]}, base_folder=tmp_path)

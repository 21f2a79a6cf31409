"""phonglab.cli.main, the command line end to end.

Outputs read back by OpenEXR, exrheader and an independent PNG reader; metadata; every bad input gives one
line, exit code 2, no traceback and no output; the one exit-code table.
"""

import errno
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import OpenEXR
import png as pypng
import pytest

from phonglab.cli.exit_codes import ExitCode
from phonglab.cli.main import main
from phonglab.display import srgb_encode

SCENE = """
[render]
width = 40
height = 30
samples = 2
background = [0.05, 0.05, 0.05]

[camera]
position = [0, 0.5, 4]
look_at = [0, 0, 0]
fov = 40

[materials.gold]
preset = "gold"

[materials.glow]
emission = [3.0, 1.5, 0.2]

[[lights]]
type = "spot"
position = [0, 3, 1]
direction = [0, -1, -0.3]
cutoff = 35
exponent = 4
diffuse = [2, 2, 2]
specular = [2, 2, 2]

[[lights]]
type = "ambient"
colour = [0.2, 0.2, 0.2]

[[objects]]
type = "sphere"
radius = 0.8
material = "gold"

[[objects]]
type = "sphere"
center = [1.2, 0.6, 0]
radius = 0.3
material = "glow"

[[objects]]
type = "plane"
point = [0, -0.8, 0]
normal = [0, 1, 0]
material = "gold"

[output]
name = "tiny"
"""


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE, encoding="utf-8")
    return path


def read_png(path):
    """pypng's reader (not our png.read_png): (H, W, 3) array and the text chunks."""
    data = path.read_bytes()
    width, height, rows, info = pypng.Reader(bytes=data).asDirect()
    image = np.vstack([np.asarray(row) for row in rows]).reshape(height, width, 3)
    texts, srgb = {}, False
    for kind, chunk in pypng.Reader(bytes=data).chunks():
        if kind == b"tEXt":
            key, value = chunk.split(b"\0", 1)
            texts[key.decode("latin-1")] = value.decode("latin-1")
        srgb = srgb or kind == b"sRGB"
    return image, info["bitdepth"], texts, srgb


class TestRenderCommand:
    @pytest.mark.parametrize("bits", [8, 16])
    def test_exr_and_png(self, scene_file, tmp_path, bits):
        out = tmp_path / "out"
        assert main(["render", str(scene_file), "-o", str(out), "--bits", str(bits), "-q"]) == 0
        exr = OpenEXR.File(str(out / "tiny.exr"), separate_channels=True)
        header, channels = exr.header(), exr.channels()
        assert sorted(channels) == ["A", "B", "G", "R"]
        rgb = np.stack([channels[c].pixels for c in "RGB"], axis=-1)  # premultiplied, over nothing
        assert rgb.dtype == np.float32 and rgb.shape == (30, 40, 3)
        assert rgb.max() > 1.0  # HDR: the emissive sphere is not clamped
        assert header["compression"] == OpenEXR.ZIP_COMPRESSION
        assert header["phonglab:version"] and len(header["phonglab:scene_sha256"]) == 64
        assert header["phonglab:model"] == "slides"
        assert json.loads(header["phonglab:model_flags"])["clamp"] == "none"
        image, depth, texts, srgb = read_png(out / "tiny.png")
        assert depth == bits and srgb
        assert texts["phonglab:scene_sha256"] == header["phonglab:scene_sha256"]
        background = np.array(json.loads(header["phonglab:background"]))
        np.testing.assert_array_equal(background, np.float32([0.05, 0.05, 0.05]))
        picture = rgb + (1 - channels["A"].pixels[..., None]) * background  # "over" the background colour
        expected = srgb_encode(np.clip(picture, 0, 1)) * (2**bits - 1)
        assert np.abs(image - expected).max() <= 1.0

    def test_exrheader_reads_it(self, scene_file, tmp_path):
        tool = shutil.which("exrheader")
        if tool is None:
            pytest.skip("exrheader (Debian package openexr) is not installed")
        assert main(["render", str(scene_file), "-o", str(tmp_path), "-q"]) == 0
        text = subprocess.run([tool, str(tmp_path / "tiny.exr")], capture_output=True, text=True, check=True).stdout
        assert "R, 32-bit floating-point" in text and "zip" in text
        assert "chromaticities" in text and "0.3127 0.329" in text
        assert "phonglab:scene_sha256" in text

    def test_aovs_layers(self, scene_file, tmp_path):
        assert main(["render", str(scene_file), "-o", str(tmp_path), "--aovs", "-q"]) == 0
        channels = OpenEXR.File(str(tmp_path / "tiny.exr"), separate_channels=True).channels()
        names = set(channels)
        for layer in ("ambient", "diffuse", "specular", "emission"):
            assert {f"{layer}.R", f"{layer}.G", f"{layer}.B"} <= names
        assert {"N.X", "N.Y", "N.Z", "P.X", "P.Y", "P.Z", "Z", "clipped.Y", "R", "G", "B", "A"} <= names

    def test_half_warns_with_count(self, tmp_path, capsys):
        scene = SCENE.replace("emission = [3.0, 1.5, 0.2]", "emission = [100000.0, 1.5, 0.2]")
        path = tmp_path / "hot.toml"
        path.write_text(scene)
        assert main(["render", str(path), "-o", str(tmp_path), "--half"]) == 0
        err = capsys.readouterr().err
        assert "warning" in err and "65504" in err
        assert f"clamped to ±65504 in {tmp_path / 'tiny.exr'}\n" in err  # the file written, not its temporary
        exr = OpenEXR.File(str(tmp_path / "tiny.exr"), separate_channels=True)
        assert exr.channels()["R"].pixels.dtype == np.float16

    def test_overrides(self, scene_file, tmp_path):
        assert main(["render", str(scene_file), "-o", str(tmp_path), "--width", "20", "--height", "10",
                     "--model", "opengl", "--name", "small", "-q"]) == 0
        exr = OpenEXR.File(str(tmp_path / "small.exr"), separate_channels=True)
        assert exr.channels()["R"].pixels.shape == (10, 20)
        assert exr.header()["phonglab:model"] == "opengl"
        assert exr.channels()["R"].pixels.max() <= 1.0  # OpenGL clamps

    def test_schema(self, capsys):
        assert main(["schema"]) == 0
        schema = json.loads(capsys.readouterr().out)
        assert schema["title"] == "phonglab scene"

    def test_help_explains_every_option(self, capsys):
        with pytest.raises(SystemExit) as exit_info:
            main(["render", "--help"])
        assert exit_info.value.code == 0
        text = capsys.readouterr().out
        for option in ("--output", "--aovs", "--exposure", "--bits", "--half", "--samples", "--model"):
            assert option in text


BAD_SCENES = [
    ("[camera\n", "TOML syntax error"),
    (SCENE.replace("[render]\n", "[render]\ncolour = 1\n"), "render.colour: unknown key"),
    (SCENE.replace("width = 40", "width = 0"), "render.width: must be >= 1, got 0"),
    (SCENE.replace('material = "glow"', 'material = "lava"'),
     "objects[1].material: unknown material; valid: 'gold', 'glow', got 'lava'"),
    (SCENE.replace("cutoff = 35", "cutoff = 120"), "lights[0].cutoff: must be in [0, 90] or 180, got 120"),
    (SCENE.replace("radius = 0.8", "radius = -0.8"), "objects[0].radius"),
    (SCENE.replace("exponent = 4", "exponent = nan"), "lights[0].exponent: must be finite, got nan"),
    (SCENE.replace("width = 40", 'width = "forty"'), "render.width: expected an integer"),
    (SCENE + '\n[[objects]]\ntype = "mesh"\npath = "nowhere.obj"\nmaterial = "gold"\n',
     "objects[3].path: no such mesh file"),
    (SCENE + '\n[[objects]]\ntype = "mesh"\npath = "junk.ply"\nmaterial = "gold"\n', "objects[3]"),
]


@pytest.mark.parametrize(("text", "message"), BAD_SCENES)
def test_bad_scene_one_line_exit_2_no_output(tmp_path, text, message):
    (tmp_path / "junk.ply").write_text("ply\nthis is not a mesh\n")
    path = tmp_path / "scene.toml"
    path.write_text(text)
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "phonglab", "render", str(path), "-o", str(out)],
                            capture_output=True, text=True)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("phonglab: error: scene.toml: ") and message in lines[0]
    assert "Traceback" not in result.stderr
    assert not out.exists() or not any(out.iterdir())


def test_existing_output_untouched_by_a_failed_render(scene_file, tmp_path):
    assert main(["render", str(scene_file), "-o", str(tmp_path), "-q"]) == 0
    before = {p.name: p.read_bytes() for p in tmp_path.glob("tiny.*")}
    scene_file.write_text(SCENE.replace("cutoff = 35", "cutoff = 120"))
    assert main(["render", str(scene_file), "-o", str(tmp_path), "-q"]) == 2
    assert {p.name: p.read_bytes() for p in tmp_path.glob("tiny.*")} == before
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_missing_scene_file(tmp_path, capsys):
    assert main(["render", str(tmp_path / "absent.toml"), "-o", str(tmp_path / "out")]) == 2
    assert "absent.toml: no such scene file" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


class TestDisplayAndCompareCommands:
    def test_displays_lists_every_display(self, capsys):
        from phonglab.display.transforms import DISPLAYS

        assert main(["displays"]) == 0
        lines = capsys.readouterr().out.splitlines()
        assert [line.split()[0] for line in lines] == list(DISPLAYS)

    def test_render_with_a_display_and_dither(self, scene_file, tmp_path):
        for run in ("a", "b"):
            assert main(["render", str(scene_file), "-o", str(tmp_path / run), "--display", "reinhard",
                         "--dither-seed", "7", "-q"]) == 0
        first, second = ((tmp_path / run / "tiny.png").read_bytes() for run in ("a", "b"))
        assert first == second
        image, _, texts, _ = read_png(tmp_path / "a" / "tiny.png")
        assert texts["phonglab:display"] == "reinhard"
        assert main(["render", str(scene_file), "-o", str(tmp_path / "c"), "-q"]) == 0
        clipped, *_ = read_png(tmp_path / "c" / "tiny.png")
        assert not np.array_equal(image, clipped)

    def test_compare_a_render(self, scene_file, tmp_path):
        assert main(["render", str(scene_file), "-o", str(tmp_path), "-q"]) == 0
        out = tmp_path / "report"
        assert main(["compare", str(tmp_path / "tiny.exr"), "-o", str(out)]) == 0
        report = json.loads((out / "report.json").read_text())
        assert report["clipped"]["fraction_any"] > 0  # the emissive sphere
        assert {p.name for p in out.iterdir()} == {"report.json", "report.md", "contact.png", "clipped.exr",
                                                   "report.html"}

    def test_compare_a_scene_includes_supersampling(self, scene_file, tmp_path):
        assert main(["compare", str(scene_file), "-o", str(tmp_path), "--display", "pbr-neutral"]) == 0
        report = json.loads((tmp_path / "report.json").read_text())
        assert "supersampling" in report and report["settings"]["display"] == "pbr-neutral"

    def test_rgb_vs_spectral(self, tmp_path):
        path = tmp_path / "spectral.toml"
        path.write_text(SCENE.replace("[render]\n", '[render]\nmode = "spectral"\n').replace(
            "diffuse = [2, 2, 2]", 'diffuse = {illuminant = "A", intensity = 2}'))
        assert main(["compare", "--rgb-vs-spectral", str(path), "-o", str(tmp_path / "cmp")]) == 0
        stats = json.loads((tmp_path / "cmp" / "delta_e.json").read_text())["delta_e2000"]
        assert 0 < stats["mean"] <= stats["p95"] <= stats["max"]
        image, *_ = read_png(tmp_path / "cmp" / "delta_e.png")
        assert image.shape[1] > 3 * 40


def test_bad_compare_inputs_exit_2_without_output(tmp_path):
    import OpenEXR as exr

    nan = np.zeros((4, 4), np.float32)
    nan[1, 1] = np.nan
    exr.File({"compression": exr.ZIP_COMPRESSION, "type": exr.scanlineimage},
             {"R": nan, "G": nan, "B": nan}).write(str(tmp_path / "nan.exr"))
    exr.File({"compression": exr.ZIP_COMPRESSION, "type": exr.scanlineimage},
             {"Y": np.zeros((4, 4), np.float32)}).write(str(tmp_path / "grey.exr"))
    (tmp_path / "fake.exr").write_text("not an exr")
    cases = [("missing.exr", ["--display", "clip"], "missing.exr"), ("fake.exr", [], "fake.exr"),
             ("grey.exr", [], "grey.exr"), ("nan.exr", [], "1"),
             ("fake.exr", ["--display", "nope"], "nope")]
    for name, extra, needle in cases:
        out = tmp_path / f"out-{name}"
        result = subprocess.run([sys.executable, "-m", "phonglab", "compare", str(tmp_path / name), "-o", str(out),
                                 *extra], capture_output=True, text=True)
        assert result.returncode == 2, (name, result.stderr)
        assert len(result.stderr.strip().splitlines()) == 1 and needle in result.stderr
        assert "Traceback" not in result.stderr and not out.exists()


def test_unknown_ocio_view_lists_views_and_writes_nothing(scene_file, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["render", str(scene_file), "-o", str(out), "--display", "aces", "--ocio-view", "nope", "-q"]) == 2
    message = capsys.readouterr().err
    assert "nope" in message and "ACES 2.0 - SDR 100 nits (Rec.709)" in message
    assert not out.exists()


class TestExitCodes:
    """One table for every command: 0 ok, 1 failure, 2 bad input or usage, 130 interrupted."""

    def test_the_table(self):
        assert [(code.name, int(code)) for code in ExitCode] == [("OK", 0), ("FAILURE", 1), ("BAD_INPUT", 2),
                                                                 ("INTERRUPTED", 130)]

    def test_usage_error_is_bad_input(self, capsys):
        with pytest.raises(SystemExit) as exit_info:
            main(["render", "--bits", "12"])
        assert exit_info.value.code == ExitCode.BAD_INPUT

    def test_an_os_error_is_a_failure_on_one_line(self, scene_file, tmp_path, capsys):
        blocker = tmp_path / "file"
        blocker.write_text("not a folder")
        assert main(["render", str(scene_file), "-o", str(blocker / "out"), "-q"]) == ExitCode.FAILURE
        err = capsys.readouterr().err
        assert err.startswith("phonglab: error: ") and err.count("\n") == 1 and str(blocker) in err

    def test_ctrl_c_is_interrupted(self, monkeypatch, tmp_path, capsys):
        import phonglab.batch as batch

        def interrupt(*args, **kwargs):
            raise KeyboardInterrupt

        monkeypatch.setattr(batch, "run", interrupt)
        jobs = tmp_path / "jobs.toml"
        jobs.write_text('scenes = ["default"]\n')
        assert main(["batch", str(jobs), "-o", str(tmp_path / "out")]) == ExitCode.INTERRUPTED == 130
        assert capsys.readouterr().err == "phonglab: interrupted; run the same command again to resume\n"

    def test_bad_display_suggests_a_name(self, scene_file, tmp_path, capsys):
        assert main(["compare", str(scene_file), "-o", str(tmp_path / "out"), "--display", "reinhart"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("phonglab: error: --display: unknown display (did you mean 'reinhard'")
        assert err.rstrip().endswith("got 'reinhart'") and not (tmp_path / "out").exists()


def _lines(err: str) -> list[str]:
    return err.splitlines()


class TestHostileInputsAndFaults:
    """Issue 13's reproducers: each exits with one line naming the file, leaves nothing, never hangs."""

    def test_compare_on_a_truncated_exr_is_bad_input(self, tmp_path, capfd):
        from phonglab.io.exr import write_exr

        path = write_exr(tmp_path / "t.exr", np.ones((8, 8, 3), np.float32), compression="none")
        path.write_bytes(path.read_bytes()[:-100])
        assert main(["compare", str(path), "-o", str(tmp_path / "cmp")]) == ExitCode.BAD_INPUT
        err = _lines(capfd.readouterr().err)
        assert len(err) == 1 and err[0].startswith(f"phonglab: error: {path}: cannot read EXR")
        assert not (tmp_path / "cmp").exists()

    def test_compare_on_a_bad_part_index_is_bad_input_on_one_line(self, tmp_path, capfd):
        import struct

        from helpers import exr_bytes
        from phonglab.io.exr import write_exr

        path = write_exr(tmp_path / "p.exr", np.ones((8, 8, 3), np.float32),
                         layers={"Z": (np.ones((8, 8), np.float32), None)}, parts=True)
        data = bytearray(path.read_bytes())
        first = struct.unpack_from("<Q", data, len(data) - len(exr_bytes.parse(bytes(data)).rest))[0]
        data[first: first + 4] = struct.pack("<i", 5)
        path.write_bytes(bytes(data))
        assert main(["compare", str(path), "-o", str(tmp_path / "cmp")]) == ExitCode.BAD_INPUT
        err = _lines(capfd.readouterr().err)  # nothing from the OpenEXR library, which prints on fd 2
        assert len(err) == 1 and "part says 5" in err[0] and str(path) in err[0]

    def test_compare_on_dev_zero_is_refused_not_read(self, tmp_path):
        result = subprocess.run([sys.executable, "-m", "phonglab", "compare", "/dev/zero", "-o",
                                 str(tmp_path / "cmp")], capture_output=True, text=True, timeout=120)
        assert result.returncode == ExitCode.BAD_INPUT
        assert result.stderr == ("phonglab: error: /dev/zero: not a regular file (a character device): cannot "
                                 "read it as a scene file\n")

    def test_compare_with_an_exposure_beyond_range_names_the_option(self, tmp_path, capsys):
        from phonglab.io.exr import write_exr

        path = write_exr(tmp_path / "r.exr", np.ones((2, 2, 3), np.float32))
        assert main(["compare", str(path), "-o", str(tmp_path / "cmp"), "--exposure", "1e308"]) == 2
        assert capsys.readouterr().err == "phonglab: error: --exposure: must be in [-64, 64] EV, got 1e+308\n"

    def test_full_disk_during_the_exr_write_is_one_line_and_leaves_nothing(self, scene_file, tmp_path, capsys,
                                                                           monkeypatch):
        class FullDisk:
            def write(self, name):
                with open(name, "wb") as stream:
                    stream.write(b"v/1\x01")
                raise RuntimeError(f'Failed to write pixel data to image file "{name}". No space left on device.')

        monkeypatch.setattr("phonglab.io.exr._exr_file", lambda *args: FullDisk())
        out = tmp_path / "out"
        assert main(["render", str(scene_file), "-o", str(out), "-q"]) == ExitCode.FAILURE
        assert capsys.readouterr().err == (
            f"phonglab: error: {out / 'tiny.exr'}: cannot write the EXR file (Failed to write pixel data to "
            f"image file \"{out / 'tiny.exr'}\". No space left on device.)\n")
        assert not out.exists()

    def test_exr_fits_but_png_does_not_renames_neither(self, scene_file, tmp_path, capsys, monkeypatch):
        import phonglab.output

        out = tmp_path / "out"
        assert main(["render", str(scene_file), "-o", str(out), "-q"]) == ExitCode.OK
        before = {p.name: p.read_bytes() for p in out.iterdir()}

        def full(path, *args, **kwargs):
            with open(path, "wb") as stream:
                stream.write(b"\x89PNG")
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        monkeypatch.setattr(phonglab.output, "write_png_bytes", full)
        assert main(["render", str(scene_file), "-o", str(out), "--exposure", "1", "-q"]) == ExitCode.FAILURE
        assert capsys.readouterr().err == f"phonglab: error: {out / 'tiny.png'}: No space left on device\n"
        assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # the old pair, untouched

    def test_compare_into_a_full_disk_leaves_no_report(self, tmp_path, capsys, monkeypatch):
        import phonglab.reports.clamp
        from phonglab.io.exr import write_exr

        path = write_exr(tmp_path / "r.exr", np.full((4, 4, 3), 2.0, np.float32))

        def full(path, *args, **kwargs):  # contact.png comes after report.json and report.md
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        monkeypatch.setattr(phonglab.reports.clamp, "write_png", full)
        assert main(["compare", str(path), "-o", str(tmp_path / "cmp")]) == ExitCode.FAILURE
        contact = tmp_path / "cmp" / "contact.png"
        assert capsys.readouterr().err == f"phonglab: error: {contact}: No space left on device\n"
        assert not (tmp_path / "cmp").exists()
        assert sorted(p.name for p in tmp_path.iterdir()) == ["r.exr"]

    def test_render_after_a_sigkilled_render_removes_its_temporary(self, scene_file, tmp_path):
        out = tmp_path / "out"
        out.mkdir()
        code = ("import sys, time; from phonglab.io.atomic import atomic_output\n"
                "with atomic_output(sys.argv[1]) as tmp:\n"
                "    tmp.write_bytes(b'partial'); print(tmp.name, flush=True); time.sleep(600)\n")
        writer = subprocess.Popen([sys.executable, "-c", code, str(out / "tiny.exr")], stdout=subprocess.PIPE,
                                  text=True)
        with writer.stdout:
            left = out / writer.stdout.readline().strip()  # the render's EXR write, stopped half-way
        writer.kill()
        writer.wait(10)
        assert left.name.startswith(".tiny.exr.tmp-") and left.exists()
        assert main(["render", str(scene_file), "-o", str(out), "-q"]) == ExitCode.OK
        assert sorted(p.name for p in out.iterdir()) == ["tiny.exr", "tiny.png"]

    def test_output_name_of_240_letters(self, scene_file, tmp_path):
        name = "n" * 240
        assert main(["render", str(scene_file), "-o", str(tmp_path / "out"), "--name", name, "-q"]) == 0
        assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [f"{name}.exr", f"{name}.png"]

    def test_memory_error_names_the_input(self, scene_file, tmp_path, capsys, monkeypatch):
        import phonglab.render

        def exhausted(*args, **kwargs):
            raise MemoryError

        monkeypatch.setattr(phonglab.render, "render", exhausted)
        assert main(["render", str(scene_file), "-o", str(tmp_path / "out"), "-q"]) == ExitCode.FAILURE
        assert capsys.readouterr().err == f"phonglab: error: {scene_file}: ran out of memory (MemoryError)\n"

    def test_recursion_error_in_a_batch_names_the_jobs_file(self, tmp_path, capsys, monkeypatch):
        import phonglab.batch

        def nested(*args, **kwargs):
            raise RecursionError("maximum recursion depth exceeded")

        monkeypatch.setattr(phonglab.batch, "run", nested)
        jobs = tmp_path / "jobs.toml"
        jobs.write_text('scenes = ["default"]\n')
        assert main(["batch", str(jobs), "-o", str(tmp_path / "out")]) == ExitCode.FAILURE
        assert capsys.readouterr().err == (f"phonglab: error: {jobs}: nested too deeply to process (RecursionError: "
                                           "maximum recursion depth exceeded)\n")

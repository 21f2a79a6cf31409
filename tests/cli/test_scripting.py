"""Scripting from the shell (issue 14): ``--set``, a scene on standard input, ``--colour-space``, ``--no-half``,
``output.aovs`` and ``-q`` on every command.

Each override is checked against the same scene written with the key in the file (the loader is the peer), the
EXR's channels and types as OpenImageIO reads them.
"""

from __future__ import annotations

import hashlib
import io
import sys

import numpy as np
import OpenImageIO as oiio
import pytest

from helpers.scenes import MINIMAL_SPHERE
from phonglab.cli.main import main
from phonglab.io.files import MAX_TEXT_BYTES
from phonglab.io.png import read_png

SCENE = MINIMAL_SPHERE + """
[render]
width = 12
height = 8
samples = 1

[output]
name = "tiny"
"""


def exr_pixels(path, subimage=0):
    """(spec, (H, W, C) float32 pixels) of an EXR subimage, read by OpenImageIO."""
    buffer = oiio.ImageBuf(str(path), subimage, 0)
    return buffer.spec(), buffer.get_pixels(oiio.FLOAT)


def render(tmp_path, text, *options, name="scene.toml"):
    """Render ``text`` written to ``tmp_path/name``; returns the output folder."""
    (tmp_path / name).write_text(text, encoding="utf-8")
    out = tmp_path / f"out-{len(list(tmp_path.iterdir()))}"
    assert main(["render", str(tmp_path / name), "-o", str(out), "-q", *options]) == 0
    return out


def stdin(monkeypatch, data: bytes, tty: bool = False):
    stream = io.TextIOWrapper(io.BytesIO(data))
    monkeypatch.setattr(stream, "isatty", lambda: tty)
    monkeypatch.setattr(sys, "stdin", stream)


class TestSetOption:
    def test_set_equals_the_key_written_in_the_file(self, tmp_path):
        edited = SCENE.replace('position = [0, 2, 2]', 'position = [0, 2, 2]\ndiffuse = [1.0, 0.5, 0.25]') \
            .replace('name = "tiny"', 'name = "tiny"\nexposure = 1.5')
        by_file = render(tmp_path, edited, name="edited.toml")
        by_set = render(tmp_path, SCENE, "--set", "lights[0].diffuse=[1.0, 0.5, 0.25]",
                        "--set", "output.exposure = 1.5")
        assert np.array_equal(exr_pixels(by_file / "tiny.exr")[1], exr_pixels(by_set / "tiny.exr")[1])
        (file_png, file_text, _), (set_png, set_text, _) = (read_png(out / "tiny.png") for out in (by_file, by_set))
        assert np.array_equal(file_png, set_png)
        assert file_text["phonglab:exposure_ev"] == set_text["phonglab:exposure_ev"]
        assert float(set_text["phonglab:exposure_ev"]) == 1.5

    def test_a_bare_word_is_a_string_and_later_sets_win(self, tmp_path):
        out = render(tmp_path, SCENE, "--set", "output.name=first", "--set", "output.name=second",
                     "--set", "render.model=opengl")
        assert sorted(p.name for p in out.iterdir()) == ["second.exr", "second.png"]
        spec, _ = exr_pixels(out / "second.exr")
        assert spec.getattribute("phonglab:model") == "opengl"

    def test_set_wins_over_the_named_option(self, tmp_path):
        out = render(tmp_path, SCENE, "--width", "5", "--set", "render.width=7")
        assert exr_pixels(out / "tiny.exr")[1].shape[:2] == (8, 7)

    @pytest.mark.parametrize(("option", "message"), [
        ("lights[9].diffuse=[1, 1, 1]", "--set: lights[9].diffuse: no such light (the scene has 1)"),
        ("objects[1].radius=2", "--set: objects[1].radius: no such object (the scene has 1)"),
        ("render.width=-3", "--set: render.width: must be >= 1, got -3"),
        ("lights[0].diffuse=[1, 2]", "--set: lights[0].diffuse: expected an array of 3 numbers, got [1, 2]"),
        ("render.widht=3", "--set: render.widht: unknown key (did you mean 'width'?)"),
        ("render.width", "--set: expected KEY=VALUE, got 'render.width'"),
        ("lights..x=1", "--set: not a dotted key such as materials.gold.shininess or lights[0].diffuse, "
                        "got 'lights..x'"),
        ("output.name=a b", "--set: output.name: not a TOML value (quote a string: output.name='\"a b\"'), "
                            "got 'a b'"),
        ("render.width=1\nrender = 2", "--set: render.width: not a TOML value"),
        ("camera.position.x=1", "--set: camera.position: expected a table, got [0, 0, 5]"),
    ])
    def test_errors_name_the_option_and_the_key(self, tmp_path, capsys, option, message):
        (tmp_path / "scene.toml").write_text(SCENE, encoding="utf-8")
        out = tmp_path / "out"
        assert main(["render", str(tmp_path / "scene.toml"), "-o", str(out), "--set", option]) == 2
        lines = capsys.readouterr().err.splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"phonglab: error: {message}")
        assert not out.exists()

    @pytest.mark.parametrize(("options", "message"), [
        (["--width", "0"], "--width: render.width: must be >= 1, got 0"),
        (["--colour-space", "lin_nope"], "--colour-space: render.colour_space: unknown working space"),
        (["--width", "0", "--set", "render.width=-1"], "--set: render.width: must be >= 1, got -1"),
    ])
    def test_a_named_option_is_named_too(self, tmp_path, capsys, options, message):
        (tmp_path / "scene.toml").write_text(SCENE, encoding="utf-8")
        assert main(["render", str(tmp_path / "scene.toml"), "-o", str(tmp_path / "out"), *options]) == 2
        assert capsys.readouterr().err.startswith(f"phonglab: error: {message}")

    def test_display_takes_output_keys(self, tmp_path, capsys):
        out = render(tmp_path, SCENE)
        assert main(["display", str(out / "tiny.exr"), "-o", str(tmp_path / "a"), "--exposure", "2",
                     "--bits", "16", "-q"]) == 0
        assert main(["display", str(out / "tiny.exr"), "-o", str(tmp_path / "b"), "--set", "output.exposure=2",
                     "--set", "output.png.bits=16", "-q"]) == 0
        assert (tmp_path / "a" / "tiny.png").read_bytes() == (tmp_path / "b" / "tiny.png").read_bytes()
        assert main(["display", str(out / "tiny.exr"), "-o", str(tmp_path / "c"), "--set", "render.width=3"]) == 2
        assert main(["display", str(out / "tiny.exr"), "-o", str(tmp_path / "c"),
                     "--set", "output.png.bits=12"]) == 2
        lines = capsys.readouterr().err.splitlines()
        assert lines == ["phonglab: error: --set: render.width: phonglab display takes output keys only",
                         "phonglab: error: --set: output.png.bits: must be 8 or 16, got 12"]
        assert not (tmp_path / "c").exists()

    def test_compare_of_a_scene_takes_set_and_of_a_render_refuses_it(self, tmp_path, capsys):
        (tmp_path / "scene.toml").write_text(SCENE, encoding="utf-8")
        report = tmp_path / "report"
        assert main(["compare", str(tmp_path / "scene.toml"), "-o", str(report), "-q",
                     "--set", "render.width=6", "--set", "render.height=4"]) == 0
        assert capsys.readouterr().err == ""
        spec, _ = exr_pixels(report / "clipped.exr")
        assert (spec.width, spec.height) == (6, 4)
        out = render(tmp_path, SCENE)
        assert main(["compare", str(out / "tiny.exr"), "-o", str(tmp_path / "r2"), "--set", "render.width=6"]) == 2
        assert capsys.readouterr().err.splitlines() == [
            "phonglab: error: tiny.exr: --set: needs a scene file, not a render"]


class TestSceneOnStandardInput:
    def test_stdin_renders_as_the_file_and_names_itself(self, tmp_path, monkeypatch):
        by_file = render(tmp_path, SCENE)
        data = SCENE.encode()
        stdin(monkeypatch, data)
        out = tmp_path / "stdin"
        assert main(["render", "-", "-o", str(out), "-q"]) == 0
        spec, pixels = exr_pixels(out / "tiny.exr")
        assert np.array_equal(pixels, exr_pixels(by_file / "tiny.exr")[1])
        assert spec.getattribute("phonglab:scene") == "<stdin>"
        assert spec.getattribute("phonglab:scene_sha256") == hashlib.sha256(data).hexdigest()

    def test_relative_paths_resolve_against_the_working_folder(self, tmp_path, monkeypatch, capsys):
        (tmp_path / "grey.csv").write_text("360,0.5\n830,0.5\n", encoding="utf-8")
        text = SCENE.replace("diffuse = [1, 0, 0]", 'diffuse = {csv = "grey.csv"}')
        monkeypatch.chdir(tmp_path)
        stdin(monkeypatch, text.encode())
        assert main(["render", "-", "-o", "out", "-q", "--set", "render.mode=spectral"]) == 0
        monkeypatch.chdir(tmp_path / "out")
        stdin(monkeypatch, text.encode())
        assert main(["render", "-", "-o", "again", "--set", "render.mode=spectral"]) == 2
        assert capsys.readouterr().err.startswith(
            "phonglab: error: <stdin> (with command-line options): materials.red.diffuse")

    @pytest.mark.parametrize(("data", "tty", "message"), [
        (b"x" * (MAX_TEXT_BYTES + 1), False, "<stdin>: the scene file is larger than 16 MiB"),
        (b"[camera\n", False, "<stdin>: TOML syntax error"),
        (b"", True, "-: reads the scene from standard input, which is a terminal"),
        (SCENE.replace("[[lights]]", "[[lightz]]").encode(), False, "<stdin>: lightz: unknown section"),
    ])
    def test_bad_input_is_one_line_naming_stdin(self, tmp_path, monkeypatch, capsys, data, tty, message):
        stdin(monkeypatch, data, tty)
        assert main(["render", "-", "-o", str(tmp_path / "out")]) == 2
        lines = capsys.readouterr().err.splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"phonglab: error: {message}")
        assert not (tmp_path / "out").exists()


class TestExrOptions:
    def test_colour_space_by_interop_id(self, tmp_path):
        out = render(tmp_path, SCENE, "--colour-space", "lin_ap1_scene")
        spec, _ = exr_pixels(out / "tiny.exr")
        assert spec.getattribute("colorInteropID") == "lin_ap1_scene"
        assert spec.getattribute("phonglab:working_space") == "ACEScg"

    @pytest.mark.parametrize(("options", "format"), [((), oiio.HALF), (("--no-half",), oiio.FLOAT)])
    def test_no_half_undoes_the_scenes_half(self, tmp_path, options, format):
        out = render(tmp_path, SCENE + "\n[output.exr]\nhalf = true\n", *options)
        assert exr_pixels(out / "tiny.exr")[0].format == format

    @pytest.mark.parametrize(("aovs", "option", "subimages", "channels"), [
        ("false", (), 1, 4),
        ("false", ("--aovs",), 1, 24),
        ("true", (), 1, 24),
        ('"layers"', (), 1, 24),
        ('"parts"', (), 2, 4),
    ])
    def test_output_aovs_in_the_scene_file(self, tmp_path, aovs, option, subimages, channels):
        out = render(tmp_path, SCENE.replace('name = "tiny"', f'name = "tiny"\naovs = {aovs}'), *option)
        image = oiio.ImageInput.open(str(out / "tiny.exr"))
        try:
            count = 1
            while image.seek_subimage(count, 0):
                count += 1
            image.seek_subimage(0, 0)
            assert (count, image.spec().nchannels) == (subimages, channels)
        finally:
            image.close()


@pytest.mark.parametrize("command", [["schema"], ["displays"]])
def test_quiet_is_accepted_by_every_command(command, capsys):
    assert main([*command, "-q"]) == 0
    captured = capsys.readouterr()
    assert captured.out and captured.err == ""

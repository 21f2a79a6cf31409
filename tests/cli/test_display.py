"""``phonglab display``: an EXR's PNG made again, byte for byte the render's; its space from its tags; $OCIO;
PNG tags of OpenColorIO displays read by OpenImageIO; bad input gives one line, exit code 2 and no file."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import OpenImageIO as oiio
import pytest

from helpers.oiio_files import oiio_exr
from phonglab.cli.exit_codes import ExitCode
from phonglab.cli.main import main
from phonglab.display import quantize, to_display
from phonglab.io.png import read_png

SIZE = ["--width", "40", "--height", "30", "--samples", "1"]
STUDIO = "ocio://studio-config-latest"


def _chunks(data: bytes) -> dict[bytes, bytes]:
    """A PNG's chunks, type → payload (the last of each type), every CRC checked."""
    chunks, offset = {}, 8
    while offset < len(data):
        (length,) = struct.unpack(">I", data[offset:offset + 4])
        kind, payload = data[offset + 4:offset + 8], data[offset + 8:offset + 8 + length]
        assert struct.unpack(">I", data[offset + 8 + length:offset + 12 + length])[0] == zlib.crc32(kind + payload)
        chunks[kind] = payload
        offset += 12 + length
    return chunks


def _oiio_space(path) -> str:
    image = oiio.ImageInput.open(str(path))
    try:
        return image.spec().getattribute("oiio:ColorSpace")
    finally:
        image.close()


@pytest.mark.parametrize("options", [
    [],
    ["--display", "reinhard", "--encoding", "display-p3", "--bits", "16", "--dither-seed", "7", "--exposure", "1.5"],
    ["--display", "agx", "--encoding", "gamma2.2", "--dither-seed", "3", "--exposure", "-1"],
    ["--display", "aces", "--encoding", "display-p3", "--bits", "16"],
    ["--display", "ocio", "--ocio-config", STUDIO, "--ocio-display", "Rec.2100-PQ - Display",
     "--ocio-view", "ACES 2.0 - HDR 1000 nits (P3 D65)", "--bits", "16"],
], ids=["default", "reinhard-p3-16-dither", "agx-g22-dither", "aces-p3", "ocio-pq"])
def test_display_of_a_render_gives_the_renders_png_bytes(tmp_path, options, capsys):
    assert main(["render", "-o", str(tmp_path / "r"), "--aovs", *SIZE, *options, "-q"]) == 0
    assert main(["display", str(tmp_path / "r" / "default.exr"), "-o", str(tmp_path / "d"), *options]) == 0
    rendered, displayed = ((tmp_path / run / "default.png").read_bytes() for run in ("r", "d"))
    assert displayed == rendered
    err = capsys.readouterr().err.splitlines()
    assert err == ["phonglab: default.exr: working space sRGB (from colorInteropID)",
                   f"phonglab: wrote {tmp_path / 'd' / 'default.png'}"]


def test_display_changes_only_the_png_settings(tmp_path):
    assert main(["render", "-o", str(tmp_path), *SIZE, "-q"]) == 0
    assert main(["display", str(tmp_path / "default.exr"), "--exposure", "1", "--name", "bright", "-q"]) == 0
    assert main(["render", "-o", str(tmp_path / "b"), *SIZE, "--exposure", "1", "--name", "bright", "-q"]) == 0
    assert (tmp_path / "bright.png").read_bytes() == (tmp_path / "b" / "bright.png").read_bytes()
    _, text, _ = read_png(tmp_path / "bright.png")
    assert text["phonglab:exposure_ev"] == "1" and text["phonglab:scene"] == "default.toml"


AP1 = (0.713, 0.293, 0.165, 0.830, 0.128, 0.044, 0.32168, 0.33767)
"""ACEScg's primaries and white (S-2014-004), as another tool writes them."""


@pytest.mark.parametrize(("attributes", "space", "attribute"), [
    ({"chromaticities": AP1}, "ACEScg", "chromaticities"),
    ({"colorInteropID": "lin_rec2020_scene"}, "Rec.2020", "colorInteropID"),
    ({}, "sRGB", None),
])
def test_an_exr_from_another_tool_is_read_in_its_space(tmp_path, capsys, attributes, space, attribute):
    rgb = np.broadcast_to(np.array([0.9, 0.2, 0.05], np.float32), (4, 6, 3)).copy()
    path = oiio_exr(tmp_path / "other.exr", rgb, **attributes)
    assert main(["display", str(path), "-o", str(tmp_path / "out"), "--encoding", "display-p3"]) == 0
    said = f"from {attribute}" if attribute else "assumed: no colour-space attribute"
    assert capsys.readouterr().err.splitlines()[0] == f"phonglab: other.exr: working space {space} ({said})"
    codes, text, _ = read_png(tmp_path / "out" / "other.png")
    expected = quantize(to_display(rgb, "clip", working_space=space, encoding="display-p3"), 8)
    np.testing.assert_array_equal(codes, expected)
    assert text["phonglab:working_space"] == space and text["phonglab:source"] == "other.exr"
    assert text["phonglab:working_space_from"] == (attribute or "assumed")
    assert _oiio_space(tmp_path / "out" / "other.png") == "srgb_p3d65_scene"


class TestOcioDisplays:
    def test_ocio_environment_is_the_default_config(self, tmp_path, monkeypatch):
        assert main(["render", "-o", str(tmp_path / "given"), *SIZE, "--display", "ocio", "--ocio-config", STUDIO,
                     "-q"]) == 0
        monkeypatch.setenv("OCIO", STUDIO)
        assert main(["render", "-o", str(tmp_path / "env"), *SIZE, "--display", "ocio", "-q"]) == 0
        assert (tmp_path / "env" / "default.png").read_bytes() == (tmp_path / "given" / "default.png").read_bytes()
        monkeypatch.setenv("OCIO", str(tmp_path / "missing.ocio"))  # --ocio-config wins over $OCIO
        assert main(["render", "-o", str(tmp_path / "wins"), *SIZE, "--display", "ocio", "--ocio-config", STUDIO,
                     "-q"]) == 0

    def test_a_display_p3_png_is_read_as_display_p3(self, tmp_path):
        assert main(["render", "-o", str(tmp_path), *SIZE, "--display", "ocio", "--ocio-config", STUDIO,
                     "--ocio-display", "Display P3 - Display", "-q"]) == 0
        assert _oiio_space(tmp_path / "default.png").startswith("srgb_p3d65_")
        assert tuple(_chunks((tmp_path / "default.png").read_bytes())[b"cICP"]) == (12, 13, 0, 1)

    def test_a_pq_png_carries_cicp_9_16_0_1_and_no_classic_chunk(self, tmp_path):
        assert main(["render", "-o", str(tmp_path), *SIZE, "--display", "aces", "--ocio-display",
                     "Rec.2100-PQ - Display", "--ocio-view", "ACES 2.0 - HDR 1000 nits (P3 D65)", "--bits", "16",
                     "-q"]) == 0
        chunks = _chunks((tmp_path / "default.png").read_bytes())
        assert tuple(chunks[b"cICP"]) == (9, 16, 0, 1)
        assert not {b"sRGB", b"gAMA", b"cHRM"} & set(chunks)
        assert _oiio_space(tmp_path / "default.png") == "pq_rec2020_display"

    def test_an_unknown_display_colour_space_is_untagged_with_one_warning(self, tmp_path, capsys):
        assert main(["render", "-o", str(tmp_path), *SIZE, "--display", "ocio", "--ocio-config", STUDIO,
                     "--ocio-view", "Raw", "-q"]) == 0
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1 and err[0].startswith("phonglab: warning: ") and "'Raw'" in err[0]
        assert not {b"cICP", b"sRGB", b"gAMA", b"cHRM"} & set(_chunks((tmp_path / "default.png").read_bytes()))


def _write_bad_inputs(folder):
    import OpenEXR

    nan = np.zeros((4, 4), np.float32)
    nan[1, 1] = np.nan
    for name, pixels in (("nan.exr", nan), ("good.exr", np.ones((64, 64), np.float32))):
        header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
        OpenEXR.File(header, {"R": pixels, "G": pixels, "B": pixels}).write(str(folder / name))
    data = (folder / "good.exr").read_bytes()
    (folder / "truncated.exr").write_bytes(data[:len(data) // 2])
    (folder / "fake.exr").write_text("not an exr")


@pytest.mark.parametrize(("name", "options", "needle"), [
    ("missing.exr", [], "missing.exr"),
    ("fake.exr", [], "fake.exr: not an OpenEXR file"),
    ("truncated.exr", [], "truncated.exr"),
    ("nan.exr", [], "nan.exr has 1 pixel"),
    ("good.exr", ["--display", "nope"], "nope"),
    ("good.exr", ["--name", "../up"], "--name"),
    ("good.exr", ["--display", "ocio", "--ocio-config", STUDIO, "--ocio-display", "Nope"], "Nope"),
])
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, capsys, monkeypatch, name, options, needle):
    monkeypatch.delenv("OCIO", raising=False)
    _write_bad_inputs(tmp_path)
    out = tmp_path / "out"
    assert main(["display", str(tmp_path / name), "-o", str(out), *options]) == ExitCode.BAD_INPUT
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("phonglab: error: ") and needle in err[0], err
    assert not out.exists()

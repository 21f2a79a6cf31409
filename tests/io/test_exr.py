"""Tests for phonglab.io.exr, read back with OpenEXR directly and with the exrheader tool."""

from __future__ import annotations

import os
import shutil
import struct
import subprocess

import numpy as np
import OpenEXR
import pytest

from helpers import exr_bytes
from phonglab.errors import InputError
from phonglab.io.exr import COMPRESSIONS, REC709_D65_CHROMATICITIES, read_exr, with_string_values, write_exr

EXRHEADER = shutil.which("exrheader") or (
    "/usr/bin/exrheader" if shutil.os.path.exists("/usr/bin/exrheader") else None
)
LOSSLESS = ("none", "rle", "zips", "zip", "piz")


@pytest.fixture
def rgb():
    """Unclamped linear RGB: negatives, values far above 1, tiny values."""
    rng = np.random.default_rng(7)
    image = rng.normal(0.5, 2.0, (6, 9, 3)).astype(np.float32)
    image[0, 0] = (1e6, 1e-30, -3.5)
    return image


def _raw_channels(path):
    """Channels as OpenEXR itself reads them: {name: (H, W) array}."""
    exr = OpenEXR.File(str(path), separate_channels=True)
    return {name: channel.pixels for name, channel in exr.channels().items()}


def _header(path):
    return OpenEXR.File(str(path), header_only=True).header()


class TestWriteExrPixels:
    def test_float32_round_trip_is_exact(self, tmp_path, rgb):
        path = write_exr(tmp_path / "a.exr", rgb)
        raw = _raw_channels(path)
        assert sorted(raw) == ["B", "G", "R"]
        for i, name in enumerate("RGB"):
            assert raw[name].dtype == np.float32
            np.testing.assert_array_equal(raw[name], rgb[..., i])

    def test_float64_input_stored_as_float32(self, tmp_path, rgb):
        path = write_exr(tmp_path / "a.exr", rgb.astype(np.float64) / 3.0)
        np.testing.assert_array_equal(
            _raw_channels(path)["G"], (rgb[..., 1].astype(np.float64) / 3.0).astype(np.float32)
        )

    def test_rows_are_top_to_bottom(self, tmp_path):
        image = np.zeros((2, 3, 3), dtype=np.float32)
        image[0, 2] = (1.0, 2.0, 3.0)
        write_exr(tmp_path / "a.exr", image)
        np.testing.assert_array_equal(_raw_channels(tmp_path / "a.exr")["B"], [[0, 0, 3], [0, 0, 0]])

    def test_half_round_trip_within_half_precision(self, tmp_path, rgb):
        rgb = np.clip(rgb, -1000.0, 1000.0)
        write_exr(tmp_path / "h.exr", rgb, half=True)
        raw = _raw_channels(tmp_path / "h.exr")
        for i, name in enumerate("RGB"):
            assert raw[name].dtype == np.float16
            np.testing.assert_array_equal(raw[name], rgb[..., i].astype(np.float16))
            np.testing.assert_allclose(
                raw[name].astype(np.float32), rgb[..., i], rtol=2.0**-11, atol=2.0**-24
            )

    def test_half_clamps_with_counted_warning(self, tmp_path):
        image = np.full((2, 2, 3), 0.5, dtype=np.float32)
        image[0, 0] = (70000.0, -1e9, 65504.0)
        image[1, 1, 2] = 65520.0
        with pytest.warns(RuntimeWarning, match=r"^3 values outside the half-float range clamped to ±65504"):
            write_exr(tmp_path / "h.exr", image, half=True)
        raw = _raw_channels(tmp_path / "h.exr")
        assert raw["R"][0, 0] == 65504.0
        assert raw["G"][0, 0] == -65504.0
        assert raw["B"][0, 0] == 65504.0
        assert raw["B"][1, 1] == 65504.0
        assert np.isfinite(np.stack(list(raw.values()))).all()

    def test_non_finite_rgb_rejected_and_nothing_written(self, tmp_path, rgb):
        path = tmp_path / "a.exr"
        path.write_bytes(b"previous")
        bad = rgb.copy()
        bad[1, 1, 0] = np.nan
        bad[2, 2, 2] = -np.inf
        with pytest.raises(ValueError, match="2 pixels with NaN or infinite"):
            write_exr(path, bad)
        assert path.read_bytes() == b"previous"
        assert [p.name for p in tmp_path.iterdir()] == ["a.exr"]

    @pytest.mark.parametrize("shape", [(4, 4), (4, 4, 4), (0, 4, 3)])
    def test_bad_shape(self, tmp_path, shape):
        with pytest.raises(ValueError, match="shape"):
            write_exr(tmp_path / "a.exr", np.zeros(shape, dtype=np.float32))

    def test_integer_rgb_rejected(self, tmp_path):
        with pytest.raises(TypeError, match="float"):
            write_exr(tmp_path / "a.exr", np.zeros((2, 2, 3), dtype=np.uint8))


class TestWriteExrHeader:
    def test_default_chromaticities_and_no_space_name(self, tmp_path, rgb):
        header = _header(write_exr(tmp_path / "a.exr", rgb))
        np.testing.assert_allclose(header["chromaticities"], REC709_D65_CHROMATICITIES, atol=1e-7)
        np.testing.assert_allclose(
            header["chromaticities"], (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290), atol=1e-7
        )
        assert "colourSpace" not in header and "colorInteropID" not in header  # only what the caller says
        assert header["compression"] == OpenEXR.ZIP_COMPRESSION
        assert [c.name for c in header["channels"]] == ["B", "G", "R"]

    def test_custom_chromaticities_and_provenance(self, tmp_path, rgb):
        p3 = (0.680, 0.320, 0.265, 0.690, 0.150, 0.060, 0.3127, 0.3290)
        attributes = {"phonglabScene": "scenes/teapot.toml", "phonglabVersion": "0.1.0"}
        write_exr(
            tmp_path / "a.exr", rgb, chromaticities=p3, colour_space="lin_p3d65",
            attributes=attributes,
        )
        header = _header(tmp_path / "a.exr")
        np.testing.assert_allclose(header["chromaticities"], p3, atol=1e-7)
        assert header["colourSpace"] == "lin_p3d65"
        for key, value in attributes.items():
            assert header[key] == value

    def test_bad_chromaticities(self, tmp_path, rgb):
        with pytest.raises(ValueError, match="8 finite numbers"):
            write_exr(tmp_path / "a.exr", rgb, chromaticities=(0.64, 0.33))

    @pytest.mark.parametrize("key", ["compression", "chromaticities", "colourSpace", "channels", ""])
    def test_reserved_attribute_rejected(self, tmp_path, rgb, key):
        with pytest.raises(ValueError, match="reserved"):
            write_exr(tmp_path / "a.exr", rgb, attributes={key: "x"})

    def test_non_string_attribute_rejected(self, tmp_path, rgb):
        with pytest.raises(TypeError, match="str"):
            write_exr(tmp_path / "a.exr", rgb, attributes={"samples": 16})

    @pytest.mark.parametrize("name", sorted(COMPRESSIONS))
    def test_every_compression_writes_and_is_recorded(self, tmp_path, rgb, name):
        rgb = np.clip(rgb, -100.0, 100.0)
        write_exr(tmp_path / "c.exr", rgb, compression=name)
        assert _header(tmp_path / "c.exr")["compression"] == COMPRESSIONS[name]
        back, _, _ = read_exr(tmp_path / "c.exr")
        if name in LOSSLESS:
            np.testing.assert_array_equal(back, rgb)
        else:
            np.testing.assert_allclose(back, rgb, rtol=0.05, atol=0.05)

    def test_compression_is_case_insensitive(self, tmp_path, rgb):
        write_exr(tmp_path / "c.exr", rgb, compression="PIZ")
        assert _header(tmp_path / "c.exr")["compression"] == OpenEXR.PIZ_COMPRESSION

    def test_unknown_compression_lists_valid_names(self, tmp_path, rgb):
        with pytest.raises(ValueError, match=r"unknown EXR compression 'lzw'.*none.*zip.*piz.*dwaa"):
            write_exr(tmp_path / "c.exr", rgb, compression="lzw")
        assert list(tmp_path.iterdir()) == []


class TestLayers:
    def test_channel_names_and_values(self, tmp_path, rgb):
        h, w, _ = rgb.shape
        diffuse = rgb * 0.5
        normals = np.dstack([np.full((h, w), v, np.float32) for v in (0.0, 0.6, 0.8)])
        depth = np.arange(h * w, dtype=np.float32).reshape(h, w)
        clipped = (rgb > 1.0).any(axis=-1)
        write_exr(
            tmp_path / "l.exr", rgb,
            layers={
                "diffuse": (diffuse, ("R", "G", "B")),
                "N": (normals, ("X", "Y", "Z")),
                "Z": (depth, None),
                "clipped": (clipped, None),
            },
        )
        raw = _raw_channels(tmp_path / "l.exr")
        assert set(raw) == {
            "R", "G", "B", "diffuse.R", "diffuse.G", "diffuse.B", "N.X", "N.Y", "N.Z", "Z", "clipped",
        }
        np.testing.assert_array_equal(raw["diffuse.G"], diffuse[..., 1])
        np.testing.assert_array_equal(raw["N.Z"], 0.8 * np.ones((h, w), np.float32))
        np.testing.assert_array_equal(raw["Z"], depth)
        assert raw["clipped"].dtype == np.uint32
        np.testing.assert_array_equal(raw["clipped"], clipped.astype(np.uint32))

    def test_read_returns_layers_in_write_form(self, tmp_path, rgb):
        normals = rgb[..., ::-1].copy()
        layers = {"N": (normals, ("X", "Y", "Z")), "Z": (rgb[..., :1], None),
                  "spec": (rgb, ("R", "G", "B"))}
        write_exr(tmp_path / "l.exr", rgb, layers=layers)
        back, header, read_layers = read_exr(tmp_path / "l.exr")
        np.testing.assert_array_equal(back, rgb)
        assert set(read_layers) == {"N", "Z", "spec"}
        assert read_layers["N"][1] == ("X", "Y", "Z")
        assert read_layers["spec"][1] == ("R", "G", "B")  # canonical order, not EXR's sorted B, G, R
        assert read_layers["Z"][1] is None and read_layers["Z"][0].shape == rgb.shape[:2] + (1,)
        np.testing.assert_array_equal(read_layers["N"][0], normals)
        np.testing.assert_array_equal(read_layers["spec"][0], rgb)
        # and what read_exr returns can be written again unchanged
        write_exr(tmp_path / "again.exr", back, layers=read_layers)
        assert set(_raw_channels(tmp_path / "again.exr")) == set(_raw_channels(tmp_path / "l.exr"))

    def test_infinite_depth_allowed_and_not_clamped_in_half(self, tmp_path, rgb):
        depth = np.full(rgb.shape[:2], np.inf, dtype=np.float32)
        depth[0, 0] = 1e5
        with pytest.warns(RuntimeWarning, match="^1 value outside"):
            write_exr(tmp_path / "z.exr", np.clip(rgb, -10, 10), half=True, layers={"Z": (depth, None)})
        z = _raw_channels(tmp_path / "z.exr")["Z"]
        assert z[0, 0] == 65504.0 and np.isposinf(z[1:, 1:]).all()

    @pytest.mark.parametrize(
        ("layers", "match"),
        [
            ({"N": (np.zeros((6, 9, 3)), ("X", "Y"))}, "3 channels but 2 names"),
            ({"N": (np.zeros((6, 9, 3)), None)}, "give their names"),
            ({"N": (np.zeros((5, 9, 3)), ("X", "Y", "Z"))}, "must have shape"),
            ({"N": (np.zeros((6, 9, 1)), ("X.Y",))}, "without '.'"),
            ({"R": (np.zeros((6, 9)), None)}, "already exists"),
            ({"a": (np.zeros((6, 9)), ("b",)), "a.b": (np.zeros((6, 9)), None)}, "already exists"),
            ({"": (np.zeros((6, 9)), None)}, "non-empty"),
            ({"Z": (np.full((6, 9), np.nan), None)}, "NaN"),
            ({"id": (-np.ones((6, 9), int), None)}, ">= 0"),
        ],
    )
    def test_malformed_layers_rejected(self, tmp_path, rgb, layers, match):
        with pytest.raises(ValueError, match=match):
            write_exr(tmp_path / "l.exr", rgb, layers=layers)
        assert list(tmp_path.iterdir()) == []


class TestReadExr:
    def test_returns_float32_rgb_and_header(self, tmp_path, rgb):
        rgb = np.clip(rgb, -1000.0, 1000.0)
        write_exr(tmp_path / "a.exr", rgb, half=True, attributes={"note": "hello"})
        back, header, layers = read_exr(tmp_path / "a.exr")
        assert back.dtype == np.float32 and back.shape == rgb.shape
        np.testing.assert_array_equal(back, rgb.astype(np.float16).astype(np.float32))
        assert header["note"] == "hello"
        assert layers == {}

    def test_missing_file(self, tmp_path):
        path = tmp_path / "nope.exr"
        with pytest.raises(ValueError, match="nope.exr") as info:
            read_exr(path)
        assert "\n" not in str(info.value)

    def test_not_an_exr(self, tmp_path):
        path = tmp_path / "fake.exr"
        path.write_text("this is not an image\n")
        with pytest.raises(ValueError, match=r"fake\.exr: not an OpenEXR file") as info:
            read_exr(path)
        assert "\n" not in str(info.value)

    def test_truncated_exr(self, tmp_path, rgb):
        path = write_exr(tmp_path / "t.exr", rgb, compression="none")
        path.write_bytes(path.read_bytes()[:400])
        with pytest.raises(ValueError, match=r"t\.exr") as info:
            read_exr(path)
        assert "\n" not in str(info.value)

    def test_no_rgb_channels(self, tmp_path):
        path = tmp_path / "luma.exr"
        OpenEXR.File({"type": OpenEXR.scanlineimage}, {"Y": np.ones((2, 2), np.float32)}).write(str(path))
        with pytest.raises(ValueError, match=r"luma\.exr: EXR has no R, G, B channels \(channels: Y\)"):
            read_exr(path)


def _first_chunk(data: bytes) -> int:
    """The file offset of the first chunk (the first entry of the first part's offset table)."""
    parsed = exr_bytes.parse(data)
    return struct.unpack_from("<Q", data, len(data) - len(parsed.rest))[0]


class TestReadExrHostileFiles:
    """Corrupt and odd files: one-line errors naming the file, nothing printed by the OpenEXR library."""

    def test_truncated_file_is_bad_input_without_library_output(self, tmp_path, rgb, capfd):
        path = write_exr(tmp_path / "t.exr", rgb, compression="none")
        path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])
        with pytest.raises(InputError, match=r"t\.exr: cannot read EXR") as info:
            read_exr(path)
        assert "\n" not in str(info.value)
        assert capfd.readouterr().err == ""

    def test_bad_part_index_in_a_chunk(self, tmp_path, rgb, capfd):
        path = write_exr(tmp_path / "p.exr", rgb, layers={"Z": (rgb[..., 0], None)}, parts=True)
        data = bytearray(path.read_bytes())
        at = _first_chunk(bytes(data))
        data[at: at + 4] = struct.pack("<i", 7)  # the part number a multi-part chunk starts with
        path.write_bytes(bytes(data))
        # OpenEXR prints the corrupt leader on stderr and returns the other part's channels alone
        with pytest.raises(InputError, match=r"p\.exr: cannot read EXR \(EXR_ERR_BAD_CHUNK_LEADER: .*part says 7"):
            read_exr(path)
        assert capfd.readouterr().err == ""

    def test_missing_channel_in_the_header(self, tmp_path, rgb, capfd):
        path = write_exr(tmp_path / "g.exr", rgb, compression="none")
        parsed = exr_bytes.parse(path.read_bytes())
        channels = parsed.attribute("channels")
        channels.value = exr_bytes.chlist([c for c in exr_bytes.channels_of(channels.value) if c[0] != "G"])
        path.write_bytes(parsed.to_bytes())
        with pytest.raises(InputError, match=r"g\.exr: (cannot read EXR|EXR has no G channel)"):
            read_exr(path)
        assert capfd.readouterr().err == ""

    def test_huge_data_window_is_refused_from_the_header(self, tmp_path, rgb):
        path = write_exr(tmp_path / "h.exr", rgb)
        parsed = exr_bytes.parse(path.read_bytes())
        parsed.attribute("dataWindow").value = exr_bytes.box2i(0, 0, 99_999, 99_999)
        path.write_bytes(parsed.to_bytes())
        # 10^10 pixels × 3 channels × 4 bytes = 111.8 GiB; refused before decoding, not a MemoryError
        with pytest.raises(InputError, match=r"h\.exr: dataWindow: decoding it needs 111\.8 GiB") as info:
            read_exr(path)
        assert info.value.key == "dataWindow"

    def test_dev_zero(self):
        with pytest.raises(InputError, match=r"^/dev/zero: not a regular file \(a character device\)"):
            read_exr("/dev/zero")

    def test_fifo_does_not_block(self, tmp_path):
        os.mkfifo(tmp_path / "f.exr")
        with pytest.raises(InputError, match=r"f\.exr: not a regular file \(a FIFO\)"):
            read_exr(tmp_path / "f.exr")


class TestWriteExrFullDisk:
    def test_full_disk_is_an_os_error_about_the_file_and_leaves_nothing(self, tmp_path, rgb, monkeypatch):
        class FullDisk:
            def write(self, name: str) -> None:  # as OpenEXR fails on a full disk, part of the file written
                with open(name, "wb") as stream:
                    stream.write(b"v/1\x01partial")
                raise RuntimeError(f'Failed to write pixel data to image file "{name}". No space left on device.')

        monkeypatch.setattr("phonglab.io.exr._exr_file", lambda *args: FullDisk())
        (tmp_path / "a.exr").write_bytes(b"old")
        with pytest.raises(OSError) as info:
            write_exr(tmp_path / "a.exr", rgb)
        assert info.value.filename == str(tmp_path / "a.exr")
        assert info.value.strerror == ("cannot write the EXR file (Failed to write pixel data to image file "
                                       f'"{tmp_path / "a.exr"}". No space left on device.)')
        assert sorted(p.name for p in tmp_path.iterdir()) == ["a.exr"]
        assert (tmp_path / "a.exr").read_bytes() == b"old"

    def test_on_a_full_tmpfs(self, tmp_path, rgb):
        folder = tmp_path / "small"
        folder.mkdir()
        mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16k", "tmpfs", str(folder)],
                                 capture_output=True, check=False).returncode == 0
        if not mounted:
            pytest.skip("cannot mount a tmpfs here (needs root in a namespace that allows it)")
        try:
            big = np.random.default_rng(1).random((64, 64, 3)).astype(np.float32)
            with pytest.raises(OSError, match="No space left on device") as info:
                write_exr(folder / "a.exr", big, compression="none")
            assert info.value.filename == str(folder / "a.exr")
            assert list(folder.iterdir()) == []
        finally:
            subprocess.run(["umount", str(folder)], check=True)


@pytest.mark.skipif(EXRHEADER is None, reason="exrheader (openexr-tools) is not installed")
class TestExrheader:
    def test_header_lists_channels_compression_chromaticities(self, tmp_path, rgb):
        path = write_exr(
            tmp_path / "a.exr", rgb, interop_id="lin_rec709_scene",
            attributes={"phonglabScene": "default.toml"},
            layers={"Z": (rgb[..., 0], None)},
        )
        out = subprocess.run(
            [EXRHEADER, str(path)], capture_output=True, text=True, check=True
        ).stdout
        for channel in ("R", "G", "B", "Z"):
            assert f"    {channel}, 32-bit floating-point, sampling 1 1" in out
        assert "compression (type compression): zip" in out
        assert "chromaticities (type chromaticities):" in out
        assert "red   (0.64 0.33)" in out
        assert "green (0.3 0.6)" in out
        assert "blue  (0.15 0.06)" in out
        assert "white (0.3127 0.329)" in out
        assert 'colorInteropID (type string): "lin_rec709_scene"' in out
        assert 'phonglabScene (type string): "default.toml"' in out

    def test_half_channels(self, tmp_path, rgb):
        path = write_exr(tmp_path / "h.exr", np.clip(rgb, -1, 1), half=True, compression="piz")
        out = subprocess.run([EXRHEADER, str(path)], capture_output=True, text=True, check=True).stdout
        assert "    R, 16-bit floating-point, sampling 1 1" in out
        assert "compression (type compression): piz" in out


class TestColourInteropID:
    @pytest.mark.parametrize("interop_id", ["lin_rec709_scene", "lin_ap1_scene", "lin_rec2020_scene",
                                            "lin_p3d65_scene"])
    def test_openimageio_reads_it_as_its_colour_space(self, tmp_path, interop_id):
        import OpenImageIO as oiio

        path = write_exr(tmp_path / "a.exr", np.ones((2, 3, 3), np.float32), interop_id=interop_id)
        image = oiio.ImageInput.open(str(path))
        try:
            assert image.spec().getattribute("oiio:ColorSpace") == interop_id
        finally:
            image.close()

    def test_none_writes_no_attribute(self, tmp_path):
        path = write_exr(tmp_path / "a.exr", np.ones((2, 3, 3), np.float32), interop_id=None)
        assert "colorInteropID" not in read_exr(path)[1]

    def test_reserved_for_provenance(self, tmp_path):
        with pytest.raises(ValueError, match="colorInteropID"):
            write_exr(tmp_path / "a.exr", np.ones((2, 3, 3), np.float32), attributes={"colorInteropID": "x"})


class TestLayersForCompositing:
    @staticmethod
    def _layers(height=4, width=5):
        rng = np.random.default_rng(5)
        position = (10.0 + rng.random((height, width, 3))).astype(np.float32)
        return {"A": (np.full((height, width), 0.5, np.float32), None),
                "diffuse": (rng.random((height, width, 3)).astype(np.float32), ("R", "G", "B")),
                "P": (position, ("X", "Y", "Z")), "Z": (position[..., 2], None)}

    def test_half_keeps_float_layers_exact(self, tmp_path):
        layers = self._layers()
        path = write_exr(tmp_path / "a.exr", np.ones((4, 5, 3), np.float32), half=True, layers=layers,
                         float_layers=("P", "Z"))
        _, _, back = read_exr(path)
        assert back["P"][0].dtype == np.float32 and back["Z"][0].dtype == np.float32
        np.testing.assert_array_equal(back["P"][0], layers["P"][0])
        assert back["diffuse"][0].dtype == np.float16 and back["A"][0].dtype == np.float16

    def test_two_parts_round_trip_and_read_by_openimageio(self, tmp_path):
        import OpenImageIO as oiio

        layers = self._layers()
        rgb = np.full((4, 5, 3), 0.25, np.float32)
        path = write_exr(tmp_path / "a.exr", rgb, layers=layers, parts=True, interop_id="lin_ap1_scene")
        back_rgb, _, back = read_exr(path)
        np.testing.assert_array_equal(back_rgb, rgb)
        for name, (array, _) in layers.items():
            np.testing.assert_array_equal(back[name][0].reshape(array.shape), array)
        image = oiio.ImageInput.open(str(path))
        try:
            assert image.spec().channelnames == ("R", "G", "B", "A")
            assert image.spec().alpha_channel == 3
            assert image.spec().getattribute("oiio:ColorSpace") == "lin_ap1_scene"
            assert image.seek_subimage(1, 0)
            assert set(image.spec().channelnames) == {"diffuse.R", "diffuse.G", "diffuse.B", "P.X", "P.Y", "P.Z", "Z"}
            assert image.spec().z_channel >= 0
        finally:
            image.close()


class TestMatrixAttributes:
    def test_written_as_m44f_in_imath_layout(self, tmp_path, rgb):
        matrix = np.arange(16, dtype=np.float64).reshape(4, 4) / 8
        path = write_exr(tmp_path / "m.exr", rgb, matrices={"worldToCamera": matrix})
        stored = _header(path)["worldToCamera"]
        assert stored.dtype == np.float32  # M44f, not M44d
        np.testing.assert_array_equal(stored, matrix)  # row-major: stored[3] is the translation row

    @pytest.mark.parametrize("name, value", [("worldToNDC", np.eye(3)), ("worldToNDC", np.full((4, 4), np.inf)),
                                             ("channels", np.eye(4)), ("", np.eye(4))])
    def test_bad_matrices_are_refused(self, tmp_path, rgb, name, value):
        with pytest.raises(ValueError, match="matrix|reserved"):
            write_exr(tmp_path / "m.exr", rgb, matrices={name: value})
        assert not (tmp_path / "m.exr").exists()


class TestWithStringValues:
    """New values for string attributes in an encoded file: the bytes write_exr writes with those values."""

    SHA_A, SHA_B = "a" * 64, "0123456789abcdef" * 4

    @pytest.mark.parametrize("options", [
        {},
        {"half": True, "compression": "piz"},
        {"layers": {"Z": (np.ones((6, 9)), None), "N": (np.zeros((6, 9, 3)), ("X", "Y", "Z"))}, "parts": True},
    ], ids=["one part", "half piz", "two parts"])
    def test_the_bytes_of_writing_with_the_new_values(self, tmp_path, rgb, options):
        def written(name, sha):
            attributes = {"phonglab:scene_sha256": sha, "phonglab:mode": "rgb"}
            return write_exr(tmp_path / name, np.clip(rgb, -100, 100), attributes=attributes, **options).read_bytes()

        first, second = written("a.exr", self.SHA_A), written("b.exr", self.SHA_B)
        assert first != second
        assert with_string_values(first, {"phonglab:scene_sha256": self.SHA_B}) == second
        path = tmp_path / "c.exr"
        path.write_bytes(with_string_values(first, {"phonglab:scene_sha256": self.SHA_B}))
        exr = OpenEXR.File(str(path))
        assert [part.header["phonglab:scene_sha256"] for part in exr.parts] == [self.SHA_B] * len(exr.parts)
        np.testing.assert_array_equal(read_exr(path)[0], read_exr(tmp_path / "b.exr")[0])

    def test_a_value_of_another_length_is_refused(self, tmp_path, rgb):
        data = write_exr(tmp_path / "a.exr", rgb, attributes={"phonglab:mode": "rgb"}).read_bytes()
        with pytest.raises(ValueError, match=r"'phonglab:mode': the new value has 8 bytes, the old one 3"):
            with_string_values(data, {"phonglab:mode": "spectral"})
        with pytest.raises(ValueError, match=r"'phonglab:mode': the new value has 4 bytes, the old one 3"):
            with_string_values(data, {"phonglab:mode": "rgé"})  # three characters, four bytes in UTF-8

    def test_an_attribute_that_is_missing_or_not_a_string_is_refused(self, tmp_path, rgb):
        data = write_exr(tmp_path / "a.exr", rgb).read_bytes()
        with pytest.raises(ValueError, match=r"has no string attribute phonglab:mode"):
            with_string_values(data, {"phonglab:mode": "rgb"})
        with pytest.raises(ValueError, match=r"'lineOrder' is a lineOrder, not a string"):
            with_string_values(data, {"lineOrder": "x"})

    def test_what_is_not_a_whole_exr_header_is_refused(self, tmp_path, rgb):
        data = write_exr(tmp_path / "a.exr", rgb, attributes={"phonglab:mode": "rgb"}).read_bytes()
        with pytest.raises(ValueError, match="not an OpenEXR file"):
            with_string_values(b"\x89PNG\r\n\x1a\n", {})
        with pytest.raises(ValueError, match="runs past the end of the file"):
            with_string_values(data[:60], {"phonglab:mode": "xyz"})

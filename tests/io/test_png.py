"""Tests for phonglab.io.png, checked with pypng and with an independent zlib-level decoder."""

from __future__ import annotations

import struct
import warnings
import zlib
from pathlib import Path

import numpy as np
import png as pypng
import pytest

from phonglab.display import display_clip, quantize
from phonglab.io.png import read_png, write_png

with warnings.catch_warnings():
    # colour-science warns at import time about optional plotting dependencies.
    warnings.simplefilter("ignore")
    import colour

SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    """Split a PNG into (type, payload) chunks, checking signature and every CRC."""
    assert data[:8] == SIGNATURE
    chunks, offset = [], 8
    while offset < len(data):
        (length,) = struct.unpack(">I", data[offset : offset + 4])
        kind = data[offset + 4 : offset + 8]
        payload = data[offset + 8 : offset + 8 + length]
        (crc,) = struct.unpack(">I", data[offset + 8 + length : offset + 12 + length])
        assert crc == zlib.crc32(kind + payload), f"bad CRC in {kind!r}"
        chunks.append((kind, payload))
        offset += 12 + length
    return chunks


def _paeth(a: int, b: int, c: int) -> int:
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def _decode_rgb(data: bytes) -> np.ndarray:
    """Decode a non-interlaced 8/16-bit RGB PNG with zlib and the five PNG filters."""
    chunks = _chunks(data)
    width, height, depth, colour_type, _, _, interlace = struct.unpack(">IIBBBBB", chunks[0][1])
    assert colour_type == 2 and interlace == 0 and depth in (8, 16)
    bpp = 3 * depth // 8
    stride = width * bpp
    raw = zlib.decompress(b"".join(p for k, p in chunks if k == b"IDAT"))
    previous = bytearray(stride)
    rows = []
    for y in range(height):
        line = raw[y * (stride + 1) : (y + 1) * (stride + 1)]
        kind, row = line[0], bytearray(line[1:])
        for x in range(stride):
            a = row[x - bpp] if x >= bpp else 0
            b = previous[x]
            c = previous[x - bpp] if x >= bpp else 0
            predictor = (0, a, b, (a + b) // 2, _paeth(a, b, c))[kind]
            row[x] = (row[x] + predictor) & 0xFF
        rows.append(bytes(row))
        previous = row
    dtype = ">u1" if depth == 8 else ">u2"
    return np.frombuffer(b"".join(rows), dtype=dtype).reshape(height, width, 3).astype(
        np.uint8 if depth == 8 else np.uint16
    )


def _linear_test_image() -> np.ndarray:
    """A (5, 64, 3) image: ramps over [0, 1.5] with the three channels offset."""
    ramp = np.linspace(0.0, 1.5, 64)
    image = np.stack([ramp, ramp[::-1], np.full(64, 0.18)], axis=-1)
    return np.stack([image * s for s in (0.0, 0.01, 0.25, 1.0, 4.0)])


@pytest.fixture(params=[8, 16], ids=["8bit", "16bit"])
def bits(request):
    return request.param


class TestWritePng:
    def test_pixels_match_independent_reference(self, tmp_path, bits):
        linear = _linear_test_image()
        codes = quantize(display_clip(linear), bits)
        write_png(tmp_path / "a.png", codes)
        data = (tmp_path / "a.png").read_bytes()

        maxval = 2**bits - 1
        reference = colour.cctf_encoding(np.clip(linear, 0.0, 1.0), function="sRGB")
        expected = np.floor(reference * maxval + 0.5)

        decoded = _decode_rgb(data)
        assert decoded.dtype == codes.dtype
        np.testing.assert_array_equal(decoded, codes)
        assert np.abs(decoded.astype(np.int64) - expected).max() <= 1

        width, height, rows, info = pypng.Reader(bytes=data).read()
        assert (width, height, info["bitdepth"], info["planes"]) == (64, 5, bits, 3)
        via_pypng = np.array([list(r) for r in rows]).reshape(5, 64, 3)
        np.testing.assert_array_equal(via_pypng, codes)

    def test_known_code_values(self, tmp_path):
        # 18 % grey is sRGB 0.46136 -> code 118 at 8 bits, 30235 at 16 bits.
        grey = np.full((1, 1, 3), 0.18)
        write_png(tmp_path / "g8.png", quantize(display_clip(grey), 8))
        write_png(tmp_path / "g16.png", quantize(display_clip(grey), 16))
        assert _decode_rgb((tmp_path / "g8.png").read_bytes())[0, 0, 0] == 118
        assert _decode_rgb((tmp_path / "g16.png").read_bytes())[0, 0, 0] == 30235

    def test_chunk_order_srgb_before_idat(self, tmp_path, bits):
        codes = np.zeros((2, 3, 3), dtype=np.uint8 if bits == 8 else np.uint16)
        write_png(tmp_path / "a.png", codes, text={"Software": "phonglab 0.1.0"})
        kinds = [k for k, _ in _chunks((tmp_path / "a.png").read_bytes())]
        assert kinds[0] == b"IHDR" and kinds[-1] == b"IEND"
        first_idat = kinds.index(b"IDAT")
        assert kinds.index(b"sRGB") < first_idat
        assert kinds.index(b"tEXt") < first_idat
        assert kinds.count(b"sRGB") == 1

    def test_colour_chunk_payloads(self, tmp_path):
        write_png(tmp_path / "a.png", np.zeros((1, 1, 3), np.uint8))
        chunks = dict(_chunks((tmp_path / "a.png").read_bytes()))
        assert chunks[b"sRGB"] == b"\x00"  # rendering intent 0: perceptual
        assert struct.unpack(">I", chunks[b"gAMA"]) == (45455,)
        assert struct.unpack(">8I", chunks[b"cHRM"]) == (
            31270, 32900, 64000, 33000, 30000, 60000, 15000, 6000,
        )
        width, height, depth, colour_type = struct.unpack(">IIBB", chunks[b"IHDR"][:10])
        assert (width, height, depth, colour_type) == (1, 1, 8, 2)

    def test_text_chunks(self, tmp_path):
        text = {"phonglabScene": "scenes/teapot.toml", "Comment": "ev=+1\nclip", "Author": "Zoë"}
        write_png(tmp_path / "a.png", np.zeros((1, 2, 3), np.uint8), text=text)
        payloads = [p for k, p in _chunks((tmp_path / "a.png").read_bytes()) if k == b"tEXt"]
        assert b"phonglabScene\x00scenes/teapot.toml" in payloads
        assert b"Comment\x00ev=+1\nclip" in payloads
        assert "Author\x00Zoë".encode("latin-1") in payloads

    def test_non_latin1_text_goes_to_itxt(self, tmp_path):
        write_png(tmp_path / "a.png", np.zeros((1, 1, 3), np.uint8), text={"Title": "Φong → sRGB"})
        chunks = _chunks((tmp_path / "a.png").read_bytes())
        itxt = [p for k, p in chunks if k == b"iTXt"]
        assert itxt == [b"Title\x00\x00\x00\x00\x00" + "Φong → sRGB".encode()]

    @pytest.mark.parametrize("key", ["", " lead", "trail ", "two  spaces", "x" * 80, "tab\there", "κ"])
    def test_bad_keyword(self, tmp_path, key):
        with pytest.raises(ValueError, match="keyword"):
            write_png(tmp_path / "a.png", np.zeros((1, 1, 3), np.uint8), text={key: "v"})
        assert list(tmp_path.iterdir()) == []

    def test_nul_in_value_rejected(self, tmp_path):
        with pytest.raises(ValueError, match="NUL"):
            write_png(tmp_path / "a.png", np.zeros((1, 1, 3), np.uint8), text={"k": "a\0b"})

    @pytest.mark.parametrize("dtype", [np.float32, np.int16, np.uint32])
    def test_dtype_must_be_uint8_or_uint16(self, tmp_path, dtype):
        with pytest.raises(TypeError, match="uint8 or uint16"):
            write_png(tmp_path / "a.png", np.zeros((1, 1, 3), dtype))

    @pytest.mark.parametrize("shape", [(2, 2), (2, 2, 4), (0, 2, 3)])
    def test_shape_must_be_h_w_3(self, tmp_path, shape):
        with pytest.raises(ValueError, match="shape"):
            write_png(tmp_path / "a.png", np.zeros(shape, np.uint8))

    def test_failure_while_writing_keeps_existing_file(self, tmp_path, monkeypatch):
        path = tmp_path / "a.png"
        write_png(path, np.full((2, 2, 3), 7, np.uint8))
        before = path.read_bytes()

        def broken(self, data):
            with open(self, "wb") as stream:
                stream.write(data[:20])
            raise OSError("device full")

        monkeypatch.setattr(Path, "write_bytes", broken)
        with pytest.raises(OSError, match="device full"):
            write_png(path, np.full((2, 2, 3), 200, np.uint8))
        assert path.read_bytes() == before
        assert [p.name for p in tmp_path.iterdir()] == ["a.png"]


class TestReadPng:
    def test_round_trip(self, tmp_path, bits):
        codes = quantize(display_clip(_linear_test_image()), bits)
        text = {"phonglabScene": "default.toml", "Title": "Φong"}
        write_png(tmp_path / "a.png", codes, text=text)
        image, read_text, has_srgb = read_png(tmp_path / "a.png")
        assert image.dtype == codes.dtype
        np.testing.assert_array_equal(image, codes)
        assert read_text == text
        assert has_srgb is True

    def test_untagged_png(self, tmp_path):
        path = tmp_path / "plain.png"
        with open(path, "wb") as stream:
            pypng.Writer(2, 1, greyscale=False).write(stream, [[1, 2, 3, 4, 5, 6]])
        image, text, has_srgb = read_png(path)
        np.testing.assert_array_equal(image, [[[1, 2, 3], [4, 5, 6]]])
        assert text == {} and has_srgb is False

    def test_greyscale_expanded_to_rgb(self, tmp_path):
        path = tmp_path / "grey.png"
        with open(path, "wb") as stream:
            pypng.Writer(3, 1, greyscale=True, bitdepth=16).write(stream, [[0, 1000, 65535]])
        image, _, _ = read_png(path)
        assert image.dtype == np.uint16
        np.testing.assert_array_equal(image[0], [[0] * 3, [1000] * 3, [65535] * 3])

    def test_low_bit_depth_rescaled_to_8_bits(self, tmp_path):
        path = tmp_path / "grey2.png"
        with open(path, "wb") as stream:
            pypng.Writer(4, 1, greyscale=True, bitdepth=2).write(stream, [[0, 1, 2, 3]])
        image, _, _ = read_png(path)
        assert image.dtype == np.uint8
        np.testing.assert_array_equal(image[0, :, 0], [0, 85, 170, 255])

    def test_alpha_rejected(self, tmp_path):
        path = tmp_path / "rgba.png"
        with open(path, "wb") as stream:
            pypng.Writer(1, 1, greyscale=False, alpha=True).write(stream, [[1, 2, 3, 4]])
        with pytest.raises(ValueError, match=r"rgba\.png: PNG has an alpha channel"):
            read_png(path)

    def test_missing_file(self, tmp_path):
        with pytest.raises(ValueError, match=r"nope\.png") as info:
            read_png(tmp_path / "nope.png")
        assert "\n" not in str(info.value)

    def test_not_a_png(self, tmp_path):
        path = tmp_path / "fake.png"
        path.write_text("GIF89a, honestly\n")
        with pytest.raises(ValueError, match=r"fake\.png: not a valid PNG") as info:
            read_png(path)
        assert "\n" not in str(info.value)

    def test_corrupt_crc(self, tmp_path):
        path = tmp_path / "bad.png"
        write_png(path, np.zeros((2, 2, 3), np.uint8))
        data = bytearray(path.read_bytes())
        data[-20] ^= 0xFF  # inside the IDAT payload
        path.write_bytes(bytes(data))
        with pytest.raises(ValueError, match=r"bad\.png"):
            read_png(path)


def _smooth_image(height: int = 120, width: int = 160) -> np.ndarray:
    """(H, W, 3) linear RGB like a render: smooth shading, a few hard edges and a little noise."""
    y, x = np.mgrid[0:height, 0:width] / max(height, width)
    shading = 0.5 + 0.5 * np.cos(6 * x) * np.sin(4 * y)
    disc = ((x - 0.5) ** 2 + (y - 0.4) ** 2 < 0.04).astype(float)
    rgb = np.stack([shading, 0.6 * shading + 0.3 * disc, 0.2 + 0.1 * disc], axis=-1)
    return rgb + np.random.default_rng(7).normal(0.0, 0.002, rgb.shape)


def _oiio_write(path: Path, codes: np.ndarray) -> None:
    import OpenImageIO as oiio

    output = oiio.ImageOutput.create(str(path))
    kind = oiio.UINT16 if codes.dtype == np.uint16 else oiio.UINT8
    output.open(str(path), oiio.ImageSpec(codes.shape[1], codes.shape[0], 3, kind))
    output.write_image(codes)
    output.close()


class TestEncoderAndTags:
    @pytest.mark.parametrize(
        ("encoding", "cicp", "oiio_space", "has_srgb"),
        [("srgb", (1, 13, 0, 1), "srgb_rec709_scene", True),
         ("gamma2.2", (1, 4, 0, 1), "g22_rec709_scene", False),
         ("display-p3", (12, 13, 0, 1), "srgb_p3d65_scene", False)],
    )
    def test_cicp_read_by_openimageio(self, tmp_path, encoding, cicp, oiio_space, has_srgb):
        import OpenImageIO as oiio

        codes = quantize(display_clip(_smooth_image(8, 9)), 16)
        path = write_png(tmp_path / "a.png", codes, encoding=encoding)
        chunks = _chunks(path.read_bytes())
        kinds = [k for k, _ in chunks]
        assert tuple(dict(chunks)[b"cICP"]) == cicp
        assert kinds.index(b"cICP") < kinds.index(b"IDAT")
        assert (b"sRGB" in kinds) == has_srgb
        image = oiio.ImageInput.open(str(path))
        try:
            assert image.spec().getattribute("oiio:ColorSpace") == oiio_space
            assert np.array_equal(image.read_image(format=oiio.UINT16), codes)
        finally:
            image.close()

    @pytest.mark.parametrize(
        ("interop_id", "cicp", "gama", "oiio_space"),
        [("srgb_rec709_display", (1, 13, 0, 1), 45455, "srgb_rec709_scene"),
         ("srgb_p3d65_display", (12, 13, 0, 1), 45455, "srgb_p3d65_scene"),
         ("g24_rec709_display", (1, 1, 0, 1), 41667, "g24_rec709_display"),
         ("g26_p3d65_display", (12, 17, 0, 1), 38462, "g26_p3d65_display"),
         ("pq_rec2020_display", (9, 16, 0, 1), None, "pq_rec2020_display"),
         ("pq_p3d65_display", (12, 16, 0, 1), None, "pq_p3d65_display"),
         ("hlg_rec2020_display", (9, 18, 0, 1), None, "hlg_rec2020_display")],
    )
    def test_display_colour_spaces_by_interop_id(self, tmp_path, interop_id, cicp, gama, oiio_space):
        """H.273 codes as the Color Interop Forum recommends them (Blender writes the same); OIIO names them."""
        import OpenImageIO as oiio

        codes = quantize(display_clip(_smooth_image(8, 9)), 16)
        path = write_png(tmp_path / "a.png", codes, encoding=interop_id)
        chunks = dict(_chunks(path.read_bytes()))
        assert tuple(chunks[b"cICP"]) == cicp
        assert (struct.unpack(">I", chunks[b"gAMA"])[0] if b"gAMA" in chunks else None) == gama
        assert (b"cHRM" in chunks) == (gama is not None) and (b"sRGB" in chunks) == (cicp == (1, 13, 0, 1))
        image = oiio.ImageInput.open(str(path))
        try:
            assert image.spec().getattribute("oiio:ColorSpace") == oiio_space
        finally:
            image.close()

    def test_no_colour_chunk_when_the_space_is_unknown(self, tmp_path):
        codes = quantize(display_clip(_smooth_image(4, 5)), 8)
        kinds = [k for k, _ in _chunks(write_png(tmp_path / "a.png", codes, encoding=None).read_bytes())]
        assert kinds == [b"IHDR", b"IDAT", b"IEND"]
        with pytest.raises(ValueError, match="pq_rec2020_display"):
            write_png(tmp_path / "b.png", codes, encoding="pq_rec2021_display")

    def test_every_filter_type_round_trips(self, tmp_path, bits):
        rng = np.random.default_rng(3)
        smooth = quantize(display_clip(_smooth_image(40, 50)), bits)
        noise = rng.integers(0, 2**bits, (10, 50, 3)).astype(smooth.dtype)
        flat = np.full((10, 50, 3), 2 ** (bits - 1), smooth.dtype)
        codes = np.concatenate([smooth, noise, flat, smooth[::-1, ::-1]])
        path = write_png(tmp_path / "a.png", codes)
        data = path.read_bytes()
        raw = zlib.decompress(b"".join(p for k, p in _chunks(data) if k == b"IDAT"))
        stride = codes.shape[1] * 3 * bits // 8 + 1
        used = {raw[y * stride] for y in range(codes.shape[0])}
        assert used == {0, 1, 2, 3, 4}
        assert np.array_equal(_decode_rgb(data), codes)
        assert np.array_equal(read_png(path)[0], codes)

    def test_each_row_gets_the_first_filter_of_least_signed_byte_sum(self, tmp_path, bits):
        """libpng's heuristic, recomputed from the spec for every row, across several of the encoder's blocks."""
        rng = np.random.default_rng(5)
        smooth = quantize(display_clip(_smooth_image(30, 3000)), bits)
        noise = rng.integers(0, 2**bits, (12, 3000, 3)).astype(smooth.dtype)
        codes = np.concatenate([smooth, noise, smooth[::-1]])
        data = write_png(tmp_path / "a.png", codes).read_bytes()
        raw = np.frombuffer(zlib.decompress(b"".join(p for k, p in _chunks(data) if k == b"IDAT")), np.uint8)
        bpp = 3 * bits // 8
        rows = np.ascontiguousarray(codes.astype(">u2" if bits == 16 else np.uint8)).view(np.uint8)
        rows = rows.reshape(codes.shape[0], -1).astype(np.int64)
        kinds = raw.reshape(codes.shape[0], -1)[:, 0]
        previous = np.zeros_like(rows[0])
        for row, kind in zip(rows, kinds, strict=True):
            left = np.concatenate([np.zeros(bpp, np.int64), row[:-bpp]])
            upper_left = np.concatenate([np.zeros(bpp, np.int64), previous[:-bpp]])
            estimate = left + previous - upper_left
            pa, pb, pc = (np.abs(estimate - v) for v in (left, previous, upper_left))
            paeth = np.where((pa <= pb) & (pa <= pc), left, np.where(pb <= pc, previous, upper_left))
            predictors = (0, left, previous, (left + previous) // 2, paeth)
            costs = [np.minimum(f, 256 - f).sum() for f in ((row - p) % 256 for p in predictors)]
            assert kind == int(np.argmin(costs))
            previous = row
        assert np.array_equal(_decode_rgb(data), codes)

    def test_paeth_predictor_on_every_byte_triple(self):
        from phonglab.io.png import _paeth

        values = np.arange(256, dtype=np.uint8)
        a, b, c = (v.ravel() for v in np.meshgrid(values, values, values, indexing="ij"))
        wide = [v.astype(np.int16) for v in (a, b, c)]
        estimate = wide[0] + wide[1] - wide[2]
        pa, pb, pc = (np.abs(estimate - v) for v in wide)
        expected = np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))
        assert np.array_equal(_paeth(a, b, c), expected)

    def test_16_bit_size_close_to_libpng(self, tmp_path):
        codes = quantize(display_clip(_smooth_image(240, 320)), 16)
        ours = write_png(tmp_path / "ours.png", codes).stat().st_size
        _oiio_write(tmp_path / "libpng.png", codes)
        assert ours <= 1.2 * (tmp_path / "libpng.png").stat().st_size

"""PNG output and input of display-encoded images.

:func:`write_png` writes the integer code values it is given (quantize with
:func:`phonglab.display.quantize` first) as 8- or 16-bit RGB with its own
encoder: each row gets the PNG filter (None, Sub, Up, Average or Paeth) whose
output has the smallest sum of absolute values (libpng's heuristic), and the
filtered rows are deflated with zlib at level `ZLIB_LEVEL`. The colour chunks say how the values
are encoded:

==============  ==========================  ============================================
encoding        ``cICP`` (H.273 codes)      classic chunks (for decoders without cICP)
==============  ==========================  ============================================
``srgb``        1 / 13 / 0 / 1              ``sRGB`` (perceptual), ``gAMA`` 1/2.2, ``cHRM``
``gamma2.2``    1 / 4 / 0 / 1               ``gAMA`` 1/2.2, Rec. 709 ``cHRM``
``display-p3``  12 / 13 / 0 / 1             ``gAMA`` 1/2.2, P3-D65 ``cHRM``
==============  ==========================  ============================================

``cICP`` (PNG third edition) takes precedence over the classic chunks in the
decoders that read it (Chromium, OpenImageIO 3), so they show the pixels
exactly; the ``sRGB`` chunk is written only where the curve is sRGB's with
Rec. 709 primaries. The PNG of an OpenColorIO display is tagged by the display's colour space instead
(its interop ID: `DISPLAY_TAGS`, PQ and HLG by ``cICP`` alone), or not at all where that space is unknown.
Provenance goes into text chunks. Chunk order: ``IHDR``,
``cICP``, ``sRGB``, ``gAMA``, ``cHRM``, text chunks, ``IDAT``, ``IEND``. The
file is written to a temporary name and renamed into place. :func:`read_png`
reads such files back.
"""

from __future__ import annotations

import os
import struct
import zlib
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import png as pypng
from numpy.typing import ArrayLike, NDArray

from .atomic import atomic_output

__all__ = ["DISPLAY_TAGS", "ENCODING_TAGS", "encode_png", "read_png", "write_png", "write_png_bytes"]

#: Rendering intent stored in the sRGB chunk: 0 = perceptual.
SRGB_RENDERING_INTENT = 0
#: gAMA value recommended with sRGB: 1/2.2 in units of 1e-5.
SRGB_GAMA = 45455
#: cHRM values recommended with sRGB (D65 white, Rec. 709 primaries), x and y in
#: units of 1e-5: white, red, green, blue.
SRGB_CHRM = (31270, 32900, 64000, 33000, 30000, 60000, 15000, 6000)
#: cHRM of Display P3 (P3 primaries, D65 white), in units of 1e-5.
P3_D65_CHRM = (31270, 32900, 68000, 32000, 26500, 69000, 15000, 6000)
#: zlib level of the IDAT stream: 4 deflates a filtered render 2-3× faster than libpng's default 6, for files
#: 5-15 % larger (measured on the default scene at 1920×1080, 8 and 16 bits: ``scripts/bench_png.py``).
ZLIB_LEVEL = 4

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_BITS = {np.dtype(np.uint8): 8, np.dtype(np.uint16): 16}
_TEXT_CHUNKS = (b"tEXt", b"zTXt", b"iTXt")


def _cicp(primaries: int, transfer: int) -> tuple[bytes, bytes]:
    """A ``cICP`` chunk: H.273 colour primaries and transfer characteristics, RGB (matrix 0), full range."""
    return b"cICP", bytes([primaries, transfer, 0, 1])


def _gama(exponent: float) -> tuple[bytes, bytes]:
    """A ``gAMA`` chunk for a pure power ``exponent`` display: 1/exponent in units of 1e-5."""
    return b"gAMA", struct.pack(">I", round(1e5 / exponent))


def _chrm(values: tuple[int, ...]) -> tuple[bytes, bytes]:
    return b"cHRM", struct.pack(">8I", *values)


_GAMA = (b"gAMA", struct.pack(">I", SRGB_GAMA))

ENCODING_TAGS: dict[str, list[tuple[bytes, bytes]]] = {
    "srgb": [_cicp(1, 13), (b"sRGB", bytes([SRGB_RENDERING_INTENT])), _GAMA, _chrm(SRGB_CHRM)],
    "gamma2.2": [_cicp(1, 4), _GAMA, _chrm(SRGB_CHRM)],
    "display-p3": [_cicp(12, 13), _GAMA, _chrm(P3_D65_CHRM)],
}
"""Encoding name → the colour chunks `write_png` puts before the pixels (see the module docstring)."""

DISPLAY_TAGS: dict[str, list[tuple[bytes, bytes]]] = {
    "srgb_rec709_display": ENCODING_TAGS["srgb"],
    "g22_rec709_display": ENCODING_TAGS["gamma2.2"],
    "srgb_p3d65_display": ENCODING_TAGS["display-p3"],
    "srgbe_p3d65_display": ENCODING_TAGS["display-p3"],  # extended sRGB P3: the same on [0, 1]
    "g24_rec709_display": [_cicp(1, 1), _gama(2.4), _chrm(SRGB_CHRM)],
    "g26_p3d65_display": [_cicp(12, 17), _gama(2.6), _chrm(P3_D65_CHRM)],
    "pq_rec2020_display": [_cicp(9, 16)],
    "pq_p3d65_display": [_cicp(12, 16)],
    "hlg_rec2020_display": [_cicp(9, 18)],
}
"""Display colour space (OCIO/Color Interop Forum interop ID) → its colour chunks, for OCIO displays.

The ``cICP`` codes follow the Color Interop Forum's recommendations (as Blender writes them): Rec.1886
(``g24``) as H.273 transfer 1 (BT.709), gamma 2.6 as 17 (SMPTE ST 428), PQ 16, HLG 18; primaries 1 (Rec.
709), 9 (Rec. 2020), 12 (P3-D65). A pure power also gets its ``gAMA`` (1/2.4, 1/2.6) and ``cHRM``; the HDR
transfers have no classic equivalent and get ``cICP`` alone.
"""


def _check_image(encoded_uint: ArrayLike) -> tuple[NDArray, int]:
    """Return the (H, W, 3) array and its bit depth (8 for uint8, 16 for uint16)."""
    array = np.asarray(encoded_uint)
    if array.ndim != 3 or array.shape[-1] != 3 or 0 in array.shape:
        raise ValueError(f"PNG image must have shape (H, W, 3), got {array.shape}")
    try:
        bits = _BITS[array.dtype]
    except KeyError:
        raise TypeError(
            f"PNG image must be uint8 or uint16 code values, got dtype {array.dtype}; "
            "use phonglab.display.quantize"
        ) from None
    return array, bits


def _keyword(key: str) -> bytes:
    """Encode a text-chunk keyword: 1-79 printable Latin-1 characters."""
    if not isinstance(key, str):
        raise TypeError(f"PNG text keyword must be str, got {type(key).__name__}")
    try:
        raw = key.encode("latin-1")
    except UnicodeEncodeError:
        raise ValueError(f"PNG text keyword {key!r} must be Latin-1") from None
    printable = all(32 <= b <= 126 or b >= 161 for b in raw)
    spaced = key != key.strip() or "  " in key
    if not 1 <= len(raw) <= 79 or not printable or spaced:
        raise ValueError(
            f"PNG text keyword {key!r} must be 1-79 printable Latin-1 characters "
            "without leading, trailing or double spaces"
        )
    return raw


def _text_chunk(key: str, value: str) -> tuple[bytes, bytes]:
    """Return a ``tEXt`` chunk, or ``iTXt`` (UTF-8) where the value is not Latin-1."""
    if not isinstance(value, str):
        raise TypeError(f"PNG text {key!r}: value must be str, got {type(value).__name__}")
    if "\0" in value:
        raise ValueError(f"PNG text {key!r}: value must not contain NUL characters")
    keyword = _keyword(key)
    try:
        return b"tEXt", keyword + b"\0" + value.encode("latin-1")
    except UnicodeEncodeError:
        # keyword, NUL, compression flag 0, method 0, empty language, NUL, empty
        # translated keyword, NUL, UTF-8 text.
        return b"iTXt", keyword + b"\0\0\0\0\0" + value.encode("utf-8")


def _colour_chunks(encoding: str | None) -> list[tuple[bytes, bytes]]:
    """The colour chunks for ``encoding``: a key of `ENCODING_TAGS` or `DISPLAY_TAGS`, or None for none."""
    if encoding is None:
        return []
    try:
        return ENCODING_TAGS.get(encoding) or DISPLAY_TAGS[encoding]
    except (KeyError, TypeError):
        listed = ", ".join([*ENCODING_TAGS, *DISPLAY_TAGS])
        raise ValueError(f"encoding: must be one of {listed}, got {encoding!r}") from None


_BLOCK_BYTES = 1 << 17
"""Bytes of scanlines filtered at a time: the candidates of a block stay in the CPU's cache."""


def _paeth(left: NDArray[np.uint8], up: NDArray[np.uint8], upper_left: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """The Paeth predictor (PNG specification 9.4), elementwise on bytes, in uint8 arithmetic.

    With ``p = a + b - c`` the distances are ``pa = |b - c|``, ``pb = |a - c|`` and ``pc = |(b - c) + (a - c)|``:
    ``pa + pb`` where ``b - c`` and ``a - c`` have the same sign (then ``pc`` is the largest and the nearer of
    ``a`` and ``b`` wins, ``a`` on a tie), else ``|pa - pb|`` (then ``a`` wins where ``2 pa <= pb``, ``b`` where
    ``2 pb <= pa``, ``c`` otherwise), so no value needs more than 8 bits.
    """
    a, b, c = left, up, upper_left
    pa = np.maximum(b, c) - np.minimum(b, c)
    pb = np.maximum(a, c) - np.minimum(a, c)
    same_sign = (b >= c) == (a >= c)
    use_a = (same_sign & (pa <= pb)) | (~same_sign & (pa <= pb >> 1))
    use_b = same_sign | (pb <= pa >> 1)
    mask_a, mask_b = np.negative(use_a.view(np.uint8)), np.negative(use_b.view(np.uint8))  # all ones where true
    chosen: NDArray[np.uint8] = (a & mask_a) | (~mask_a & ((b & mask_b) | (~mask_b & c)))  # bitwise, not np.where
    return chosen


def _signed_cost(filtered: NDArray[np.uint8]) -> NDArray[np.uint32]:
    """Per row, the sum of the bytes' magnitudes read as signed int8 (what libpng's filter heuristic sums)."""
    magnitude = np.abs(filtered.view(np.int8)).view(np.uint8)  # |-128| wraps to -128, which is 128 as uint8
    cost: NDArray[np.uint32] = magnitude.sum(axis=1, dtype=np.uint32)
    return cost


def _filter_block(padded: NDArray[np.uint8], bpp: int, out: NDArray[np.uint8]) -> None:
    """Filter the rows of one block into ``out`` ((n, B + 1): filter type byte, filtered bytes).

    ``padded`` is (n + 1, B + bpp): the row above the block (zeros above the image) then the block's rows,
    each behind ``bpp`` zero bytes (the "left" of a row's first pixel).
    """
    x, left = padded[1:, bpp:], padded[1:, :-bpp]
    up, upper_left = padded[:-1, bpp:], padded[:-1, :-bpp]
    average = (left & up) + ((left ^ up) >> 1)  # floor((left + up) / 2) without leaving 8 bits
    # uint8 arithmetic wraps modulo 256, as the filters are defined.
    candidates = (x, x - left, x - up, x - average, x - _paeth(left, up, upper_left))
    choice = np.argmin(np.stack([_signed_cost(candidate) for candidate in candidates]), axis=0)
    out[:, 0] = choice
    for kind, candidate in enumerate(candidates):
        chosen = choice == kind
        if chosen.any():
            out[chosen, 1:] = candidate[chosen]


def _filtered_rows(rows: NDArray[np.uint8], bpp: int) -> NDArray[np.uint8]:
    """Filter each row with the PNG filter whose output has the smallest sum of absolute (signed) bytes.

    Parameters
    ----------
    rows : numpy.ndarray, shape (H, B), uint8
        The raw scanlines (B bytes each, big-endian samples).
    bpp : int
        Bytes per complete pixel (3 for 8-bit RGB, 6 for 16-bit RGB): the distance of the "left" byte.

    Returns
    -------
    numpy.ndarray, shape (H, B + 1), uint8
        Each row prefixed with its filter type byte, as the IDAT stream holds them (the first of the lowest
        cost on a tie: None, Sub, Up, Average, Paeth). Filtered a block of rows at a time.
    """
    height, width = rows.shape
    padded = np.zeros((height + 1, width + bpp), np.uint8)
    padded[1:, bpp:] = rows
    out = np.empty((height, width + 1), np.uint8)
    step = max(1, _BLOCK_BYTES // width)
    for start in range(0, height, step):
        stop = min(start + step, height)
        _filter_block(padded[start:stop + 1], bpp, out[start:stop])
    return out


def _chunk(kind: bytes, data: bytes) -> bytes:
    """One PNG chunk: length, type, data, CRC-32 of type and data."""
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def _encode(array: NDArray, bits: int, extra: list[tuple[bytes, bytes]]) -> bytes:
    """The whole PNG file: signature, IHDR, ``extra`` chunks, one IDAT, IEND."""
    height, width, _ = array.shape
    samples = array.astype(">u2" if bits == 16 else np.uint8, copy=False)
    rows = np.ascontiguousarray(samples).view(np.uint8).reshape(height, -1)
    idat = zlib.compress(_filtered_rows(rows, 3 * bits // 8).data, ZLIB_LEVEL)
    header = struct.pack(">IIBBBBB", width, height, bits, 2, 0, 0, 0)  # colour type 2: RGB
    chunks = [(b"IHDR", header), *extra, (b"IDAT", idat), (b"IEND", b"")]
    return _PNG_SIGNATURE + b"".join(_chunk(kind, data) for kind, data in chunks)


def write_png(
    path: str | os.PathLike[str],
    encoded_uint: ArrayLike,
    *,
    text: Mapping[str, str] | None = None,
    encoding: str | None = "srgb",
) -> Path:
    """Write display-encoded code values as an RGB PNG tagged with their encoding (sRGB by default).

    Parameters
    ----------
    path : str or os.PathLike
        Destination file; written atomically (temporary name, then rename).
    encoded_uint : array_like, shape (H, W, 3), uint8 or uint16
        Encoded code values; the dtype sets the bit depth (8 or 16).
        Row 0 is the top of the image.
    text : mapping of str to str, optional
        Provenance, one text chunk per item: ``tEXt`` where the value is
        Latin-1, ``iTXt`` (UTF-8) otherwise. Keywords are 1-79 Latin-1
        characters.
    encoding : str or None, optional
        How the code values are encoded, for the colour chunks: an encoding (``"srgb"``, ``"gamma2.2"``,
        ``"display-p3"``: `ENCODING_TAGS`), a display colour space's interop ID (`DISPLAY_TAGS`), or
        ``None`` for no colour chunk (decoders then assume sRGB).

    Returns
    -------
    pathlib.Path
        The written path.

    Raises
    ------
    ValueError
        If the array is not (H, W, 3), or a keyword or value is not valid PNG text.
    TypeError
        If the dtype is not uint8/uint16 or a text key or value is not a str.
    """
    return write_png_bytes(path, encode_png(encoded_uint, text=text, encoding=encoding))


def write_png_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write a PNG file's bytes (from :func:`encode_png`) to ``path`` atomically; returns the path."""
    with atomic_output(path) as tmp:
        Path(tmp).write_bytes(data)
    return Path(path)


def encode_png(
    encoded_uint: ArrayLike, *, text: Mapping[str, str] | None = None, encoding: str | None = "srgb"
) -> bytes:
    """The bytes of the PNG file :func:`write_png` writes (for embedding, e.g. as a ``data:`` URI).

    Parameters, errors: as :func:`write_png`, without the path.
    """
    array, bits = _check_image(encoded_uint)
    extra = _colour_chunks(encoding) + [_text_chunk(k, v) for k, v in (text or {}).items()]
    return _encode(array, bits, extra)


def _decode_text(kind: bytes, data: bytes) -> tuple[str, str]:
    """Decode a ``tEXt``, ``zTXt`` or ``iTXt`` chunk into (keyword, text)."""
    keyword, _, rest = data.partition(b"\0")
    key = keyword.decode("latin-1")
    if kind == b"tEXt":
        return key, rest.decode("latin-1")
    if kind == b"zTXt":
        return key, zlib.decompress(rest[1:]).decode("latin-1")
    compressed, rest = rest[0], rest[2:]
    _language, _, rest = rest.partition(b"\0")
    _translated, _, value = rest.partition(b"\0")
    if compressed:
        value = zlib.decompress(value)
    return key, value.decode("utf-8")


def _metadata(data: bytes) -> tuple[dict[str, str], bool]:
    """Return the text chunks and whether an ``sRGB`` chunk is present."""
    text: dict[str, str] = {}
    has_srgb = False
    for kind, payload in pypng.Reader(bytes=data).chunks():
        if kind == b"sRGB":
            has_srgb = True
        elif kind in _TEXT_CHUNKS:
            key, value = _decode_text(kind, payload)
            text[key] = value
    return text, has_srgb


def _pixels(data: bytes) -> tuple[NDArray, dict]:
    """Decode the pixels to an (H, W, planes) array at their direct bit depth."""
    width, height, rows, info = pypng.Reader(bytes=data).asDirect()
    planes = info["planes"]
    dtype = np.uint8 if info["bitdepth"] <= 8 else np.uint16
    array = np.array(list(rows), dtype=dtype).reshape(height, width, planes)
    return array, info


def _to_rgb(source: str, array: NDArray, info: dict) -> NDArray:
    """Expand greyscale to RGB and rescale bit depths other than 8/16 to fill the dtype."""
    if info["alpha"]:
        raise ValueError(f"{source}: PNG has an alpha channel; expected RGB")
    if info["greyscale"]:
        array = np.repeat(array, 3, axis=-1)
    bits = info["bitdepth"]
    if bits not in (8, 16):
        target = 8 if bits < 8 else 16
        scale = (2**target - 1) / (2**bits - 1)
        array = np.floor(array * scale + 0.5).astype(array.dtype)
    return array


def read_png(path: str | os.PathLike[str]) -> tuple[NDArray, dict[str, str], bool]:
    """Read an RGB PNG: code values, text chunks and whether it is tagged sRGB.

    Parameters
    ----------
    path : str or os.PathLike
        The PNG file.

    Returns
    -------
    image : numpy.ndarray, shape (H, W, 3), uint8 or uint16
        Code values: uint8 for bit depths up to 8, uint16 for 16. Palette and
        greyscale images are expanded to RGB; bit depths other than 8 and 16
        are rescaled to the full range of the dtype.
    text : dict of str to str
        The ``tEXt``, ``zTXt`` and ``iTXt`` chunks, keyword -> text.
    has_srgb : bool
        Whether the file holds an ``sRGB`` chunk.

    Raises
    ------
    ValueError
        If the file is missing, is not a valid PNG, or has an alpha channel.
        The one-line message names the file.
    """
    source = os.fspath(path)
    try:
        data = Path(source).read_bytes()
    except OSError as error:
        raise ValueError(f"{source}: cannot read PNG ({error.strerror})") from error
    try:
        text, has_srgb = _metadata(data)
        array, info = _pixels(data)
    except (pypng.Error, zlib.error, UnicodeDecodeError, IndexError) as error:
        detail = " ".join(str(error).split())
        raise ValueError(f"{source}: not a valid PNG ({detail})") from error
    return _to_rgb(source, array, info), text, has_srgb

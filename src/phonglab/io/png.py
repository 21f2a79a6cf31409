"""sRGB PNG output and input of display-encoded images.

:func:`write_png` writes integer code values it is given (quantize with
:func:`phonglab.display.quantize` first) as 8- or 16-bit RGB, tagged with an
``sRGB`` chunk (rendering intent 0, perceptual) plus the compatibility ``gAMA``
and ``cHRM`` chunks the PNG specification recommends alongside it, and
provenance as text chunks. Chunk order: ``IHDR``, ``sRGB``, ``gAMA``, ``cHRM``,
text chunks, ``IDAT``, ``IEND``. The file is written to a temporary name and
renamed into place. :func:`read_png` reads such files back.
"""

from __future__ import annotations

import io
import os
import struct
import zlib
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import png as pypng
from numpy.typing import ArrayLike, NDArray

from .atomic import atomic_output

__all__ = ["read_png", "write_png"]

#: Rendering intent stored in the sRGB chunk: 0 = perceptual.
SRGB_RENDERING_INTENT = 0
#: gAMA value recommended with sRGB: 1/2.2 in units of 1e-5.
SRGB_GAMA = 45455
#: cHRM values recommended with sRGB (D65 white, Rec. 709 primaries), x and y in
#: units of 1e-5: white, red, green, blue.
SRGB_CHRM = (31270, 32900, 64000, 33000, 30000, 60000, 15000, 6000)

_BITS = {np.dtype(np.uint8): 8, np.dtype(np.uint16): 16}
_TEXT_CHUNKS = (b"tEXt", b"zTXt", b"iTXt")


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


P3_D65_CHRM = (31270, 32900, 68000, 32000, 26500, 69000, 15000, 6000)
"""cHRM of Display P3 (P3 primaries, D65 white), in units of 1e-5."""

ENCODING_TAGS = ("srgb", "gamma2.2", "display-p3")
"""The encodings `write_png` can tag."""


def _colour_chunks(encoding: str = "srgb") -> list[tuple[bytes, bytes]]:
    """The colour chunks for ``encoding``: ``sRGB`` + ``gAMA`` + ``cHRM`` for the piecewise sRGB curve; for a
    pure 2.2 power only ``gAMA`` (1/2.2) and Rec.709 ``cHRM``; for Display P3 (sRGB curve, P3-D65 primaries)
    ``gAMA`` (the curve's 1/2.2 approximation, PNG has no exact tag without an ICC profile) and P3 ``cHRM``."""
    if encoding == "srgb":
        return [
            (b"sRGB", bytes([SRGB_RENDERING_INTENT])),
            (b"gAMA", struct.pack(">I", SRGB_GAMA)),
            (b"cHRM", struct.pack(">8I", *SRGB_CHRM)),
        ]
    if encoding == "gamma2.2":
        return [(b"gAMA", struct.pack(">I", SRGB_GAMA)), (b"cHRM", struct.pack(">8I", *SRGB_CHRM))]
    if encoding == "display-p3":
        return [(b"gAMA", struct.pack(">I", SRGB_GAMA)), (b"cHRM", struct.pack(">8I", *P3_D65_CHRM))]
    raise ValueError(f"encoding: must be one of {', '.join(ENCODING_TAGS)}, got {encoding!r}")


def _encode_plain(array: NDArray, bits: int) -> bytes:
    """Encode ``array`` as a PNG with only the chunks pypng writes."""
    height, width, _ = array.shape
    writer = pypng.Writer(width, height, greyscale=False, alpha=False, bitdepth=bits)
    buffer = io.BytesIO()
    writer.write(buffer, array.reshape(height, width * 3))
    return buffer.getvalue()


def _insert_before_idat(
    chunks: Iterable[tuple[bytes, bytes]], extra: list[tuple[bytes, bytes]]
) -> list[tuple[bytes, bytes]]:
    """Return ``chunks`` with ``extra`` inserted just before the first IDAT."""
    out: list[tuple[bytes, bytes]] = []
    for kind, data in chunks:
        if kind == b"IDAT" and extra:
            out.extend(extra)
            extra = []
        out.append((kind, data))
    return out


def write_png(
    path: str | os.PathLike[str],
    encoded_uint: ArrayLike,
    *,
    text: Mapping[str, str] | None = None,
    encoding: str = "srgb",
) -> Path:
    """Write display-encoded code values as an RGB PNG tagged with their encoding (sRGB by default).

    Parameters
    ----------
    path : str or os.PathLike
        Destination file; written atomically (temporary name, then rename).
    encoded_uint : array_like, shape (H, W, 3), uint8 or uint16
        sRGB-encoded code values; the dtype sets the bit depth (8 or 16).
        Row 0 is the top of the image.
    text : mapping of str to str, optional
        Provenance, one text chunk per item: ``tEXt`` where the value is
        Latin-1, ``iTXt`` (UTF-8) otherwise. Keywords are 1-79 Latin-1
        characters.
    encoding : {"srgb", "gamma2.2", "display-p3"}, optional
        How the code values are encoded, for the colour chunks (see `_colour_chunks`).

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
    array, bits = _check_image(encoded_uint)
    extra = _colour_chunks(encoding) + [_text_chunk(k, v) for k, v in (text or {}).items()]
    chunks = pypng.Reader(bytes=_encode_plain(array, bits)).chunks()
    tagged = _insert_before_idat(chunks, extra)
    with atomic_output(path) as tmp, open(tmp, "wb") as stream:
        pypng.write_chunks(stream, tagged)
    return Path(path)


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

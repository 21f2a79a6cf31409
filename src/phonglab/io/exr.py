"""OpenEXR output and input of scene-linear images.

:func:`write_exr` writes exactly what it is given: unclamped linear RGB as the
separate channels ``R``, ``G``, ``B`` (float32, or half on request), optional
extra layers (per-term AOVs, normals, depth, masks), the ``chromaticities``
attribute, the ``colorInteropID`` string attribute (the OCIO/OpenImageIO interop ID
of the colour space, e.g. ``lin_rec709_scene``), optionally a ``colourSpace``
string attribute (the name files before the interop ID carried) and any
provenance strings. The
file is written to a temporary name and renamed into place, so a failure never
leaves a partial file. :func:`read_exr` reads such files (and ordinary RGB EXRs)
back.

Layers
------
``layers`` maps a layer name to ``(array, channel_names)``:

- ``array`` has shape (H, W, k) (or (H, W) for one channel), the image size.
- ``channel_names`` is a sequence of k names; the EXR channels are
  ``"<layer>.<name>"``, e.g. ``{"N": (normals, ("X", "Y", "Z"))}`` gives
  ``N.X``, ``N.Y``, ``N.Z``.
- ``channel_names`` ``None`` means a single channel named after the layer
  itself, e.g. ``{"Z": (depth, None)}`` gives the channel ``Z``.

Floating arrays are stored as float32 (or half with ``half=True``); integer
arrays (material ids, masks) are stored as 32-bit unsigned ``UINT`` channels.
:func:`read_exr` returns layers in the same form, so its output can be passed
back to :func:`write_exr`.
"""

from __future__ import annotations

import contextlib
import errno
import os
import sys
import tempfile
import warnings
from collections.abc import Collection, Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np
import OpenEXR
from numpy.typing import ArrayLike, NDArray

from .._memory import available_memory
from ..errors import InputError
from .atomic import atomic_output
from .files import check_regular

__all__ = [
    "COMPRESSIONS",
    "REC709_D65_CHROMATICITIES",
    "read_exr",
    "with_string_values",
    "write_exr",
]

#: CIE xy of the Rec. 709 primaries and D65 white, in the order of the EXR
#: ``chromaticities`` attribute: red x, y, green x, y, blue x, y, white x, y.
REC709_D65_CHROMATICITIES: tuple[float, ...] = (
    0.6400, 0.3300,
    0.3000, 0.6000,
    0.1500, 0.0600,
    0.3127, 0.3290,
)

#: Compression names accepted by :func:`write_exr` and their OpenEXR constants.
COMPRESSIONS: dict[str, OpenEXR.Compression] = {
    "none": OpenEXR.NO_COMPRESSION,
    "rle": OpenEXR.RLE_COMPRESSION,
    "zips": OpenEXR.ZIPS_COMPRESSION,
    "zip": OpenEXR.ZIP_COMPRESSION,
    "piz": OpenEXR.PIZ_COMPRESSION,
    "pxr24": OpenEXR.PXR24_COMPRESSION,
    "b44": OpenEXR.B44_COMPRESSION,
    "b44a": OpenEXR.B44A_COMPRESSION,
    "dwaa": OpenEXR.DWAA_COMPRESSION,
    "dwab": OpenEXR.DWAB_COMPRESSION,
}

#: Largest finite half-float magnitude.
HALF_MAX = float(np.finfo(np.float16).max)

_RGB = ("R", "G", "B")
_BEAUTY = ("R", "G", "B", "A")
#: Header attributes that write_exr sets itself; provenance may not override them.
_RESERVED_ATTRIBUTES = frozenset(
    {
        "channels", "compression", "dataWindow", "displayWindow", "lineOrder",
        "pixelAspectRatio", "screenWindowCenter", "screenWindowWidth", "type",
        "tiles", "name", "version", "chunkCount", "chromaticities", "colourSpace",
        "colorInteropID",
    }
)
#: The first four bytes of every OpenEXR file, and the version field's flag of a multi-part file.
_MAGIC = b"\x76\x2f\x31\x01"
_MULTIPART = 0x1000
#: Channel names sorted first, in this order, when a layer is read back.
_CHANNEL_ORDER = ("R", "G", "B", "A", "X", "Y", "Z")

Layers = Mapping[str, tuple[ArrayLike, Sequence[str] | None]]


def _compression(name: str) -> OpenEXR.Compression:
    """Return the OpenEXR constant for a compression ``name`` (case-insensitive)."""
    try:
        return COMPRESSIONS[name.lower()]
    except (KeyError, AttributeError):
        valid = ", ".join(COMPRESSIONS)
        raise ValueError(
            f"unknown EXR compression {name!r}; choose one of: {valid}"
        ) from None


def _chromaticities(values: Sequence[float]) -> tuple[float, ...]:
    """Validate eight finite CIE xy coordinates (R, G, B, white)."""
    xy = tuple(float(v) for v in values)
    if len(xy) != 8 or not all(np.isfinite(xy)):
        raise ValueError(
            "chromaticities must be 8 finite numbers "
            f"(red x y, green x y, blue x y, white x y), got {values!r}"
        )
    return xy


def _provenance(attributes: Mapping[str, str] | None) -> dict[str, str]:
    """Validate provenance attributes: str keys and values, no reserved names."""
    if not attributes:
        return {}
    checked = {}
    for key, value in attributes.items():
        if not isinstance(key, str) or not isinstance(value, str):
            raise TypeError(
                f"EXR attribute {key!r}: keys and values must be str, "
                f"got {type(key).__name__} -> {type(value).__name__}"
            )
        if not key or key in _RESERVED_ATTRIBUTES:
            raise ValueError(f"EXR attribute name {key!r} is reserved or empty")
        checked[key] = value
    return checked


def _matrices(matrices: Mapping[str, ArrayLike] | None) -> dict[str, NDArray[np.float32]]:
    """Validate matrix attributes: finite (4, 4) arrays under names that are not reserved, as float32 (M44f)."""
    checked = {}
    for key, value in (matrices or {}).items():
        matrix = np.asarray(value, dtype=np.float32)
        if matrix.shape != (4, 4) or not np.isfinite(matrix).all():
            raise ValueError(f"EXR matrix attribute {key!r} must be a finite 4 × 4 array, got shape {matrix.shape}")
        if not key or key in _RESERVED_ATTRIBUTES:
            raise ValueError(f"EXR attribute name {key!r} is reserved or empty")
        checked[key] = np.ascontiguousarray(matrix)
    return checked


def _check_rgb(rgb: ArrayLike) -> NDArray[np.float32]:
    """Return ``rgb`` as float32 (H, W, 3), rejecting NaN and infinity."""
    array = np.asarray(rgb)
    if array.ndim != 3 or array.shape[-1] != 3 or 0 in array.shape:
        raise ValueError(f"rgb must have shape (H, W, 3), got {array.shape}")
    if not np.issubdtype(array.dtype, np.floating):
        raise TypeError(f"rgb must be a float array, got dtype {array.dtype}")
    bad = ~np.isfinite(array)
    if bad.any():
        count = int(np.count_nonzero(bad.any(axis=-1)))
        raise ValueError(f"rgb has {count} pixels with NaN or infinite values")
    return np.ascontiguousarray(array, dtype=np.float32)


def _layer_channels(
    name: str, array: ArrayLike, channel_names: Sequence[str] | None, size: tuple[int, int]
) -> dict[str, NDArray]:
    """Split one layer into ``{exr_channel_name: (H, W) array}``."""
    if not isinstance(name, str) or not name or name.startswith(".") or name.endswith("."):
        raise ValueError(
            f"layer name {name!r} must be a non-empty str not starting or ending with '.'"
        )
    data = np.asarray(array)
    if data.ndim == 2:
        data = data[..., np.newaxis]
    if data.ndim != 3 or data.shape[:2] != size:
        raise ValueError(
            f"layer {name!r} must have shape {size} or {size + ('k',)}, got {data.shape}"
        )
    if channel_names is None:
        if data.shape[-1] != 1:
            raise ValueError(
                f"layer {name!r} has {data.shape[-1]} channels: give their names"
            )
        full_names = [name]
    else:
        names = list(channel_names)
        if len(names) != data.shape[-1]:
            raise ValueError(
                f"layer {name!r} has {data.shape[-1]} channels but {len(names)} names"
            )
        for channel in names:
            if not isinstance(channel, str) or not channel or "." in channel:
                raise ValueError(
                    f"layer {name!r}: channel name {channel!r} must be a non-empty str without '.'"
                )
        full_names = [f"{name}.{channel}" for channel in names]
    if np.issubdtype(data.dtype, np.floating):
        if np.isnan(data).any():
            raise ValueError(f"layer {name!r} contains NaN")
        data = data.astype(np.float32)
    elif np.issubdtype(data.dtype, np.integer) or data.dtype == np.bool_:
        if data.dtype != np.bool_ and (data < 0).any():
            raise ValueError(f"layer {name!r}: integer channels must be >= 0 (stored as UINT)")
        data = data.astype(np.uint32)
    else:
        raise TypeError(f"layer {name!r} has unsupported dtype {data.dtype}")
    return {full: np.ascontiguousarray(data[..., i]) for i, full in enumerate(full_names)}


def _to_half(channels: dict[str, NDArray], keep_float: Collection[str]) -> tuple[dict[str, NDArray], int]:
    """Convert float32 channels to float16, clamping finite magnitudes above 65504.

    Channels of the layers in ``keep_float`` (``"P"`` covers ``P.X`` …, ``"Z"`` the bare ``Z``) stay float32.
    Returns the converted channels and how many values were clamped. Infinite
    values (allowed in layers, e.g. background depth) stay infinite.
    """
    converted = {}
    clamped = 0
    for name, data in channels.items():
        if data.dtype != np.float32 or _split_channel(name)[0] in keep_float:
            converted[name] = data
            continue
        over = np.isfinite(data) & (np.abs(data) > HALF_MAX)
        clamped += int(np.count_nonzero(over))
        data = np.where(over, np.copysign(HALF_MAX, data), data)
        converted[name] = data.astype(np.float16)
    return converted, clamped


def write_exr(
    path: str | os.PathLike[str],
    rgb: ArrayLike,
    *,
    half: bool = False,
    compression: str = "zip",
    chromaticities: Sequence[float] = REC709_D65_CHROMATICITIES,
    colour_space: str | None = None,
    interop_id: str | None = None,
    attributes: Mapping[str, str] | None = None,
    matrices: Mapping[str, ArrayLike] | None = None,
    layers: Layers | None = None,
    float_layers: Collection[str] = (),
    parts: bool = False,
    shown_as: str | os.PathLike[str] | None = None,
) -> Path:
    """Write scene-linear RGB (and optional layers) to a scanline EXR, single-part or two-part.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file; written atomically (temporary name, then rename).
    rgb : array_like, shape (H, W, 3)
        Scene-linear RGB, unclamped, any float dtype; stored as the separate
        channels ``R``, ``G``, ``B``. Row 0 is the top of the image.
    half : bool, optional
        Store floating channels as 16-bit half instead of 32-bit float. Finite
        magnitudes above 65504 (the largest half) are clamped to ±65504 and a
        :class:`RuntimeWarning` reports how many values were clamped.
    compression : str, optional
        One of :data:`COMPRESSIONS` (``"none"``, ``"rle"``, ``"zips"``,
        ``"zip"``, ``"piz"``, ``"pxr24"``, ``"b44"``, ``"b44a"``, ``"dwaa"``,
        ``"dwab"``). Default ``"zip"`` (lossless). ``pxr24``, ``b44*`` and
        ``dwa*`` are lossy.
    chromaticities : sequence of 8 float, optional
        CIE xy of the red, green, blue primaries and the white point of the
        RGB values. Default Rec. 709 primaries with D65 white.
    colour_space : str or None, optional
        A descriptive name of the RGB space, stored in the ``colourSpace``
        string attribute; ``None`` (the default) writes none.
    interop_id : str or None, optional
        The colour space's OCIO/OpenImageIO interop ID (``lin_rec709_scene``,
        ``lin_ap1_scene``, ``lin_rec2020_scene``, ``lin_p3d65_scene``), stored
        in the ``colorInteropID`` string attribute that OpenImageIO 3 reads as
        ``oiio:ColorSpace``; ``None`` (the default) writes no such attribute.
        It must name the same space as ``chromaticities``.
    attributes : mapping of str to str, optional
        Provenance (scene file, version, command line...), stored as string
        attributes. Names used by the EXR format itself are rejected.
    matrices : mapping of str to array_like (4, 4), optional
        Matrix attributes, stored as ``M44f`` in Imath's layout (row vectors:
        a point transforms as ``[x, y, z, 1] @ M``), e.g. the standard
        ``worldToCamera`` and ``worldToNDC``.
    layers : mapping, optional
        Extra channels: ``{layer: (array, channel_names)}``, see the module
        docstring. Example: ``{"diffuse": (d, ("R", "G", "B")),
        "N": (n, ("X", "Y", "Z")), "Z": (depth, None)}`` gives the channels
        ``diffuse.R``, ``diffuse.G``, ``diffuse.B``, ``N.X``, ``N.Y``,
        ``N.Z`` and ``Z``. Float layers may hold ±inf but not NaN. A bare
        ``A`` layer is the alpha channel of the RGB.
    float_layers : collection of str, optional
        Layers that stay float32 when ``half`` is set: data such as positions,
        normals and depth, which half precision would round (``P`` off by
        0.002 at 10 world units).
    parts : bool, optional
        Write two parts, ``beauty`` (``R``, ``G``, ``B`` and ``A``) and
        ``aovs`` (every other layer), so a reader of the picture alone does
        not decode the layers. Both parts carry the same attributes.
    shown_as : str or os.PathLike, optional
        The file the warning about clamped values names, where ``path`` is a
        temporary stand-in for it (default: ``path``).

    Returns
    -------
    pathlib.Path
        The written path.

    Raises
    ------
    ValueError
        If ``rgb`` is not (H, W, 3) or holds NaN/inf, the compression is
        unknown, the chromaticities are not 8 numbers, an attribute name is
        reserved, or a layer is malformed or collides with another channel.
    TypeError
        If ``rgb`` is not floating point or an attribute is not a str.
    OSError
        If the file cannot be written (a full disk): about ``path``, with the
        OpenEXR library's reason; nothing is left behind.
    """
    pixels = _check_rgb(rgb)
    header: dict[str, object] = {
        "compression": _compression(compression),
        "type": OpenEXR.scanlineimage,
        "chromaticities": _chromaticities(chromaticities),
        **({"colourSpace": str(colour_space)} if colour_space else {}),
        **({"colorInteropID": str(interop_id)} if interop_id else {}),
        **_provenance(attributes),
        **_matrices(matrices),
    }
    channels = {name: np.ascontiguousarray(pixels[..., i]) for i, name in enumerate(_RGB)}
    for layer, (array, channel_names) in (layers or {}).items():
        for full, data in _layer_channels(layer, array, channel_names, pixels.shape[:2]).items():
            if full in channels:
                raise ValueError(f"layer {layer!r}: channel {full!r} already exists")
            channels[full] = data
    if half:
        channels, clamped = _to_half(channels, frozenset(float_layers))
        if clamped:
            warnings.warn(
                f"{clamped} value{'s' if clamped != 1 else ''} outside the half-float "
                f"range clamped to ±{HALF_MAX:g} in {os.fspath(path if shown_as is None else shown_as)}",
                RuntimeWarning,
                stacklevel=2,
            )
    exr = _exr_file(header, channels, parts)
    with atomic_output(path) as tmp:
        try:
            exr.write(str(tmp))
        except RuntimeError as error:  # OpenEXR's report of a failed write (a full disk)
            raise OSError(errno.EIO, f"cannot write the EXR file ({' '.join(str(error).split())})") from error
    return Path(path)


def with_string_values(data: bytes, values: Mapping[str, str]) -> bytes:
    """An EXR file's bytes with new values for some of its string attributes, in every part's header.

    Each new value must be as long, in UTF-8 bytes, as the one it replaces: the headers keep their size, so
    the chunk offset tables (file offsets) still point at the same pixel blocks, and nothing else in the file
    changes: from a file `write_exr` wrote, the result is the file it writes from the same pixels and settings
    with those attribute values (tested), without compressing the pixels again.

    Parameters
    ----------
    data : bytes
        An EXR file, single-part or multi-part.
    values : mapping of str to str
        Attribute name → new value; each must be a ``string`` attribute of every part.

    Returns
    -------
    bytes
        The file with the values replaced.

    Raises
    ------
    ValueError
        If ``data`` is not an EXR file or its headers end early, or an attribute is missing from a part, is
        not a string, or its new value has another length.
    """
    if data[:4] != _MAGIC or len(data) < 8:
        raise ValueError("not an OpenEXR file")
    encoded = {name.encode(): value.encode() for name, value in values.items()}
    multipart = int.from_bytes(data[4:8], "little") & _MULTIPART
    out = bytearray(data)
    position = 8
    while True:
        position, replaced = _replace_in_header(data, position, encoded, out)
        missing = sorted(name.decode() for name in encoded.keys() - replaced)
        if missing:
            raise ValueError(f"the EXR header has no string attribute {', '.join(missing)}")
        if not multipart or data[position:position + 1] == b"\0":  # an empty header ends the list
            return bytes(out)


def _replace_in_header(data: bytes, position: int, values: Mapping[bytes, bytes],
                       out: bytearray) -> tuple[int, set[bytes]]:
    """Write the new ``values`` of one header's attributes (which starts at ``position``) into ``out``.

    An attribute is its name and its type, each ended by a NUL byte, the value's size (int32, little-endian)
    and the value; a NUL byte ends the header. Returns where the next header starts and the names replaced.
    """
    replaced = set()
    while data[position:position + 1] != b"\0":
        name_end = data.find(b"\0", position)
        type_end = data.find(b"\0", name_end + 1) if name_end >= 0 else -1
        start = type_end + 5
        size = int.from_bytes(data[type_end + 1:start], "little", signed=True)
        if type_end < 0 or not 0 <= size <= len(data) - start:
            raise ValueError("the EXR header runs past the end of the file")
        name = data[position:name_end]
        if name in values:
            kind = data[name_end + 1:type_end].decode(errors="replace")
            if kind != "string":
                raise ValueError(f"EXR attribute {name.decode()!r} is a {kind}, not a string")
            if len(values[name]) != size:
                raise ValueError(f"EXR attribute {name.decode()!r}: the new value has {len(values[name])} bytes, "
                                 f"the old one {size}")
            out[start:start + size] = values[name]
            replaced.add(name)
        position = start + size
    return position + 1, replaced


def _exr_file(header: dict[str, object], channels: dict[str, NDArray], parts: bool) -> OpenEXR.File:
    """One part holding every channel, or the parts ``beauty`` (R, G, B, A) and ``aovs`` (the rest)."""
    beauty = {name: data for name, data in channels.items() if name in _BEAUTY}
    aovs = {name: data for name, data in channels.items() if name not in _BEAUTY}
    if not parts or not aovs:
        return OpenEXR.File(header, channels)
    return OpenEXR.File([OpenEXR.Part(dict(header, name=name), part, name)
                         for name, part in (("beauty", beauty), ("aovs", aovs))])


def _split_channel(name: str) -> tuple[str, str | None]:
    """Split ``"layer.channel"`` at its last dot; a bare name is its own layer."""
    layer, dot, channel = name.rpartition(".")
    if not dot:
        return name, None
    return layer, channel


def _channel_sort_key(channel: str) -> tuple[int, str]:
    """Order R, G, B, A, X, Y, Z first, then the rest alphabetically."""
    if channel in _CHANNEL_ORDER:
        return _CHANNEL_ORDER.index(channel), ""
    return len(_CHANNEL_ORDER), channel


def _group_layers(
    source: str, pixels: Mapping[str, NDArray]
) -> dict[str, tuple[NDArray, tuple[str, ...] | None]]:
    """Group non-RGB channels into ``{layer: ((H, W, k) array, names or None)}``."""
    grouped: dict[str, dict[str | None, NDArray]] = {}
    for name, data in pixels.items():
        if name in _RGB:
            continue
        layer, channel = _split_channel(name)
        grouped.setdefault(layer, {})[channel] = data
    layers = {}
    for layer, members in grouped.items():
        if None in members:
            if len(members) > 1:
                raise ValueError(
                    f"{source}: channel {layer!r} is both a bare channel and a layer"
                )
            layers[layer] = (members[None][..., np.newaxis], None)
            continue
        names = tuple(sorted(members, key=_channel_sort_key))
        layers[layer] = (np.stack([members[c] for c in names], axis=-1), names)
    return layers


def read_exr(
    path: str | os.PathLike[str],
) -> tuple[NDArray[np.float32], dict, dict[str, tuple[NDArray, tuple[str, ...] | None]]]:
    """Read an EXR written by :func:`write_exr` (or any EXR with R, G, B channels).

    Parameters
    ----------
    path : str or os.PathLike
        The EXR file.

    Returns
    -------
    rgb : numpy.ndarray, shape (H, W, 3), float32
        The ``R``, ``G``, ``B`` channels (half promoted to float32).
    header : dict
        The first part's header attributes as OpenEXR returns them
        (``chromaticities`` a tuple of 8 floats, ``colourSpace`` and provenance
        strings, ``compression`` an :class:`OpenEXR.Compression`, ...).
    layers : dict
        The other channels of every part, ``{layer: (array (H, W, k), channel_names)}``, as
        accepted by :func:`write_exr`; ``channel_names`` is ``None`` for a bare
        channel (such as ``Z``), whose array has k = 1. Channel order within a
        layer is R, G, B, A, X, Y, Z, then alphabetical. Dtypes are as stored
        (float16, float32 or uint32).

    Raises
    ------
    InputError
        If the file is missing, is not a regular file (a FIFO, ``/dev/zero``),
        is not an OpenEXR file, cannot be decoded (truncated, a corrupt chunk
        or part index: the OpenEXR library's own message, which it would print
        on stderr, becomes the reason), would decode to more than the memory
        available (checked on the headers, before decoding), lacks any
        of the R, G, B channels, or holds a bare channel and a layer of the
        same name. The one-line message names the file.
    """
    source = os.fspath(path)
    check_regular(source, "EXR", InputError)
    if not OpenEXR.isOpenExrFile(source):
        raise InputError("not an OpenEXR file", source=source)
    with _library_messages() as messages:
        try:
            _check_decoded_size(source, OpenEXR.File(source, header_only=True))
            exr = OpenEXR.File(source, separate_channels=True)
            header = dict(exr.header())
            pixels = {name: channel.pixels for part in exr.parts for name, channel in part.channels.items()}
        except InputError:
            raise
        except Exception as error:  # OpenEXR raises bare RuntimeError/Exception on corrupt data
            messages.append(str(error))
    if messages:  # the C core reports corrupt chunks on stderr and may then return the other parts' channels
        raise InputError(f"cannot read EXR ({_library_detail(source, messages)})", source=source)
    missing = [c for c in _RGB if c not in pixels]
    if missing:
        raise InputError(
            f"EXR has no {', '.join(missing)} channel"
            f"{'s' if len(missing) > 1 else ''} (channels: {', '.join(sorted(pixels)) or 'none'})",
            source=source,
        )
    rgb = np.stack([pixels[c] for c in _RGB], axis=-1).astype(np.float32)
    return rgb, header, _group_layers(source, pixels)


def _check_decoded_size(source: str, exr: OpenEXR.File) -> None:
    """Refuse a file whose parts would decode to more than the memory available (`available_memory`).

    Reads only the headers (``exr`` opened with ``header_only=True``); counts 4 bytes per sample, the size of
    a float or uint channel and of a half channel once promoted to float32. A data window of 100000 × 100000
    pixels (a few hundred bytes of header) would otherwise end in a MemoryError, or worse.
    """
    budget = available_memory()
    total = 0
    for part in exr.parts:
        header = part.header
        (x_min, y_min), (x_max, y_max) = (tuple(int(v) for v in corner) for corner in header["dataWindow"])
        width, height = x_max - x_min + 1, y_max - y_min + 1
        if width < 1 or height < 1:
            raise InputError(f"dataWindow {width} × {height} pixels is empty", key="dataWindow", source=source)
        total += width * height * len(header.get("channels", ())) * 4
    if budget is not None and total > budget:
        raise InputError(f"decoding it needs {total / 2**30:.1f} GiB, more than the {budget / 2**30:.1f} GiB of "
                         "memory available", key="dataWindow", source=source)


@contextlib.contextmanager
def _library_messages() -> Iterator[list[str]]:
    """Collect the lines OpenEXR's C core prints on file descriptor 2 during the block, instead of showing them.

    Yields the list the lines are added to when the block ends (the block may add its own).
    """
    messages: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with tempfile.TemporaryFile() as sink:
            os.dup2(sink.fileno(), 2)
            try:
                yield messages
            finally:
                os.dup2(saved, 2)
                sink.seek(0)
                printed = sink.read().decode("utf-8", errors="replace").splitlines()
                messages[:0] = [line.strip() for line in printed if line.strip()]
    finally:
        os.close(saved)


def _library_detail(source: str, messages: Sequence[str]) -> str:
    """The first library message, on one line, without the file name it starts with."""
    detail = " ".join(messages[0].split()).removeprefix(f"{source}: ")
    code, closing, rest = detail.partition(") ")
    return f"{code[1:]}: {rest}" if detail.startswith("(EXR_ERR_") and closing else detail

"""OpenEXR files at the byte level, for tests that mutate headers: parse, edit attributes, serialise.

The layout (OpenEXR "File Layout" document): the magic number ``76 2f 31 01``, a 4-byte version field
(version 2; flag bits 0x200 tiled, 0x400 long names, 0x800 deep, 0x1000 multi-part), then one header per
part, each a run of attributes ``name\\0 type\\0 int32 size, value`` ended by a zero byte (a multi-part file
ends its list of headers with one more zero byte), then the offset tables and the chunks. Only the headers
are parsed; the bytes after them are kept as they are.
"""

from __future__ import annotations

import dataclasses
import struct

MAGIC = b"\x76\x2f\x31\x01"
MULTIPART = 0x1000
"""The version-field flag of a multi-part file."""

PIXEL_TYPES = {"uint": 0, "half": 1, "float": 2}
"""The ``chlist`` pixel-type codes."""


@dataclasses.dataclass
class Attribute:
    """One header attribute: its name, type name and raw value bytes."""

    name: str
    type: str
    value: bytes


@dataclasses.dataclass
class ExrBytes:
    """A parsed EXR file: the version field, each part's attributes and the bytes after the headers."""

    version: int
    parts: list[list[Attribute]]
    rest: bytes

    @property
    def multipart(self) -> bool:
        return bool(self.version & MULTIPART)

    def attribute(self, name: str, part: int = 0) -> Attribute:
        """The attribute ``name`` of ``part``."""
        return next(a for a in self.parts[part] if a.name == name)

    def to_bytes(self) -> bytes:
        """The file as bytes."""
        out = bytearray(MAGIC + struct.pack("<i", self.version))
        for attributes in self.parts:
            for a in attributes:
                out += a.name.encode() + b"\0" + a.type.encode() + b"\0" + struct.pack("<i", len(a.value)) + a.value
            out += b"\0"
        if self.multipart:
            out += b"\0"
        return bytes(out + self.rest)


def _cstring(data: bytes, at: int) -> tuple[str, int]:
    end = data.index(b"\0", at)
    return data[at:end].decode("latin-1"), end + 1


def parse(data: bytes) -> ExrBytes:
    """Parse the headers of an EXR file's bytes (a well-formed file, as phonglab or OpenEXR writes it)."""
    if data[:4] != MAGIC:
        raise ValueError("not an OpenEXR file")
    (version,) = struct.unpack_from("<i", data, 4)
    at = 8
    parts: list[list[Attribute]] = []
    while True:
        attributes = []
        while data[at] != 0:
            name, at = _cstring(data, at)
            kind, at = _cstring(data, at)
            (size,) = struct.unpack_from("<i", data, at)
            attributes.append(Attribute(name, kind, data[at + 4: at + 4 + size]))
            at += 4 + size
        at += 1
        parts.append(attributes)
        if not version & MULTIPART or data[at] == 0:
            break
    if version & MULTIPART:
        at += 1
    return ExrBytes(version, parts, data[at:])


def box2i(x_min: int, y_min: int, x_max: int, y_max: int) -> bytes:
    """A ``box2i`` value (a data or display window)."""
    return struct.pack("<4i", x_min, y_min, x_max, y_max)


def chlist(channels: list[tuple[str, int, int, int]]) -> bytes:
    """A ``chlist`` value from ``(name, pixel type code, x sampling, y sampling)`` per channel."""
    out = bytearray()
    for name, pixel_type, x_sampling, y_sampling in channels:
        out += name.encode() + b"\0" + struct.pack("<iB3xii", pixel_type, 0, x_sampling, y_sampling)
    return bytes(out + b"\0")


def channels_of(value: bytes) -> list[tuple[str, int, int, int]]:
    """The channels of a ``chlist`` value, as `chlist` takes them."""
    channels = []
    at = 0
    while value[at] != 0:
        name, at = _cstring(value, at)
        pixel_type, _linear, x_sampling, y_sampling = struct.unpack_from("<iB3xii", value, at)
        channels.append((name, pixel_type, x_sampling, y_sampling))
        at += 16
    return channels

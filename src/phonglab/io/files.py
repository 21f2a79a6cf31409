"""Reading input files safely: regular files only, and never more than a stated number of bytes.

A path that names a FIFO, a device (``/dev/zero``), a socket or a folder is refused before it is opened, so a
read can neither block forever nor run until memory is exhausted; a regular file larger than the limit is
refused without reading it. A stream (standard input) is read up to the limit and refused beyond it.
"""

from __future__ import annotations

import os
import stat
from typing import BinaryIO

__all__ = ["MAX_TEXT_BYTES", "check_regular", "read_limited", "read_stream"]

MAX_TEXT_BYTES = 16 * 2**20
"""The largest text input (scene file, jobs file, CSV spectrum) read, in bytes: 16 MiB."""


def check_regular(path: str | os.PathLike[str], kind: str, error: type[ValueError] = ValueError) -> int:
    """Check that ``path`` is a regular file (after symbolic links) and return its size in bytes.

    Parameters
    ----------
    path
        The input file.
    kind
        What the file is, for the message (``"scene"``, ``"EXR"``).
    error
        The exception class raised (a `ValueError`, e.g. `phonglab.errors.SceneError`).

    Raises
    ------
    error
        ``PATH: no such KIND file``, ``PATH: cannot read the KIND file (REASON)`` or ``PATH: not a regular file
        (a TYPE): cannot read it as a KIND file``.
    """
    try:
        status = os.stat(path)
    except OSError as failure:
        raise _unreadable(path, kind, error, failure) from None
    _check_mode(path, status.st_mode, kind, error)
    return status.st_size


def _unreadable(path: str | os.PathLike[str], kind: str, error: type[ValueError], failure: OSError) -> ValueError:
    """The error for a file that cannot be opened."""
    if isinstance(failure, FileNotFoundError):
        return error(f"{os.fspath(path)}: no such {kind} file")
    return error(f"{os.fspath(path)}: cannot read the {kind} file ({failure.strerror})")


def _check_mode(path: str | os.PathLike[str], mode: int, kind: str, error: type[ValueError]) -> None:
    """Raise ``error`` unless ``mode`` is a regular file's."""
    if not stat.S_ISREG(mode):
        raise error(f"{os.fspath(path)}: not a regular file ({_file_type(mode)}): cannot read it as a {kind} file")


def _file_type(mode: int) -> str:
    """What kind of non-regular file ``mode`` describes."""
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "a special file"


def read_limited(path: str | os.PathLike[str], kind: str, error: type[ValueError] = ValueError,
                 limit: int = MAX_TEXT_BYTES) -> bytes:
    """Read a regular file of at most ``limit`` bytes.

    The file is opened without blocking and checked on the open descriptor, so a FIFO swapped in for the
    file after a check cannot block the read.

    Parameters
    ----------
    path
        The input file.
    kind
        What the file is, for the message.
    error
        The exception class raised.
    limit
        The most bytes read (default `MAX_TEXT_BYTES`).

    Returns
    -------
    bytes
        The file's contents.

    Raises
    ------
    error
        As `check_regular`, or ``PATH: the KIND file is larger than N MiB`` (checked before reading, and
        again while reading in case the file grows).
    """
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as failure:
        raise _unreadable(path, kind, error, failure) from None
    status = os.fstat(fd)
    if not stat.S_ISREG(status.st_mode):
        os.close(fd)
        _check_mode(path, status.st_mode, kind, error)
    with os.fdopen(fd, "rb") as stream:
        too_large = f"{os.fspath(path)}: the {kind} file is larger than {limit // 2**20} MiB"
        if status.st_size > limit:
            raise error(too_large)
        try:
            content = stream.read(limit + 1)
        except OSError as failure:
            raise _unreadable(path, kind, error, failure) from None
    if len(content) > limit:
        raise error(too_large)
    return content


def read_stream(stream: BinaryIO, name: str, kind: str, error: type[ValueError] = ValueError,
                limit: int = MAX_TEXT_BYTES) -> bytes:
    """Read a stream (standard input) to its end, at most ``limit`` bytes.

    Raises
    ------
    error
        ``NAME: the KIND file is larger than N MiB`` once more than ``limit`` bytes arrive (reading stops
        there).
    """
    content = stream.read(limit + 1)
    if len(content) > limit:
        raise error(f"{name}: the {kind} file is larger than {limit // 2**20} MiB")
    return content

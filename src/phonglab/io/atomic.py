"""Atomic file output: write to a temporary name, rename into place on success.

Every file phonglab writes goes through :func:`atomic_output` (or its callable
form :func:`atomic_write`), and the files of one command through
:func:`atomic_files`, which renames them into place together or not at all.
The temporary file lives in the destination folder,
so the final :func:`os.replace` is a same-file-system rename: readers see either
the old file or the complete new one, never a partial write. If the writer
raises, the temporary file is removed and an existing destination is left
byte-identical.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

__all__ = ["atomic_files", "atomic_output", "atomic_write"]


def _temporary_prefix(destination: Path) -> str:
    """Return the temporary-name prefix ``.NAME.tmp-`` for ``destination``."""
    return f".{destination.name}.tmp-"


def _process_umask() -> int:
    """Return the process umask without changing it where the OS allows.

    Linux exposes the umask in ``/proc/self/status``; elsewhere it is read by
    setting and restoring it.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _final_mode(destination: Path) -> int:
    """Return the permission bits the renamed file should carry.

    An existing destination keeps its mode; a new file gets the mode an ordinary
    ``open(path, "w")`` would give it (``0o666`` less the umask), instead of the
    ``0o600`` that :func:`tempfile.mkstemp` uses.
    """
    try:
        return destination.stat().st_mode & 0o7777
    except OSError:
        return 0o666 & ~_process_umask()


def _fsync_file(path: Path) -> None:
    """Flush the contents of ``path`` to stable storage."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_directory(directory: Path) -> None:
    """Flush a directory entry change (the rename) to stable storage, if supported."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path`` and rename it into place on success.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file. Its folder must exist.

    Yields
    ------
    pathlib.Path
        An empty temporary file ``.NAME.tmp-XXXX`` in the destination folder.
        The caller writes the complete file there (opening it for writing, or
        handing the path to a library writer).

    Raises
    ------
    FileNotFoundError
        If the destination folder does not exist, or the temporary file was
        removed by the caller before the block ended.

    Notes
    -----
    On normal exit the temporary file is fsynced, given the destination's mode
    (or the default mode for a new file) and moved over ``path`` with
    :func:`os.replace`; the folder is then fsynced. On any exception, including
    :class:`KeyboardInterrupt`, the temporary file is removed, ``path`` is not
    touched and the exception propagates.

    Examples
    --------
    >>> with atomic_output("out.txt") as tmp:  # doctest: +SKIP
    ...     tmp.write_text("complete contents")
    """
    destination = Path(path)
    directory = destination.parent
    fd, tmp_name = tempfile.mkstemp(
        prefix=_temporary_prefix(destination), dir=directory
    )
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        _fsync_file(tmp)
        os.chmod(tmp, _final_mode(destination))
        os.replace(tmp, destination)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    _fsync_directory(directory)


def atomic_write(
    path: str | os.PathLike[str], writer: Callable[[Path], object]
) -> Path:
    """Write ``path`` atomically by calling ``writer`` on a temporary path.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file. Its folder must exist.
    writer : callable
        ``writer(tmp_path)`` writes the complete file to ``tmp_path``
        (a :class:`pathlib.Path`); its return value is ignored.

    Returns
    -------
    pathlib.Path
        The destination path.

    See Also
    --------
    atomic_output : the context-manager form, with the failure semantics.
    """
    with atomic_output(path) as tmp:
        writer(tmp)
    return Path(path)


def atomic_files(folder: str | os.PathLike[str], writers: Mapping[str, Callable[[Path], object]]) -> dict[str, Path]:
    """Write every file of ``writers`` into ``folder``, or none of them.

    Each ``writers[name](tmp)`` writes the complete file to a temporary path next to ``folder / name``. Only
    when every writer has succeeded are the files renamed into place; if one raises, every temporary file is
    removed, existing files are left as they were, the folders this call created are removed again, and the
    exception propagates.

    Parameters
    ----------
    folder : str or os.PathLike
        Destination folder; created (with parents) if missing.
    writers : mapping of str to callable
        File name → writer taking the temporary path.

    Returns
    -------
    dict of str to pathlib.Path
        File name → its final path, in the order of ``writers``.
    """
    folder = Path(folder)
    missing = [path for path in (folder, *folder.parents) if not path.exists()]
    folder.mkdir(parents=True, exist_ok=True)
    try:
        with contextlib.ExitStack() as stack:
            for name, write in writers.items():
                write(stack.enter_context(atomic_output(folder / name)))
    except BaseException:
        for path in missing:
            with contextlib.suppress(OSError):
                path.rmdir()
        raise
    return {name: folder / name for name in writers}

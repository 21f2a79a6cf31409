"""Atomic file output: write to a temporary name, rename into place on success.

Every file phonglab writes goes through :func:`atomic_output` (or its callable
form :func:`atomic_write`), and the files of one command through
:func:`atomic_files`, which renames them into place together or not at all.
The temporary file lives in the destination folder,
so the final :func:`os.replace` is a same-file-system rename: readers see either
the old file or the complete new one, never a partial write. If the writer
raises, the temporary file is removed and an existing destination is left
byte-identical. A write holds a lock on its temporary, so a process killed
mid-write (SIGKILL, power loss) leaves a temporary that the next write of the
same file recognises as stale and removes.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import os
import stat
import tempfile
import types
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

fcntl: types.ModuleType | None
try:
    import fcntl
except ImportError:  # Windows: no flock, so no removal of stale temporaries
    fcntl = None

__all__ = ["atomic_files", "atomic_output", "atomic_write", "remove_stale_temporaries", "scratch_file",
           "temporary_prefix"]


_NAME_MAX = 255
"""The longest file name, in bytes, of the file systems phonglab writes to (ext4, XFS, APFS, NTFS)."""
_RANDOM = 8
"""Characters `tempfile.mkstemp` puts after the prefix."""
_RANDOM_CHARACTERS = frozenset("abcdefghijklmnopqrstuvwxyz0123456789_")
_OPEN_TEMPORARIES: set[Path] = set()
"""The temporaries this process is writing now: a write to one of them is part of a write already atomic."""


def temporary_prefix(name: str) -> str:
    """Return the temporary-name prefix for the file ``name``: ``.NAME.tmp-``.

    A name too long for ``.NAME.tmp-XXXXXXXX`` to be a valid file name (a 240-character output name) keeps
    its first 100 bytes' worth of characters and a hash of the whole name instead: ``.NAME[:100]~HASH.tmp-``.
    Either way one name always gives the same prefix, so the temporaries a killed write left behind can be
    found again.
    """
    prefix = f".{name}.tmp-"
    if len(os.fsencode(prefix)) + _RANDOM <= _NAME_MAX:
        return prefix
    digest = hashlib.sha256(os.fsencode(name)).hexdigest()[:16]
    short = name[:100]
    while len(os.fsencode(short)) > 100:  # non-ASCII names: 100 bytes, not characters
        short = short[:-1]
    return f".{short}~{digest}.tmp-"


def _is_temporary_of(entry: str, prefix: str) -> bool:
    """Whether the file name ``entry`` is a temporary `tempfile.mkstemp` made with ``prefix``.

    (The random part is letters, digits and ``_``: another file's temporary, ``.NAME.tmp-….tmp-XXXXXXXX``,
    never matches.)
    """
    random = entry[len(prefix):]
    return entry.startswith(prefix) and bool(random) and set(random) <= _RANDOM_CHARACTERS


def remove_stale_temporaries(destination: str | os.PathLike[str]) -> list[Path]:
    """Delete the temporaries of ``destination`` that no running write owns (left by a killed process).

    Every write holds an exclusive `fcntl.flock` lock on its temporary until it ends, and the OS releases
    it when the process dies, even by SIGKILL; a temporary whose lock can be taken is stale. Temporaries of
    running writes (another process writing the same file) are left alone. Where the OS has no ``flock``
    nothing is removed.

    Returns
    -------
    list of pathlib.Path
        The temporaries removed.
    """
    destination = Path(destination)
    prefix = temporary_prefix(destination.name)
    removed = []
    try:
        names = [entry for entry in os.listdir(destination.parent) if _is_temporary_of(entry, prefix)]
    except OSError:
        return []
    for name in names:
        candidate = destination.parent / name
        if _remove_if_unlocked(candidate):
            removed.append(candidate)
    return removed


def _remove_if_unlocked(path: Path) -> bool:
    """Remove the regular file ``path`` if no process holds a lock on it (never where locks are unknown)."""
    if fcntl is None:
        return False
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        if not _same_file(path, fd):  # replaced since it was opened
            return False
        path.unlink()
        return True
    except OSError:  # locked: a running write owns it
        return False
    finally:
        os.close(fd)


def _same_file(path: Path, fd: int) -> bool:
    """Whether ``path`` still names the regular file open as ``fd``."""
    try:
        named = path.stat(follow_symlinks=False)
    except OSError:
        return False
    opened = os.fstat(fd)
    return stat.S_ISREG(opened.st_mode) and (named.st_dev, named.st_ino) == (opened.st_dev, opened.st_ino)


def _locked_temporary(directory: Path, prefix: str) -> tuple[int, Path]:
    """Create a temporary ``prefix``XXXXXXXX in ``directory`` and lock it; returns its descriptor and path.

    (A `remove_stale_temporaries` elsewhere may remove it between its creation and the lock; then another
    is made.)
    """
    while True:
        fd, name = tempfile.mkstemp(prefix=prefix, dir=directory)
        tmp = Path(name)
        if fcntl is None:
            return fd, tmp
        fcntl.flock(fd, fcntl.LOCK_EX)
        if _same_file(tmp, fd):
            return fd, tmp
        os.close(fd)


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


def atomic_output(path: str | os.PathLike[str]) -> contextlib.AbstractContextManager[Path]:
    """Yield a temporary path next to ``path`` and rename it into place on success.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file. Its folder must exist.

    Yields
    ------
    pathlib.Path
        An empty temporary file ``.NAME.tmp-XXXXXXXX`` in the destination folder
        (see `temporary_prefix`), locked for the duration of the write. The caller
        writes the complete file there (opening it for writing, or handing the path
        to a library writer). Where ``path`` is itself a temporary this process is
        writing (a writer that writes atomically, called inside another atomic
        write), it is yielded unchanged: the outer write renames it into place.

    Raises
    ------
    FileNotFoundError
        If the destination folder does not exist, or the temporary file was
        removed by the caller before the block ended.
    OSError
        An `OSError` the block raises about the temporary file (a full disk,
        say) is raised again about ``path``, the file the user named.

    Notes
    -----
    Temporaries of ``path`` that killed processes left behind are removed first
    (`remove_stale_temporaries`). On normal exit the temporary file is fsynced, given the destination's mode
    (or the default mode for a new file) and moved over ``path`` with
    :func:`os.replace`; the folder is then fsynced. On any exception, including
    :class:`KeyboardInterrupt`, the temporary file is removed, ``path`` is not
    touched and the exception propagates.

    Examples
    --------
    >>> with atomic_output("out.txt") as tmp:  # doctest: +SKIP
    ...     tmp.write_text("complete contents")
    """
    return _atomic_output(Path(path), sync_folder=True)


@contextlib.contextmanager
def _atomic_output(destination: Path, sync_folder: bool) -> Iterator[Path]:
    """`atomic_output` of ``destination``; the folder is fsynced after the rename only with ``sync_folder``."""
    if destination in _OPEN_TEMPORARIES:
        yield destination
        return
    directory = destination.parent
    remove_stale_temporaries(destination)
    try:
        fd, tmp = _locked_temporary(directory, temporary_prefix(destination.name))
    except OSError as error:
        raise _about(error, destination) from error
    _OPEN_TEMPORARIES.add(tmp)
    try:
        yield tmp
        _fsync_file(tmp)
        os.chmod(tmp, _final_mode(destination))
        os.replace(tmp, destination)
    except BaseException as error:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        if isinstance(error, OSError) and error.filename in (None, str(tmp)):
            raise _about(error, destination, tmp) from error
        raise
    finally:
        _OPEN_TEMPORARIES.discard(tmp)
        os.close(fd)
    if sync_folder:
        _fsync_directory(directory)


def _about(error: OSError, destination: Path, tmp: Path | None = None) -> OSError:
    """``error`` (about the temporary file ``tmp``, or no file) raised again about ``destination``.

    Its reason keeps the library's wording, with the temporary's name replaced by ``destination``'s.
    """
    reason = error.strerror if error.errno is not None and error.strerror else str(error)
    if tmp is not None:
        reason = reason.replace(str(tmp), os.fspath(destination))
    return OSError(error.errno if error.errno is not None else errno.EIO, reason, os.fspath(destination))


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
    when every writer has succeeded are the files renamed into place (each file fsynced first, the folder
    once after the last rename); if one raises, every temporary file is removed, existing files are left as
    they were, the folders this call created are removed again, and the exception propagates.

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
                write(stack.enter_context(_atomic_output(folder / name, sync_folder=False)))
    except BaseException:
        for path in missing:
            with contextlib.suppress(OSError):
                path.rmdir()
        raise
    _fsync_directory(folder)
    return {name: folder / name for name in writers}


@contextlib.contextmanager
def scratch_file(suffix: str = "") -> Iterator[Path]:
    """Yield an empty temporary file in the system's temporary folder; it is removed when the block ends.

    For a file wanted as bytes from a writer that only takes a path (read it back inside the block). The file
    counts as a temporary this process is writing, so an atomic writer called on it writes it in place: no
    rename and no fsync, as nothing is kept.

    Parameters
    ----------
    suffix : str, optional
        The end of its name (``".exr"``).
    """
    fd, name = tempfile.mkstemp(prefix="phonglab-scratch-", suffix=suffix)
    os.close(fd)
    path = Path(name)
    _OPEN_TEMPORARIES.add(path)
    try:
        yield path
    finally:
        _OPEN_TEMPORARIES.discard(path)
        with contextlib.suppress(FileNotFoundError):
            path.unlink()

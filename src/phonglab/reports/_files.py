"""Write a report's several files all or nothing."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Mapping
from pathlib import Path

from ..io.atomic import atomic_output

__all__ = ["write_files"]


def write_files(folder: str | os.PathLike[str], writers: Mapping[str, Callable[[Path], object]]) -> dict[str, Path]:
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

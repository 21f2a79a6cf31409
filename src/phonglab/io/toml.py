"""Reading a TOML file with one-line errors that name the file (scene files and jobs files)."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from .files import read_limited

__all__ = ["parse_toml", "read_toml"]


def read_toml(path: Path, kind: str, error: type[ValueError]) -> tuple[dict[str, Any], bytes]:
    """Parse the TOML file ``path``; returns (document, raw bytes).

    Raises ``error`` with ``PATH: no such KIND file`` (or another reason the file cannot be read: not a regular
    file, larger than `phonglab.io.files.MAX_TEXT_BYTES`), ``NAME: not a UTF-8 text file``, ``NAME: TOML syntax
    error: …`` (nesting too deep for the parser included), where ``kind`` is e.g. ``"scene"`` or ``"jobs"``.
    """
    content = read_limited(path, kind, error)
    return parse_toml(content, path.name, error), content


def parse_toml(content: bytes, name: str, error: type[ValueError]) -> dict[str, Any]:
    """Parse TOML ``content`` read from ``name`` (a file name, or ``<stdin>``), with `read_toml`'s errors."""
    try:
        return tomllib.loads(content.decode("utf-8"))
    except RecursionError:
        raise error(f"{name}: TOML syntax error: arrays or tables nested too deeply for the parser") from None
    except UnicodeDecodeError:
        raise error(f"{name}: not a UTF-8 text file") from None
    except tomllib.TOMLDecodeError as failure:
        raise error(f"{name}: TOML syntax error: {failure}") from None

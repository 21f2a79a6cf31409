"""Reading a TOML file with one-line errors that name the file (scene files and jobs files)."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

__all__ = ["read_toml"]


def read_toml(path: Path, kind: str, error: type[ValueError]) -> tuple[dict[str, Any], bytes]:
    """Parse the TOML file ``path``; returns (document, raw bytes).

    Raises ``error`` with ``PATH: no such KIND file``, ``NAME: not a UTF-8 text file`` or ``NAME: TOML syntax
    error: …``, where ``kind`` is e.g. ``"scene"`` or ``"jobs"``.
    """
    try:
        content = path.read_bytes()
    except FileNotFoundError:
        raise error(f"{path}: no such {kind} file") from None
    except OSError as failure:
        raise error(f"{path}: cannot read the {kind} file ({failure.strerror})") from None
    try:
        return tomllib.loads(content.decode("utf-8")), content
    except UnicodeDecodeError:
        raise error(f"{path.name}: not a UTF-8 text file") from None
    except tomllib.TOMLDecodeError as failure:
        raise error(f"{path.name}: TOML syntax error: {failure}") from None

"""Dotted keys into scene documents: ``lights[0].diffuse`` ↔ ``("lights", 0, "diffuse")``, lookups, `set_key`.

A key is names of letters, digits, ``_`` and ``-`` joined by ``.``, each with optional ``[i]`` array indices;
jobs files use such keys for overrides, sweeps and name-template fields, the command line for ``--set``.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from .errors import InputError

__all__ = ["flatten_keys", "format_key", "lookup_key", "parse_key", "set_key"]

_KEY_SEGMENT = re.compile(r"([A-Za-z0-9_-]+)((?:\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")


def parse_key(text: str) -> tuple[str | int, ...]:
    """Split a dotted key such as ``lights[0].diffuse`` into its path, ``("lights", 0, "diffuse")``.

    Raises
    ------
    InputError
        If ``text`` is not a dotted key (names of letters, digits, ``_`` and ``-``, each with optional
        ``[i]`` indices).
    """
    path: list[str | int] = []
    for segment in text.split("."):
        match = _KEY_SEGMENT.fullmatch(segment)
        if match is None:
            raise InputError("not a dotted key such as materials.gold.shininess or lights[0].diffuse", value=text)
        path.append(match.group(1))
        path.extend(int(i) for i in _INDEX.findall(match.group(2)))
    return tuple(path)


def format_key(path: Sequence[str | int]) -> str:
    """The dotted text of a key path: ``("lights", 0, "diffuse")`` → ``lights[0].diffuse``."""
    text = ""
    for segment in path:
        text += f"[{segment}]" if isinstance(segment, int) else (f".{segment}" if text else segment)
    return text


def flatten_keys(table: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """Yield (dotted key, value) for the leaves of nested tables (TOML dotted keys nest)."""
    for key, value in table.items():
        dotted = f"{prefix}.{key}" if prefix else key
        if isinstance(value, Mapping):
            yield from flatten_keys(value, dotted)
        else:
            yield dotted, value


def lookup_key(doc: Any, path: tuple[str | int, ...]) -> Any:
    """The value at key ``path`` of a document of nested dicts and lists.

    Raises
    ------
    KeyError
        With the first segment of ``path`` that ``doc`` does not have.
    """
    node = doc
    for segment in path:
        if isinstance(segment, int):
            if not isinstance(node, list) or not 0 <= segment < len(node):
                raise KeyError(segment)
        elif not isinstance(node, dict) or segment not in node:
            raise KeyError(segment)
        node = node[segment]
    return node


_ELEMENT = {"lights": "light", "objects": "object"}
"""What an element of a scene's arrays of tables is called in messages."""


def set_key(doc: dict[str, Any], path: tuple[str | int, ...], value: Any) -> None:
    """Set key ``path`` of a document of nested dicts and lists to ``value``, making missing tables on the way.

    An array element must exist already (``lights[9]`` of a scene with four lights is an error).

    Raises
    ------
    InputError
        Keyed by the whole dotted key for a missing element (``no such light (the scene has 4)``), by the
        key of a value on the way that is not a table (or not an array) for that.
    """
    node: Any = doc
    for depth, segment in enumerate(path):
        if isinstance(segment, int):
            if not isinstance(node, list):
                raise InputError("expected an array", key=format_key(path[:depth]), value=node)
            if not 0 <= segment < len(node):
                element = _ELEMENT.get(str(path[depth - 1]) if depth else "", "element")
                raise InputError(f"no such {element} (the scene has {len(node)})", key=format_key(path))
        elif not isinstance(node, dict):
            raise InputError("expected a table", key=format_key(path[:depth]), value=node)
        elif depth < len(path) - 1 and segment not in node:
            node[segment] = [] if isinstance(path[depth + 1], int) else {}
        if depth == len(path) - 1:
            node[segment] = value
        else:
            node = node[segment]

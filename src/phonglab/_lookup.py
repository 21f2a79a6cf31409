"""One choose-by-name for every registry.

The exact name, then the case-insensitive name or alias, else an `InputError` that lists the close matches
("did you mean …?") and the valid names.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TypeVar

from .errors import InputError

__all__ = ["choose", "close_matches", "suggest"]

_T = TypeVar("_T")


def close_matches(name: str, candidates: Iterable[str], n: int = 3) -> list[str]:
    """The up to ``n`` ``candidates`` closest to ``name``, compared case-insensitively, best first."""
    import difflib  # only once a name is wrong: every command imports this module

    by_folded: dict[str, str] = {}
    for candidate in candidates:
        by_folded.setdefault(candidate.casefold(), candidate)
    close = difflib.get_close_matches(name.strip().casefold(), list(by_folded), n=n, cutoff=0.6)
    return [by_folded[c] for c in close]


def suggest(name: str, candidates: Iterable[str], n: int = 3) -> str:
    """A ``" (did you mean 'a', 'b'?)"`` hint for ``name`` among ``candidates`` (case-insensitive), or ``""``."""
    close = close_matches(name, candidates, n)
    return f" (did you mean {', '.join(repr(c) for c in close)}?)" if close else ""


def choose(name: object, registry: Mapping[str, _T], what: str | None, *, key: str | None = None,
           aliases: Mapping[str, str] | None = None) -> str:
    """The canonical key of ``registry`` that ``name`` stands for.

    Parameters
    ----------
    name
        The name asked for: a registry key, or (case-insensitively, surrounding spaces ignored) a key or an
        alias.
    registry
        Canonical name → entry.
    what
        What the registry holds, for the message (``"working space"``, ``"display"``); ``None`` words the
        message as ``must be one of …`` (a plain choice among a few values).
    key
        Key path of ``name`` in its input, carried by the error.
    aliases
        Alias → canonical name; aliases are matched case-insensitively and suggested like names.

    Returns
    -------
    str
        The canonical name (a key of ``registry``).

    Raises
    ------
    InputError
        For a name that is not a string or matches nothing; the reason lists the close matches and the valid
        names.
    """
    if not isinstance(name, str):
        raise InputError(f"expected the name of a {what or 'choice'}", key=key, value=name)
    if name in registry:
        return name
    folded = name.strip().casefold()
    table = {canonical.casefold(): canonical for canonical in registry}
    table.update({alias.casefold(): canonical for alias, canonical in (aliases or {}).items()})
    if folded in table:
        return table[folded]
    spelled = {**{c: c for c in registry}, **(aliases or {})}
    close = list(dict.fromkeys(spelled[c] for c in close_matches(name, spelled)))
    hint = f" (did you mean {', '.join(repr(c) for c in close)}?)" if close else ""
    listed = ", ".join(repr(c) for c in registry)
    reason = f"must be one of {listed}{hint}" if what is None else f"unknown {what}{hint}; valid: {listed}"
    raise InputError(reason, key=key, value=name)

"""The errors phonglab raises for bad input: the file, the key path and the value travel as data.

An `InputError` carries

- ``source``: where the input came from (a file name, ``"<stdin>"``, ``"--set"``), or ``None`` for an API call;
- ``key``: the dotted key path inside it (``"lights[2].cutoff"``), or ``None`` for the input as a whole;
- ``value``: the offending value (`NO_VALUE` where there is none, e.g. a missing key);
- ``reason``: what is wrong, without the key and without the value (``"must be in [0, 90] or 180"``).

``str(error)`` is the one line the command line prints after ``phonglab: error:``:
``scene.toml: lights[2].cutoff: must be in [0, 90] or 180, got 120``. Callers that add context (a loader that
knows the file, a table that knows the key prefix) use `InputError.within`, never a regex on the message.
"""

from __future__ import annotations

import math
import sys
from typing import Any, Final, Self, TypeVar, overload

__all__ = ["NO_VALUE", "InputError", "JobsError", "PhonglabError", "SceneError", "join_key"]


class _NoValue:
    """The type of `NO_VALUE`."""

    def __repr__(self) -> str:
        return "NO_VALUE"


NO_VALUE: Final = _NoValue()
"""Marks an `InputError` that has no offending value to show (a missing key, a whole file)."""

def join_key(prefix: str | None, key: str | None) -> str | None:
    """Join two key paths.

    ``("lights[2]", "cutoff")`` → ``"lights[2].cutoff"``, ``("lights", "[2]")`` → ``"lights[2]"``; either
    may be ``None`` or empty.
    """
    if not prefix:
        return key or None
    if not key:
        return prefix
    return f"{prefix}{key}" if key.startswith("[") else f"{prefix}.{key}"


def describe_value(value: object) -> str:
    """Return the value as an error message shows it.

    ``repr`` for Python values, a compact list for arrays, and non-finite floats written the way a TOML file
    holds them (``nan``, ``inf``).
    """
    np = sys.modules.get("numpy")  # not imported: the value is no array (``phonglab --version`` loads no numpy)
    if np is not None and isinstance(value, np.ndarray):
        # legacy=False: importing colour-science switches numpy's global printing to its 1.13 style
        return np.array2string(value, separator=", ", threshold=12, legacy=False)
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    text = repr(value)
    return text if len(text) <= 200 else text[:197] + "..."


class PhonglabError(Exception):
    """Base class of the errors phonglab raises on purpose."""


class InputError(PhonglabError, ValueError):
    """Bad input: a value that fails validation, an unknown name, a malformed file.

    Parameters
    ----------
    reason
        What is wrong, worded without the key and the value (``"must be >= 0"``).
    key
        Dotted key path of the value inside its source (``"objects[1].radius"``), or ``None``.
    value
        The offending value, or `NO_VALUE`.
    source
        The file (or other source) the input came from, or ``None``.
    """

    def __init__(self, reason: str, *, key: str | None = None, value: Any = NO_VALUE,
                 source: str | None = None) -> None:
        super().__init__(reason, key, value, source)
        self.reason = reason
        self.key = key
        self.value = value
        self.source = source

    def __str__(self) -> str:
        parts = [part for part in (self.source, self.key) if part]
        text = self.reason if self.value is NO_VALUE else f"{self.reason}, got {describe_value(self.value)}"
        return ": ".join([*parts, text])

    @overload
    def within(self, prefix: str | None = None, *, source: str | None = None, cls: None = None) -> Self: ...

    @overload
    def within(self, prefix: str | None = None, *, source: str | None = None, cls: type[_E]) -> _E: ...

    def within(self, prefix: str | None = None, *, source: str | None = None,
               cls: type[InputError] | None = None) -> InputError:
        """A copy of this error seen from further out.

        Parameters
        ----------
        prefix
            Key path to put in front of this error's key (``"lights[2]"`` makes ``"cutoff"`` into
            ``"lights[2].cutoff"``).
        source
            The source to name, where this error has none yet.
        cls
            The error class of the copy (e.g. `SceneError`); default: this error's class.

        Returns
        -------
        InputError
            The new error, with the same reason and value.
        """
        return (cls or type(self))(self.reason, key=join_key(prefix, self.key), value=self.value,
                                   source=self.source or source)


_E = TypeVar("_E", bound=InputError)


class SceneError(InputError):
    """A malformed scene file or scene dict."""


class JobsError(InputError):
    """A malformed jobs file or jobs dict."""

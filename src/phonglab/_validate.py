"""The one validator family.

``as_*(value, name)`` returns the checked value or raises an `InputError` whose ``key`` is ``name`` and whose
``value`` is the value given (callers further out add the file and key prefix with `InputError.within`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from ._lookup import choose
from .errors import InputError

__all__ = ["as_choice", "as_direction", "as_flag", "as_integer", "as_nonnegative", "as_numbers", "as_positive",
           "as_scalar", "as_string", "as_triple"]


def as_numbers(value: object, name: str, length: int) -> tuple[float, ...]:
    """Return ``value`` as a tuple of ``length`` finite floats.

    Parameters
    ----------
    value
        A sequence or array of ``length`` real numbers (a scalar is not accepted: colours and positions are
        triples, and silently broadcasting a scalar hides mistakes).
    name
        The parameter name, the error's ``key``.
    length
        How many numbers.

    Raises
    ------
    InputError
        If ``value`` is not a sequence of ``length`` real numbers, or a component is NaN or infinite.
    """
    reason = f"expected an array of {length} numbers"
    if isinstance(value, (str, bytes)) or not isinstance(value, (Iterable, np.ndarray)):
        raise InputError(reason, key=name, value=value)
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(reason, key=name, value=value) from None
    if array.shape != (length,):
        raise InputError(reason, key=name, value=value)
    if not np.all(np.isfinite(array)):
        raise InputError("must be finite", key=name, value=value)
    return tuple(float(c) for c in array)


def as_triple(value: object, name: str) -> tuple[float, float, float]:
    """Return ``value`` as a tuple of three finite floats (`as_numbers` with ``length=3``)."""
    x, y, z = as_numbers(value, name, 3)
    return (x, y, z)


def as_direction(value: object, name: str) -> tuple[float, float, float]:
    """Return ``value`` as a unit-length triple; a zero-length vector raises `InputError`."""
    triple = as_triple(value, name)
    length = math.sqrt(sum(c * c for c in triple))
    if length == 0.0 or not math.isfinite(length):
        raise InputError("must be a non-zero direction", key=name, value=value)
    return (triple[0] / length, triple[1] / length, triple[2] / length)


def as_scalar(value: object, name: str) -> float:
    """Return ``value`` as a finite float (``bool`` is rejected)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError("expected a number", key=name, value=value)
    number = float(value)
    if not math.isfinite(number):
        raise InputError("must be finite", key=name, value=value)
    return number


def as_nonnegative(value: object, name: str) -> float:
    """Return ``value`` as a finite float ≥ 0."""
    number = as_scalar(value, name)
    if number < 0.0:
        raise InputError("must be >= 0", key=name, value=value)
    return number


def as_flag(value: object, name: str) -> bool:
    """Return ``value`` if it is a ``bool``; anything else raises `InputError`."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputError("expected true or false", key=name, value=value)
    return bool(value)


def as_positive(value: object, name: str) -> float:
    """Return ``value`` as a finite float > 0."""
    number = as_scalar(value, name)
    if number <= 0.0:
        raise InputError("must be > 0", key=name, value=value)
    return number


def as_integer(value: object, name: str, minimum: int | None = None) -> int:
    """Return ``value`` if it is an integer (``bool`` is rejected), at least ``minimum`` if given."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError("expected an integer", key=name, value=value)
    if minimum is not None and value < minimum:
        raise InputError(f"must be >= {minimum}", key=name, value=value)
    return int(value)


def as_string(value: object, name: str) -> str:
    """Return ``value`` if it is a ``str``; anything else raises `InputError`."""
    if not isinstance(value, str):
        raise InputError("expected a string", key=name, value=value)
    return value


def as_choice(value: object, name: str, choices: tuple[str, ...]) -> str:
    """Return the one of ``choices`` that ``value`` names (exactly, or case-insensitively).

    Anything else raises an `InputError` that lists ``choices`` and the close matches.
    """
    return choose(value, dict.fromkeys(choices), None, key=name)

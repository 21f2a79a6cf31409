"""Validation helpers shared by the value objects: every error names the parameter and the value."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

__all__ = ["vector3", "as_triple", "as_direction", "as_scalar", "as_nonnegative", "as_flag", "as_choice"]


def _describe(value: object) -> str:
    return repr(value) if not isinstance(value, np.ndarray) else np.array2string(value, separator=", ")


def as_triple(value: object, name: str) -> tuple[float, float, float]:
    """Return ``value`` as a tuple of three finite floats.

    Parameters
    ----------
    value
        A sequence or array of three real numbers (a scalar is not accepted: colours and positions are
        triples, and silently broadcasting a scalar hides mistakes).
    name
        The parameter name used in error messages.

    Raises
    ------
    TypeError
        If ``value`` is not a sequence of three real numbers.
    ValueError
        If any component is NaN or infinite.
    """
    if isinstance(value, (str, bytes)) or not isinstance(value, (Iterable, np.ndarray)):
        raise TypeError(f"{name}: expected three numbers, got {_describe(value)}")
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected three numbers, got {_describe(value)}") from None
    if array.shape != (3,):
        raise TypeError(f"{name}: expected three numbers, got {_describe(value)}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: must be finite, got {_describe(value)}")
    return (float(array[0]), float(array[1]), float(array[2]))


def as_direction(value: object, name: str) -> tuple[float, float, float]:
    """Return ``value`` as a unit-length triple; a zero-length vector raises ``ValueError``."""
    triple = as_triple(value, name)
    length = math.sqrt(sum(c * c for c in triple))
    if length == 0.0 or not math.isfinite(length):
        raise ValueError(f"{name}: must be a non-zero direction, got {_describe(value)}")
    return (triple[0] / length, triple[1] / length, triple[2] / length)


def as_scalar(value: object, name: str) -> float:
    """Return ``value`` as a finite float (``bool`` is rejected)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number, got {_describe(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{name}: must be finite, got {_describe(value)}")
    return number


def as_nonnegative(value: object, name: str) -> float:
    """Return ``value`` as a finite float ≥ 0."""
    number = as_scalar(value, name)
    if number < 0.0:
        raise ValueError(f"{name}: must be >= 0, got {_describe(value)}")
    return number


def as_flag(value: object, name: str) -> bool:
    """Return ``value`` if it is a ``bool``; anything else raises ``TypeError``."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected true or false, got {_describe(value)}")
    return bool(value)


def as_choice(value: object, name: str, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``."""
    if not isinstance(value, str) or value not in choices:
        listed = ", ".join(repr(c) for c in choices)
        raise ValueError(f"{name}: must be one of {listed}, got {_describe(value)}")
    return value


def vector3(name: str, value: object) -> tuple[float, float, float]:
    """Return ``value`` as three finite floats or raise ``ValueError`` naming ``name`` (geometry, camera)."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be three finite numbers, got {value!r}") from None
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be three finite numbers, got {value!r}")
    return (float(array[0]), float(array[1]), float(array[2]))

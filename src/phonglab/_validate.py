"""The one validator family.

``as_*(value, name)`` returns the checked value or raises an `InputError` whose ``key`` is ``name`` and whose
``value`` is the value given (callers further out add the file and key prefix with `InputError.within`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence

import numpy as np

from ._lookup import choose
from .errors import InputError

__all__ = ["FLOAT32_MAX", "PLAIN_NAME", "as_choice", "as_direction", "as_flag", "as_integer", "as_nonnegative",
           "as_numbers", "as_positive", "as_scalar", "as_string", "as_triple"]

PLAIN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
"""A file base name phonglab writes under (``output.name``, ``--name``, a batch job's name): a letter or digit,
then letters, digits, ``.``, ``_`` and ``-``."""

FLOAT32_MAX = float(np.finfo(np.float32).max)
"""The largest magnitude a number may have (≈ 3.4e38): the shading kernel computes in float32."""

_OUT_OF_RANGE = f"must be at most {FLOAT32_MAX:.7g} in magnitude (float32's largest)"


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
        If ``value`` is not a sequence of ``length`` real numbers, or a component is NaN, infinite or beyond
        float32's range (`FLOAT32_MAX`).
    """
    reason = f"expected an array of {length} numbers"
    if isinstance(value, (list, tuple)) and _PLAIN_NUMBERS.issuperset(map(type, value)):
        return _plain_numbers(value, name, length, reason)
    if isinstance(value, (str, bytes)) or not isinstance(value, (Iterable, np.ndarray)):
        raise InputError(reason, key=name, value=value)
    try:
        array = np.asarray(value, dtype=np.float64)
    except OverflowError:  # an integer beyond float64's range
        raise InputError(_OUT_OF_RANGE, key=name, value=value) from None
    except (TypeError, ValueError):
        raise InputError(reason, key=name, value=value) from None
    if array.shape != (length,) or isinstance(value, np.ndarray) and value.dtype == np.bool_:
        raise InputError(reason, key=name, value=value)
    if not np.all(np.isfinite(array)):
        raise InputError("must be finite", key=name, value=value)
    if np.any(np.abs(array) > FLOAT32_MAX):
        raise InputError(_OUT_OF_RANGE, key=name, value=value)
    return tuple(float(c) for c in array)


_PLAIN_NUMBERS = frozenset((float, int, bool))
"""The element types `as_numbers` checks in plain Python (numpy would convert each as ``float`` does)."""


def _plain_numbers(value: Sequence[float], name: str, length: int, reason: str) -> tuple[float, ...]:
    """`as_numbers` of a list or tuple of `_PLAIN_NUMBERS`: the same value or error, without numpy."""
    try:
        numbers = tuple(map(float, value))
    except OverflowError:  # an integer beyond float64's range
        raise InputError(_OUT_OF_RANGE, key=name, value=value) from None
    if len(numbers) != length:
        raise InputError(reason, key=name, value=value)
    if not all(map(math.isfinite, numbers)):
        raise InputError("must be finite", key=name, value=value)
    if max(map(abs, numbers), default=0.0) > FLOAT32_MAX:
        raise InputError(_OUT_OF_RANGE, key=name, value=value)
    return numbers


def as_triple(value: object, name: str) -> tuple[float, float, float]:
    """Return ``value`` as a tuple of three finite floats (`as_numbers` with ``length=3``)."""
    x, y, z = as_numbers(value, name, 3)
    return (x, y, z)


_UNIT_TOLERANCE = 2.0**-50
"""How far from 1 a squared length may be for a vector to count as unit length already (4 ulp; a normalised
vector's is within 3)."""


def as_direction(value: object, name: str) -> tuple[float, float, float]:
    """Return ``value`` as a unit-length triple; a zero-length vector raises `InputError`.

    A vector of unit length to within rounding (squared length within `_UNIT_TOLERANCE` of 1) is returned as
    it is, so a stored direction written out and read back is the same triple.
    """
    triple = as_triple(value, name)
    if abs(math.fsum(c * c for c in triple) - 1.0) <= _UNIT_TOLERANCE:
        return triple
    largest = max(abs(c) for c in triple)
    if largest == 0.0:
        raise InputError("must be a non-zero direction", key=name, value=value)
    x, y, z = (c / largest for c in triple)  # scaled first: no overflow or underflow in the squares
    length = math.sqrt(x * x + y * y + z * z)
    return (x / length, y / length, z / length)


def as_scalar(value: object, name: str) -> float:
    """Return ``value`` as a finite float within float32's range, `FLOAT32_MAX` (``bool`` is rejected)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError("expected a number", key=name, value=value)
    try:
        number = float(value)
    except OverflowError:  # an integer beyond float64's range
        raise InputError(_OUT_OF_RANGE, key=name, value=value) from None
    if not math.isfinite(number):
        raise InputError("must be finite", key=name, value=value)
    if abs(number) > FLOAT32_MAX:
        raise InputError(_OUT_OF_RANGE, key=name, value=value)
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

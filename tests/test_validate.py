"""The validator family: each as_*(value, name) returns the value or an InputError keyed name."""

import math

import numpy as np
import pytest

from phonglab._validate import (
    as_choice,
    as_direction,
    as_flag,
    as_integer,
    as_nonnegative,
    as_numbers,
    as_positive,
    as_scalar,
    as_string,
    as_triple,
)
from phonglab.errors import InputError


class TestAccepts:
    def test_triple(self):
        assert as_triple([1, 2, 3], "p") == (1.0, 2.0, 3.0)
        assert as_triple(np.array([1, 2, 3], dtype=np.int32), "p") == (1.0, 2.0, 3.0)

    def test_numbers(self):
        assert as_numbers((0, 0, 1, 0), "position", 4) == (0.0, 0.0, 1.0, 0.0)

    def test_direction_is_unit(self):
        assert as_direction((3, 0, 4), "d") == pytest.approx((0.6, 0.0, 0.8))

    def test_scalars(self):
        assert as_scalar(np.float32(1.5), "x") == 1.5 and isinstance(as_scalar(2, "x"), float)
        assert as_nonnegative(0, "x") == 0.0 and as_positive(1e-9, "x") == 1e-9
        assert as_integer(np.int64(3), "n", minimum=3) == 3
        assert as_flag(np.bool_(True), "f") is True
        assert as_string("a", "s") == "a"
        assert as_choice("FINAL", "clamp", ("none", "final")) == "final"


@pytest.mark.parametrize(
    ("call", "value", "reason"),
    [
        (lambda v: as_triple(v, "k"), "red", "expected an array of 3 numbers"),
        (lambda v: as_triple(v, "k"), 1.0, "expected an array of 3 numbers"),
        (lambda v: as_triple(v, "k"), [1, 2], "expected an array of 3 numbers"),
        (lambda v: as_triple(v, "k"), [[1, 2, 3]], "expected an array of 3 numbers"),
        (lambda v: as_triple(v, "k"), [1, "x", 3], "expected an array of 3 numbers"),
        (lambda v: as_triple(v, "k"), [1, math.inf, 3], "must be finite"),
        (lambda v: as_numbers(v, "k", 2), [1, 2, 3], "expected an array of 2 numbers"),
        (lambda v: as_direction(v, "k"), (0, 0, 0), "must be a non-zero direction"),
        (lambda v: as_scalar(v, "k"), True, "expected a number"),
        (lambda v: as_scalar(v, "k"), "1", "expected a number"),
        (lambda v: as_scalar(v, "k"), math.nan, "must be finite"),
        (lambda v: as_nonnegative(v, "k"), -0.5, "must be >= 0"),
        (lambda v: as_positive(v, "k"), 0, "must be > 0"),
        (lambda v: as_integer(v, "k"), 1.0, "expected an integer"),
        (lambda v: as_integer(v, "k"), False, "expected an integer"),
        (lambda v: as_integer(v, "k", minimum=1), 0, "must be >= 1"),
        (lambda v: as_flag(v, "k"), 1, "expected true or false"),
        (lambda v: as_string(v, "k"), 5, "expected a string"),
        (lambda v: as_choice(v, "k", ("a", "b")), "c", "must be one of 'a', 'b'"),
    ],
)
def test_rejects_with_key_value_and_reason(call, value, reason):
    with pytest.raises(InputError) as caught:
        call(value)
    error = caught.value
    assert (error.key, error.reason) == ("k", reason)
    assert error.value is value


@pytest.mark.parametrize("value", [
    [1, 2.5, 3], (True, -0.0, 7), [1e39, 1, 2], [10**400, 1, 2], [10**400, 1], [math.nan, 1], [math.inf, 1, 2],
    [1, 2], [1, 2, 3, 4], [-1e39, math.nan, 1], [2**63 + 1, 1, 1],
])
def test_a_list_of_plain_numbers_gives_what_the_same_numbers_as_an_array_give(value):
    """Lists and tuples of int, float and bool are checked in plain Python: the same value or the same error."""
    def outcome(candidate):
        try:
            return repr(as_triple(candidate, "k"))
        except InputError as error:
            assert error.value is candidate
            return error.key, error.reason

    as_objects = np.empty(len(value), dtype=object)  # numpy's conversion of the same Python numbers
    as_objects[:] = value
    assert outcome(value) == outcome(as_objects)

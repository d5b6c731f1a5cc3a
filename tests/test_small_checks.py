"""The validators' quick paths (small arrays, all-float lists, known keys, float spans)
give what their general paths give: the same values, the same errors at the same index."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tailload.cases.fields import MAX_MAGNITUDE, CaseError, check_keys, numbers
from tailload.model.checks import check_finite
from tailload.model.trajectory import WaypointTrajectory


@pytest.mark.parametrize("size", [1, 12, 64, 65, 1000])
@pytest.mark.parametrize("dtype", ["f8", "f4", "f2"])
def test_check_finite_finds_every_non_finite_value(size, dtype):
    good = np.linspace(-1e3, 1e3, size).astype(dtype)
    check_finite("x", good)
    check_finite("x", good.reshape(1, size, 1))
    for bad in (math.nan, math.inf, -math.inf):
        for where in {0, size // 2, size - 1}:
            arr = good.copy()
            arr[where] = bad
            with pytest.raises(ValueError, match=r"^x: must be finite \(no NaN or infinity\)$"):
                check_finite("x", arr)
            with pytest.raises(ValueError, match="must be finite"):
                check_finite("x", arr[::-1])  # strided


@pytest.mark.parametrize("size", [3, 200])
def test_check_finite_integers_and_other_kinds(size):
    for dtype in ("i1", "i8", "u1", "u8"):
        check_finite("n", np.full(size, np.iinfo(dtype).max, dtype=dtype))
    check_finite("n", np.array([2**62, -(2**62)]))
    for arr in (np.zeros(size, complex), np.zeros(size, bool), np.array(["a"] * size)):
        with pytest.raises(ValueError, match=r"^n: must be real numbers, got "):
            check_finite("n", arr)


def test_numbers_quick_path_keeps_values_and_errors():
    values = [0.0, -0.0, 1.5, MAX_MAGNITUDE, -MAX_MAGNITUDE, 5e-324]
    got = numbers(values, "k")
    assert got == values and got is not values
    assert [math.copysign(1.0, v) for v in got] == [math.copysign(1.0, v) for v in values]
    mixed = numbers([1, 2.5, -3], "k")  # integers become floats
    assert mixed == [1.0, 2.5, -3.0] and all(type(v) is float for v in mixed)
    cases = [
        ([1.0, math.nan, 2.0], r"^k\[1\]: must be finite, got nan$"),
        ([1.0, 2.0, math.inf], r"^k\[2\]: must be finite, got inf$"),
        ([1.0, True], r"^k\[1\]: must be a number, got boolean$"),
        ([1.0, "2"], r"^k\[1\]: must be a number, got string$"),
        ([2.0 * MAX_MAGNITUDE], r"^k\[0\]: must be between"),
        ([1.0, -2.0 * MAX_MAGNITUDE], r"^k\[1\]: must be between"),
    ]
    for value, message in cases:
        with pytest.raises(CaseError, match=message):
            numbers(value, "k")
    with pytest.raises(CaseError, match=r"^k: must have 2 values, got 3$"):
        numbers([1.0, 2.0, 3.0], "k", 2)


def test_check_keys_quick_path_keeps_its_messages():
    check_keys({"a": 1, "b": 2}, "t", {"a"}, {"b", "c"})
    check_keys({}, "", set(), {"b"})
    with pytest.raises(CaseError, match=r"^t\.lenght: unknown key \(did you mean 'length'\?\)"):
        check_keys({"lenght": 1.0, "mass": 1.0}, "t", {"length", "mass"}, set())
    with pytest.raises(CaseError, match=r"^t\.mass: required key is missing$"):
        check_keys({"length": 1.0}, "t", {"length", "mass"}, {"density"})
    with pytest.raises(CaseError, match=r"^x: unknown key; allowed: a$"):
        check_keys({"x": 0}, "", {"a"}, set())  # the unknown key before the missing one


@pytest.mark.parametrize(
    "durations",
    [(1.0, 2.0), [1.0, 2.0], np.array([1.0, 2.0]), (np.float64(1.0), 2), (1, 2.0)],
    ids=["tuple", "list", "array", "numpy-float", "int"],
)
def test_waypoint_durations_become_a_tuple_of_floats(durations):
    traj = WaypointTrajectory.from_beta(durations=durations, beta=[[0.0, 1.0, 0.0]])
    assert traj.durations == (1.0, 2.0)
    assert all(type(d) is float for d in traj.durations)


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (0.0, r"^durations\[1\]: must be > 0, got 0.0$"),
        (-1.0, r"^durations\[1\]: must be > 0, got -1.0$"),
        (math.inf, r"^durations\[1\]: must be a finite number, got inf$"),
        (math.nan, r"^durations\[1\]: must be a finite number, got nan$"),
    ],
)
def test_waypoint_durations_name_the_first_bad_span(bad, message):
    for durations in ((1.0, bad, 2.0), (1.0, bad, bad), [1.0, bad, -5.0]):
        with pytest.raises(ValueError, match=message):
            WaypointTrajectory.from_beta(durations=durations, beta=[[0.0, 1.0, 0.0, 0.0]])

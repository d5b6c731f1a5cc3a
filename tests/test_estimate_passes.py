"""The load estimate's two passes: the quick one on plain floats decides, the tracked one
(with the keys, for the message) runs only when the quick one finds a value beyond the
limit. They must agree exactly: the same logarithms bit for bit on cases within the limit,
and a refusal by one exactly where the other refuses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tailload.cases import limits
from tailload.cases.fields import CaseError


def _draw(rng: np.random.Generator, n_seg: int, n_span: int, wild: bool) -> dict:
    """A random estimate input: magnitudes from 1e-120 to 1e120 (``wild``) or ordinary,
    with exact zeros, repeated waypoints and bodies mixed in."""

    def value(low: float = -3.0, high: float = 3.0) -> float:
        if rng.random() < 0.08:
            return 0.0
        exponent = rng.uniform(-120.0, 120.0) if wild and rng.random() < 0.3 else None
        if exponent is None:
            exponent = rng.uniform(low, high)
        return float(rng.choice([-1.0, 1.0]) * 10.0**exponent)

    n_points = n_span + 1
    waypoints = np.array(
        [[[value(-2, 2), value(-2, 2)] for _ in range(n_points)] for _ in range(n_seg)]
    )
    for i in range(n_seg):  # a span with no change of curvature
        if rng.random() < 0.3:
            j = int(rng.integers(n_span))
            waypoints[i, j + 1] = waypoints[i, j]
    n_bodies = int(rng.integers(0, 3))
    return {
        "lengths": [abs(value(-2, 1)) or 0.1 for _ in range(n_seg)],
        "masses": [abs(value(-2, 1)) or 0.1 for _ in range(n_seg)],
        "densities": [(abs(value(-1, 1)), abs(value(-1, 1))) for _ in range(n_seg)],
        "body_masses": [abs(value(-2, 1)) for _ in range(n_bodies)],
        "body_inertias": [[abs(value(-4, 0)) for _ in range(3)] for _ in range(n_bodies)],
        "gravity": abs(value(-1, 1.5)),
        "radius": abs(value(-3, -1)),
        "durations": tuple(abs(value(-2, 1)) or 1.0 for _ in range(n_span)),
        "waypoints": waypoints,
        "waypoint_keys": [f"trajectory.segments[{i}].beta" for i in range(n_seg)],
    }


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


@pytest.mark.parametrize("wild", [False, True])
def test_quick_pass_is_the_tracked_pass_without_keys(wild):
    rng = np.random.default_rng(20261223 + wild)
    refused = within = 0
    for k in range(600):
        kw = _draw(rng, int(rng.integers(1, 5)), int(rng.integers(1, 4)), wild)
        quick_kw = {key: v for key, v in kw.items() if key != "waypoint_keys"}
        try:
            tracked = limits._check_case_estimate(True, **kw)
        except CaseError:
            with pytest.raises(limits._Exceeded):
                limits._quick_case_estimate(**quick_kw)
            refused += 1
            continue
        logs = limits._quick_case_estimate(**quick_kw)
        expected = (tracked.length, tracked.curvature, tracked.rate, tracked.force, tracked.moment)
        for got, want in zip(logs, expected):
            assert _same(got, want.log), (k, got, want.log)
        # and the public entry point returns these same estimates
        public = limits.check_case_estimate(**kw)
        for got, want in zip(
            (public.length, public.curvature, public.rate, public.force, public.moment), expected
        ):
            assert _same(got.log, want.log)
        assert public.tracked is not None
        within += 1
    # both outcomes are exercised in the wild draws, and most ordinary cases are within
    assert within > 50
    if wild:
        assert refused > 50


def _scaled(kw: dict, field: str, index: tuple, factor: float) -> dict:
    """``kw`` with one input value multiplied by ``factor``."""
    out = dict(kw)
    if field == "waypoints":
        out[field] = kw[field].copy()
        out[field][index] *= factor
        return out
    if field in ("gravity", "radius"):
        out[field] = kw[field] * factor
        return out
    rows = [list(row) if isinstance(row, (list, tuple)) else row for row in kw[field]]
    if len(index) == 1:
        rows[index[0]] *= factor
    else:
        rows[index[0]][index[1]] *= factor
    out[field] = tuple(rows) if isinstance(kw[field], tuple) else rows
    if field == "densities":
        out[field] = [tuple(row) for row in rows]
    return out


def _inputs(kw: dict) -> list[tuple[str, tuple]]:
    """Every non-zero input value of ``kw``, as (field, index)."""
    found: list[tuple[str, tuple]] = [("gravity", ()), ("radius", ())]
    for field in ("lengths", "masses", "body_masses", "durations"):
        found += [(field, (i,)) for i in range(len(kw[field]))]
    for field in ("densities", "body_inertias"):
        found += [(field, (i, j)) for i, row in enumerate(kw[field]) for j in range(len(row))]
    found += [("waypoints", tuple(ix)) for ix in np.argwhere(kw["waypoints"] != 0.0)]
    return found


def _refused_quick(kw: dict) -> bool:
    try:
        limits._quick_case_estimate(**{k: v for k, v in kw.items() if k != "waypoint_keys"})
    except limits._Exceeded:
        return True
    return False


def _refused_tracked(kw: dict) -> bool:
    try:
        limits._check_case_estimate(True, **kw)
    except CaseError:
        return True
    return False


def test_both_passes_refuse_from_the_same_value_on():
    """At the edge of the limit, for every input of random cases: scaling the value by
    ``10**t``, the quick pass's last accepted and first refused ``t`` (bisected to 1e-13)
    are accepted and refused by the tracked pass too. Every quantity the estimate checks,
    not only the five it returns, is then computed alike."""
    rng = np.random.default_rng(7)
    edges = 0
    for _ in range(12):
        kw = _draw(rng, int(rng.integers(1, 4)), int(rng.integers(1, 4)), wild=False)
        if _refused_tracked(kw):
            continue
        for field, index in _inputs(kw):
            for far in (-250.0, 250.0):
                if not _refused_quick(_scaled(kw, field, index, 10.0**far)):
                    continue
                lo, hi = 0.0, far
                while abs(hi - lo) > 1e-13 * max(1.0, abs(lo)):
                    mid = 0.5 * (lo + hi)
                    if _refused_quick(_scaled(kw, field, index, 10.0**mid)):
                        hi = mid
                    else:
                        lo = mid
                assert not _refused_tracked(_scaled(kw, field, index, 10.0**lo)), (field, lo)
                assert _refused_tracked(_scaled(kw, field, index, 10.0**hi)), (field, hi)
                edges += 1
    assert edges > 100


def test_a_refused_case_names_its_culprit_through_the_tracked_pass():
    kw = {
        "lengths": [0.25, 0.25],
        "masses": [1.0, 1.0],
        "densities": [(1.0, 1.0), (1.0, 1.0)],
        "body_masses": [],
        "body_inertias": [],
        "gravity": 9.81,
        "radius": 0.01,
        "durations": (1e-60, 1.0),
        "waypoints": np.array([[[0.0, 0.0], [2.0, 0.0], [0.0, 0.0]]] * 2),
        "waypoint_keys": ["trajectory.segments[0].beta", "trajectory.segments[1].beta"],
    }
    with pytest.raises(CaseError, match=r"^trajectory\.durations\[0\]: "):
        limits.check_case_estimate(**kw)

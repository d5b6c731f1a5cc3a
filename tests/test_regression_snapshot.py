"""Today's loading against the stored outputs of the numpy implementation, and against it live.

``tests/data/regression_snapshot.npz`` holds the base wrench, internal loads and sweep
metrics that the pure-numpy implementation computed before the compiled loop replaced
it (``tests/data/make_regression_snapshot.py`` says how, and from which commit). The
compiled loop must reproduce them to round-off: within 1e-14 of the peak loads for
the loads, within 1e-13 of each metric's scale for the sweep metrics. The numpy
implementation itself is kept (``tailload.model.loading_reference``) and compared
live on motions the snapshot does not hold (a user function of time, random sections).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from tailload import FunctionTrajectory, QuadratureOptions, base_loading, internal_loading
from tailload.model.loading_reference import base_loading_reference, internal_loading_reference

DATA = Path(__file__).with_name("data")
sys.path.insert(0, str(DATA))

from make_regression_snapshot import (  # noqa: E402
    all_cases,
    arc_lengths,
    stack,
    sweep_design,
    times,
)

SNAPSHOT = np.load(DATA / "regression_snapshot.npz")
CASES = all_cases()


def _scale(ref: np.ndarray) -> np.ndarray:
    """Per column of a (..., 12) stack: the peak |force| or |moment| over everything."""
    f = max(np.abs(ref[..., 0:3]).max(), np.abs(ref[..., 6:9]).max())
    m = max(np.abs(ref[..., 3:6]).max(), np.abs(ref[..., 9:12]).max())
    return np.repeat([f, m, f, m], 3)


def _deviation(value: np.ndarray, ref: np.ndarray) -> float:
    axes = tuple(range(value.ndim - 1))
    return float((np.abs(value - ref).max(axis=axes) / _scale(ref)).max())


def test_snapshot_covers_the_cases():
    names = {k.split("/")[0] for k in SNAPSHOT.files} - {"sweep", "commit"}
    assert names == set(CASES)
    assert SNAPSHOT["sweep/values"].shape[0] == 50


@pytest.mark.parametrize("name", sorted(CASES))
def test_base_loading_equals_snapshot(name):
    tail, traj = CASES[name]
    t = SNAPSHOT[f"{name}/t"]
    np.testing.assert_array_equal(t, times(traj))
    value = stack(base_loading(tail, traj, t))
    assert _deviation(value, SNAPSHOT[f"{name}/base"]) < 1e-14


@pytest.mark.parametrize("name", sorted(CASES))
def test_internal_loading_equals_snapshot(name):
    tail, traj = CASES[name]
    t, s = SNAPSHOT[f"{name}/t"], SNAPSHOT[f"{name}/s"]
    np.testing.assert_array_equal(s, arc_lengths(tail))
    value = stack(internal_loading(tail, traj, t, s))
    ref = SNAPSHOT[f"{name}/internal"]
    assert value.shape == ref.shape
    assert _deviation(value, ref) < 1e-14


@pytest.mark.parametrize("name", ["M4", "bodies", "wrap_2pi", "payload", "sharp_jump"])
def test_internal_loading_equals_numpy_reference_at_random_sections(name):
    """Random sections (inside pieces, at joints and bodies, repeated, unsorted), both ways."""
    tail, traj = CASES[name]
    rng = np.random.default_rng(sum(map(ord, name)))
    s = np.concatenate(
        [rng.uniform(0.0, tail.length, 37), tail.joints, [b.s for b in tail.bodies], [0.0]]
    )
    rng.shuffle(s)
    t = np.sort(rng.uniform(-0.1, traj.duration + 0.1, 57))
    ref = stack(internal_loading_reference(tail, traj, t, s))
    assert _deviation(stack(internal_loading(tail, traj, t, s)), ref) < 1e-14


def test_function_trajectory_equals_numpy_reference():
    """Any trajectory (evaluated in Python, the loop fed its curvature state)."""
    tail, _ = CASES["planes"]

    def wave(t):
        c = np.stack([4 * np.sin(3 * t), 2 * np.cos(t), 5 * np.sin(t), -3 * t], -1)
        r = np.stack([12 * np.cos(3 * t), -2 * np.sin(t), 5 * np.cos(t), -3 + 0 * t], -1)
        a = np.stack([-36 * np.sin(3 * t), -2 * np.cos(t), -5 * np.sin(t), 0 * t], -1)
        return c.reshape(-1, 2, 2), r.reshape(-1, 2, 2), a.reshape(-1, 2, 2)

    traj = FunctionTrajectory(function=wave, n_segments=2, duration=2.0)
    t = np.linspace(0.0, 2.0, 41)
    s = np.linspace(0.0, tail.length, 9)
    ref = stack(base_loading_reference(tail, traj, t))
    assert _deviation(stack(base_loading(tail, traj, t)), ref) < 1e-14
    ref = stack(internal_loading_reference(tail, traj, t, s))
    assert _deviation(stack(internal_loading(tail, traj, t, s)), ref) < 1e-14


@pytest.mark.parametrize("nodes", [3, 5, 12])
def test_other_quadrature_options_equal_numpy_reference(nodes):
    """The node count and piece angle of the options mean the same in both implementations."""
    tail, traj = CASES["wrap_2pi"]
    options = QuadratureOptions(nodes=nodes, max_piece_angle=0.9, chunk=7)
    t = np.linspace(0.0, traj.duration, 23)
    ref = stack(base_loading_reference(tail, traj, t, options=options))
    assert _deviation(stack(base_loading(tail, traj, t, options=options)), ref) < 1e-13


def test_sweep_metrics_equal_snapshot():
    """Every metric within 1e-13 of its scale; a peak time may move only between ties.

    The scale of a statistic of a force or moment component is the peak of that force or
    moment (a component that stays at round-off level, such as ``mz`` of a nearly planar
    motion, is compared at the scale of the vector); impulses also carry the duration.
    """
    from tailload.cases.tail_case import parse_case
    from tailload.sweeps.metrics import STATISTICS, case_metrics, metric_names

    design = sweep_design()
    ref_all = SNAPSHOT["sweep/values"]
    names = metric_names(2)
    n_stat = len(STATISTICS)
    for i in range(design.n_cases):
        case = parse_case(design.table(i))
        got = case_metrics(case, series=True)
        ref = ref_all[i]
        assert got.values.shape == ref.shape
        np.testing.assert_array_equal(np.isnan(got.values), np.isnan(ref))
        series, t = got.series, got.time
        duration = t[-1] - t[0]
        joints = internal_loading(case.tail, case.trajectory, t, case.tail.joints[:-1])
        for j, name in enumerate(names):
            a, b = got.values[j], ref[j]
            if np.isnan(b):
                continue
            if name.startswith("joint"):
                k = int(name[5])
                what = name.split("_")[1]
                loads = joints.total.force if what == "force" else joints.total.moment
                mag = np.linalg.norm(loads[:, k], axis=-1)
                scale = max(mag.max(), 1e-300)
                if name.endswith("peak_time"):  # the same peak, reached there too
                    assert mag[np.searchsorted(t, b)] >= mag.max() - 1e-13 * scale, name
                    continue
                assert abs(a - b) <= 1e-13 * max(abs(b), scale if name != f"joint{k}_s" else 0.0)
                continue
            if name == "tip_path_length":
                assert abs(a - b) <= 1e-13 * abs(b)
                continue
            col = j // n_stat
            stat = STATISTICS[j % n_stat]
            v = series[:, col]
            peak = np.abs(v).max()
            # the scale of a component: the peak of its vector (force or moment, same part)
            vec = series[:, 3 * (col // 3) : 3 * (col // 3) + 3]
            size = np.abs(vec).max()
            if stat == "peak_time":
                assert abs(v[np.searchsorted(t, b)]) >= peak - 1e-13 * size, (i, name)
                continue
            scale = {"impulse": size * duration, "range_pct": abs(b)}.get(stat, size)
            assert abs(a - b) <= 1e-13 * max(scale, 1e-300), (i, name, a, b)

"""Metrics against hand-computed values: constant and sinusoidal series, static tails,
an independent tip-path quadrature, and direct calls of the engine."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from tailload import Tail, WaypointTrajectory, base_loading, compute_kinematics
from tailload.cases.tail_case import Case
from tailload.sweeps.metrics import (
    SERIES,
    STATISTICS,
    case_metrics,
    metric_attributes,
    metric_names,
    series_statistics,
)

G = 9.81


def by_name(case: Case) -> dict[str, float]:
    m = case_metrics(case)
    return dict(zip(metric_names(len(case.tail.segments)), m.values, strict=True))


# -- series statistics -----------------------------------------------------------------
def test_constant_series():
    t = np.linspace(0.0, 5.0, 11)
    c = np.array([-22.0725, 0.5, 3.0])
    s = series_statistics(t, np.tile(c, (11, 1)))
    np.testing.assert_allclose(s["peak"], np.abs(c), rtol=0, atol=0)
    np.testing.assert_array_equal(s["peak_time"], 0.0)  # first time of the peak
    np.testing.assert_array_equal(s["range"], 0.0)
    np.testing.assert_array_equal(s["range_pct"], 0.0)
    np.testing.assert_array_equal(s["min"], c)
    np.testing.assert_array_equal(s["max"], c)
    np.testing.assert_allclose(s["rms"], np.abs(c), rtol=1e-15)
    np.testing.assert_allclose(s["impulse"], 5.0 * c, rtol=1e-15)


def test_sinusoid_closed_forms():
    # v = c + A sin(2 pi t / T) on [0, T]: peak c + A at T/4, min c - A, rms^2 = c^2 + A^2/2,
    # impulse c T, range 2A, range_pct 200 A / |c|.
    T, A, c = 2.0, 1.5, 4.0
    t = np.linspace(0.0, T, 401)  # T/4 and 3T/4 are samples
    v = c + A * np.sin(2 * np.pi * t / T)
    s = series_statistics(t, v)
    assert s["peak"] == pytest.approx(c + A, rel=1e-14)
    assert s["peak_time"] == pytest.approx(T / 4, rel=1e-14)
    assert s["min"] == pytest.approx(c - A, rel=1e-14)
    assert s["range"] == pytest.approx(2 * A, rel=1e-13)
    assert s["range_pct"] == pytest.approx(200 * A / c, rel=1e-13)
    assert s["rms"] == pytest.approx(np.sqrt(c**2 + A**2 / 2), rel=1e-10)
    assert s["impulse"] == pytest.approx(c * T, rel=1e-10)
    # pure sine: zero mean, rms A / sqrt(2), peak |v| at 3T/4 ties T/4: first wins
    s0 = series_statistics(t, A * np.sin(2 * np.pi * t / T))
    assert s0["impulse"] == pytest.approx(0.0, abs=1e-12)
    assert s0["rms"] == pytest.approx(A / np.sqrt(2), rel=1e-10)
    assert np.isnan(s0["range_pct"])  # initial value zero: no meaningful percentage


def test_simpson_exact_for_cubic_on_uneven_samples():
    rng = np.random.default_rng(3)
    t = np.sort(np.concatenate([[0.0, 2.0], rng.uniform(0, 2, 30)]))
    s = series_statistics(t, 3 * t**2)
    assert s["impulse"] == pytest.approx(8.0, rel=1e-12)  # int_0^2 3 t^2 dt
    assert s["rms"] == pytest.approx(np.sqrt(9 * 2**5 / 5 / 2), rel=1e-3)


def test_bad_input():
    with pytest.raises(ValueError, match="time"):
        series_statistics([0.0], [[1.0]])
    with pytest.raises(ValueError, match="values"):
        series_statistics([0.0, 1.0, 2.0], np.zeros((2, 3)))
    with pytest.raises(ValueError, match="increasing"):
        series_statistics([0.0, 1.0, 1.0], np.zeros(3))


# -- metrics of cases --------------------------------------------------------------------
def static_case(n_seg: int = 2, L: float = 0.5, M: float = 2.25, T: float = 4.0) -> Case:
    traj = WaypointTrajectory.from_beta(durations=[T], beta=[[0.0, 0.0]] * n_seg)
    return Case(tail=Tail.uniform(length=L, mass=M, segments=n_seg), trajectory=traj, samples=21)


def test_static_straight_tail_by_hand():
    L, M, T = 0.5, 2.25, 4.0
    m = by_name(static_case(L=L, M=M, T=T))
    fx, my = -M * G, -M * G * L / 2  # closed form: (-22.0725, 0, 0) N, (0, -5.518125, 0) N m
    for name, value in (("fx", fx), ("my", my), ("fx_grv", fx), ("my_grv", my)):
        assert m[f"{name}_peak"] == pytest.approx(abs(value), rel=1e-13)
        assert m[f"{name}_min"] == pytest.approx(value, rel=1e-13)
        assert m[f"{name}_range"] == pytest.approx(0.0, abs=1e-12)
        assert m[f"{name}_range_pct"] == pytest.approx(0.0, abs=1e-10)
        assert m[f"{name}_rms"] == pytest.approx(abs(value), rel=1e-13)
        assert m[f"{name}_impulse"] == pytest.approx(value * T, rel=1e-13)
        assert m[f"{name}_peak_time"] == 0.0
    for series in set(SERIES) - {"fx", "my", "fx_grv", "my_grv"}:  # all other series vanish
        assert m[f"{series}_peak"] == pytest.approx(0.0, abs=1e-12), series
    # joints: base carries everything, joint 1 the distal half (mass M/2, lever L/4)
    assert m["joint0_s"] == 0.0 and m["joint1_s"] == pytest.approx(L / 2)
    assert m["joint0_force_peak"] == pytest.approx(M * G, rel=1e-13)
    assert m["joint0_moment_peak"] == pytest.approx(M * G * L / 2, rel=1e-13)
    assert m["joint1_force_peak"] == pytest.approx(M * G / 2, rel=1e-13)
    assert m["joint1_moment_peak"] == pytest.approx(M / 2 * G * L / 4, rel=1e-13)
    assert m["tip_path_length"] == pytest.approx(0.0, abs=1e-15)


def test_metrics_equal_direct_base_loading(two_segment_tail, m4):
    case = Case(tail=two_segment_tail, trajectory=m4, samples=201)
    m = by_name(case)
    t = case.times()
    b = base_loading(two_segment_tail, m4, t)
    t_fine = np.linspace(0.0, m4.duration, 8001)
    fine = base_loading(two_segment_tail, m4, t_fine)
    fine_series = {
        "my": fine.total.moment[:, 1],
        "fx_inr": fine.inertia.force[:, 0],
        "my_grv": fine.gravity.moment[:, 1],
        "fz": fine.total.force[:, 2],
    }
    direct = {
        "my": b.total.moment[:, 1],
        "fx_inr": b.inertia.force[:, 0],
        "my_grv": b.gravity.moment[:, 1],
        "fz": b.total.force[:, 2],
    }
    for name, v in direct.items():
        assert m[f"{name}_peak"] == pytest.approx(np.abs(v).max(), rel=1e-12)
        assert m[f"{name}_min"] == pytest.approx(v.min(), rel=1e-12, abs=1e-12)
        assert m[f"{name}_max"] == pytest.approx(v.max(), rel=1e-12, abs=1e-12)
        assert m[f"{name}_peak_time"] == t[np.abs(v).argmax()]
        # Simpson on 201 samples against the trapezoid rule on 8001 (error ~ 1e-7 of peak * T)
        scale = np.abs(v).max() * m4.duration
        reference = np.trapezoid(fine_series[name], t_fine)
        assert m[f"{name}_impulse"] == pytest.approx(reference, abs=1e-6 * scale)
        rms = np.sqrt(np.trapezoid(fine_series[name] ** 2, t_fine) / m4.duration)
        assert m[f"{name}_rms"] == pytest.approx(rms, rel=1e-6)
    # base joint: magnitude of the total base wrench
    assert m["joint0_moment_peak"] == pytest.approx(
        np.linalg.norm(b.total.moment, axis=1).max(), rel=1e-12
    )
    # the inertial load averages to zero over rest-to-rest spans (docs/conventions.md)
    assert abs(m["my_inr_impulse"]) < 1e-6 * m["my_inr_peak"] * 5.0


def test_tip_path_length_against_curve_length():
    # One segment bent from straight to theta = k L and back: the tip runs twice along the curve
    # p(theta) = L ((1 - cos th)/th, 0, sin(th)/th), whatever the timing. Independent quadrature.
    L, theta = 0.5, 0.75 * np.pi
    traj = WaypointTrajectory.from_beta(durations=[1.5, 2.5], beta=[[0.0, theta / L, 0.0]])
    case = Case(tail=Tail.uniform(length=L, mass=1.0), trajectory=traj, samples=1001)

    def speed(th: float) -> float:
        dx = L * (th * np.sin(th) - (1 - np.cos(th))) / th**2
        dz = L * (th * np.cos(th) - np.sin(th)) / th**2
        return float(np.hypot(dx, dz))

    exact = 2 * quad(speed, 1e-9, theta, epsabs=1e-13)[0]
    assert by_name(case)["tip_path_length"] == pytest.approx(exact, rel=1e-8)
    # and the polyline of tip positions from compute_kinematics agrees (O(h^2))
    t = np.linspace(0, traj.duration, 20001)
    p = compute_kinematics(case.tail, traj, t, [L]).position[:, 0]
    assert np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)) == pytest.approx(exact, rel=1e-6)


def test_names_and_units():
    names = metric_names(3)
    assert len(names) == len(SERIES) * len(STATISTICS) + 3 * 5 + 1
    assert len(set(names)) == len(names)
    assert metric_attributes("my_grv_range_pct")["units"] == "%"
    assert metric_attributes("fx_impulse")["units"] == "N s"
    assert metric_attributes("mz_inr_impulse")["units"] == "N m s"
    assert metric_attributes("fy_peak_time")["units"] == "s"
    assert metric_attributes("joint2_moment_peak")["units"] == "N m"
    assert metric_attributes("joint1_force_peak")["units"] == "N"
    assert metric_attributes("tip_path_length")["units"] == "m"
    for n in names:
        assert metric_attributes(n)["long_name"]


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(min_value=2, max_value=40),
    duration=st.floats(min_value=0.1, max_value=10.0),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
)
def test_statistics_properties(n, duration, seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, duration, n)
    a, b = rng.normal(size=(2, n, 4))
    sa, sb, sab = series_statistics(t, a), series_statistics(t, b), series_statistics(t, a + b)
    np.testing.assert_allclose(sa["peak"], np.maximum(np.abs(sa["min"]), np.abs(sa["max"])), rtol=0)
    assert np.all(sa["range"] >= 0) and np.all(sa["rms"] <= sa["peak"] * (1 + 1e-12))
    # the impulse is linear: total = gravity + inertia holds for impulses too
    np.testing.assert_allclose(
        sab["impulse"], sa["impulse"] + sb["impulse"], rtol=1e-10, atol=1e-12
    )
    if n % 2 == 1:  # composite Simpson on a uniform grid: positive weights, |impulse| <= peak * T
        assert np.all(np.abs(sa["impulse"]) <= sa["peak"] * duration * (1 + 1e-12))
    assert np.all((sa["peak_time"] >= 0) & (sa["peak_time"] <= duration))


# -- the one-pass (compiled) metrics against numpy and SciPy ------------------------------
@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7, 8, 101, 502])
def test_simpson_weights_equal_scipy(n):
    """The weighted sum is SciPy's Simpson rule (odd and even counts, uneven steps)."""
    from scipy.integrate import simpson

    from tailload.sweeps.metrics import simpson_weights

    rng = np.random.default_rng(n)
    t = np.cumsum(rng.uniform(0.05, 1.0, n))
    y = rng.normal(size=(n, 5))
    ref = simpson(y, x=t, axis=0)
    scale = simpson(np.abs(y), x=t, axis=0)
    assert np.all(np.abs(simpson_weights(t) @ y - ref) <= 1e-14 * scale)
    # exact for a straight line on any samples (the trapezoid for n = 2)
    np.testing.assert_allclose(
        simpson_weights(t) @ (2.0 * t + 1.0), t[-1] ** 2 + t[-1] - t[0] ** 2 - t[0], rtol=1e-14
    )


@pytest.mark.parametrize("samples", [201, 202, 2])
def test_one_pass_equals_numpy_passes(two_segment_tail, m4, samples):
    """Compiled single pass against the numpy statistics: extrema, times, joint peaks and
    ``range_pct`` identical; integrals (impulse, RMS, tip path) within 1e-13 of their scale."""
    from tailload.model.loading import loading_pass
    from tailload.sweeps.metrics import _separate_passes

    case = Case(tail=two_segment_tail, trajectory=m4, samples=samples)
    t = case.times()
    joints = np.asarray(two_segment_tail.joints[:-1])
    il, tip = loading_pass(two_segment_tail, m4, t, joints)
    parts = (
        il.total.force,
        il.total.moment,
        il.gravity.force,
        il.gravity.moment,
        il.inertia.force,
        il.inertia.moment,
    )
    new = case_metrics(case).values
    old = _separate_passes(t, parts, tip, joints)
    names = metric_names(2)
    np.testing.assert_array_equal(np.isnan(new), np.isnan(old))
    for k, name in enumerate(names):
        if name.endswith(("_impulse", "_rms")):
            j = k // len(STATISTICS)
            group = slice(3 * (j // 3) * len(STATISTICS), 3 * (j // 3 + 1) * len(STATISTICS))
            scale = max(old[group][:: len(STATISTICS)].max(), 1e-300) * max(1.0, t[-1])
            assert abs(new[k] - old[k]) <= 1e-13 * scale, name
        elif name == "tip_path_length":
            assert new[k] == pytest.approx(old[k], rel=1e-13)
        else:
            assert new[k] == old[k] or (np.isnan(new[k]) and np.isnan(old[k])), name


def test_one_pass_leaves_non_finite_loads_to_numpy():
    from tailload.model.loading_kernel import compiled
    from tailload.sweeps.metrics import _one_pass

    if not compiled():
        pytest.skip("numba switched off (TAILLOAD_NO_NUMBA)")

    t = np.linspace(0.0, 1.0, 5)
    parts = tuple(np.zeros((5, 1, 3)) for _ in range(6))
    parts[3][2, 0, 1] = np.nan
    assert _one_pass(t, parts, np.zeros((5, 3)), np.zeros(1)) is None
    parts[3][2, 0, 1] = 0.0
    assert _one_pass(t, parts, np.zeros((5, 3)), np.zeros(1)) is not None

"""The paper's studies: case files against the paper's definitions, and its claims in numbers.

Sources: Rone & Ben-Tzvi, IDETC 2014 (DETC2014-34678), Table 1 (baseline), Table 2 (modes),
and the text of each study (pp. 4-7); conventions of docs/conventions.md. Expected values are
written here from the paper's formulas and from closed forms derived in the comments, never
copied from the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tailload import base_loading
from tailload.paper.studies import (
    STUDY_NAMES,
    STUDY_TABLE,
    case_files,
    case_path,
    load_studies,
    load_study,
    run_study,
)

PI = math.pi
G = 9.81
M = 2.25  # kg, Table 1
TOL = 1e-9  # N or N m: identities that hold exactly in the model


@pytest.fixture(scope="module")
def runs():
    return {s.name: run_study(s) for s in load_studies()}


def beta_peak(study_case, segment=0):
    wp = study_case.case.trajectory.waypoints
    return wp[segment, 1, 0], wp[segment, 1, 1]


# -- the case files are the paper's ------------------------------------------------------
def test_every_case_file_belongs_to_a_study_and_exists():
    listed = [c[0] for entry in STUDY_TABLE for c in entry["cases"]]
    assert sorted(listed) == case_files()
    assert len(listed) == 45
    assert STUDY_NAMES == (
        "modes",
        "speed",
        "bending-angle",
        "bending-plane",
        "length",
        "segment-length",
        "density",
        "mass-split",
    )


def test_unknown_study_and_case_are_named():
    with pytest.raises(ValueError, match="study: unknown study 'nope'.*modes"):
        load_study("nope")
    with pytest.raises(ValueError, match="no case file 'nope'"):
        case_path("nope")


def test_baseline_parameters_of_every_case():
    # Table 1: r = 0.01 m, total mass 2.25 kg; g = 9.81; straight at both ends; 501 samples
    for study in load_studies():
        for sc in study.cases:
            tail, traj = sc.case.tail, sc.case.trajectory
            assert tail.radius == 0.01 and tail.gravity == G and tail.blend == 0.01
            assert math.isclose(math.fsum(s.mass for s in tail.segments), M, rel_tol=1e-12)
            assert np.all(traj.waypoints[:, [0, -1], :] == 0.0)
            assert sc.case.samples == 501
            assert len(traj.durations) == 2 and traj.durations[0] == traj.durations[1]


def test_mode_shapes_follow_table_2():
    study = load_study("modes")
    s1 = study.cases[0]
    assert [c.case.name for c in study.cases] == ["S1", "M1", "M2", "M3", "M4"]
    assert s1.case.tail.length == 0.5 and len(s1.case.tail.segments) == 1
    assert beta_peak(s1) == pytest.approx((PI / (2 * 0.5), 0.0), rel=1e-15)
    table2 = {
        "M1": (PI / 4, PI / 2),
        "M2": (PI / 2, PI / 4),
        "M3": (PI / 4, -PI / 2),
        "M4": (PI / 2, -PI / 4),
    }
    for sc in study.cases[1:]:
        L1, L2 = (s.length for s in sc.case.tail.segments)
        assert (L1, L2) == (0.25, 0.25)
        a, b = table2[sc.case.name]
        assert beta_peak(sc, 0)[0] == pytest.approx(a / L1, rel=1e-15)
        assert beta_peak(sc, 1)[0] == pytest.approx(b / L2, rel=1e-15)
        assert sc.case.trajectory.durations == (2.5, 2.5)


def test_sweep_studies_follow_the_text():
    speed = load_study("speed")
    assert [c.case.trajectory.duration for c in speed.cases] == [3.0, 4.0, 5.0, 6.0, 7.0]
    for sc in speed.cases:
        assert beta_peak(sc)[0] == pytest.approx(PI, rel=1e-15)  # S1: pi/(2 * 0.5 m)
    angle = load_study("bending-angle")
    assert [beta_peak(c)[0] * 0.5 for c in angle.cases] == pytest.approx(
        [n * PI / 6 for n in range(1, 7)]
    )
    plane = load_study("bending-plane")
    for n, sc in enumerate(plane.cases):
        phi = n * PI / 6  # Eq. 6: beta = k cos phi, gamma = k sin phi, k = pi/2L
        assert beta_peak(sc) == pytest.approx((PI * math.cos(phi), PI * math.sin(phi)), abs=1e-14)
    length = load_study("length")
    for L, sc in zip((0.3, 0.4, 0.5, 0.6, 0.7), length.cases, strict=True):
        seg = sc.case.tail.segments
        assert len(seg) == 1 and seg[0].length == pytest.approx(L) and seg[0].mass == M
        assert beta_peak(sc)[0] == pytest.approx(PI / (2 * L))
    seglen = load_study("segment-length")
    for L1, sc in zip((0.15, 0.20, 0.25, 0.30, 0.35), seglen.cases, strict=True):
        s1, s2 = sc.case.tail.segments
        assert s1.length == pytest.approx(L1) and s1.length + s2.length == pytest.approx(0.5)
        # the documented choice: uniform density, segment mass proportional to its length
        assert s1.mass / s1.length == pytest.approx(s2.mass / s2.length) == pytest.approx(M / 0.5)
        assert beta_peak(sc, 0)[0] == pytest.approx(PI / (4 * L1))
        assert beta_peak(sc, 1)[0] == pytest.approx(PI / (2 * s2.length))
    density = load_study("density")
    profiles = [(50, 100), (75, 100), (100, 100), (100, 75), (100, 50), (100, 25), (100, 0)]
    for (b, t), sc in zip(profiles, density.cases, strict=True):
        assert sc.case.tail.segments[0].density == pytest.approx((b / 100, t / 100))
    split = load_study("mass-split")
    for p, sc in zip((30, 40, 50, 60, 70), split.cases, strict=True):
        s1, s2 = sc.case.tail.segments
        assert s1.mass == pytest.approx(M * p / 100) and s2.mass == pytest.approx(
            M * (100 - p) / 100
        )
        assert beta_peak(sc, 0)[0] == pytest.approx(PI / (4 * 0.25))  # M1-type motion
        assert beta_peak(sc, 1)[0] == pytest.approx(PI / (2 * 0.25))


def test_samples_override():
    study = load_study("modes", samples=11)
    assert all(c.case.samples == 11 for c in study.cases)


# -- the paper's claims, in numbers ---------------------------------------------------------
def arc_moment(theta, mass, length):
    """Gravitational m_y of a uniform arc bent toward +x by theta [rad].

    Element at s: p = R (1 - cos(s/R)) x + R sin(s/R) z, R = L/theta; the tail exerts
    m = -int p x (rhoA g x) ds, so m_y = -rhoA g int p_z ds = -M g L (1 - cos theta)/theta^2
    (the straight tail gives -M g L/2, docs/conventions.md).
    """
    theta = np.asarray(theta, float)
    half = np.where(theta == 0.0, 1.0, 0.5 * theta)
    ratio = np.where(
        theta == 0.0, 1.0, np.sin(half) / half
    )  # 1 - cos = 2 sin^2(theta/2): no cancellation
    return -mass * G * length * 0.5 * ratio**2


def test_straight_static_check_of_model_md(runs):
    # docs/conventions.md: f = (-M g, 0, 0), m = (0, -M g L/2, 0) = (-22.0725, 0, 0) N, (0, -5.518125, 0) N m
    s1 = runs["modes"].runs[0]
    np.testing.assert_allclose(s1.total.force[0], [-22.0725, 0, 0], atol=1e-12)
    np.testing.assert_allclose(s1.total.moment[0], [0, -5.518125, 0], atol=1e-12)


def test_fig7_in_plane_motion_has_three_components(runs):
    for r in runs["modes"].runs:
        assert np.max(np.abs(r.total.force[:, 1])) < TOL
        assert np.max(np.abs(r.total.moment[:, [0, 2]])) < TOL
        assert np.max(np.abs(r.total.force[:, [0, 2]] - [-M * G, 0])) > 0.05  # but f_x, f_z move


def test_fig8_gravity_independent_of_duration_and_inertia_quadratic(runs):
    speed = runs["speed"].runs
    ref = speed[0]
    for r in speed[1:]:
        np.testing.assert_allclose(r.time / r.duration, ref.time / ref.duration, atol=1e-15)
        assert np.max(np.abs(r.gravity.force - ref.gravity.force)) < TOL
        assert np.max(np.abs(r.gravity.moment - ref.gravity.moment)) < TOL
        # inertial loads are quadratic in the rates: T^2 f_inr(t/T) is the same for every T
        np.testing.assert_allclose(
            r.duration**2 * r.inertia.force, ref.duration**2 * ref.inertia.force, atol=1e-12, rtol=0
        )
    peaks = [np.max(np.abs(r.inertia.force[:, 0])) for r in speed]
    assert np.all(np.diff(peaks) < 0)  # shorter spans, larger inertial loads


def test_fig8_gravity_plus_inertia_is_total(runs):
    for r in runs["speed"].runs + runs["modes"].runs:
        np.testing.assert_allclose(
            r.gravity.force + r.inertia.force, r.total.force, atol=TOL, rtol=0
        )
        np.testing.assert_allclose(
            r.gravity.moment + r.inertia.moment, r.total.moment, atol=TOL, rtol=0
        )


def test_fig8_inertial_mean_vanishes_over_every_span(runs):
    # rest-to-rest spans: the mean of -dP/dt and -dH/dt over a span is zero (paper p. 5);
    # Gauss-Legendre on each span (the loads are analytic in t)
    x, w = np.polynomial.legendre.leggauss(40)
    for r in runs["modes"].runs + runs["bending-plane"].runs:
        case = r.study.case
        for a, b in zip(
            case.trajectory.boundaries[:-1], case.trajectory.boundaries[1:], strict=True
        ):
            t = 0.5 * (a + b) + 0.5 * (b - a) * x
            inr = base_loading(case.tail, case.trajectory, t).inertia
            assert np.max(np.abs(w @ inr.force / 2)) < TOL
            assert np.max(np.abs(w @ inr.moment / 2)) < TOL
            assert np.max(np.abs(inr.force)) > 0.01  # the loads themselves are not small


def test_fig9_and_fig12a_gravity_moment_closed_form(runs):
    for r in runs["bending-angle"].runs + runs["length"].runs:
        tail = r.study.case.tail
        theta = r.curvature[:, 0, 0] * tail.length
        np.testing.assert_allclose(
            r.gravity.moment[:, 1], arc_moment(theta, tail.mass, tail.length), atol=TOL, rtol=0
        )
        np.testing.assert_allclose(
            r.gravity.force, np.tile([-tail.mass * G, 0, 0], (r.time.size, 1)), atol=TOL
        )
        assert np.max(np.abs(r.gravity.moment[:, [0, 2]])) < TOL
    at_peak = [abs(r.gravity.moment[250, 1]) for r in runs["bending-angle"].runs]
    assert np.all(np.diff(at_peak) < 0)  # larger bend, smaller moment magnitude (p. 5)


def test_fig12a_range_is_18_94_percent_for_every_length(runs):
    # quarter circle: centre of mass from L/2 to 4L/pi^2 along z, drop 1 - 8/pi^2 (paper: 18.94 %)
    for r in runs["length"].runs:
        my = r.gravity.moment[:, 1]
        pct = 100 * (my.max() - my.min()) / abs(my[0])
        assert pct == pytest.approx(100 * (1 - 8 / PI**2), abs=1e-9)
        assert round(pct, 2) == 18.94
    # linear in L at fixed mass
    ref = runs["length"].runs[0]
    for r in runs["length"].runs:
        np.testing.assert_allclose(
            r.gravity.moment / r.study.value, ref.gravity.moment / ref.study.value, atol=TOL
        )


def ranges(study_run):
    out = []
    for r in study_run.runs:
        my = r.gravity.moment[:, 1]
        out.append(((my.max() - my.min()), 100 * (my.max() - my.min()) / abs(my[0])))
    return np.array(out)


def test_fig12b_shorter_first_segment_gives_larger_range(runs):
    rng = ranges(runs["segment-length"])
    assert np.all(np.diff(rng[:, 0]) < 0) and np.all(np.diff(rng[:, 1]) < 0)
    # uniform density: the straight moment is -M g L / 2 for every split
    for r in runs["segment-length"].runs:
        assert r.gravity.moment[0, 1] == pytest.approx(-M * G * 0.25, abs=1e-12)


def test_fig13a_mass_toward_tip_gives_larger_range(runs):
    rng = ranges(runs["density"])  # ordered from most tip-heavy (50-100) to fully tapered (100-0)
    assert np.all(np.diff(rng[:, 0]) < 0) and np.all(np.diff(rng[:, 1]) < 0)
    for r in runs["density"].runs:
        # linear density a -> b: centre of mass at L (a + 2b) / (3 (a + b))
        a, b = r.study.case.tail.segments[0].density
        assert r.gravity.moment[0, 1] == pytest.approx(
            -M * G * 0.5 * (a + 2 * b) / (3 * (a + b)), abs=1e-12
        )


def test_fig13b_more_mass_in_segment_2(runs):
    rng = ranges(runs["mass-split"])  # 30-70 ... 70-30
    assert rng[0, 1] > rng[-1, 1]  # 30-70 larger range % than 70-30 (paper p. 7)
    assert np.all(np.diff(rng[:, 0]) < 0)
    w = 0.01
    for r in runs["mass-split"].runs:
        m1, m2 = (s.mass for s in r.study.case.tail.segments)
        rho1, rho2 = m1 / 0.25, m2 / 0.25
        # step densities: first moment rho1 L1^2/2 + rho2 (L^2 - L1^2)/2; the linear blend over
        # +-w at the joint changes it by -(rho2 - rho1) w^2 / 6 (mass unchanged)
        first = rho1 * 0.25**2 / 2 + rho2 * (0.5**2 - 0.25**2) / 2 - (rho2 - rho1) * w**2 / 6
        assert r.gravity.moment[0, 1] == pytest.approx(-G * first, abs=1e-12)
        assert r.gravity.force[0, 0] == pytest.approx(-M * G, abs=1e-12)
    base = [abs(r.gravity.moment[0, 1]) for r in runs["mass-split"].runs]
    assert np.all(np.diff(base) < 0)  # more mass in segment 2, larger moment


def test_fig10_bending_plane_symmetries(runs):
    plane = runs["bending-plane"].runs
    n = len(plane)
    for r in plane:
        np.testing.assert_allclose(
            r.total.force[:, 2], plane[0].total.force[:, 2], atol=TOL, rtol=0
        )
    for i in range(n):
        np.testing.assert_allclose(
            plane[i].total.moment[:, 2], plane[n - 1 - i].total.moment[:, 2], atol=TOL, rtol=0
        )
    # the inertial wrench rotates with the bending plane: f_inr(phi) = Rz(phi) f_inr(0)
    f0 = plane[0].inertia.force
    for r in plane:
        c, s = math.cos(r.study.value), math.sin(r.study.value)
        np.testing.assert_allclose(
            r.inertia.force[:, :2], np.column_stack([c * f0[:, 0], s * f0[:, 0]]), atol=TOL
        )
    # out-of-plane bending gives a positive rolling moment for 0 < phi < pi (gravity torsion, p. 6)
    assert all(np.max(r.total.moment[:, 2]) > 0.1 for r in plane[1:-1])
    assert np.max(np.abs(plane[0].total.moment[:, 2])) < TOL


def test_peak_shapes_are_arcs(runs):
    # one segment at k = pi/2L: a quarter circle, tip at (R, 0, R) with R = 2L/pi
    for r in runs["length"].runs:
        L = r.study.value
        R = 2 * L / PI
        np.testing.assert_allclose(r.peak_shape[-1], [R, 0, R], atol=1e-12)
        np.testing.assert_allclose(r.peak_joints[-1], r.peak_shape[-1], atol=1e-12)
        assert r.peak_time == 2.5

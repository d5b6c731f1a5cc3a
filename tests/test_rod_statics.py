"""Forward Cosserat statics by shooting: closed forms, tendon model, cross-checks."""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tailload import (
    FunctionTrajectory,
    Segment,
    Tail,
    WaypointTrajectory,
    base_loading,
    compute_kinematics,
)
from tailload.actuated.actuation import Actuation, SegmentActuation, required_actuation
from tailload.actuated.material import Material
from tailload.actuated.rod import RodModel

STEEL = dict(youngs_modulus=200e9, poisson_ratio=0.3)


def weightless(length=0.5, mass=2.25, segments=1):
    seg = Segment(length=length / segments, mass=mass / segments)
    return Tail(segments=(seg,) * segments, gravity=0.0)


def test_straight_weighted_tail_loads_the_robot_with_its_weight():
    # closed form: f = (-M g, 0, 0); a stiff core barely sags, so m_y -> -M g L / 2.
    tail = Tail.uniform(length=0.5, mass=2.25, segments=2)
    rod = RodModel(tail=tail, material=Material(core_radius=0.02, **STEEL))
    st = rod.statics().state
    np.testing.assert_allclose(st.base_force, [-22.0725, 0.0, 0.0], atol=1e-9)
    assert st.base_moment[1] == pytest.approx(-5.518125, rel=1e-5)


def test_cantilever_tip_sag_matches_euler_bernoulli():
    # Uniform load q on a cantilever: w(L) = q L^4 / (8 E I) (Gere, Mechanics of
    # Materials, Table G-1, case 1). Small deflection (0.7 % of L); the difference
    # left is shear (q L^2 / (2 G A) = 2.6e-4 of w) and geometric nonlinearity.
    tail = Tail.uniform(length=0.5, mass=2.25)
    mat = Material(core_radius=0.005, **STEEL)
    rod = RodModel(tail=tail, material=mat, nodes=51)
    st = rod.statics().state
    q = 2.25 * 9.81 / 0.5
    w = q * 0.5**4 / (8 * mat.bending_stiffness)
    assert -st.position[-1, 0] == pytest.approx(w, rel=1e-3)
    # the slope at the tip: q L^3 / (6 E I)
    tangent = st.rotation[-1][:, 2]
    assert -tangent[0] == pytest.approx(q * 0.5**3 / (6 * mat.bending_stiffness), rel=1e-3)


def test_space_discretisation_is_fourth_order():
    # A large, nonlinear sag (11 % of L): the tip converges like h^4 (RKMK4 in arc length;
    # 6, 11, 21 nodes: 5, 10, 20 intervals, in steps of two with one single step at 6 nodes).
    tail = Tail.uniform(length=0.5, mass=2.25)
    mat = Material(core_radius=0.0025, **STEEL)
    tips = [
        RodModel(tail=tail, material=mat, nodes=n).statics().state.position[-1]
        for n in (6, 11, 21, 161)
    ]
    err = [np.linalg.norm(t - tips[-1]) for t in tips[:-1]]
    order = np.log2(err[0] / err[1]), np.log2(err[1] / err[2])
    assert min(order) > 3.7 and max(order) < 4.5


@pytest.mark.parametrize("kind", ["rod", "cable"])
def test_weightless_core_under_one_tendon_bends_to_F_r_over_EI(kind):
    # Constant curvature kappa = F r / (E I) (Rucker & Webster 2011, Sec. IV: a straight
    # tendon at offset r gives a pure moment F r); the arc has the tip at
    # (1 - cos(k L), 0, sin(k L)) / k, with the core shortened by F / (E A).
    mat = Material(core_radius=0.002, **STEEL)
    r, force = 0.008, 300.0
    act = Actuation(segments=(SegmentActuation(kind=kind, count=3, radius=r),))
    rod = RodModel(tail=weightless(), material=mat, actuation=act, nodes=31)
    st = rod.statics(forces=[force, 0.0, 0.0]).state
    kappa = force * r / mat.bending_stiffness
    np.testing.assert_allclose(st.curvature[:, 1], kappa, rtol=1e-10)
    np.testing.assert_allclose(st.curvature[:, [0, 2]], 0.0, atol=1e-10)
    np.testing.assert_allclose(st.strain[:, 2], 1.0 - force / mat.axial_stiffness, rtol=1e-12)
    ell = 0.5 * (1.0 - force / mat.axial_stiffness)  # deformed length
    kl = kappa * 0.5  # bending angle (per reference length)
    tip = np.array([1 - math.cos(kl), 0.0, math.sin(kl)]) / kappa * ell / 0.5
    # positions: RKMK4's O(h^4) error (measured 1.8e-10 m at 31 nodes)
    np.testing.assert_allclose(st.position[-1], tip, atol=1e-9)
    # the tail's base wrench is zero: tendon pull and core push cancel
    np.testing.assert_allclose(st.base_force, 0.0, atol=1e-8)
    np.testing.assert_allclose(st.base_moment, 0.0, atol=1e-8)


def test_displacement_control_reproduces_the_force_controlled_pose():
    mat = Material(core_radius=0.002, **STEEL)
    act = Actuation(segments=(SegmentActuation(kind="cable", count=3, radius=0.008),))
    tail = Tail.uniform(length=0.5, mass=2.25)
    rod = RodModel(tail=tail, material=mat, actuation=act, nodes=31)
    by_force = rod.statics(forces=[400.0, 0.0, 50.0]).state
    disp = act and (rod.actuator_set.end - by_force.actuator_length)
    by_disp = rod.statics(displacements=disp).state
    np.testing.assert_allclose(by_disp.actuator_force, [400.0, 0.0, 50.0], atol=1e-5)
    np.testing.assert_allclose(by_disp.position, by_force.position, atol=1e-10)
    # a cable pushed out (negative displacement) goes slack: zero tension
    slack = rod.statics(displacements=[disp[0], -0.01, disp[2]]).state
    assert slack.actuator_force[1] == pytest.approx(0.0, abs=1e-6)


def _two_segment_pose(beta1, beta2):
    return WaypointTrajectory.from_beta(durations=[1.0], beta=[[beta1, beta1], [beta2, beta2]])


def test_required_actuation_of_a_static_pose_reproduces_it():
    # The paper's M1 shape at its extreme (Table 2: pi/4L1, pi/2L2), weightless: the
    # required forces (rods + cables) fed to the forward statics give back the shape.
    mat = Material(core_radius=0.002, **STEEL)
    tail = weightless(segments=2)
    act = Actuation.paper()
    traj = _two_segment_pose(math.pi, 2 * math.pi)
    req = required_actuation(tail, traj, [0.0], material=mat, actuation=act)
    rod = RodModel(tail=tail, material=mat, actuation=act, nodes=41)
    st = rod.statics(forces=req.force[0]).state
    kin = compute_kinematics(tail, traj, [0.0], rod.s)
    step_mid = np.repeat(0.5 * (rod.point_s[0::4] + rod.point_s[3::4]), 4)  # each stage's step
    beta = np.where(step_mid <= 0.25, math.pi, 2 * math.pi)
    np.testing.assert_allclose(st.curvature[:, 1], beta, rtol=1e-9)
    np.testing.assert_allclose(st.curvature[:, [0, 2]], 0.0, atol=1e-9)
    # positions differ by the core's axial compression under ~4 kN of cable pull
    # (strain 1.6e-3, i.e. < 0.8 mm over 0.5 m)
    np.testing.assert_allclose(st.position, kin.position[0], atol=8e-4)
    # by displacements (position control): the same pose and the same forces
    st2 = rod.statics(displacements=req.displacement[0]).state
    np.testing.assert_allclose(
        st2.actuator_force, req.force[0], atol=1e-6 * np.abs(req.force).max()
    )
    np.testing.assert_allclose(st2.position, st.position, atol=1e-10)


def test_required_actuation_with_gravity_gives_the_pose_approximately():
    # With gravity the actuators' constant moment can only fit the varying gravity
    # moment in the least-squares sense; the forward pose stays close.
    mat = Material(core_radius=0.002, **STEEL)
    tail = Tail.uniform(length=0.5, mass=2.25, segments=2)
    act = Actuation.paper()
    traj = _two_segment_pose(math.pi, 2 * math.pi)
    req = required_actuation(tail, traj, [0.0], material=mat, actuation=act)
    rod = RodModel(tail=tail, material=mat, actuation=act, nodes=41)
    st = rod.statics(forces=req.force[0]).state
    kin = compute_kinematics(tail, traj, [0.0], rod.s)
    assert np.linalg.norm(st.position[-1] - kin.position[0, -1]) < 0.01  # m, of 0.5 m


def test_static_base_wrench_equals_base_loading_on_the_same_shape():
    # A soft core sagging under gravity (a strongly bent static shape). Rebuild that
    # shape as a tail of one constant-curvature segment per rod interval (deformed
    # length, mean curvature) and compute its base wrench with tailload.base_loading.
    mat = Material(core_radius=0.0018, **STEEL)
    tail = Tail.uniform(length=0.5, mass=2.25)
    rod = RodModel(tail=tail, material=mat, nodes=161)
    st = rod.statics().state
    assert -st.position[-1, 0] > 0.1  # really bent
    h = rod.point_s[3::4] - rod.point_s[0::4]  # the Runge-Kutta steps
    # step means by Simpson's rule on the four stages of each step
    wts = np.array([1.0, 2.0, 2.0, 1.0]) / 6.0
    u = np.einsum("k,jkc->jc", wts, st.curvature.reshape(-1, 4, 3))
    stretch = np.einsum("k,jk->j", wts, st.strain[:, 2].reshape(-1, 4))
    segs = tuple(Segment(length=hj * sj, mass=2.25 * hj / 0.5) for hj, sj in zip(h, stretch))
    piecewise = Tail(segments=segs, radius=tail.radius, gravity=9.81, blend=0.0)
    beta_gamma = np.stack([u[:, 1] / stretch, -u[:, 0] / stretch], axis=-1)

    def hold(t):
        c = np.broadcast_to(beta_gamma, (t.size,) + beta_gamma.shape).copy()
        return c, 0 * c, 0 * c

    traj = FunctionTrajectory(function=hold, n_segments=len(segs), duration=1.0)
    ref = base_loading(piecewise, traj, [0.0])
    np.testing.assert_allclose(st.base_force, ref.total.force[0], atol=1e-9)
    np.testing.assert_allclose(st.base_moment, ref.total.moment[0], rtol=2e-4, atol=1e-9)


@pytest.mark.parametrize(("shear_modulus", "coupling"), [(76.9e9, 0.05), (2.2e8, 0.8)])
def test_constitutive_law_holds_at_every_section(shear_modulus, coupling):
    # R^T n = K_se (v - e3) + sum tau t_k and R^T m = K_bt u + sum r_k x tau t_k
    # (Rucker & Webster's tendon loads in total-wrench form), checked in numpy on the
    # solution. A sideways bend under gravity twists the core; the tendons' torsional
    # coupling sum tau r^2 is 0.05 or 0.8 G J. Since the strains' fixed point is relaxed
    # (b45708d) it converges in the second case too (5.5 iterations a point, 30 and the
    # Newton fallback everywhere before): tests/test_review_strains.py forces the fallback.
    mat = Material(youngs_modulus=200e9, shear_modulus=shear_modulus, core_radius=0.002)
    act = Actuation(segments=(SegmentActuation(kind="cable", count=4, radius=0.008, offset=0.4),))
    rod = RodModel(tail=Tail.uniform(length=0.5, mass=2.25), material=mat, actuation=act, nodes=31)
    gj = mat.stiffness_bending_torsion()[2]
    tau = np.array([1.0, 0.6, 0.2, 0.2]) * coupling * gj / (0.008**2 * 2.0)
    st = rod.statics(forces=tau).state
    assert abs(st.curvature[:, 2]).max() > 1e-4  # twisted
    kse, kbt = mat.stiffness_shear_extension(), mat.stiffness_bending_torsion()
    starts = np.searchsorted(rod.s, rod.point_s[0::4])  # the nodes where steps start
    assert np.allclose(rod.s[starts], rod.point_s[0::4])
    for k, j in enumerate(starts):  # node j and the evaluation point at its distal side
        u, v = st.curvature[4 * k], st.strain[4 * k]
        r = np.column_stack([rod.actuator_set.position, np.zeros(4)])
        q = v + np.cross(u, r)
        t = q / np.linalg.norm(q, axis=1)[:, None] * tau[:, None]
        rot = st.rotation[j]
        np.testing.assert_allclose(
            rot.T @ st.internal_force[j], kse * (v - [0, 0, 1]) + t.sum(0), atol=1e-7
        )
        np.testing.assert_allclose(
            rot.T @ st.internal_moment[j], kbt * u + np.cross(r, t).sum(0), atol=1e-9
        )


@given(
    tensions=st.lists(st.floats(0.0, 600.0), min_size=6, max_size=6),
    mass_split=st.floats(0.3, 0.7),
)
@settings(max_examples=15, deadline=None)
def test_any_static_equilibrium_loads_the_robot_with_the_weight_only(tensions, mass_split):
    # Property: actuators are internal, so whatever they pull, the static base force is
    # the weight (-M g x) and the base moment the weight's moment about the base,
    # -sum p x m g x, over the forward shape (lumped node masses: O(h^2)).
    mat = Material(core_radius=0.002, **STEEL)
    tail = Tail(
        segments=(
            Segment(length=0.25, mass=2.25 * mass_split),
            Segment(length=0.25, mass=2.25 * (1 - mass_split)),
        ),
    )
    rod = RodModel(tail=tail, material=mat, actuation=Actuation.paper(), nodes=81)
    state = rod.statics(forces=tensions).state
    np.testing.assert_allclose(state.base_force, [-2.25 * 9.81, 0.0, 0.0], atol=1e-8)
    lumped = rod._grid["mass_node_total"]
    moment = -np.cross(state.position, np.array([9.81, 0.0, 0.0])).T @ lumped
    np.testing.assert_allclose(state.base_moment, moment, atol=2e-3 * 5.52)


@pytest.mark.parametrize("nodes", [21, 51, 101])
def test_zero_displacements_hold_the_tail_with_the_upper_cables(nodes):
    # Every servo at zero (the actuators keep their reference length): the rods hold
    # segment 1, and segment 2 sagging under gravity stretches its two upper cables
    # (at +-60 deg from x), which pull equally, while the lower one (180 deg) is slack.
    # At 51 nodes the active-set solve once stalled at a residual of 0.02 and, before
    # ConvergenceError, the simulation silently started from that non-equilibrium.
    from tailload.cases.actuated_case import load_actuated_case

    ac = load_actuated_case(Path(__file__).resolve().parents[1] / "examples" / "actuated_m1.toml")
    rod = RodModel(tail=ac.case.tail, material=ac.material, actuation=ac.actuation, nodes=nodes)
    sol = rod.statics(displacements=np.zeros(6))
    assert sol.residual < 1e-10
    st = sol.state
    tau = st.actuator_force
    acts = rod.actuator_set
    delta = acts.end - st.actuator_length
    np.testing.assert_allclose(delta[:3], 0.0, atol=1e-12)  # rods hold their length
    cab = [3, 4, 5]  # s2_cable0 (60 deg), s2_cable1 (180 deg), s2_cable2 (300 deg)
    assert tau[cab[0]] > 10.0 and tau[cab[0]] == pytest.approx(tau[cab[2]], rel=1e-8)
    np.testing.assert_allclose(delta[[cab[0], cab[2]]], 0.0, atol=1e-12)
    assert tau[cab[1]] == 0.0 or abs(tau[cab[1]]) < 1e-9
    assert delta[cab[1]] >= -1e-12  # slack: it has length to spare
    np.testing.assert_allclose(st.base_force, [-2.25 * 9.81, 0.0, 0.0], atol=1e-9)

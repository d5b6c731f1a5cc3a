"""Limits of a real tail: core strength, actuator stiffness, servo speed, the metrics.

Closed forms: the core's peak strain is ``|kappa| r_c + |eps|``; an actuator of
stiffness ``k`` under tension ``T`` adds ``T / k`` to the displacement its servo must
deliver; the forward model with compliant actuators is the rigid one driven with the
servo displacement reduced by ``T / k``, and tends to the rigid one like ``1 / k``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tailload import Segment, Tail, WaypointTrajectory
from tailload.actuated.actuation import (
    Actuation,
    SegmentActuation,
    Servo,
    actuators,
    required_actuation,
)
from tailload.actuated.material import Material
from tailload.actuated.rod import RodModel
from tailload.cases.actuated_case import load_actuated_case, parse_actuated_case
from tailload.cases.fields import CaseError
from tailload.cases.tail_case import dump_toml, read_case_table
from tailload.results.actuation_metrics import (
    ACTUATION_METRICS,
    actuation_metrics,
    metrics_of_required,
)

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
M1 = EXAMPLES / "actuated_m1.toml"
STEEL = dict(youngs_modulus=200e9, poisson_ratio=0.3)


def weightless(segments=2):
    seg = Segment(length=0.5 / segments, mass=2.25 / segments)
    return Tail(segments=(seg,) * segments, gravity=0.0)


def static_pose(beta1, beta2):
    return WaypointTrajectory.from_beta(durations=[1.0], beta=[[beta1, beta1], [beta2, beta2]])


def with_stiffness(actuation, **keys):
    return Actuation(
        segments=tuple(
            SegmentActuation(kind=s.kind, count=s.count, radius=s.radius, offset=s.offset, **keys)
            for s in actuation.segments
        )
    )


# -- validation ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("keys", "message"),
    [
        ({"yield_strain": 0.01, "yield_stress": 1e9}, "yield_strain: give either"),
        ({"yield_strain": 0.0}, "yield_strain: must be > 0"),
        ({"yield_strain": -0.01}, "yield_strain: must be > 0"),
        ({"yield_strain": 1.0}, "yield_strain: must be < 1"),
        ({"yield_stress": -1e9}, "yield_stress: must be > 0"),
        ({"yield_stress": math.inf}, "yield_stress: must be"),
    ],
)
def test_material_strength_is_validated(keys, message):
    with pytest.raises(ValueError, match=message):
        Material(core_radius=0.002, **STEEL, **keys)


def test_strain_limit_from_yield_strain_or_stress():
    assert Material(core_radius=0.002, **STEEL).strain_limit == math.inf
    assert Material(core_radius=0.002, **STEEL, yield_strain=0.06).strain_limit == 0.06
    steel = Material(core_radius=0.002, **STEEL, yield_stress=1.6e9)
    assert steel.strain_limit == pytest.approx(0.008, rel=1e-15)


@pytest.mark.parametrize(
    ("keys", "message"),
    [
        ({"stiffness": -1e5}, "stiffness: must be > 0"),
        ({"stiffness": 0.0}, "stiffness: must be > 0"),
        ({"stiffness": 1e5, "youngs_modulus": 2e11, "diameter": 1e-3}, "give either stiffness"),
        ({"youngs_modulus": 2e11}, "diameter: required with youngs_modulus"),
        ({"diameter": 1e-3}, "youngs_modulus: required with diameter"),
        ({"youngs_modulus": -2e11, "diameter": 1e-3}, "youngs_modulus: must be > 0"),
        ({"youngs_modulus": 2e11, "diameter": 0.0}, "diameter: must be > 0"),
        ({"youngs_modulus": 2e11, "diameter": 1e-3, "lead_length": -0.1}, "lead_length: must"),
        ({"stiffness": 1e5, "lead_length": 0.1}, "lead_length: only with youngs_modulus"),
    ],
)
def test_actuator_stiffness_is_validated(keys, message):
    with pytest.raises(ValueError, match=message):
        SegmentActuation(kind="cable", count=3, radius=0.008, **keys)


def test_servo_speed_limit_is_validated():
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="max_speed: must be > 0"):
            Servo(max_speed=bad)


@pytest.mark.parametrize(
    ("table", "index", "key", "value", "message"),
    [
        ("material", None, "yield_strain", -0.01, "material.yield_strain: must be > 0"),
        ("material", None, "yield_stress", 0.0, "material.yield_stress: must be > 0"),
        ("servo", None, "max_speed", -4.0, "servo.max_speed: must be > 0"),
        ("servo", None, "speed_limit", 4.0, "servo.speed_limit: unknown key"),
        ("actuation", 1, "stiffness", -1e5, r"actuation.segments\[1\].stiffness: must be > 0"),
        ("actuation", 0, "diameter", 1e-3, r"actuation.segments\[0\].youngs_modulus: required"),
        ("actuation", 0, "stiffness", "stiff", r"actuation.segments\[0\].stiffness: must be a"),
    ],
)
def test_case_file_keys_are_validated_with_named_errors(table, index, key, value, message):
    raw = read_case_table(M1)
    if index is None:
        raw[table][key] = value
    else:
        raw[table]["segments"][index][key] = value
    with pytest.raises(CaseError, match=message):
        parse_actuated_case(raw)


def test_both_yield_keys_in_a_case_file_are_an_error():
    raw = read_case_table(M1)
    raw["material"] |= {"yield_strain": 0.008, "yield_stress": 1.6e9}
    with pytest.raises(CaseError, match="material.yield_strain: give either"):
        parse_actuated_case(raw)


def test_bad_key_on_the_command_line_is_one_line_exit_2(tmp_path, capsys):
    from tailload.cli import main_cli

    raw = read_case_table(M1)
    raw["actuation"]["segments"][1]["stiffness"] = -5.0
    bad = tmp_path / "bad.toml"
    bad.write_text(dump_toml(raw))
    out = tmp_path / "a.csv"
    assert main_cli(["actuation", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "tailload: error: bad.toml: actuation.segments[1].stiffness: must be > 0, got -5.0"
    ]
    assert not out.exists()


@pytest.mark.parametrize("keys", [{"stiffness": None}, {"youngs_modulus": None, "diameter": 1e-5}])
def test_a_stretch_longer_than_the_actuator_is_refused_naming_the_key(keys):
    """|tau| / k beyond the actuator's length (servo lead + run to the last disk, or the run
    when k is the whole actuator's) is a strain above 100 %: refused, the key named. Just
    short of that length the same layout is accepted (and its stretch is tau / k)."""
    ac = load_actuated_case(M1)
    c = ac.case
    t = c.times()
    rigid = required_actuation(
        c.tail, c.trajectory, t, material=ac.material, actuation=ac.actuation
    )
    joints = c.tail.joints
    for i, seg in enumerate(ac.actuation.segments):
        cols = [k for k, name in enumerate(rigid.actuators.names) if name.startswith(f"s{i + 1}_")]
        peak = float(np.abs(rigid.force[:, cols]).max())
        free = float(joints[i + 1])
        given = dict(keys)
        if "stiffness" in given:
            k_limit = peak / free  # the stiffness at which the peak stretch is the run
            key = "stiffness"
        else:
            free += 0.1  # lead_length
            area = np.pi * given["diameter"] ** 2 / 4
            k_limit = peak / free
            key = "youngs_modulus"
        for factor, refused in ((0.5, True), (2.0, False)):
            layouts = list(ac.actuation.segments)
            if key == "stiffness":
                new = SegmentActuation(
                    kind=seg.kind,
                    count=seg.count,
                    radius=seg.radius,
                    offset=seg.offset,
                    stiffness=factor * k_limit,
                )
            else:
                new = SegmentActuation(
                    kind=seg.kind,
                    count=seg.count,
                    radius=seg.radius,
                    offset=seg.offset,
                    diameter=given["diameter"],
                    youngs_modulus=factor * k_limit * free / area,
                    lead_length=0.1,
                )
            layouts[i] = new
            act = Actuation(segments=tuple(layouts))
            if refused:
                with pytest.raises(
                    ValueError,
                    match=rf"^actuation.segments\[{i}\].{key}: .* would "
                    r"stretch .* longer than the actuator itself",
                ):
                    required_actuation(c.tail, c.trajectory, t, material=ac.material, actuation=act)
            else:
                ok = required_actuation(
                    c.tail, c.trajectory, t, material=ac.material, actuation=act
                )
                assert np.abs(ok.stretch[:, cols]).max() == pytest.approx(free / factor, rel=1e-9)


@pytest.mark.parametrize("command", ["actuation", "simulate"])
def test_an_absurd_stiffness_on_the_command_line_is_one_line_exit_2(tmp_path, capfd, command):
    from tailload.cli import main_cli

    raw = read_case_table(M1)
    raw["actuation"]["segments"][1]["stiffness"] = 1e-300
    bad = tmp_path / "soft.toml"
    bad.write_text(dump_toml(raw))
    out = tmp_path / "a.csv"
    assert main_cli([command, str(bad), "--out", str(out)]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert (
        err[0].startswith(
            "tailload: error: soft.toml: actuation.segments[1].stiffness: actuator s2_cable"
        )
        and "longer than the actuator itself" in err[0]
    )
    assert not out.exists()


# -- core strain ----------------------------------------------------------------------------
def test_core_strain_is_kappa_r_plus_the_axial_strain_of_the_pull():
    # A static weightless pose (the paper's M1 extreme): the core carries no load but
    # the actuators' pull, so eps = -(sum of the tensions crossing) / E A and the peak
    # strain over segment j is beta_j r_c + |eps_j|.
    mat = Material(core_radius=0.002, **STEEL, yield_strain=0.013)
    tail = weightless()
    act = Actuation.paper()
    betas = (math.pi, 2 * math.pi)
    req = required_actuation(tail, static_pose(*betas), [0.0, 0.5], material=mat, actuation=act)
    acts = actuators(tail, act)
    per_segment = []
    for j, beta in enumerate(betas):
        pull = req.force[0, acts.segment >= j].sum()
        per_segment.append(beta * mat.core_radius + abs(pull) / mat.axial_stiffness)
    np.testing.assert_allclose(req.core_strain, max(per_segment), rtol=1e-12)
    # the bending part alone is 1.26 %; the cables' pull of about 4 kN adds 0.16 %
    assert 2 * math.pi * 0.002 == pytest.approx(0.012566, rel=1e-4)
    assert req.core_strain[0] - 2 * math.pi * 0.002 == pytest.approx(1.6e-3, rel=0.05)
    # flagged above the limit, feasible otherwise
    assert req.strain_limit == 0.013
    assert not req.strain_ok.any() and not req.feasible.any()
    assert req.limits_exceeded() == ["core strain"]
    loose = Material(core_radius=0.002, **STEEL, yield_strain=0.02)
    ok = required_actuation(tail, static_pose(*betas), [0.0], material=loose, actuation=act)
    assert ok.strain_ok.all() and ok.feasible.all() and ok.limits_exceeded() == []


def test_strain_limit_from_yield_stress_flags_the_right_samples():
    ac = load_actuated_case(M1)
    c = ac.case
    req = required_actuation(
        c.tail, c.trajectory, c.times(), material=ac.material, actuation=ac.actuation
    )
    limit = 1.6e9 / 200e9
    steel = Material(core_radius=0.002, **STEEL, damping=0.002, yield_stress=1.6e9)
    flagged = required_actuation(
        c.tail, c.trajectory, c.times(), material=steel, actuation=ac.actuation
    )
    np.testing.assert_array_equal(flagged.core_strain, req.core_strain)
    np.testing.assert_array_equal(flagged.strain_ok, req.core_strain <= limit)
    assert 0 < flagged.strain_ok.sum() < flagged.strain_ok.size


# -- actuator compliance: required displacement ----------------------------------------------
def test_stretch_adds_T_over_k_to_the_displacement():
    ac = load_actuated_case(M1)
    c = ac.case
    t = c.times()
    rigid = required_actuation(
        c.tail, c.trajectory, t, material=ac.material, actuation=ac.actuation
    )
    k = 2.0e5
    soft = with_stiffness(ac.actuation, stiffness=k)
    stiff = required_actuation(c.tail, c.trajectory, t, material=ac.material, actuation=soft)
    np.testing.assert_array_equal(stiff.force, rigid.force)
    np.testing.assert_allclose(stiff.stretch, rigid.force / k, rtol=1e-15)
    np.testing.assert_allclose(
        stiff.displacement - rigid.displacement, rigid.force / k, rtol=1e-12, atol=1e-18
    )
    assert not rigid.stretch.any()


def test_one_mm_steel_cable_stretches_a_third_of_what_it_must_deliver():
    # E A / (lead + s_end) of a 1 mm steel wire (200 GPa) over the 0.5 m tail: k = 314 kN/m;
    # under the ~2 kN the paper's M1 needs on the 2 mm steel core it stretches 6.3 mm.
    ac = load_actuated_case(M1)
    c = ac.case
    wire = with_stiffness(ac.actuation, youngs_modulus=200e9, diameter=1e-3)
    acts = actuators(c.tail, wire)
    area = math.pi * 1e-3**2 / 4
    np.testing.assert_allclose(acts.compliance, acts.end / (200e9 * area), rtol=1e-15)
    req = required_actuation(c.tail, c.trajectory, c.times(), material=ac.material, actuation=wire)
    cables = acts.cable
    peak = np.unravel_index(np.argmax(req.force[:, cables]), req.force[:, cables].shape)
    tension = req.force[:, cables][peak]
    stretch = req.stretch[:, cables][peak]
    geometric = (req.displacement - req.stretch)[:, cables][peak]
    assert tension == pytest.approx(1974, rel=1e-3)
    assert stretch == pytest.approx(tension * 0.5 / (200e9 * area), rel=1e-12)
    # a third of the largest displacement any actuator delivers (18.1 mm), and 62 % of
    # that cable's own geometric displacement (10.2 mm)
    largest = np.abs(req.displacement - req.stretch).max()
    assert largest == pytest.approx(0.0181, rel=0.01)
    assert stretch / largest == pytest.approx(0.35, abs=0.01)
    assert stretch / geometric == pytest.approx(0.62, abs=0.01)
    # with a lead of 0.2 m from the servo the free length is 0.7 m
    lead = with_stiffness(ac.actuation, youngs_modulus=200e9, diameter=1e-3, lead_length=0.2)
    np.testing.assert_allclose(
        actuators(c.tail, lead).compliance, (0.2 + acts.end) / (200e9 * area), rtol=1e-15
    )


# -- actuator compliance: forward model -------------------------------------------------------
def _pose_displacements():
    mat = Material(core_radius=0.002, **STEEL, damping=0.002)
    tail = Tail.uniform(length=0.5, mass=2.25, segments=2)
    act = Actuation.paper()
    req = required_actuation(
        tail, static_pose(0.5 * math.pi, math.pi), [0.0], material=mat, actuation=act
    )
    return mat, tail, act, req.displacement[0]


def test_compliant_statics_is_the_rigid_one_with_the_displacement_reduced_by_T_over_k():
    mat, tail, act, d = _pose_displacements()
    k = 1e6
    soft = RodModel(tail=tail, material=mat, actuation=with_stiffness(act, stiffness=k), nodes=21)
    st = soft.statics(displacements=d).state
    rigid = RodModel(tail=tail, material=mat, actuation=act, nodes=21)
    ref = rigid.statics(displacements=d - st.actuator_force / k).state
    scale = np.abs(st.actuator_force).max()
    np.testing.assert_allclose(st.actuator_force, ref.actuator_force, atol=1e-9 * scale)
    np.testing.assert_allclose(st.position, ref.position, atol=1e-12)
    # the compliant tail bends less: its tensions are lower than the rigid ones
    full = rigid.statics(displacements=d).state
    assert np.abs(st.actuator_force).max() < 0.9 * np.abs(full.actuator_force).max()


def test_compliant_statics_tends_to_the_rigid_one_like_one_over_k():
    mat, tail, act, d = _pose_displacements()
    rigid = RodModel(tail=tail, material=mat, actuation=act, nodes=21).statics(displacements=d)
    errors = []
    for k in (1e7, 1e8, 1e9, 1e10):
        rod = RodModel(
            tail=tail, material=mat, actuation=with_stiffness(act, stiffness=k), nodes=21
        )
        st = rod.statics(displacements=d).state
        errors.append(np.abs(st.position[-1] - rigid.state.position[-1]).max())
    orders = -np.diff(np.log10(errors))
    np.testing.assert_allclose(orders, 1.0, atol=0.05)
    assert errors[-1] < 1e-5


def test_compliant_dynamics_is_the_rigid_one_driven_with_the_stretch_removed():
    # position control: the servo displacement ramps to the pose; the compliant run's
    # tensions T(t) make the rigid model's input d(t) - T(t) / k give the same motion.
    mat, tail, act, d = _pose_displacements()
    k = 1e6
    dt, duration = 0.005, 0.1
    times = np.arange(round(duration / dt) + 1) * dt

    def ramp(t):
        return d * min(t / duration, 1.0)

    soft = RodModel(tail=tail, material=mat, actuation=with_stiffness(act, stiffness=k), nodes=21)
    run = soft.simulate(duration=duration, time_step=dt, displacements=ramp)
    np.testing.assert_allclose(run.time, times, atol=1e-15)
    tau = run.actuator_force

    def reduced(t):
        i = int(round(t / dt))
        return ramp(t) - tau[i] / k

    rigid = RodModel(tail=tail, material=mat, actuation=act, nodes=21)
    ref = rigid.simulate(duration=duration, time_step=dt, displacements=reduced)
    scale = np.abs(tau).max()
    np.testing.assert_allclose(ref.actuator_force, tau, atol=1e-6 * scale)
    np.testing.assert_allclose(ref.tip_position, run.tip_position, atol=1e-9)
    # the stiff limit: the gap to the rigid run falls like 1 / k (5.8e-4 m at 1e8 N/m)
    full = rigid.simulate(duration=duration, time_step=dt, displacements=ramp)
    gaps = []
    for stiffness in (1e8, 1e10):
        model = RodModel(
            tail=tail, material=mat, actuation=with_stiffness(act, stiffness=stiffness), nodes=21
        )
        sim = model.simulate(duration=duration, time_step=dt, displacements=ramp)
        gaps.append(np.abs(sim.tip_position - full.tip_position).max())
    assert gaps[0] / gaps[1] == pytest.approx(100.0, rel=0.02)
    assert gaps[1] < 1e-5
    # the reported displacement is the servo's: the input, for every rod and taut cable
    held = ~actuators(tail, act).cable[None, :] | (tau > 0.0)
    inputs = np.array([ramp(t) for t in times])
    assert held.sum() > 0.8 * held.size
    np.testing.assert_allclose(run.actuator_displacement[held], inputs[held], atol=1e-9)


# -- servo speed ------------------------------------------------------------------------------
def test_servo_speed_is_the_rate_of_the_servo_angle():
    # One rod-driven segment, weightless: delta = L beta r_x (the axial strain under the
    # small inertial axial load is below 1e-6 of it), so the servo speed is
    # L beta_dot r_x / r_p; second-order differences of 2001 samples.
    tail = Tail(segments=(Segment(length=0.3, mass=0.5),), gravity=0.0)
    act = Actuation(segments=(SegmentActuation(kind="rod", count=3, radius=0.01),))
    mat = Material(core_radius=0.002, **STEEL)
    traj = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 4.0]])
    t = np.linspace(0.0, 1.0, 2001)
    servo = Servo(pulley_radius=0.012, max_speed=0.3)
    req = required_actuation(tail, traj, t, material=mat, actuation=act, servo=servo)
    rate = traj.evaluate(t).rate[:, 0, 0]
    r_x = actuators(tail, act).position[:, 0]
    expected = 0.3 * rate[:, None] * r_x[None, :] / 0.012
    np.testing.assert_allclose(req.servo_speed, expected, atol=1e-5 * np.abs(expected).max())
    # the quintic's peak rate, 15/8 beta / T
    assert np.abs(req.servo_speed).max() == pytest.approx(
        0.3 * 4.0 * 15 / 8 * 0.01 / 0.012, rel=1e-5
    )
    np.testing.assert_array_equal(req.speed_ok, np.abs(req.servo_speed) <= 0.3)
    assert req.limits_exceeded() == ["servo speed"]


def test_torque_speed_line_of_a_dc_servo():
    # stall 8.4 N m, no-load 4.71 rad/s: half the torque leaves half the speed
    servo = Servo(max_torque=8.4, max_speed=4.71)
    env = servo.envelope([[4.2, -4.2, 8.4, 0.0]], [[2.355, 2.355, 0.0, -4.71]])
    np.testing.assert_allclose(env, [[1.0, 1.0, 1.0, 1.0]], rtol=1e-15)
    assert np.isnan(Servo(max_torque=8.4).envelope([1.0], [1.0])).all()
    assert np.isnan(Servo(max_speed=4.71).envelope([1.0], [1.0])).all()


def test_torque_speed_line_flags_what_the_box_limits_let_through():
    # the glass-fibre tail 2.16x faster than its example: within the torque and the
    # speed limit separately, beyond the line between them
    raw = read_case_table(EXAMPLES / "actuated_gfrp_fast.toml")
    raw["trajectory"]["durations"] = [1.16, 1.16]
    ac = parse_actuated_case(raw)
    c = ac.case
    req = required_actuation(
        c.tail, c.trajectory, c.times(), material=ac.material, actuation=ac.actuation,
        servo=ac.servo,
    )  # fmt: skip
    assert req.torque_ok.all() and req.speed_ok.all()
    expected = np.abs(req.servo_torque) / 8.4 + np.abs(req.servo_speed) / 4.71
    np.testing.assert_allclose(req.envelope, expected, rtol=1e-15)
    np.testing.assert_array_equal(req.envelope_ok, expected <= 1.0)
    assert not req.envelope_ok.all()
    assert req.limits_exceeded() == ["servo torque-speed line"]
    np.testing.assert_array_equal(req.feasible, req.envelope_ok.all(axis=1))
    m = metrics_of_required(req, ac.servo)
    assert m["servo_envelope_ratio"] == expected.max() > 1.0


# -- metrics ----------------------------------------------------------------------------------
def test_metrics_are_the_peaks_and_ratios_of_the_required_actuation():
    ac = load_actuated_case(EXAMPLES / "actuated_gfrp.toml")
    m = actuation_metrics(ac)
    assert list(m) == list(ACTUATION_METRICS)
    c = ac.case
    req = required_actuation(
        c.tail, c.trajectory, c.times(), material=ac.material, actuation=ac.actuation,
        servo=ac.servo,
    )  # fmt: skip
    assert m["servo_torque_peak"] == np.abs(req.force).max() * ac.servo.pulley_radius
    assert m["tension_peak"] == np.abs(req.force).max()
    assert m["core_strain_peak"] == req.core_strain.max()
    assert m["displacement_peak"] == np.abs(req.displacement).max()
    assert m["servo_speed_peak"] == np.abs(req.servo_speed).max()
    assert m["stretch_peak"] == np.abs(req.stretch).max() > 0
    assert m["core_strain_ratio"] == m["core_strain_peak"] / (700e6 / 40e9)
    assert m["servo_torque_ratio"] == m["servo_torque_peak"] / 8.4
    assert m["servo_speed_ratio"] == m["servo_speed_peak"] / 4.71
    assert m["feasible_fraction"] == 1.0
    assert m["servo_envelope_ratio"] == req.envelope.max()
    for name, (unit, text) in ACTUATION_METRICS.items():
        assert unit and text, name


def test_ratios_are_nan_without_limits():
    ac = load_actuated_case(M1)
    m = actuation_metrics(ac)
    assert math.isnan(m["core_strain_ratio"]) and math.isnan(m["servo_speed_ratio"])
    assert math.isnan(m["servo_envelope_ratio"])
    assert m["servo_torque_ratio"] == m["servo_torque_peak"] / 25.0
    assert m["stretch_peak"] == 0.0
    c = ac.case
    req = required_actuation(
        c.tail, c.trajectory, c.times(), material=ac.material, actuation=ac.actuation
    )
    again = metrics_of_required(req, ac.servo)
    np.testing.assert_equal(list(again.values()), list(m.values()))
    assert list(again) == list(m)


# -- the shipped examples --------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "binding"),
    [
        ("actuated_gfrp", "core_strain_ratio"),
        ("actuated_gfrp_fast", "servo_envelope_ratio"),
    ],
)
def test_buildable_examples_are_within_their_limits_and_the_named_one_binds(name, binding):
    ac = load_actuated_case(EXAMPLES / f"{name}.toml")
    m = actuation_metrics(ac)
    ratios = {k: v for k, v in m.items() if k.endswith("_ratio")}
    assert all(v < 1.0 for v in ratios.values()), ratios
    assert max(ratios, key=ratios.get) == binding
    assert ratios[binding] > 0.85
    assert m["feasible_fraction"] == 1.0


def test_the_papers_example_breaks_steels_yield_when_given_one():
    # actuated_m1.toml sets no strength (its outputs are the paper's tail, unchanged);
    # with a spring steel's 1.6 GPa its 1.41 % peak strain (2.8 GPa) is flagged.
    raw = read_case_table(M1)
    raw["material"]["yield_stress"] = 1.6e9
    m = actuation_metrics(parse_actuated_case(raw))
    assert m["core_strain_peak"] == pytest.approx(0.0141, rel=0.01)
    assert m["core_strain_ratio"] > 1.7
    assert m["feasible_fraction"] < 0.6


def test_cli_warns_about_each_broken_limit(tmp_path, capsys):
    from tailload.cli import main_cli

    raw = read_case_table(M1)
    raw["material"]["yield_strain"] = 0.01
    raw["servo"]["max_speed"] = 1.0
    case = tmp_path / "tight.toml"
    case.write_text(dump_toml(raw))
    out = tmp_path / "a.csv"
    assert main_cli(["actuation", str(case), "--out", str(out)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[1].startswith("actuated_M1: peaks: core strain 1.41 %")
    assert err[2].startswith("actuated_M1: warning: core strain 1.41 % exceeds its limit 1 %")
    assert err[3].startswith("actuated_M1: warning: servo speed 1.36 rad/s exceeds its limit 1")
    assert err[4].startswith("actuated_M1: warning: servo torque and speed 1.36 of the torque-")
    assert err[5].startswith("actuated_M1: infeasible at") and "core strain limit at" in err[5]
    assert len(err) == 6
    header = out.read_text().splitlines()[0].split(",")
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    col = dict(zip(header, data.T, strict=True))
    np.testing.assert_array_equal(col["strain_ok"], (col["core_strain"] <= 0.01).astype(float))
    assert 0 < col["strain_ok"].sum() < col["strain_ok"].size

"""Forward Cosserat dynamics (BDF-alpha in time, shooting at every step)."""

import math
from pathlib import Path

import numpy as np
import pytest

from tailload import Segment, Tail
from tailload.actuated.actuation import Actuation, SegmentActuation
from tailload.actuated.material import Material
from tailload.actuated.rod import RodModel, bdf_alpha_coefficients

STEEL = dict(youngs_modulus=200e9, poisson_ratio=0.3)
ONE_CABLE = Actuation(segments=(SegmentActuation(kind="cable", count=3, radius=0.008),))


def smooth_step(t, t_end):
    x = min(max(t / t_end, 0.0), 1.0)
    return 10 * x**3 - 15 * x**4 + 6 * x**5


def test_bdf_alpha_coefficients():
    # Till, Aloi & Rucker (2019), Eq. 5: alpha = 0 is BDF2, alpha = -1/2 trapezoidal.
    dt = 0.01
    assert bdf_alpha_coefficients(dt, 0.0) == pytest.approx((1.5 / dt, -2 / dt, 0.5 / dt, 0.0))
    assert bdf_alpha_coefficients(dt, -0.5) == pytest.approx((2 / dt, -2 / dt, 0.0, -1.0))
    c0, c1, c2, _ = bdf_alpha_coefficients(dt, -0.3)
    assert c0 + c1 + c2 == pytest.approx(0.0, abs=1e-9)  # constants have zero rate
    with pytest.raises(ValueError, match="alpha"):
        bdf_alpha_coefficients(dt, 0.1)


#: Bending periods of the free vibration (f1 = 2.61 Hz).
PERIODS = 20


@pytest.fixture(scope="module")
def free_vibration():
    # A weightless steel cantilever bent by a cable, released smoothly over 50 ms,
    # then vibrating freely for 20 periods with no damping, at the least numerical
    # damping a simulation takes (alpha = -0.49; the trapezoidal rule is refused).
    mat = Material(core_radius=0.0025, **STEEL)
    tail = Tail(segments=(Segment(length=0.5, mass=2.25),), gravity=0.0, radius=0.0025)
    rod = RodModel(tail=tail, material=mat, actuation=ONE_CABLE, nodes=41)
    initial = rod.statics(forces=[100.0, 0.0, 0.0])

    def release(t):
        return np.array([100.0 * (1.0 - smooth_step(t, 0.05)), 0.0, 0.0])

    sol = rod.simulate(duration=8.0, time_step=0.005, alpha=-0.49, forces=release, initial=initial)
    return rod, mat, sol


def test_free_vibration_keeps_its_energy_bounded(free_vibration):
    # Over 20 periods the energy never grows (to 1e-9) and loses under 5 % (measured 3.9 %,
    # 0.2 % per period; undamped alpha = -0.5 grew 358x here and is refused); it decays
    # steadily: each 2 s loses less than 1.5 % (measured 1.1 % in the first, 0.9 % in the last).
    rod, _, sol = free_vibration
    e = rod.energies(sol)
    total = (e["kinetic"] + e["elastic"])[sol.time > 0.06]
    assert total.max() <= total[0] * (1 + 1e-9)
    assert total[-1] > 0.95 * total[0]
    t = sol.time[sol.time > 0.06]
    marks = np.searchsorted(t, [0.06, 2.0, 4.0, 6.0, 7.99])
    loss = 1 - total[marks[1:]] / total[marks[:-1]]
    assert np.all(loss > 0) and np.all(loss < 0.015)
    assert e["kinetic"].max() > 0.5 * total[0]  # it really moves


def test_the_trapezoidal_rule_is_refused(free_vibration):
    rod, _, _ = free_vibration
    for alpha in (-0.5, -0.495):
        with pytest.raises(ValueError, match=r"simulation\.alpha: must be >= -0\.49"):
            rod.simulate(duration=0.01, time_step=0.005, alpha=alpha)


def test_first_bending_frequency_matches_beam_theory(free_vibration):
    # f1 = 1.875^2 sqrt(EI / (rhoA L^4)) / (2 pi) (Euler-Bernoulli cantilever; e.g.
    # Meirovitch, Fundamentals of Vibrations, Sec. 8.6). BDF-alpha's period error is about
    # (w dt)^2 / 12 = 5.6e-4, the grid's O(h^4) negligible; measured 1.4e-4 (Heun: 2.7e-3).
    _, mat, sol = free_vibration
    f1 = 1.875104**2 * math.sqrt(mat.bending_stiffness / (4.5 * 0.5**4)) / (2 * math.pi)
    keep = sol.time > 0.06
    x = sol.tip_position[keep, 0]
    t = sol.time[keep]
    xm = x - 0.5 * (x.max() + x.min())
    up = np.flatnonzero((xm[:-1] < 0) & (xm[1:] >= 0))
    crossings = t[up] - xm[up] / (xm[up + 1] - xm[up]) * (t[1] - t[0])
    period = np.mean(np.diff(crossings))
    assert 1 / period == pytest.approx(f1, rel=1e-3)


def test_slow_actuation_is_quasi_static():
    # A cable pulled over 8 s (20 bending periods) with some damping: at every time the
    # base wrench is the static one for the force of that time.
    mat = Material(core_radius=0.0025, damping=0.01, **STEEL)
    tail = Tail.uniform(length=0.5, mass=2.25)
    rod = RodModel(tail=tail, material=mat, actuation=ONE_CABLE, nodes=31)

    def pull(t):
        return np.array([400.0 * smooth_step(t, 8.0), 0.0, 0.0])

    sol = rod.simulate(duration=8.0, time_step=0.02, alpha=0.0, forces=pull)
    for k in (200, 300, 400):  # t = 4, 6, 8 s
        st = rod.statics(forces=pull(sol.time[k])).state
        scale = np.abs(st.base_moment).max()
        # measured: <= 2e-4 of the weight and of the moment
        np.testing.assert_allclose(sol.base_force[k], st.base_force, atol=1e-3 * 22.0725)
        np.testing.assert_allclose(sol.base_moment[k], st.base_moment, atol=1e-3 * scale)
        np.testing.assert_allclose(sol.position[k], st.position, atol=2e-4)


@pytest.fixture(scope="module")
def two_segment_motion():
    # The paper's two-segment tail (Table 1) with rods and cables, driven by forces
    # that rise and fall within 1 s, with a disk at the joint and one at the tip.
    from tailload import Body

    mat = Material(core_radius=0.002, damping=0.002, **STEEL)
    seg = Segment(length=0.25, mass=1.0)
    tail = Tail(
        segments=(seg, seg),
        bodies=(Body(s=0.25, mass=0.1, inertia=(2e-4, 2e-4, 4e-4)), Body(s=0.5, mass=0.05)),
    )
    rod = RodModel(tail=tail, material=mat, actuation=Actuation.paper(), nodes=41)

    def forces(t):
        a = math.sin(math.pi * min(t, 1.0)) ** 2
        return np.array([300.0, -150.0, -150.0, 900.0, 0.0, 600.0]) * a

    sol = rod.simulate(duration=1.0, time_step=0.004, alpha=0.0, forces=forces)
    return rod, sol


def test_base_force_is_the_momentum_rate_plus_the_weight(two_segment_motion):
    # Newton: f(t) = -dP/dt - M g x, with P the tail's linear momentum.
    rod, sol = two_segment_motion
    g = rod._grid
    wq = rod.point_weight  # the shooting's quadrature (RK4 weights of the four stages)
    momentum = np.einsum("e,tec->tc", wq * g["rho_a"], sol.point_velocity)
    momentum += np.einsum("j,tjc->tc", g["mass_n"], sol.velocity)
    dt = sol.time[1] - sol.time[0]
    weight = np.array([rod.tail.mass * rod.tail.gravity, 0.0, 0.0])
    # (a) exactly, with the scheme's own derivative (BDF2): the discrete balance
    c0, c1, c2, _ = bdf_alpha_coefficients(dt, 0.0)
    rate = c0 * momentum[2:] + c1 * momentum[1:-1] + c2 * momentum[:-2]
    np.testing.assert_allclose(sol.base_force[2:], -rate - weight, atol=1e-6)
    # (b) with an independent central difference: to O(dt^2)
    central = (momentum[2:] - momentum[:-2]) / (2 * dt)
    amp = np.abs(sol.base_force + weight).max()
    assert amp > 1.0  # dynamic loads of several newtons
    np.testing.assert_allclose(sol.base_force[1:-1], -central - weight, atol=0.01 * amp)  # 2.6e-3


def test_base_moment_is_the_angular_momentum_rate_plus_the_weight_moment(two_segment_motion):
    # Euler: m(t) = -dH/dt - sum p x (dm g x), H = int (p x rhoA p_t + R rhoJ w) ds + bodies.
    rod, sol = two_segment_motion
    g = rod._grid
    wq = rod.point_weight
    # evaluation-point positions and frames interpolated linearly between the nodes
    # (the stages' own values differ by O(h^2))
    lo = np.searchsorted(rod.s, rod.point_s, side="right") - 1
    lo = np.minimum(lo, rod.s.size - 2)
    frac = ((rod.point_s - rod.s[lo]) / np.diff(rod.s)[lo])[None, :, None]
    p_e = (1 - frac) * sol.position[:, lo] + frac * sol.position[:, lo + 1]
    r_e = (1 - frac[..., None]) * sol.rotation[:, lo] + frac[..., None] * sol.rotation[:, lo + 1]
    lin = np.cross(p_e, sol.point_velocity) * (wq * g["rho_a"])[None, :, None]
    spin = np.einsum("teij,tej->tei", r_e, sol.point_angular_velocity * g["rho_j"][None])
    h_mom = np.einsum("e,tec->tc", np.ones_like(wq), lin) + np.einsum("e,tec->tc", wq, spin)
    h_mom += np.einsum("j,tjc->tc", g["mass_n"], np.cross(sol.position, sol.velocity))
    h_mom += np.einsum("tjab,tjb->ta", sol.rotation, sol.angular_velocity * g["inertia_n"][None])
    gx = np.array([rod.tail.gravity, 0.0, 0.0])
    weight_moment = np.einsum("j,tjc->tc", g["mass_node_total"], np.cross(sol.position, gx))
    dt = sol.time[1] - sol.time[0]
    central = (h_mom[2:] - h_mom[:-2]) / (2 * dt)
    predicted = -central - weight_moment[1:-1]
    amp = np.abs(sol.base_moment).max()
    np.testing.assert_allclose(sol.base_moment[1:-1], predicted, atol=0.005 * amp)  # 1.1e-3


def test_a_progress_callback_changes_nothing_but_the_calls(two_segment_motion):
    # With a progress callback the steps run in calls of a few steps, reported after
    # each; without one, in one call. The same steps in the same order: bit for bit.
    rod, sol = two_segment_motion
    seen = []

    def forces(t):
        a = math.sin(math.pi * min(t, 1.0)) ** 2
        return np.array([300.0, -150.0, -150.0, 900.0, 0.0, 600.0]) * a

    again = rod.simulate(
        duration=1.0,
        time_step=0.004,
        alpha=0.0,
        forces=forces,
        progress=lambda step, steps: seen.append((step, steps)),
    )
    assert len(seen) > 5 and seen[-1] == (250, 250)
    assert [s for s, _ in seen] == sorted({s for s, _ in seen})  # increasing, each once
    for name in ("tip_position", "base_force", "base_moment", "actuator_force", "iterations"):
        np.testing.assert_array_equal(getattr(again, name), getattr(sol, name), err_msg=name)


def test_position_control_follows_the_force_controlled_motion(two_segment_motion):
    # Feeding the displacements of the force-driven run back as servo positions
    # reproduces the motion (the tendon-length constraint solved with the rod).
    rod, sol = two_segment_motion
    t = sol.time
    disp = sol.actuator_displacement

    def positions(tt):
        return np.array([np.interp(tt, t, disp[:, k]) for k in range(disp.shape[1])])

    pos = rod.simulate(duration=0.6, time_step=0.004, alpha=0.0, displacements=positions)
    k = pos.time.size
    np.testing.assert_allclose(pos.tip_position, sol.tip_position[:k], atol=2e-4)
    # cables stay taut where they pulled, and their tensions are recovered
    np.testing.assert_allclose(pos.actuator_force[5:], sol.actuator_force[5:k], atol=0.02 * 900.0)


def test_inputs_are_validated():
    mat = Material(core_radius=0.0025, **STEEL)
    rod = RodModel(
        tail=Tail.uniform(length=0.5, mass=2.25), material=mat, actuation=ONE_CABLE, nodes=11
    )
    with pytest.raises(ValueError, match="cables cannot push"):
        rod.statics(forces=[-1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="forces: need shape"):
        rod.statics(forces=[1.0])
    with pytest.raises(ValueError, match="duration"):
        rod.simulate(duration=-1.0)
    with pytest.raises(ValueError, match="radius: must exceed"):
        RodModel(
            tail=Tail.uniform(length=0.5, mass=2.25),
            material=Material(core_radius=0.01, **STEEL),
            actuation=ONE_CABLE,
        )


# -- closing the paper's loop and tailload simulate -----------------------------------------
@pytest.fixture(scope="module")
def closed_m1():
    from tailload.paper.closed_loop import paper_actuated_case
    from tailload.results.closed_loop import close_loop

    return close_loop(paper_actuated_case("M1"))


def test_required_actuation_of_m1_reproduces_the_prescribed_motion_and_loading(closed_m1):
    # The paper's M1 (2.5 s spans) on a 2 mm steel core: the open-loop servo positions
    # from the required actuation give back the motion to about 1 cm (the actuators'
    # constant moment per segment cannot fit the gravity moment exactly, and the
    # core vibrates a little) and the base loading to a few percent of its swing.
    s = closed_m1.summary()
    assert s["tip_max"] < 0.02  # m; measured 0.0116
    swing_m = np.ptp(closed_m1.prescribed_base_moment[:, 1])
    swing_f = np.ptp(closed_m1.prescribed_base_force[:, 0])
    assert s["moment_max"] < 0.1 * swing_m  # measured 0.036 of 1.54 N m
    assert s["force_max"] < 0.2 * swing_f  # measured 0.10 of 0.55 N (vibration at the turn)
    # out of the bending plane nothing happens
    assert np.abs(closed_m1.forward.base_force[:, 1]).max() < 1e-6


def test_closed_loop_figure(closed_m1, tmp_path):
    from tailload.paper.closed_loop import paper_closed_loop_figure
    from tailload.plotting.closed_loop import plot_closed_loop

    fig = plot_closed_loop(closed_m1, tmp_path / "m1.png")
    assert (tmp_path / "m1.png").stat().st_size > 10_000
    assert len(fig.axes) == 4
    summary = paper_closed_loop_figure(tmp_path / "m4.png", mode="M4", span=1.0)
    assert (tmp_path / "m4.png").exists() and summary["tip_max"] < 0.03


def _short_case(tmp_path, **simulation):
    from tailload.cases.tail_case import dump_toml, read_case_table

    raw = read_case_table(Path(__file__).resolve().parents[1] / "examples" / "actuated_m1.toml")
    raw["trajectory"]["durations"] = [0.4, 0.4]
    raw["simulation"].update({"nodes": 21, "time_step": 0.01, **simulation})
    path = tmp_path / "short.toml"
    path.write_text(dump_toml(raw))
    return path


def test_simulate_command_writes_netcdf(tmp_path):
    import xarray as xr

    from tailload.cli import main_cli

    out = tmp_path / "sim.nc"
    assert main_cli(["simulate", str(_short_case(tmp_path)), "--out", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        assert ds["base_force"].dims == ("time", "component")
        assert ds["position"].dims == ("time", "s", "component")
        assert ds.sizes["time"] == 81 and ds.sizes["actuator"] == 6
        assert ds["base_moment"].attrs["units"] == "N m"
        # at rest at t = 0: the weight of the straight tail
        assert float(ds["base_force"][0, 0]) == pytest.approx(-22.0725, rel=1e-9)


def test_simulate_command_csv_and_bad_input(tmp_path, capsys):
    from tailload.cli import main_cli

    case = _short_case(tmp_path, control="force")
    out = tmp_path / "sim.csv"
    assert main_cli(["simulate", str(case), "--out", str(out), "--nodes", "15"]) == 0
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (81, 28)  # run's 19 columns, prescribed wrench, tip
    bad = tmp_path / "bad.nc"
    assert main_cli(["simulate", str(case), "--out", str(bad), "--alpha", "0.3"]) == 2
    assert "alpha" in capsys.readouterr().err and not bad.exists()
    assert main_cli(["simulate", str(case), "--out", str(tmp_path / "x.txt")]) == 2


def test_simulate_command_driven_by_an_actuation_csv(tmp_path, capsys):
    # tailload actuation -> CSV -> tailload simulate --inputs: the same run as the
    # built-in required actuation (interpolated from the case's samples instead).
    import xarray as xr

    from tailload.cli import main_cli

    case = _short_case(tmp_path)
    act = tmp_path / "act.csv"
    assert main_cli(["actuation", str(case), "--out", str(act)]) == 0
    a, b = tmp_path / "a.nc", tmp_path / "b.nc"
    assert main_cli(["simulate", str(case), "--out", str(a)]) == 0
    assert main_cli(["simulate", str(case), "--out", str(b), "--inputs", str(act)]) == 0
    with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
        np.testing.assert_allclose(db["tip_position"], da["tip_position"], atol=2e-4)
    bad = tmp_path / "bad.csv"
    bad.write_text("t,force_s1_rod0\n0,1\n1,2\n")
    assert (
        main_cli(["simulate", str(case), "--out", str(tmp_path / "c.nc"), "--inputs", str(bad)])
        == 2
    )
    assert "missing columns" in capsys.readouterr().err

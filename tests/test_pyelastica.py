"""Side by side with PyElastica (Gazzola et al., R. Soc. Open Sci. 2018): a steel
cantilever of the tail's size and mass, straight and at rest when gravity comes on.

PyElastica integrates the discrete Cosserat rod explicitly (position Verlet,
dt = 2 us); its clamped end makes it first-order in the element size (its first
period here is 3.8 % shorter than ours with 25 elements and 1.9 % with 50), so
the tip path and the period are compared with the Richardson extrapolation
2 x(50) - x(25). The base reaction of PyElastica is taken from its momentum
balance (f = -dP/dt - M g x, m = -dH/dt - sum p x m g x) on states saved every
0.2 ms, smoothed over 4 ms, and compared with its 50-element run.
Tolerances (measured in brackets): tip path within 4 % of its 0.107 m swing
(2.0 %; 8.1 % against the unextrapolated 50-element run); period within 1 %
(0.11 %); base moment RMS within 6 % of its 10.5 N m swing (4.1 %), base force
RMS within 12 % of its 36.7 N swing (7.6 %: the higher bending modes that a
sudden load excites carry most of the force's ripple, and PyElastica resolves
them less accurately and does not damp them, while alpha = -0.3 damps them a
little).
"""

import math
import time

import numpy as np
import pytest

elastica = pytest.importorskip("elastica")

from tailload import Segment, Tail  # noqa: E402
from tailload.actuated.material import Material  # noqa: E402
from tailload.actuated.rod import RodModel  # noqa: E402

LENGTH, MASS, RADIUS, YOUNG = 0.5, 2.25, 0.0025, 200e9
DURATION = 0.45
MAT = Material(youngs_modulus=YOUNG, poisson_ratio=0.3, core_radius=RADIUS)


def run_pyelastica(n_elements, dt=2e-6, every=100):
    ea = elastica

    class Sim(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.CallBacks):
        pass

    sim = Sim()
    density = MASS / (math.pi * RADIUS**2 * LENGTH)
    rod = ea.CosseratRod.straight_rod(
        n_elements,
        np.zeros(3),
        np.array([0.0, 0.0, 1.0]),
        np.array([1.0, 0.0, 0.0]),
        LENGTH,
        RADIUS,
        density,
        youngs_modulus=YOUNG,
        shear_modulus=MAT.shear,
    )
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    sim.add_forcing_to(rod).using(ea.GravityForces, acc_gravity=np.array([-9.81, 0.0, 0.0]))
    rec = {"t": [], "p": [], "v": [], "w": [], "d": []}

    class Record(ea.CallBackBaseClass):
        def make_callback(self, system, time, current_step):
            if current_step % every == 0:
                rec["t"].append(time)
                rec["p"].append(system.position_collection.copy())
                rec["v"].append(system.velocity_collection.copy())
                rec["w"].append(system.omega_collection.copy())
                rec["d"].append(system.director_collection.copy())

    sim.collect_diagnostics(rod).using(Record)
    sim.finalize()
    start = time.perf_counter()
    ea.integrate(ea.PositionVerlet(), sim, DURATION, int(round(DURATION / dt)), progress_bar=False)
    wall = time.perf_counter() - start
    t = np.array(rec["t"])
    p, v, w, d = (np.array(rec[k]) for k in ("p", "v", "w", "d"))
    m, inertia = rod.mass, rod.mass_second_moment_of_inertia
    g = np.array([9.81, 0.0, 0.0])
    momentum = np.einsum("n,tcn->tc", m, v)
    ang = np.einsum("n,tcn->tc", m, np.cross(p, v, axis=1))
    ang += np.einsum("tjin,tjn->ti", d, np.einsum("ijn,tjn->tin", inertia, w))
    step = t[1] - t[0]
    force = -(momentum[2:] - momentum[:-2]) / (2 * step) - m.sum() * g
    weight_moment = np.einsum("n,tcn->tc", m, np.cross(p[1:-1], g[None, :, None], axis=1))
    moment = -(ang[2:] - ang[:-2]) / (2 * step) - weight_moment
    window = np.ones(20) / 20  # 4 ms
    keep = slice(10, -10)  # drop the window's edges

    def smooth(a):
        return np.stack([np.convolve(a[:, c], window, mode="same") for c in range(3)], -1)[keep]

    return {
        "t": t,
        "tip": p[:, :, -1],
        "tm": t[1:-1][keep],
        "force": smooth(force),
        "moment": smooth(moment),
        "wall": wall,
    }


@pytest.fixture(scope="module")
def runs():
    pe50, pe25 = run_pyelastica(50), run_pyelastica(25)
    tail = Tail(segments=(Segment(length=LENGTH, mass=MASS),), radius=RADIUS, gravity=9.81)
    straight = Tail(segments=tail.segments, radius=RADIUS, gravity=0.0)
    ours = RodModel(tail=tail, material=MAT, nodes=51)
    initial = RodModel(tail=straight, material=MAT, nodes=51).statics()  # straight, at rest
    start = time.perf_counter()
    sol = ours.simulate(duration=DURATION, time_step=0.002, alpha=-0.3, initial=initial)
    wall = time.perf_counter() - start
    print(
        f"\nrun times for {DURATION} s: tailload {wall:.2f} s, PyElastica(50) {pe50['wall']:.2f} s"
    )
    return pe50, pe25, sol


def _at(t, times, values):
    return np.stack([np.interp(t, times, values[:, c]) for c in range(values.shape[1])], -1)


def test_tip_path_matches_pyelastica(runs):
    pe50, pe25, sol = runs
    richardson = 2 * pe50["tip"] - pe25["tip"]
    ours = _at(pe50["t"], sol.time, sol.tip_position)
    swing = np.ptp(pe50["tip"][:, 0])
    assert swing > 0.1  # m: a large motion
    err = np.abs(ours - richardson).max(axis=0)
    assert err[0] < 0.04 * swing and err[2] < 0.04 * swing
    assert np.abs(ours[:, 1]).max() < 1e-9 and np.abs(richardson[:, 1]).max() < 1e-9


def test_base_reaction_matches_pyelastica(runs):
    pe50, _, sol = runs
    t = pe50["tm"]
    force = _at(t, sol.time, sol.base_force)
    moment = _at(t, sol.time, sol.base_moment)
    swing_f = np.ptp(pe50["force"][:, 0])
    swing_m = np.ptp(pe50["moment"][:, 1])
    rms_f = math.sqrt(np.mean((force[:, 0] - pe50["force"][:, 0]) ** 2))
    rms_fz = math.sqrt(np.mean((force[:, 2] - pe50["force"][:, 2]) ** 2))
    rms_m = math.sqrt(np.mean((moment[:, 1] - pe50["moment"][:, 1]) ** 2))
    assert rms_f < 0.12 * swing_f and rms_fz < 0.12 * swing_f
    assert rms_m < 0.06 * swing_m
    # the static limit both oscillate about: the weight
    assert np.mean(pe50["force"][:, 0]) == pytest.approx(np.mean(force[:, 0]), rel=0.05)


def test_first_bending_period_agrees_with_extrapolated_pyelastica(runs):
    pe50, pe25, sol = runs

    def period(t, x):
        xm = x - 0.5 * (x.max() + x.min())
        down = np.flatnonzero((xm[:-1] > 0) & (xm[1:] <= 0))
        up = np.flatnonzero((xm[:-1] < 0) & (xm[1:] >= 0))
        c = lambda i: t[i] - xm[i] / (xm[i + 1] - xm[i]) * (t[i + 1] - t[i])  # noqa: E731
        return 2 * (c(up)[0] - c(down)[0])

    t50 = period(pe50["t"], pe50["tip"][:, 0])
    t25 = period(pe25["t"], pe25["tip"][:, 0])
    ours = period(sol.time, sol.tip_position[:, 0])
    assert ours == pytest.approx(2 * t50 - t25, rel=0.01)

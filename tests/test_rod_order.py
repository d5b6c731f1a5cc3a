"""Forward rod model: order of the arc-length integrator, step-size robustness, regression.

The shooting integrates the rod by the fourth-order Runge-Kutta-Munthe-Kaas method
(``tailload.actuated.rod_kernels``); these tests assert its order on a closed form,
that the shooting solves every step from 1 ms to 10 ms on the paper's tail and on a
suddenly loaded cantilever (plain and multiple shooting), and that the outputs of the
paper's cases moved from the previous, second-order (Heun) integrator's by its own
error: stored outputs (``tests/data/forward_snapshot_heun.npz``, see the note inside
and ``tests/data/make_forward_snapshot.py``) against a fine-grid reference.
"""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tailload import Segment, Tail
from tailload.actuated.actuation import Actuation, SegmentActuation
from tailload.actuated.material import Material
from tailload.actuated.rod import RodModel
from tailload.cases.actuated_case import SimulationSettings
from tailload.paper.closed_loop import paper_actuated_case
from tailload.results.closed_loop import close_loop

STEEL = dict(youngs_modulus=200e9, poisson_ratio=0.3)
SNAPSHOT = Path(__file__).parent / "data" / "forward_snapshot_heun.npz"
STEPS = (0.001, 0.002, 0.0025, 0.005, 0.01)


def tendon_tip_error(nodes):
    # One tendon at r = 8 mm pulling 300 N on a weightless core: constant curvature
    # kappa = F r / (E I) (Rucker & Webster 2011, Sec. IV), the core shortened by F / (E A);
    # the tip lies on the arc (1 - cos(k L), 0, sin(k L)) v3 / k (k per reference length,
    # v3 = l / L the stretch).
    mat = Material(core_radius=0.002, **STEEL)
    r, force = 0.008, 300.0
    act = Actuation(segments=(SegmentActuation(kind="cable", count=3, radius=r),))
    tail = Tail(segments=(Segment(length=0.5, mass=2.25),), gravity=0.0)
    rod = RodModel(tail=tail, material=mat, actuation=act, nodes=nodes)
    st = rod.statics(forces=[force, 0.0, 0.0]).state
    kappa = force * r / mat.bending_stiffness
    stretch = 1.0 - force / mat.axial_stiffness
    tip = np.array([1 - math.cos(kappa * 0.5), 0.0, math.sin(kappa * 0.5)]) * stretch / kappa
    return float(np.linalg.norm(st.position[-1] - tip))


def test_tendon_tip_is_on_the_exact_arc_to_1e_8_at_51_nodes():
    assert tendon_tip_error(51) < 1e-8  # measured 2.3e-11 m (Heun: 3.8e-5 m)


def test_tendon_tip_error_falls_as_the_fourth_power_of_the_node_spacing():
    nodes = np.array([5, 7, 9, 11, 16, 21])
    err = np.array([tendon_tip_error(int(n)) for n in nodes])
    slope = np.polyfit(np.log(nodes - 1), np.log(err), 1)[0]
    assert -slope == pytest.approx(4.0, abs=0.2)  # measured 4.0 (3.5e-8 m at 5 nodes)


# -- every step size from 1 ms to 10 ms ------------------------------------------------------
@pytest.fixture(scope="module")
def cantilever_runs():
    # The side-by-side case of test_pyelastica: a steel cantilever, straight and at rest
    # when gravity comes on (an impulsive start, the hardest first step), 50 ms.
    mat = Material(youngs_modulus=200e9, poisson_ratio=0.3, core_radius=0.0025)
    tail = Tail(segments=(Segment(length=0.5, mass=2.25),), radius=0.0025, gravity=9.81)
    straight = Tail(segments=tail.segments, radius=0.0025, gravity=0.0)
    rod = RodModel(tail=tail, material=mat, nodes=51)
    initial = RodModel(tail=straight, material=mat, nodes=51).statics()
    return rod, {
        dt: rod.simulate(duration=0.05, time_step=dt, alpha=-0.3, initial=initial) for dt in STEPS
    }


def test_cantilever_steps_from_1_to_10_ms(cantilever_runs):
    rod, runs = cantilever_runs
    # short steps are shot in segments (plain shooting would be ill-conditioned)
    assert rod.shooting_segments(0.001, -0.3).size - 1 >= 2
    assert rod.shooting_segments(0.005, -0.3).size - 1 == 1
    sag = {dt: -float(sol.tip_position[-1, 0]) for dt, sol in runs.items()}
    assert all(s > 0.0 for s in sag.values())  # falling
    # the tip at 50 ms converges with the step: the difference to the 1 ms run shrinks
    # (measured at 10, 5, 2.5, 2 ms: 19 %, 9.1 %, 3.6 %, 2.4 % of its 17 mm sag)
    gaps = [abs(sag[dt] - sag[0.001]) for dt in (0.01, 0.005, 0.0025, 0.002)]
    assert all(a > b for a, b in zip(gaps, gaps[1:]))
    assert gaps[-1] < 0.05 * sag[0.001]


@pytest.fixture(scope="module")
def paper_tail_runs():
    # The paper's actuated tail (position control, 51 nodes) in mode M1, out and back in
    # 0.5 s (a fast motion: the tail lags the prescribed one by up to a third of its swing).
    runs = {}
    for dt in STEPS:
        actuated = paper_actuated_case("M1", span=0.25, settings=SimulationSettings(time_step=dt))
        runs[dt] = close_loop(actuated)
    return runs


def test_paper_tail_steps_from_1_to_10_ms(paper_tail_runs):
    ref = paper_tail_runs[0.001].forward
    swing = np.ptp(ref.tip_position, axis=0).max()
    gaps = []
    for result in paper_tail_runs.values():
        fw = result.forward
        assert fw.time[-1] == pytest.approx(0.5)
        assert np.all(np.isfinite(fw.base_force)) and np.all(np.isfinite(fw.position))
        tip = np.stack([np.interp(ref.time, fw.time, fw.tip_position[:, c]) for c in range(3)], -1)
        gaps.append(np.abs(tip - ref.tip_position).max() / swing)
    # the same motion at every step, converging with it; measured at 2, 2.5, 5, 10 ms:
    # 0.11 %, 0.20 %, 0.86 %, 3.2 % of the swing from the 1 ms run
    assert all(a < b for a, b in zip(gaps[1:], gaps[2:]))
    assert gaps[-1] < 0.05


# -- regression: the second-order snapshot moved by its own error ---------------------------
@pytest.fixture(scope="module")
def paper_runs():
    runs = {}
    for mode in ("M1", "M4"):
        actuated = paper_actuated_case(mode)
        fine = replace(actuated, simulation=replace(actuated.simulation, nodes=201))
        runs[mode] = close_loop(actuated).forward, close_loop(fine).forward
    return runs


@pytest.mark.parametrize("mode", ["M1", "M4"])
@pytest.mark.parametrize(
    ("key", "attr"),
    [("tip", "tip_position"), ("base_force", "base_force"), ("base_moment", "base_moment")],
)
def test_outputs_moved_from_the_second_order_snapshot_toward_the_fine_grid(
    paper_runs, mode, key, attr
):
    snap = np.load(SNAPSHOT)
    old = snap[f"paper_{mode.lower()}_{key}"]
    new, fine = (getattr(sol, attr) for sol in paper_runs[mode])
    assert old.shape == new.shape
    old_error = np.abs(old - fine).max()
    new_error = np.abs(new - fine).max()
    # measured: tip 1.1e-4 -> 4.9e-8 m (M1), 9.1e-5 -> 5.9e-8 m (M4); base force
    # 1.3e-3 -> 3.9e-6 N, 2.3e-3 -> 5.0e-6 N; base moment 1.2e-3 -> 1.4e-6, 2.1e-6 N m
    assert new_error < 5e-3 * old_error
    # so the change is the previous integrator's error, to 0.5 %
    assert np.abs(new - old).max() == pytest.approx(old_error, rel=5e-3)

"""Store the forward model's outputs for the step solver's agreement test (run once).

Usage: ``python tests/data/make_solver_snapshot.py OUT.npz [COMMIT]`` with ``PYTHONPATH`` set
to the ``src`` of the commit to record (named by COMMIT when that tree is an extract, not a
checkout): the solver before the cubic predictor and the statics as step 0, for
``tests/test_forward_solver.py``. Stored per case (:data:`CASES`): ``<case>_tip``
(tip path [m]), ``<case>_base_force`` [N], ``<case>_base_moment`` [N m],
``<case>_actuator_force`` [N] (time first), ``<case>_shots`` (residual evaluations per
step), and ``note`` (which commit, how).
"""

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from tailload import Segment, Tail
from tailload.actuated.material import Material
from tailload.actuated.rod import RodModel
from tailload.cases.actuated_case import SimulationSettings, load_actuated_case
from tailload.paper.closed_loop import paper_actuated_case
from tailload.results.closed_loop import close_loop

ROOT = Path(__file__).resolve().parents[2]


def example(control: str):
    actuated = load_actuated_case(ROOT / "examples" / "actuated_m1.toml")
    return replace(actuated, simulation=replace(actuated.simulation, control=control))


def cantilever(dt: float):
    # a steel cantilever, straight and at rest when gravity comes on (test_rod_order)
    mat = Material(youngs_modulus=200e9, poisson_ratio=0.3, core_radius=0.0025)
    tail = Tail(segments=(Segment(length=0.5, mass=2.25),), radius=0.0025, gravity=9.81)
    straight = Tail(segments=tail.segments, radius=0.0025, gravity=0.0)
    rod = RodModel(tail=tail, material=mat, nodes=51)
    initial = RodModel(tail=straight, material=mat, nodes=51).statics()
    return rod.simulate(duration=0.05, time_step=dt, alpha=-0.3, initial=initial)


def fast_m1(dt: float):
    # the paper's tail in mode M1, out and back in 0.5 s (test_rod_order)
    settings = SimulationSettings(time_step=dt)
    return close_loop(paper_actuated_case("M1", span=0.25, settings=settings)).forward


#: The cases: the example at its settings (position and force control), the fast M1 at
#: 1 ms (multiple shooting) and 10 ms, the impulsively loaded cantilever at 2 ms and 10 ms.
CASES = {
    "example_position": lambda: close_loop(example("position")).forward,
    "example_force": lambda: close_loop(example("force")).forward,
    "fast_m1_1ms": lambda: fast_m1(0.001),
    "fast_m1_10ms": lambda: fast_m1(0.01),
    "cantilever_2ms": lambda: cantilever(0.002),
    "cantilever_10ms": lambda: cantilever(0.01),
}


def main(out: str, commit: str = "") -> None:
    import tailload

    commit = (
        commit
        or subprocess.run(
            ["git", "-C", str(Path(tailload.__file__).parent), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
        ).stdout.strip()
    )
    data: dict[str, np.ndarray] = {}
    for name, run in CASES.items():
        fw = run()
        data[f"{name}_tip"] = fw.tip_position
        data[f"{name}_base_force"] = fw.base_force
        data[f"{name}_base_moment"] = fw.base_moment
        data[f"{name}_actuator_force"] = fw.actuator_force
        data[f"{name}_shots"] = fw.iterations
    note = (
        f"forward model at commit {commit or 'unknown'} (quadratic predictor, statics by "
        "scipy's root), written by tests/data/make_solver_snapshot.py"
    )
    np.savez_compressed(out, note=np.array(note), **data)


if __name__ == "__main__":
    main(*sys.argv[1:3])

"""The paper's two-segment tail, actuated, and its closed-loop figure.

The paper gives no core or actuator layout; :func:`paper_actuated_case` states one
(spring-steel core, three rods on segment 1, three cables on segment 2) so that the
required actuation of a mode of Table 2 can be fed to the forward model.
"""

from __future__ import annotations

import math
from pathlib import Path

from tailload.cases.actuated_case import ActuatedCase, SimulationSettings
from tailload.cases.tail_case import Case
from tailload.plotting.closed_loop import plot_closed_loop
from tailload.results.closed_loop import close_loop

__all__ = [
    "PAPER_MODES",
    "paper_actuation",
    "paper_actuated_case",
    "paper_closed_loop_figure",
]

#: Maximal curvatures of the paper's two-segment modes (Table 2), in units of 1/L_i.
PAPER_MODES = {
    "M1": (math.pi / 4, math.pi / 2),
    "M2": (math.pi / 2, math.pi / 4),
    "M3": (math.pi / 4, -math.pi / 2),
    "M4": (math.pi / 2, -math.pi / 4),
}


def paper_actuation(
    case: Case,
    *,
    core_radius: float = 0.002,
    youngs_modulus: float = 200e9,
    damping: float = 0.002,
    routing_radius: float = 0.008,
    settings: SimulationSettings | None = None,
) -> ActuatedCase:
    """Any two-segment case on the paper's actuated design.

    Rods on segment 1, cables on segment 2 (three each; cables turned by 60 deg), a
    spring-steel core (the paper gives none: ``core_radius`` [m] 2 mm, ``youngs_modulus``
    [Pa] 200 GPa, nu = 0.3, ``damping`` [s] by default), actuators routed at
    ``routing_radius`` [m], servo pulleys of 10 mm.

    Raises
    ------
    ValueError
        If the case's tail does not have two segments.
    """
    from tailload.actuated.actuation import Actuation, Servo
    from tailload.actuated.material import Material

    if len(case.tail.segments) != 2:
        raise ValueError(
            f"tail.segments: the paper's actuated design has 2 segments, got {len(case.tail.segments)}"
        )
    return ActuatedCase(
        case=case,
        material=Material(
            youngs_modulus=youngs_modulus,
            poisson_ratio=0.3,
            core_radius=core_radius,
            damping=damping,
        ),
        actuation=Actuation.paper(radius=routing_radius),
        servo=Servo(pulley_radius=0.01),
        simulation=settings or SimulationSettings(),
    )


def paper_actuated_case(
    mode: str = "M1",
    *,
    span: float = 2.5,
    samples: int = 501,
    core_radius: float = 0.002,
    youngs_modulus: float = 200e9,
    damping: float = 0.002,
    routing_radius: float = 0.008,
    settings: SimulationSettings | None = None,
) -> ActuatedCase:
    """The paper's two-segment tail (Table 1) in a mode of Table 2, actuated.

    The design of :func:`paper_actuation` (rods on segment 1, cables on segment 2, a
    2 mm spring-steel core by default). Out in ``span`` seconds and back.
    """
    from tailload import Tail, WaypointTrajectory

    if mode not in PAPER_MODES:
        raise ValueError(f"mode: must be one of {', '.join(PAPER_MODES)}, got {mode!r}")
    tail = Tail.uniform(length=0.5, mass=2.25, segments=2)
    k1, k2 = PAPER_MODES[mode]
    traj = WaypointTrajectory.from_beta(
        durations=[span, span], beta=[[0.0, k1 / 0.25, 0.0], [0.0, k2 / 0.25, 0.0]]
    )
    return paper_actuation(
        Case(tail=tail, trajectory=traj, samples=samples, name=f"actuated_{mode}"),
        core_radius=core_radius,
        youngs_modulus=youngs_modulus,
        damping=damping,
        routing_radius=routing_radius,
        settings=settings,
    )


def paper_closed_loop_figure(
    path: str | Path, *, mode: str = "M1", control: str = "position", span: float = 2.5
) -> dict[str, float]:
    """The reproduction report's figure: a paper mode's required actuation fed forward.

    Builds :func:`paper_actuated_case` (``mode`` of Table 2, ``span`` seconds out and
    back), runs :func:`close_loop` with ``control`` and saves :func:`plot_closed_loop`
    to ``path``. Returns :meth:`ClosedLoop.summary` (tip [m], force [N], moment [N m]
    differences) plus ``wall`` [s]. About 1.5 s for M1.
    """
    import time

    start = time.perf_counter()
    actuated = paper_actuated_case(mode, span=span, settings=SimulationSettings(control=control))
    result = close_loop(actuated)
    fig = plot_closed_loop(result, path)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return {**result.summary(), "wall": time.perf_counter() - start}

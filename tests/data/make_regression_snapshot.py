"""Write ``tests/data/regression_snapshot.npz``: outputs of the numpy implementation.

The snapshot in the repository was written by running, from the repository root,

    PYTHONPATH=src python tests/data/make_regression_snapshot.py

on commit 06aaea8 (the pure-numpy loading: per-section Gauss pieces, numpy element-wise
kinematics), before the compiled kernel replaced it on the hot path. It stores, for every
case of ``tests/peers/cases.py`` (M4, S1, linear densities with blends, a density jump,
bodies, turning bending planes, a thick core, bends past 2 pi, fast motions) and a few
more (a sharp density jump without blend, a tip payload with a section on it):

- ``{case}/t``: the times [s]; ``{case}/base``: the base wrench ``(n_t, 12)``
  (gravity force, gravity moment, inertia force, inertia moment);
- ``{case}/s``: 23 arc lengths (a uniform grid, the joints, the bodies, two in between)
  and ``{case}/internal``: the internal loads ``(n_t, n_s, 12)`` in the same order;

and, for 50 random two-segment sweep designs (Latin hypercube, 251 samples, bends up to
8 1/m, density profiles, bending planes), ``sweep/values`` ``(50, n_metrics)`` from
:func:`tailload.sweeps.metrics.case_metrics` with the design table in ``sweep/table_*``.

``tests/test_regression_snapshot.py`` compares today's code with these arrays.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))

from peers.cases import CASES  # noqa: E402
from tailload import Body, Segment, Tail, WaypointTrajectory  # noqa: E402
from tailload.model.loading import base_loading, internal_loading  # noqa: E402

OUT = Path(__file__).with_name("regression_snapshot.npz")

SWEEP = """
name = "snapshot"
base = "{base}"
[design]
method = "lhs"
size = 50
seed = 7
[parameters]
"tail.segments.0.length" = {{ distribution = "uniform", low = 0.15, high = 0.35 }}
"tail.segments.0.mass" = {{ distribution = "uniform", low = 0.7, high = 1.6 }}
"tail.segments.1.mass" = {{ distribution = "uniform", low = 0.3, high = 1.2 }}
"tail.segments.0.density.1" = {{ distribution = "uniform", low = 0.2, high = 1.5 }}
"trajectory.durations" = {{ distribution = "uniform", low = 0.3, high = 3.0 }}
"trajectory.segments.0.beta.1" = {{ distribution = "uniform", low = -8.0, high = 8.0 }}
"trajectory.segments.1.beta.1" = {{ distribution = "uniform", low = -8.0, high = 8.0 }}
"trajectory.segments.1.gamma.1" = {{ distribution = "uniform", low = -4.0, high = 4.0 }}
[derived]
"tail.segments.1.length" = "0.5 - tail.segments.0.length"
"trajectory.samples" = "251"
"""


def sharp_jump() -> tuple[Tail, WaypointTrajectory]:
    """A density jump kept sharp (blend 0) under a fast out-of-plane motion."""
    tail = Tail(
        segments=(
            Segment(length=0.3, mass=1.4, density=(1.0, 0.6)),
            Segment(length=0.2, mass=0.4, density=(0.5, 1.0)),
        ),
        blend=0.0,
    )
    traj = WaypointTrajectory.from_beta(
        durations=[0.4, 0.3], beta=[[0, 7, -5], [0, -9, 4]], gamma=[[0, 3, 1], [0, 2, -6]]
    )
    return tail, traj


def payload() -> tuple[Tail, WaypointTrajectory]:
    """Three segments, a tip payload and a disk at an interior joint, bends past pi."""
    tail = Tail(
        segments=(
            Segment(length=0.2, mass=0.8),
            Segment(length=0.2, mass=0.6, density=(1.0, 0.4)),
            Segment(length=0.1, mass=0.2),
        ),
        bodies=(
            Body(s=0.2, mass=0.05, inertia=(1e-4, 2e-4, 3e-4)),
            Body(s=0.5, mass=0.3, inertia=(4e-4, 4e-4, 8e-4)),
        ),
        radius=0.02,
    )
    traj = WaypointTrajectory.from_curvature_plane(
        durations=[0.7, 0.5],
        curvature=[[0, 18, 6], [0, 12, 20], [0, 30, 10]],
        plane=[[0, 1.0, -0.5], [0.3, 2.0, 3.0], [0, -1.0, 1.5]],
    )
    return tail, traj


def all_cases() -> dict:
    """Every snapshot case: name -> (tail, trajectory)."""
    cases = {name: build() for name, build in CASES.items()}
    cases["sharp_jump"] = sharp_jump()
    cases["payload"] = payload()
    return cases


def arc_lengths(tail: Tail) -> np.ndarray:
    """23 sections: a uniform grid, joints, bodies, and two arbitrary points."""
    length = tail.length
    extra = np.concatenate(
        [tail.joints, [b.s for b in tail.bodies], [0.123456 * length, 0.87654 * length]]
    )
    s = np.unique(np.concatenate([np.linspace(0.0, length, 11), extra]))
    return np.concatenate([s, np.linspace(0.05, 0.95, 23 - s.shape[0]) * length])


def times(traj: WaypointTrajectory, n: int = 161) -> np.ndarray:
    """Uniform samples over the motion, plus a little rest on each side."""
    return np.linspace(-0.05 * traj.duration, 1.05 * traj.duration, n)


def stack(w) -> np.ndarray:
    """gravity force, gravity moment, inertia force, inertia moment along the last axis."""
    return np.concatenate(
        [w.gravity.force, w.gravity.moment, w.inertia.force, w.inertia.moment], -1
    )


def sweep_design():
    """The 50-design sweep of the snapshot."""
    from tailload.sweeps.design import generate_design, parse_sweep

    text = SWEEP.format(base=(ROOT / "examples" / "m4.toml").as_posix())
    return generate_design(parse_sweep(tomllib.loads(text)))


def main() -> int:
    from tailload.cases.tail_case import parse_case
    from tailload.sweeps.metrics import case_metrics

    arrays: dict[str, np.ndarray] = {}
    for name, (tail, traj) in all_cases().items():
        t, s = times(traj), arc_lengths(tail)
        arrays[f"{name}/t"] = t
        arrays[f"{name}/s"] = s
        arrays[f"{name}/base"] = stack(base_loading(tail, traj, t))
        arrays[f"{name}/internal"] = stack(internal_loading(tail, traj, t, s))
    design = sweep_design()
    arrays["sweep/values"] = np.stack(
        [case_metrics(parse_case(design.table(i))).values for i in range(design.n_cases)]
    )
    commit = subprocess.run(
        ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.strip()
    arrays["commit"] = np.array(commit)
    np.savez_compressed(OUT, **arrays)
    print(f"written {OUT.relative_to(ROOT)} from commit {commit}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

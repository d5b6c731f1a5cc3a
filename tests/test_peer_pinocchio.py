"""tailload against a rigid-link chain in Pinocchio (tests/peers/pinocchio_chain.py).

The chain (N links per segment, midpoint orientation, symmetric RX-RY-RX joints,
exact slice inertias, base wrench by RNEA) converges to the continuum tail as the
links shorten. Asserted: the measured order of convergence of the base wrench
towards tailload's answer (log-log slope over N, expected 2), and the
Richardson-extrapolated chain value against tailload. The chain's conventions
are checked first on closed forms (docs/conventions.md, "Curvature").

Memory: Pinocchio's ``Data`` holds ``nv^3`` tensors, so the 3-D chain stays at
N <= 32 per segment (nv about 200); the planar chain (gamma = 0) runs to N = 64.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/peers

from peers.cases import CASES, L, M  # noqa: E402
from peers.pinocchio_chain import build_chain, chain_base_loading  # noqa: E402
from tailload import Body, Segment, Tail, WaypointTrajectory, base_loading  # noqa: E402

G = 9.81
ORDER = (1.8, 2.2)  # midpoint-type discretisation: O(h^2)


def _times(traj, fractions=(0.2, 0.5, 0.8)):
    edges = np.concatenate([[0.0], np.cumsum(traj.durations)])
    inner = [a + (b - a) * np.asarray(fractions) for a, b in zip(edges[:-1], edges[1:])]
    return np.unique(np.concatenate([edges, *inner]))


def _bodies_on_grid():
    """Bodies with inertia at s = 0, 1/8, 1/4 (joint) and 1/2 (tip): link boundaries for even N."""
    bodies = (
        Body(s=0.0, mass=0.05, inertia=(1e-5, 1e-5, 2e-5)),
        Body(s=0.125, mass=0.08, inertia=(2e-4, 3e-4, 4e-4)),
        Body(s=0.25, mass=0.1, inertia=(1e-4, 1e-4, 2e-4)),
        Body(s=0.5, mass=0.2, inertia=(5e-4, 6e-4, 9e-4)),
    )
    tail = Tail(
        segments=(Segment(length=0.25, mass=1.125), Segment(length=0.25, mass=1.125)), bodies=bodies
    )
    return tail, CASES["bodies"]()[1]


def _run(tail, traj, ns, planar):
    """Chain wrenches for every N and tailload's, with the peak magnitudes."""
    t = _times(traj)
    exact = base_loading(tail, traj, t)
    state = traj.evaluate(t)
    chains = {}
    for n in ns:
        fg, mg, fi, mi = chain_base_loading(build_chain(tail, n, planar=planar), *state)
        chains[n] = np.concatenate([fg, mg, fi, mi], axis=1)  # (n_t, 12)
    ref = np.concatenate(
        [exact.gravity.force, exact.gravity.moment, exact.inertia.force, exact.inertia.moment],
        axis=1,
    )
    peak_f = np.linalg.norm(exact.total.force, axis=1).max()
    peak_m = np.linalg.norm(exact.total.moment, axis=1).max()
    scale = np.repeat([peak_f, peak_m, peak_f, peak_m], 3)
    return chains, ref, scale


def _error(value, ref, scale, part=slice(None)):
    """Max deviation relative to the peak force / moment, over times and components."""
    return float(np.max(np.abs(value - ref)[:, part] / scale[part]))


def _slope(ns, errors):
    return -np.polyfit(np.log(ns), np.log(errors), 1)[0]


PARTS = {
    "total": None,
    "gravity moment": slice(3, 6),
    "inertia force": slice(6, 9),
    "inertia moment": slice(9, 12),
}


def _total(x):
    return np.concatenate([x[:, 0:3] + x[:, 6:9], x[:, 3:6] + x[:, 9:12]], axis=1)


def _part_errors(chains, ref, scale, ns):
    out = {}
    for name, part in PARTS.items():
        if part is None:
            tot_scale = np.concatenate([scale[0:3], scale[3:6]])
            out[name] = [_error(_total(chains[n]), _total(ref), tot_scale) for n in ns]
        else:
            out[name] = [_error(chains[n], ref, scale, part) for n in ns]
    return out


def test_chain_static_straight_is_exact():
    """Straight horizontal tail: f = (-M g, 0, 0), m = (0, -M g L/2, 0) for any N (docs/conventions.md)."""
    tail = Tail.uniform(length=L, mass=M, segments=2)
    rest = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0, 0], [0, 0]])
    for planar in (True, False):
        fg, mg, fi, mi = chain_base_loading(
            build_chain(tail, 3, planar=planar), *rest.evaluate([0.0])
        )
        np.testing.assert_allclose(fg[0], [-22.0725, 0, 0], atol=1e-13)
        np.testing.assert_allclose(mg[0], [0, -5.518125, 0], atol=1e-13)
        np.testing.assert_allclose(fi[0], 0.0, atol=1e-13)
        np.testing.assert_allclose(mi[0], 0.0, atol=1e-13)


@pytest.mark.parametrize("plane", [0.0, np.pi / 2, 2.0])
def test_chain_static_arc_quarter_circle(plane):
    """k = pi/2L in any plane: the chain's m_y tends to 8/pi^2 of the straight value, O(h^2)."""
    tail = Tail.uniform(length=L, mass=M, segments=1)
    k = np.pi / (2 * L)
    arc = WaypointTrajectory.from_curvature_plane(durations=[1.0], curvature=[[k, k]], plane=plane)
    expect_my = -M * G * L / 2 * 8 / np.pi**2  # -g int rhoA z ds, same z for every plane
    errs = []
    for n in (8, 16, 32):
        _, mg, _, _ = chain_base_loading(build_chain(tail, n), *arc.evaluate([0.0]))
        errs.append(abs(mg[0, 1] - expect_my) / abs(expect_my))
    assert _slope([8, 16, 32], errs) == pytest.approx(2.0, abs=0.05)


@pytest.mark.parametrize("name", ["M4", "S1", "density_jump"])
def test_planar_chain_converges_at_order_two(name):
    """Planar chain, N = 8, 16, 32, 64: slope in [1.8, 2.2]; Richardson within 1e-8."""
    tail, traj = CASES[name]()
    ns = [8, 16, 32, 64]
    chains, ref, scale = _run(tail, traj, ns, planar=True)
    errors = _part_errors(chains, ref, scale, ns)
    slopes = {part: _slope(ns, e) for part, e in errors.items()}
    print(f"{name}: errors {errors}, slopes {slopes}")
    for part, order in slopes.items():
        assert ORDER[0] <= order <= ORDER[1], f"{part}: order {order:.3f}"
    # the gravitational force is exact at every N (the links carry the exact mass)
    assert max(_error(chains[n], ref, scale, slice(0, 3)) for n in ns) < 1e-13
    n1, n2 = ns[-2], ns[-1]  # error ~ C h^2: eliminate it
    rich = (n2**2 * chains[n2] - n1**2 * chains[n1]) / (n2**2 - n1**2)
    err = _error(rich, ref, scale)
    print(f"{name}: Richardson ({n1}, {n2}) deviation {err:.2e}")
    assert err < 1e-8


@pytest.mark.parametrize("name", ["planes", "fast", "bodies_on_grid"])
def test_3d_chain_converges_at_order_two(name):
    """3-D chain (RX-RY-RX joints), N = 8, 16, 32: slope in [1.8, 2.2]; extrapolated within 1e-6.

    Interior joints contribute O(h^3) each, N of them: O(h^2). Joints where the
    curvature jumps (segment joints, bodies) are single, so they add O(h^3) to the
    global error (visible as a slow approach of the error ratio to 4); the
    extrapolation therefore eliminates both h^2 and h^3.
    """
    tail, traj = _bodies_on_grid() if name == "bodies_on_grid" else CASES[name]()
    ns = [8, 16, 32]
    chains, ref, scale = _run(tail, traj, ns, planar=False)
    errors = _part_errors(chains, ref, scale, ns)
    slopes = {part: _slope(ns, e) for part, e in errors.items()}
    print(f"{name}: errors {errors}, slopes {slopes}")
    for part, order in slopes.items():
        assert ORDER[0] <= order <= ORDER[1], f"{part}: order {order:.3f}"
    use = ns
    design = np.array([[1.0, n**-2.0, n**-3.0] for n in use])
    weights = np.linalg.solve(design.T, [1.0, 0.0, 0.0])
    rich = sum(w * chains[n] for w, n in zip(weights, use))
    err = _error(rich, ref, scale)
    print(f"{name}: extrapolated (h^2, h^3; N = {use}) deviation {err:.2e}")
    assert err < 1e-6


def test_planar_chain_rejects_gamma():
    tail, traj = CASES["planes"]()
    with pytest.raises(ValueError, match="gamma"):
        chain_base_loading(build_chain(tail, 2, planar=True), *traj.evaluate([0.5]))

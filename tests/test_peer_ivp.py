"""tailload against the paper's method: a per-sample tip-to-base IVP solve (tests/peers/ivp.py).

The reference integrates the kinematic identities and the rod balance (paper Eq. 2)
with scipy's DOP853 at rtol 1e-12, written from docs/conventions.md alone (its own density,
kinematics and loads). It is first checked against closed forms, then tailload's
default settings must agree with it within 1e-9 of the peak force and moment
magnitudes, on base and internal loads, both parts of the split.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/peers

from peers.cases import CASES, PI, L, M, table1  # noqa: E402
from peers.cases import bodies as _bodies  # noqa: E402
from peers.cases import fast as _fast  # noqa: E402
from peers.ivp import base_loading_ivp, internal_loading_ivp  # noqa: E402
from tailload import (  # noqa: E402
    Body,
    Segment,
    Tail,
    WaypointTrajectory,
    base_loading,
    internal_loading,
)

G = 9.81
TOL = 1e-9  # the target: within 1e-9 of the exact answer, relative to the peak magnitudes


def _static(tail: Tail, beta, gamma=None) -> WaypointTrajectory:
    beta = np.asarray(beta, float)
    gamma = np.zeros_like(beta) if gamma is None else np.asarray(gamma, float)
    return WaypointTrajectory.from_beta(
        durations=[1.0], beta=np.stack([beta, beta], 1), gamma=np.stack([gamma, gamma], 1)
    )


# -- the reference against closed forms (docs/conventions.md, "Closed forms") ---


def test_reference_static_straighttable1():
    """Static straight horizontal tail: f = (-M g, 0, 0), m = (0, -M g L/2, 0) (docs/conventions.md, Table 1)."""
    ref = base_loading_ivp(table1(), _static(table1(), [0.0, 0.0]), [0.0])
    np.testing.assert_allclose(ref.force[0, 0], [-22.0725, 0, 0], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(ref.moment[0, 0], [0, -5.518125, 0], rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(ref.force_inertia, 0.0)


@pytest.mark.parametrize("length", [0.3, 0.5, 0.7])
def test_reference_quarter_circle_drop(length):
    """Gravity only, k = pi/2L: m_y falls to 8/pi^2 of its straight value (18.94 % drop).

    m_y = -g rhoA int_0^L z ds with z = sin(k s)/k, so int z = (1 - cos(kL))/k^2 = 4 L^2/pi^2
    against L^2/2 straight: ratio 8/pi^2, a drop of 1 - 8/pi^2 (not 1 - 4/pi^2).
    """
    tail = Tail.uniform(length=length, mass=M, segments=1)
    k = PI / (2 * length)
    bent = base_loading_ivp(tail, _static(tail, [k]), [0.0]).moment_gravity[0, 0, 1]
    straight = -M * G * length / 2
    assert 1 - bent / straight == pytest.approx(1 - 8 / PI**2, rel=1e-12)
    assert 1 - 8 / PI**2 == pytest.approx(0.1894, abs=5e-5)


def test_reference_static_tip_body():
    """Straight tail with a tip mass m_b: m_y = -g (M L/2 + m_b L), f_x = -g (M + m_b)."""
    tail = Tail(segments=(Segment(length=L, mass=M),), bodies=(Body(s=L, mass=0.3),))
    ref = base_loading_ivp(tail, _static(tail, [0.0]), [0.0])
    np.testing.assert_allclose(ref.force[0, 0], [-G * (M + 0.3), 0, 0], rtol=1e-13)
    np.testing.assert_allclose(
        ref.moment[0, 0], [0, -G * (M * L / 2 + 0.3 * L), 0], rtol=1e-13, atol=1e-13
    )


def test_reference_linear_density_static():
    """Straight tail, density [a, b]: m_y = -g int rhoA s ds = -g M L (a + 2 b) / (3 (a + b))."""
    a, b = 0.3, 1.7
    tail = Tail(segments=(Segment(length=L, mass=M, density=(a, b)),))
    ref = base_loading_ivp(tail, _static(tail, [0.0]), [0.0])
    assert ref.moment[0, 0, 1] == pytest.approx(-G * M * L * (a + 2 * b) / (3 * (a + b)), rel=1e-13)


# -- tailload against the reference ----------------------------------------------------


def _times(traj: WaypointTrajectory, fractions=(0.17, 0.5, 0.81)) -> np.ndarray:
    """Span boundaries plus points inside every span (not only the rest states)."""
    edges = np.concatenate([[0.0], np.cumsum(traj.durations)])
    inner = [a + (b - a) * np.asarray(fractions) for a, b in zip(edges[:-1], edges[1:])]
    return np.unique(np.concatenate([edges, *inner]))


def _deviation(ours, ref_force, ref_moment, peak_f, peak_m) -> float:
    return max(
        np.abs(ours.force - ref_force).max() / peak_f,
        np.abs(ours.moment - ref_moment).max() / peak_m,
    )


def deviation_base(tail, traj, t) -> dict[str, float]:
    """Max deviation of tailload's base loading from the IVP, per part, relative to the peaks."""
    ours = base_loading(tail, traj, t)
    ref = base_loading_ivp(tail, traj, t)
    peak_f = np.linalg.norm(ref.force[:, 0], axis=-1).max()
    peak_m = np.linalg.norm(ref.moment[:, 0], axis=-1).max()
    return {
        "total": _deviation(ours.total, ref.force[:, 0], ref.moment[:, 0], peak_f, peak_m),
        "gravity": _deviation(
            ours.gravity, ref.force_gravity[:, 0], ref.moment_gravity[:, 0], peak_f, peak_m
        ),
        "inertia": _deviation(
            ours.inertia, ref.force_inertia[:, 0], ref.moment_inertia[:, 0], peak_f, peak_m
        ),
    }


@pytest.mark.parametrize("name", list(CASES))
def test_base_loading_matches_ivp(name):
    tail, traj = CASES[name]()
    t = _times(traj)
    dev = deviation_base(tail, traj, t)
    print(f"{name}: max deviation / peak = {dev}")
    for part, value in dev.items():
        assert value < TOL, f"{name} {part}: {value:.3e}"


def test_fast_case_is_inertia_dominated():
    """The fast case does test the inertial terms: peak inertial force above 5x gravity's."""
    tail, traj = _fast()
    ref = base_loading_ivp(tail, traj, _times(traj))
    assert np.abs(ref.force_inertia).max() > 5 * np.abs(ref.force_gravity).max()


def test_rotary_inertia_is_exercised():
    """The thick-core case's rotary terms (rhoJ) move the base moment far above 1e-9 of peak."""
    tail, traj = CASES["thick_core"]()
    t = _times(traj)
    thick = base_loading_ivp(tail, traj, t)
    thin = base_loading_ivp(Tail(segments=tail.segments, radius=0.0), traj, t)
    peak_m = np.linalg.norm(thick.moment[:, 0], axis=-1).max()
    assert np.abs(thick.moment - thin.moment).max() / peak_m > 1e-3


@pytest.mark.parametrize("name", ["bodies", "three_linear", "planes"])
def test_internal_loading_matches_ivp(name):
    """n(s), m(s) at joints, blend edges, and just before, at and after every body."""
    tail, traj = CASES[name]()
    joints = np.cumsum([seg.length for seg in tail.segments])
    s = [
        0.0,
        0.05,
        0.49 * tail.length,
        *joints[:-1],
        *(joints[:-1] - tail.blend),
        *(joints[:-1] + 0.5 * tail.blend),
        tail.length,
    ]
    for body in tail.bodies:
        s += [body.s, max(body.s - 1e-3, 0.0), min(body.s + 1e-3, tail.length)]
    s = np.unique(np.clip(s, 0.0, tail.length))
    t = _times(traj, (0.3, 0.7))
    ours = internal_loading(tail, traj, t, s)
    ref = internal_loading_ivp(tail, traj, t, s)
    peak_f = np.linalg.norm(ref.force[:, 0], axis=-1).max()
    peak_m = np.linalg.norm(ref.moment[:, 0], axis=-1).max()
    pairs = [
        (ours.gravity, ref.force_gravity, ref.moment_gravity),
        (ours.inertia, ref.force_inertia, ref.moment_inertia),
    ]
    dev = max(_deviation(w, f, m, peak_f, peak_m) for w, f, m in pairs)
    print(f"{name}: internal max deviation / peak base = {dev:.3e}")
    assert dev < TOL


def test_internal_loading_jumps_across_bodies():
    """The reference's n jumps by -m_b (p_tt + g x) at a body; tailload jumps the same."""
    tail, traj = _bodies()
    t = _times(traj, (0.3, 0.7))
    eps = 1e-9
    s = np.array([0.1 - eps, 0.1, 0.1 + eps, 0.25 - eps, 0.25, 0.25 + eps])
    ours = internal_loading(tail, traj, t, s).total
    ref = internal_loading_ivp(tail, traj, t, s)
    # the body at s is on the proximal side: value at s equals the value just before it
    np.testing.assert_allclose(ref.force[:, 1], ref.force[:, 0], atol=1e-6)
    jump_ours = ours.force[:, 1] - ours.force[:, 2]
    jump_ref = ref.force[:, 1] - ref.force[:, 2]
    assert np.linalg.norm(jump_ref, axis=-1).min() > 0.01  # a real jump [N] at every sample
    np.testing.assert_allclose(jump_ours, jump_ref, atol=1e-9 * np.abs(ref.force).max())

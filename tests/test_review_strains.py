"""Review of the strains' relaxed, warm-started fixed point (``rod_kernels.strains``).

The relaxation adds the same terms to both sides of the constitutive equations and the
warm start only changes where the iteration begins: the strains must solve the original
equations, and one shooting segment must not depend on what an earlier segment did
(multiple shooting: segment ``k`` starts from its own unknowns only).
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tailload.actuated import rod_kernels
from tailload.actuated.rod import RodModel
from tailload.cases.actuated_case import load_actuated_case

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "actuated_m1.toml"


def _residual(s, nb, mb, kse, kbt, active, rpos, tau):
    """Largest scaled residual of ``K_se (v - e3) + sum tau t = nb``, ``K_bt u + sum r x tau t = mb``."""
    v, u = np.array(s[:3]), np.array(s[3:])
    rv = kse * (v - [0.0, 0.0, 1.0]) - nb
    ru = kbt * u - mb
    scale_v = np.abs(nb) + kse * np.abs(v)
    scale_u = np.abs(mb) + kbt * np.abs(u)
    for k in np.flatnonzero(active):
        r = np.array([rpos[k, 0], rpos[k, 1], 0.0])
        q = v + np.cross(u, r)
        t = tau[k] * q / np.linalg.norm(q)
        rv += t
        ru += np.cross(r, t)
        scale_v += abs(tau[k])
        scale_u += abs(tau[k]) * np.linalg.norm(r)
    return max(np.max(np.abs(rv) / scale_v), np.max(np.abs(ru) / scale_u))


@pytest.mark.parametrize("seed", range(40))
def test_warm_and_cold_strains_solve_the_constitutive_law(seed):
    # a steel core (2 mm) with 1-5 actuators pulling or pushing up to 2 kN, some inactive
    # at the previous point: cold, warm (from a nearby previous point) and after a
    # different previous point the strains solve the original equations
    rng = np.random.default_rng(seed)
    n_a = int(rng.integers(1, 6))
    area, inertia = np.pi * 0.002**2, np.pi * 0.002**4 / 4
    kse1 = np.array([76.9e9 * area, 76.9e9 * area, 200e9 * area])
    kbt1 = np.array([200e9 * inertia, 200e9 * inertia, 2 * 76.9e9 * inertia])
    kse, kbt = np.tile(kse1, (2, 1)), np.tile(kbt1, (2, 1))
    zeros = np.zeros((2, 3))
    hist_e = np.zeros((5, 2, 3))
    ang = rng.uniform(0.0, 2.0 * np.pi, n_a)
    rad = rng.uniform(0.005, 0.015, n_a)
    rpos = np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
    tau = rng.uniform(-1.0, 1.0, n_a) * 10 ** rng.uniform(0.0, 3.3, n_a)
    active = rng.random((2, n_a)) < 0.85
    nb = rng.normal(size=3) * 30.0
    mb = rng.normal(size=3) * 1.0
    nwork = rod_kernels.scratch(n_a)[12]

    def call(e, nb_, mb_):
        return rod_kernels.strains(
            *nb_, *mb_, e, 0.0, hist_e, kse, kbt, zeros, zeros, active, rpos, tau, nwork
        )

    cold = call(1, nb, mb)
    call(0, nb * 1.01, mb * 0.99)
    warm = call(1, nb, mb)
    call(0, -3.0 * nb, 2.0 * mb)
    far = call(1, nb, mb)
    for s in (cold, warm, far):
        assert np.all(np.isfinite(s))
        assert _residual(s, nb, mb, kse1, kbt1, active[1], rpos, tau) < 1e-12
        assert np.abs(np.array(s) - cold).max() <= 1e-12 * np.abs(cold).max()


@pytest.fixture(scope="module")
def segmented():
    # the example's tail under its tendons, shot in three segments from its statics
    actuated = load_actuated_case(EXAMPLE)
    rod = RodModel(
        tail=actuated.case.tail,
        material=actuated.material,
        actuation=actuated.actuation,
        nodes=31,
    )
    n_a = rod.n_actuators
    tau = np.full(n_a, 300.0)
    tau[0] = 1500.0
    state = rod.statics(forces=tau).state
    _cable, ends, k_len, scales, _scale_x = rod._solver_data()
    f_scale, length = scales
    n_steps = rod._grid["step_h"].size
    starts = np.array([0, n_steps // 3, 2 * n_steps // 3, n_steps], dtype=np.int64)
    node = rod._grid["step_node"]
    xs = [state.base_force / f_scale, state.base_moment / (f_scale * length)]
    for k in (1, 2):
        j = node[starts[k]]
        xs += [
            state.position[j] / length,
            Rotation.from_matrix(state.rotation[j]).as_rotvec(),
            state.internal_force[j] / f_scale,
            state.internal_moment[j] / (f_scale * length),
            np.zeros(3),
        ]
    xs = np.concatenate(xs)
    grid = rod._kernel_grid()
    work = rod._work()
    hist_e = np.zeros((5, 4 * n_steps, 3))
    hist_n = np.zeros((3, rod.s.size, 3))
    ref_rot = np.tile(np.eye(3), (3, 1, 1))
    args = (tau, tau, np.zeros(n_a, bool), k_len, ends, rod._compliance(), scales, 0.0)
    rest = (float(rod.tail.gravity), hist_e, hist_n, grid, work)

    def residual(x):
        out = np.empty(x.size)
        rod_kernels.shoot_residual(x, *args, *rest, out, starts, ref_rot)
        return out

    return residual, xs


@pytest.mark.parametrize("change", [1e-9, 1e-3])
def test_a_segment_does_not_depend_on_the_segments_before_it(segmented, change):
    # multiple shooting: changing the first segment's unknowns (the base wrench) moves
    # the gap at the first interior node only; the second segment's end (the gap at the
    # second interior node) and the tip wrench are those of the same unknowns, bit for bit
    residual, xs = segmented
    r0 = residual(xs)
    assert np.abs(r0).max() < 1e-9  # the statics, shot in segments
    x = xs.copy()
    x[0] += change
    x[4] += change
    r = residual(x)
    assert np.abs(r[6:21] - r0[6:21]).max() > 0.1 * change
    np.testing.assert_array_equal(r[21:36], r0[21:36])  # end of segment 1
    np.testing.assert_array_equal(r[:6], r0[:6])  # tip: end of segment 2


@pytest.mark.parametrize("coupling", [-0.9, 3.0])
def test_the_newton_fallback_still_runs_and_solves(coupling):
    # the relaxation made the fixed point converge on test_rod_statics' strong coupling
    # (0.8 G J): Newton's fallback runs here, rods pushing near torsional buckling
    # (sum tau r^2 = -0.9 G J) or cables pulling at 3 G J; it leaves no warm start
    area, inertia = np.pi * 0.002**2, np.pi * 0.002**4 / 4
    kse1 = np.array([76.9e9 * area, 76.9e9 * area, 200e9 * area])
    kbt1 = np.array([200e9 * inertia, 200e9 * inertia, 2 * 76.9e9 * inertia])
    kse, kbt = np.tile(kse1, (2, 1)), np.tile(kbt1, (2, 1))
    zeros, hist_e = np.zeros((2, 3)), np.zeros((5, 2, 3))
    ang = 0.4 + np.arange(4) * np.pi / 2
    rpos = 0.008 * np.column_stack([np.cos(ang), np.sin(ang)])
    active = np.ones((2, 4), bool)
    tau = np.array([1.0, 0.6, 0.2, 0.2]) * coupling * kbt1[2] / (0.008**2 * 2.0)
    nb, mb = np.array([0.0, 20.0, 0.0]), np.array([0.0, 0.3, 0.05])
    nwork = rod_kernels.scratch(4)[12]
    s = rod_kernels.strains(
        *nb, *mb, 1, 0.0, hist_e, kse, kbt, zeros, zeros, active, rpos, tau, nwork
    )
    assert nwork[5][16] == -1.0  # not converged by the fixed point: Newton's
    assert _residual(s, nb, mb, kse1, kbt1, active[1], rpos, tau) < 1e-12

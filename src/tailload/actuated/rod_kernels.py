"""Compiled arc-length integration of the forward rod model: one shot, base to tip.

The pieces of :mod:`tailload.actuated.rod`'s shooting method, each a small function
compiled with numba when it is installed (plain Python otherwise, or when the
environment variable ``TAILLOAD_NO_NUMBA`` is set). numba is imported only when a
compiled kernel is first needed (:func:`compile_kernels`), and not at all when the
kernels were built ahead of time (``tailload compile``, :mod:`tailload.native.ahead`):

- :func:`rotate_exp`: ``R expm(hat(a))`` (Rodrigues);
- :func:`dexp_inverse`: the inverse right Jacobian of SO(3), ``J_r(a)^-1 x``;
- :func:`strains`: the constitutive law, ``(n, m) -> (v, u)`` with the actuators' pulls;
- :func:`rhs`: the rod's derivatives at one evaluation point;
- :func:`body_jump`: the load of a rigid body crossed at a node;
- :func:`rk_step`: one step (one interval, or two with the middle node as the middle
  stage) by the fourth-order Runge-Kutta-Munthe-Kaas method (RK4 on ``p``, ``n``,
  ``m``, ``w`` and the actuator lengths; RK4 in the Lie algebra for the rotation,
  ``R(s + H) = R(s) expm(hat(theta))``);
- :func:`shoot`: the whole rod from a base wrench, storing every node and
  evaluation point, leaving the tip wrench;
- :func:`shoot_residual`: the scaled residual of the shooting unknowns.

Arrays shared by these functions (the ``grid`` tuple): step lengths ``H``
(n_steps,), and at the ``4 n_steps`` evaluation points (the four stages of every
step: its start, its middle twice, its end) ``rho_a`` (n_e,), ``rho_j``, ``kse``,
``kbt``, ``bse``, ``bbt`` (n_e, 3), ``active`` (n_e, n_a); the actuator routing
``rpos`` (n_a, 2); node bodies ``mass_n`` (n_nodes,), ``inertia_n`` (n_nodes, 3);
the steps' first nodes and the last node ``step_node`` (n_steps + 1,).
The ``work`` tuple holds what one shot writes: node ``p``, ``R``, ``n``, ``m``,
``w``, the evaluation points' ``(p, p_t, u, v, w)`` (5, n_e, 3), the actuator path
lengths (n_a,) and the tip wrench (6,).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

F = TypeVar("F", bound=Callable[..., Any])

#: Evaluation points (Runge-Kutta stages) per interval.
STAGES = 4


#: Every kernel function of this module and of :mod:`tailload.actuated.rod_stepping`
#: with whether numba inlines it into its callers, in the order they are defined.
_KERNELS: list[tuple[Callable[..., Any], bool | str]] = []

_STATE = {"compiled": False}

#: numba's (internal) option compiling a function without reference counting of its
#: arrays: for :func:`jit_borrowing`.
_NO_REFERENCE_COUNTING: dict[str, Any] = {"_nrt": False}


def jit(f: F) -> F:
    """Mark a kernel function: compiled by numba (``njit``, cached on disk) when first needed.

    Until then (and with ``TAILLOAD_NO_NUMBA`` set, or without numba) it is plain Python;
    importing this module does not import numba.
    """
    _KERNELS.append((f, False))
    return f


def jit_inline(f: F) -> F:
    """:func:`jit` for the small functions called at every evaluation point: numba inlines
    them into their callers (no call overhead, no reference counting of their arrays)."""
    _KERNELS.append((f, True))
    return f


def jit_borrowing(f: F) -> F:
    """:func:`jit` for a kernel that only reads and writes arrays its caller owns.

    numba compiles it without reference counting (every array it touches lives in its
    caller for the whole call), so it must allocate nothing: numba refuses to compile
    an allocation written in it or in a function inlined into it, but not one made by a
    separately compiled function it calls, which would leak. Every function it calls is
    therefore inlined (:func:`jit_inline`).
    """
    _KERNELS.append((f, "borrowing"))
    return f


def compile_kernels() -> bool:
    """Replace every kernel function by numba's dispatcher, in the modules that define them.

    Done once per process, on the first call that needs a compiled kernel (numba then
    compiles, or loads from its cache, each one when it is first called): the kernels of
    this module and of :mod:`tailload.actuated.rod_stepping`, wherever their modules'
    globals name them. Callers therefore look kernels up on the module at call time.
    Returns whether the kernels are compiled (False with ``TAILLOAD_NO_NUMBA`` set or
    without numba).
    """
    if _STATE["compiled"]:
        return True
    if os.environ.get("TAILLOAD_NO_NUMBA"):
        return False
    try:
        import numba
    except ImportError:  # pragma: no cover - numba is optional
        return False
    kinds = {
        False: numba.njit(cache=True),
        True: numba.njit(cache=True, inline="always"),
        "borrowing": numba.njit(cache=True, **_NO_REFERENCE_COUNTING),
    }
    swap = {id(f): kinds[kind](f) for f, kind in _KERNELS}
    namespaces = {id(f.__globals__): f.__globals__ for f, _ in _KERNELS}
    for namespace in namespaces.values():
        for attr, value in list(namespace.items()):
            if callable(value) and id(value) in swap:
                namespace[attr] = swap[id(value)]
    _STATE["compiled"] = True
    return True


@jit_inline
def rotate_exp(rot, ax, ay, az, out):  # pragma: no cover - jitted
    """``out = rot @ expm(hat(a))`` (Rodrigues; series near zero angle)."""
    th2 = ax * ax + ay * ay + az * az
    if th2 < 0.04:  # Taylor series, truncation below 1e-18 (an interval's usual turn)
        a = 1.0 + th2 * (
            -1 / 6
            + th2 * (1 / 120 + th2 * (-1 / 5040 + th2 * (1 / 362880 + th2 * (-1 / 39916800))))
        )
        b = 0.5 + th2 * (
            -1 / 24
            + th2 * (1 / 720 + th2 * (-1 / 40320 + th2 * (1 / 3628800 + th2 * (-1 / 479001600))))
        )
    else:
        th = math.sqrt(th2)
        a = math.sin(th) / th
        b = (1.0 - math.cos(th)) / th2
    # E = I + a H + b H^2, H = hat(ax, ay, az)
    e00 = 1.0 + b * (-ay * ay - az * az)
    e11 = 1.0 + b * (-ax * ax - az * az)
    e22 = 1.0 + b * (-ax * ax - ay * ay)
    e01 = -a * az + b * ax * ay
    e10 = a * az + b * ax * ay
    e02 = a * ay + b * ax * az
    e20 = -a * ay + b * ax * az
    e12 = -a * ax + b * ay * az
    e21 = a * ax + b * ay * az
    for i in range(3):
        r0, r1, r2 = rot[i, 0], rot[i, 1], rot[i, 2]
        out[i, 0] = r0 * e00 + r1 * e10 + r2 * e20
        out[i, 1] = r0 * e01 + r1 * e11 + r2 * e21
        out[i, 2] = r0 * e02 + r1 * e12 + r2 * e22


@jit_inline
def dexp_inverse(a, x, out):  # pragma: no cover - jitted
    """``out = J_r(a)^-1 x``, the rate of ``a`` for ``d/ds (R0 expm(hat(a))) = R hat(x)``.

    ``J_r^-1 = I + hat(a) / 2 + (1 / th^2 - (1 + cos th) / (2 th sin th)) hat(a)^2``
    (Chirikjian, Stochastic Models, Information Theory, and Lie Groups, vol. 2, 2012,
    Sec. 10.6), with its Taylor series for ``th < 0.2`` (coefficients ``B_2k`` of the
    Bernoulli numbers); ``th = |a| < pi`` here (an interval turns the section by far less).
    """
    th2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
    if th2 < 0.04:  # Taylor series, truncation below 1e-17
        c = 1 / 12 + th2 * (1 / 720 + th2 * (1 / 30240 + th2 * (1 / 1209600 + th2 / 47900160)))
    else:
        th = math.sqrt(th2)
        c = 1.0 / th2 - (1.0 + math.cos(th)) / (2.0 * th * math.sin(th))
    # a x x and a x (a x x)
    b0 = a[1] * x[2] - a[2] * x[1]
    b1 = a[2] * x[0] - a[0] * x[2]
    b2 = a[0] * x[1] - a[1] * x[0]
    d0 = a[1] * b2 - a[2] * b1
    d1 = a[2] * b0 - a[0] * b2
    d2 = a[0] * b1 - a[1] * b0
    out[0] = x[0] + 0.5 * b0 + c * d0
    out[1] = x[1] + 0.5 * b1 + c * d1
    out[2] = x[2] + 0.5 * b2 + c * d2


@jit_inline
def solve_small(a, b, x):  # pragma: no cover - jitted
    """``x = -a^-1 b`` by Gaussian elimination with partial pivoting (a, b overwritten).

    A singular ``a`` (a column without a non-zero pivot) gives ``x`` all nan, which the
    callers' residual checks treat as a failed step, instead of a division by zero.
    """
    n = b.shape[0]
    for col in range(n):
        piv = col
        big = abs(a[col, col])
        for row in range(col + 1, n):
            if abs(a[row, col]) > big:
                big = abs(a[row, col])
                piv = row
        if not big > 0.0:  # zero (or nan) column: singular
            for k in range(n):
                x[k] = math.nan
            return
        if piv != col:
            for k in range(n):
                a[col, k], a[piv, k] = a[piv, k], a[col, k]
            b[col], b[piv] = b[piv], b[col]
        inv = 1.0 / a[col, col]
        for row in range(col + 1, n):
            f = a[row, col] * inv
            if f != 0.0:
                for k in range(col, n):
                    a[row, k] -= f * a[col, k]
                b[row] -= f * b[col]
    for row in range(n - 1, -1, -1):
        acc = b[row]
        for k in range(row + 1, n):
            acc -= a[row, k] * x[k]
        x[row] = acc / a[row, row]
    for row in range(n):
        x[row] = -x[row]


@jit_inline
def relaxation_floor(sf, sr, dv0, dv1, du2):  # pragma: no cover - jitted
    """The relaxations ``(sf, sr)`` of :func:`strains` kept above minus half the stiffness
    of their rows (``dv0``, ``dv1`` shear [N], ``du2`` torsion [N m^2]): pushing rods make
    them negative, and the denominators ``d + s`` must stay away from zero."""
    if sf < -0.5 * min(dv0, dv1):
        sf = -0.5 * min(dv0, dv1)
    if sr < -0.5 * du2:
        sr = -0.5 * du2
    return sf, sr


@jit_inline
def strains(
    nb0, nb1, nb2, mb0, mb1, mb2, e, c0, hist_e, kse, kbt, bse, bbt, active, rpos, tau, nwork
):  # pragma: no cover
    """Strains ``(v, u)`` (body frame, six floats) of the body-frame total wrench ``(nb, mb)``.

    ``(K_se + c0 B_se) v + sum_k tau_k t_k = nb + K_se e3 - B_se v^h`` and
    ``(K_bt + c0 B_bt) u + sum_k r_k x tau_k t_k = mb - B_bt u^h`` (``t_k`` the unit
    tangent of actuator ``k``, of ``q_k = v + u x r_k``), solved by a fixed-point
    iteration on the tangents, Newton's method on ``(v, u)`` where that does not
    converge in 30 iterations (its work arrays ``nwork``: :func:`scratch`).

    The iteration is relaxed by the part of the tangents' Jacobian that does not vanish
    with the tangents' tilt: with ``f_k = tau_k / |q_k|``, the shear rows ``v_0``,
    ``v_1`` add ``S = sum_k f_k`` times the change of their unknown to both sides, the
    torsion row ``u_2`` ``sum_k f_k |r_k|^2`` times its change plus the coupling to the
    new shears, ``sum_k f_k (r_ky dv_0 - r_kx dv_1)`` (the two sums kept above minus
    half the stiffness of their rows: rods pushing near torsional buckling). This
    leaves the solution unchanged and turns the slow contraction of shear and torsion
    (about 0.1 per iteration with cables of 2 kN) into a fast one. It stops when the
    step is below ``1e-15 (1 + |v|_1 + |u|_1)`` (``v`` dimensionless, ``u`` in 1/m).
    It starts, when the previous evaluation point of the shooting segment had the same
    actuators active, from the previous point's tendon loads and relaxation (kept in
    ``nwork[5]``): one relaxed update from its strains, the tangents varying slowly
    along the rod; from the tendon-free strains otherwise.
    """
    dv0 = kse[e, 0] + c0 * bse[e, 0]
    dv1 = kse[e, 1] + c0 * bse[e, 1]
    dv2 = kse[e, 2] + c0 * bse[e, 2]
    du0 = kbt[e, 0] + c0 * bbt[e, 0]
    du1 = kbt[e, 1] + c0 * bbt[e, 1]
    du2 = kbt[e, 2] + c0 * bbt[e, 2]
    cv0 = nb0 - bse[e, 0] * hist_e[3, e, 0]
    cv1 = nb1 - bse[e, 1] * hist_e[3, e, 1]
    cv2 = nb2 + kse[e, 2] - bse[e, 2] * hist_e[3, e, 2]
    cu0 = mb0 - bbt[e, 0] * hist_e[2, e, 0]
    cu1 = mb1 - bbt[e, 1] * hist_e[2, e, 1]
    cu2 = mb2 - bbt[e, 2] * hist_e[2, e, 2]
    n_act = tau.shape[0]
    last = nwork[5]
    warm = e > 0 and last[16] == e - 1  # last[16]: the point it holds, -1 for none
    any_active = False
    for k in range(n_act):
        if active[e, k] and tau[k] != 0.0:
            any_active = True
        if warm and active[e, k] != active[e - 1, k]:
            warm = False
    last[16] = -1.0  # set again below once the fixed point converges
    if warm and any_active:
        # the previous point's tendon loads (and relaxation) at its strains
        sx, sy = last[7], last[8]
        # against this point's stiffness too (it may differ from the last point's)
        sf, sr = relaxation_floor(last[6], last[9], dv0, dv1, du2)
        v0 = (cv0 - last[0] + sf * last[10]) / (dv0 + sf)
        v1 = (cv1 - last[1] + sf * last[11]) / (dv1 + sf)
        v2 = (cv2 - last[2]) / dv2
        u0 = (cu0 - last[3]) / du0
        u1 = (cu1 - last[4]) / du1
        u2 = (cu2 - last[5] + sr * last[15] + sy * (v0 - last[10]) - sx * (v1 - last[11])) / (
            du2 + sr
        )
    else:
        v0, v1, v2 = cv0 / dv0, cv1 / dv1, cv2 / dv2
        u0, u1, u2 = cu0 / du0, cu1 / du1, cu2 / du2
    converged = not any_active
    if any_active:
        # relaxed fixed point on the tangents (fast when the tendons' tilt is small) ...
        for _ in range(30):
            tn0 = 0.0
            tn1 = 0.0
            tn2 = 0.0
            tm0 = 0.0
            tm1 = 0.0
            tm2 = 0.0
            sf = 0.0  # sum f_k, sum f_k r_k and sum f_k |r_k|^2: the relaxation
            sx = 0.0
            sy = 0.0
            sr = 0.0
            for k in range(n_act):
                if not active[e, k]:
                    continue
                rx, ry = rpos[k, 0], rpos[k, 1]
                q0 = v0 - u2 * ry  # q = v + u x r, r = (rx, ry, 0)
                q1 = v1 + u2 * rx
                q2 = v2 + u0 * ry - u1 * rx
                f = tau[k] / math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
                t0, t1, t2 = f * q0, f * q1, f * q2
                tn0 += t0
                tn1 += t1
                tn2 += t2
                tm0 += ry * t2  # r x t
                tm1 += -rx * t2
                tm2 += rx * t1 - ry * t0
                sf += f
                sx += f * rx
                sy += f * ry
                sr += f * (rx * rx + ry * ry)
            sf, sr = relaxation_floor(sf, sr, dv0, dv1, du2)
            nv0 = (cv0 - tn0 + sf * v0) / (dv0 + sf)
            nv1 = (cv1 - tn1 + sf * v1) / (dv1 + sf)
            nv2 = (cv2 - tn2) / dv2
            nu0 = (cu0 - tm0) / du0
            nu1 = (cu1 - tm1) / du1
            nu2 = (cu2 - tm2 + sr * u2 + sy * (nv0 - v0) - sx * (nv1 - v1)) / (du2 + sr)
            step = (
                abs(nv0 - v0)
                + abs(nv1 - v1)
                + abs(nv2 - v2)
                + abs(nu0 - u0)
                + abs(nu1 - u1)
                + abs(nu2 - u2)
            )
            size = abs(nv0) + abs(nv1) + abs(nv2) + abs(nu0) + abs(nu1) + abs(nu2)
            v0, v1, v2, u0, u1, u2 = nv0, nv1, nv2, nu0, nu1, nu2
            if step <= 1e-15 * (1.0 + size):
                converged = True
                last[0], last[1], last[2] = tn0, tn1, tn2
                last[3], last[4], last[5] = tm0, tm1, tm2
                last[6], last[7], last[8], last[9] = sf, sx, sy, sr
                last[10], last[11], last[12] = v0, v1, v2
                last[13], last[14], last[15] = u0, u1, u2
                last[16] = e
                break
    if not converged:
        # ... and Newton on (v, u): (K + c0 B) v - c_v + T_n(v, u) = 0, same for u with T_m;
        # d t_k / d q = (I - t t^T) / |q|, d q / d(v, u) = [I, -hat(r)]
        jm, rv, bq, pm, dz, _last = nwork
        for a in range(3):
            for b in range(6):
                bq[a, b] = 0.0
        for _ in range(50):
            rv[0] = dv0 * v0 - cv0
            rv[1] = dv1 * v1 - cv1
            rv[2] = dv2 * v2 - cv2
            rv[3] = du0 * u0 - cu0
            rv[4] = du1 * u1 - cu1
            rv[5] = du2 * u2 - cu2
            for a in range(6):
                for b in range(6):
                    jm[a, b] = 0.0
            jm[0, 0], jm[1, 1], jm[2, 2] = dv0, dv1, dv2
            jm[3, 3], jm[4, 4], jm[5, 5] = du0, du1, du2
            for k in range(n_act):
                if not active[e, k]:
                    continue
                rx, ry = rpos[k, 0], rpos[k, 1]
                q0 = v0 - u2 * ry
                q1 = v1 + u2 * rx
                q2 = v2 + u0 * ry - u1 * rx
                qn = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
                t0, t1, t2 = q0 / qn, q1 / qn, q2 / qn
                f = tau[k]
                rv[0] += f * t0
                rv[1] += f * t1
                rv[2] += f * t2
                rv[3] += f * ry * t2  # r x t
                rv[4] += -f * rx * t2
                rv[5] += f * (rx * t1 - ry * t0)
                c = f / qn
                pm[0, 0] = c * (1.0 - t0 * t0)
                pm[1, 1] = c * (1.0 - t1 * t1)
                pm[2, 2] = c * (1.0 - t2 * t2)
                pm[0, 1] = pm[1, 0] = -c * t0 * t1
                pm[0, 2] = pm[2, 0] = -c * t0 * t2
                pm[1, 2] = pm[2, 1] = -c * t1 * t2
                # B = [I, -hat(r)], -hat(r) = [[0, 0, -ry], [0, 0, rx], [ry, -rx, 0]]
                bq[0, 0], bq[1, 1], bq[2, 2] = 1.0, 1.0, 1.0
                bq[0, 5] = -ry
                bq[1, 5] = rx
                bq[2, 3] = ry
                bq[2, 4] = -rx
                for b in range(6):
                    g0 = pm[0, 0] * bq[0, b] + pm[0, 1] * bq[1, b] + pm[0, 2] * bq[2, b]
                    g1 = pm[1, 0] * bq[0, b] + pm[1, 1] * bq[1, b] + pm[1, 2] * bq[2, b]
                    g2 = pm[2, 0] * bq[0, b] + pm[2, 1] * bq[1, b] + pm[2, 2] * bq[2, b]
                    jm[0, b] += g0
                    jm[1, b] += g1
                    jm[2, b] += g2
                    jm[3, b] += ry * g2  # hat(r) (P B)
                    jm[4, b] += -rx * g2
                    jm[5, b] += rx * g1 - ry * g0
            solve_small(jm, rv, dz)  # dz = -jm^-1 rv
            v0 += dz[0]
            v1 += dz[1]
            v2 += dz[2]
            u0 += dz[3]
            u1 += dz[4]
            u2 += dz[5]
            size = abs(v0) + abs(v1) + abs(v2) + abs(u0) + abs(u1) + abs(u2)
            step = abs(dz[0]) + abs(dz[1]) + abs(dz[2]) + abs(dz[3]) + abs(dz[4]) + abs(dz[5])
            if step <= 1e-14 * (1.0 + size):
                break
    return v0, v1, v2, u0, u1, u2


@jit_inline
def rhs(y, rot, e, c0, g, hist_e, grid, tau, dy, uvt, d_len, nwork):  # pragma: no cover
    """Derivatives of ``y = (p, n, m, w)`` (12,) at evaluation point ``e``: ``dy`` (12,).

    Also ``uvt = (u, v, p_t)`` (9,): the strains (body frame) and the velocity (base
    frame); and the actuators' path-length rates ``d_len``.
    """
    _h, rho_a, rho_j, kse, kbt, bse, bbt, active, rpos, _mass_n, _inertia_n, _nodes = grid
    n0, n1, n2, m0, m1, m2 = y[3], y[4], y[5], y[6], y[7], y[8]
    nb0 = rot[0, 0] * n0 + rot[1, 0] * n1 + rot[2, 0] * n2
    nb1 = rot[0, 1] * n0 + rot[1, 1] * n1 + rot[2, 1] * n2
    nb2 = rot[0, 2] * n0 + rot[1, 2] * n1 + rot[2, 2] * n2
    mb0 = rot[0, 0] * m0 + rot[1, 0] * m1 + rot[2, 0] * m2
    mb1 = rot[0, 1] * m0 + rot[1, 1] * m1 + rot[2, 1] * m2
    mb2 = rot[0, 2] * m0 + rot[1, 2] * m1 + rot[2, 2] * m2
    v0, v1, v2, u0, u1, u2 = strains(
        nb0, nb1, nb2, mb0, mb1, mb2, e, c0, hist_e, kse, kbt, bse, bbt, active, rpos, tau, nwork
    )
    uvt[0], uvt[1], uvt[2] = u0, u1, u2
    uvt[3], uvt[4], uvt[5] = v0, v1, v2
    # p_s = R v
    ps0 = rot[0, 0] * v0 + rot[0, 1] * v1 + rot[0, 2] * v2
    ps1 = rot[1, 0] * v0 + rot[1, 1] * v1 + rot[1, 2] * v2
    ps2 = rot[2, 0] * v0 + rot[2, 1] * v1 + rot[2, 2] * v2
    dy[0], dy[1], dy[2] = ps0, ps1, ps2
    # p_t, p_tt (base frame): n_s = rhoA (p_tt + g x)
    pt0 = c0 * y[0] + hist_e[0, e, 0]
    pt1 = c0 * y[1] + hist_e[0, e, 1]
    pt2 = c0 * y[2] + hist_e[0, e, 2]
    uvt[6], uvt[7], uvt[8] = pt0, pt1, pt2
    ra = rho_a[e]
    dy[3] = ra * (c0 * pt0 + hist_e[1, e, 0] + g)
    dy[4] = ra * (c0 * pt1 + hist_e[1, e, 1])
    dy[5] = ra * (c0 * pt2 + hist_e[1, e, 2])
    # m_s = R (rhoJ w_t + w x rhoJ w) - p_s x n
    w0, w1, w2 = y[9], y[10], y[11]
    wt0 = c0 * w0 + hist_e[4, e, 0]
    wt1 = c0 * w1 + hist_e[4, e, 1]
    wt2 = c0 * w2 + hist_e[4, e, 2]
    j0, j1, j2 = rho_j[e, 0], rho_j[e, 1], rho_j[e, 2]
    h0 = j0 * wt0 + (w1 * j2 * w2 - w2 * j1 * w1)
    h1 = j1 * wt1 + (w2 * j0 * w0 - w0 * j2 * w2)
    h2 = j2 * wt2 + (w0 * j1 * w1 - w1 * j0 * w0)
    dy[6] = rot[0, 0] * h0 + rot[0, 1] * h1 + rot[0, 2] * h2 - (ps1 * n2 - ps2 * n1)
    dy[7] = rot[1, 0] * h0 + rot[1, 1] * h1 + rot[1, 2] * h2 - (ps2 * n0 - ps0 * n2)
    dy[8] = rot[2, 0] * h0 + rot[2, 1] * h1 + rot[2, 2] * h2 - (ps0 * n1 - ps1 * n0)
    # w_s = u_t - u x w
    dy[9] = c0 * u0 + hist_e[2, e, 0] - (u1 * w2 - u2 * w1)
    dy[10] = c0 * u1 + hist_e[2, e, 1] - (u2 * w0 - u0 * w2)
    dy[11] = c0 * u2 + hist_e[2, e, 2] - (u0 * w1 - u1 * w0)
    for k in range(tau.shape[0]):
        if active[e, k]:
            rx, ry = rpos[k, 0], rpos[k, 1]
            q0 = v0 - u2 * ry
            q1 = v1 + u2 * rx
            q2 = v2 + u0 * ry - u1 * rx
            d_len[k] = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
        else:
            d_len[k] = 0.0


@jit_inline
def body_jump(y, rot, j, c0, g, hist_n, mass_n, inertia_n):  # pragma: no cover - jitted
    """Add the load of the body at node ``j`` to ``y = (p, n, m, w)``'s ``n`` and ``m``.

    Crossing the node distally: ``n += m_b (p_tt + g x)``, ``m += R (J_b w_t + w x J_b w)``.
    """
    mb = mass_n[j]
    i0, i1, i2 = inertia_n[j, 0], inertia_n[j, 1], inertia_n[j, 2]
    if mb == 0.0 and i0 == 0.0 and i1 == 0.0 and i2 == 0.0:
        return
    for c in range(3):
        pt = c0 * y[c] + hist_n[0, j, c]
        a = c0 * pt + hist_n[1, j, c]
        y[3 + c] += mb * (a + (g if c == 0 else 0.0))
    w0, w1, w2 = y[9], y[10], y[11]
    wt0 = c0 * w0 + hist_n[2, j, 0]
    wt1 = c0 * w1 + hist_n[2, j, 1]
    wt2 = c0 * w2 + hist_n[2, j, 2]
    h0 = i0 * wt0 + (w1 * i2 * w2 - w2 * i1 * w1)
    h1 = i1 * wt1 + (w2 * i0 * w0 - w0 * i2 * w2)
    h2 = i2 * wt2 + (w0 * i1 * w1 - w1 * i0 * w0)
    for c in range(3):
        y[6 + c] += rot[c, 0] * h0 + rot[c, 1] * h1 + rot[c, 2] * h2


def scratch(n_a):
    """Work space of :func:`shoot` for ``n_a`` actuators (allocated once a shot).

    The stages' rates and states of :func:`rk_step`, the running state ``y`` (12,) and
    rotation (3, 3), and the work arrays of :func:`strains`: its Newton fallback's, and
    the (17,) array where each evaluation point leaves its start to the next (none yet).
    """
    last = np.empty(17)
    last[16] = -1.0
    return (
        np.empty((4, 12)),
        np.empty((4, 3)),
        np.empty((4, n_a)),
        np.empty(12),
        np.empty((3, 3)),
        np.zeros(3),
        np.empty(9),
        np.empty(n_a),
        np.empty(12),
        np.empty(3),
        np.empty(12),
        np.empty((3, 3)),
        (np.empty((6, 6)), np.empty(6), np.empty((3, 6)), np.empty((3, 3)), np.empty(6), last),
    )


scratch = jit(scratch)


@jit_inline
def rk_step(k, y, rot, length, c0, g, hist_e, grid, tau, out_e, space, work):  # pragma: no cover
    """Advance ``y = (p, n, m, w)`` (12,), ``rot`` and the actuator ``length`` over step ``k``.

    Fourth-order Runge-Kutta-Munthe-Kaas: the stages at the step's start, middle
    (twice) and end with the classical RK4 weights; the rotation of stage ``i`` is
    ``R expm(hat(a_i))`` with ``a_i`` built from the stage rates ``J_r(a_i)^-1 u_i``.
    Every stage's ``(p, p_t, u, v, w)`` is stored in ``out_e`` at ``4 k + i``. A step
    over two intervals also stores its middle node in ``work``, by RK4's continuous
    extension at half the step (weights ``(5, 4, 4, -1) / 24``; error ``O(H^4)``).
    ``space`` is :func:`scratch`.
    """
    h = grid[0][k]
    step_node = grid[11]
    n_a = tau.shape[0]
    ks, ka, kl, ys, rs, a, uvt, dl, dy, ka_i, _y, _rot, nwork = space
    frac = (0.0, 0.5, 0.5, 1.0)
    for i in range(4):
        if i == 0:
            for c in range(12):
                ys[c] = y[c]
            for r in range(3):
                for c in range(3):
                    rs[r, c] = rot[r, c]
        else:
            f = frac[i] * h
            for c in range(12):
                ys[c] = y[c] + f * ks[i - 1, c]
            for c in range(3):
                a[c] = f * ka[i - 1, c]
            rotate_exp(rot, a[0], a[1], a[2], rs)
        e = 4 * k + i
        rhs(ys, rs, e, c0, g, hist_e, grid, tau, dy, uvt, dl, nwork)
        u = uvt[0:3]
        for c in range(12):
            ks[i, c] = dy[c]
        if i == 0:
            for c in range(3):
                ka_i[c] = u[c]
        else:
            dexp_inverse(a, u, ka_i)
        for c in range(3):
            ka[i, c] = ka_i[c]
            out_e[0, e, c] = ys[c]
            out_e[1, e, c] = uvt[6 + c]
            out_e[2, e, c] = uvt[c]
            out_e[3, e, c] = uvt[3 + c]
            out_e[4, e, c] = ys[9 + c]
        for q in range(n_a):
            kl[i, q] = dl[q]
    if step_node[k + 1] - step_node[k] == 2:  # the middle node
        d = h / 24.0
        for c in range(12):
            ys[c] = y[c] + d * (5.0 * ks[0, c] + 4.0 * (ks[1, c] + ks[2, c]) - ks[3, c])
        for c in range(3):
            a[c] = d * (5.0 * ka[0, c] + 4.0 * (ka[1, c] + ka[2, c]) - ka[3, c])
        rotate_exp(rot, a[0], a[1], a[2], rs)
        _store_node(step_node[k] + 1, ys, rs, work[0], work[1], work[2], work[3], work[4])
    w6 = h / 6.0
    for c in range(12):
        y[c] += w6 * (ks[0, c] + 2.0 * ks[1, c] + 2.0 * ks[2, c] + ks[3, c])
    for q in range(n_a):
        length[q] += w6 * (kl[0, q] + 2.0 * kl[1, q] + 2.0 * kl[2, q] + kl[3, q])
    for c in range(3):
        a[c] = w6 * (ka[0, c] + 2.0 * ka[1, c] + 2.0 * ka[2, c] + ka[3, c])
    rotate_exp(rot, a[0], a[1], a[2], rs)
    for r in range(3):
        for c in range(3):
            rot[r, c] = rs[r, c]


@jit_inline
def _store_node(j, y, rot, out_p, out_r, out_n, out_m, out_w):  # pragma: no cover - jitted
    for c in range(3):
        out_p[j, c] = y[c]
        out_n[j, c] = y[3 + c]
        out_m[j, c] = y[6 + c]
        out_w[j, c] = y[9 + c]
        for d in range(3):
            out_r[j, c, d] = rot[c, d]


@jit_borrowing
def shoot(
    seg_y, seg_rot, tau, c0, g, hist_e, hist_n, grid, work, starts, end_y, end_rot, space
):  # pragma: no cover
    """Integrate base to tip, one shooting segment at a time.

    Segment ``k`` runs from Runge-Kutta step ``starts[k]`` to step ``starts[k + 1]``
    (``grid[11]``: their first nodes) starting from
    ``y = seg_y[k]`` (``p, n, m, w``, (12,)) and ``seg_rot[k]``; it ends with
    ``end_y[k]``, ``end_rot[k]`` (the proximal side of its last node). Nodes and
    evaluation points are stored in ``work``, the actuator path lengths summed, and
    the tip wrench (after the last node's body) left in ``work[7]``. One segment
    starting from ``(0, n(0), m(0), 0)`` and ``I`` is plain shooting. ``space`` is
    :func:`scratch`: this loop allocates nothing and counts no references (it runs
    for every shot; its caller owns every array).
    """
    mass_n, inertia_n = grid[9], grid[10]
    out_p, out_r, out_n, out_m, out_w, out_e, out_len, res = work
    n_seg = starts.shape[0] - 1
    y, rot = space[10], space[11]
    for k in range(tau.shape[0]):
        out_len[k] = 0.0
    step_node = grid[11]
    last = space[12][5]  # the strains' warm start (rod_kernels.strains)
    for k in range(n_seg):
        # a segment starts from its own unknowns only: no warm start from the one before
        last[16] = -1.0
        for c in range(12):
            y[c] = seg_y[k, c]
        for r in range(3):
            for c in range(3):
                rot[r, c] = seg_rot[k, r, c]
        for st in range(starts[k], starts[k + 1]):
            # the step's first node: store (proximal side), cross its body, integrate
            j = step_node[st]
            _store_node(j, y, rot, out_p, out_r, out_n, out_m, out_w)
            body_jump(y, rot, j, c0, g, hist_n, mass_n, inertia_n)
            rk_step(st, y, rot, out_len, c0, g, hist_e, grid, tau, out_e, space, work)
        for c in range(12):
            end_y[k, c] = y[c]
        for r in range(3):
            for c in range(3):
                end_rot[k, r, c] = rot[r, c]
    j = step_node[starts[n_seg]]
    _store_node(j, y, rot, out_p, out_r, out_n, out_m, out_w)
    body_jump(y, rot, j, c0, g, hist_n, mass_n, inertia_n)
    for c in range(6):
        res[c] = y[3 + c]


#: Unknowns per interior shooting node: p, rotation (a rotation vector), n, m, w.
INTERIOR = 15


@jit
def shoot_residual(
    xs,
    tau_fixed,
    target,
    hold,
    k_len,
    ends,
    compliance,
    scales,
    c0,
    g,
    hist_e,
    hist_n,
    grid,
    work,
    out,
    starts,
    ref_rot,
):  # pragma: no cover
    """Scaled residual of the shooting unknowns ``xs`` in ``out``; returns its largest magnitude.

    ``xs = (n(0), m(0) [, tensions], interior states)`` scaled by ``scales = (force
    scale F [N], length L [m])``: ``n / F``, ``m / (F L)``, tensions ``/ F``; each
    interior shooting node (the first nodes of steps ``starts[1:-1]``) holds ``p / L``, the
    rotation vector ``a`` of ``R = ref_rot[k] expm(hat(a))``, ``n / F``, ``m / (F L)``
    and ``w`` [rad/s]. Residual: the tip wrench (scaled likewise); under position
    control (tensions among the unknowns), for every actuator that ``hold`` s its
    length the available minus the needed path length times ``k_len`` (tension per
    length, scaled; the available length ``ends - target + tau compliance``: a compliant
    actuator, compliance ``1 / k`` [m/N], stretches by ``tau / k`` while its servo
    holds the target displacement), the scaled tension of the others (slack cables); at every
    interior node the gap between the end of the segment before it and its unknowns
    (the rotation's by the axial vector of the skew part of ``R^T R_end``).
    Largest magnitude ``inf`` when not finite.
    """
    f_scale, length = scales[0], scales[1]
    n_x = xs.shape[0]
    n_seg = starts.shape[0] - 1
    n_t = n_x - 6 - INTERIOR * (n_seg - 1)
    seg_y = np.zeros((n_seg, 12))
    seg_rot = np.empty((n_seg, 3, 3))
    end_y = np.empty((n_seg, 12))
    end_rot = np.empty((n_seg, 3, 3))
    for c in range(3):
        seg_y[0, 3 + c] = xs[c] * f_scale
        seg_y[0, 6 + c] = xs[3 + c] * f_scale * length
    seg_rot[0] = np.eye(3)
    for k in range(1, n_seg):
        b = 6 + n_t + INTERIOR * (k - 1)
        for c in range(3):
            seg_y[k, c] = xs[b + c] * length
            seg_y[k, 3 + c] = xs[b + 6 + c] * f_scale
            seg_y[k, 6 + c] = xs[b + 9 + c] * f_scale * length
            seg_y[k, 9 + c] = xs[b + 12 + c]
        rotate_exp(ref_rot[k], xs[b + 3], xs[b + 4], xs[b + 5], seg_rot[k])
    if n_t > 0:
        tau = np.empty(n_t)
        for k in range(n_t):
            tau[k] = xs[6 + k] * f_scale
    else:
        tau = tau_fixed
    space = scratch(tau.shape[0])
    shoot(seg_y, seg_rot, tau, c0, g, hist_e, hist_n, grid, work, starts, end_y, end_rot, space)
    res, out_len = work[7], work[6]
    for c in range(3):
        out[c] = res[c] / f_scale
        out[3 + c] = res[3 + c] / (f_scale * length)
    for k in range(n_t):
        if hold[k]:
            avail = ends[k] - target[k]
            if compliance[k] > 0.0:
                avail += tau[k] * compliance[k]
            out[6 + k] = (avail - out_len[k]) * k_len[k]
        else:
            out[6 + k] = xs[6 + k]
    for k in range(1, n_seg):
        b = 6 + n_t + INTERIOR * (k - 1)
        ye, re_, ys, rs = end_y[k - 1], end_rot[k - 1], seg_y[k], seg_rot[k]
        for c in range(3):
            out[b + c] = (ye[c] - ys[c]) / length
            out[b + 6 + c] = (ye[3 + c] - ys[3 + c]) / f_scale
            out[b + 9 + c] = (ye[6 + c] - ys[6 + c]) / (f_scale * length)
            out[b + 12 + c] = ye[9 + c] - ys[9 + c]
        # A = R^T R_end; the axial vector of (A - A^T) / 2
        a = np.empty((3, 3))
        for r in range(3):
            for c in range(3):
                a[r, c] = rs[0, r] * re_[0, c] + rs[1, r] * re_[1, c] + rs[2, r] * re_[2, c]
        out[b + 3] = 0.5 * (a[2, 1] - a[1, 2])
        out[b + 4] = 0.5 * (a[0, 2] - a[2, 0])
        out[b + 5] = 0.5 * (a[1, 0] - a[0, 1])
    big = 0.0
    for k in range(n_x):
        value = abs(out[k])
        if not value < math.inf:  # NaN or inf
            return math.inf
        if value > big:
            big = value
    return big

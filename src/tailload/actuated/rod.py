"""Forward Cosserat-rod model of the actuated tail: statics and dynamics by shooting.

The tail's core is an extensible, shearable Cosserat rod (``tailload.actuated.material``)
carrying rigid disks (``tailload.Body``) and driven by rods and cables
(``tailload.actuated.actuation``), with gravity along ``-x``, the base fixed (``p = 0``,
``R = I``, at rest) and the tip free.

Equations (all vectors in the base frame unless marked body frame ``^b``):

    p_s = R v                                      (v^b: shear/extension strain)
    R_s = R hat(u)                                 (u^b: curvature/twist)
    n_s = rhoA (p_tt + g x)                        (docs/conventions.md, "Loading")
    m_s = R (rhoJ w_t + w x rhoJ w) - p_s x n      (w^b: angular velocity)
    w_s = u_t - u x w                              (compatibility, Till et al. 2019)

``n`` and ``m`` are the *total* internal force and moment of a cross-section
(the load that the distal part applies to the proximal part, core and every
actuator crossing the section). Splitting them into the core's visco-elastic
load and the actuators' pulls is the tendon model of Rucker & Webster (IEEE T-RO
27(6), 2011): an actuator ``k`` with tension ``tau_k`` routed at ``r_k^b`` has the
unit tangent ``t_k = (v + u x r_k) / |v + u x r_k|`` (body frame) and

    R^T n = K_se (v - e3) + B_se v_t + sum_k tau_k t_k
    R^T m = K_bt u        + B_bt u_t + sum_k (r_k x tau_k t_k)

(the total-wrench form: the tendon's distributed and terminal loads of Rucker &
Webster's Eqs. 15-17 become internal, so ``n`` and ``m`` are continuous where an
actuator ends). The pair is solved for ``(v, u)`` by a fixed-point iteration on
the tangents, and by Newton's method where that does not converge in 30 iterations
(strong coupling, ``sum tau r^2`` near ``G J``). A body at ``s_b`` makes ``n`` jump by ``m_b (p_tt + g x)`` and
``m`` by ``R (J_b w_t + w x J_b w)`` (the same jumps as ``tailload.model.loading``).

Time: the implicit BDF-alpha discretisation of Till, Aloi & Rucker (IJRR 38(6),
2019, Eq. 5), ``y_t = c0 y + y^h`` with ``y^h = c1 y(i-1) + c2 y(i-2) + d1
y_t(i-1)``, applied to ``p`` (giving ``p_t``), ``p_t`` (giving ``p_tt``), ``u``,
``v`` and ``w``. ``alpha = 0`` is BDF2, ``alpha = -0.5`` the trapezoidal rule
(no numerical dissipation). At every time step the boundary-value problem in
``s`` is solved by shooting: the unknown base wrench ``(n(0), m(0))`` (and, under
position control, the actuator tensions) are found by Newton's method such that
``n(L) = m(L) = 0`` (and every actuator has its prescribed length). The space
integrator is Heun's method (second order) with the exact rotation exponential;
the history variables live at the two evaluation points of every interval.
Statics is the same problem with ``c0 = 0`` and no history.

Outputs follow ``tailload.base_loading``: the base wrench is what the tail exerts
on the robot, ``f = n(0)``, ``m = m(0)``, base frame.

The inner integration is compiled with numba when it is installed (about 100x
faster); without numba the same code runs as plain Python.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailload.actuated.actuation import Actuation, Actuators, actuators
from tailload.actuated.material import Material
from tailload.model.tail import Tail

__all__ = [
    "ConvergenceError",
    "RodModel",
    "time_grid",
    "time_steps",
    "RodState",
    "StaticSolution",
    "DynamicSolution",
    "bdf_alpha_coefficients",
]

Array = NDArray[np.float64]

#: What to try when the shooting does not converge (named by the case-file keys).
CONVERGENCE_HINT = (
    "try a stiffer core (material.youngs_modulus), a smaller or larger "
    "simulation.time_step, more simulation.nodes, or simulation.alpha nearer -0.5 "
    "(less numerical damping) or 0 (more), and inputs within what the core can bend to"
)

#: Largest scaled tip residual accepted from the statics (and, dynamics, at a round-off floor).
STATIC_ACCEPT = 1e-6

#: Most time steps one simulation may take.
MAX_STEPS = 10_000_000


class ConvergenceError(RuntimeError):
    """The shooting method found no equilibrium (statics) or no step (dynamics).

    The message says where (``t`` [s], the scaled tip residual) and what to try.
    Raised instead of returning a state that does not satisfy the boundary conditions.
    """


def time_grid(duration: float, time_step: float, *, key: str = "time_step") -> Array:
    """The simulation's times ``0, dt, 2 dt, ..., duration`` [s], shape (n_steps + 1,).

    The BDF-alpha formula needs a constant step, so ``duration`` must be a whole
    number of steps (within 1e-9 relative); the last time is set to ``duration``
    exactly. At most :data:`MAX_STEPS` steps.

    Raises
    ------
    ValueError
        Naming ``key`` (the time step) or ``duration`` and the rule broken.
    """
    steps = time_steps(duration, time_step, key=key)
    times = np.arange(steps + 1, dtype=float) * time_step
    times[-1] = duration
    return times


def time_steps(duration: float, time_step: float, *, key: str = "time_step") -> int:
    """The number of steps of :func:`time_grid` (the same checks, no array)."""
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration: must be > 0, got {duration}")
    if not (math.isfinite(time_step) and time_step > 0):
        raise ValueError(f"{key}: must be > 0, got {time_step}")
    if time_step > duration * (1.0 + 1e-9):
        raise ValueError(f"{key}: must be <= the duration ({duration:g} s), got {time_step:g} s")
    ratio = duration / time_step
    if ratio > MAX_STEPS:
        raise ValueError(
            f"{key}: {duration:g} s in steps of {time_step:g} s is {ratio:.3g} steps, "
            f"more than {MAX_STEPS:,}; use a larger {key}"
        )
    steps = round(ratio)
    if abs(steps * time_step - duration) > 1e-9 * duration:
        raise ValueError(
            f"{key}: the duration ({duration:g} s) must be a whole number of steps, "
            f"got {time_step:g} s ({ratio:.6g} steps; e.g. {duration / max(steps, 1):.6g} s)"
        )
    return int(steps)


# ---------------------------------------------------------------------------------------
# the compiled kernel (plain Python, jitted by numba when available)
# ---------------------------------------------------------------------------------------
def _exp_rotate_py(rot, ux, uy, uz, h, out):  # pragma: no cover - jitted
    """``out = rot @ expm(h hat(u))`` (Rodrigues; series near zero angle)."""
    ax, ay, az = h * ux, h * uy, h * uz
    th2 = ax * ax + ay * ay + az * az
    if th2 < 1e-8:
        a = 1.0 - th2 / 6.0 + th2 * th2 / 120.0
        b = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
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


def _solve_small_py(a, b, x):  # pragma: no cover - jitted
    """``x = -a^-1 b`` by Gaussian elimination with partial pivoting (a, b overwritten)."""
    n = b.shape[0]
    for col in range(n):
        piv = col
        big = abs(a[col, col])
        for row in range(col + 1, n):
            if abs(a[row, col]) > big:
                big = abs(a[row, col])
                piv = row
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


def _rhs_py(
    p,
    rot,
    n,
    m,
    w,
    e,
    c0,
    g,
    hist_e,
    rho_a,
    rho_j,
    kse,
    kbt,
    bse,
    bbt,
    active,
    rpos,
    tau,
    d_p,
    u_out,
    v_out,
    d_n,
    d_m,
    d_w,
    d_len,
    vel_out,
):  # pragma: no cover - jitted
    """Right-hand side at evaluation point ``e``; returns the fixed-point iterations used."""
    # body-frame total wrench
    nb0 = rot[0, 0] * n[0] + rot[1, 0] * n[1] + rot[2, 0] * n[2]
    nb1 = rot[0, 1] * n[0] + rot[1, 1] * n[1] + rot[2, 1] * n[2]
    nb2 = rot[0, 2] * n[0] + rot[1, 2] * n[1] + rot[2, 2] * n[2]
    mb0 = rot[0, 0] * m[0] + rot[1, 0] * m[1] + rot[2, 0] * m[2]
    mb1 = rot[0, 1] * m[0] + rot[1, 1] * m[1] + rot[2, 1] * m[2]
    mb2 = rot[0, 2] * m[0] + rot[1, 2] * m[1] + rot[2, 2] * m[2]
    vh = hist_e[3, e]
    uh = hist_e[2, e]
    # constant parts: (K + c0 B) v = nb - T_n + K e3 - B vh ; (K + c0 B) u = mb - T_m - B uh
    dv0 = kse[e, 0] + c0 * bse[e, 0]
    dv1 = kse[e, 1] + c0 * bse[e, 1]
    dv2 = kse[e, 2] + c0 * bse[e, 2]
    du0 = kbt[e, 0] + c0 * bbt[e, 0]
    du1 = kbt[e, 1] + c0 * bbt[e, 1]
    du2 = kbt[e, 2] + c0 * bbt[e, 2]
    cv0 = nb0 - bse[e, 0] * vh[0]
    cv1 = nb1 - bse[e, 1] * vh[1]
    cv2 = nb2 + kse[e, 2] - bse[e, 2] * vh[2]
    cu0 = mb0 - bbt[e, 0] * uh[0]
    cu1 = mb1 - bbt[e, 1] * uh[1]
    cu2 = mb2 - bbt[e, 2] * uh[2]
    n_act = tau.shape[0]
    v0, v1, v2 = cv0 / dv0, cv1 / dv1, cv2 / dv2
    u0, u1, u2 = cu0 / du0, cu1 / du1, cu2 / du2
    any_active = False
    for k in range(n_act):
        if active[e, k] and tau[k] != 0.0:
            any_active = True
    iters = 0
    converged = not any_active
    if any_active:
        # fixed point on the tangents (fast when the tendons' coupling is weak) ...
        for it in range(30):
            iters = it + 1
            tn0 = 0.0
            tn1 = 0.0
            tn2 = 0.0
            tm0 = 0.0
            tm1 = 0.0
            tm2 = 0.0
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
            nv0 = (cv0 - tn0) / dv0
            nv1 = (cv1 - tn1) / dv1
            nv2 = (cv2 - tn2) / dv2
            nu0 = (cu0 - tm0) / du0
            nu1 = (cu1 - tm1) / du1
            nu2 = (cu2 - tm2) / du2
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
                break
    if not converged:
        # ... and Newton on (v, u) when it is not: (K + c0 B) v - c_v + T_n(v, u) = 0, same for u with T_m;
        # d t_k / d q = (I - t t^T) / |q|, d q / d(v, u) = [I, -hat(r)]
        jm = np.empty((6, 6))
        rv = np.empty(6)
        bq = np.zeros((3, 6))
        pm = np.empty((3, 3))
        dz = np.empty(6)
        for it in range(50):
            iters = it + 1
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
                q0 = v0 - u2 * ry  # q = v + u x r, r = (rx, ry, 0)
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
            _solve_small(jm, rv, dz)  # dz = -jm^-1 rv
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
    u_out[0], u_out[1], u_out[2] = u0, u1, u2
    v_out[0], v_out[1], v_out[2] = v0, v1, v2
    # p_s = R v
    ps0 = rot[0, 0] * v0 + rot[0, 1] * v1 + rot[0, 2] * v2
    ps1 = rot[1, 0] * v0 + rot[1, 1] * v1 + rot[1, 2] * v2
    ps2 = rot[2, 0] * v0 + rot[2, 1] * v1 + rot[2, 2] * v2
    d_p[0], d_p[1], d_p[2] = ps0, ps1, ps2
    # p_t, p_tt (base frame), w_t, u_t (body frame)
    ph = hist_e[0, e]
    qh = hist_e[1, e]
    wh = hist_e[4, e]
    pt0 = c0 * p[0] + ph[0]
    pt1 = c0 * p[1] + ph[1]
    pt2 = c0 * p[2] + ph[2]
    vel_out[0], vel_out[1], vel_out[2] = pt0, pt1, pt2
    a0 = c0 * pt0 + qh[0]
    a1 = c0 * pt1 + qh[1]
    a2 = c0 * pt2 + qh[2]
    ra = rho_a[e]
    d_n[0] = ra * (a0 + g)
    d_n[1] = ra * a1
    d_n[2] = ra * a2
    w0, w1, w2 = w[0], w[1], w[2]
    wt0 = c0 * w0 + wh[0]
    wt1 = c0 * w1 + wh[1]
    wt2 = c0 * w2 + wh[2]
    j0, j1, j2 = rho_j[e, 0], rho_j[e, 1], rho_j[e, 2]
    # h = rhoJ w_t + w x rhoJ w (body)
    h0 = j0 * wt0 + (w1 * j2 * w2 - w2 * j1 * w1)
    h1 = j1 * wt1 + (w2 * j0 * w0 - w0 * j2 * w2)
    h2 = j2 * wt2 + (w0 * j1 * w1 - w1 * j0 * w0)
    # m_s = R h - p_s x n
    d_m[0] = rot[0, 0] * h0 + rot[0, 1] * h1 + rot[0, 2] * h2 - (ps1 * n[2] - ps2 * n[1])
    d_m[1] = rot[1, 0] * h0 + rot[1, 1] * h1 + rot[1, 2] * h2 - (ps2 * n[0] - ps0 * n[2])
    d_m[2] = rot[2, 0] * h0 + rot[2, 1] * h1 + rot[2, 2] * h2 - (ps0 * n[1] - ps1 * n[0])
    # w_s = u_t - u x w
    ut0 = c0 * u0 + uh[0]
    ut1 = c0 * u1 + uh[1]
    ut2 = c0 * u2 + uh[2]
    d_w[0] = ut0 - (u1 * w2 - u2 * w1)
    d_w[1] = ut1 - (u2 * w0 - u0 * w2)
    d_w[2] = ut2 - (u0 * w1 - u1 * w0)
    for k in range(n_act):
        if active[e, k]:
            rx, ry = rpos[k, 0], rpos[k, 1]
            q0 = v0 - u2 * ry
            q1 = v1 + u2 * rx
            q2 = v2 + u0 * ry - u1 * rx
            d_len[k] = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
        else:
            d_len[k] = 0.0
    return iters


def _body_jump_py(p, rot, n, m, w, j, c0, g, hist_n, mass_n, inertia_n):  # pragma: no cover
    """Add the load of the body at node ``j`` to ``n`` and ``m`` (crossing it distally)."""
    mb = mass_n[j]
    i0, i1, i2 = inertia_n[j, 0], inertia_n[j, 1], inertia_n[j, 2]
    if mb == 0.0 and i0 == 0.0 and i1 == 0.0 and i2 == 0.0:
        return
    ph = hist_n[0, j]
    qh = hist_n[1, j]
    wh = hist_n[2, j]
    for c in range(3):
        pt = c0 * p[c] + ph[c]
        a = c0 * pt + qh[c]
        n[c] += mb * (a + (g if c == 0 else 0.0))
    w0, w1, w2 = w[0], w[1], w[2]
    wt0 = c0 * w0 + wh[0]
    wt1 = c0 * w1 + wh[1]
    wt2 = c0 * w2 + wh[2]
    h0 = i0 * wt0 + (w1 * i2 * w2 - w2 * i1 * w1)
    h1 = i1 * wt1 + (w2 * i0 * w0 - w0 * i2 * w2)
    h2 = i2 * wt2 + (w0 * i1 * w1 - w1 * i0 * w0)
    for c in range(3):
        m[c] += rot[c, 0] * h0 + rot[c, 1] * h1 + rot[c, 2] * h2


def _shoot_py(
    x0,
    tau,
    c0,
    g,
    hgrid,
    rho_a,
    rho_j,
    kse,
    kbt,
    bse,
    bbt,
    active,
    rpos,
    mass_n,
    inertia_n,
    hist_e,
    hist_n,
    out_p,
    out_r,
    out_n,
    out_m,
    out_w,
    out_e,
    out_len,
    res,
):  # pragma: no cover - jitted
    """Integrate base to tip from the base wrench ``x0 = (n(0), m(0))``; tip residual in ``res``."""
    n_int = hgrid.shape[0]
    n_act = tau.shape[0]
    p = np.zeros(3)
    rot = np.eye(3)
    n = np.empty(3)
    m = np.empty(3)
    w = np.zeros(3)
    for c in range(3):
        n[c] = x0[c]
        m[c] = x0[3 + c]
    ps1 = np.empty(3)
    ps2 = np.empty(3)
    u1 = np.empty(3)
    u2 = np.empty(3)
    v1 = np.empty(3)
    v2 = np.empty(3)
    dn1 = np.empty(3)
    dn2 = np.empty(3)
    dm1 = np.empty(3)
    dm2 = np.empty(3)
    dw1 = np.empty(3)
    dw2 = np.empty(3)
    vel1 = np.empty(3)
    vel2 = np.empty(3)
    dl1 = np.empty(n_act)
    dl2 = np.empty(n_act)
    pp = np.empty(3)
    rp = np.empty((3, 3))
    np_ = np.empty(3)
    mp = np.empty(3)
    wp = np.empty(3)
    for k in range(n_act):
        out_len[k] = 0.0
    for j in range(n_int):
        # node j: store (proximal side), then cross its body
        for c in range(3):
            out_p[j, c] = p[c]
            out_n[j, c] = n[c]
            out_m[j, c] = m[c]
            out_w[j, c] = w[c]
            for d in range(3):
                out_r[j, c, d] = rot[c, d]
        _body_jump(p, rot, n, m, w, j, c0, g, hist_n, mass_n, inertia_n)
        h = hgrid[j]
        e = 2 * j
        _rhs(
            p,
            rot,
            n,
            m,
            w,
            e,
            c0,
            g,
            hist_e,
            rho_a,
            rho_j,
            kse,
            kbt,
            bse,
            bbt,
            active,
            rpos,
            tau,
            ps1,
            u1,
            v1,
            dn1,
            dm1,
            dw1,
            dl1,
            vel1,
        )
        for c in range(3):
            pp[c] = p[c] + h * ps1[c]
            np_[c] = n[c] + h * dn1[c]
            mp[c] = m[c] + h * dm1[c]
            wp[c] = w[c] + h * dw1[c]
        _exp_rotate(rot, u1[0], u1[1], u1[2], h, rp)
        _rhs(
            pp,
            rp,
            np_,
            mp,
            wp,
            e + 1,
            c0,
            g,
            hist_e,
            rho_a,
            rho_j,
            kse,
            kbt,
            bse,
            bbt,
            active,
            rpos,
            tau,
            ps2,
            u2,
            v2,
            dn2,
            dm2,
            dw2,
            dl2,
            vel2,
        )
        for c in range(3):
            out_e[0, e, c] = p[c]
            out_e[1, e, c] = vel1[c]
            out_e[2, e, c] = u1[c]
            out_e[3, e, c] = v1[c]
            out_e[4, e, c] = w[c]
            out_e[0, e + 1, c] = pp[c]
            out_e[1, e + 1, c] = vel2[c]
            out_e[2, e + 1, c] = u2[c]
            out_e[3, e + 1, c] = v2[c]
            out_e[4, e + 1, c] = wp[c]
        for c in range(3):
            p[c] += 0.5 * h * (ps1[c] + ps2[c])
            n[c] += 0.5 * h * (dn1[c] + dn2[c])
            m[c] += 0.5 * h * (dm1[c] + dm2[c])
            w[c] += 0.5 * h * (dw1[c] + dw2[c])
        _exp_rotate(rot, 0.5 * (u1[0] + u2[0]), 0.5 * (u1[1] + u2[1]), 0.5 * (u1[2] + u2[2]), h, rp)
        for c in range(3):
            for d in range(3):
                rot[c, d] = rp[c, d]
        for k in range(n_act):
            out_len[k] += 0.5 * h * (dl1[k] + dl2[k])
    j = n_int
    for c in range(3):
        out_p[j, c] = p[c]
        out_n[j, c] = n[c]
        out_m[j, c] = m[c]
        out_w[j, c] = w[c]
        for d in range(3):
            out_r[j, c, d] = rot[c, d]
    _body_jump(p, rot, n, m, w, j, c0, g, hist_n, mass_n, inertia_n)
    for c in range(3):
        res[c] = n[c]
        res[3 + c] = m[c]


_exp_rotate = _exp_rotate_py
_solve_small = _solve_small_py
_rhs = _rhs_py
_body_jump = _body_jump_py
_shoot: Callable[..., None] = _shoot_py
_COMPILED = False


def _kernel() -> Callable[..., None]:
    """The shooting kernel, compiled with numba on first use when available.

    Set the environment variable ``TAILLOAD_NO_NUMBA=1`` to run the plain-Python version.
    """
    global _exp_rotate, _solve_small, _rhs, _body_jump, _shoot, _COMPILED
    if _COMPILED or os.environ.get("TAILLOAD_NO_NUMBA"):
        return _shoot
    try:
        import numba
    except ImportError:  # pragma: no cover - numba is optional
        _COMPILED = True
        return _shoot
    jit = numba.njit(cache=True, fastmath=False)
    _exp_rotate = jit(_exp_rotate_py)
    _solve_small = jit(_solve_small_py)
    _rhs = jit(_rhs_py)
    _body_jump = jit(_body_jump_py)
    _shoot = jit(_shoot_py)
    _COMPILED = True
    return _shoot


# ---------------------------------------------------------------------------------------
# time discretisation
# ---------------------------------------------------------------------------------------
def bdf_alpha_coefficients(dt: float, alpha: float) -> tuple[float, float, float, float]:
    """BDF-alpha coefficients ``(c0, c1, c2, d1)`` (Till, Aloi & Rucker 2019, Eq. 5).

    ``y_t(i) = c0 y(i) + c1 y(i-1) + c2 y(i-2) + d1 y_t(i-1)``;
    ``c0 = (1.5 + alpha) / (dt (1 + alpha))``, ``c1 = -2 / dt``,
    ``c2 = (0.5 + alpha) / (dt (1 + alpha))``, ``d1 = alpha / (1 + alpha)``.
    """
    if not -0.5 <= alpha <= 0.0:
        raise ValueError(f"alpha: must satisfy -0.5 <= alpha <= 0, got {alpha}")
    if not dt > 0:
        raise ValueError(f"time_step: must be > 0, got {dt}")
    c0 = (1.5 + alpha) / (dt * (1.0 + alpha))
    c1 = -2.0 / dt
    c2 = (0.5 + alpha) / (dt * (1.0 + alpha))
    d1 = alpha / (1.0 + alpha)
    return c0, c1, c2, d1


# ---------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class RodState:
    """The rod at one instant (nodes ``s``, shape ``(n_nodes,)``).

    Attributes
    ----------
    s : ndarray, shape (n_nodes,)
        Arc length of the nodes in the reference (straight, unstrained) state [m].
    position : ndarray, shape (n_nodes, 3)
        Centre line [m], base frame.
    rotation : ndarray, shape (n_nodes, 3, 3)
        Cross-section frames (columns in the base frame).
    internal_force, internal_moment : ndarray, shape (n_nodes, 3)
        Total ``n`` [N], ``m`` [N m] on the proximal side of each node, base frame.
    angular_velocity : ndarray, shape (n_nodes, 3)
        Body-frame angular velocity ``w`` [rad/s].
    velocity : ndarray, shape (n_nodes, 3)
        ``p_t`` [m/s], base frame.
    curvature, strain : ndarray, shape (2 n_int, 3)
        ``u`` [1/m] and ``v`` [-] (body frame) at the two evaluation points of every
        interval (its start and its end).
    actuator_force : ndarray, shape (n_a,)
        Tensions [N].
    actuator_length : ndarray, shape (n_a,)
        Path length of each actuator from the base to its end [m].
    points : ndarray, shape (5, 2 n_int, 3)
        ``(p, p_t, u, v, w)`` at the evaluation points (the history of a simulation
        started from this state).
    """

    s: Array
    position: Array
    rotation: Array
    internal_force: Array
    internal_moment: Array
    angular_velocity: Array
    velocity: Array
    curvature: Array
    strain: Array
    actuator_force: Array
    actuator_length: Array
    points: Array = field(repr=False)

    @property
    def base_force(self) -> Array:
        """Force the tail exerts on the robot, ``n(0)`` [N], shape (3,), base frame."""
        return self.internal_force[0]

    @property
    def base_moment(self) -> Array:
        """Moment the tail exerts on the robot about the base point, ``m(0)`` [N m], shape (3,)."""
        return self.internal_moment[0]


@dataclass(frozen=True, slots=True, kw_only=True)
class StaticSolution:
    """A static equilibrium: the state, the tip residual and the solver's report."""

    state: RodState
    residual: float
    iterations: int


@dataclass(frozen=True, slots=True, kw_only=True)
class DynamicSolution:
    """A forward simulation; arrays time first.

    Attributes
    ----------
    time : ndarray, shape (n_t,)
        Times [s].
    s : ndarray, shape (n_nodes,)
        Node arc lengths [m].
    base_force, base_moment : ndarray, shape (n_t, 3)
        Wrench the tail exerts on the robot [N], [N m], base frame.
    position, velocity : ndarray, shape (n_t, n_nodes, 3)
        Centre line [m] and its velocity [m/s], base frame.
    rotation : ndarray, shape (n_t, n_nodes, 3, 3)
        Cross-section frames.
    angular_velocity : ndarray, shape (n_t, n_nodes, 3)
        Body-frame angular velocity [rad/s].
    internal_force, internal_moment : ndarray, shape (n_t, n_nodes, 3)
        Total internal loads [N], [N m], base frame.
    curvature, strain, point_velocity, point_angular_velocity : ndarray, shape (n_t, 2 n_int, 3)
        At the evaluation points: ``u`` [1/m], ``v`` [-] (body frame), ``p_t`` [m/s]
        (base frame) and ``w`` [rad/s] (body frame), for energies.
    actuator_force, actuator_displacement : ndarray, shape (n_t, n_a)
        Tensions [N] and displacements (reference length minus path length) [m].
    iterations : ndarray of int, shape (n_t,)
        Residual evaluations (kernel calls) spent on each step.
    base_force_gravity, base_moment_gravity : ndarray, shape (n_t, 3)
        Gravitational part of the base wrench [N], [N m], base frame: the weight of
        the current shape (core and bodies, the rod's own mass discretisation;
        :meth:`RodModel.weight`). The inertial part is the total minus this.
    internal_force_gravity, internal_moment_gravity : ndarray, shape (n_t, n_nodes, 3)
        The same for the internal loads: the weight of the part distal to each node.
    """

    time: Array
    s: Array
    base_force: Array
    base_moment: Array
    position: Array
    velocity: Array
    rotation: Array
    angular_velocity: Array
    internal_force: Array
    internal_moment: Array
    curvature: Array
    strain: Array
    point_velocity: Array
    point_angular_velocity: Array
    actuator_force: Array
    actuator_displacement: Array
    iterations: NDArray[np.int64]
    base_force_gravity: Array
    base_moment_gravity: Array
    internal_force_gravity: Array
    internal_moment_gravity: Array

    @property
    def tip_position(self) -> Array:
        """Tip path [m], shape (n_t, 3), base frame."""
        return self.position[:, -1]

    @property
    def base_force_inertia(self) -> Array:
        """Inertial part of the base force, total minus gravity [N], shape (n_t, 3)."""
        return self.base_force - self.base_force_gravity

    @property
    def base_moment_inertia(self) -> Array:
        """Inertial part of the base moment, total minus gravity [N m], shape (n_t, 3)."""
        return self.base_moment - self.base_moment_gravity

    @property
    def internal_force_inertia(self) -> Array:
        """Inertial part of the internal force [N], shape (n_t, n_nodes, 3)."""
        return self.internal_force - self.internal_force_gravity

    @property
    def internal_moment_inertia(self) -> Array:
        """Inertial part of the internal moment [N m], shape (n_t, n_nodes, 3)."""
        return self.internal_moment - self.internal_moment_gravity


# ---------------------------------------------------------------------------------------
# the model
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class RodModel:
    """The actuated tail as a Cosserat rod, discretised on ``nodes`` nodes.

    Parameters
    ----------
    tail : Tail
        Segments (mass distribution), outer radius (rotary inertia), gravity, bodies.
    material : Material
        The elastic core.
    actuation : Actuation, optional
        Rods and cables; none when omitted (a passive rod).
    nodes : int
        Uniform grid size, >= 3; joints and bodies are added as nodes. Default 51.

    Examples
    --------
    >>> from tailload import Tail
    >>> from tailload.actuated.material import Material
    >>> tail = Tail.uniform(length=0.5, mass=2.25, segments=2)
    >>> rod = RodModel(tail=tail, material=Material(youngs_modulus=200e9, core_radius=0.0025))
    >>> sol = rod.statics()
    >>> round(float(sol.state.base_force[0]), 4)  # the weight, -M g
    -22.0725
    """

    tail: Tail
    material: Material
    actuation: Actuation | None = None
    nodes: int = 51
    _grid: dict[str, Array] = field(init=False, repr=False, compare=False)
    _acts: Actuators | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.tail, Tail):
            raise ValueError(f"tail: must be a Tail, got {type(self.tail).__name__}")
        if not isinstance(self.material, Material):
            raise ValueError(f"material: must be a Material, got {type(self.material).__name__}")
        if isinstance(self.nodes, bool) or not isinstance(self.nodes, int) or self.nodes < 3:
            raise ValueError(f"nodes: must be an integer >= 3, got {self.nodes!r}")
        acts = None
        if self.actuation is not None:
            acts = actuators(self.tail, self.actuation)
            for i, layout in enumerate(self.actuation.segments):
                if not layout.radius > self.material.core_radius:
                    raise ValueError(
                        f"actuation.segments[{i}].radius: must exceed material.core_radius "
                        f"({self.material.core_radius:g} m), got {layout.radius:g} m"
                    )
        object.__setattr__(self, "_acts", acts)
        object.__setattr__(self, "_grid", _build_grid(self.tail, self.material, acts, self.nodes))

    # -- properties ---------------------------------------------------------------------
    @property
    def s(self) -> Array:
        """Node arc lengths [m], shape (n_nodes,)."""
        return self._grid["s"]

    @property
    def actuator_set(self) -> Actuators | None:
        """The flattened actuators (None for a passive rod)."""
        return self._acts

    @property
    def n_actuators(self) -> int:
        """Number of actuators."""
        return 0 if self._acts is None else self._acts.count

    def _force_scale(self) -> float:
        tail = self.tail
        return tail.mass * max(tail.gravity, 1.0) + self.material.bending_stiffness / tail.length**2

    # -- one shot -------------------------------------------------------------------------
    def _workspace(self) -> dict[str, Array]:
        g = self._grid
        n_nodes = g["s"].size
        n_e = 2 * (n_nodes - 1)
        return {
            "p": np.zeros((n_nodes, 3)),
            "r": np.zeros((n_nodes, 3, 3)),
            "n": np.zeros((n_nodes, 3)),
            "m": np.zeros((n_nodes, 3)),
            "w": np.zeros((n_nodes, 3)),
            "e": np.zeros((5, n_e, 3)),
            "len": np.zeros(self.n_actuators),
            "res": np.zeros(6),
        }

    def _shoot(
        self, x0: Array, tau: Array, c0: float, hist_e: Array, hist_n: Array, ws: dict[str, Array]
    ) -> None:
        g = self._grid
        _kernel()(
            x0,
            tau,
            c0,
            self.tail.gravity,
            g["h"],
            g["rho_a"],
            g["rho_j"],
            g["kse"],
            g["kbt"],
            g["bse"],
            g["bbt"],
            g["active"],
            g["rpos"],
            g["mass_n"],
            g["inertia_n"],
            hist_e,
            hist_n,
            ws["p"],
            ws["r"],
            ws["n"],
            ws["m"],
            ws["w"],
            ws["e"],
            ws["len"],
            ws["res"],
        )

    def _residual_fn(
        self,
        control: str,
        target: Array,
        c0: float,
        hist_e: Array,
        hist_n: Array,
        ws: dict[str, Array],
        taut: NDArray[np.bool_] | None = None,
    ) -> Callable[[Array], Array]:
        """Scaled residual of the shooting unknowns ``x`` (base wrench [, tensions]).

        Under position control every rod and every ``taut`` cable must have its
        prescribed length; a slack cable has zero tension instead.
        """
        f_scale = self._force_scale()
        length = self.tail.length
        n_a = self.n_actuators
        acts = self._acts
        scale_x = np.concatenate(
            [np.full(3, f_scale), np.full(3, f_scale * length), np.full(n_a, f_scale)]
        )
        if acts is not None and n_a:
            # tension per unit pulled length of a bending tendon: EI / (r^2 L)
            r2 = np.sum(acts.position**2, axis=1)
            k_len = self.material.bending_stiffness / (r2 * length) / f_scale
            ends = acts.end
            hold = ~acts.cable if taut is None else (~acts.cable | taut)
        out = np.empty(6 + (n_a if control == "position" else 0))

        def residual(xs: Array) -> Array:
            x = xs * scale_x[: xs.size]
            if control == "position":
                tau = x[6:]
            else:
                tau = target
            self._shoot(x[:6], tau, c0, hist_e, hist_n, ws)
            out[:3] = ws["res"][:3] / f_scale
            out[3:6] = ws["res"][3:] / (f_scale * length)
            if control == "position":
                gap = (ends - target) - ws["len"]  # available minus needed length [m]
                out[6:] = np.where(hold, gap * k_len, xs[6:])
            return out.copy()

        residual.scale = scale_x  # type: ignore[attr-defined]
        return residual

    # -- statics ------------------------------------------------------------------------
    def statics(
        self,
        *,
        forces: ArrayLike | None = None,
        displacements: ArrayLike | None = None,
        guess: Array | None = None,
        tol: float = 1e-12,
    ) -> StaticSolution:
        """Static equilibrium under actuator forces or displacements (or neither).

        Parameters
        ----------
        forces : array_like, shape (n_a,), optional
            Actuator tensions [N] (force control).
        displacements : array_like, shape (n_a,), optional
            Actuator displacements [m] (position control: the tensions are solved
            for; cables may go slack).
        guess : ndarray, optional
            Initial base wrench ``(n(0), m(0))`` [N, N m] (and tensions [N]).
        tol : float
            Tolerance on the scaled tip residual.

        Returns
        -------
        StaticSolution

        Raises
        ------
        ConvergenceError
            When no equilibrium is found (scaled residual above 1e-6).
        """
        from scipy.optimize import root

        control, target = self._inputs(forces, displacements)
        ws = self._workspace()
        hist_e = np.zeros((5, ws["e"].shape[1], 3))
        hist_n = np.zeros((3, self.s.size, 3))
        x0 = self._static_guess(control, target) if guess is None else np.asarray(guess, float)
        taut = None
        if control == "position":
            taut = x0[6:] > 0.0
        x_start = x0.copy()
        nfev = 0
        for _ in range(2 * self.n_actuators + 2):  # active set of the cables
            fun = self._residual_fn(control, target, 0.0, hist_e, hist_n, ws, taut)
            scale = fun.scale[: x0.size]  # type: ignore[attr-defined]
            starts = [x0 / scale]
            if control == "position" and taut is not None:
                # fallback: the straight pose's guess with the taut cables pulling
                alt = x_start.copy()
                alt[6:][taut] = np.maximum(alt[6:][taut], self._force_scale())
                starts.append(alt / scale)
            best = None
            for xs0 in starts:
                sol = root(fun, xs0, method="hybr", tol=tol * 1e-2, options={"xtol": 1e-14})
                if not np.all(np.abs(fun(sol.x)) < max(tol, 1e-10)):
                    sol = root(fun, sol.x, method="lm", options={"xtol": 1e-15, "ftol": 1e-15})
                nfev += int(sol.nfev)
                norm = float(np.max(np.abs(fun(sol.x))))
                if best is None or norm < best[0]:
                    best = (norm, sol.x)
                if norm <= max(tol, STATIC_ACCEPT):
                    break
            assert best is not None
            res = fun(best[1])  # leaves the chosen state in the workspace
            x0 = best[1] * scale
            if control != "position":
                break
            new_taut = self._taut(x0[6:], target, ws["len"], taut)
            if taut is not None and np.array_equal(new_taut, taut):
                break
            taut = new_taut
        x = x0
        tau = x[6:] if control == "position" else target
        residual = float(np.max(np.abs(res)))
        if not residual <= max(tol, STATIC_ACCEPT):  # also catches NaN
            raise ConvergenceError(
                f"rod: statics did not converge at t = 0 s (the initial equilibrium; scaled "
                f"tip residual {residual:.3g}); {CONVERGENCE_HINT}"
            )
        state = self._state(ws, tau, 0.0, hist_e, hist_n)
        return StaticSolution(state=state, residual=residual, iterations=nfev)

    def _taut(
        self, tau: Array, target: Array, lengths: Array, taut: NDArray[np.bool_] | None
    ) -> NDArray[np.bool_]:
        """Cables that must hold their length: pulling (tau > 0) or too short to be slack."""
        assert self._acts is not None
        gap = (self._acts.end - target) - lengths
        scale = 1e-12 * self.tail.length
        old = np.zeros(self.n_actuators, dtype=bool) if taut is None else taut
        return np.where(old, tau > 0.0, gap < -scale)

    def _inputs(
        self, forces: ArrayLike | None, displacements: ArrayLike | None
    ) -> tuple[str, Array]:
        n_a = self.n_actuators
        if forces is not None and displacements is not None:
            raise ValueError("forces: give forces or displacements, not both")
        if displacements is not None:
            d = np.asarray(displacements, dtype=float)
            if d.shape != (n_a,) or n_a == 0:
                raise ValueError(f"displacements: need shape ({n_a},), got {d.shape}")
            return "position", d
        f = np.zeros(n_a) if forces is None else np.asarray(forces, dtype=float)
        if f.shape != (n_a,):
            raise ValueError(f"forces: need shape ({n_a},), got {f.shape}")
        if self._acts is not None and np.any(f[self._acts.cable] < 0):
            raise ValueError("forces: cables cannot push (tension must be >= 0)")
        return "force", f

    def _static_guess(self, control: str, target: Array) -> Array:
        """Base wrench of the straight, weighted tail (and tensions from the pose)."""
        tail = self.tail
        w = tail.mass * tail.gravity
        s = self._grid["s"]
        x = np.zeros(6 + (self.n_actuators if control == "position" else 0))
        x[0] = -w
        x[4] = -tail.gravity * float(np.sum(self._grid["mass_node_total"] * s))
        if control == "position" and self._acts is not None:
            # constant-curvature estimate: tau ~ EI delta / (r^2 L_k), projected
            r2 = np.sum(self._acts.position**2, axis=1)
            x[6:] = self.material.bending_stiffness * target / (r2 * self._acts.end)
            x[6:][self._acts.cable] = np.maximum(x[6:][self._acts.cable], 0.0)
        return x

    def _state(
        self, ws: dict[str, Array], tau: Array, c0: float, hist_e: Array, hist_n: Array
    ) -> RodState:
        vel = c0 * ws["p"] + hist_n[0]
        return RodState(
            s=self.s.copy(),
            position=ws["p"].copy(),
            rotation=ws["r"].copy(),
            internal_force=ws["n"].copy(),
            internal_moment=ws["m"].copy(),
            angular_velocity=ws["w"].copy(),
            velocity=vel,
            curvature=ws["e"][2].copy(),
            strain=ws["e"][3].copy(),
            actuator_force=np.array(tau, dtype=float),
            actuator_length=ws["len"].copy(),
            points=ws["e"].copy(),
        )

    # -- dynamics -----------------------------------------------------------------------
    def simulate(
        self,
        *,
        duration: float,
        time_step: float = 0.005,
        alpha: float = -0.2,
        forces: Callable[[float], ArrayLike] | None = None,
        displacements: Callable[[float], ArrayLike] | None = None,
        initial: StaticSolution | None = None,
        tol: float = 1e-9,
        max_iterations: int = 30,
        progress: Callable[[int, int], None] | None = None,
    ) -> DynamicSolution:
        """Integrate the motion from static rest under actuator inputs over time.

        Parameters
        ----------
        duration : float
            Simulated time [s], > 0, a whole number of time steps (within 1e-9
            relative; :func:`time_grid`).
        time_step : float
            Time step [s], ``0 < time_step <= duration``, at most 10,000,000 steps.
        alpha : float
            BDF-alpha parameter, ``-0.5 <= alpha <= 0``.
        forces : callable, optional
            ``forces(t) -> (n_a,)`` tensions [N] (force control).
        displacements : callable, optional
            ``displacements(t) -> (n_a,)`` [m] (position control).
        initial : StaticSolution, optional
            Starting equilibrium; default: the statics of the inputs at ``t = 0``.
        tol : float
            Tolerance on the scaled residual of every step.
        max_iterations : int
            Newton iterations per step before giving up (:class:`ConvergenceError`).
        progress : callable, optional
            Called as ``progress(step, steps)``.

        Returns
        -------
        DynamicSolution
            Every step from ``t = 0`` (the initial equilibrium) to the end.

        Raises
        ------
        ValueError
            A time step that does not fit ``duration`` (:func:`time_grid`).
        ConvergenceError
            When the shooting finds no solution of a step (or of the initial statics).
        """
        times = time_grid(duration, time_step)
        c0, c1, c2, d1 = bdf_alpha_coefficients(time_step, alpha)
        if forces is not None and displacements is not None:
            raise ValueError("forces: give forces or displacements, not both")
        n_a = self.n_actuators
        if displacements is not None:
            control = "position"

            def target_at(t: float) -> Array:
                return np.asarray(displacements(t), dtype=float).reshape(n_a)
        else:
            control = "force"

            def target_at(t: float) -> Array:
                return (
                    np.zeros(n_a)
                    if forces is None
                    else np.asarray(forces(t), dtype=float).reshape(n_a)
                )

        if initial is None:
            if control == "position":
                initial = self.statics(displacements=target_at(0.0))
            else:
                initial = self.statics(forces=target_at(0.0))
        steps = times.size - 1
        st0 = initial.state
        n_nodes, n_e = self.s.size, st0.curvature.shape[0]
        # history: eval-point (p, p_t, u, v, w) and node (p, p_t, w), at rest
        ws = self._workspace()
        x0 = np.concatenate([st0.base_force, st0.base_moment])
        if control == "position":
            x0 = np.concatenate([x0, st0.actuator_force])
        # values of the initial state (at rest) at the evaluation points and nodes
        if st0.points.shape != (5, n_e, 3) or st0.position.shape != (n_nodes, 3):
            raise ValueError("initial: must be a state of a rod with the same grid")
        hist0_n = np.zeros((3, n_nodes, 3))
        y_e = st0.points.copy()  # (p, p_t, u, v, w) at eval points
        y_e[1] = 0.0
        y_e[4] = 0.0
        y_n = np.stack([st0.position.copy(), np.zeros((n_nodes, 3)), np.zeros((n_nodes, 3))])
        ws["p"][:] = st0.position
        ws["r"][:] = st0.rotation
        ws["n"][:] = st0.internal_force
        ws["m"][:] = st0.internal_moment
        ws["w"][:] = 0.0
        ws["e"][:] = y_e
        ws["len"][:] = st0.actuator_length
        yprev_e, yprev_n = y_e.copy(), y_n.copy()
        yt_e = np.zeros_like(y_e)
        yt_n = np.zeros_like(y_n)
        out = {
            k: np.zeros((steps + 1,) + shape)
            for k, shape in {
                "position": (n_nodes, 3),
                "velocity": (n_nodes, 3),
                "rotation": (n_nodes, 3, 3),
                "angular_velocity": (n_nodes, 3),
                "internal_force": (n_nodes, 3),
                "internal_moment": (n_nodes, 3),
                "curvature": (n_e, 3),
                "strain": (n_e, 3),
                "point_velocity": (n_e, 3),
                "point_angular_velocity": (n_e, 3),
                "actuator_force": (n_a,),
                "actuator_displacement": (n_a,),
            }.items()
        }
        iters = np.zeros(steps + 1, dtype=np.int64)
        self._record(out, 0, ws, st0.actuator_force, 0.0, hist0_n)
        out["velocity"][0] = 0.0
        out["point_velocity"][0] = 0.0
        hist_e = np.empty_like(y_e)
        hist_n = np.empty_like(y_n)
        jac: Array | None = None
        # predictor: the core's share of the base wrench and the tensions, extrapolated
        # (quadratic extrapolation over the last three steps)
        tau0 = st0.actuator_force.copy()
        core0 = x0[:6] - self._actuator_base_wrench(tau0, y_e[2, 0], y_e[3, 0])
        past_core = [core0.copy(), core0.copy(), core0.copy()]  # newest first
        past_tau = [tau0.copy(), tau0.copy(), tau0.copy()]
        taut = None
        if control == "position" and self._acts is not None:
            gap0 = (self._acts.end - target_at(0.0)) - st0.actuator_length
            taut = (st0.actuator_force > 0.0) | (gap0 < -1e-12 * self.tail.length)
        for i in range(1, steps + 1):
            t = times[i]
            # history terms y^h = c1 y(i-1) + c2 y(i-2) + d1 y_t(i-1)
            np.multiply(c1, y_e, out=hist_e)
            hist_e += c2 * yprev_e + d1 * yt_e
            np.multiply(c1, y_n, out=hist_n)
            hist_n += c2 * yprev_n + d1 * yt_n
            target = target_at(t)
            tau_guess = (
                3.0 * (past_tau[0] - past_tau[1]) + past_tau[2] if control == "position" else target
            )
            if control == "position" and self._acts is not None:
                cab = self._acts.cable
                tau_guess[cab] = np.maximum(tau_guess[cab], 0.0)
            # guesses: quadratic, linear and constant extrapolation of the core's share
            guesses = []
            for core_guess, tau_g in (
                (3.0 * (past_core[0] - past_core[1]) + past_core[2], tau_guess),
                (2.0 * past_core[0] - past_core[1], tau_guess),
                (past_core[0], past_tau[0] if control == "position" else target),
            ):
                xg = core_guess + self._actuator_base_wrench(tau_g, y_e[2, 0], y_e[3, 0])
                guesses.append(np.concatenate([xg, tau_g]) if control == "position" else xg)
            calls = 0
            for _ in range(2 * n_a + 2):  # active set of the cables (position control)
                fun = self._residual_fn(control, target, c0, hist_e, hist_n, ws, taut)
                scale = fun.scale[: guesses[0].size]  # type: ignore[attr-defined]
                xs, jac, used = _newton(
                    fun, [g / scale for g in guesses], jac, tol, max_iterations, t
                )
                calls += used
                x_new = xs * scale
                if control != "position":
                    break
                fun(xs)
                new_taut = self._taut(x_new[6:], target, ws["len"], taut)
                if taut is not None and np.array_equal(new_taut, taut):
                    break
                taut, jac = new_taut, None
                guesses = [x_new] + guesses
            x0 = x_new
            iters[i] = calls
            tau = x0[6:] if control == "position" else target
            fun(xs)  # leave the converged state in the workspace
            core = x0[:6] - self._actuator_base_wrench(tau, ws["e"][2, 0], ws["e"][3, 0])
            past_core = [core, past_core[0], past_core[1]]
            past_tau = [np.array(tau, dtype=float), past_tau[0], past_tau[1]]
            # new values and their time derivatives (y_t = c0 y + y^h)
            yprev_e, yprev_n = y_e, y_n
            y_e = ws["e"].copy()
            y_n = np.stack([ws["p"].copy(), c0 * ws["p"] + hist_n[0], ws["w"].copy()])
            yt_e = c0 * y_e + hist_e
            yt_n = c0 * y_n + hist_n
            self._record(out, i, ws, tau, c0, hist_n)
            if progress is not None:
                progress(i, steps)
        f_grv, m_grv = self.weight(out["position"])
        return DynamicSolution(
            time=times,
            s=self.s.copy(),
            base_force=out["internal_force"][:, 0].copy(),
            base_moment=out["internal_moment"][:, 0].copy(),
            iterations=iters,
            base_force_gravity=f_grv[:, 0].copy(),
            base_moment_gravity=m_grv[:, 0].copy(),
            internal_force_gravity=f_grv,
            internal_moment_gravity=m_grv,
            **out,
        )

    def weight(self, position: ArrayLike) -> tuple[Array, Array]:
        """Gravitational loads of shapes: the weight of the part distal to every node.

        The rod's own mass discretisation: the core's density at the two ends of
        every interval with trapezoid weights ``h / 2`` (what the shooting integrates,
        so a static base force is exactly ``-M g x``) and the bodies at their nodes.
        On the proximal side of node ``k`` (as the internal loads), the distal part
        is the right half of interval ``k``, every later node's lumped mass and the
        body at ``k``; its weight ``-dm g x`` acts at the node positions.

        Parameters
        ----------
        position : array_like, shape (n_t, n_nodes, 3)
            Node positions [m], base frame (e.g. ``DynamicSolution.position``).

        Returns
        -------
        force, moment : ndarray, shape (n_t, n_nodes, 3)
            Force [N] and moment about each node [N m] that the weight of the distal
            part applies on the proximal part, base frame; ``[:, 0]`` is the
            gravitational part of the base wrench the tail exerts on the robot.
        """
        g = self._grid
        p = np.asarray(position, dtype=float)
        n_nodes = g["s"].size
        if p.ndim != 3 or p.shape[1:] != (n_nodes, 3):
            raise ValueError(f"position: need shape (n_t, {n_nodes}, 3), got {p.shape}")
        lumped = g["mass_node_total"]  # (n_nodes,) kg
        # mass strictly distal of node k (nodes k+1 ...) and its first moment
        later = np.concatenate([np.cumsum(lumped[::-1])[::-1][1:], [0.0]])
        wp = lumped[None, :, None] * p
        later_p = np.concatenate(
            [np.cumsum(wp[:, ::-1], axis=1)[:, ::-1][:, 1:], np.zeros((p.shape[0], 1, 3))], axis=1
        )
        # at node k itself: the right half of interval k and the body (no arm)
        own = g["mass_n"].copy()
        own[:-1] += 0.5 * g["h"] * g["rho_a"][0::2]
        gravity = self.tail.gravity
        force = np.zeros(p.shape)
        force[..., 0] = -gravity * (own + later)[None, :]
        # sum_j (p_j - p_k) x (-w_j g e_x), e_x = (1, 0, 0): c x e_x = (0, c_z, -c_y)
        arm = later_p - later[None, :, None] * p
        moment = np.zeros(p.shape)
        moment[..., 1] = -gravity * arm[..., 2]
        moment[..., 2] = gravity * arm[..., 1]
        return force, moment

    def _actuator_base_wrench(self, tau: Array, u: Array, v: Array) -> Array:
        """The actuators' share ``sum_k tau_k (t_k, r_k x t_k)`` of the base wrench."""
        if self._acts is None or tau.size == 0:
            return np.zeros(6)
        rx, ry = self._acts.position[:, 0], self._acts.position[:, 1]
        q0 = v[0] - u[2] * ry  # q = v + u x r, r = (rx, ry, 0)
        q1 = v[1] + u[2] * rx
        q2 = v[2] + u[0] * ry - u[1] * rx
        f = tau / np.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
        t0, t1, t2 = f * q0, f * q1, f * q2
        return np.array(
            [
                t0.sum(),
                t1.sum(),
                t2.sum(),
                (ry * t2).sum(),
                -(rx * t2).sum(),
                (rx * t1 - ry * t0).sum(),
            ]
        )

    def _record(
        self,
        out: dict[str, Array],
        i: int,
        ws: dict[str, Array],
        tau: Array,
        c0: float,
        hist_n: Array,
    ) -> None:
        out["position"][i] = ws["p"]
        out["velocity"][i] = c0 * ws["p"] + hist_n[0]
        out["rotation"][i] = ws["r"]
        out["angular_velocity"][i] = ws["w"]
        out["internal_force"][i] = ws["n"]
        out["internal_moment"][i] = ws["m"]
        out["curvature"][i] = ws["e"][2]
        out["strain"][i] = ws["e"][3]
        out["point_velocity"][i] = ws["e"][1]
        out["point_angular_velocity"][i] = ws["e"][4]
        if self._acts is not None:
            out["actuator_force"][i] = tau
            out["actuator_displacement"][i] = self._acts.end - ws["len"]

    # -- energies (for checks) ------------------------------------------------------------
    def energies(self, sol: DynamicSolution) -> dict[str, Array]:
        """Kinetic, elastic and gravitational energy of a simulation [J], each shape (n_t,).

        Trapezoidal sums over the evaluation points of every interval; bodies' kinetic
        energy from the node velocities. The elastic energy is the core's,
        ``1/2 (u K_bt u + (v - e3) K_se (v - e3))``.
        """
        g = self._grid
        wq = np.repeat(0.5 * g["h"], 2)  # trapezoid weight of each evaluation point
        v_rel = sol.strain - np.array([0.0, 0.0, 1.0])
        elastic = 0.5 * np.einsum(
            "e,tec->t", wq, sol.curvature**2 * g["kbt"][None] + v_rel**2 * g["kse"][None]
        )
        kinetic = 0.5 * np.einsum("e,tec->t", wq * g["rho_a"], sol.point_velocity**2)
        kinetic += 0.5 * np.einsum("e,tec->t", wq, sol.point_angular_velocity**2 * g["rho_j"][None])
        kinetic += 0.5 * np.einsum("j,tjc->t", g["mass_n"], sol.velocity**2)
        kinetic += 0.5 * np.einsum("jc,tjc->t", g["inertia_n"], sol.angular_velocity**2)
        gx = self.tail.gravity * g["mass_node_total"]
        gravity = np.einsum("j,tj->t", gx, sol.position[..., 0])
        return {"kinetic": kinetic, "elastic": elastic, "gravity": gravity}


def _newton(
    fun: Callable[[Array], Array],
    guesses: list[Array],
    jac: Array | None,
    tol: float,
    max_iterations: int,
    t: float,
    accept: float = 1e-6,
) -> tuple[Array, Array, int]:
    """Newton's method on the shooting residual, reusing the Jacobian between steps.

    The first guess whose residual is small is used (the others are tried only
    when it is not: the best one starts). A step that reduces the residual by at
    least 3x keeps the Jacobian (chord method; Broyden updates were tried and
    corrupted it with round-off near convergence); otherwise the Jacobian is
    recomputed by forward differences at the current point and the Newton step is
    backtracked (halved) until the residual decreases. When no step decreases it,
    the Jacobian is recomputed once by central differences; if that stalls too (the
    round-off floor of a badly conditioned shot), a residual below ``accept`` is
    accepted, anything else is an error.
    """
    calls = 0

    def fd_jacobian(x: Array, r: Array, central: bool = False) -> Array:
        nonlocal calls
        jm = np.empty((r.size, x.size))
        for k in range(x.size):
            step = (1e-5 if central else 1e-7) * max(1.0, abs(x[k]))
            xp = x.copy()
            xp[k] += step
            if central:
                xm = x.copy()
                xm[k] -= step
                jm[:, k] = (fun(xp) - fun(xm)) / (2.0 * step)
                calls += 2
            else:
                jm[:, k] = (fun(xp) - r) / step
                calls += 1
        return jm

    def norm_of(r: Array) -> float:
        value = float(np.max(np.abs(r)))
        return value if math.isfinite(value) else math.inf

    x = guesses[0]
    r = fun(x)
    calls += 1
    norm = norm_of(r)
    if norm > 1e-3:
        for g in guesses[1:]:
            rg = fun(g)
            calls += 1
            ng = norm_of(rg)
            if ng < norm:
                x, r, norm = g, rg, ng
    fresh = False
    central = False
    if jac is None or jac.shape != (r.size, x.size):
        jac = fd_jacobian(x, r)
        fresh = True
    for _ in range(max_iterations):
        if norm < tol:
            return x, jac, calls
        dx = np.linalg.solve(jac, -r)
        x_new = x + dx
        r_new = fun(x_new)
        calls += 1
        norm_new = norm_of(r_new)
        if norm_new < norm / 3.0:  # the Jacobian is good enough: keep it (chord method)
            x, r, norm = x_new, r_new, norm_new
            continue
        if not fresh:  # stale Jacobian: recompute it here and retry
            jac = fd_jacobian(x, r)
            fresh = True
            continue
        halvings = 0
        while not norm_new < norm and halvings < 16:
            dx = 0.5 * dx
            x_new = x + dx
            r_new = fun(x_new)
            calls += 1
            norm_new = norm_of(r_new)
            halvings += 1
        if not norm_new < norm:
            if central:  # no descent even with central differences: round-off floor
                break
            jac = fd_jacobian(x, r, central=True)
            central = True
            continue
        x, r, norm = x_new, r_new, norm_new
        jac = fd_jacobian(x, r)
        fresh = True
    if norm < tol or norm < accept:
        return x, jac, calls
    raise ConvergenceError(
        f"rod: shooting did not converge at t = {t:g} s (scaled tip residual {norm:.3g} after "
        f"{max_iterations} Newton iterations); {CONVERGENCE_HINT}"
    )


def _build_grid(
    tail: Tail, material: Material, acts: Actuators | None, nodes: int
) -> dict[str, Array]:
    """Nodes (uniform + joints + bodies), interval data at the evaluation points."""
    length = tail.length
    extra = [b.s for b in tail.bodies] + list(tail.joints)
    s = np.unique(np.clip(np.concatenate([np.linspace(0.0, length, nodes), extra]), 0.0, length))
    # merge nodes closer than 1e-9 L (a body next to a grid point)
    keep = np.concatenate([[True], np.diff(s) > 1e-9 * length])
    s = s[keep]
    s[-1] = length
    h = np.diff(s)
    n_int = h.size
    # density: the piece holding each interval, evaluated at its two ends
    pieces = tail.density_pieces()
    mid = 0.5 * (s[:-1] + s[1:])
    rho_a = np.empty(2 * n_int)
    for p in pieces:
        inside = (mid >= p.start) & (mid <= p.end)
        for side, pos in ((0, s[:-1]), (1, s[1:])):
            frac = (pos[inside] - p.start) / (p.end - p.start)
            rho_a[2 * np.flatnonzero(inside) + side] = (
                p.rho_start + (p.rho_end - p.rho_start) * frac
            )
    rho_j = rho_a[:, None] * (tail.radius**2 / 4.0) * np.array([1.0, 1.0, 2.0])[None, :]
    n_e = 2 * n_int
    kse = np.tile(material.stiffness_shear_extension(), (n_e, 1))
    kbt = np.tile(material.stiffness_bending_torsion(), (n_e, 1))
    bse = np.tile(material.damping_shear_extension(), (n_e, 1))
    bbt = np.tile(material.damping_bending_torsion(), (n_e, 1))
    if acts is None:
        active = np.zeros((n_e, 0), dtype=np.bool_)
        rpos = np.zeros((0, 2))
    else:
        inside = s[1:, None] <= acts.end[None, :] * (1.0 + 1e-12)  # (n_int, n_a)
        active = np.repeat(inside, 2, axis=0)
        rpos = acts.position.copy()
    mass_n = np.zeros(s.size)
    inertia_n = np.zeros((s.size, 3))
    for b in tail.bodies:
        j = int(np.argmin(np.abs(s - b.s)))
        mass_n[j] += b.mass
        inertia_n[j] += np.array(b.inertia)
    # lumped node masses of core + bodies (for the gravitational energy and guesses)
    core_node = np.zeros(s.size)
    core_node[:-1] += 0.5 * h * rho_a[0::2]
    core_node[1:] += 0.5 * h * rho_a[1::2]
    return {
        "s": s,
        "h": h,
        "rho_a": rho_a,
        "rho_j": rho_j,
        "kse": kse,
        "kbt": kbt,
        "bse": bse,
        "bbt": bbt,
        "active": np.ascontiguousarray(active),
        "rpos": rpos,
        "mass_n": mass_n,
        "inertia_n": inertia_n,
        "mass_node_total": core_node + mass_n,
    }

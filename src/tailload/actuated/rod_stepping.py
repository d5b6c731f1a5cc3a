"""Compiled time stepping of the forward rod model: Newton's method and the step loop.

:func:`newton` solves one step's shooting problem (:func:`tailload.actuated.rod_kernels.shoot_residual`);
:func:`advance` takes a run of time steps: the BDF-alpha history terms, the predictor,
the cables' active set under position control, Newton's method, and the results of
every step. Compiled with numba like :mod:`tailload.actuated.rod_kernels`.

Status codes returned by :func:`advance`: :data:`OK`, or :data:`NO_CONVERGENCE` with
the failing step and its scaled residual.
"""

from __future__ import annotations

import math

import numpy as np

from tailload.actuated.rod_kernels import INTERIOR, jit, shoot_residual, solve_small

OK = 0
NO_CONVERGENCE = 1

#: SHA-256 of ``rod_kernels.py``. numba's disk cache of a function is keyed by its own
#: file's contents only, and this module's kernels hold compiled copies of
#: ``rod_kernels``' functions:
#: this digest makes an edit there recompile them here (``tests/test_forward_solver.py``
#: checks it; update it with every edit of ``rod_kernels.py``).
KERNELS_DIGEST = "0a399a8e6eff027707c3523ae16e6c2fbf729b0d748710f66d6ef6e91608a1ea"

#: Scaled residual below which Newton's method no longer updates its Jacobian by
#: Broyden's formula (nearer the round-off floor the update would spoil it).
BROYDEN_FLOOR = 1e-9

#: Past steps that the predictor extrapolates from (a cubic through four).
PAST = 4

#: Scaled residual that the initial equilibrium solved as step 0 of :func:`advance` must
#: reach (``tailload.actuated.rod.RodModel.statics``'s default tolerance).
STATIC_TOL = 1e-12


@jit
def _residual(xs, args, out):  # pragma: no cover - jitted
    tau_fixed, target, hold, k_len, ends, scales, c0, g, hist_e, hist_n, grid, work, split = args
    starts, ref_rot, compliance = split
    return shoot_residual(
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
    )


@jit
def _fd_jacobian(x, r, args, jac, central):  # pragma: no cover - jitted
    """Forward (or central) differences of the residual at ``x``; returns the calls made."""
    n = x.shape[0]
    xp = x.copy()
    rp = np.empty(r.shape[0])
    rm = np.empty(r.shape[0])
    calls = 0
    for k in range(n):
        step = (1e-6 if central else 1e-9) * max(1.0, abs(x[k]))
        xp[k] = x[k] + step
        _residual(xp, args, rp)
        calls += 1
        if central:
            xp[k] = x[k] - step
            _residual(xp, args, rm)
            calls += 1
            for a in range(r.shape[0]):
                jac[a, k] = (rp[a] - rm[a]) / (2.0 * step)
        else:
            for a in range(r.shape[0]):
                jac[a, k] = (rp[a] - r[a]) / step
        xp[k] = x[k]
    return calls


@jit
def _broyden(jac, dx, r, r_new):  # pragma: no cover - jitted
    """Broyden's rank-one update: ``jac += (r_new - r - jac dx) dx^T / (dx^T dx)``."""
    n = dx.shape[0]
    dd = 0.0
    for k in range(n):
        dd += dx[k] * dx[k]
    if dd == 0.0:
        return
    for a in range(jac.shape[0]):
        acc = r_new[a] - r[a]
        for k in range(n):
            acc -= jac[a, k] * dx[k]
        acc /= dd
        for k in range(n):
            jac[a, k] += acc * dx[k]


@jit
def newton(
    guesses, n_guesses, jac, has_jac, tol, max_iterations, accept, args, x
):  # pragma: no cover
    """Newton's method on the shooting residual, reusing the Jacobian between steps.

    The first guess (rows of ``guesses``) whose residual is small is used (the others
    are tried only when it is not: the best one starts). A step that reduces the
    residual by at least 3x keeps the Jacobian, updated by Broyden's formula while the
    residual is above :data:`BROYDEN_FLOOR`; so does a slower decrease, once a solve or
    when one more step at its rate would reach ``tol``. Else the Jacobian is recomputed
    by forward differences (at the better of the two points), and if a fresh Jacobian
    does not give a 3x decrease either, the Newton step is halved until the residual
    decreases and the Jacobian recomputed there. When no step decreases it, the
    Jacobian is recomputed once by central differences; if that stalls too (the
    round-off floor of a badly conditioned shot), a residual below ``accept`` is
    accepted; ``max_iterations`` spent above ``tol`` is no convergence. A first guess
    whose residual is not finite counts as far off (the others are tried).

    ``jac`` is used when ``has_jac[0]`` and updated in place; the solution goes to
    ``x``. Returns ``(converged, calls, norm, current)``: ``current`` tells whether the
    work arrays hold the shot of ``x``.
    """
    n = x.shape[0]
    r = np.empty(n)
    r_new = np.empty(n)
    dx = np.empty(n)
    x_new = np.empty(n)
    a = np.empty((n, n))
    b = np.empty(n)
    x[:] = guesses[0]
    norm = _residual(x, args, r)
    calls = 1
    current = True
    if not norm <= 1e-3:  # also a shot that is not finite (NaN)
        for i in range(1, n_guesses):
            ng = _residual(guesses[i], args, r_new)
            calls += 1
            current = False
            if ng < norm or (math.isnan(norm) and not math.isnan(ng)):
                x[:] = guesses[i]
                r[:] = r_new
                norm = ng
                current = True
    fresh = False
    central = False
    stalled = False
    slow = 0
    if not has_jac[0]:
        calls += _fd_jacobian(x, r, args, jac, False)
        current = False
        fresh = True
        has_jac[0] = True
    for _ in range(max_iterations):
        if norm < tol:
            return True, calls, norm, current
        a[:, :] = jac
        b[:] = r
        solve_small(a, b, dx)  # dx = -jac^-1 r
        x_new[:] = x + dx
        norm_new = _residual(x_new, args, r_new)
        calls += 1
        current = False
        good = norm_new < norm / 3.0
        if not good and not fresh and norm_new < norm:
            # a slower decrease keeps the Jacobian once, or when one more step at this
            # rate would reach the tolerance (cheaper than a new Jacobian)
            good = slow == 0 or norm_new * (norm_new / norm) < tol
            slow += 1
        if good:  # the Jacobian is good enough: keep it, updated by Broyden's formula
            if norm_new > BROYDEN_FLOOR:
                _broyden(jac, dx, r, r_new)
            x[:] = x_new
            r[:] = r_new
            norm = norm_new
            current = True
            continue
        if not fresh:  # stale Jacobian: recompute it at the better point and retry
            if norm_new < norm:
                x[:] = x_new
                r[:] = r_new
                norm = norm_new
            calls += _fd_jacobian(x, r, args, jac, False)
            fresh = True
            continue
        halvings = 0
        while not norm_new < norm and halvings < 16:
            for k in range(n):
                dx[k] *= 0.5
            x_new[:] = x + dx
            norm_new = _residual(x_new, args, r_new)
            calls += 1
            halvings += 1
        if not norm_new < norm:
            if central:  # no descent even with central differences: round-off floor
                stalled = True
                break
            calls += _fd_jacobian(x, r, args, jac, True)
            central = True
            continue
        x[:] = x_new
        r[:] = r_new
        norm = norm_new
        calls += _fd_jacobian(x, r, args, jac, False)
        fresh = True
    # ``accept`` only at that floor: iterations run out above ``tol`` are no convergence
    return (norm < tol or (stalled and norm < accept)), calls, norm, current


@jit
def actuator_base_wrench(tau, u, v, rpos, out):  # pragma: no cover - jitted
    """The actuators' share ``sum_k tau_k (t_k, r_k x t_k)`` of the base wrench, in ``out``."""
    for c in range(6):
        out[c] = 0.0
    for k in range(tau.shape[0]):
        rx, ry = rpos[k, 0], rpos[k, 1]
        q0 = v[0] - u[2] * ry  # q = v + u x r, r = (rx, ry, 0)
        q1 = v[1] + u[2] * rx
        q2 = v[2] + u[0] * ry - u[1] * rx
        f = tau[k] / math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
        t0, t1, t2 = f * q0, f * q1, f * q2
        out[0] += t0
        out[1] += t1
        out[2] += t2
        out[3] += ry * t2
        out[4] += -rx * t2
        out[5] += rx * t1 - ry * t0


@jit
def record(i, work, hist_n, c0, tau, ends, results):  # pragma: no cover - jitted
    """Store the shot in ``work`` as step ``i`` of ``results`` (see :func:`advance`)."""
    out_p, out_r, out_n, out_m, out_w, out_e, out_len, _res = work
    position, velocity, rotation, ang, force, moment, curv, strain, pvel, pang, act_f, act_d = (
        results
    )
    position[i] = out_p
    velocity[i] = c0 * out_p + hist_n[0]
    rotation[i] = out_r
    ang[i] = out_w
    force[i] = out_n
    moment[i] = out_m
    pvel[i] = out_e[1]
    curv[i] = out_e[2]
    strain[i] = out_e[3]
    pang[i] = out_e[4]
    for k in range(tau.shape[0]):
        act_f[i, k] = tau[k]
        act_d[i, k] = ends[k] - out_len[k]


@jit
def bdf_alpha(dt, alpha):  # pragma: no cover - jitted
    """``(c0, c1, c2, d1)`` of BDF-alpha (``tailload.actuated.rod.bdf_alpha_coefficients``)."""
    return (
        (1.5 + alpha) / (dt * (1.0 + alpha)),
        -2.0 / dt,
        (0.5 + alpha) / (dt * (1.0 + alpha)),
        alpha / (1.0 + alpha),
    )


@jit
def history(coeffs, memory):  # pragma: no cover - jitted
    """History terms ``y^h = c1 y(i-1) + c2 y(i-2) + d1 y_t(i-1)`` into ``memory``."""
    _c0, c1, c2, d1 = coeffs
    y_e, yprev_e, yt_e, y_n, yprev_n, yt_n, hist_e, hist_n = memory[:8]
    hist_e[:] = c1 * y_e + c2 * yprev_e + d1 * yt_e
    hist_n[:] = c1 * y_n + c2 * yprev_n + d1 * yt_n


#: Polynomial extrapolation one step ahead: row ``d`` weighs the last ``d + 1`` steps
#: (newest first) for degree ``d`` (constant, linear, quadratic, cubic).
EXTRAPOLATION = (
    (1.0, 0.0, 0.0, 0.0),
    (2.0, -1.0, 0.0, 0.0),
    (3.0, -3.0, 1.0, 0.0),
    (4.0, -6.0, 4.0, -1.0),
)


@jit
def predict(i, target, position_control, cable, scale_x, rpos, memory, guesses):  # pragma: no cover
    """Three starting points (rows of ``guesses``, scaled) for step ``i``.

    The core's share of the base wrench extrapolated cubically (through the last
    :data:`PAST` steps; of lower degree while fewer steps are past), linearly and as a
    constant, plus the actuators' share of the tensions (extrapolated likewise under
    position control, the target otherwise; an extrapolated cable tension is not negative).
    """
    y_e, past_core, past_tau = memory[0], memory[8], memory[9]
    n_a = target.shape[0]
    tau_q = np.empty(n_a)
    wrench = np.empty(6)
    for q in range(3):
        degree = min(PAST - 1, i - 1) if q == 0 else (1 if q == 1 else 0)
        weights = EXTRAPOLATION[max(degree, 0)]
        for k in range(n_a):
            if position_control:
                tau_q[k] = 0.0
                for j in range(PAST):
                    tau_q[k] += weights[j] * past_tau[j, k]
                if degree > 0 and cable[k] and tau_q[k] < 0.0:
                    tau_q[k] = 0.0
            else:
                tau_q[k] = target[k]
        actuator_base_wrench(tau_q, y_e[2, 0], y_e[3, 0], rpos, wrench)
        for c in range(6):
            core = 0.0
            for j in range(PAST):
                core += weights[j] * past_core[j, c]
            guesses[q, c] = (core + wrench[c]) / scale_x[c]
        for k in range(n_a if position_control else 0):
            guesses[q, 6 + k] = tau_q[k] / scale_x[6 + k]


@jit
def predict_interior(
    i, n_t, results, starts, step_node, ref_rot, scale_x, guesses
):  # pragma: no cover
    """Guesses of the interior shooting nodes' states (multiple shooting) for step ``i``.

    ``p``, ``n``, ``m``, ``w`` extrapolated linearly from the last two steps; the
    rotation is the last step's (``ref_rot``, rotation vector 0).
    """
    position, rotation, ang, force, moment = (
        results[0],
        results[2],
        results[3],
        results[4],
        results[5],
    )
    a = i - 1
    b = i - 2 if i >= 2 else i - 1
    for k in range(1, starts.shape[0] - 1):
        j = step_node[starts[k]]
        col = 6 + n_t + INTERIOR * (k - 1)
        ref_rot[k] = rotation[a, j]
        for c in range(3):
            vals = (
                2.0 * position[a, j, c] - position[b, j, c],
                0.0,
                2.0 * force[a, j, c] - force[b, j, c],
                2.0 * moment[a, j, c] - moment[b, j, c],
                2.0 * ang[a, j, c] - ang[b, j, c],
            )
            for q in range(5):
                for row in range(guesses.shape[0]):
                    guesses[row, col + 3 * q + c] = vals[q] / scale_x[col + 3 * q + c]


@jit
def solve_step(
    target, position_control, c0, solver, g, grid, work, memory, guesses, n_guesses, xs
):  # pragma: no cover
    """Solve one step's shooting problem: Newton's method within the cables' active set.

    Under position control a cable holds its length while it pulls; one that would
    push goes slack, and a slack one that would be too short is held again; Newton's
    method is rerun until the set settles. Returns ``(converged, calls, norm)``; the
    work arrays hold the shot of the solution ``xs``.
    """
    tol, max_iterations, accept, cable, ends, k_len, scales = solver[:7]
    split = (solver[8], solver[9], solver[10])
    hist_e, hist_n, taut, jac, has_jac = memory[6], memory[7], memory[10], memory[11], memory[12]
    out_len = work[6]
    n_a = ends.shape[0]
    length = scales[1]
    hold = np.ones(n_a, dtype=np.bool_)
    out = np.empty(xs.shape[0])
    calls = 0
    norm = math.inf
    current = False
    for _ in range(2 * n_a + 2):
        for k in range(n_a):
            hold[k] = (not cable[k]) or taut[k]
        args = (target, target, hold, k_len, ends, scales, c0, g, hist_e, hist_n, grid, work, split)
        ok, used, norm, current = newton(
            guesses, n_guesses, jac, has_jac, tol, max_iterations, accept, args, xs
        )
        calls += used
        if not ok:
            return False, calls, norm
        if not position_control:
            break
        if not current:
            _residual(xs, args, out)
            calls += 1
            current = True
        changed = False
        for k in range(n_a):
            gap = (ends[k] - target[k]) - out_len[k]
            new = (xs[6 + k] > 0.0) if taut[k] else (gap < -1e-12 * length)
            if new != taut[k]:
                changed = True
            taut[k] = new
        if not changed:
            break
        has_jac[0] = False
        for q in range(guesses.shape[0] - 1, 0, -1):
            guesses[q] = guesses[q - 1]
        guesses[0] = xs
        n_guesses = min(n_guesses + 1, guesses.shape[0])
    if not current:  # leave the converged shot in the work arrays
        _residual(xs, args, out)
        calls += 1
    return True, calls, norm


#: Step lengths (multiples of the time step) that a step failing at its own length
#: is continued from: each solution starts the next, down to the step itself.
CONTINUATION = (16.0, 8.0, 4.0, 2.0, 1.4, 1.0)


@jit
def solve_step_by_continuation(
    target, position_control, dt, alpha, solver, g, grid, work, memory, guesses, xs
):  # pragma: no cover
    """A step that Newton's method did not solve, reached from longer steps.

    The same past states and rates, stepped by ``dt`` times each entry of
    :data:`CONTINUATION`: a longer step is a better conditioned shooting problem
    (slower growth of the solutions along the rod), and each solution is the guess of
    the next, shorter one. Returns ``(converged, calls, norm)`` for the step ``dt``.
    """
    calls = 0
    norm = math.inf
    n_guesses = 3
    has_jac = memory[12]
    for factor in CONTINUATION:
        coeffs = bdf_alpha(factor * dt, alpha)
        history(coeffs, memory)
        has_jac[0] = False
        ok, used, norm = solve_step(
            target,
            position_control,
            coeffs[0],
            solver,
            g,
            grid,
            work,
            memory,
            guesses,
            n_guesses,
            xs,
        )
        calls += used
        if not ok:
            return False, calls, norm
        guesses[0] = xs
        n_guesses = 1
    return True, calls, norm


@jit
def commit(
    i, x, target, position_control, c0, rpos, ends, work, memory, results
):  # pragma: no cover
    """Make the solved step ``i`` (unknowns ``x``, unscaled) the newest past state."""
    (y_e, yprev_e, yt_e, y_n, yprev_n, yt_n, hist_e, hist_n,
     past_core, past_tau) = memory[:10]  # fmt: skip
    out_e = work[5]
    n_a = target.shape[0]
    tau = np.empty(n_a)
    wrench = np.empty(6)
    for k in range(n_a):
        tau[k] = x[6 + k] if position_control else target[k]
    actuator_base_wrench(tau, out_e[2, 0], out_e[3, 0], rpos, wrench)
    for q in range(PAST - 1, 0, -1):
        past_core[q] = past_core[q - 1]
        past_tau[q] = past_tau[q - 1]
    past_core[0] = x[:6] - wrench
    past_tau[0] = tau
    # new values and their time derivatives (y_t = c0 y + y^h)
    yprev_e[:] = y_e
    yprev_n[:] = y_n
    y_e[:] = out_e
    y_n[0] = work[0]
    y_n[1] = c0 * work[0] + hist_n[0]
    y_n[2] = work[4]
    yt_e[:] = c0 * y_e + hist_e
    yt_n[:] = c0 * y_n + hist_n
    record(i, work, hist_n, c0, tau, ends, results)


@jit
def solve_statics(
    target, position_control, solver, g, grid, work, memory, start
):  # pragma: no cover
    """The initial equilibrium under ``target``: statics (``c0 = 0``, no history) by plain
    shooting, Newton's method within the cables' active set from ``start`` (scaled base
    wrench [and tensions]; the cables pulling in it start taut), to :data:`STATIC_TOL`.

    Returns ``(converged, calls, norm, x)`` with the unscaled unknowns ``x``; the work
    arrays hold the shot of ``x``. The memory's history terms are zeroed, its Jacobian unset.
    """
    tol, max_iterations, _accept, cable, ends, k_len, scales, scale_x, starts = solver[:9]
    n_s = start.shape[0]
    plain = np.empty(2, dtype=np.int64)
    plain[0] = 0
    plain[1] = starts[starts.shape[0] - 1]
    static_solver = (
        STATIC_TOL, max_iterations, STATIC_TOL, cable, ends, k_len, scales,
        scale_x[:n_s], plain, solver[9][:1], solver[10],
    )  # fmt: skip
    memory[6][:] = 0.0
    memory[7][:] = 0.0
    taut = memory[10]
    for k in range(taut.shape[0]):
        taut[k] = position_control and start[6 + k] > 0.0
    has_jac = np.zeros(1, dtype=np.bool_)
    static_memory = (
        memory[0], memory[1], memory[2], memory[3], memory[4], memory[5], memory[6],
        memory[7], memory[8], memory[9], taut, np.empty((n_s, n_s)), has_jac,
    )  # fmt: skip
    guesses = np.empty((4, n_s))
    guesses[0] = start
    xs = np.empty(n_s)
    ok, calls, norm = solve_step(
        target, position_control, 0.0, static_solver, g, grid, work, static_memory, guesses, 1, xs
    )
    memory[12][0] = False
    return ok, calls, norm, xs * scale_x[:n_s]


@jit
def rest(x, target, position_control, rpos, ends, work, memory, results):  # pragma: no cover
    """Make the equilibrium in ``work`` (unknowns ``x``, unscaled) step 0: at rest for
    two steps back, every rate zero; the predictor's past wrenches and tensions its own."""
    (y_e, yprev_e, yt_e, y_n, yprev_n, yt_n, hist_e, hist_n,
     past_core, past_tau) = memory[:10]  # fmt: skip
    out_e = work[5]
    out_e[1] = 0.0
    out_e[4] = 0.0
    n_a = target.shape[0]
    tau = np.empty(n_a)
    for k in range(n_a):
        tau[k] = x[6 + k] if position_control else target[k]
    wrench = np.empty(6)
    actuator_base_wrench(tau, out_e[2, 0], out_e[3, 0], rpos, wrench)
    for q in range(PAST):
        past_core[q] = x[:6] - wrench
        past_tau[q] = tau
    y_e[:] = out_e
    yprev_e[:] = out_e
    y_n[0] = work[0]
    y_n[1] = 0.0
    y_n[2] = 0.0
    yprev_n[:] = y_n
    yt_e[:] = 0.0
    yt_n[:] = 0.0
    hist_e[:] = 0.0
    hist_n[:] = 0.0
    record(0, work, hist_n, 0.0, tau, ends, results)


@jit
def advance(
    first,
    last,
    targets,
    position_control,
    dt,
    alpha,
    solver,
    g,
    grid,
    work,
    memory,
    results,
    iters,
    start,
):  # pragma: no cover
    """Take the time steps ``first .. last - 1`` (target of step ``i``: ``targets[i - first]``).

    Step 0 is the initial equilibrium (:func:`solve_statics` from ``start``, then
    :func:`rest`); its failure returns :data:`NO_CONVERGENCE` at step 0 (``start`` is
    unused from step 1 on).

    ``dt`` [s] and ``alpha``: BDF-alpha; ``solver = (tol, max_iterations, accept,
    cable (n_a,) bool, ends (n_a,), k_len (n_a,), scales (2,), scale_x, starts,
    ref_rot, compliance (n_a,))`` with the shooting segments' first nodes ``starts``
    (and the last node), the reference rotations of the interior ones and the
    actuators' axial compliances [m/N] (see
    :func:`tailload.actuated.rod_kernels.shoot_residual`).
    ``memory`` holds what the steps carry: the values at the evaluation points and
    nodes of the last two steps and their rates, the history terms, the predictor's
    past core wrenches and tensions, the cables held taut, the Jacobian and whether
    it is set. Returns ``(status, step, scaled residual)``.
    """
    coeffs = bdf_alpha(dt, alpha)
    cable, scale_x = solver[3], solver[7]
    ends, starts, ref_rot = solver[4], solver[8], solver[9]
    rpos = grid[8]
    n_x = scale_x.shape[0]
    n_t = ends.shape[0] if position_control else 0
    guesses = np.empty((4, n_x))
    xs = np.empty(n_x)
    for i in range(first, last):
        target = targets[i - first]
        if i == 0:
            ok, calls, norm, x0 = solve_statics(
                target, position_control, solver, g, grid, work, memory, start
            )
            if not ok:
                return NO_CONVERGENCE, 0, norm
            iters[0] = calls
            rest(x0, target, position_control, rpos, ends, work, memory, results)
            continue
        history(coeffs, memory)
        predict(i, target, position_control, cable, scale_x, rpos, memory, guesses)
        predict_interior(i, n_t, results, starts, grid[11], ref_rot, scale_x, guesses)
        ok, calls, norm = solve_step(
            target, position_control, coeffs[0], solver, g, grid, work, memory, guesses, 3, xs
        )
        if not ok:
            predict(i, target, position_control, cable, scale_x, rpos, memory, guesses)
            predict_interior(i, n_t, results, starts, grid[11], ref_rot, scale_x, guesses)
            ok, more, norm = solve_step_by_continuation(
                target, position_control, dt, alpha, solver, g, grid, work, memory, guesses, xs
            )
            calls += more
            if not ok:
                return NO_CONVERGENCE, i, norm
        iters[i] = calls
        commit(
            i, xs * scale_x, target, position_control, coeffs[0], rpos, ends, work, memory, results
        )
    return OK, last, 0.0

"""Compiled loop of the loading integrals: kinematics, integrands and sums in one pass.

:func:`tailload.model.loading.internal_loading` spends its time here. For every time
sample the loop walks the segments from the base, computes at each quadrature node the
closed-form kinematics of :mod:`tailload.model.kinematics` (same formulas, same entire
functions :mod:`tailload.model.special_functions`, evaluated one number at a time), forms
the integrands of :mod:`tailload.model.loading` and adds them, weighted, into per-piece
sums; a reverse cumulative sum from the tip then gives the integral beyond every piece
start. A requested section inside a piece adds the exact integral, from the section to
the piece end, of the polynomial interpolating the integrand at the piece's nodes
(weights precomputed by :func:`partial_weights`), so the cost is linear in the number
of sections and independent of where they lie.

The functions are plain Python; :func:`kernels` compiles them with numba
(``cache=True``: the machine code is kept in ``__pycache__`` and reloaded by later
processes) on first use. With the environment variable ``TAILLOAD_NO_NUMBA=1`` they
run uncompiled (slow; for debugging only).

Layout arrays (built once per tail, curvature bound and section set by
:func:`tailload.model.loading._layout`):

- ``seg_len (n_seg,)``, ``node_start (n_seg + 1,)``: nodes of segment ``i`` are
  ``node_start[i]:node_start[i + 1]``, each with local arc length ``node_sigma``,
  weight ``node_weight`` (Gauss weight x rhoA [kg]) and piece ``node_piece``;
- ``piece_node (n_pieces + 1,)``: first node of every piece;
- sections: segment ``sec_seg``, local arc length ``sec_sigma``, first piece wholly
  beyond ``sec_first``, partial piece ``sec_part`` (``-1``: none) with weights
  ``sec_weight (n_s, n_max)``, first body at or beyond ``sec_body``;
- bodies sorted by arc length: segment, local arc length, mass [kg], principal
  inertia ``(n_b, 3)`` [kg m^2].
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["kernels", "partial_weights", "compiled", "workspace"]

Array = NDArray[np.float64]

_SERIES_LIMIT = 4.0  # as tailload.model.special_functions
_SERIES_TERMS = 16
_INV_FACT = tuple(1.0 / math.factorial(m) for m in range(7))


def partial_weights(n: int, u: Array) -> Array:
    """Weights ``W[k, j] = int_{u_k}^{1} l_j(v) dv`` of the Gauss-Legendre Lagrange basis.

    Parameters
    ----------
    n : int
        Number of Gauss-Legendre nodes on ``[-1, 1]``.
    u : ndarray, shape (n_u,)
        Lower limits in ``[-1, 1]``.

    Returns
    -------
    ndarray, shape (n_u, n)
        ``sum_j W[k, j] f(x_j)`` is the integral from ``u_k`` to 1 of the degree
        ``n - 1`` polynomial through ``(x_j, f(x_j))``.

    Notes
    -----
    With the discrete orthogonality of the Legendre polynomials at the nodes,
    ``l_j(v) = w_j sum_k (2k + 1)/2 P_k(x_j) P_k(v)``, and
    ``int_u^1 P_k = (P_{k-1}(u) - P_{k+1}(u)) / (2k + 1)`` for ``k >= 1``
    (``1 - u`` for ``k = 0``), so
    ``W_j(u) = w_j [(1 - u) + sum_{k>=1} P_k(x_j) (P_{k-1}(u) - P_{k+1}(u))] / 2``.
    """
    x, w = np.polynomial.legendre.leggauss(n)
    u = np.asarray(u, dtype=float)
    # Legendre values P_0 .. P_n at u and P_0 .. P_{n-1} at the nodes (three-term recurrence)
    pu = np.empty((n + 1, u.shape[0]))
    px = np.empty((n, n))
    pu[0], px[0] = 1.0, 1.0
    pu[1], px[1] = u, x
    for k in range(1, n):
        pu[k + 1] = ((2 * k + 1) * u * pu[k] - k * pu[k - 1]) / (k + 1)
        if k + 1 < n:
            px[k + 1] = ((2 * k + 1) * x * px[k] - k * px[k - 1]) / (k + 1)
    inner = (1.0 - u)[:, None] + np.einsum("kj,ku->uj", px[1:], pu[:-2] - pu[2:])
    return 0.5 * w[None, :] * inner


# -- the loop (plain Python, compiled by kernels()) ---------------------------------------


def _angle_functions(x, f):  # type: ignore[no-untyped-def]
    """``F_0 .. F_6`` at ``x = theta^2`` into ``f`` (as tailload.model.special_functions)."""
    if x < _SERIES_LIMIT:
        for m in (5, 6):
            acc = 1.0
            for n in range(_SERIES_TERMS, 0, -1):
                acc = 1.0 - x * acc / ((2 * n + m) * (2 * n + m - 1))
            f[m] = acc * _INV_FACT[m]
        for m in range(4, -1, -1):
            f[m] = _INV_FACT[m] - x * f[m + 2]
    else:
        theta = math.sqrt(x)
        f[0] = math.cos(theta)
        f[1] = math.sin(theta) / theta
        for m in range(2, 7):
            f[m] = (_INV_FACT[m - 2] - f[m - 2]) / x


def _local(k, seg, sigma, want_e, f, out):  # type: ignore[no-untyped-def]
    """Segment-local kinematics (tailload.model.kinematics._local) at one node into ``out``.

    ``k`` is the curvature state of the sample, ``(3, n_seg, 2)``: curvature, rate,
    acceleration. ``out``: d (0:3), d_t (3:6), d_tt (6:9), tangent (9:12), w_loc (12:15),
    w_loc,t (15:18), rows of E (18:27, when ``want_e``).
    """
    beta, gamma = k[0, seg, 0], k[0, seg, 1]
    beta_t, gamma_t = k[1, seg, 0], k[1, seg, 1]
    beta_tt, gamma_tt = k[2, seg, 0], k[2, seg, 1]
    sg = sigma
    a, b = -gamma * sg, beta * sg
    a_t, b_t = -gamma_t * sg, beta_t * sg
    a_tt, b_tt = -gamma_tt * sg, beta_tt * sg
    x = a * a + b * b
    e = a * a_t + b * b_t
    e_t = a_t * a_t + b_t * b_t + a * a_tt + b * b_tt
    x_t, x_tt = 2.0 * e, 2.0 * e_t
    _angle_functions(x, f)
    f1_x = 0.5 * (f[3] - f[2])
    f2_x = 0.5 * (2.0 * f[4] - f[3])
    f3_x = 0.5 * (3.0 * f[5] - f[4])
    f1_xx = 0.25 * (f[3] - 3.0 * f[4] + 3.0 * f[5])
    f2_xx = 0.25 * (f[4] - 5.0 * f[5] + 8.0 * f[6])
    A, B, C = f[1], f[2], f[3]
    A_t, B_t, C_t = f1_x * x_t, f2_x * x_t, f3_x * x_t
    A_tt = f1_xx * x_t * x_t + f1_x * x_tt
    B_tt = f2_xx * x_t * x_t + f2_x * x_tt
    out[0] = sg * (B * b)
    out[1] = sg * (-B * a)
    out[2] = sg * A
    out[3] = sg * (B_t * b + B * b_t)
    out[4] = -sg * (B_t * a + B * a_t)
    out[5] = sg * A_t
    out[6] = sg * (B_tt * b + 2.0 * B_t * b_t + B * b_tt)
    out[7] = -sg * (B_tt * a + 2.0 * B_t * a_t + B * a_tt)
    out[8] = sg * A_tt
    out[9] = A * b
    out[10] = -A * a
    out[11] = f[0]
    c = a * b_t - b * a_t
    c_t = a * b_tt - b * a_tt
    gx = a * e - a_t * x
    gy = b * e - b_t * x
    gx_t = a_t * e + a * e_t - a_tt * x - a_t * x_t
    gy_t = b_t * e + b * e_t - b_tt * x - b_t * x_t
    out[12] = a_t + C * gx
    out[13] = b_t + C * gy
    out[14] = B * c
    out[15] = a_tt + C_t * gx + C * gx_t
    out[16] = b_tt + C_t * gy + C * gy_t
    out[17] = B_t * c + B * c_t
    if want_e:
        ab = B * a * b
        out[18] = 1.0 - B * b * b
        out[19] = ab
        out[20] = A * b
        out[21] = ab
        out[22] = 1.0 - B * a * a
        out[23] = -A * a
        out[24] = -A * b
        out[25] = A * a
        out[26] = f[0]


def _rot(r, v0, v1, v2, out, o):  # type: ignore[no-untyped-def]
    """``out[o:o+3] = R v`` for R (3, 3)."""
    out[o] = r[0, 0] * v0 + r[0, 1] * v1 + r[0, 2] * v2
    out[o + 1] = r[1, 0] * v0 + r[1, 1] * v1 + r[1, 2] * v2
    out[o + 2] = r[2, 0] * v0 + r[2, 1] * v1 + r[2, 2] * v2


def _cross_into(a0, a1, a2, b0, b1, b2, out, o):  # type: ignore[no-untyped-def]
    out[o] = a1 * b2 - a2 * b1
    out[o + 1] = a2 * b0 - a0 * b2
    out[o + 2] = a0 * b1 - a1 * b0


def _global(fr, loc, want_v, g):  # type: ignore[no-untyped-def]
    """Base-frame kinematics of a node from the segment start frame ``fr`` and ``loc``.

    ``fr``: R (0:9 row-major), p (9:12), v (12:15), a (15:18), w (18:21), w_t (21:24).
    Writes into ``g``: p (0:3), a (3:6), w (6:9), w_t (9:12), tangent (12:15), v (15:18,
    when ``want_v``); scratch 18:36.
    """
    r = fr[0:9].reshape((3, 3))
    _rot(r, loc[0], loc[1], loc[2], g, 18)  # rd
    _rot(r, loc[3], loc[4], loc[5], g, 21)  # rdt
    _rot(r, loc[12], loc[13], loc[14], g, 24)  # rw
    _rot(r, loc[6], loc[7], loc[8], g, 27)  # R d_tt
    _rot(r, loc[15], loc[16], loc[17], g, 30)  # R w_t
    w0, w1, w2 = fr[18], fr[19], fr[20]
    _cross_into(w0, w1, w2, g[18], g[19], g[20], g, 33)  # w x rd
    for c in range(3):
        g[c] = fr[9 + c] + g[18 + c]
    # a = a0 + wt0 x rd + w0 x (w0 x rd) + 2 w0 x rdt + R d_tt (summed in this order)
    wt0, wt1, wt2 = fr[21], fr[22], fr[23]
    wrd0, wrd1, wrd2 = g[33], g[34], g[35]
    rd0, rd1, rd2 = g[18], g[19], g[20]
    rt0, rt1, rt2 = g[21], g[22], g[23]
    wrdt0 = w1 * rt2 - w2 * rt1
    wrdt1 = w2 * rt0 - w0 * rt2
    wrdt2 = w0 * rt1 - w1 * rt0
    g[3] = (
        fr[15]
        + (wt1 * rd2 - wt2 * rd1)
        + (w1 * wrd2 - w2 * wrd1)
        + wrdt0
        + wrdt0
        + g[27]
    )
    g[4] = (
        fr[16]
        + (wt2 * rd0 - wt0 * rd2)
        + (w2 * wrd0 - w0 * wrd2)
        + wrdt1
        + wrdt1
        + g[28]
    )
    g[5] = (
        fr[17]
        + (wt0 * rd1 - wt1 * rd0)
        + (w0 * wrd1 - w1 * wrd0)
        + wrdt2
        + wrdt2
        + g[29]
    )
    rw0, rw1, rw2 = g[24], g[25], g[26]
    g[6] = w0 + rw0
    g[7] = w1 + rw1
    g[8] = w2 + rw2
    g[9] = wt0 + (w1 * rw2 - w2 * rw1) + g[30]
    g[10] = wt1 + (w2 * rw0 - w0 * rw2) + g[31]
    g[11] = wt2 + (w0 * rw1 - w1 * rw0) + g[32]
    _rot(r, loc[9], loc[10], loc[11], g, 12)
    if want_v:
        g[15] = fr[12] + wrd0 + rt0
        g[16] = fr[13] + wrd1 + rt1
        g[17] = fr[14] + wrd2 + rt2


def _advance(fr, loc, g, fnew):  # type: ignore[no-untyped-def]
    """The frame at the segment end: ``fnew`` from ``fr``, ``loc`` (with E) and ``g``."""
    for i in range(3):
        for j in range(3):
            fnew[3 * i + j] = (
                fr[3 * i] * loc[18 + j] + fr[3 * i + 1] * loc[21 + j] + fr[3 * i + 2] * loc[24 + j]
            )
    for c in range(3):
        fnew[9 + c] = g[c]
        fnew[12 + c] = g[15 + c]
        fnew[15 + c] = g[3 + c]
        fnew[18 + c] = g[6 + c]
        fnew[21 + c] = g[9 + c]


def _sample(
    k,
    gravity,
    c_rot,
    seg_len,
    node_start,
    node_sigma,
    node_weight,
    node_piece,
    piece_node,
    sec_seg,
    sec_sigma,
    sec_first,
    sec_part,
    sec_weight,
    sec_body,
    mass_beyond,
    body_seg,
    body_sigma,
    body_mass,
    body_inertia,
    ws_vals,
    ws_pieces,
    ws_bodies,
    ws_pos,
    scratch,
    fg,
    fi,
    mg,
    mi,
    tip_v,
):  # type: ignore[no-untyped-def]
    """Loads of one time sample: ``fg, fi, mg, mi`` ``(n_s, 3)`` and tip velocity ``(3,)``."""
    n_seg = seg_len.shape[0]
    n_pieces = piece_node.shape[0] - 1
    n_b = body_seg.shape[0]
    n_s = sec_seg.shape[0]
    f = scratch[0:7]
    loc = scratch[7:34]
    g = scratch[34:70]
    fr = scratch[70:94]
    fnew = scratch[94:118]
    tot = scratch[118:126]
    bw = scratch[126:129]
    bwt = scratch[129:132]
    sw = scratch[132:135]
    swt = scratch[135:138]
    fr[:] = 0.0
    fr[0] = 1.0
    fr[4] = 1.0
    fr[8] = 1.0
    ws_pieces[:, :] = 0.0
    for i in range(n_seg):
        for j in range(node_start[i], node_start[i + 1]):
            _local(k, i, node_sigma[j], False, f, loc)
            _global(fr, loc, False, g)
            p0, p1, p2 = g[0], g[1], g[2]
            a0, a1, a2 = g[3], g[4], g[5]
            om0, om1, om2 = g[6], g[7], g[8]
            ot0, ot1, ot2 = g[9], g[10], g[11]
            t0, t1, t2 = g[12], g[13], g[14]
            tw_t = t0 * ot0 + t1 * ot1 + t2 * ot2
            tw = t0 * om0 + t1 * om1 + t2 * om2
            wt_0 = om1 * t2 - om2 * t1
            wt_1 = om2 * t0 - om0 * t2
            wt_2 = om0 * t1 - om1 * t0
            v = ws_vals[j]
            v[0] = a0
            v[1] = a1
            v[2] = a2
            v[3] = (p1 * a2 - p2 * a1) + c_rot * (ot0 + t0 * tw_t + tw * wt_0)
            v[4] = (p2 * a0 - p0 * a2) + c_rot * (ot1 + t1 * tw_t + tw * wt_1)
            v[5] = (p0 * a1 - p1 * a0) + c_rot * (ot2 + t2 * tw_t + tw * wt_2)
            v[6] = p1
            v[7] = p2
            w = node_weight[j]
            s = ws_pieces[node_piece[j]]
            for c in range(8):
                s[c] += w * v[c]
        for j in range(n_s):
            if sec_seg[j] == i:
                _local(k, i, sec_sigma[j], False, f, loc)
                _global(fr, loc, False, g)
                ws_pos[j, 0] = g[0]
                ws_pos[j, 1] = g[1]
                ws_pos[j, 2] = g[2]
        for b in range(n_b):
            if body_seg[b] == i:
                _local(k, i, body_sigma[b], True, f, loc)
                _global(fr, loc, False, g)
                # rotation R = R_i E, then h = R I R^T w_t + w x (R I R^T w)
                for r in range(3):
                    for c in range(3):
                        fnew[3 * r + c] = (
                            fr[3 * r] * loc[18 + c]
                            + fr[3 * r + 1] * loc[21 + c]
                            + fr[3 * r + 2] * loc[24 + c]
                        )
                m = body_mass[b]
                q = ws_bodies[b]
                for c in range(3):  # body-frame components R^T w, R^T w_t, scaled by I
                    bw[c] = body_inertia[b, c] * (
                        fnew[c] * g[6] + fnew[3 + c] * g[7] + fnew[6 + c] * g[8]
                    )
                    bwt[c] = body_inertia[b, c] * (
                        fnew[c] * g[9] + fnew[3 + c] * g[10] + fnew[6 + c] * g[11]
                    )
                for r in range(3):
                    sw[r] = fnew[3 * r] * bw[0] + fnew[3 * r + 1] * bw[1] + fnew[3 * r + 2] * bw[2]
                    swt[r] = (
                        fnew[3 * r] * bwt[0] + fnew[3 * r + 1] * bwt[1] + fnew[3 * r + 2] * bwt[2]
                    )
                qg = m * gravity
                q[0] = qg  # gravity force m g x (components 1, 2 zero)
                q[1] = m * g[3]
                q[2] = m * g[4]
                q[3] = m * g[5]
                # p x (qg, 0, 0) = (0, p_z qg, -p_y qg)
                q[4] = g[2] * qg
                q[5] = -g[1] * qg
                q[6] = (g[1] * q[3] - g[2] * q[2]) + swt[0] + (g[7] * sw[2] - g[8] * sw[1])
                q[7] = (g[2] * q[1] - g[0] * q[3]) + swt[1] + (g[8] * sw[0] - g[6] * sw[2])
                q[8] = (g[0] * q[2] - g[1] * q[1]) + swt[2] + (g[6] * sw[1] - g[7] * sw[0])
        # the frame at the segment end (velocity too: the tip speed)
        _local(k, i, seg_len[i], True, f, loc)
        _global(fr, loc, True, g)
        _advance(fr, loc, g, fnew)
        fr[:] = fnew
    for c in range(3):
        tip_v[c] = fr[12 + c]
    # integrals beyond every piece start, from the tip
    for p in range(n_pieces - 1, -1, -1):
        for c in range(8):
            ws_pieces[p, c] += ws_pieces[p + 1, c]
    for b in range(n_b - 2, -1, -1):
        for c in range(9):
            ws_bodies[b, c] += ws_bodies[b + 1, c]
    for j in range(n_s):
        for c in range(8):
            tot[c] = ws_pieces[sec_first[j], c]
        p = sec_part[j]
        if p >= 0:
            n0 = piece_node[p]
            for q in range(piece_node[p + 1] - n0):
                w = sec_weight[j, q]
                v = ws_vals[n0 + q]
                for c in range(8):
                    tot[c] += w * v[c]
        ng0 = -gravity * mass_beyond[j]
        ni0, ni1, ni2 = -tot[0], -tot[1], -tot[2]
        bi0, bi1, bi2 = tot[3], tot[4], tot[5]
        bg1, bg2 = gravity * tot[7], -gravity * tot[6]
        bg0 = 0.0
        fb = sec_body[j]
        if fb < n_b:
            q = ws_bodies[fb]
            ng0 = ng0 - q[0]
            ni0, ni1, ni2 = ni0 - q[1], ni1 - q[2], ni2 - q[3]
            bg1, bg2 = bg1 + q[4], bg2 + q[5]
            bi0, bi1, bi2 = bi0 + q[6], bi1 + q[7], bi2 + q[8]
        x0, x1, x2 = ws_pos[j, 0], ws_pos[j, 1], ws_pos[j, 2]
        # m = -big - p x n, with n_grv = (ng0, 0, 0)
        fg[j, 0] = ng0 + 0.0
        fg[j, 1] = 0.0
        fg[j, 2] = 0.0
        fi[j, 0] = ni0 + 0.0
        fi[j, 1] = ni1 + 0.0
        fi[j, 2] = ni2 + 0.0
        mg[j, 0] = -bg0 + 0.0
        mg[j, 1] = -bg1 - x2 * ng0 + 0.0
        mg[j, 2] = -bg2 + x1 * ng0 + 0.0
        mi[j, 0] = -bi0 - (x1 * ni2 - x2 * ni1) + 0.0
        mi[j, 1] = -bi1 - (x2 * ni0 - x0 * ni2) + 0.0
        mi[j, 2] = -bi2 - (x0 * ni1 - x1 * ni0) + 0.0


def workspace(lay: tuple) -> tuple:
    """Scratch arrays of the loop for a layout ``lay`` (see the module notes)."""
    n_nodes, n_pieces = lay[4].shape[0], lay[7].shape[0] - 1
    n_b, n_s = lay[15].shape[0], lay[8].shape[0]
    return (
        np.empty((max(n_nodes, 1), 8)),
        np.zeros((n_pieces + 1, 8)),
        np.zeros((n_b + 1, 9)),
        np.zeros((n_s, 3)),
        np.zeros(138),
    )


def _loads_from_state(curv, rate, acc, lay, ws, fg, fi, mg, mi, tip_v):  # type: ignore[no-untyped-def]
    """Loads at every sample of a curvature state ``(n_t, n_seg, 2)`` (any trajectory)."""
    n_t, n_seg = curv.shape[0], curv.shape[1]
    k = np.empty((3, n_seg, 2))
    for t in range(n_t):
        k[0] = curv[t]
        k[1] = rate[t]
        k[2] = acc[t]
        ws[2][:, :] = 0.0
        _sample(k, *lay, *ws, fg[t], fi[t], mg[t], mi[t], tip_v[t])


def _loads_from_waypoints(times, edges, dur, wp, lay, ws, fg, fi, mg, mi, tip_v):  # type: ignore[no-untyped-def]
    """Loads of a waypoint trajectory (quintic blends evaluated here, as its ``evaluate``)."""
    n_t = times.shape[0]
    n_seg = wp.shape[0]
    n_span = dur.shape[0]
    k = np.empty((3, n_seg, 2))
    for t in range(n_t):
        tt = times[t]
        # span = searchsorted(edges, t, side="right") - 1, clipped to [0, n_span - 1]
        span = np.searchsorted(edges, tt, side="right") - 1
        span = min(max(span, 0), n_span - 1)
        tau = min(max((tt - edges[span]) / dur[span], 0.0), 1.0)
        tau2 = tau * tau
        h = tau2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
        dh = 30.0 * tau2 * (1.0 + tau * (-2.0 + tau))
        ddh = 60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau))
        inv_t = 1.0 / dur[span]
        for i in range(n_seg):
            for c in range(2):
                q0 = wp[i, span, c]
                dq = wp[i, span + 1, c] - q0
                k[0, i, c] = q0 + dq * h
                k[1, i, c] = dq * dh * inv_t
                k[2, i, c] = dq * ddh * inv_t * inv_t
        ws[2][:, :] = 0.0
        _sample(k, *lay, *ws, fg[t], fi[t], mg[t], mi[t], tip_v[t])


_COMPILED: dict[str, Callable[..., Any]] = {}


def compiled() -> bool:
    """Whether the loop runs compiled (numba available and ``TAILLOAD_NO_NUMBA`` unset)."""
    return not os.environ.get("TAILLOAD_NO_NUMBA")


def kernels() -> dict[str, Callable[..., Any]]:
    """``{"state": ..., "waypoints": ...}``: the loops, compiled on first use.

    Compilation takes a few seconds once per installation (numba's ``cache=True``
    keeps the machine code); later processes load it in a fraction of a second.
    """
    if _COMPILED:
        return _COMPILED
    funcs: dict[str, Callable[..., Any]] = {
        "state": _loads_from_state,
        "waypoints": _loads_from_waypoints,
    }
    if compiled():
        import numba

        jit = numba.njit(cache=True, fastmath=False, error_model="numpy")
        g = globals()
        for name in (
            "_angle_functions",
            "_local",
            "_rot",
            "_cross_into",
            "_global",
            "_advance",
            "_sample",
        ):
            g[name] = jit(g[name])
        funcs = {"state": jit(_loads_from_state), "waypoints": jit(_loads_from_waypoints)}
    _COMPILED.update(funcs)
    return _COMPILED

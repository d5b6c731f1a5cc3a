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

The fixed base runs :func:`_run_vector`, which computes each segment's nodes (and, four or
more in order, its sections' positions) several at a time and otherwise does what the
scalar loop :func:`_run` (kept as its reference) does, in the same order, but for a
section's sum over the part of its piece beyond it: :func:`_partial_sums` takes it in
vector lanes (compiled allowing reassociation: the same sums to round-off), and a run of
eight or more sections inside one 16-node piece has its sums taken together by
:func:`_partial_block`, 16 sections at a time, 128 running sums held in vector registers
(:mod:`tailload.model.loading_tiles`; each sum in the scalar loop's order). The loads are
then written run by run of sections sharing their first piece beyond and their first
body beyond (:func:`_output_runs`), eight sections per instruction in runs of eight or
more (:func:`_output_tiles`), else one by one (:func:`_section_outputs`). Together the two
make the internal loads 1.6x faster at 301 sections and 1.5x at 101 than the same steps
written as Python loops for the compiler (the same numbers, bit for bit, on the paper's
mode M4). A moving base
frame runs :func:`_run_moving_vector` instead, the same arrangement (its sections'
positions one by one) of the scalar loop :func:`_run_moving` (its reference; the
fixed-base loops are untouched, so without a base motion the results are bit for bit
those of a fixed base): per sample the base motion ``(Omega, dOmega, a0, g_B)``, per node the relative
velocity too, so that the integrands use the absolute acceleration and rates
(:func:`_absolute`), and the sums carry the first moment for a gravity vector in any
direction (``docs/conventions.md``, "Moving base").

The functions are plain Python; :func:`kernels` compiles them with numba
(``cache=True``: the machine code is kept in ``__pycache__`` and reloaded by later
processes) on first use, allowing fused multiply-adds (results then differ from the
uncompiled loop and from :mod:`tailload.model.loading_reference` by round-off only). With
the environment variable ``TAILLOAD_NO_NUMBA=1`` they run uncompiled (slow; for debugging
only). The loops over samples (:func:`_samples` and its three siblings) are compiled without
numba's reference counting, which would otherwise count atomically every array each sample
hands to the inlined helpers (a quarter to a third of the loop's time): they allocate nothing, the
entry points :func:`_run`, :func:`_run_moving`, :func:`_run_vector`,
:func:`_run_moving_vector` own their arrays.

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

import functools
import math
import os
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tailload.model.tail import _CONTINUITY_RTOL
from tailload.native import ahead

__all__ = [
    "kernels",
    "vector_kernels",
    "reference_kernels",
    "partial_weights",
    "compiled",
    "pack",
    "with_waypoints",
]

Array = NDArray[np.float64]

_SERIES_LIMIT = 4.0  # as tailload.model.special_functions
_SERIES_TERMS = 16
_INV_FACT = tuple(1.0 / math.factorial(m) for m in range(7))
#: Terms of the power series kept here: ``4^12 / 29! < 1e-21 F_6(4)``, below round-off
_KERNEL_TERMS = 12
#: Power-series coefficients ``(-1)^n / (2n + m)!`` of F_5 and F_6 (rows), n = 0 .. 11
_COEF = np.array(
    [[(-1.0) ** n / math.factorial(2 * n + m) for n in range(_KERNEL_TERMS)] for m in (5, 6)]
)


def _series(r, x, x2, x4, x8):
    """``sum_{n=0}^{11} c[n] x^n``, ``c = _COEF[r]``, by Estrin's scheme (short chains)."""
    c = _COEF
    b0 = c[r, 0] + c[r, 1] * x
    b1 = c[r, 2] + c[r, 3] * x
    b2 = c[r, 4] + c[r, 5] * x
    b3 = c[r, 6] + c[r, 7] * x
    b4 = c[r, 8] + c[r, 9] * x
    b5 = c[r, 10] + c[r, 11] * x
    d0 = b0 + b1 * x2
    d1 = b2 + b3 * x2
    d2 = b4 + b5 * x2
    return (d0 + d1 * x4) + d2 * x8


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
    w, px = _legendre_nodes(n)
    u = np.asarray(u, dtype=float)
    # Legendre values P_0 .. P_n at u (three-term recurrence)
    pu = np.empty((n + 1, u.shape[0]))
    pu[0] = 1.0
    pu[1] = u
    for k in range(1, n):
        pu[k + 1] = ((2 * k + 1) * u * pu[k] - k * pu[k - 1]) / (k + 1)
    inner = (1.0 - u)[:, None] + np.einsum("kj,ku->uj", px[1:], pu[:-2] - pu[2:])
    return 0.5 * w[None, :] * inner


@functools.lru_cache(maxsize=16)
def _legendre_nodes(n: int) -> tuple[Array, Array]:
    """Gauss-Legendre weights ``w_j`` (n,) and ``P_0 .. P_{n-1}`` at the nodes (n, n).

    Cached (read-only): ``leggauss`` costs about 0.5 ms, and a layout with sections
    inside its pieces asks for the same ``n`` once per section.
    """
    x, w = np.polynomial.legendre.leggauss(n)
    px = np.empty((n, n))
    px[0] = 1.0
    if n > 1:
        px[1] = x
    for k in range(1, n - 1):
        px[k + 1] = ((2 * k + 1) * x * px[k] - k * px[k - 1]) / (k + 1)
    w.setflags(write=False)
    px.setflags(write=False)
    return w, px


def _angle_series(x):
    """``F_0 .. F_6`` at ``x = theta^2 < _SERIES_LIMIT`` (the power series of
    :func:`_angle_functions`), without a branch."""
    x2 = x * x
    x4 = x2 * x2
    x8 = x4 * x4
    f5 = _series(0, x, x2, x4, x8)
    f6 = _series(1, x, x2, x4, x8)
    f4 = _INV_FACT[4] - x * f6
    f3 = _INV_FACT[3] - x * f5
    f2 = _INV_FACT[2] - x * f4
    f1 = 1.0 - x * f3
    f0 = 1.0 - x * f2
    return f0, f1, f2, f3, f4, f5, f6


def _angle_functions(x):
    """``F_0 .. F_6`` at ``x = theta^2`` (the scheme of tailload.model.special_functions)."""
    if x < _SERIES_LIMIT:
        return _angle_series(x)
    else:
        theta = math.sqrt(x)
        f0 = math.cos(theta)
        f1 = math.sin(theta) / theta
        f2 = (1.0 - f0) / x
        f3 = (1.0 - f1) / x
        f4 = (_INV_FACT[2] - f2) / x
        f5 = (_INV_FACT[3] - f3) / x
        f6 = (_INV_FACT[4] - f4) / x
    return f0, f1, f2, f3, f4, f5, f6


def _local(k, seg, sg):
    """Segment-local kinematics (tailload.model.kinematics._local) at local arc length ``sg``.

    ``k`` is the curvature state of the sample, ``(3, n_seg, 2)``: curvature, rate,
    acceleration. Returns d, d_t, d_tt, the tangent, w_loc, w_loc,t (3 values each),
    then ``A = F_1``, ``B = F_2``, ``F_0``, ``a``, ``b`` for :func:`_local_rotation`.
    """
    return _local_state(
        k[0, seg, 0],
        k[0, seg, 1],
        k[1, seg, 0],
        k[1, seg, 1],
        k[2, seg, 0],
        k[2, seg, 1],
        sg,
        False,
    )


def _local_state(beta, gamma, beta_t, gamma_t, beta_tt, gamma_tt, sg, series):
    """:func:`_local` with the curvature state as numbers.

    ``series``: :func:`_angle_series` instead of :func:`_angle_functions` (branch-free,
    only for ``theta^2 < _SERIES_LIMIT``); a constant at every call, so the compiled loop
    keeps one of the two.
    """
    a, b = -gamma * sg, beta * sg
    a_t, b_t = -gamma_t * sg, beta_t * sg
    a_tt, b_tt = -gamma_tt * sg, beta_tt * sg
    x = a * a + b * b
    e = a * a_t + b * b_t
    e_t = a_t * a_t + b_t * b_t + a * a_tt + b * b_tt
    x_t, x_tt = 2.0 * e, 2.0 * e_t
    f0, f1, f2, f3, f4, f5, f6 = _angle_series(x) if series else _angle_functions(x)
    f1_x = 0.5 * (f3 - f2)
    f2_x = 0.5 * (2.0 * f4 - f3)
    f3_x = 0.5 * (3.0 * f5 - f4)
    f1_xx = 0.25 * (f3 - 3.0 * f4 + 3.0 * f5)
    f2_xx = 0.25 * (f4 - 5.0 * f5 + 8.0 * f6)
    A, B, C = f1, f2, f3
    A_t, B_t, C_t = f1_x * x_t, f2_x * x_t, f3_x * x_t
    A_tt = f1_xx * x_t * x_t + f1_x * x_tt
    B_tt = f2_xx * x_t * x_t + f2_x * x_tt
    c = a * b_t - b * a_t
    c_t = a * b_tt - b * a_tt
    gx = a * e - a_t * x
    gy = b * e - b_t * x
    gx_t = a_t * e + a * e_t - a_tt * x - a_t * x_t
    gy_t = b_t * e + b * e_t - b_tt * x - b_t * x_t
    return (
        sg * (B * b),
        sg * (-B * a),
        sg * A,
        sg * (B_t * b + B * b_t),
        -sg * (B_t * a + B * a_t),
        sg * A_t,
        sg * (B_tt * b + 2.0 * B_t * b_t + B * b_tt),
        -sg * (B_tt * a + 2.0 * B_t * a_t + B * a_tt),
        sg * A_tt,
        A * b,
        -A * a,
        f0,
        a_t + C * gx,
        b_t + C * gy,
        B * c,
        a_tt + C_t * gx + C * gx_t,
        b_tt + C_t * gy + C * gy_t,
        B_t * c + B * c_t,
        A,
        B,
        f0,
        a,
        b,
    )


def _local_rotation(A, B, f0, a, b):
    """Rows of the local rotation ``E = I + F_1 H + F_2 H^2``, row-major (9 values)."""
    ab = B * a * b
    return (1.0 - B * b * b, ab, A * b, ab, 1.0 - B * a * a, -A * a, -A * b, A * a, f0)


def _global(fr, lc):
    """Base-frame p, p_tt, w, w_t, tangent (3 each) from the start frame ``fr`` and ``lc``.

    ``fr``: R (0:9 row-major), p (9:12), v (12:15), a (15:18), w (18:21), w_t (21:24);
    ``lc``: the values of :func:`_local`.
    """
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = (
        fr[0],
        fr[1],
        fr[2],
        fr[3],
        fr[4],
        fr[5],
        fr[6],
        fr[7],
        fr[8],
    )
    rd0 = r0 * lc[0] + r1 * lc[1] + r2 * lc[2]
    rd1 = r3 * lc[0] + r4 * lc[1] + r5 * lc[2]
    rd2 = r6 * lc[0] + r7 * lc[1] + r8 * lc[2]
    rt0 = r0 * lc[3] + r1 * lc[4] + r2 * lc[5]
    rt1 = r3 * lc[3] + r4 * lc[4] + r5 * lc[5]
    rt2 = r6 * lc[3] + r7 * lc[4] + r8 * lc[5]
    ra0 = r0 * lc[6] + r1 * lc[7] + r2 * lc[8]
    ra1 = r3 * lc[6] + r4 * lc[7] + r5 * lc[8]
    ra2 = r6 * lc[6] + r7 * lc[7] + r8 * lc[8]
    tg0 = r0 * lc[9] + r1 * lc[10] + r2 * lc[11]
    tg1 = r3 * lc[9] + r4 * lc[10] + r5 * lc[11]
    tg2 = r6 * lc[9] + r7 * lc[10] + r8 * lc[11]
    rw0 = r0 * lc[12] + r1 * lc[13] + r2 * lc[14]
    rw1 = r3 * lc[12] + r4 * lc[13] + r5 * lc[14]
    rw2 = r6 * lc[12] + r7 * lc[13] + r8 * lc[14]
    rz0 = r0 * lc[15] + r1 * lc[16] + r2 * lc[17]
    rz1 = r3 * lc[15] + r4 * lc[16] + r5 * lc[17]
    rz2 = r6 * lc[15] + r7 * lc[16] + r8 * lc[17]
    w0, w1, w2 = fr[18], fr[19], fr[20]
    wt0, wt1, wt2 = fr[21], fr[22], fr[23]
    wrd0 = w1 * rd2 - w2 * rd1
    wrd1 = w2 * rd0 - w0 * rd2
    wrd2 = w0 * rd1 - w1 * rd0
    wrdt0 = w1 * rt2 - w2 * rt1
    wrdt1 = w2 * rt0 - w0 * rt2
    wrdt2 = w0 * rt1 - w1 * rt0
    # a = a0 + wt0 x rd + w0 x (w0 x rd) + 2 w0 x rdt + R d_tt (summed in this order)
    a0 = fr[15] + (wt1 * rd2 - wt2 * rd1) + (w1 * wrd2 - w2 * wrd1) + wrdt0 + wrdt0 + ra0
    a1 = fr[16] + (wt2 * rd0 - wt0 * rd2) + (w2 * wrd0 - w0 * wrd2) + wrdt1 + wrdt1 + ra1
    a2 = fr[17] + (wt0 * rd1 - wt1 * rd0) + (w0 * wrd1 - w1 * wrd0) + wrdt2 + wrdt2 + ra2
    return (
        fr[9] + rd0,
        fr[10] + rd1,
        fr[11] + rd2,
        a0,
        a1,
        a2,
        w0 + rw0,
        w1 + rw1,
        w2 + rw2,
        wt0 + (w1 * rw2 - w2 * rw1) + rz0,
        wt1 + (w2 * rw0 - w0 * rw2) + rz1,
        wt2 + (w0 * rw1 - w1 * rw0) + rz2,
        tg0,
        tg1,
        tg2,
    )


def _global_velocity(fr, lc):
    """``v = v_i + w_i x R_i d + R_i d_t`` (3 values)."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = (
        fr[0],
        fr[1],
        fr[2],
        fr[3],
        fr[4],
        fr[5],
        fr[6],
        fr[7],
        fr[8],
    )
    rd0 = r0 * lc[0] + r1 * lc[1] + r2 * lc[2]
    rd1 = r3 * lc[0] + r4 * lc[1] + r5 * lc[2]
    rd2 = r6 * lc[0] + r7 * lc[1] + r8 * lc[2]
    rt0 = r0 * lc[3] + r1 * lc[4] + r2 * lc[5]
    rt1 = r3 * lc[3] + r4 * lc[4] + r5 * lc[5]
    rt2 = r6 * lc[3] + r7 * lc[4] + r8 * lc[5]
    w0, w1, w2 = fr[18], fr[19], fr[20]
    return (
        fr[12] + (w1 * rd2 - w2 * rd1) + rt0,
        fr[13] + (w2 * rd0 - w0 * rd2) + rt1,
        fr[14] + (w0 * rd1 - w1 * rd0) + rt2,
    )


def _rotate_frame(fr, lc, out):
    """``out[0:9] = R_i E`` (row-major) with E from the values ``lc`` of :func:`_local`."""
    e = _local_rotation(lc[18], lc[19], lc[20], lc[21], lc[22])
    for i in range(3):
        for j in range(3):
            out[3 * i + j] = fr[3 * i] * e[j] + fr[3 * i + 1] * e[3 + j] + fr[3 * i + 2] * e[6 + j]


def _node_integrands(fr, lc, c_rot):
    """A node's ``p_tt`` (3), ``p x p_tt + h / rhoA`` (3) and ``p_y, p_z``: as :func:`_sample`."""
    p0, p1, p2, a0, a1, a2, om0, om1, om2, ot0, ot1, ot2, t0, t1, t2 = _global(fr, lc)
    tw_t = t0 * ot0 + t1 * ot1 + t2 * ot2
    tw = t0 * om0 + t1 * om1 + t2 * om2
    v3 = (p1 * a2 - p2 * a1) + c_rot * (ot0 + t0 * tw_t + tw * (om1 * t2 - om2 * t1))
    v4 = (p2 * a0 - p0 * a2) + c_rot * (ot1 + t1 * tw_t + tw * (om2 * t0 - om0 * t2))
    v5 = (p0 * a1 - p1 * a0) + c_rot * (ot2 + t2 * tw_t + tw * (om0 * t1 - om1 * t0))
    return a0, a1, a2, v3, v4, v5, p1, p2


def _sample(k, lay, ws, out, tip_v, t):
    """Loads of time sample ``t`` into ``out[t]`` ``(4, n_s, 3)``: fg, fi, mg, mi; ``tip_v[t]``."""
    (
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
    ) = lay
    ws_vals, ws_pieces, ws_bodies, ws_pos, scratch = ws
    n_seg = seg_len.shape[0]
    n_pieces = piece_node.shape[0] - 1
    n_b = body_seg.shape[0]
    n_s = sec_seg.shape[0]
    fr = scratch[0:24]
    fnew = scratch[24:48]
    rb = scratch[56:65]
    fr[:] = 0.0
    fr[0] = 1.0
    fr[4] = 1.0
    fr[8] = 1.0
    ws_pieces[:, :] = 0.0
    for i in range(n_seg):
        for j in range(node_start[i], node_start[i + 1]):
            a0, a1, a2, v3, v4, v5, p1, p2 = _node_integrands(
                fr, _local(k, i, node_sigma[j]), c_rot
            )
            ws_vals[j, 0] = a0
            ws_vals[j, 1] = a1
            ws_vals[j, 2] = a2
            ws_vals[j, 3] = v3
            ws_vals[j, 4] = v4
            ws_vals[j, 5] = v5
            ws_vals[j, 6] = p1
            ws_vals[j, 7] = p2
            w = node_weight[j]
            pc = node_piece[j]
            ws_pieces[pc, 0] += w * a0
            ws_pieces[pc, 1] += w * a1
            ws_pieces[pc, 2] += w * a2
            ws_pieces[pc, 3] += w * v3
            ws_pieces[pc, 4] += w * v4
            ws_pieces[pc, 5] += w * v5
            ws_pieces[pc, 6] += w * p1
            ws_pieces[pc, 7] += w * p2
        for j in range(n_s):
            if sec_seg[j] == i:
                if i == 0 and sec_sigma[j] == 0.0:  # the base point
                    ws_pos[j, 0] = 0.0
                    ws_pos[j, 1] = 0.0
                    ws_pos[j, 2] = 0.0
                else:
                    gl = _global(fr, _local(k, i, sec_sigma[j]))
                    ws_pos[j, 0] = gl[0]
                    ws_pos[j, 1] = gl[1]
                    ws_pos[j, 2] = gl[2]
        for b in range(n_b):
            if body_seg[b] == i:
                lc = _local(k, i, body_sigma[b])
                p0, p1, p2, a0, a1, a2, om0, om1, om2, ot0, ot1, ot2, _t0, _t1, _t2 = _global(
                    fr, lc
                )
                _rotate_frame(fr, lc, rb)  # R = R_i E; h = R I R^T w_t + w x (R I R^T w)
                i0, i1, i2 = body_inertia[b, 0], body_inertia[b, 1], body_inertia[b, 2]
                bw0 = i0 * (rb[0] * om0 + rb[3] * om1 + rb[6] * om2)
                bw1 = i1 * (rb[1] * om0 + rb[4] * om1 + rb[7] * om2)
                bw2 = i2 * (rb[2] * om0 + rb[5] * om1 + rb[8] * om2)
                bz0 = i0 * (rb[0] * ot0 + rb[3] * ot1 + rb[6] * ot2)
                bz1 = i1 * (rb[1] * ot0 + rb[4] * ot1 + rb[7] * ot2)
                bz2 = i2 * (rb[2] * ot0 + rb[5] * ot1 + rb[8] * ot2)
                sw0 = rb[0] * bw0 + rb[1] * bw1 + rb[2] * bw2
                sw1 = rb[3] * bw0 + rb[4] * bw1 + rb[5] * bw2
                sw2 = rb[6] * bw0 + rb[7] * bw1 + rb[8] * bw2
                sz0 = rb[0] * bz0 + rb[1] * bz1 + rb[2] * bz2
                sz1 = rb[3] * bz0 + rb[4] * bz1 + rb[5] * bz2
                sz2 = rb[6] * bz0 + rb[7] * bz1 + rb[8] * bz2
                m = body_mass[b]
                qg = m * gravity
                q1, q2, q3 = m * a0, m * a1, m * a2
                ws_bodies[b, 0] = qg  # gravity force m g x (components 1, 2 zero)
                ws_bodies[b, 1] = q1
                ws_bodies[b, 2] = q2
                ws_bodies[b, 3] = q3
                ws_bodies[b, 4] = p2 * qg  # p x (qg, 0, 0) = (0, p_z qg, -p_y qg)
                ws_bodies[b, 5] = -p1 * qg
                ws_bodies[b, 6] = (p1 * q3 - p2 * q2) + sz0 + (om1 * sw2 - om2 * sw1)
                ws_bodies[b, 7] = (p2 * q1 - p0 * q3) + sz1 + (om2 * sw0 - om0 * sw2)
                ws_bodies[b, 8] = (p0 * q2 - p1 * q1) + sz2 + (om0 * sw1 - om1 * sw0)
        # the frame at the segment end; at the tip only its velocity (the tip speed)
        lc = _local(k, i, seg_len[i])
        vel = _global_velocity(fr, lc)
        if i == n_seg - 1:
            for c in range(3):
                tip_v[t, c] = vel[c]
            break
        gl = _global(fr, lc)
        _rotate_frame(fr, lc, fnew)
        for c in range(3):
            fnew[9 + c] = gl[c]
            fnew[12 + c] = vel[c]
            fnew[15 + c] = gl[3 + c]
            fnew[18 + c] = gl[6 + c]
            fnew[21 + c] = gl[9 + c]
        for c in range(fr.shape[0]):
            fr[c] = fnew[c]
    # integrals beyond every piece start, from the tip
    for p in range(n_pieces - 1, -1, -1):
        for c in range(8):
            ws_pieces[p, c] += ws_pieces[p + 1, c]
    for b in range(n_b - 2, -1, -1):
        for c in range(9):
            ws_bodies[b, c] += ws_bodies[b + 1, c]
    for j in range(n_s):
        pf = sec_first[j]
        s0, s1, s2, s3 = ws_pieces[pf, 0], ws_pieces[pf, 1], ws_pieces[pf, 2], ws_pieces[pf, 3]
        s4, s5, s6, s7 = ws_pieces[pf, 4], ws_pieces[pf, 5], ws_pieces[pf, 6], ws_pieces[pf, 7]
        p = sec_part[j]
        if p >= 0:
            n0 = piece_node[p]
            for q in range(piece_node[p + 1] - n0):
                w = sec_weight[j, q]
                s0 += w * ws_vals[n0 + q, 0]
                s1 += w * ws_vals[n0 + q, 1]
                s2 += w * ws_vals[n0 + q, 2]
                s3 += w * ws_vals[n0 + q, 3]
                s4 += w * ws_vals[n0 + q, 4]
                s5 += w * ws_vals[n0 + q, 5]
                s6 += w * ws_vals[n0 + q, 6]
                s7 += w * ws_vals[n0 + q, 7]
        ng0 = -gravity * mass_beyond[j]
        ni0, ni1, ni2 = -s0, -s1, -s2
        bi0, bi1, bi2 = s3, s4, s5
        bg1, bg2 = gravity * s7, -gravity * s6
        fb = sec_body[j]
        if fb < n_b:
            ng0 = ng0 - ws_bodies[fb, 0]
            ni0, ni1, ni2 = ni0 - ws_bodies[fb, 1], ni1 - ws_bodies[fb, 2], ni2 - ws_bodies[fb, 3]
            bg1, bg2 = bg1 + ws_bodies[fb, 4], bg2 + ws_bodies[fb, 5]
            bi0 = bi0 + ws_bodies[fb, 6]
            bi1 = bi1 + ws_bodies[fb, 7]
            bi2 = bi2 + ws_bodies[fb, 8]
        x0, x1, x2 = ws_pos[j, 0], ws_pos[j, 1], ws_pos[j, 2]
        # m = -big - p x n, with n_grv = (ng0, 0, 0); + 0.0 turns negative zeros into zeros
        out[t, 0, j, 0] = ng0 + 0.0
        out[t, 0, j, 1] = 0.0
        out[t, 0, j, 2] = 0.0
        out[t, 1, j, 0] = ni0 + 0.0
        out[t, 1, j, 1] = ni1 + 0.0
        out[t, 1, j, 2] = ni2 + 0.0
        out[t, 2, j, 0] = 0.0
        out[t, 2, j, 1] = -bg1 - x2 * ng0 + 0.0
        out[t, 2, j, 2] = -bg2 + x1 * ng0 + 0.0
        out[t, 3, j, 0] = -bi0 - (x1 * ni2 - x2 * ni1) + 0.0
        out[t, 3, j, 1] = -bi1 - (x2 * ni0 - x0 * ni2) + 0.0
        out[t, 3, j, 2] = -bi2 - (x0 * ni1 - x1 * ni0) + 0.0
        for c in range(3):  # totals = gravity + inertia
            out[t, 4, j, c] = out[t, 0, j, c] + out[t, 1, j, c]
            out[t, 5, j, c] = out[t, 2, j, c] + out[t, 3, j, c]


def _sample_moving(k, lay, ws, out, tip_v, t, bm, vector):
    """:func:`_sample` in a moving base frame: ``bm`` (12,) is Omega, dOmega, a0, g_B.

    Every node, section and body takes its absolute acceleration
    ``a0 + a + 2 Omega x v + dOmega x p + Omega x (Omega x p)``, angular velocity
    ``Omega + w`` and angular acceleration ``dOmega + w_t + Omega x w``; gravity is the
    vector ``g_B``, so the gravitational loads need the first moment ``int rhoA p``
    (piece sums: a (3), p x a + h / rhoA (3), p (3); body sums: m, m p, m a, moment).

    The node integrands go into ``ws[0] (9, n_nodes)`` (component first). ``vector`` (a
    constant at every call): each segment's nodes in :func:`_moving_nodes_series` when
    they allow it and their sums by :func:`_piece_sums`, as :func:`_sample_vector` does
    for the fixed base; otherwise one node at a time (the reference).
    """
    (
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
    ) = lay
    ws_vals, ws_pieces, ws_bodies, ws_pos, scratch = ws
    n_seg = seg_len.shape[0]
    n_pieces = piece_node.shape[0] - 1
    n_b = body_seg.shape[0]
    n_s = sec_seg.shape[0]
    G0, G1, G2 = bm[9], bm[10], bm[11]  # g_B (Omega, dOmega, a0 enter in _absolute)
    fr = scratch[0:24]
    fnew = scratch[24:48]
    rb = scratch[56:65]
    fr[:] = 0.0
    fr[0] = 1.0
    fr[4] = 1.0
    fr[8] = 1.0
    ws_pieces[:, :] = 0.0
    bm_t = (bm[0], bm[1], bm[2], bm[3], bm[4], bm[5], bm[6], bm[7], bm[8])
    for i in range(n_seg):
        j0, j1 = node_start[i], node_start[i + 1]
        if vector:
            if _series_holds(k, i, node_sigma, j0, j1):
                curv, fr_t = _segment_numbers(k, i, fr)
                _moving_nodes_series(curv, fr_t, c_rot, bm_t, node_sigma, j0, j1, ws_vals)
            else:
                for j in range(j0, j1):
                    v = _moving_integrands(fr, _local(k, i, node_sigma[j]), c_rot, bm_t)
                    for c in range(9):
                        ws_vals[c, j] = v[c]
            _piece_sums(node_weight, node_piece, ws_vals, j0, j1, ws_pieces, True)
        else:
            for j in range(j0, j1):
                v = _moving_integrands(fr, _local(k, i, node_sigma[j]), c_rot, bm_t)
                for c in range(9):
                    ws_vals[c, j] = v[c]
                w = node_weight[j]
                pc = node_piece[j]
                for c in range(9):
                    ws_pieces[pc, c] += w * v[c]
        for j in range(n_s):
            if sec_seg[j] == i:
                if i == 0 and sec_sigma[j] == 0.0:  # the base point
                    ws_pos[j, 0] = 0.0
                    ws_pos[j, 1] = 0.0
                    ws_pos[j, 2] = 0.0
                else:
                    gl = _global(fr, _local(k, i, sec_sigma[j]))
                    ws_pos[j, 0] = gl[0]
                    ws_pos[j, 1] = gl[1]
                    ws_pos[j, 2] = gl[2]
        for b in range(n_b):
            if body_seg[b] == i:
                lc = _local(k, i, body_sigma[b])
                p0, p1, p2, a0, a1, a2, om0, om1, om2, ot0, ot1, ot2, _t0, _t1, _t2 = _global(
                    fr, lc
                )
                v0, v1, v2 = _global_velocity(fr, lc)
                a0, a1, a2, om0, om1, om2, ot0, ot1, ot2 = _absolute(
                    bm, p0, p1, p2, v0, v1, v2, a0, a1, a2, om0, om1, om2, ot0, ot1, ot2
                )
                _rotate_frame(fr, lc, rb)  # R = R_i E; h = R I R^T w_t + w x (R I R^T w)
                i0, i1, i2 = body_inertia[b, 0], body_inertia[b, 1], body_inertia[b, 2]
                bw0 = i0 * (rb[0] * om0 + rb[3] * om1 + rb[6] * om2)
                bw1 = i1 * (rb[1] * om0 + rb[4] * om1 + rb[7] * om2)
                bw2 = i2 * (rb[2] * om0 + rb[5] * om1 + rb[8] * om2)
                bz0 = i0 * (rb[0] * ot0 + rb[3] * ot1 + rb[6] * ot2)
                bz1 = i1 * (rb[1] * ot0 + rb[4] * ot1 + rb[7] * ot2)
                bz2 = i2 * (rb[2] * ot0 + rb[5] * ot1 + rb[8] * ot2)
                sw0 = rb[0] * bw0 + rb[1] * bw1 + rb[2] * bw2
                sw1 = rb[3] * bw0 + rb[4] * bw1 + rb[5] * bw2
                sw2 = rb[6] * bw0 + rb[7] * bw1 + rb[8] * bw2
                sz0 = rb[0] * bz0 + rb[1] * bz1 + rb[2] * bz2
                sz1 = rb[3] * bz0 + rb[4] * bz1 + rb[5] * bz2
                sz2 = rb[6] * bz0 + rb[7] * bz1 + rb[8] * bz2
                m = body_mass[b]
                q1, q2, q3 = m * a0, m * a1, m * a2
                ws_bodies[b, 0] = m
                ws_bodies[b, 1] = m * p0
                ws_bodies[b, 2] = m * p1
                ws_bodies[b, 3] = m * p2
                ws_bodies[b, 4] = q1
                ws_bodies[b, 5] = q2
                ws_bodies[b, 6] = q3
                ws_bodies[b, 7] = (p1 * q3 - p2 * q2) + sz0 + (om1 * sw2 - om2 * sw1)
                ws_bodies[b, 8] = (p2 * q1 - p0 * q3) + sz1 + (om2 * sw0 - om0 * sw2)
                ws_bodies[b, 9] = (p0 * q2 - p1 * q1) + sz2 + (om0 * sw1 - om1 * sw0)
        # the frame at the segment end; at the tip only its velocity (relative to B)
        lc = _local(k, i, seg_len[i])
        vel = _global_velocity(fr, lc)
        if i == n_seg - 1:
            for c in range(3):
                tip_v[t, c] = vel[c]
            break
        gl = _global(fr, lc)
        _rotate_frame(fr, lc, fnew)
        for c in range(3):
            fnew[9 + c] = gl[c]
            fnew[12 + c] = vel[c]
            fnew[15 + c] = gl[3 + c]
            fnew[18 + c] = gl[6 + c]
            fnew[21 + c] = gl[9 + c]
        for c in range(fr.shape[0]):
            fr[c] = fnew[c]
    # integrals beyond every piece start, from the tip
    for p in range(n_pieces - 1, -1, -1):
        for c in range(9):
            ws_pieces[p, c] += ws_pieces[p + 1, c]
    for b in range(n_b - 2, -1, -1):
        for c in range(10):
            ws_bodies[b, c] += ws_bodies[b + 1, c]
    last = -1  # (vector) the partial piece whose rows of node values v0 .. v8 are
    v0 = v1 = v2 = v3 = v4 = v5 = v6 = v7 = v8 = ws_vals[0, 0:0]
    for j in range(n_s):
        pf = sec_first[j]
        s0, s1, s2 = ws_pieces[pf, 0], ws_pieces[pf, 1], ws_pieces[pf, 2]
        s3, s4, s5 = ws_pieces[pf, 3], ws_pieces[pf, 4], ws_pieces[pf, 5]
        s6, s7, s8 = ws_pieces[pf, 6], ws_pieces[pf, 7], ws_pieces[pf, 8]
        mb = mass_beyond[j]
        p = sec_part[j]
        if p >= 0 and vector:  # as _sample_vector
            if p != last:
                last = p
                n0, n1 = piece_node[p], piece_node[p + 1]
                v0, v1, v2 = ws_vals[0, n0:n1], ws_vals[1, n0:n1], ws_vals[2, n0:n1]
                v3, v4, v5 = ws_vals[3, n0:n1], ws_vals[4, n0:n1], ws_vals[5, n0:n1]
                v6, v7, v8 = ws_vals[6, n0:n1], ws_vals[7, n0:n1], ws_vals[8, n0:n1]
            w = sec_weight[j]
            d0, d1, d2, d3, d4, d5, d6, d7 = _partial_sums(w, v0, v1, v2, v3, v4, v5, v6, v7)
            s0, s1, s2, s3 = s0 + d0, s1 + d1, s2 + d2, s3 + d3
            s4, s5, s6, s7 = s4 + d4, s5 + d5, s6 + d6, s7 + d7
            s8 = s8 + _partial_sum(w, v8)
        elif p >= 0:
            n0 = piece_node[p]
            for q in range(piece_node[p + 1] - n0):
                w = sec_weight[j, q]
                s0 += w * ws_vals[0, n0 + q]
                s1 += w * ws_vals[1, n0 + q]
                s2 += w * ws_vals[2, n0 + q]
                s3 += w * ws_vals[3, n0 + q]
                s4 += w * ws_vals[4, n0 + q]
                s5 += w * ws_vals[5, n0 + q]
                s6 += w * ws_vals[6, n0 + q]
                s7 += w * ws_vals[7, n0 + q]
                s8 += w * ws_vals[8, n0 + q]
        ni0, ni1, ni2 = -s0, -s1, -s2
        bi0, bi1, bi2 = s3, s4, s5
        fb = sec_body[j]
        if fb < n_b:
            mb = mb + ws_bodies[fb, 0]
            s6, s7, s8 = s6 + ws_bodies[fb, 1], s7 + ws_bodies[fb, 2], s8 + ws_bodies[fb, 3]
            ni0, ni1, ni2 = ni0 - ws_bodies[fb, 4], ni1 - ws_bodies[fb, 5], ni2 - ws_bodies[fb, 6]
            bi0 = bi0 + ws_bodies[fb, 7]
            bi1 = bi1 + ws_bodies[fb, 8]
            bi2 = bi2 + ws_bodies[fb, 9]
        # gravity: n = M g_B, m = (S - M p(s)) x g_B with S the first moment beyond s
        ng0, ng1, ng2 = mb * G0, mb * G1, mb * G2
        x0, x1, x2 = ws_pos[j, 0], ws_pos[j, 1], ws_pos[j, 2]
        r0, r1, r2 = s6 - mb * x0, s7 - mb * x1, s8 - mb * x2
        out[t, 0, j, 0] = ng0 + 0.0
        out[t, 0, j, 1] = ng1 + 0.0
        out[t, 0, j, 2] = ng2 + 0.0
        out[t, 1, j, 0] = ni0 + 0.0
        out[t, 1, j, 1] = ni1 + 0.0
        out[t, 1, j, 2] = ni2 + 0.0
        out[t, 2, j, 0] = (r1 * G2 - r2 * G1) + 0.0
        out[t, 2, j, 1] = (r2 * G0 - r0 * G2) + 0.0
        out[t, 2, j, 2] = (r0 * G1 - r1 * G0) + 0.0
        out[t, 3, j, 0] = -bi0 - (x1 * ni2 - x2 * ni1) + 0.0
        out[t, 3, j, 1] = -bi1 - (x2 * ni0 - x0 * ni2) + 0.0
        out[t, 3, j, 2] = -bi2 - (x0 * ni1 - x1 * ni0) + 0.0
        for c in range(3):  # totals = gravity + inertia
            out[t, 4, j, c] = out[t, 0, j, c] + out[t, 1, j, c]
            out[t, 5, j, c] = out[t, 2, j, c] + out[t, 3, j, c]


def _moving_integrands(fr, lc, c_rot, bm):
    """A node's absolute ``p_tt`` (3), ``p x p_tt + h / rhoA`` (3) and ``p`` (3) in a
    moving base (``bm``: Omega, dOmega, a0; see :func:`_absolute`)."""
    p0, p1, p2, a0, a1, a2, om0, om1, om2, ot0, ot1, ot2, t0, t1, t2 = _global(fr, lc)
    v0, v1, v2 = _global_velocity(fr, lc)
    a0, a1, a2, om0, om1, om2, ot0, ot1, ot2 = _absolute(
        bm, p0, p1, p2, v0, v1, v2, a0, a1, a2, om0, om1, om2, ot0, ot1, ot2
    )
    tw_t = t0 * ot0 + t1 * ot1 + t2 * ot2
    tw = t0 * om0 + t1 * om1 + t2 * om2
    v3 = (p1 * a2 - p2 * a1) + c_rot * (ot0 + t0 * tw_t + tw * (om1 * t2 - om2 * t1))
    v4 = (p2 * a0 - p0 * a2) + c_rot * (ot1 + t1 * tw_t + tw * (om2 * t0 - om0 * t2))
    v5 = (p0 * a1 - p1 * a0) + c_rot * (ot2 + t2 * tw_t + tw * (om0 * t1 - om1 * t0))
    return a0, a1, a2, v3, v4, v5, p0, p1, p2


def _absolute(bm, p0, p1, p2, v0, v1, v2, a0, a1, a2, w0, w1, w2, z0, z1, z2):
    """Absolute acceleration, angular velocity and angular acceleration (9 values), in B.

    ``bm``: Omega, dOmega, a0 (and g_B); ``p, v, a, w, z = w_t`` relative to B:
    ``a0 + a + 2 Omega x v + dOmega x p + Omega x (Omega x p)``, ``Omega + w``,
    ``dOmega + w_t + Omega x w``.
    """
    W0, W1, W2 = bm[0], bm[1], bm[2]
    D0, D1, D2 = bm[3], bm[4], bm[5]
    c0 = W1 * p2 - W2 * p1  # Omega x p
    c1 = W2 * p0 - W0 * p2
    c2 = W0 * p1 - W1 * p0
    e0 = 2.0 * v0 + c0  # 2 v + Omega x p: Omega x (2 v + Omega x p) = Coriolis + centripetal
    e1 = 2.0 * v1 + c1
    e2 = 2.0 * v2 + c2
    return (
        bm[6] + a0 + (W1 * e2 - W2 * e1) + (D1 * p2 - D2 * p1),
        bm[7] + a1 + (W2 * e0 - W0 * e2) + (D2 * p0 - D0 * p2),
        bm[8] + a2 + (W0 * e1 - W1 * e0) + (D0 * p1 - D1 * p0),
        W0 + w0,
        W1 + w1,
        W2 + w2,
        D0 + z0 + (W1 * w2 - W2 * w1),
        D1 + z1 + (W2 * w0 - W0 * w2),
        D2 + z2 + (W0 * w1 - W1 * w0),
    )


_FLOAT_MAX = float(np.finfo(np.float64).max)

_HEAD = 7  # n_seg, n_nodes, n_pieces, n_s, n_b, n_max, n_span


def with_waypoints(
    ints: NDArray[np.int64], floats: Array, durations: Array, waypoints: Array
) -> tuple[NDArray[np.int64], Array]:
    """A packed layout with a waypoint trajectory's spans [s] and waypoints [1/m] appended."""
    ints = ints.copy()
    ints[6] = durations.shape[0]
    return ints, np.concatenate([floats, durations, waypoints.ravel()])


def pack(arrays: tuple) -> tuple[NDArray[np.int64], Array]:
    """The layout tuple (see the module notes) as one integer and one float array.

    Fewer arguments make the call of the compiled loop cheap (each array passed costs
    a fraction of a microsecond); :func:`_unpack` takes them apart again.
    """
    (gravity, c_rot, seg_len, node_start, node_sigma, node_weight, node_piece, piece_node,
     sec_seg, sec_sigma, sec_first, sec_part, sec_weight, sec_body, mass_beyond,
     body_seg, body_sigma, body_mass, body_inertia) = arrays  # fmt: skip
    head = [seg_len.shape[0], node_sigma.shape[0], piece_node.shape[0] - 1]
    head += [sec_seg.shape[0], body_seg.shape[0], sec_weight.shape[1], 0]  # 0: no spans
    ints = np.concatenate(
        [head, node_start, node_piece, piece_node, sec_seg, sec_first, sec_part, sec_body, body_seg]
    ).astype(np.int64)
    floats = np.concatenate(
        [
            [gravity, c_rot],
            seg_len,
            node_sigma,
            node_weight,
            sec_sigma,
            sec_weight.ravel(),
            mass_beyond,
            body_sigma,
            body_mass,
            body_inertia.ravel(),
        ]
    ).astype(np.float64)
    return ints, floats


def _unpack(ints, floats):
    """The layout tuple from :func:`pack` (views, no copies)."""
    n_seg, n_nodes, n_pieces, n_s, n_b, n_max = ints[0], ints[1], ints[2], ints[3], ints[4], ints[5]
    o = _HEAD
    node_start = ints[o : o + n_seg + 1]
    o += n_seg + 1
    node_piece = ints[o : o + n_nodes]
    o += n_nodes
    piece_node = ints[o : o + n_pieces + 1]
    o += n_pieces + 1
    sec_seg = ints[o : o + n_s]
    sec_first = ints[o + n_s : o + 2 * n_s]
    sec_part = ints[o + 2 * n_s : o + 3 * n_s]
    sec_body = ints[o + 3 * n_s : o + 4 * n_s]
    o += 4 * n_s
    body_seg = ints[o : o + n_b]
    gravity, c_rot = floats[0], floats[1]
    o = 2
    seg_len = floats[o : o + n_seg]
    o += n_seg
    node_sigma = floats[o : o + n_nodes]
    node_weight = floats[o + n_nodes : o + 2 * n_nodes]
    o += 2 * n_nodes
    sec_sigma = floats[o : o + n_s]
    o += n_s
    sec_weight = floats[o : o + n_s * n_max].reshape((n_s, n_max))
    o += n_s * n_max
    mass_beyond = floats[o : o + n_s]
    o += n_s
    body_sigma = floats[o : o + n_b]
    body_mass = floats[o + n_b : o + 2 * n_b]
    o += 2 * n_b
    body_inertia = floats[o : o + 3 * n_b].reshape((n_b, 3))
    o += 3 * n_b
    n_span = ints[6]  # a waypoint trajectory's spans and waypoints follow, if any
    dur = floats[o : o + n_span]
    n_wp = n_seg if n_span > 0 else 0
    wp = floats[o + n_span : o + n_span + n_wp * (n_span + 1) * 2].reshape((n_wp, n_span + 1, 2))
    lay = (gravity, c_rot, seg_len, node_start, node_sigma, node_weight, node_piece, piece_node,
           sec_seg, sec_sigma, sec_first, sec_part, sec_weight, sec_body, mass_beyond,
           body_seg, body_sigma, body_mass, body_inertia)  # fmt: skip
    ws = (
        np.empty((max(n_nodes, 1), 8)),
        np.zeros((n_pieces + 1, 8)),
        np.zeros((n_b + 1, 9)),
        np.zeros((n_s, 3)),
        np.zeros(65),
    )
    return lay, ws, dur, wp


def _finite(flat, t):
    """Whether every value of row ``t`` of ``flat (n_t, n)`` is finite.

    A count of the values outside ``[-max, max]`` (nan compares false): an integer sum,
    which the compiler vectorises, unlike a floating-point sum kept in order. The row is
    one sample's loads as one contiguous run (a view made once per call: a reshape in
    the sample loop would call out of the compiled code, and a loop over the three
    axes of ``out[t]`` runs its innermost three values at a time, a sixth of the loop's
    time at 300 sections).
    """
    n_bad = 0
    for i in range(flat.shape[1]):
        n_bad += not (abs(flat[t, i]) <= _FLOAT_MAX)
    return n_bad == 0


def _rows(out):
    """``out (n_t, 6, n_s, 3)`` as ``(n_t, 6 n_s 3)``, a view of the same values."""
    if not out.flags.c_contiguous:  # a copy would leave the check reading other values
        raise ValueError("out: must be C-contiguous")
    return out.reshape((out.shape[0], out.shape[1] * out.shape[2] * out.shape[3]))


def _edges(dur):
    """Start times of the spans of durations ``dur`` [s] and the end (n_span + 1,)."""
    edges = np.empty(dur.shape[0] + 1)
    edges[0] = 0.0
    for j in range(dur.shape[0]):
        edges[j + 1] = edges[j] + dur[j]
    return edges


def _curvatures(t, times, state, edges, dur, wp, k):
    """Curvature state of sample ``t`` into ``k (3, n_seg, 2)``: curvature [1/m], rate
    [1/(m s)], acceleration [1/(m s^2)] of every segment's two components.

    With waypoints (``dur`` not empty), from the rest-to-rest quintic of the span holding
    ``times[t]`` [s] between waypoints ``wp (n_seg, n_span + 1, 2)``; otherwise read from
    ``state (3, n_t, n_seg, 2)``.
    """
    n_span = dur.shape[0]
    n_seg = k.shape[1]
    if n_span > 0:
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
    else:
        for i in range(n_seg):
            for c in range(2):
                k[0, i, c] = state[0, t, i, c]
                k[1, i, c] = state[1, t, i, c]
                k[2, i, c] = state[2, t, i, c]


def _run(times, state, ints, floats, out, tip_v):
    """Loads at every sample into ``out (n_t, 6, n_s, 3)`` and the tip velocity ``tip_v``.

    ``out[:, 0:6]``: gravity force, inertia force, gravity moment, inertia moment, total
    force, total moment. The layout comes packed (:func:`pack`, :func:`with_waypoints`).
    With a waypoint trajectory packed in, the curvature state comes from its
    rest-to-rest quintics (as its ``evaluate``) at ``times``; otherwise from ``state
    (3, n_t, n_seg, 2)``: curvature, rate, acceleration. Returns the first sample whose
    loads are not finite (a motion too fast to represent), or -1.
    """
    lay, ws, dur, wp = _unpack(ints, floats)
    edges, k = _edges(dur), np.empty((3, ints[0], 2))
    return _samples(times, state, lay, ws, dur, wp, edges, k, out, _rows(out), tip_v)


def _samples(times, state, lay, ws, dur, wp, edges, k, out, rows, tip_v):
    """The sample loop of :func:`_run` (compiled without reference counting: it
    allocates nothing, every array belongs to its caller)."""
    n_t = times.shape[0] if dur.shape[0] > 0 else state.shape[1]
    bad = -1
    for t in range(n_t):
        _curvatures(t, times, state, edges, dur, wp, k)
        ws[2][:, :] = 0.0
        _sample(k, lay, ws, out, tip_v, t)
        if bad < 0 and not _finite(rows, t):  # checked while the sample is in cache
            bad = t
    return bad


def _moving_workspace(ints, ws0):
    """:func:`_unpack`'s work arrays widened for a moving base: the first moment's x
    component in the node values (component first) and piece sums, the body masses in the
    body sums."""
    n_nodes, n_pieces, n_b = ints[1], ints[2], ints[4]
    return (
        np.empty((9, max(n_nodes, 1))),
        np.zeros((n_pieces + 1, 9)),
        np.zeros((n_b + 1, 10)),
        ws0[3],
        ws0[4],
    )


def _run_moving(times, state, ints, floats, base, out, tip_v):
    """:func:`_run` in a moving base frame, ``base (n_t, 12)``: Omega, dOmega, a0, g_B.

    Same arguments and return value as :func:`_run`, plus the base motion of every
    sample (base-frame components, rad/s, rad/s^2, m/s^2, m/s^2); ``tip_v`` is the tip
    velocity relative to the base frame.
    """
    lay, ws0, dur, wp = _unpack(ints, floats)
    ws = _moving_workspace(ints, ws0)
    edges, k = _edges(dur), np.empty((3, ints[0], 2))
    rows = _rows(out)
    return _samples_moving(times, state, lay, ws, dur, wp, edges, k, out, rows, tip_v, base)


def _samples_moving(times, state, lay, ws, dur, wp, edges, k, out, rows, tip_v, base):
    """The sample loop of :func:`_run_moving` (compiled without reference counting: it
    allocates nothing, every array belongs to its caller)."""
    n_t = times.shape[0] if dur.shape[0] > 0 else state.shape[1]
    bad = -1
    for t in range(n_t):
        _curvatures(t, times, state, edges, dur, wp, k)
        ws[2][:, :] = 0.0
        _sample_moving(k, lay, ws, out, tip_v, t, base[t], False)
        if bad < 0 and not _finite(rows, t):  # checked while the sample is in cache
            bad = t
    return bad


_COMPILED: dict[str, Callable[..., Any]] = {}


def compiled() -> bool:
    """Whether the loop runs compiled (numba available and ``TAILLOAD_NO_NUMBA`` unset)."""
    return not os.environ.get("TAILLOAD_NO_NUMBA")


def kernels() -> dict[str, Callable[..., Any]]:
    """``{"run": ..., "run_moving": ...}``: the fixed-base and the moving-base loops,
    compiled on first use.

    They are :func:`_run_vector` and :func:`_run_moving_vector` (``vector_kernels()``: each
    segment's nodes several at a time), which give what the scalar loops :func:`_run` and
    :func:`_run_moving` give, to round-off (where the compiler fuses a multiply-add
    differently; ``tests/test_sweep_kernel.py`` compares them within 1e-13 of the peak
    loads); the scalar loops are kept as their reference (:func:`reference_kernels`). Compilation takes a few
    seconds once per installation (numba's ``cache=True`` keeps the machine code); later
    processes load it in a fraction of a second. With a module built by ``tailload
    compile`` (:mod:`tailload.native.ahead`) its exports run instead, without numba.
    """
    if not _COMPILED:
        vector = vector_kernels()
        _COMPILED.update({"run": vector["run"], "run_moving": vector["run_moving"]})
    return _COMPILED


def _filled(
    table: dict[str, Callable[..., Any]],
    plain: dict[str, Callable[..., Any]],
    jitted: Callable[[], dict[str, Callable[..., Any]]],
) -> dict[str, Callable[..., Any]]:
    """``table``, filled on first use: the functions of ``plain`` as plain Python, or (when
    compiled) each as built ahead of time or numba's (``jitted()[key]``, on first need)."""
    if not table:
        if compiled():
            plain = {
                key: ahead.function(f"{__name__}.{f.__name__}", _entry(jitted, key))
                for key, f in plain.items()
            }
        table.update(plain)
    return table


def _entry(
    jitted: Callable[[], dict[str, Callable[..., Any]]], key: str
) -> Callable[[], Callable[..., Any]]:
    return lambda: jitted()[key]


_HELPERS_JIT = [False]  # whether jit_helpers has run


def _decorators() -> tuple[Callable[..., Any], Callable[..., Any], Callable[..., Any]]:
    """numba's ``njit`` for the loops (cached, contractions, numpy's error model), for
    the helpers they inline, and for the sample loops, which allocate nothing: compiled
    without reference counting (numba's internal ``_nrt`` option)."""
    import numba

    options: dict[str, Any] = {"cache": True, "fastmath": {"contract"}, "error_model": "numpy"}
    borrowing: dict[str, Any] = {**options, "_nrt": False}
    return numba.njit(**options), numba.njit(**options, inline="always"), numba.njit(**borrowing)


def jit_helpers() -> None:
    """Make the loops' helpers numba's inline functions (:func:`_partial_sums` and
    :func:`_partial_sum` functions of their own, compiled allowing reassociation) and the
    scalar sample loops its builds without reference counting, once (the loops the library
    calls are :func:`jit_vector_kernels`', the scalar ones :func:`reference_kernels`')."""
    if _HELPERS_JIT[0]:
        return
    import numba

    jit, inline, borrowing = _decorators()
    g = globals()
    for name in (
        "_edges",
        "_curvatures",
        "_series",
        "_angle_functions",
        "_local",
        "_local_rotation",
        "_global",
        "_global_velocity",
        "_rotate_frame",
        "_sample",
        "_absolute",
        "_sample_moving",
        "_unpack",
        "_finite",
        "_rows",
        "_angle_series",
        "_local_state",
        "_node_integrands",
        "_moving_integrands",
        "_moving_workspace",
        "_series_holds",  # these four serve _sample_moving's vector path too
        "_segment_numbers",
        "_moving_nodes_series",
        "_piece_sums",
    ):
        g[name] = inline(g[name])
    # not inlined by numba (the flags stay with their operations) and, as the sample loops
    # that call them, without reference counting (they cannot allocate)
    options: dict[str, Any] = {"fastmath": {"contract", "reassoc"}, "_nrt": False}
    reassociating = numba.njit(cache=True, error_model="numpy", **options)
    for name in ("_partial_sums", "_partial_sum"):
        g[name] = reassociating(g[name])
    # the tiles of a run's sums, written as vector instructions (the same sums, bit for bit)
    from tailload.model import loading_tiles

    g["_partial_block"] = loading_tiles.partial_block
    for name in ("_samples", "_samples_moving"):
        g[name] = borrowing(g[name])
    _HELPERS_JIT[0] = True


_REFERENCE: dict[str, Callable[..., Any]] = {}


def reference_kernels() -> dict[str, Callable[..., Any]]:
    """``{"run": ..., "run_moving": ...}``: the scalar loops :func:`_run` and
    :func:`_run_moving`, compiled as the others (numba, just in time; plain Python when
    compilation is off).

    The references the loops of :func:`kernels` are tested against: the same operations,
    one node at a time. The library never calls them, and ``tailload compile`` builds no
    export of them.
    """
    if not _REFERENCE:
        if compiled():
            jit, _inline, _borrowing = _decorators()
            jit_helpers()  # the helpers become inline functions, the sample loops borrowing
            _REFERENCE.update({"run": jit(_run), "run_moving": jit(_run_moving)})
        else:
            _REFERENCE.update({"run": _run, "run_moving": _run_moving})
    return _REFERENCE


# -- the loads at a few sections with the node loop vectorised (sweeps) --------------------
# :func:`_run_vector` gives what :func:`_run` gives, with the same operations in the same
# order: the kinematics and integrands of a segment's nodes are computed in a loop without
# branches or calls (:func:`_nodes_series`), which the compiler runs four or eight nodes at a
# time, and the weighted sums follow node by node, as in :func:`_sample`. Without the branch of
# :func:`_angle_functions` the compiler may fuse a multiply-add where it did not (or the
# reverse): the results agree to round-off, often bit for bit (always for the planar motions
# tested). :func:`_joint_layout` builds the packed layout of :func:`pack` and
# :func:`with_waypoints` for the sections at the joints in one compiled call (the operations
# of :func:`tailload.model.loading._layout`, numpy's summation order included: identical).
# ``tests/test_sweep_kernel.py`` compares both with the general path. :func:`_run_moving_vector`
# is the same arrangement of the moving base's loop (:func:`_sample_moving` with ``vector``,
# :func:`_moving_nodes_series`), against :func:`_run_moving`.

#: Largest ``theta^2`` for which a segment's nodes take the branch-free series loop (the
#: series of :func:`_angle_functions` holds below ``_SERIES_LIMIT``; the margin keeps a
#: node whose ``theta^2`` rounds differently on the way out of that loop).
_VECTOR_LIMIT = 3.99


def _partial_sums(w, v0, v1, v2, v3, v4, v5, v6, v7):
    """``sum_q w[q] v_c[q]`` for the eight rows ``v_c`` of a piece's node values [of the
    integrands' units x kg] and a section's partial weights ``w`` (at least as many):
    the integral over the part of the piece beyond the section.

    Compiled allowing reassociation (the only loop here that does): the compiler then
    adds each row in several vector lanes and sums the lanes at the end, instead of one
    multiply-add waiting on the one before (the vector loops' sections, 1.1-1.2x faster
    at 101 and 301 sections on this machine); the sums differ from the scalar loop's in
    order only, by round-off.
    """
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    for q in range(v0.shape[0]):
        x = w[q]
        s0 += x * v0[q]
        s1 += x * v1[q]
        s2 += x * v2[q]
        s3 += x * v3[q]
        s4 += x * v4[q]
        s5 += x * v5[q]
        s6 += x * v6[q]
        s7 += x * v7[q]
    return s0, s1, s2, s3, s4, s5, s6, s7


def _partial_sum(w, v):
    """:func:`_partial_sums` of one row ``v`` (the moving base's ninth component)."""
    total = 0.0
    for q in range(v.shape[0]):
        total += w[q] * v[q]
    return total


#: SHA-256 of ``loading_tiles.py``. numba's disk cache of a function is keyed by its own
#: file's contents only, and this module's compiled loops hold compiled copies of
#: ``loading_tiles``' functions: this digest makes an edit there recompile them here
#: (``tests/test_loading.py`` checks it; update it with every edit of ``loading_tiles.py``).
TILES_DIGEST = "110dda00b313adb49328292d4afe9690bedd24868f6344a94ec1f65d91fa4f71"

#: Sections whose sums :func:`_partial_block` takes together (two vectors of eight
#: doubles: :data:`tailload.model.loading_tiles.TILE`); a run is taken in whole tiles, into
#: padding after its last section.
_TILE = 16

#: Fewest sections of one run in one piece that :func:`_partial_block` takes together
#: (fewer are taken one by one, by :func:`_partial_sums`: the block's set-up costs more).
_BLOCK_SECTIONS = 8

#: Nodes of a piece that holds sections (twice the default 8): the block's row count.
_BLOCK_NODES = 16


def _section_groups(sec_part, piece_node):
    """The runs of consecutive sections inside one piece of ``_BLOCK_NODES`` nodes, at
    least ``_BLOCK_SECTIONS`` long: ``groups (n_g, 3)`` rows (first section, end, piece),
    and ``blocked (n_s,)``: 1 for the sections of a run, else 0 (layout only: the same at
    every sample)."""
    n_s = sec_part.shape[0]
    blocked = np.zeros(n_s, np.int64)
    found = np.zeros((n_s, 3), np.int64)
    n_g = 0
    j = 0
    while j < n_s:
        p = sec_part[j]
        e = j + 1
        while e < n_s and sec_part[e] == p:
            e += 1
        if (
            p >= 0
            and e - j >= _BLOCK_SECTIONS
            and piece_node[p + 1] - piece_node[p] == _BLOCK_NODES
        ):
            found[n_g, 0], found[n_g, 1], found[n_g, 2] = j, e, p
            n_g += 1
            for jj in range(j, e):
                blocked[jj] = 1
        j = e
    return found[:n_g].copy(), blocked


def _partial_block(wt, vals, n0, a, b, part):
    """The eight sums of :func:`_partial_sums` of sections ``a .. b - 1`` of one piece
    (nodes ``n0 .. n0 + 15``) into ``part[:, a:b]``, several sections at a time.

    The weights ``wt (16, n_s + _TILE)`` are stored section last, and the sections are
    taken in tiles of ``_TILE`` (up to ``_TILE - 1`` padding sections after ``b``, whose
    values the caller ignores or a later run overwrites). Each sum is the section's own,
    node by node from the first (contractions only: the scalar loop's order), so it differs
    from :func:`_partial_sums` by round-off. Compiled, the loop is
    :func:`tailload.model.loading_tiles.partial_block`, which gives these numbers bit for
    bit with the tile's 16 x 8 sums held in vector registers.
    """
    for j in range(a, b, _TILE):
        for c in range(8):
            for i in range(j, j + _TILE):
                d = 0.0
                for q in range(16):
                    d += wt[q, i] * vals[c, n0 + q]
                part[c, i] = d


def _series_holds(k, i, node_sigma, j0, j1):
    """Whether the branch-free series holds at every node ``j0 .. j1 - 1`` of segment
    ``i`` (``theta^2 < _VECTOR_LIMIT``; ``k``: the sample's curvature state)."""
    kb, kg = k[0, i, 0], k[0, i, 1]
    series = True
    for j in range(j0, j1):
        a, b = -kg * node_sigma[j], kb * node_sigma[j]
        if not a * a + b * b < _VECTOR_LIMIT:
            series = False
    return series


def _segment_numbers(k, i, fr):
    """Segment ``i``'s curvature, rate and acceleration (6 numbers) and its start frame
    ``fr`` (24 numbers) as tuples, for the series loops (values held in registers)."""
    curv = (k[0, i, 0], k[0, i, 1], k[1, i, 0], k[1, i, 1], k[2, i, 0], k[2, i, 1])
    fr_t = (
        fr[0], fr[1], fr[2], fr[3], fr[4], fr[5], fr[6], fr[7], fr[8], fr[9], fr[10],
        fr[11], fr[12], fr[13], fr[14], fr[15], fr[16], fr[17], fr[18], fr[19], fr[20],
        fr[21], fr[22], fr[23],
    )  # fmt: skip
    return curv, fr_t


def _nodes_series(curv, fr, c_rot, node_sigma, j0, j1, vals):
    """The integrands of nodes ``j0 .. j1 - 1`` into ``vals (8, n_nodes)``, branch-free.

    ``curv``: the segment's curvature, rate and acceleration ``(beta, gamma)`` as 6
    numbers; ``fr``: its start frame as 24 numbers (see :func:`_global`).
    """
    kb, kg, kbt, kgt, kbtt, kgtt = curv
    sigma = node_sigma[j0:j1]
    o0, o1, o2, o3 = vals[0, j0:j1], vals[1, j0:j1], vals[2, j0:j1], vals[3, j0:j1]
    o4, o5, o6, o7 = vals[4, j0:j1], vals[5, j0:j1], vals[6, j0:j1], vals[7, j0:j1]
    for q in range(j1 - j0):
        lc = _local_state(kb, kg, kbt, kgt, kbtt, kgtt, sigma[q], True)
        v = _node_integrands(fr, lc, c_rot)
        o0[q] = v[0]
        o1[q] = v[1]
        o2[q] = v[2]
        o3[q] = v[3]
        o4[q] = v[4]
        o5[q] = v[5]
        o6[q] = v[6]
        o7[q] = v[7]


def _piece_sums(node_weight, node_piece, vals, j0, j1, sums, nine):
    """``sums[p, c] += node_weight[j] * vals[c, j]`` for nodes ``j0 .. j1 - 1``, node by node.

    The sums of a run of nodes in one piece are held in registers and stored when the
    piece changes (the same additions, in the same order, as adding into ``sums`` at every
    node, without a store and reload between them). Eight components, or nine with
    ``nine`` (a constant at every call: the moving base's).
    """
    j = j0
    while j < j1:
        pc = node_piece[j]
        s0, s1, s2, s3 = sums[pc, 0], sums[pc, 1], sums[pc, 2], sums[pc, 3]
        s4, s5, s6, s7 = sums[pc, 4], sums[pc, 5], sums[pc, 6], sums[pc, 7]
        s8 = sums[pc, 8] if nine else 0.0
        while j < j1 and node_piece[j] == pc:
            w = node_weight[j]
            s0 += w * vals[0, j]
            s1 += w * vals[1, j]
            s2 += w * vals[2, j]
            s3 += w * vals[3, j]
            s4 += w * vals[4, j]
            s5 += w * vals[5, j]
            s6 += w * vals[6, j]
            s7 += w * vals[7, j]
            if nine:
                s8 += w * vals[8, j]
            j += 1
        sums[pc, 0], sums[pc, 1], sums[pc, 2], sums[pc, 3] = s0, s1, s2, s3
        sums[pc, 4], sums[pc, 5], sums[pc, 6], sums[pc, 7] = s4, s5, s6, s7
        if nine:
            sums[pc, 8] = s8


def _moving_nodes_series(curv, fr, c_rot, bm, node_sigma, j0, j1, vals):
    """:func:`_nodes_series` in a moving base: the nine integrands of
    :func:`_moving_integrands` into ``vals (9, n_nodes)``; ``bm``: Omega, dOmega, a0 as
    9 numbers."""
    kb, kg, kbt, kgt, kbtt, kgtt = curv
    sigma = node_sigma[j0:j1]
    o0, o1, o2, o3 = vals[0, j0:j1], vals[1, j0:j1], vals[2, j0:j1], vals[3, j0:j1]
    o4, o5, o6, o7, o8 = (
        vals[4, j0:j1],
        vals[5, j0:j1],
        vals[6, j0:j1],
        vals[7, j0:j1],
        vals[8, j0:j1],
    )
    for q in range(j1 - j0):
        lc = _local_state(kb, kg, kbt, kgt, kbtt, kgtt, sigma[q], True)
        v = _moving_integrands(fr, lc, c_rot, bm)
        o0[q] = v[0]
        o1[q] = v[1]
        o2[q] = v[2]
        o3[q] = v[3]
        o4[q] = v[4]
        o5[q] = v[5]
        o6[q] = v[6]
        o7[q] = v[7]
        o8[q] = v[8]


#: Fewest sections of a segment (in order) that take :func:`_positions_series`; fewer are
#: taken one by one (the series loop's set-up costs more than it saves on them).
_SERIES_SECTIONS = 4


def _positions_series(curv, fr, sec_sigma, j0, j1, pos):
    """The base-frame positions [m] of sections ``j0 .. j1 - 1`` (all of one segment) into
    ``pos (3, n_s)``, branch-free, as :func:`_nodes_series` computes its nodes' (the
    local state of the series; the compiler keeps what the position needs)."""
    kb, kg, kbt, kgt, kbtt, kgtt = curv
    sigma = sec_sigma[j0:j1]
    o0, o1, o2 = pos[0, j0:j1], pos[1, j0:j1], pos[2, j0:j1]
    for q in range(j1 - j0):
        lc = _local_state(kb, kg, kbt, kgt, kbtt, kgtt, sigma[q], True)
        o0[q] = fr[9] + (fr[0] * lc[0] + fr[1] * lc[1] + fr[2] * lc[2])
        o1[q] = fr[10] + (fr[3] * lc[0] + fr[4] * lc[1] + fr[5] * lc[2])
        o2[q] = fr[11] + (fr[6] * lc[0] + fr[7] * lc[1] + fr[8] * lc[2])


def _section_starts(sec_seg, n_seg):
    """The first section of every segment and the end, ``(n_seg + 1,)``, when the sections
    come segment by segment (``sec_seg`` not decreasing: arc lengths in order); else all
    ``-1`` (the loop then finds each segment's sections one by one)."""
    starts = np.full(n_seg + 1, -1, np.int64)
    for j in range(1, sec_seg.shape[0]):
        if sec_seg[j] < sec_seg[j - 1]:
            return starts
    j = 0
    for i in range(n_seg):
        starts[i] = j
        while j < sec_seg.shape[0] and sec_seg[j] == i:
            j += 1
    starts[n_seg] = sec_seg.shape[0]
    return starts


def _sample_vector(k, lay, ws, out, tip_v, t, work):
    """:func:`_sample`, each segment's nodes in :func:`_nodes_series` and its sections'
    positions in :func:`_positions_series` when they allow it, the sums over partial
    pieces of the runs of sections :func:`_section_groups` finds by :func:`_partial_block`,
    and the loads written run by run of :func:`_output_runs` (:func:`_output_tiles` or
    :func:`_section_outputs`).

    ``work`` holds (:func:`_run_vector`): ``vals (8, n_nodes)``, the integrands by node
    (component first); ``pos (3, n_s)``, the sections' positions [m] (component first, in
    the memory of ``ws[3]``); ``sec_start (n_seg + 1,)``, the first section of every
    segment (:func:`_section_starts`); ``groups``, ``blocked`` (:func:`_section_groups`);
    ``wt (n_max, n_s + _TILE)``, the partial weights, section last; ``part (8, n_s +
    _TILE)``, the sections' sums over their partial pieces (zero where none), filled for
    the runs written by tiles; ``runs``
    (:func:`_output_runs`). ``ws[0]`` is unused.
    """
    vals, pos, sec_start, groups, blocked, wt, part, runs = work
    (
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
    ) = lay
    _ws_vals, ws_pieces, ws_bodies, _pos_rows, scratch = ws
    n_seg = seg_len.shape[0]
    n_pieces = piece_node.shape[0] - 1
    n_b = body_seg.shape[0]
    n_s = sec_seg.shape[0]
    fr = scratch[0:24]
    fnew = scratch[24:48]
    rb = scratch[56:65]
    fr[:] = 0.0
    fr[0] = 1.0
    fr[4] = 1.0
    fr[8] = 1.0
    ws_pieces[:, :] = 0.0
    for i in range(n_seg):
        j0, j1 = node_start[i], node_start[i + 1]
        if _series_holds(k, i, node_sigma, j0, j1):
            curv, fr_t = _segment_numbers(k, i, fr)
            _nodes_series(curv, fr_t, c_rot, node_sigma, j0, j1, vals)
        else:
            for j in range(j0, j1):
                v = _node_integrands(fr, _local(k, i, node_sigma[j]), c_rot)
                for c in range(8):
                    vals[c, j] = v[c]
        _piece_sums(node_weight, node_piece, vals, j0, j1, ws_pieces, False)
        a, b = sec_start[i], sec_start[i + 1]
        if a >= 0 and b - a >= _SERIES_SECTIONS and _series_holds(k, i, sec_sigma, a, b):
            curv, fr_t = _segment_numbers(k, i, fr)
            _positions_series(curv, fr_t, sec_sigma, a, b, pos)
        else:
            for j in range(n_s):
                if sec_seg[j] == i:
                    if i == 0 and sec_sigma[j] == 0.0:  # the base point
                        pos[0, j] = 0.0
                        pos[1, j] = 0.0
                        pos[2, j] = 0.0
                    else:
                        gl = _global(fr, _local(k, i, sec_sigma[j]))
                        pos[0, j] = gl[0]
                        pos[1, j] = gl[1]
                        pos[2, j] = gl[2]
        for b in range(n_b):
            if body_seg[b] == i:
                lc = _local(k, i, body_sigma[b])
                p0, p1, p2, a0, a1, a2, om0, om1, om2, ot0, ot1, ot2, _t0, _t1, _t2 = _global(
                    fr, lc
                )
                _rotate_frame(fr, lc, rb)  # R = R_i E; h = R I R^T w_t + w x (R I R^T w)
                i0, i1, i2 = body_inertia[b, 0], body_inertia[b, 1], body_inertia[b, 2]
                bw0 = i0 * (rb[0] * om0 + rb[3] * om1 + rb[6] * om2)
                bw1 = i1 * (rb[1] * om0 + rb[4] * om1 + rb[7] * om2)
                bw2 = i2 * (rb[2] * om0 + rb[5] * om1 + rb[8] * om2)
                bz0 = i0 * (rb[0] * ot0 + rb[3] * ot1 + rb[6] * ot2)
                bz1 = i1 * (rb[1] * ot0 + rb[4] * ot1 + rb[7] * ot2)
                bz2 = i2 * (rb[2] * ot0 + rb[5] * ot1 + rb[8] * ot2)
                sw0 = rb[0] * bw0 + rb[1] * bw1 + rb[2] * bw2
                sw1 = rb[3] * bw0 + rb[4] * bw1 + rb[5] * bw2
                sw2 = rb[6] * bw0 + rb[7] * bw1 + rb[8] * bw2
                sz0 = rb[0] * bz0 + rb[1] * bz1 + rb[2] * bz2
                sz1 = rb[3] * bz0 + rb[4] * bz1 + rb[5] * bz2
                sz2 = rb[6] * bz0 + rb[7] * bz1 + rb[8] * bz2
                m = body_mass[b]
                qg = m * gravity
                q1, q2, q3 = m * a0, m * a1, m * a2
                ws_bodies[b, 0] = qg  # gravity force m g x (components 1, 2 zero)
                ws_bodies[b, 1] = q1
                ws_bodies[b, 2] = q2
                ws_bodies[b, 3] = q3
                ws_bodies[b, 4] = p2 * qg  # p x (qg, 0, 0) = (0, p_z qg, -p_y qg)
                ws_bodies[b, 5] = -p1 * qg
                ws_bodies[b, 6] = (p1 * q3 - p2 * q2) + sz0 + (om1 * sw2 - om2 * sw1)
                ws_bodies[b, 7] = (p2 * q1 - p0 * q3) + sz1 + (om2 * sw0 - om0 * sw2)
                ws_bodies[b, 8] = (p0 * q2 - p1 * q1) + sz2 + (om0 * sw1 - om1 * sw0)
        # the frame at the segment end; at the tip only its velocity (the tip speed)
        lc = _local(k, i, seg_len[i])
        vel = _global_velocity(fr, lc)
        if i == n_seg - 1:
            for c in range(3):
                tip_v[t, c] = vel[c]
            break
        gl = _global(fr, lc)
        _rotate_frame(fr, lc, fnew)
        for c in range(3):
            fnew[9 + c] = gl[c]
            fnew[12 + c] = vel[c]
            fnew[15 + c] = gl[3 + c]
            fnew[18 + c] = gl[6 + c]
            fnew[21 + c] = gl[9 + c]
        for c in range(fr.shape[0]):
            fr[c] = fnew[c]
    # integrals beyond every piece start, from the tip
    for p in range(n_pieces - 1, -1, -1):
        for c in range(8):
            ws_pieces[p, c] += ws_pieces[p + 1, c]
    for b in range(n_b - 2, -1, -1):
        for c in range(9):
            ws_bodies[b, c] += ws_bodies[b + 1, c]
    for g in range(groups.shape[0]):  # runs of sections in one piece of 16 nodes
        a, b, p = groups[g, 0], groups[g, 1], groups[g, 2]
        _partial_block(wt, vals, piece_node[p], a, b, part)
    last = -1  # the partial piece whose rows of node values v0 .. v7 are
    v0 = v1 = v2 = v3 = v4 = v5 = v6 = v7 = vals[0, 0:0]
    for r in range(runs.shape[0]):  # the loads, run by run of one first piece and body
        a, b = runs[r, 0], runs[r, 1]
        tile = b - a >= _OUTPUT_TILE
        pf, fb = sec_first[a], sec_body[a]
        p0, p1, p2, p3 = ws_pieces[pf, 0], ws_pieces[pf, 1], ws_pieces[pf, 2], ws_pieces[pf, 3]
        p4, p5, p6, p7 = ws_pieces[pf, 4], ws_pieces[pf, 5], ws_pieces[pf, 6], ws_pieces[pf, 7]
        q = _body_terms(ws_bodies, fb)
        for j in range(a, b):  # one by one, or the sums over partial pieces for the tiles
            s0, s1, s2, s3, s4, s5, s6, s7 = p0, p1, p2, p3, p4, p5, p6, p7
            p = sec_part[j]
            if blocked[j]:  # a section of a run inside its piece: taken by _partial_block
                if tile:
                    continue
                s0, s1, s2, s3 = s0 + part[0, j], s1 + part[1, j], s2 + part[2, j], s3 + part[3, j]
                s4, s5, s6, s7 = s4 + part[4, j], s5 + part[5, j], s6 + part[6, j], s7 + part[7, j]
            elif p >= 0:
                if p != last:  # slices made once per piece (they cost what a sum does)
                    last = p
                    n0, n1 = piece_node[p], piece_node[p + 1]
                    v0, v1, v2, v3 = vals[0, n0:n1], vals[1, n0:n1], vals[2, n0:n1], vals[3, n0:n1]
                    v4, v5, v6, v7 = vals[4, n0:n1], vals[5, n0:n1], vals[6, n0:n1], vals[7, n0:n1]
                d0, d1, d2, d3, d4, d5, d6, d7 = _partial_sums(
                    sec_weight[j], v0, v1, v2, v3, v4, v5, v6, v7
                )
                if tile:  # kept for the tiles
                    part[0, j], part[1, j], part[2, j], part[3, j] = d0, d1, d2, d3
                    part[4, j], part[5, j], part[6, j], part[7, j] = d4, d5, d6, d7
                    continue
                s0, s1, s2, s3 = s0 + d0, s1 + d1, s2 + d2, s3 + d3
                s4, s5, s6, s7 = s4 + d4, s5 + d5, s6 + d6, s7 + d7
            elif tile:
                for c in range(8):
                    part[c, j] = 0.0
                continue
            sums = (s0, s1, s2, s3, s4, s5, s6, s7)
            _store_loads(
                out, t, j, gravity, mass_beyond[j], pos[0, j], pos[1, j], pos[2, j], sums, q
            )
        if tile:
            _output_tiles(
                out, t, a, b, part, pos, mass_beyond, ws_pieces, pf, ws_bodies, fb, gravity
            )


#: Fewest sections of a run of :func:`_output_runs` whose loads :func:`_output_tiles`
#: writes (eight at a time; :data:`tailload.model.loading_tiles.OUTPUT_TILE`).
_OUTPUT_TILE = 8


def _output_runs(sec_first, sec_body):
    """The runs of consecutive sections with the same first piece wholly beyond them and
    the same first body at or beyond them: ``runs (n_r, 2)`` rows (first section, end),
    covering every section in order (layout only: the same at every sample)."""
    n_s = sec_first.shape[0]
    found = np.zeros((n_s, 2), np.int64)
    n_r = 0
    j = 0
    while j < n_s:
        e = j + 1
        while e < n_s and sec_first[e] == sec_first[j] and sec_body[e] == sec_body[j]:
            e += 1
        found[n_r, 0], found[n_r, 1] = j, e
        n_r += 1
        j = e
    return found[:n_r].copy()


def _body_terms(bodies, fb):
    """Row ``fb`` of the bodies' sums ``bodies (n_b + 1, 9)`` as 9 numbers (the row of
    zeros after the last body where none lies at or beyond a section)."""
    return (
        bodies[fb, 0], bodies[fb, 1], bodies[fb, 2], bodies[fb, 3], bodies[fb, 4],
        bodies[fb, 5], bodies[fb, 6], bodies[fb, 7], bodies[fb, 8],
    )  # fmt: skip


def _store_loads(out, t, j, gravity, mass, x0, x1, x2, sums, q):
    """The loads [N, N m] of section ``j`` into ``out[t, :, j]``: from the sums beyond it
    ``sums`` (8 numbers: inertia force, the base moment's inertial part, the first moments
    the gravity moment takes), the terms of the bodies at or beyond it ``q``
    (:func:`_body_terms`), the mass beyond it [kg] and its position ``(x0, x1, x2)`` [m].

    ``n_grv = (-g m_beyond - q_g, 0, 0)``, ``n_in = -s_F - q_F``, and the moments about
    the section ``m = -(big) - p x n`` (``docs/conventions.md``, "Loading").
    """
    s0, s1, s2, s3, s4, s5, s6, s7 = sums
    ng0 = -gravity * mass - q[0]
    ni0, ni1, ni2 = -s0 - q[1], -s1 - q[2], -s2 - q[3]
    bi0, bi1, bi2 = s3 + q[6], s4 + q[7], s5 + q[8]
    bg1, bg2 = gravity * s7 + q[4], -gravity * s6 + q[5]
    # m = -big - p x n, with n_grv = (ng0, 0, 0); + 0.0 turns negative zeros into zeros
    g0, i0, i1, i2 = ng0 + 0.0, ni0 + 0.0, ni1 + 0.0, ni2 + 0.0
    m1, m2 = -bg1 - x2 * ng0 + 0.0, -bg2 + x1 * ng0 + 0.0
    k0 = -bi0 - (x1 * ni2 - x2 * ni1) + 0.0
    k1 = -bi1 - (x2 * ni0 - x0 * ni2) + 0.0
    k2 = -bi2 - (x0 * ni1 - x1 * ni0) + 0.0
    out[t, 0, j, 0], out[t, 0, j, 1], out[t, 0, j, 2] = g0, 0.0, 0.0
    out[t, 1, j, 0], out[t, 1, j, 1], out[t, 1, j, 2] = i0, i1, i2
    out[t, 2, j, 0], out[t, 2, j, 1], out[t, 2, j, 2] = 0.0, m1, m2
    out[t, 3, j, 0], out[t, 3, j, 1], out[t, 3, j, 2] = k0, k1, k2
    # totals = gravity + inertia
    out[t, 4, j, 0], out[t, 4, j, 1], out[t, 4, j, 2] = g0 + i0, 0.0 + i1, 0.0 + i2
    out[t, 5, j, 0], out[t, 5, j, 1], out[t, 5, j, 2] = 0.0 + k0, m1 + k1, m2 + k2


def _section_outputs(out, t, a, b, part, pos, mass_beyond, pieces, pf, bodies, fb, gravity):
    """:func:`_store_loads` of sections ``a .. b - 1``, which share their first piece wholly
    beyond (``pieces[pf]``: the sums beyond its start) and their first body beyond
    (``fb``), their sums over their partial pieces in ``part[:, j]`` (zero where none):
    what :func:`_output_tiles` writes."""
    q = _body_terms(bodies, fb)
    for j in range(a, b):
        sums = (
            pieces[pf, 0] + part[0, j], pieces[pf, 1] + part[1, j], pieces[pf, 2] + part[2, j],
            pieces[pf, 3] + part[3, j], pieces[pf, 4] + part[4, j], pieces[pf, 5] + part[5, j],
            pieces[pf, 6] + part[6, j], pieces[pf, 7] + part[7, j],
        )  # fmt: skip
        _store_loads(out, t, j, gravity, mass_beyond[j], pos[0, j], pos[1, j], pos[2, j], sums, q)


def _output_tiles(out, t, a, b, part, pos, mass_beyond, pieces, pf, bodies, fb, gravity):
    """:func:`_section_outputs` of a run of at least ``_OUTPUT_TILE`` sections (``out``
    C-contiguous, as :func:`_rows` requires). Compiled, it is
    :func:`tailload.model.loading_tiles.output_tiles` (eight sections per instruction, the
    same operations: the same numbers to round-off); uncompiled, this loop."""
    _section_outputs(out, t, a, b, part, pos, mass_beyond, pieces, pf, bodies, fb, gravity)


def _run_vector(times, state, ints, floats, out, tip_v):
    """:func:`_run` (same arguments, results and return value) with :func:`_sample_vector`."""
    lay, ws, dur, wp = _unpack(ints, floats)
    vals = np.empty((8, max(ints[1], 1)))
    pos = ws[3].reshape((3, ints[3]))  # the scalar loop's (n_s, 3) positions, component first
    starts = _section_starts(lay[8], ints[0])
    edges, k = _edges(dur), np.empty((3, ints[0], 2))
    rows = _rows(out)
    groups, blocked = _section_groups(lay[11], lay[7])
    # the partial weights node first, section last (whole tiles of padding after)
    wt = np.zeros((lay[12].shape[1], ints[3] + _TILE))
    wt[:, : ints[3]] = lay[12].T
    part = np.empty((8, ints[3] + _TILE))
    runs = _output_runs(lay[10], lay[13])
    work = (vals, pos, starts, groups, blocked, wt, part, runs)
    return _samples_vector(times, state, lay, ws, dur, wp, edges, k, out, rows, tip_v, work)


def _samples_vector(times, state, lay, ws, dur, wp, edges, k, out, rows, tip_v, work):
    """The sample loop of :func:`_run_vector` (compiled without reference counting: it
    allocates nothing, every array belongs to its caller)."""
    n_t = times.shape[0] if dur.shape[0] > 0 else state.shape[1]
    bad = -1
    for t in range(n_t):
        _curvatures(t, times, state, edges, dur, wp, k)
        ws[2][:, :] = 0.0
        _sample_vector(k, lay, ws, out, tip_v, t, work)
        if bad < 0 and not _finite(rows, t):  # checked while the sample is in cache
            bad = t
    return bad


def _run_moving_vector(times, state, ints, floats, base, out, tip_v):
    """:func:`_run_moving` (same arguments, results and return value), each segment's
    nodes several at a time (:func:`_sample_moving` with ``vector``)."""
    lay, ws0, dur, wp = _unpack(ints, floats)
    ws = _moving_workspace(ints, ws0)
    edges, k = _edges(dur), np.empty((3, ints[0], 2))
    rows = _rows(out)
    return _samples_moving_vector(times, state, lay, ws, dur, wp, edges, k, out, rows, tip_v, base)


def _samples_moving_vector(times, state, lay, ws, dur, wp, edges, k, out, rows, tip_v, base):
    """The sample loop of :func:`_run_moving_vector` (compiled without reference counting:
    it allocates nothing, every array belongs to its caller)."""
    n_t = times.shape[0] if dur.shape[0] > 0 else state.shape[1]
    bad = -1
    for t in range(n_t):
        _curvatures(t, times, state, edges, dur, wp, k)
        ws[2][:, :] = 0.0
        _sample_moving(k, lay, ws, out, tip_v, t, base[t], True)
        if bad < 0 and not _finite(rows, t):  # checked while the sample is in cache
            bad = t
    return bad


def _pairwise_sum(x, lo, hi):
    """numpy's sum of ``x[lo:hi]`` along a contiguous axis (``pairwise_sum``), bit for bit."""
    n = hi - lo
    if n < 8:
        res = 0.0
        for i in range(lo, hi):
            res += x[i]
        return res
    if n <= 128:
        r0, r1, r2, r3 = x[lo], x[lo + 1], x[lo + 2], x[lo + 3]
        r4, r5, r6, r7 = x[lo + 4], x[lo + 5], x[lo + 6], x[lo + 7]
        i = lo + 8
        end = lo + n - n % 8
        while i < end:
            r0 += x[i]
            r1 += x[i + 1]
            r2 += x[i + 2]
            r3 += x[i + 3]
            r4 += x[i + 4]
            r5 += x[i + 5]
            r6 += x[i + 6]
            r7 += x[i + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < hi:
            res += x[i]
            i += 1
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return _pairwise_sum(x, lo, lo + n2) + _pairwise_sum(x, lo + n2, hi)


def _density_rows(segments, joints, blend):
    """:meth:`tailload.model.tail.Tail.density_pieces` as an array ``(n_rows, 5)``: start,
    end [m], rhoA at both [kg/m], segment; the same operations in the same order.

    ``segments (n_seg, 4)``: every segment's length [m], mass [kg] and relative density at
    its start and end; ``joints (n_seg + 1,)`` [m] (``Tail.joints``); ``blend`` [m].
    """
    n_seg = segments.shape[0]
    ends = np.empty((n_seg, 2))
    for i in range(n_seg):  # Segment.linear_density
        a, b = segments[i, 2], segments[i, 3]
        scale = segments[i, 1] / (segments[i, 0] * 0.5 * (a + b))
        ends[i, 0] = a * scale
        ends[i, 1] = b * scale
    jump = np.zeros(n_seg + 1, np.bool_)  # jump[j + 1]: the density jumps at joint j + 1
    if blend > 0.0:
        for j in range(n_seg - 1):  # tailload.model.tail._jumps
            left, right = ends[j, 1], ends[j + 1, 0]
            if abs(left - right) > _CONTINUITY_RTOL * max(abs(left), abs(right)):
                jump[j + 1] = True
    rows = np.empty((3 * n_seg, 5))
    n = 0
    w = blend
    for i in range(n_seg):
        lo, hi = joints[i], joints[i + 1]
        start_blend = jump[i]
        end_blend = jump[i + 1]
        a = lo + w if start_blend else lo
        b = hi - w if end_blend else hi
        if start_blend:
            sj = lo
            r_lo = _rho(ends, segments, joints, i - 1, sj - w)
            r_hi = _rho(ends, segments, joints, i, sj + w)
            mid = 0.5 * (r_lo + r_hi)
            rows[n, 0], rows[n, 1], rows[n, 2], rows[n, 3], rows[n, 4] = sj, sj + w, mid, r_hi, i
            n += 1
        r_a = _rho(ends, segments, joints, i, a)
        r_b = _rho(ends, segments, joints, i, b)
        rows[n, 0], rows[n, 1], rows[n, 2], rows[n, 3], rows[n, 4] = a, b, r_a, r_b, i
        n += 1
        if end_blend:
            sj = hi
            r_lo = _rho(ends, segments, joints, i, sj - w)
            r_hi = _rho(ends, segments, joints, i + 1, sj + w)
            mid = 0.5 * (r_lo + r_hi)
            rows[n, 0], rows[n, 1], rows[n, 2], rows[n, 3], rows[n, 4] = sj - w, sj, r_lo, mid, i
            n += 1
    return rows[:n]


def _rho(ends, segments, joints, i, s):
    """rhoA [kg/m] of segment ``i`` at arc length ``s`` [m] (as ``Tail.density_pieces``)."""
    r0, r1 = ends[i, 0], ends[i, 1]
    return r0 + (r1 - r0) * (s - joints[i]) / segments[i, 0]


def _joint_layout(
    gravity,
    c_rot,
    segments,
    joints,
    length,
    blend,
    k_max,
    max_angle,
    gl_x,
    gl_w,
    body_s,
    body_mass,
    body_inertia,
    durations,
    waypoints,
):
    """The packed layout (:func:`pack`, :func:`with_waypoints`) for sections at the joints.

    What :func:`tailload.model.loading._layout` and :func:`with_waypoints` give for the
    sections ``joints[:-1]`` (clipped to ``length``), with the same operations in the same
    order (compiled without contractions): the density pieces (:func:`_density_rows` of
    ``segments (n_seg, 4)``: length [m], mass [kg], relative density at start and end; and
    ``blend`` [m]) cut as :func:`tailload.model.loading._pieces` cuts them
    (``numpy.linspace``), Gauss-Legendre nodes ``gl_x``, ``gl_w``, and the mass beyond
    every section summed as numpy sums it (pairwise along a contiguous axis with one
    section, row by row with more). ``body_s`` sorted (stable). Returns ``(ints, floats)``,
    both empty when a section is not at a piece edge, or the pieces are too many (the
    caller then takes the general layout).
    """
    n_seg = segments.shape[0]
    seg_len = segments[:, 0]
    density = _density_rows(segments, joints, blend)
    n_g = gl_x.shape[0]
    n_dp = density.shape[0]
    empty = (np.empty(0, np.int64), np.empty(0))
    n_subs = np.empty(n_dp, np.int64)
    n_p = 0
    for d in range(n_dp):
        parts = k_max[int(density[d, 4])] * (density[d, 1] - density[d, 0]) / max_angle
        if not parts <= 1e6:
            return empty
        n_sub = max(1, int(math.ceil(parts)))
        n_subs[d] = n_sub
        n_p += n_sub
    lo_p = np.empty(n_p)
    hi_p = np.empty(n_p)
    rho0_p = np.empty(n_p)
    slope_p = np.empty(n_p)
    seg_p = np.empty(n_p, np.int64)
    p = 0
    for d in range(n_dp):
        start, end = density[d, 0], density[d, 1]
        slope = (density[d, 3] - density[d, 2]) / (end - start)
        rho0 = density[d, 2] - slope * start
        n_sub = n_subs[d]
        step = (end - start) / n_sub  # numpy.linspace(start, end, n_sub + 1)
        for q in range(n_sub):
            if n_sub == 1:
                a, b = start, end
            elif step == 0.0:
                a = q / n_sub * (end - start) + start
                b = end if q + 1 == n_sub else (q + 1) / n_sub * (end - start) + start
            else:
                a = q * step + start
                b = end if q + 1 == n_sub else (q + 1) * step + start
            lo_p[p], hi_p[p], rho0_p[p], slope_p[p] = a, b, rho0, slope
            seg_p[p] = int(density[d, 4])
            p += 1
    edges = np.empty(n_p + 1)
    edges[:n_p] = lo_p
    edges[n_p] = length
    n_s = n_seg
    tol = 1e-15 * length
    sec_s = np.empty(n_s)
    sec_first = np.empty(n_s, np.int64)
    for j in range(n_s):
        sv = min(joints[j], length)
        sec_s[j] = sv
        near = min(max(np.searchsorted(edges, sv), 1), n_p) - 1
        if abs(sv - edges[near]) <= tol:
            sec_first[j] = near
        elif abs(sv - edges[near + 1]) <= tol:
            sec_first[j] = near + 1
        else:
            return empty  # inside a piece: partial weights (the general layout)
    n_nodes = n_p * n_g
    node_sigma = np.empty(n_nodes)
    node_weight = np.empty(n_nodes)
    node_piece = np.empty(n_nodes, np.int64)
    for p in range(n_p):
        half = 0.5 * (hi_p[p] - lo_p[p])
        mid = 0.5 * (lo_p[p] + hi_p[p])
        for q in range(n_g):
            s = mid + half * gl_x[q]
            node_weight[p * n_g + q] = half * gl_w[q] * (rho0_p[p] + slope_p[p] * s)
            node_sigma[p * n_g + q] = s - joints[seg_p[p]]
            node_piece[p * n_g + q] = p
    node_start = np.empty(n_seg + 1, np.int64)
    for i in range(n_seg + 1):  # searchsorted(segment of every node, i, side="left")
        first = n_nodes
        for p in range(n_p):
            if seg_p[p] >= i:
                first = p * n_g
                break
        node_start[i] = first
    mass_beyond = np.zeros(n_s)
    column = np.empty(n_nodes)
    for i in range(n_seg):
        a, b = node_start[i], node_start[i + 1]
        for j in range(n_s):
            for q in range(a, b):
                column[q] = node_weight[q] if node_piece[q] >= sec_first[j] else 0.0
            if n_s == 1:  # a contiguous axis: numpy's pairwise sum
                total = _pairwise_sum(column, a, b)
            else:  # rows added one by one
                total = column[a] if b > a else 0.0
                for q in range(a + 1, b):
                    total = total + column[q]
            mass_beyond[j] = mass_beyond[j] + total
    n_b = body_s.shape[0]
    body_seg = np.empty(n_b, np.int64)
    body_sigma = np.empty(n_b)
    for m in range(n_b):
        seg = min(max(np.searchsorted(joints, body_s[m], side="right") - 1, 0), n_seg - 1)
        body_seg[m] = seg
        body_sigma[m] = body_s[m] - joints[seg]
    n_span = durations.shape[0]
    ints = np.empty(_HEAD + n_seg + 1 + n_nodes + n_p + 1 + 4 * n_s + n_b, np.int64)
    ints[0], ints[1], ints[2], ints[3] = n_seg, n_nodes, n_p, n_s
    ints[4], ints[5], ints[6] = n_b, n_g, n_span
    o = _HEAD
    ints[o : o + n_seg + 1] = node_start
    o += n_seg + 1
    ints[o : o + n_nodes] = node_piece
    o += n_nodes
    for p in range(n_p + 1):
        ints[o + p] = p * n_g
    o += n_p + 1
    for j in range(n_s):
        seg = min(max(np.searchsorted(joints, sec_s[j], side="right") - 1, 0), n_seg - 1)
        ints[o + j] = seg  # section segment
        ints[o + n_s + j] = sec_first[j]
        ints[o + 2 * n_s + j] = -1  # no partial piece
        ints[o + 3 * n_s + j] = np.searchsorted(body_s, sec_s[j] - tol)
    o += 4 * n_s
    ints[o : o + n_b] = body_seg
    floats = np.zeros(
        2 + n_seg + 2 * n_nodes + n_s + n_s * n_g + n_s + 5 * n_b + n_span + waypoints.size
    )
    floats[0], floats[1] = gravity, c_rot
    o = 2
    floats[o : o + n_seg] = seg_len
    o += n_seg
    floats[o : o + n_nodes] = node_sigma
    floats[o + n_nodes : o + 2 * n_nodes] = node_weight
    o += 2 * n_nodes
    for j in range(n_s):
        seg = ints[_HEAD + n_seg + 1 + n_nodes + n_p + 1 + j]
        floats[o + j] = sec_s[j] - joints[seg]
    o += n_s + n_s * n_g  # the partial weights stay zero
    floats[o : o + n_s] = mass_beyond
    o += n_s
    floats[o : o + n_b] = body_sigma
    floats[o + n_b : o + 2 * n_b] = body_mass
    o += 2 * n_b
    floats[o : o + 3 * n_b] = body_inertia.ravel()
    o += 3 * n_b
    floats[o : o + n_span] = durations
    floats[o + n_span :] = waypoints.ravel()
    return ints, floats


def _checked_joint_layout(
    times,
    max_bend,
    gravity,
    c_rot,
    segments,
    joints,
    length,
    blend,
    max_angle,
    gl_x,
    gl_w,
    body_s,
    body_mass,
    body_inertia,
    durations,
    waypoints,
):
    """:func:`_joint_layout` after the checks of :func:`tailload.model.loading.joint_layout`.

    Returns ``(status, ints, floats)``: status 1 (arrays empty) if a time [s] of ``times``
    is not finite, 2 if a segment bends by more than ``max_bend`` [rad] (its largest
    curvature, the largest ``hypot`` of its ``waypoints (n_seg, n_span + 1, 2)`` [1/m] as
    ``WaypointTrajectory.max_curvature``, times its length), else 0 and the layout of
    :func:`_joint_layout` for these curvatures (the remaining arguments are its own).
    """
    empty = (np.empty(0, np.int64), np.empty(0))
    n_bad = 0
    for i in range(times.shape[0]):
        n_bad += not (abs(times[i]) <= _FLOAT_MAX)
    if n_bad > 0:
        return 1, empty[0], empty[1]
    n_seg = segments.shape[0]
    k_max = np.empty(n_seg)
    bent = False
    for i in range(n_seg):
        k = math.hypot(waypoints[i, 0, 0], waypoints[i, 0, 1])
        for w in range(1, waypoints.shape[1]):
            v = math.hypot(waypoints[i, w, 0], waypoints[i, w, 1])
            if k == k and not v <= k:  # numpy's maximum: a nan is kept
                k = v
        k_max[i] = k
        if not k * segments[i, 0] <= max_bend:
            bent = True
    if bent:
        return 2, empty[0], empty[1]
    ints, floats = _joint_layout(
        gravity,
        c_rot,
        segments,
        joints,
        length,
        blend,
        k_max,
        max_angle,
        gl_x,
        gl_w,
        body_s,
        body_mass,
        body_inertia,
        durations,
        waypoints,
    )
    return 0, ints, floats


_VECTOR: dict[str, Callable[..., Any]] = {}


def vector_kernels() -> dict[str, Callable[..., Any]]:
    """``{"run": ..., "run_moving": ..., "checked_layout": ...}``: :func:`_run_vector`,
    :func:`_run_moving_vector` and :func:`_checked_joint_layout` (the checks, then
    :func:`_joint_layout`), compiled.

    As :func:`kernels` (built ahead of time or just in time); the layout is compiled
    without contractions (the roundings of numpy's operations).
    """
    return _VECTOR or _filled(
        _VECTOR,
        {
            "run": _run_vector,
            "run_moving": _run_moving_vector,
            "checked_layout": _checked_joint_layout,
        },
        jit_vector_kernels,
    )


_JIT_VECTOR: dict[str, Callable[..., Any]] = {}


def jit_vector_kernels() -> dict[str, Callable[..., Any]]:
    """:func:`vector_kernels` as numba's just-in-time dispatchers."""
    if _JIT_VECTOR:
        return _JIT_VECTOR
    import numba

    jit_helpers()  # the helpers above become inline functions
    jit, inline, borrowing = _decorators()
    g = globals()
    from tailload.model import loading_tiles

    g["_output_tiles"] = loading_tiles.output_tiles  # eight sections per instruction
    for name in (
        "_nodes_series",
        "_positions_series",
        "_section_starts",
        "_section_groups",
        "_output_runs",
        "_body_terms",
        "_store_loads",
        "_section_outputs",
        "_sample_vector",
    ):
        g[name] = inline(g[name])
    g["_samples_vector"] = borrowing(g["_samples_vector"])
    g["_samples_moving_vector"] = borrowing(g["_samples_moving_vector"])
    for name in ("_pairwise_sum", "_density_rows", "_rho", "_joint_layout"):
        g[name] = numba.njit(cache=True, error_model="numpy")(g[name])
    _JIT_VECTOR.update(
        {
            "run": jit(_run_vector),
            "run_moving": jit(_run_moving_vector),
            "checked_layout": numba.njit(cache=True, error_model="numpy")(_checked_joint_layout),
        }
    )
    return _JIT_VECTOR

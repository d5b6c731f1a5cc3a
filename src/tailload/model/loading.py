"""Internal loads along the tail and the wrench it exerts on the robot (paper Eqs. 1-5).

With the tip free (``n(L) = m(L) = 0``, Eq. 3) the rod balance of Eq. 2,
``n_s = rhoA (p_tt + g x)`` and ``m_s = R rhoJ R^T w_t + w x (R rhoJ R^T w) - p_s x n``,
integrates in closed form to

    n(s) = -int_s^L q ds'                         q = rhoA (p_tt + g x)
    m(s) = -int_s^L (p x q + h) ds' - p(s) x n(s)  h = R rhoJ R^T w_t + w x R rhoJ R^T w

(``docs/conventions.md``, "Loading"), so no differential equation is solved: the integrals
are evaluated by Gauss-Legendre quadrature on pieces of arc length where the
integrand is analytic (between joints and blend edges), each piece subdivided so
that it bends by at most ``max_piece_angle``; the error falls exponentially with the
node count (asserted in the tests). A requested arc length inside a piece takes the
exact integral, over the rest of the piece, of the polynomial interpolating the
integrand at that piece's nodes (twice as many there), so the cost is linear in the
number of arc lengths. Discrete bodies add jumps ``-m_b (p_tt + g x)`` to ``n`` and
``-(J_b w_t + w x J_b w)`` to ``m``.

The gravitational part (Eq. 4) keeps only ``g``; the inertial part (Eq. 5) only
the time derivatives; the total is their sum. Reported internal loads at ``s`` are
those the proximal side carries across the section, bodies at ``s`` included, so
``n(0), m(0)`` is the base wrench: ``f = n(0)``, ``m = m(0)`` on the robot.

In a moving base (:class:`~tailload.model.base_frame.BaseMotion`) ``p_tt``, ``w``, ``w_t``
are the absolute acceleration and rates in base components and ``g x`` is ``-g_B``; the
gravitational part holds the ``g_B`` terms, the inertial part all others
(``docs/conventions.md``, "Moving base").

Every time sample is one pass of a compiled loop (:mod:`tailload.model.loading_kernel`:
kinematics, integrands and sums, no temporary arrays); the plain-numpy implementation
this replaced is kept in :mod:`tailload.model.loading_reference` as an independent check.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import NoReturn, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailload.model.base_frame import BaseMotion
from tailload.model.kinematics import check_trajectory
from tailload.model.tail import Tail
from tailload.model.trajectory import Trajectory, WaypointTrajectory
from tailload.native.calls import CallSite

__all__ = [
    "QuadratureOptions",
    "Wrench",
    "BaseLoading",
    "InternalLoading",
    "base_loading",
    "internal_loading",
]

Array = NDArray[np.float64]

#: Largest bending angle of one segment [rad] (|curvature| x length, ~159 turns); beyond it
#: the quadrature would need an unbounded number of pieces.
MAX_BEND_ANGLE = 1000.0


def _check_finite_loads(t: Array, result: dict[str, Array], sl: slice) -> None:
    """Raise ValueError at the first time whose loads overflowed (a motion far too fast)."""
    bad = ~(np.isfinite(result["fi"][sl]) & np.isfinite(result["mi"][sl])).all(axis=(1, 2))
    if np.any(bad):
        raise ValueError(
            f"trajectory: the motion is too fast to represent: the inertial loads overflow at "
            f"t = {t[np.argmax(bad)]:g} s (check the span durations and the curvature changes)"
        )


def check_bend_angles(tail: Tail, k_max: Array) -> None:
    """Raise ValueError unless every segment bends by at most :data:`MAX_BEND_ANGLE`.

    Parameters
    ----------
    tail : Tail
        The tail (segment lengths [m]).
    k_max : ndarray, shape (n_seg,)
        Largest bending magnitude of each segment [1/m].
    """
    for i, (k, seg) in enumerate(zip(np.asarray(k_max, dtype=float).tolist(), tail.segments)):
        angle = k * seg.length
        if not angle <= MAX_BEND_ANGLE:
            raise ValueError(
                f"trajectory.segments[{i}]: bends segment {i} by {angle:.3g} rad "
                f"(|curvature| x length); at most {MAX_BEND_ANGLE:g} rad is supported"
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class QuadratureOptions:
    """Numerical settings of the loading integrals.

    Parameters
    ----------
    max_piece_angle : float
        Largest bending angle [rad] of one quadrature piece, > 0. Default 1.6.
    nodes : int
        Gauss-Legendre nodes per piece, >= 2 (twice as many in a piece holding a
        requested arc length of :func:`internal_loading`). Default 8: the error is at
        round-off level (below 1e-14 of the peak loads, even for segments bent by
        3 pi; ``tests/test_loading.py`` asserts the exponential convergence).
    chunk : int
        Time samples between progress reports, and evaluated at once from a
        trajectory other than :class:`~tailload.model.trajectory.WaypointTrajectory`
        (bounds memory), >= 1. Default 1024.
    """

    max_piece_angle: float = 1.6
    nodes: int = 8
    chunk: int = 1024

    def __post_init__(self) -> None:
        if not (np.isfinite(self.max_piece_angle) and self.max_piece_angle > 0):
            raise ValueError(f"max_piece_angle: must be > 0, got {self.max_piece_angle}")
        if not isinstance(self.nodes, int) or self.nodes < 2:
            raise ValueError(f"nodes: must be an integer >= 2, got {self.nodes!r}")
        if not isinstance(self.chunk, int) or self.chunk < 1:
            raise ValueError(f"chunk: must be an integer >= 1, got {self.chunk!r}")


@dataclass(frozen=True, slots=True)
class Wrench:
    """A force [N] and a moment [N m], arrays of shape ``(..., 3)`` in the base frame."""

    force: Array
    moment: Array

    def __add__(self, other: Wrench) -> Wrench:
        return Wrench(self.force + other.force, self.moment + other.moment)


@dataclass(frozen=True, slots=True, kw_only=True)
class BaseLoading:
    """The wrench the tail exerts on the robot at the base, split by cause.

    Attributes
    ----------
    time : ndarray, shape (n_t,)
        Times [s].
    total, gravity, inertia : Wrench
        Force [N] and moment about the base point [N m], shape ``(n_t, 3)``,
        base frame; ``total = gravity + inertia`` (paper Eqs. 2, 4, 5).
    """

    time: Array
    total: Wrench
    gravity: Wrench
    inertia: Wrench


@dataclass(frozen=True, slots=True, kw_only=True)
class InternalLoading:
    """Internal force ``n`` [N] and moment ``m`` [N m] along the tail.

    Attributes
    ----------
    time : ndarray, shape (n_t,)
        Times [s].
    s : ndarray, shape (n_s,)
        Arc lengths [m].
    total, gravity, inertia : Wrench
        Arrays ``(n_t, n_s, 3)`` in the base frame: the load that the part of the
        tail beyond ``s`` (bodies at ``s`` included) applies to the part before it.
    """

    time: Array
    s: Array
    total: Wrench
    gravity: Wrench
    inertia: Wrench


@functools.lru_cache(maxsize=16)
def _gauss_legendre(n: int) -> tuple[Array, Array]:
    """Gauss-Legendre nodes and weights on [-1, 1] (cached: leggauss costs ~0.2 ms)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def _max_curvature(trajectory: Trajectory, t: Array, chunks: list[slice]) -> Array:
    """Largest bending magnitude of each segment [1/m] over the run.

    Exact for waypoint trajectories (the peak is at a waypoint); for any other
    trajectory, the largest value over the sampled times.
    """
    peak = getattr(trajectory, "max_curvature", None)
    if callable(peak):
        return np.asarray(peak(), dtype=float)
    out = np.zeros(trajectory.n_segments)
    for sl in chunks:
        curv = trajectory.evaluate(t[sl]).curvature
        out = np.maximum(out, np.max(np.hypot(curv[..., 0], curv[..., 1]), axis=0))
    return out


def _check_times(tail: Tail, trajectory: Trajectory, t: ArrayLike) -> Array:
    check_trajectory(tail, trajectory)
    t_arr = np.ascontiguousarray(t, dtype=np.float64)  # at least one-dimensional
    if t_arr.ndim != 1:
        raise ValueError(f"t: must be one-dimensional, got shape {t_arr.shape}")
    # a finite sum proves every time finite (an overflowing sum falls to the full test);
    # a few times are summed as Python floats, faster than a numpy reduction
    if t_arr.shape[0] <= _FEW:
        total = sum(t_arr.tolist())
    else:
        with np.errstate(over="ignore", invalid="ignore"):  # inf - inf, overflow: tested below
            total = t_arr.sum()
    if not math.isfinite(total) and not np.all(np.isfinite(t_arr)):
        raise ValueError("t: must be finite (no NaN or infinity)")
    return t_arr


#: Up to this many times, a call sums them as Python floats (see :func:`_check_times`).
_FEW = 32


def _chunks(n: int, size: int) -> list[slice]:
    return [slice(i, min(i + size, n)) for i in range(0, n, size)] or [slice(0, 0)]


_BASE = np.zeros(1)
_BASE.setflags(write=False)
_BASE_KEY = _BASE.tobytes()
_DEFAULT_OPTIONS = QuadratureOptions()
_NO_STATE = np.zeros((3, 0, 1, 2))

#: The one-call compiled loop of :func:`_loads` and that of :func:`run_joint_layout`:
#: times ``ascontiguousarray(t, dtype=float64)``, one-dimensional; the packed layout's
#: arrays one-dimensional int64 and float64 (:func:`_prepare`, :func:`joint_layout`); the
#: outputs fresh ``numpy.empty`` arrays. The arrays' flags are the rest of their types.
_RUN_SITE = CallSite()
_JOINTS_SITE = CallSite()
#: The compiled checked layout of :func:`joint_layout`: the times as above, the waypoints
#: ``ascontiguousarray`` of a trajectory's (float64, three-dimensional; read-only as made,
#: writable as unpickled), every other argument made by :func:`_joint_layout_arguments`
#: (Python floats; fresh arrays, or cached and constant ones, of fixed dtype and dimensions).
_CHECKED_LAYOUT_SITE = CallSite()


@dataclass(frozen=True, slots=True)
class _Layout:
    """Quadrature nodes, pieces, sections and bodies as the arrays of the compiled loop.

    ``arrays`` is the tuple described in :mod:`tailload.model.loading_kernel`.
    """

    arrays: tuple
    n_nodes: int
    ints: NDArray[np.int64]
    floats: Array


def _pieces(tail: Tail, k_max: Array, options: QuadratureOptions) -> list[tuple]:
    """``(start, end, segment, rho_start, slope)`` of every quadrature piece, base to tip.

    The density pieces (``rhoA`` linear, within one segment), each cut into equal parts
    that bend by at most ``max_piece_angle``.
    """
    out = []
    k_of = [float(k) for k in k_max]
    for dp in tail.density_pieces():
        slope = (dp.rho_end - dp.rho_start) / (dp.end - dp.start)
        n_sub = max(1, math.ceil(k_of[dp.segment] * (dp.end - dp.start) / options.max_piece_angle))
        rho0 = dp.rho_start - slope * dp.start
        if n_sub == 1:  # what linspace gives for one part: the ends themselves
            out.append((float(dp.start), float(dp.end), dp.segment, rho0, slope))
            continue
        sub = np.linspace(dp.start, dp.end, n_sub + 1).tolist()
        for lo, hi in zip(sub[:-1], sub[1:]):
            out.append((lo, hi, dp.segment, rho0, slope))
    return out


def _segment_index(joints: Array, s: Array) -> NDArray[np.intp]:
    """:meth:`Tail.segment_index` with the tail's joints at hand (not computed again)."""
    idx = np.searchsorted(joints, s, side="right") - 1
    return np.clip(idx, 0, joints.shape[0] - 2).astype(np.intp)


@functools.lru_cache(maxsize=64)
def _layout_cached(tail: Tail, k_max: bytes, s: bytes, options: QuadratureOptions) -> _Layout:
    return _layout(tail, np.frombuffer(k_max), np.frombuffer(s), options)


def _layout(tail: Tail, k_max: Array, s_arr: Array, options: QuadratureOptions) -> _Layout:
    """Nodes of every piece, and for every section the pieces and bodies beyond it.

    A section closer than ``1e-15 L`` to a piece edge takes every piece from that edge
    on; one inside a piece also gets that piece's interpolatory partial weights, and
    such a piece carries ``2 nodes`` Gauss-Legendre nodes (the interpolating polynomial
    of degree ``2 nodes - 1`` integrates the smooth integrand to round-off over any
    part of a piece, as the Gauss rule over the whole piece).
    """
    kernel = _kernel_module()
    pieces = _pieces(tail, k_max, options)
    n_p = len(pieces)
    joints = tail.joints
    length = tail.length
    tol = 1e-15 * length
    edges = np.array([p[0] for p in pieces] + [length])
    n_s = s_arr.shape[0]
    sec_first = np.empty(n_s, np.intp)
    sec_part = np.full(n_s, -1, np.intp)
    near = np.clip(np.searchsorted(edges, s_arr), 1, n_p) - 1  # edges[near] <= s, roughly
    for j, sv in enumerate(s_arr):
        lo, hi = near[j], near[j] + 1
        if abs(sv - edges[lo]) <= tol:
            sec_first[j] = lo
        elif abs(sv - edges[hi]) <= tol:
            sec_first[j] = hi
        else:
            p = int(np.searchsorted(edges, sv, side="right")) - 1
            p = min(max(p, 0), n_p - 1)
            sec_first[j], sec_part[j] = p + 1, p
    split = set(sec_part[sec_part >= 0].tolist())
    if split:
        node_s, node_w, node_piece, piece_node = [], [], [], [0]
        for k, (lo, hi, _seg, rho0, slope) in enumerate(pieces):
            gl_x, gl_w = _gauss_legendre(2 * options.nodes if k in split else options.nodes)
            half = 0.5 * (hi - lo)
            s_nodes = 0.5 * (lo + hi) + half * gl_x
            node_s.append(s_nodes)
            node_w.append(half * gl_w * (rho0 + slope * s_nodes))
            node_piece.append(np.full(gl_x.shape[0], k, np.intp))
            piece_node.append(piece_node[-1] + gl_x.shape[0])
        s_nodes = np.concatenate(node_s)
        weights = np.concatenate(node_w)
        piece_of_node = np.concatenate(node_piece)
    else:  # every piece has the same nodes: the same operations, all pieces at once
        gl_x, gl_w = _gauss_legendre(options.nodes)
        lo_p, hi_p, _seg_p, rho0_p, slope_p = (np.array(c, dtype=float) for c in zip(*pieces))
        half_p = (0.5 * (hi_p - lo_p))[:, None]
        s_2d = (0.5 * (lo_p + hi_p))[:, None] + half_p * gl_x
        w_2d = half_p * gl_w * (rho0_p[:, None] + slope_p[:, None] * s_2d)
        s_nodes, weights = s_2d.ravel(), w_2d.ravel()
        piece_of_node = np.repeat(np.arange(n_p, dtype=np.intp), gl_x.shape[0])
        piece_node = list(range(0, (n_p + 1) * gl_x.shape[0], gl_x.shape[0]))
    seg_of_piece = np.array([p[2] for p in pieces], np.intp)
    seg_of_node = seg_of_piece[piece_of_node]
    n_seg = len(tail.segments)
    node_start = np.searchsorted(seg_of_node, np.arange(n_seg + 1), side="left").astype(np.intp)
    n_max = max(2 * options.nodes if split else options.nodes, 1)
    sec_weight = np.zeros((n_s, n_max))
    # the mass of the pieces beyond each section, summed node by node from the base in each
    # segment, then segment by segment (the order of the numpy implementation: the same
    # rounding, so a tail at rest gives the same gravity force to the last bit)
    mass_beyond = np.zeros(n_s)
    for i in range(n_seg):
        nodes_i = slice(node_start[i], node_start[i + 1])
        beyond = piece_of_node[nodes_i, None] >= sec_first[None, :]
        mass_beyond = mass_beyond + np.where(beyond, weights[nodes_i, None], 0.0).sum(axis=0)
    for j in range(n_s):
        p = sec_part[j]
        if p >= 0:
            lo, hi, _seg, rho0, slope = pieces[p]
            nodes = slice(piece_node[p], piece_node[p + 1])
            u = (2.0 * s_arr[j] - lo - hi) / (hi - lo)
            w = kernel.partial_weights(piece_node[p + 1] - piece_node[p], np.array([u]))[0]
            w = 0.5 * (hi - lo) * w * (rho0 + slope * s_nodes[nodes])
            sec_weight[j, : w.shape[0]] = w
            mass_beyond[j] += w.sum()
    sec_seg = _segment_index(joints, s_arr)
    sec_sigma = s_arr - joints[sec_seg]
    body_s = np.array([b.s for b in tail.bodies], dtype=float)
    order = np.argsort(body_s, kind="stable")
    body_s = body_s[order]
    body_seg = _segment_index(joints, body_s)
    body_mass = np.array([tail.bodies[i].mass for i in order], dtype=float)
    body_inertia = np.array([tail.bodies[i].inertia for i in order], dtype=float).reshape(-1, 3)
    sec_body = np.searchsorted(body_s, s_arr - tol, side="left").astype(np.intp)
    arrays = (
        float(tail.gravity),
        0.25 * tail.radius**2,
        np.array([seg.length for seg in tail.segments]),
        node_start,
        s_nodes - joints[seg_of_node],
        weights,
        piece_of_node,
        np.asarray(piece_node, np.intp),
        sec_seg,
        sec_sigma,
        sec_first,
        sec_part,
        sec_weight,
        sec_body,
        mass_beyond,
        body_seg,
        body_s - joints[body_seg],
        body_mass,
        body_inertia,
    )
    ints, floats = kernel.pack(arrays)
    return _Layout(arrays=arrays, n_nodes=int(s_nodes.shape[0]), ints=ints, floats=floats)


@dataclass(frozen=True, slots=True)
class _Prepared:
    """The packed arrays of a call (layout, and a waypoint trajectory's spans)."""

    ints: NDArray[np.int64]
    floats: Array
    waypoints: bool
    #: ``flags.num`` of ``ints`` and ``floats`` (arrays of this module's own, never changed
    #: after they are made): their part of a call site's key.
    flags: tuple[int, int]


#: The last prepared calls, by the identity of tail, trajectory and options and the
#: value of the sections (the objects are immutable; they are kept alive here, so their
#: identities cannot be reused while they are remembered).
_RECENT: list[tuple[Tail, Trajectory, QuadratureOptions, bytes, _Prepared]] = []


@functools.cache
def _kernel_module() -> ModuleType:
    """:mod:`tailload.model.loading_kernel`, imported on first use.

    Not at the top: it brings the machinery of ahead-of-time modules, which a process
    that only builds tails and trajectories never needs; and an import statement inside
    a function costs more per call than this cached lookup.
    """
    from tailload.model import loading_kernel

    return loading_kernel


def _prepare(
    tail: Tail, trajectory: Trajectory, t_arr: Array, s_arr: Array, options: QuadratureOptions
) -> _Prepared:
    """The packed arrays of a call, from the last ones when tail, motion and sections recur."""
    waypoints = type(trajectory) is WaypointTrajectory
    key = _BASE_KEY if s_arr is _BASE else s_arr.tobytes()
    if waypoints:
        for r_tail, r_traj, r_opt, r_key, prep in _RECENT:
            if r_tail is tail and r_traj is trajectory and r_opt is options and r_key == key:
                return prep
        k_max = np.asarray(trajectory.max_curvature(), dtype=np.float64)  # type: ignore[attr-defined]
    else:
        k_max = _max_curvature(trajectory, t_arr, _chunks(t_arr.shape[0], options.chunk))
    check_bend_angles(tail, k_max)
    layout = _layout_cached(tail, np.ascontiguousarray(k_max).tobytes(), key, options)
    if not waypoints:
        return _Prepared(layout.ints, layout.floats, False, _flags(layout.ints, layout.floats))
    ints, floats = _kernel_module().with_waypoints(
        layout.ints,
        layout.floats,
        np.asarray(trajectory.durations, dtype=np.float64),  # type: ignore[attr-defined]
        np.asarray(trajectory.waypoints, dtype=np.float64),  # type: ignore[attr-defined]
    )
    prep = _Prepared(ints, floats, True, _flags(ints, floats))
    _RECENT.insert(0, (tail, trajectory, options, key, prep))
    del _RECENT[8:]
    return prep


def _flags(ints: NDArray[np.int64], floats: Array) -> tuple[int, int]:
    return ints.flags.num, floats.flags.num


def _loads(
    tail: Tail,
    trajectory: Trajectory,
    t_arr: Array,
    s_arr: Array,
    options: QuadratureOptions,
    progress: Callable[[int, int], None] | None,
    base_motion: BaseMotion | None = None,
) -> tuple[Array, Array]:
    """Loads ``(n_t, 6, n_s, 3)`` and the tip velocity ``(n_t, 3)`` [m/s], compiled loop.

    Along axis 1: gravity force, inertia force, gravity moment, inertia moment, total
    force [N], total moment [N m]. With a base motion the moving-base loop runs (the
    tip velocity is then still the one relative to the base frame).
    """
    n_t, n_s = t_arr.shape[0], s_arr.shape[0]
    base = None if base_motion is None else _base_samples(base_motion, t_arr, tail)
    prep = _prepare(tail, trajectory, t_arr, s_arr, options)
    out = np.empty((n_t, 6, n_s, 3))
    tip = np.empty((n_t, 3))
    compiled = _kernel_module().kernels()
    if prep.waypoints and progress is None:  # one call over all samples, nothing to slice
        if base is None:  # the times' flags and the layout's: what this call's types vary by
            key = (t_arr.flags.num, prep.flags)
            bad = _RUN_SITE(
                compiled["run"], key, t_arr, _NO_STATE, prep.ints, prep.floats, out, tip
            )
        else:
            bad = compiled["run_moving"](t_arr, _NO_STATE, prep.ints, prep.floats, base, out, tip)
        if bad >= 0:  # the compiled loop gives inf or nan, silently, for a motion too fast
            _too_fast(trajectory, t_arr, bad)
        return out, tip
    # a waypoint trajectory is evaluated inside the loop; any other one chunk by chunk
    run, run_moving = compiled["run"], compiled["run_moving"]
    chunks = _chunks(n_t, options.chunk)
    bad = -1
    for sl in chunks:
        if prep.waypoints:
            if base is None:
                first = run(t_arr[sl], _NO_STATE, prep.ints, prep.floats, out[sl], tip[sl])
            else:
                first = run_moving(
                    t_arr[sl], _NO_STATE, prep.ints, prep.floats, base[sl], out[sl], tip[sl]
                )
        else:
            with np.errstate(over="ignore", invalid="ignore"):  # reported below, by time
                state = np.array(trajectory.evaluate(t_arr[sl]), dtype=float)
            if base is None:
                first = run(t_arr[sl], state, prep.ints, prep.floats, out[sl], tip[sl])
            else:
                first = run_moving(
                    t_arr[sl], state, prep.ints, prep.floats, base[sl], out[sl], tip[sl]
                )
        if first >= 0 and bad < 0:
            bad = sl.start + first
        if progress is not None:
            progress(sl.stop, n_t)
    if bad >= 0:  # the compiled loop gives inf or nan, silently, for a motion too fast
        _too_fast(trajectory, t_arr, bad)
    return out, tip


def _too_fast(trajectory: Trajectory, t_arr: Array, bad: int) -> NoReturn:
    """Raise the error of loads that overflow at sample ``bad`` (a motion too fast)."""
    trajectory.evaluate(t_arr[bad : bad + 1])  # names a span too short, if that is why
    raise ValueError(
        f"trajectory: the motion is too fast to represent: the inertial loads overflow at "
        f"t = {t_arr[bad]:g} s (check the span durations and the curvature changes)"
    )


def _base_samples(base_motion: BaseMotion | None, t_arr: Array, tail: Tail) -> Array | None:
    """The base motion at the times, ``(n_t, 12)`` (:meth:`BaseMotion.samples`), or None."""
    if base_motion is None:
        return None
    if not isinstance(base_motion, BaseMotion):
        raise ValueError(
            f"base_motion: must be a BaseMotion or None, got {type(base_motion).__name__}"
        )
    return base_motion.samples(t_arr, tail.gravity)


def internal_loading(
    tail: Tail,
    trajectory: Trajectory,
    t: ArrayLike,
    s: ArrayLike,
    *,
    options: QuadratureOptions | None = None,
    progress: Callable[[int, int], None] | None = None,
    base_motion: BaseMotion | None = None,
) -> InternalLoading:
    """Internal force ``n(s, t)`` and moment ``m(s, t)`` along the tail.

    Parameters
    ----------
    tail : Tail
        The tail.
    trajectory : Trajectory
        Its motion.
    t : array_like, shape (n_t,)
        Times [s].
    s : array_like, shape (n_s,)
        Arc lengths [m] in ``[0, L]``, any order.
    options : QuadratureOptions, optional
        Numerical settings.
    progress : callable, optional
        Called as ``progress(done, total)`` after every chunk of time samples.
    base_motion : BaseMotion, optional
        Motion of the base frame (angular velocity, angular acceleration, base-point
        acceleration, gravity vector; base-frame components). None: the base is fixed
        in an inertial frame and gravity is ``(-tail.gravity, 0, 0)``.

    Returns
    -------
    InternalLoading
        Arrays ``(n_t, n_s, 3)`` [N], [N m], base frame, split by cause. At
        ``s = 0`` this is the base wrench; at the tip it vanishes (Eq. 3) unless a
        body sits there. With a base motion the gravitational part holds the terms of
        ``g_B``, the inertial part all others (relative motion and base motion).

    Notes
    -----
    The cost is linear in ``n_s``: the quadrature nodes are those of the base wrench
    (the pieces do not depend on ``s``); a section inside a piece adds the exact
    integral, over the part of the piece beyond it, of the polynomial interpolating
    the integrand at that piece's nodes (``2 nodes`` of them in such a piece).
    """
    options = options or _DEFAULT_OPTIONS
    t_arr = _check_times(tail, trajectory, t)
    s_arr = internal_arc_lengths(tail, s)
    out, _ = _loads(tail, trajectory, t_arr, s_arr, options, progress, base_motion)
    return _internal(t_arr, s_arr, out)


def internal_arc_lengths(tail: Tail, s: ArrayLike) -> Array:
    """Checked arc lengths ``s`` [m] of :func:`internal_loading`, clipped to ``L``."""
    s_arr = np.atleast_1d(np.asarray(s, dtype=float))
    if s_arr.ndim != 1:
        raise ValueError(f"s: must be one-dimensional, got shape {s_arr.shape}")
    tail.check_arc_lengths(s_arr)
    return np.ascontiguousarray(np.minimum(s_arr, tail.length))


def loading_pass(
    tail: Tail,
    trajectory: Trajectory,
    t: ArrayLike,
    s: ArrayLike,
    *,
    options: QuadratureOptions | None = None,
) -> tuple[InternalLoading, Array]:
    """:func:`internal_loading` and, from the same pass, the tip velocity ``(n_t, 3)`` [m/s].

    The velocity of the cross-section at ``s = L`` in the base frame, as
    :func:`tailload.compute_kinematics` gives it.
    """
    options = options or _DEFAULT_OPTIONS
    t_arr = _check_times(tail, trajectory, t)
    s_arr = internal_arc_lengths(tail, s)
    out, tip = _loads(tail, trajectory, t_arr, s_arr, options, None)
    return _internal(t_arr, s_arr, out), tip


def load_parts(out: Array) -> tuple[Array, Array, Array, Array, Array, Array]:
    """The six loads of the compiled loop's output ``out (n_t, 6, ...)`` (:func:`_loads`,
    :func:`run_joint_layout`), as views: total force [N], total moment [N m], gravity
    force, gravity moment, inertia force, inertia moment."""
    return out[:, 4], out[:, 5], out[:, 0], out[:, 2], out[:, 1], out[:, 3]


def _internal(t_arr: Array, s_arr: Array, out: Array) -> InternalLoading:
    """The loads of :func:`_loads` as an :class:`InternalLoading` (views, no copies)."""
    f, m, f_g, m_g, f_i, m_i = load_parts(out)
    return InternalLoading(
        time=t_arr,
        s=s_arr,
        total=Wrench(f, m),
        gravity=Wrench(f_g, m_g),
        inertia=Wrench(f_i, m_i),
    )


def base_loading(
    tail: Tail,
    trajectory: Trajectory,
    t: ArrayLike,
    *,
    options: QuadratureOptions | None = None,
    progress: Callable[[int, int], None] | None = None,
    base_motion: BaseMotion | None = None,
) -> BaseLoading:
    """The wrench the tail exerts on the robot at times ``t``.

    Parameters
    ----------
    tail : Tail
        The tail.
    trajectory : Trajectory
        Its motion, one curvature pair per segment.
    t : array_like, shape (n_t,)
        Times [s].
    options : QuadratureOptions, optional
        Numerical settings; the defaults give machine-precision results.
    progress : callable, optional
        Called as ``progress(done, total)`` after every chunk of time samples.
    base_motion : BaseMotion, optional
        Motion of the base frame (base-frame components); None: a fixed base, gravity
        ``(-tail.gravity, 0, 0)``, today's results bit for bit.

    Returns
    -------
    BaseLoading
        Force [N] and moment about the base point [N m], shape ``(n_t, 3)``, base
        frame: what the tail exerts on the robot, split into gravitational (the terms
        of the gravity vector) and inertial parts (all others).

    Notes
    -----
    ``f = n(0) = -int_0^L rhoA (p_tt + g x) ds`` and
    ``m = m(0) = -int_0^L [p x rhoA (p_tt + g x) + R rhoJ R^T w_t + w x R rhoJ R^T w] ds``
    (``docs/conventions.md``, "Loading"; paper Eqs. 2-5), bodies added as point terms.
    In a moving base ``p_tt``, ``w``, ``w_t`` are the absolute acceleration and rates
    and ``-g x`` is the vector ``g_B`` (``docs/conventions.md``, "Moving base").

    Examples
    --------
    >>> import numpy as np
    >>> from tailload import Tail, WaypointTrajectory
    >>> tail = Tail.uniform(length=0.5, mass=2.25)
    >>> rest = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 0.0]])
    >>> load = base_loading(tail, rest, [0.0])
    >>> np.round(load.total.force[0], 4), np.round(load.total.moment[0], 6)
    (array([-22.0725,   0.    ,   0.    ]), array([ 0.      , -5.518125,  0.      ]))
    """
    options = options or _DEFAULT_OPTIONS
    t_arr = _check_times(tail, trajectory, t)
    out, _ = _loads(tail, trajectory, t_arr, _BASE, options, progress, base_motion)
    return _base_loading_of(t_arr, out)


# The result objects of :func:`base_loading`, made without the frozen dataclasses'
# ``__init__`` (one ``object.__setattr__`` call per field: with the field slots set
# directly, 5 of a one-sample call's 22 us become 2 here); the objects are the same
# (a test compares them with ones made by the constructors).
_new = object.__new__
_WRENCH_FIELDS = tuple(getattr(Wrench, name).__set__ for name in ("force", "moment"))
_BASE_FIELDS = tuple(
    getattr(BaseLoading, name).__set__ for name in ("time", "total", "gravity", "inertia")
)


#: The indices of :func:`load_parts` at the first section, made once (slices are built
#: anew at every ``out[:, 4, 0]``): total force, total moment, gravity force, gravity
#: moment, inertia force, inertia moment.
_AT_BASE = tuple((slice(None), part, 0) for part in (4, 5, 0, 2, 1, 3))


def _base_loading_of(t_arr: Array, out: Array) -> BaseLoading:
    """The :class:`BaseLoading` of the compiled loop's output at the base section (views)."""
    i_f, i_m, i_fg, i_mg, i_fi, i_mi = _AT_BASE
    set_force, set_moment = _WRENCH_FIELDS
    set_time, set_total, set_gravity, set_inertia = _BASE_FIELDS
    b = _new(BaseLoading)
    set_time(b, t_arr)
    w = _new(Wrench)
    set_force(w, out[i_f])
    set_moment(w, out[i_m])
    set_total(b, w)
    w = _new(Wrench)
    set_force(w, out[i_fg])
    set_moment(w, out[i_mg])
    set_gravity(b, w)
    w = _new(Wrench)
    set_force(w, out[i_fi])
    set_moment(w, out[i_mi])
    set_inertia(b, w)
    return b


def joint_loading_pass(
    tail: Tail,
    trajectory: Trajectory,
    t: ArrayLike,
    *,
    options: QuadratureOptions | None = None,
) -> tuple[InternalLoading, Array]:
    """:func:`loading_pass` at the joints ``tail.joints[:-1]`` (the base and every segment start).

    The same results (the same operations in the same order), with less Python: for a
    :class:`~tailload.model.trajectory.WaypointTrajectory` on the compiled engine the
    layout is built in one compiled call
    (:func:`tailload.model.loading_kernel._joint_layout`), then run by the same loop
    (:func:`tailload.model.loading_kernel._run_vector`, each segment's nodes several at a
    time); otherwise this is :func:`loading_pass`. What the sweeps compute for every case.

    Parameters
    ----------
    tail : Tail
        The tail.
    trajectory : Trajectory
        Its motion.
    t : array_like, shape (n_t,)
        Times [s].
    options : QuadratureOptions, optional
        Numerical settings.

    Returns
    -------
    InternalLoading, ndarray
        The internal loads at the ``n_seg`` joints, ``(n_t, n_seg, 3)`` [N], [N m], and the
        tip velocity ``(n_t, 3)`` [m/s], base frame.
    """
    options = options or _DEFAULT_OPTIONS
    layout = joint_layout(tail, trajectory, t, options=options)
    if layout is None:
        return loading_pass(tail, trajectory, t, tail.joints[:-1], options=options)
    out, tip = run_joint_layout(layout)
    return _internal(layout.times, np.minimum(layout.joints[:-1], tail.length), out), tip


@dataclass(frozen=True, slots=True)
class JointLayout:
    """A case checked and laid out for the compiled loop at its joints (:func:`joint_layout`).

    Attributes
    ----------
    trajectory : WaypointTrajectory
        The motion (named in the error of a motion too fast).
    times : ndarray, shape (n_t,)
        Times [s], checked.
    joints : ndarray, shape (n_seg + 1,)
        ``tail.joints`` [m].
    ints, floats : ndarray
        The packed layout (:func:`tailload.model.loading_kernel._joint_layout`).
    """

    trajectory: WaypointTrajectory
    times: Array
    joints: Array
    ints: NDArray[np.int64]
    floats: Array


def joint_layout(
    tail: Tail,
    trajectory: Trajectory,
    t: ArrayLike,
    *,
    options: QuadratureOptions | None = None,
) -> JointLayout | None:
    """The checks of :func:`joint_loading_pass` and the compiled layout at the joints, or None.

    Parameters
    ----------
    tail, trajectory, t, options
        As :func:`joint_loading_pass`.

    Returns
    -------
    JointLayout or None
        None where :func:`joint_loading_pass` takes :func:`loading_pass`: not a
        :class:`~tailload.model.trajectory.WaypointTrajectory`, no compiler, or a joint
        inside a quadrature piece.

    Raises
    ------
    ValueError
        As :func:`joint_loading_pass`: times not finite, a segment bent too far.
    """
    kernels = _kernel_module()
    if type(trajectory) is not WaypointTrajectory or not kernels.compiled():
        return None
    options = options or _DEFAULT_OPTIONS
    t_arr = np.ascontiguousarray(t, dtype=np.float64)
    if t_arr.ndim != 1 or trajectory.n_segments != len(tail.segments):
        t_arr = _check_times(tail, trajectory, t)  # raises
    joints = tail.joints
    # the finite times and the bends checked in the compiled call, as the checks check them
    args = _joint_layout_arguments(tail, trajectory, joints, options)
    waypoints = cast(Array, args[-1])
    key = (t_arr.flags.num, waypoints.flags.num)  # the times', the waypoints' (made or unpickled)
    layout = kernels.vector_kernels()["checked_layout"]
    status, ints, floats = _CHECKED_LAYOUT_SITE(layout, key, t_arr, MAX_BEND_ANGLE, *args)
    if status != 0:  # their errors, in their order
        _check_times(tail, trajectory, t_arr)
        check_bend_angles(tail, trajectory.max_curvature())
        return None  # (not reached: one of them raises)
    if ints.shape[0] == 0:  # a joint inside a quadrature piece: the general layout
        return None
    return JointLayout(trajectory=trajectory, times=t_arr, joints=joints, ints=ints, floats=floats)


def run_joint_layout(layout: JointLayout) -> tuple[Array, Array]:
    """The compiled loop on a :class:`JointLayout`: the loads at the joints, the tip velocity.

    Returns
    -------
    ndarray, ndarray
        The loads ``(n_t, 6, n_seg, 3)`` at the joints but the tip (gravity force, inertia
        force [N], gravity moment, inertia moment [N m], total force, total moment; base
        frame) and the tip velocity ``(n_t, 3)`` [m/s].

    Raises
    ------
    ValueError
        The motion is too fast to represent (loads not finite), as :func:`joint_loading_pass`.
    """
    t_arr = layout.times
    n_t, n_s = t_arr.shape[0], layout.joints.shape[0] - 1
    out = np.empty((n_t, 6, n_s, 3))
    tip = np.empty((n_t, 3))
    run = _kernel_module().vector_kernels()["run"]
    key = (t_arr.flags.num, layout.ints.flags.num, layout.floats.flags.num)
    bad = _JOINTS_SITE(run, key, t_arr, _NO_STATE, layout.ints, layout.floats, out, tip)
    if bad >= 0:  # as _loads: the compiled loop gives inf or nan for a motion too fast
        _too_fast(layout.trajectory, t_arr, bad)
    return out, tip


_NO_BODIES = (np.zeros(0), np.zeros(0), np.zeros((0, 3)))


def _joint_layout_arguments(
    tail: Tail,
    trajectory: WaypointTrajectory,
    joints: Array,
    options: QuadratureOptions,
) -> tuple[object, ...]:
    """The arguments of :func:`tailload.model.loading_kernel._checked_joint_layout` after
    the times and the largest bend, for a tail, its motion and its ``joints`` [m]."""
    segments = np.array(
        [(seg.length, seg.mass, *seg.density) for seg in tail.segments], dtype=np.float64
    )
    if tail.bodies:
        bodies = sorted(tail.bodies, key=lambda b: b.s)  # stable, as the general layout's argsort
        body_arrays = (
            np.array([b.s for b in bodies], dtype=np.float64),
            np.array([b.mass for b in bodies], dtype=np.float64),
            np.array([b.inertia for b in bodies], dtype=np.float64).reshape(-1, 3),
        )
    else:
        body_arrays = _NO_BODIES
    gl_x, gl_w = _gauss_legendre(options.nodes)
    return (
        float(tail.gravity),
        0.25 * tail.radius**2,
        segments,
        joints,
        tail.length,
        float(tail.blend),
        float(options.max_piece_angle),
        gl_x,
        gl_w,
        *body_arrays,
        np.asarray(trajectory.durations, dtype=np.float64),
        np.ascontiguousarray(trajectory.waypoints, dtype=np.float64),
    )

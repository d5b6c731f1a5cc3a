"""Scalar metrics of a case: what a designer compares across a sweep.

For each of the 18 base-wrench series (force and moment components, total,
gravitational and inertial; named as the columns of :data:`tailload.results.solution.CSV_COLUMNS`:
``fx ... mz``, ``fx_grv ... mz_grv``, ``fx_inr ... mz_inr``) the statistics of
:data:`STATISTICS`; for every segment joint (joint ``j`` is the start of segment
``j``, joint 0 the base) the peak magnitude of the internal force and moment the
structure carries there; and the path length of the tip.

Time integrals (impulse, RMS, tip path) use composite Simpson's rule on the time
samples (``scipy.integrate.simpson``); the samples need not be uniform.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailload.model.loading import (
    InternalLoading,
    JointLayout,
    QuadratureOptions,
    joint_layout,
    load_parts,
    loading_pass,
    run_joint_layout,
)
from tailload.native.calls import CallSite

__all__ = [
    "SERIES",
    "STATISTICS",
    "CaseMetrics",
    "series_statistics",
    "case_metrics",
    "case_metrics_reference",
    "PreparedCase",
    "prepare_case",
    "prepared_metrics",
    "sample_times",
    "metric_names",
    "metric_attributes",
    "RANGE_PCT_ZERO",
    "simpson_weights",
]

if TYPE_CHECKING:
    from tailload.cases.tail_case import Case

Array = NDArray[np.float64]

#: Base-wrench series, in the order of the CSV columns after ``t``.
SERIES: tuple[str, ...] = tuple(
    f"{q}{c}{part}" for part in ("", "_grv", "_inr") for q in ("f", "m") for c in "xyz"
)

#: Statistics of a series ``v(t)``, in output order.
STATISTICS: tuple[str, ...] = (
    "peak",  # max |v|
    "peak_time",  # first time of max |v|
    "min",
    "max",
    "range",  # max - min
    "range_pct",  # 100 (max - min) / |v(0)|
    "rms",  # sqrt(1/T int v^2 dt)
    "impulse",  # int v dt
)

#: ``range_pct`` is NaN when ``|v(0)| <= RANGE_PCT_ZERO * max |v|`` (no meaningful initial value).
RANGE_PCT_ZERO = 1e-9


def series_statistics(time: ArrayLike, values: ArrayLike) -> dict[str, Array]:
    """The :data:`STATISTICS` of series sampled at ``time``, along axis 0.

    Parameters
    ----------
    time : array_like, shape (n_t,)
        Sample times [s], increasing, n_t >= 2.
    values : array_like, shape (n_t, ...)
        The series (any unit U), time first.

    Returns
    -------
    dict of str to ndarray, each of shape ``values.shape[1:]``
        ``peak`` [U] = max |v|; ``peak_time`` [s] its first time; ``min``, ``max``,
        ``range`` = max - min [U]; ``range_pct`` [%] = 100 range / |v(t0)|, NaN when
        ``|v(t0)|`` is zero (below ``RANGE_PCT_ZERO`` of the peak); ``rms`` [U] =
        sqrt(int v^2 dt / T); ``impulse`` [U s] = int v dt (Simpson's rule).
    """
    t = np.asarray(time, dtype=float)
    v = np.asarray(values, dtype=float)
    _check_series(t, v)
    return _statistics(t, v)[0]


def _check_series(t: Array, v: Array) -> None:
    """Raise ValueError unless ``t`` is increasing with >= 2 samples, one per row of ``v``."""
    if t.ndim != 1 or t.shape[0] < 2:
        raise ValueError(f"time: must be one-dimensional with >= 2 samples, got shape {t.shape}")
    if v.shape[:1] != t.shape:
        raise ValueError(
            f"values: must have {t.shape[0]} samples along axis 0, got shape {v.shape}"
        )
    if not np.all(np.diff(t) > 0):
        raise ValueError("time: must be strictly increasing")


def _statistics(t: Array, v: Array, extra: Array | None = None) -> tuple[dict[str, Array], float]:
    """:func:`series_statistics` of checked arrays, and ``int extra dt`` in the same pass.

    The time integrals of ``v``, ``v^2`` and ``extra`` (shape ``(n_t,)``) are one call of
    Simpson's rule on the stacked columns (each column integrates as on its own).
    """
    absv = np.abs(v)
    peak = absv.max(axis=0)
    peak_time = t[absv.argmax(axis=0)]
    vmin, vmax = v.min(axis=0), v.max(axis=0)
    rng = vmax - vmin
    v0 = absv[0]
    meaningful = v0 > RANGE_PCT_ZERO * peak
    pct = np.full(rng.shape, np.nan)
    np.divide(100.0 * rng, v0, out=pct, where=meaningful)
    duration = t[-1] - t[0]
    flat = v.reshape(v.shape[0], -1)
    columns = [flat, flat * flat] + ([] if extra is None else [extra.reshape(-1, 1)])
    from scipy.integrate import simpson  # not on the compiled path (its import is slow)

    integrals = simpson(np.concatenate(columns, axis=1), x=t, axis=0)
    n = flat.shape[1]
    impulse = integrals[:n].reshape(v.shape[1:])
    mean_square = np.maximum(integrals[n : 2 * n].reshape(v.shape[1:]) / duration, 0.0)
    stats = {
        "peak": peak,
        "peak_time": peak_time,
        "min": vmin,
        "max": vmax,
        "range": rng,
        "range_pct": pct,
        "rms": np.sqrt(mean_square),
        "impulse": np.asarray(impulse),
    }
    return stats, (float(integrals[2 * n]) if extra is not None else 0.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class CaseMetrics:
    """Metrics of one case and, optionally, its base series.

    Attributes
    ----------
    values : ndarray, shape (n_metrics,)
        In the order of :func:`metric_names` for the case's number of segments.
    time : ndarray, shape (n_t,)
        Sample times [s].
    series : ndarray, shape (n_t, 18) or None
        The base series in :data:`SERIES` order [N], [N m], base frame.
    """

    values: Array
    time: Array
    series: Array | None = None


def metric_names(n_segments: int) -> tuple[str, ...]:
    """Names of the metrics of a tail with ``n_segments`` segments, in output order.

    ``{series}_{statistic}`` for every series and statistic, then for every joint
    ``j`` (0 = base): ``joint{j}_s``, ``joint{j}_force_peak``,
    ``joint{j}_force_peak_time``, ``joint{j}_moment_peak``, ``joint{j}_moment_peak_time``;
    then ``tip_path_length``.
    """
    names = [f"{s}_{stat}" for s in SERIES for stat in STATISTICS]
    for j in range(n_segments):
        names += [
            f"joint{j}_s",
            f"joint{j}_force_peak",
            f"joint{j}_force_peak_time",
            f"joint{j}_moment_peak",
            f"joint{j}_moment_peak_time",
        ]
    names.append("tip_path_length")
    return tuple(names)


_PART = {"": "total", "_grv": "gravitational part", "_inr": "inertial part"}
_STAT_LONG = {
    "peak": "peak |value|",
    "peak_time": "time of peak |value|",
    "min": "minimum",
    "max": "maximum",
    "range": "range (max - min)",
    "range_pct": "range as % of |initial value|",
    "rms": "RMS over time",
    "impulse": "time integral (impulse)",
}


def metric_attributes(name: str) -> dict[str, str]:
    """``units`` and ``long_name`` of a metric named as in :func:`metric_names`."""
    if name == "tip_path_length":
        return {"units": "m", "long_name": "path length travelled by the tip"}
    if name.startswith("joint"):
        j, rest = name[5:].split("_", 1)
        where = "base (s = 0)" if j == "0" else f"joint {j} (start of segment {j})"
        if rest == "s":
            return {"units": "m", "long_name": f"arc length of {where}"}
        what, stat = rest.split("_", 1)
        unit = "N" if what == "force" else "N m"
        if stat == "peak_time":
            return {"units": "s", "long_name": f"time of peak internal {what} magnitude at {where}"}
        return {"units": unit, "long_name": f"peak internal {what} magnitude at {where}"}
    series = next(s for s in sorted(SERIES, key=len, reverse=True) if name.startswith(s + "_"))
    stat = name[len(series) + 1 :]
    base_unit = "N" if series[0] == "f" else "N m"
    unit = {"peak_time": "s", "range_pct": "%", "impulse": f"{base_unit} s"}.get(stat, base_unit)
    quantity = "force" if series[0] == "f" else "moment"
    part = _PART[series[2:]]
    return {
        "units": unit,
        "long_name": f"{_STAT_LONG[stat]} of base {quantity} {series[1]} ({part}) on the robot",
    }


def case_metrics(
    case: Case, *, series: bool = False, options: QuadratureOptions | None = None
) -> CaseMetrics:
    """All metrics of a case in one pass of the engine.

    Parameters
    ----------
    case : Case
        The case (its own time samples are used).
    series : bool
        Also return the base series ``(n_t, 18)``.
    options : QuadratureOptions, optional
        Numerical settings of the loading integrals.

    Returns
    -------
    CaseMetrics
        Values in the order of ``metric_names(len(case.tail.segments))``.

    Notes
    -----
    One pass of the compiled loading loop at the joints
    (:func:`tailload.model.loading.joint_loading_pass`) gives the internal loads there
    (``s = 0`` is the base wrench, ``f = n(0)``, ``m = m(0)``) and the tip velocity; the
    tip path length is ``int |v_tip| dt``. Then one compiled pass over the samples gives
    every statistic, the joint peaks and the path length, with the time integrals as
    weighted sums (:func:`simpson_weights`: SciPy's Simpson rule to round-off). Without
    numba (``TAILLOAD_NO_NUMBA``), or should a value not be finite, numpy computes the same
    metrics statistic by statistic (:func:`series_statistics`, ``scipy.integrate.simpson``).
    The values are those of :func:`case_metrics_reference` to round-off (the same
    operations in the same order; ``tests/test_sweep_kernel.py``).
    """
    return prepared_metrics(prepare_case(case, options=options), series=series)


@dataclass(frozen=True, slots=True)
class PreparedCase:
    """A case checked and laid out for :func:`prepared_metrics` (:func:`prepare_case`).

    Attributes
    ----------
    case : Case
        The case.
    time : ndarray, shape (n_t,)
        Its time samples [s].
    layout : JointLayout or None
        The compiled loop's layout at the joints; None: the general path.
    options : QuadratureOptions or None
        Numerical settings.
    """

    case: Case
    time: Array
    layout: JointLayout | None
    options: QuadratureOptions | None


def prepare_case(case: Case, *, options: QuadratureOptions | None = None) -> PreparedCase:
    """The first half of :func:`case_metrics`: the checks and the layout of the loading loop.

    The two halves can run apart, e.g. the first for a few cases, then the second for each
    of them (the Python work of the first then runs with its code in the processor's
    caches, not evicted by the compiled loop in between); the metrics are the same.

    Raises
    ------
    ValueError
        The case's times or bends break a rule of the loading loop.
    """
    t = sample_times(case.trajectory.duration, case.samples)
    layout = joint_layout(case.tail, case.trajectory, t, options=options)
    return PreparedCase(case=case, time=t, layout=layout, options=options)


def sample_times(duration: float, samples: int) -> Array:
    """``numpy.linspace(0.0, duration, samples)``, bit for bit, in a fraction of its time.

    Parameters
    ----------
    duration : float
        The last time [s].
    samples : int
        Number of times.

    Returns
    -------
    ndarray, shape (samples,)
        The times [s] of :meth:`tailload.cases.tail_case.Case.times`: numpy's
        ``arange(samples) * step + 0.0`` with ``step = duration / (samples - 1)``, the
        last one set to ``duration``. Here a cached ``arange`` times the step; a step that
        is not positive and finite (or fewer than two samples) goes to numpy itself.
    """
    if samples < 2:
        return np.linspace(0.0, duration, samples)
    step = duration / (samples - 1)
    if not 0.0 < step < math.inf:  # zero (numpy's special case), negative, inf, nan
        return np.linspace(0.0, duration, samples)
    t = _arange(samples) * step  # + 0.0 changes nothing: no negative zero for step > 0
    t[-1] = duration
    return t


@functools.lru_cache(maxsize=8)
def _arange(n: int) -> Array:
    """``numpy.arange(n, dtype=float)``, read-only (cached: one per sample count)."""
    a = np.arange(n, dtype=np.float64)
    a.setflags(write=False)
    return a


def prepared_metrics(prepared: PreparedCase, *, series: bool = False) -> CaseMetrics:
    """The second half of :func:`case_metrics`: the loading loop and the metrics.

    Raises
    ------
    ValueError
        The motion is too fast to represent.
    """
    t, layout = prepared.time, prepared.layout
    if layout is None:  # as joint_loading_pass: the general path
        tail, traj = prepared.case.tail, prepared.case.trajectory
        joints = tail.joints[:-1]
        il, tip_velocity = loading_pass(tail, traj, t, joints, options=prepared.options)
        return _case_result(t, _parts(il), tip_velocity, joints, series, _fast_weights)
    out, tip_velocity = run_joint_layout(layout)
    joints = layout.joints[:-1]
    values = _layout_pass(layout.times, out, tip_velocity, joints)  # (t, as the layout holds it)
    # the parts (views) only where they are used: SERIES order, total, gravity, inertia;
    # force then moment
    if values is None:  # times not increasing (the error), or a value not finite: numpy
        return _case_result(t, load_parts(out), tip_velocity, joints, series, _fast_weights)
    base = np.concatenate([p[:, 0] for p in load_parts(out)], axis=1) if series else None
    return CaseMetrics(values=values, time=t, series=base)


def case_metrics_reference(
    case: Case, *, series: bool = False, options: QuadratureOptions | None = None
) -> CaseMetrics:
    """:func:`case_metrics` along the general path: the reference of the sweep kernel.

    :func:`tailload.model.loading.loading_pass` at the joints (the layout built with
    numpy, then the engine's loading loop), the Simpson weights with numpy, then the same
    one pass over the samples (or the numpy passes). Same arguments and result as
    :func:`case_metrics`.
    """
    tail, traj = case.tail, case.trajectory
    t = case.times()
    joints = np.asarray(tail.joints[:-1], dtype=float)
    il, tip_velocity = loading_pass(tail, traj, t, joints, options=options)
    return _case_result(t, _parts(il), tip_velocity, joints, series, None)


def _parts(il: InternalLoading) -> tuple[Array, ...]:
    """The six ``(n_t, n_s, 3)`` load arrays of ``il`` in :data:`SERIES` order: total,
    gravity, inertia parts; force [N] then moment [N m]."""
    return (
        il.total.force,
        il.total.moment,
        il.gravity.force,
        il.gravity.moment,
        il.inertia.force,
        il.inertia.moment,
    )


def _case_result(
    t: Array,
    parts: tuple[Array, ...],
    tip_velocity: Array,
    joints: Array,
    series: bool,
    weights: Callable[[Array], Array | None] | None,
) -> CaseMetrics:
    """The metrics of the loads at the joints, ``parts`` as :func:`_parts` gives them
    (``weights``: the Simpson weights, or None if the times are not increasing; None:
    :func:`simpson_weights` after the checks)."""
    values = _one_pass(t, parts, tip_velocity, joints, weights)
    if values is None:  # no compiler, or a value that is not finite: the numpy passes
        values = _separate_passes(t, parts, tip_velocity, joints)
    base = np.concatenate([p[:, 0] for p in parts], axis=1) if series else None
    return CaseMetrics(values=values, time=t, series=base)


def _separate_passes(
    t: Array, parts: tuple[Array, ...], tip_velocity: Array, joints: Array
) -> Array:
    """The metrics of :func:`case_metrics` with numpy, one statistic at a time."""
    base = np.concatenate([p[:, 0] for p in parts], axis=1)
    speed = np.linalg.norm(tip_velocity, axis=-1)
    _check_series(t, base)
    stats, tip_path = _statistics(t, base, speed)
    out = [np.stack([stats[k] for k in STATISTICS], axis=1).ravel()]  # series-major
    f_mag = np.linalg.norm(parts[0], axis=-1)  # (n_t, n_joints)
    m_mag = np.linalg.norm(parts[1], axis=-1)
    jf, jm = f_mag.argmax(axis=0), m_mag.argmax(axis=0)
    idx = np.arange(joints.shape[0])
    joint_block = np.stack([joints, f_mag[jf, idx], t[jf], m_mag[jm, idx], t[jm]], axis=1)
    out.append(joint_block.ravel())
    out.append(np.array([tip_path]))
    return np.concatenate(out)


def simpson_weights(time: ArrayLike) -> Array:
    """Weights ``w`` with ``sum(w * y)`` equal to ``scipy.integrate.simpson(y, x=time)``.

    Parameters
    ----------
    time : array_like, shape (n_t,)
        Sample times [s], strictly increasing, n_t >= 2.

    Returns
    -------
    ndarray, shape (n_t,)
        [s]. SciPy's composite rule for uneven spacing: parabolas over pairs of
        intervals; with an even number of samples the last interval takes Cartwright's
        correction, and two samples give the trapezoid. The sum differs from SciPy's
        by round-off only (the same terms, grouped otherwise).
    """
    t = np.asarray(time, dtype=float)
    n = t.shape[0]
    w = np.zeros(n)
    if n == 2:
        w[:] = 0.5 * (t[1] - t[0])
        return w
    m = n if n % 2 == 1 else n - 1  # samples the parabolas cover
    h = np.diff(t)
    h0, h1 = h[0 : m - 2 : 2], h[1 : m - 1 : 2]
    hsum, hprod, ratio = h0 + h1, h0 * h1, h0 / h1
    sixth = hsum / 6.0
    w[0 : m - 2 : 2] += sixth * (2.0 - 1.0 / ratio)
    w[1 : m - 1 : 2] += sixth * (hsum * (hsum / hprod))
    w[2:m:2] += sixth * (2.0 - ratio)
    if m < n:  # the last interval (Cartwright)
        ha, hb = h[-2], h[-1]
        w[-1] += (2 * hb**2 + 3 * ha * hb) / (6 * (hb + ha))
        w[-2] += (hb**2 + 3.0 * ha * hb) / (6 * ha)
        w[-3] -= hb**3 / (6 * ha * (ha + hb))
    return w


def _metrics_loop(
    t: Array,
    w: Array,
    parts: tuple[Array, ...],
    tip_velocity: Array,
    joints: Array,
    out: Array,
) -> bool:
    """Every metric in one pass over the samples (compiled); False if a value is not finite.

    ``parts``: the six ``(n_t, n_joints, 3)`` load arrays in :data:`SERIES` order (joint 0
    is the base); ``w``: :func:`simpson_weights`; ``out``: the metrics, written in
    :func:`metric_names` order.
    """
    n_t = t.shape[0]
    duration = t[n_t - 1] - t[0]
    w0 = w[0]
    # a part's three components in one pass over its samples (adjacent in memory; three
    # independent chains of sums): for each component the operations of a pass of its own
    for q in range(6):
        arr = parts[q]
        x0, x1, x2 = arr[0, 0, 0], arr[0, 0, 1], arr[0, 0, 2]
        p0, p1, p2 = abs(x0), abs(x1), abs(x2)
        i0, i1, i2 = 0, 0, 0
        lo0, lo1, lo2 = x0, x1, x2
        hi0, hi1, hi2 = x0, x1, x2
        a0, a1, a2 = w0 * x0, w0 * x1, w0 * x2
        b0, b1, b2 = w0 * (x0 * x0), w0 * (x1 * x1), w0 * (x2 * x2)
        for i in range(1, n_t):
            wi = w[i]
            x0, x1, x2 = arr[i, 0, 0], arr[i, 0, 1], arr[i, 0, 2]
            m0, m1, m2 = abs(x0), abs(x1), abs(x2)
            if m0 > p0:
                p0, i0 = m0, i
            if m1 > p1:
                p1, i1 = m1, i
            if m2 > p2:
                p2, i2 = m2, i
            if x0 < lo0:
                lo0 = x0
            if x1 < lo1:
                lo1 = x1
            if x2 < lo2:
                lo2 = x2
            if x0 > hi0:
                hi0 = x0
            if x1 > hi1:
                hi1 = x1
            if x2 > hi2:
                hi2 = x2
            a0 += wi * x0
            a1 += wi * x1
            a2 += wi * x2
            b0 += wi * (x0 * x0)
            b1 += wi * (x1 * x1)
            b2 += wi * (x2 * x2)
        if not (
            _series_out(out, t, duration, 3 * q, arr[0, 0, 0], p0, i0, lo0, hi0, a0, b0)
            and _series_out(out, t, duration, 3 * q + 1, arr[0, 0, 1], p1, i1, lo1, hi1, a1, b1)
            and _series_out(out, t, duration, 3 * q + 2, arr[0, 0, 2], p2, i2, lo2, hi2, a2, b2)
        ):
            return False
    o = 18 * len(STATISTICS)
    for j in range(joints.shape[0]):
        out[o] = joints[j]
        for q in range(2):
            arr = parts[q]
            best, i_best = -1.0, 0
            for i in range(n_t):
                x, y, z = arr[i, j, 0], arr[i, j, 1], arr[i, j, 2]
                mag = np.sqrt(x * x + y * y + z * z)
                if mag > best:
                    best, i_best = mag, i
            out[o + 1 + 2 * q] = best
            out[o + 2 + 2 * q] = t[i_best]
        o += 5
    path = 0.0
    for i in range(n_t):
        x, y, z = tip_velocity[i, 0], tip_velocity[i, 1], tip_velocity[i, 2]
        path += w[i] * np.sqrt(x * x + y * y + z * z)
    out[o] = path
    return bool(np.isfinite(path))


def _series_out(
    out: Array,
    t: Array,
    duration: float,
    k: int,
    first: float,
    peak: float,
    i_peak: int,
    vmin: float,
    vmax: float,
    s1: float,
    s2: float,
) -> bool:
    """The statistics of series ``k`` into ``out`` from its sums (:func:`_metrics_loop`):
    ``first`` its first value, ``s1``, ``s2`` the weighted sums of ``v`` and ``v^2``;
    False (nothing written) if a sum is not finite."""
    if not (np.isfinite(s1) and np.isfinite(s2)):
        return False
    rng = vmax - vmin
    v0 = abs(first)
    o = k * 8
    out[o] = peak
    out[o + 1] = t[i_peak]
    out[o + 2] = vmin
    out[o + 3] = vmax
    out[o + 4] = rng
    out[o + 5] = 100.0 * rng / v0 if v0 > RANGE_PCT_ZERO * peak else np.nan
    out[o + 6] = np.sqrt(max(s2 / duration, 0.0))
    out[o + 7] = s1
    return True


def _simpson_loop(t: Array, w: Array) -> bool:
    """:func:`simpson_weights` into ``w`` (the same operations, in the same order); False
    unless ``t`` has >= 2 samples, strictly increasing (compiled without contractions)."""
    n = t.shape[0]
    if n < 2:
        return False
    for i in range(n - 1):
        if not t[i + 1] - t[i] > 0.0:
            return False
    for i in range(n):
        w[i] = 0.0
    if n == 2:
        w[0] = 0.5 * (t[1] - t[0])
        w[1] = w[0]
        return True
    m = n if n % 2 == 1 else n - 1  # samples the parabolas cover
    # three passes, as the three slice additions of simpson_weights
    for k in range(0, m - 2, 2):
        h0, h1 = t[k + 1] - t[k], t[k + 2] - t[k + 1]
        hsum, ratio = h0 + h1, h0 / h1
        w[k] += hsum / 6.0 * (2.0 - 1.0 / ratio)
    for k in range(0, m - 2, 2):
        h0, h1 = t[k + 1] - t[k], t[k + 2] - t[k + 1]
        hsum, hprod = h0 + h1, h0 * h1
        w[k + 1] += hsum / 6.0 * (hsum * (hsum / hprod))
    for k in range(0, m - 2, 2):
        h0, h1 = t[k + 1] - t[k], t[k + 2] - t[k + 1]
        hsum, ratio = h0 + h1, h0 / h1
        w[k + 2] += hsum / 6.0 * (2.0 - ratio)
    if m < n:  # the last interval (Cartwright)
        ha, hb = t[n - 2] - t[n - 3], t[n - 1] - t[n - 2]
        w[n - 1] += (2 * (hb * hb) + 3 * ha * hb) / (6 * (hb + ha))
        w[n - 2] += (hb * hb + 3.0 * ha * hb) / (6 * ha)
        w[n - 3] -= math.pow(hb, 3.0) / (6 * ha * (ha + hb))
    return True


def _layout_loop(
    t: Array, w: Array, loads: Array, tip_velocity: Array, joints: Array, out: Array
) -> int:
    """:func:`_simpson_loop` then :func:`_metrics_loop` on the compiled loading loop's
    output ``loads (n_t, 6, n_joints, 3)`` (:func:`tailload.model.loading.run_joint_layout`,
    its parts taken as :func:`tailload.model.loading.load_parts` takes them), in one call.

    Returns 0, or 1 if ``t`` is not strictly increasing with >= 2 samples, 2 if a value is
    not finite (``out`` then incomplete).
    """
    if not _simpson_loop(t, w):
        return 1
    parts = (loads[:, 4], loads[:, 5], loads[:, 0], loads[:, 2], loads[:, 1], loads[:, 3])
    return 0 if _metrics_loop(t, w, parts, tip_velocity, joints, out) else 2


_LOOP: list[Callable[..., Any]] = []
_JIT_LOOP: list[Callable[..., Any]] = []


def _compiled_loops() -> list[Callable[..., Any]]:
    """:func:`_metrics_loop`, :func:`_simpson_loop` and :func:`_layout_loop`, compiled
    (ahead of time or on first use)."""
    if not _LOOP:
        from tailload.native import ahead

        _LOOP.extend(
            ahead.function(f"{__name__}.{f.__name__}", _loop_getter(k))
            for k, f in enumerate((_metrics_loop, _simpson_loop, _layout_loop))
        )
    return _LOOP


def _loop_getter(k: int) -> Callable[[], Callable[..., Any]]:
    return lambda: jit_loops()[k]


def jit_loops() -> list[Callable[..., Any]]:
    """:func:`_metrics_loop`, :func:`_simpson_loop` and :func:`_layout_loop` as numba's
    just-in-time dispatchers (the last calls the first two, compiled as they are)."""
    if not _JIT_LOOP:
        import numba

        jit = numba.njit(cache=True, error_model="numpy")
        series_out = numba.njit(cache=True, error_model="numpy", inline="always")(_series_out)
        metrics_loop = jit(_with_globals(_metrics_loop, {"_series_out": series_out}))
        simpson_loop = jit(_simpson_loop)
        layout_loop = jit(
            _with_globals(
                _layout_loop, {"_metrics_loop": metrics_loop, "_simpson_loop": simpson_loop}
            )
        )
        _JIT_LOOP.extend([metrics_loop, simpson_loop, layout_loop])
    return _JIT_LOOP


def _with_globals(f: Callable[..., Any], names: dict[str, Any]) -> Callable[..., Any]:
    """``f`` with some of its global names bound otherwise (for numba to compile the
    functions it calls as the given dispatchers), same name and module."""
    import types

    g = dict(f.__globals__)
    g.update(names)
    out = types.FunctionType(f.__code__, g, f.__name__, f.__defaults__, f.__closure__)
    out.__module__ = f.__module__
    out.__qualname__ = f.__qualname__
    out.__doc__ = f.__doc__
    return out


def _fast_weights(t: Array) -> Array | None:
    """:func:`simpson_weights` compiled, or None if ``t`` is not strictly increasing."""
    w = np.empty(t.shape[0])
    return w if _compiled_loops()[1](t, w) else None


def _layout_pass(t: Array, loads: Array, tip_velocity: Array, joints: Array) -> Array | None:
    """The metrics from the compiled loading loop's output ``loads (n_t, 6, n_joints, 3)``
    in one compiled call (:func:`_layout_loop`), or None where :func:`_one_pass` would not
    give them (times not strictly increasing, a value not finite): the same values."""
    w = np.empty(t.shape[0])
    out = np.empty(18 * len(STATISTICS) + 5 * joints.shape[0] + 1)
    key = (t.flags.num, loads.flags.num, tip_velocity.flags.num, joints.flags.num)
    status = _LAYOUT_SITE(_compiled_loops()[2], key, t, w, loads, tip_velocity, joints, out)
    return out if status == 0 else None


#: The call of :func:`_layout_pass`: the times of a
#: :class:`~tailload.model.loading.JointLayout` (made float64 and one-dimensional by
#: :func:`~tailload.model.loading.joint_layout`), the loads and tip velocity of its
#: compiled loop, the tail's joints (``numpy.array`` of floats, a slice) and fresh
#: outputs; the arrays' flags are the rest of their types.
_LAYOUT_SITE = CallSite()


def _one_pass(
    t: Array,
    parts: tuple[Array, ...],
    tip_velocity: Array,
    joints: Array,
    weights: Callable[[Array], Array | None] | None = None,
) -> Array | None:
    """The metrics from :func:`_metrics_loop` compiled, or None (no compiler, not finite).

    ``weights``: the Simpson weights of ``t`` (None if ``t`` is not strictly increasing,
    then checked as :func:`series_statistics` checks it); default :func:`simpson_weights`
    after that check.
    """
    from tailload.model.loading_kernel import compiled

    if not compiled():
        return None
    loop = _compiled_loops()[0]
    w = weights(t) if weights is not None else None
    if w is None:
        _check_series(t, parts[0][:, 0])
        w = simpson_weights(t)
    out = np.empty(18 * len(STATISTICS) + 5 * joints.shape[0] + 1)
    if not loop(t, w, parts, tip_velocity, joints, out):
        return None
    return out

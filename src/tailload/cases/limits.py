"""The load estimate: the largest load and kinematic quantity a case can produce, bounded
before any work starts.

Every number of an input file is at most :data:`~tailload.cases.fields.MAX_MAGNITUDE`
(1e100) in magnitude, but products of such numbers can still overflow float64 (1.8e308):
``gravity = 1e308`` times a mass, a span of 1e-300 s, a core radius squared. Rather than
letting the computation produce ``inf``, a case is refused when an upper estimate of any
quantity it computes exceeds the same bound, 1e100 in SI units. With every estimated
quantity below 1e100, every product of two of them (a square, a moment arm times a force)
stays below 1e200, far inside float64, so the engine's intermediate values cannot
overflow either.

The estimate (all quantities are magnitudes; ``L_i``, ``M_i`` segment lengths and masses,
``(a_i, b_i)`` relative densities, ``T_j`` span durations, ``dk_ij`` the change of segment
``i``'s curvature vector over span ``j``, ``r`` the core radius, ``g`` gravity):

- coefficients: ``L = sum L_i``, ``M = sum M_i + sum m_b``, the density scale
  ``M_i / (L_i (a_i + b_i) / 2)`` and peak ``2 M_i / L_i``, the rotary inertias
  ``M r^2 / 2`` and ``sum max(I_b)``, the total duration ``sum T_j``;
- curvature ``max_j |k_ij|``, its rate ``15/8 dk_ij / T_j`` and acceleration
  ``10/sqrt(3) dk_ij / T_j^2`` (the peaks of the quintic blend's derivatives);
- angular velocity ``W = sum_i L_i max_j rate_ij`` (the left Jacobian of SO(3) has norm
  at most 1), angular acceleration ``A + 3 W^2`` with ``A = sum_i L_i max_j acc_ij``,
  velocity ``L W``, acceleration ``L (A + 3 W^2)``;
- base force ``M (g + L (A + 3 W^2))`` and moment
  ``L M (g + L (A + 3 W^2)) + (M r^2 / 2 + sum max(I_b)) (A + 3 W^2)``.

An actuated case adds its core's stiffnesses, the actuator forces (the load moment plus the
core's elastic and damping moments over the routing radius), the core strain, the actuator
displacements and the servo angles and torques (:func:`check_actuated_estimate`).

Estimates are computed in base-10 logarithms, so they never overflow themselves; the
message of a refused case names the key whose value contributes most to the estimate
that exceeds the bound.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tailload.cases.fields import MAX_MAGNITUDE, CaseError, shown

__all__ = [
    "LOAD_LIMIT",
    "RESOLUTION",
    "check_resolution",
    "check_routing",
    "Estimate",
    "check_case_estimate",
    "check_actuated_estimate",
]

#: Largest estimate of any quantity a case may produce (SI units): the same bound as the
#: magnitude of every input number.
LOAD_LIMIT = MAX_MAGNITUDE

_LOG_LIMIT = math.log10(LOAD_LIMIT)

#: Smallest segment length and non-zero density blend, relative to the tail's length:
#: shorter stretches vanish in the arc lengths of the joints (float64 resolves about 2e-16).
RESOLUTION = 1e-9
#: Peaks of the first and second derivatives of the quintic blend 10 t^3 - 15 t^4 + 6 t^5.
_RATE_PEAK = 15.0 / 8.0
_ACCEL_PEAK = 10.0 / math.sqrt(3.0)


class Estimate:
    """An upper estimate kept as a base-10 logarithm, with where it comes from.

    Parameters
    ----------
    log : float
        ``log10`` of the estimate (``-inf`` for zero).
    parts : tuple of (str, float, float)
        ``(key, value, contribution)``: the keys of the dominant term, their values and
        the ``log10`` each contributes (empty when the keys are not tracked).
    """

    __slots__ = ("log", "parts")

    def __init__(self, log: float, parts: tuple[tuple[str, float, float], ...] = ()) -> None:
        self.log = log
        self.parts = parts

    @staticmethod
    def of(key: str, value: float) -> Estimate:
        """The magnitude of one input value, tracked under ``key``."""
        v = abs(float(value))
        log = math.log10(v) if v > 0.0 else -math.inf
        return Estimate(log, ((key, float(value), log),))

    @staticmethod
    def untracked(key: str, value: float) -> Estimate:
        """The magnitude of one input value (its key not kept: the quick first pass)."""
        v = abs(float(value))
        return Estimate(math.log10(v) if v > 0.0 else -math.inf)

    @staticmethod
    def const(value: float) -> Estimate:
        """A constant factor (named by no key)."""
        return Estimate(math.log10(value) if value > 0.0 else -math.inf)

    def __mul__(self, other: Estimate) -> Estimate:
        if self.log == -math.inf or other.log == -math.inf:
            return ZERO
        return Estimate(self.log + other.log, _merge(self.parts, other.parts, 1.0))

    def __truediv__(self, other: Estimate) -> Estimate:
        if self.log == -math.inf:
            return ZERO
        if other.log == -math.inf:
            return Estimate(math.inf, _merge(self.parts, other.parts, -1.0))
        return Estimate(self.log - other.log, _merge(self.parts, other.parts, -1.0))

    def __add__(self, other: Estimate) -> Estimate:
        big, small = (self, other) if self.log >= other.log else (other, self)
        if small.log == -math.inf:
            return big
        return Estimate(big.log + math.log10(1.0 + 10.0 ** (small.log - big.log)), big.parts)

    def square(self) -> Estimate:
        """The estimate squared."""
        return self * self

    def culprit(self) -> tuple[str, float] | None:
        """The key (and its value) that contributes most, or None."""
        if not self.parts:
            return None
        key, value, _ = max(self.parts, key=lambda p: p[2])
        return key, value


ZERO = Estimate(-math.inf)


def _merge(
    a: tuple[tuple[str, float, float], ...], b: tuple[tuple[str, float, float], ...], sign: float
) -> tuple[tuple[str, float, float], ...]:
    if not b:
        return a
    if not a and sign > 0:
        return b
    out: dict[str, list[float]] = {k: [v, c] for k, v, c in a}
    for k, v, c in b:
        if k in out:
            out[k][1] += sign * c
        else:
            out[k] = [v, sign * c]
    return tuple((k, v, c) for k, (v, c) in out.items())


def total(items: Sequence[Estimate]) -> Estimate:
    """The sum of estimates."""
    out = ZERO
    for item in items:
        out = out + item
    return out


def largest(items: Sequence[Estimate]) -> Estimate:
    """The largest of estimates."""
    return max(items, key=lambda e: e.log, default=ZERO)


class _Exceeded(Exception):
    """An estimate above the limit in the quick pass (the tracked pass names the key)."""


def check(estimate: Estimate, what: str, unit: str, key: str, track_keys: bool = True) -> None:
    """Refuse an estimate above :data:`LOAD_LIMIT`, naming its largest contributor.

    Parameters
    ----------
    estimate : Estimate
        The estimate.
    what : str
        The quantity, for the message (``the base force``).
    unit : str
        Its SI unit.
    key : str
        The key named when no input value contributes (a fallback).
    track_keys : bool
        False in the quick pass, whose estimates keep no keys: an estimate above the limit
        then raises an internal signal to run the tracked pass, which names the key.
    """
    if not estimate.log > _LOG_LIMIT:
        return
    if not estimate.parts and track_keys is False:
        raise _Exceeded
    culprit = estimate.culprit()
    name, value = culprit if culprit is not None else (key, math.nan)
    size = "beyond float64" if estimate.log == math.inf else f"about 1e{estimate.log:.0f}"
    raise CaseError(
        f"{name}: a value of {shown(value)} makes {what} of this case reach {size} {unit}, "
        f"beyond the {LOAD_LIMIT:g} {unit} a case may produce (docs/guarantees.md, "
        "'Bad input'); check this value and the others it multiplies"
    )


def check_resolution(lengths: Sequence[float], blend: float) -> None:
    """Refuse segments and density blends too short to be represented along the tail.

    Parameters
    ----------
    lengths : sequence of float
        Segment lengths [m] (each finite and > 0).
    blend : float
        Density blend half-width [m].

    Raises
    ------
    CaseError
        ``tail.segments[i].length`` or ``tail.blend`` below :data:`RESOLUTION` of the length.
    """
    total_length = math.fsum(lengths)
    for i, length in enumerate(lengths):
        if length < RESOLUTION * total_length:
            raise CaseError(
                f"tail.segments[{i}].length: must be at least {RESOLUTION:g} of the tail's "
                f"length ({RESOLUTION * total_length:.3g} m), got {length:.3g} m"
            )
    if 0.0 < blend < RESOLUTION * total_length and len(lengths) > 1:
        raise CaseError(
            f"tail.blend: must be 0 or at least {RESOLUTION:g} of the tail's length "
            f"({RESOLUTION * total_length:.3g} m), got {blend:.3g} m"
        )


def check_routing(curvatures: Sequence[float], routing_radii: Sequence[float]) -> None:
    """Refuse actuators routed farther from the core than the bends allow.

    An actuator at routing radius ``r`` across a segment bent to curvature ``k`` runs on
    the inside of the bend along ``(1 - k r) L``: with ``k r >= 1`` that length would be
    zero or negative. The actuators of segment ``i`` cross segments ``0 .. i``.

    Parameters
    ----------
    curvatures : sequence of float
        Largest bending magnitude of each segment over the motion [1/m].
    routing_radii : sequence of float
        Routing radius of each segment's actuators [m].

    Raises
    ------
    CaseError
        ``actuation.segments[i].radius`` naming the segment it bends too far around.
    """
    for i, radius in enumerate(routing_radii):
        for j, k in enumerate(curvatures[: i + 1]):
            if not k * radius < 1.0:
                raise CaseError(
                    f"actuation.segments[{i}].radius: {radius:.3g} m around segment {j} bent "
                    f"to {k:.3g} 1/m: an actuator on the inside of the bend would have zero or "
                    "negative length (radius x curvature must be < 1)"
                )


def _waypoint_norms(
    waypoints: NDArray[np.float64],
) -> tuple[list[list[float]], list[list[float]]]:
    """The size of every curvature waypoint and of its change over every span [1/m], by
    segment (every component is within the magnitude bound: these norms cannot overflow)."""
    sizes, changes = [], []
    for points in waypoints.tolist():
        sizes.append([math.hypot(x, y) for x, y in points])
        changes.append(
            [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(points[:-1], points[1:])]
        )
    return sizes, changes


@dataclass(frozen=True, slots=True)
class Kinematics:
    """The estimates of a case that the actuated check reuses (``tracked`` computes them
    again with their keys, for a message)."""

    length: Estimate
    curvature: Estimate
    rate: Estimate
    force: Estimate
    moment: Estimate
    tracked: Callable[[], Kinematics] | None = None


def check_case_estimate(
    *,
    lengths: Sequence[float],
    masses: Sequence[float],
    densities: Sequence[tuple[float, float]],
    body_masses: Sequence[float],
    body_inertias: Sequence[Sequence[float]],
    gravity: float,
    radius: float,
    durations: Sequence[float],
    waypoints: NDArray[np.float64],
    waypoint_keys: Sequence[str],
) -> Kinematics:
    """Refuse a case whose estimated loads or kinematics exceed :data:`LOAD_LIMIT`.

    Parameters
    ----------
    lengths, masses : sequence of float
        Per segment [m], [kg].
    densities : sequence of (float, float)
        Relative densities per segment [-].
    body_masses : sequence of float
        [kg].
    body_inertias : sequence of 3 floats
        [kg m^2].
    gravity, radius : float
        [m/s^2], [m].
    durations : sequence of float
        Span durations [s].
    waypoints : ndarray, shape (n_seg, n_points, 2)
        Curvature waypoints [1/m].
    waypoint_keys : sequence of str
        The key of each segment's waypoints (``trajectory.segments[0].beta``).

    Returns
    -------
    Kinematics
        The estimates the actuated check builds on.

    Raises
    ------
    CaseError
        Naming the key that contributes most to an estimate above the limit.
    """

    def tracked() -> Kinematics:
        return _check_case_estimate(
            True,
            lengths=lengths,
            masses=masses,
            densities=densities,
            body_masses=body_masses,
            body_inertias=body_inertias,
            gravity=gravity,
            radius=radius,
            durations=durations,
            waypoints=waypoints,
            waypoint_keys=waypoint_keys,
        )

    try:
        logs = _quick_case_estimate(
            lengths=lengths,
            masses=masses,
            densities=densities,
            body_masses=body_masses,
            body_inertias=body_inertias,
            gravity=gravity,
            radius=radius,
            durations=durations,
            waypoints=waypoints,
        )
    except _Exceeded:
        return tracked()
    length, curvature, rate, force, moment = (Estimate(log) for log in logs)
    return Kinematics(length, curvature, rate, force, moment, tracked=tracked)


def _check_case_estimate(
    track: bool,
    *,
    lengths: Sequence[float],
    masses: Sequence[float],
    densities: Sequence[tuple[float, float]],
    body_masses: Sequence[float],
    body_inertias: Sequence[Sequence[float]],
    gravity: float,
    radius: float,
    durations: Sequence[float],
    waypoints: NDArray[np.float64],
    waypoint_keys: Sequence[str],
) -> Kinematics:
    """The body of :func:`check_case_estimate` (keys tracked or not)."""
    of = Estimate.of if track else Estimate.untracked

    def chk(estimate: Estimate, what: str, unit: str, key: str) -> None:
        check(estimate, what, unit, key, track_keys=track)

    seg = "tail.segments"
    lengths_e = [of(f"{seg}[{i}].length", v) for i, v in enumerate(lengths)]
    masses_e = [of(f"{seg}[{i}].mass", v) for i, v in enumerate(masses)]
    body_e = [of(f"tail.bodies[{i}].mass", v) for i, v in enumerate(body_masses)]
    length = total(lengths_e)
    chk(length, "the tail's length", "m", seg)
    mass = total(masses_e + body_e)
    chk(mass, "the tail's mass", "kg", seg)
    peak_density = ZERO
    for i, (m, ell, (a, b)) in enumerate(zip(masses_e, lengths_e, densities)):
        scale = m / (ell * of(f"{seg}[{i}].density", 0.5 * (a + b)))
        chk(scale, "the linear density", "kg/m", f"{seg}[{i}]")
        peak_density = largest([peak_density, Estimate.const(2.0) * m / ell])
    chk(peak_density, "the linear density", "kg/m", seg)
    g = of("tail.gravity", gravity)
    r2 = of("tail.radius", radius).square()
    chk(peak_density * r2, "the rotary inertia density", "kg m", "tail.radius")
    rotary = Estimate.const(0.5) * mass * r2 + total(
        [of(f"tail.bodies[{i}].inertia", max(v)) for i, v in enumerate(body_inertias)]
    )
    chk(rotary, "the rotary inertia", "kg m^2", "tail.radius")
    spans = [of(f"trajectory.durations[{j}]", v) for j, v in enumerate(durations)]
    chk(total(spans), "the duration", "s", "trajectory.durations")

    curvatures, rates, w_terms, a_terms = [], [], [], []
    sizes, changes = _waypoint_norms(waypoints)
    rate_peak, accel_peak = Estimate.const(_RATE_PEAK), Estimate.const(_ACCEL_PEAK)
    span_squares = [span.square() for span in spans]
    for i in range(waypoints.shape[0]):
        size = sizes[i]
        k_at = [of(f"{waypoint_keys[i]}[{p}]", size[p]) for p in range(len(size))]
        curvatures.append(largest(k_at))
        seg_rates, seg_accels = [], []
        for j, span in enumerate(spans):
            dk_value = changes[i][j]
            if dk_value > 0.0:  # named after the larger of its two waypoints
                p = j + 1 if size[j + 1] >= size[j] else j
                dk = Estimate(math.log10(dk_value), k_at[p].parts)
            else:
                dk = ZERO
            seg_rates.append(rate_peak * dk / span)
            seg_accels.append(accel_peak * dk / span_squares[j])
        rate, accel = largest(seg_rates), largest(seg_accels)
        chk(curvatures[-1], "the curvature", "1/m", waypoint_keys[i])
        chk(rate, "the curvature rate", "1/(m s)", waypoint_keys[i])
        chk(accel, "the curvature acceleration", "1/(m s^2)", waypoint_keys[i])
        rates.append(rate)
        w_terms.append(lengths_e[i] * rate)
        a_terms.append(lengths_e[i] * accel)
    omega = total(w_terms)
    chk(omega, "the angular velocity", "rad/s", "trajectory.durations")
    alpha = total(a_terms) + Estimate.const(3.0) * omega.square()
    chk(alpha, "the angular acceleration", "rad/s^2", "trajectory.durations")
    chk(length * omega, "the velocity", "m/s", "trajectory.durations")
    accel = length * alpha
    chk(accel, "the acceleration", "m/s^2", "trajectory.durations")
    force = mass * (g + accel)
    chk(force, "the base force", "N", "tail.gravity")
    moment = length * force + rotary * alpha
    chk(moment, "the base moment", "N m", "tail.gravity")
    return Kinematics(
        length=length,
        curvature=largest(curvatures),
        rate=largest(rates),
        force=force,
        moment=moment,
    )


# -- the quick pass: the same estimate on plain floats (base-10 logarithms, no keys) ------
# Each helper is the arithmetic of the Estimate method of the same name, operation for
# operation, so that the two passes give the same logarithms bit for bit (a test checks it):
# the quick pass only decides whether the case is within the limit, and the tracked pass
# runs again, with its keys, to name the culprit.
_NONE = -math.inf


def _log(value: float) -> float:
    v = abs(float(value))
    return math.log10(v) if v > 0.0 else _NONE


def _mul(a: float, b: float) -> float:
    return _NONE if a == _NONE or b == _NONE else a + b


def _div(a: float, b: float) -> float:
    if a == _NONE:
        return _NONE
    return math.inf if b == _NONE else a - b


def _add(a: float, b: float) -> float:
    big, small = (a, b) if a >= b else (b, a)
    if small == _NONE:
        return big
    return big + math.log10(1.0 + 10.0 ** (small - big))


def _total(items: Sequence[float]) -> float:
    out = _NONE
    for item in items:
        out = _add(out, item)
    return out


def _largest(items: Sequence[float]) -> float:
    return max(items, default=_NONE)


def _quick_case_estimate(
    *,
    lengths: Sequence[float],
    masses: Sequence[float],
    densities: Sequence[tuple[float, float]],
    body_masses: Sequence[float],
    body_inertias: Sequence[Sequence[float]],
    gravity: float,
    radius: float,
    durations: Sequence[float],
    waypoints: NDArray[np.float64],
) -> tuple[float, float, float, float, float]:
    """:func:`_check_case_estimate` without keys, on floats: the ``log10`` of the length,
    curvature, curvature rate, base force and base moment estimates.

    Raises :class:`_Exceeded` where the tracked pass raises a :class:`CaseError`.
    """
    limit = _LOG_LIMIT
    lengths_e = [_log(v) for v in lengths]
    masses_e = [_log(v) for v in masses]
    length = _total(lengths_e)
    mass = _total(masses_e + [_log(v) for v in body_masses])
    if length > limit or mass > limit:
        raise _Exceeded
    peak_density = _NONE
    two = math.log10(2.0)
    for m, ell, (a, b) in zip(masses_e, lengths_e, densities):
        if _div(m, _mul(ell, _log(0.5 * (a + b)))) > limit:
            raise _Exceeded
        peak_density = _largest([peak_density, _div(_mul(two, m), ell)])
    g = _log(gravity)
    r = _log(radius)
    r2 = _mul(r, r)
    rotary = _add(
        _mul(_mul(math.log10(0.5), mass), r2), _total([_log(max(v)) for v in body_inertias])
    )
    spans = [_log(v) for v in durations]
    if (
        peak_density > limit
        or _mul(peak_density, r2) > limit
        or rotary > limit
        or _total(spans) > limit
    ):
        raise _Exceeded

    curvatures, rates, w_terms, a_terms = [], [], [], []
    sizes, changes = _waypoint_norms(waypoints)
    rate_peak, accel_peak = math.log10(_RATE_PEAK), math.log10(_ACCEL_PEAK)
    span_squares = [_mul(span, span) for span in spans]
    for i in range(waypoints.shape[0]):
        curvature = _largest([_log(v) for v in sizes[i]])
        seg_rates, seg_accels = [], []
        for j, span in enumerate(spans):
            dk_value = changes[i][j]
            dk = math.log10(dk_value) if dk_value > 0.0 else _NONE
            seg_rates.append(_div(_mul(rate_peak, dk), span))
            seg_accels.append(_div(_mul(accel_peak, dk), span_squares[j]))
        rate, accel = _largest(seg_rates), _largest(seg_accels)
        if curvature > limit or rate > limit or accel > limit:
            raise _Exceeded
        curvatures.append(curvature)
        rates.append(rate)
        w_terms.append(_mul(lengths_e[i], rate))
        a_terms.append(_mul(lengths_e[i], accel))
    omega = _total(w_terms)
    alpha = _add(_total(a_terms), _mul(math.log10(3.0), _mul(omega, omega)))
    accel = _mul(length, alpha)
    force = _mul(mass, _add(g, accel))
    moment = _add(_mul(length, force), _mul(rotary, alpha))
    if (
        omega > limit
        or alpha > limit
        or _mul(length, omega) > limit
        or accel > limit
        or force > limit
        or moment > limit
    ):
        raise _Exceeded
    return length, _largest(curvatures), _largest(rates), force, moment


def check_actuated_estimate(
    kin: Kinematics,
    *,
    youngs_modulus: float,
    shear_modulus: float,
    damping: float,
    core_radius: float,
    routing_radii: Sequence[float],
    pulley_radius: float,
    nodes: int,
) -> None:
    """Refuse an actuated case whose estimated core stiffness, actuator forces, strains,
    displacements or servo angles and torques exceed :data:`LOAD_LIMIT`.

    Parameters
    ----------
    kin : Kinematics
        The estimates of the case (:func:`check_case_estimate`).
    youngs_modulus, shear_modulus : float
        [Pa].
    damping : float
        Kelvin-Voigt retardation time [s].
    core_radius : float
        [m].
    routing_radii : sequence of float
        Routing radius of each segment's actuators [m].
    pulley_radius : float
        [m].
    nodes : int
        Arc-length nodes of the forward model.

    Raises
    ------
    CaseError
        Naming the key that contributes most to an estimate above the limit.
    """
    try:
        return _check_actuated_estimate(
            False,
            kin=kin,
            youngs_modulus=youngs_modulus,
            shear_modulus=shear_modulus,
            damping=damping,
            core_radius=core_radius,
            routing_radii=routing_radii,
            pulley_radius=pulley_radius,
            nodes=nodes,
        )
    except _Exceeded:
        return _check_actuated_estimate(
            True,
            kin=kin.tracked() if kin.tracked is not None else kin,
            youngs_modulus=youngs_modulus,
            shear_modulus=shear_modulus,
            damping=damping,
            core_radius=core_radius,
            routing_radii=routing_radii,
            pulley_radius=pulley_radius,
            nodes=nodes,
        )


def _check_actuated_estimate(
    track: bool,
    kin: Kinematics,
    *,
    youngs_modulus: float,
    shear_modulus: float,
    damping: float,
    core_radius: float,
    routing_radii: Sequence[float],
    pulley_radius: float,
    nodes: int,
) -> None:
    """The body of :func:`check_actuated_estimate` (keys tracked or not)."""
    of = Estimate.of if track else Estimate.untracked

    def chk(estimate: Estimate, what: str, unit: str, key: str) -> None:
        check(estimate, what, unit, key, track_keys=track)

    e = of("material.youngs_modulus", youngs_modulus)
    g = of("material.shear_modulus", shear_modulus)
    rc = of("material.core_radius", core_radius)
    area = Estimate.const(math.pi) * rc.square()
    second = Estimate.const(math.pi / 2.0) * rc.square().square()
    d = of("material.damping", damping)
    stiff = largest([e * area, g * area])
    bend = largest([e * second, g * second])
    for what, value, unit in (
        ("the axial and shear stiffness", stiff, "N"),
        ("the bending and torsion stiffness", bend, "N m^2"),
        ("the axial damping", d * stiff, "N s"),
        ("the bending damping", d * bend, "N m^2 s"),
        ("the stiffness per node", stiff * Estimate.const(nodes) / kin.length, "N/m"),
        ("the bending stiffness per node", bend * Estimate.const(nodes) / kin.length, "N m"),
    ):
        chk(value, what, unit, "material")
    core_moment = bend * kin.curvature + d * bend * kin.rate
    chk(core_moment, "the core's elastic moment", "N m", "material")
    route = largest(
        [
            Estimate.const(1.0) / of(f"actuation.segments[{i}].radius", r)
            for i, r in enumerate(routing_radii)
        ]
    )
    force = Estimate.const(2.0) * (kin.moment + core_moment) * route
    chk(force, "the actuator forces", "N", "actuation.segments")
    strain = (kin.force + force) / (e * area)
    chk(strain, "the core's axial strain", "1", "material")
    largest_route = largest(
        [of(f"actuation.segments[{i}].radius", r) for i, r in enumerate(routing_radii)]
    )
    disp = kin.length * (kin.curvature * largest_route + strain)
    chk(disp, "the actuator displacements", "m", "actuation.segments")
    pulley = of("servo.pulley_radius", pulley_radius)
    chk(disp / pulley, "the servo angles", "rad", "servo.pulley_radius")
    chk(force * pulley, "the servo torques", "N m", "servo.pulley_radius")

"""Actuation of the tail: rods and cables per segment, servos, required actuation.

Layout (paper, "System description": segment 1 driven by rods, segment 2 by
cables, pulled by rotary servos). Every segment has ``count >= 3`` actuators, all
of one ``kind``: ``rod`` (push-pull) or ``cable`` (tension only). They run
parallel to the core at the routing ``radius``, actuator ``k`` of a segment at
the angle ``offset + 2 pi k / count`` in the cross-section frame, measured from
``x`` toward ``y``, i.e. at ``r_k = radius (cos theta_k, sin theta_k, 0)``. Each one
starts at the base (its servo sits in the robot), passes the disks of the
proximal segments and ends on the last disk of its own segment. A positive force
is a pull (tension) [N]; a positive displacement pulls the actuator into the
robot [m].

Required actuation for a prescribed motion (``required_actuation``): the total
internal moment ``m(s, t)`` of the cross-section (from
:func:`tailload.internal_loading`) is carried by the core and by the actuators
crossing the section. For a constant-curvature segment the actuators' tangents
are the core's (``t_k = R e3``), so in the cross-section frame

    R^T m = K_bt u + B_bt u_t + sum_k tau_k (r_k x e3)

(the total-wrench form of the Rucker & Webster tendon model, IEEE T-RO 2011).
The forces are the least-squares fit of this over the arc length (Gauss points
per segment) at every time, one linear solve for all times. Because the
actuators of a segment are equally spaced, a uniform force on all of them adds
no moment: the minimum-norm solution plus the smallest uniform shift that makes
every cable's tension >= 0 is a solution of the bounded least-squares problem
(cables >= 0, rods free) with the same residual, and that shift is the least
pretension. The residual left (the moment the actuators cannot supply, because
the gravitational and inertial moment varies along a segment while the
actuators' moment does not) is reported, as are the servo limits broken.

Displacements follow from the path length of each routed actuator; with no
torsion or shear ``|p_k,s| = 1 + eps - (u x r_k) . e3``, so that

    delta_k = int_0^{s_end} (beta r_x + gamma r_y - eps) ds

where ``eps = n_c,z / (E A)`` is the core's axial strain under the axial load it
carries (the total axial force minus the actuators' pulls); without it a
position-controlled servo would fight the core's compression (rigid actuators
on a stiff core make the tension very sensitive to length errors).

Compliant actuators: an actuator of axial stiffness ``k`` [N/m] (given, or ``E_a A_a /
(lead + s_end)`` from its modulus, diameter and free length: the lead from the servo to
the tail's base plus its run along the tail to its last disk) stretches by ``tau / k``
under its tension, so its servo must pull in the geometric displacement plus that:

    delta_k = delta_k,geometric + tau_k / k_k

Core strain: the outer fibre of a section bent to ``kappa = |(beta, gamma)|`` and
stretched by ``eps`` strains by ``|kappa| r_c + |eps|``; its peak over the arc length
(the fit points) is reported per sample and flagged above the material's limit.

Servo: angle ``delta / r_p`` [rad], torque ``tau r_p`` [N m], speed ``d(angle)/dt``
[rad/s] (second-order differences of the sampled angle, ``numpy.gradient``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailload.actuated.material import Material
from tailload.model.checks import check_nonnegative, check_positive, check_real
from tailload.model.kinematics import compute_kinematics
from tailload.model.loading import internal_loading
from tailload.model.tail import Tail
from tailload.model.trajectory import Trajectory

__all__ = [
    "ACTUATOR_KINDS",
    "SegmentActuation",
    "Actuation",
    "Servo",
    "Actuators",
    "RequiredActuation",
    "actuators",
    "required_actuation",
]

Array = NDArray[np.float64]

#: Actuator kinds: push-pull rods and tension-only cables.
ACTUATOR_KINDS = ("rod", "cable")


@dataclass(frozen=True, slots=True, kw_only=True)
class SegmentActuation:
    """The actuators that end at one segment's last disk.

    Parameters
    ----------
    kind : str
        ``"rod"`` (push-pull) or ``"cable"`` (tension only).
    count : int
        Number of actuators, >= 3, equally spaced around the core.
    radius : float
        Routing radius [m], > 0 (distance of the actuators from the core axis).
    offset : float
        Angle of the first actuator [rad] in the cross-section frame, from ``x``
        toward ``y``. Default 0 (on the ``+x`` side: pulling it bends up).
    stiffness : float, optional
        Axial stiffness of each actuator between its servo and its last disk [N/m],
        > 0. Not with ``youngs_modulus``.
    youngs_modulus : float, optional
        Axial (effective) modulus of each actuator [Pa], > 0, on the nominal area
        ``pi d^2 / 4``; with ``diameter``, the stiffness is ``E_a A_a`` over the free
        length ``lead_length + s_end`` (``s_end``: the arc length of its last disk).
    diameter : float, optional
        Diameter ``d`` of each actuator [m], > 0; with ``youngs_modulus``.
    lead_length : float
        Length of each actuator from its servo to the tail's base [m], >= 0; with
        ``youngs_modulus``. Default 0.

    Without ``stiffness`` or ``youngs_modulus`` the actuators are rigid.
    """

    kind: str
    count: int
    radius: float
    offset: float = 0.0
    stiffness: float | None = None
    youngs_modulus: float | None = None
    diameter: float | None = None
    lead_length: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ACTUATOR_KINDS:
            raise ValueError(f"type: must be one of {', '.join(ACTUATOR_KINDS)}, got {self.kind!r}")
        if isinstance(self.count, bool) or not isinstance(self.count, (int, np.integer)):
            raise ValueError(f"count: must be an integer, got {type(self.count).__name__}")
        if self.count < 3:
            raise ValueError(f"count: must be >= 3, got {self.count}")
        check_positive("radius", self.radius)
        check_real("offset", self.offset)
        if self.stiffness is not None:
            check_positive("stiffness", self.stiffness)
            for name in ("youngs_modulus", "diameter"):
                if getattr(self, name) is not None:
                    raise ValueError(
                        f"{name}: give either stiffness or youngs_modulus and diameter, not both"
                    )
        if (self.youngs_modulus is None) != (self.diameter is None):
            given, missing = (
                ("youngs_modulus", "diameter")
                if self.diameter is None
                else ("diameter", "youngs_modulus")
            )
            raise ValueError(f"{missing}: required with {given} (the actuator's E A)")
        if self.youngs_modulus is not None:
            check_positive("youngs_modulus", self.youngs_modulus)
            check_positive("diameter", self.diameter)
        check_nonnegative("lead_length", self.lead_length)
        if self.lead_length != 0.0 and self.youngs_modulus is None:
            raise ValueError(
                "lead_length: only with youngs_modulus and diameter (a given stiffness is "
                "the whole actuator's, servo to last disk)"
            )

    @property
    def rigid(self) -> bool:
        """True when no stiffness is given (inextensible actuators)."""
        return self.stiffness is None and self.youngs_modulus is None

    def compliance(self, end: float) -> float:
        """Axial compliance ``1 / k`` of one actuator ending at arc length ``end`` [m/N].

        ``1 / stiffness``, or ``(lead_length + end) / (E_a pi d^2 / 4)``; 0 when rigid.
        """
        if self.stiffness is not None:
            return 1.0 / float(self.stiffness)
        if self.youngs_modulus is None or self.diameter is None:
            return 0.0
        area = math.pi * float(self.diameter) ** 2 / 4.0
        return (float(self.lead_length) + float(end)) / (float(self.youngs_modulus) * area)

    def angles(self) -> Array:
        """Angles ``theta_k`` of the actuators [rad], shape (count,)."""
        return self.offset + 2.0 * np.pi * np.arange(self.count) / self.count

    def positions(self) -> Array:
        """Routing offsets ``(r_x, r_y)`` in the cross-section frame [m], shape (count, 2)."""
        th = self.angles()
        return self.radius * np.column_stack([np.cos(th), np.sin(th)])


@dataclass(frozen=True, slots=True, kw_only=True)
class Actuation:
    """Actuator layouts, one per tail segment, base to tip.

    Parameters
    ----------
    segments : sequence of SegmentActuation
        One per tail segment.
    """

    segments: tuple[SegmentActuation, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "segments", tuple(self.segments))
        if not self.segments:
            raise ValueError("segments: need one actuation layout per tail segment")
        for i, seg in enumerate(self.segments):
            if not isinstance(seg, SegmentActuation):
                raise ValueError(
                    f"segments[{i}]: must be a SegmentActuation, got {type(seg).__name__}"
                )

    @classmethod
    def paper(cls, *, radius: float = 0.008, count: int = 3) -> Actuation:
        """The paper's hybrid layout: rods on segment 1, cables on segment 2.

        The cables are turned by half a spacing (``pi / count``) so that they pass
        between the rods.
        """
        return cls(
            segments=(
                SegmentActuation(kind="rod", count=count, radius=radius),
                SegmentActuation(kind="cable", count=count, radius=radius, offset=math.pi / count),
            )
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class Servo:
    """The rotary servo that winds each actuator on a pulley.

    Parameters
    ----------
    pulley_radius : float
        Pulley radius ``r_p`` [m], > 0.
    max_torque : float
        Torque limit [N m], > 0; default infinite.
    max_angle : float
        Limit on ``|angle|`` from the straight pose [rad], > 0; default infinite.
    max_speed : float
        Limit on ``|d angle / dt|`` [rad/s], > 0 (a servo's no-load speed); default
        infinite.
    """

    pulley_radius: float = 0.01
    max_torque: float = math.inf
    max_angle: float = math.inf
    max_speed: float = math.inf

    def __post_init__(self) -> None:
        check_positive("pulley_radius", self.pulley_radius)
        for name in ("max_torque", "max_angle", "max_speed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
                raise ValueError(f"{name}: must be a number, got {type(value).__name__}")
            if math.isnan(value) or not value > 0:
                raise ValueError(f"{name}: must be > 0, got {value}")

    def envelope(self, torque: ArrayLike, speed: ArrayLike) -> Array:
        """Where torques and speeds sit on the servo's torque-speed line [-].

        ``|torque| / max_torque + |speed| / max_speed``: a DC motor's speed falls
        linearly from its no-load speed at zero torque to zero at its stall torque,
        so a servo can deliver a torque and a speed together only where this is
        ``<= 1`` (conservative when the servo is back-driven). NaN unless both
        limits are given.

        Parameters
        ----------
        torque : array_like
            Servo torques [N m].
        speed : array_like
            Servo speeds [rad/s], the same shape.

        Returns
        -------
        ndarray
            The same shape as ``torque``.
        """
        tq = np.abs(np.asarray(torque, dtype=float))
        sp = np.abs(np.asarray(speed, dtype=float))
        if not (math.isfinite(self.max_torque) and math.isfinite(self.max_speed)):
            return np.full(np.broadcast(tq, sp).shape, np.nan)
        return tq / self.max_torque + sp / self.max_speed


@dataclass(frozen=True, slots=True, kw_only=True)
class Actuators:
    """All actuators of a tail, flattened (segment 1's first).

    Attributes
    ----------
    names : tuple of str
        ``"s{segment}_{kind}{k}"``, 1-based segment, 0-based actuator.
    segment : ndarray of int, shape (n_a,)
        0-based index of the segment where each actuator ends.
    cable : ndarray of bool, shape (n_a,)
        True for tension-only cables.
    end : ndarray, shape (n_a,)
        Arc length where each actuator ends [m].
    position : ndarray, shape (n_a, 2)
        Routing offset ``(r_x, r_y)`` in the cross-section frame [m].
    compliance : ndarray, shape (n_a,)
        Axial compliance ``1 / k`` [m/N], 0 for a rigid actuator
        (:meth:`SegmentActuation.compliance`).
    """

    names: tuple[str, ...]
    segment: NDArray[np.intp]
    cable: NDArray[np.bool_]
    end: Array
    position: Array = field(repr=False)
    compliance: Array = field(repr=False)

    @property
    def count(self) -> int:
        """Number of actuators."""
        return len(self.names)


def actuators(tail: Tail, actuation: Actuation) -> Actuators:
    """Flatten the layouts of ``actuation`` on ``tail``.

    Raises
    ------
    ValueError
        If the number of layouts differs from the number of segments.
    """
    if len(actuation.segments) != len(tail.segments):
        raise ValueError(
            f"actuation.segments: need one per tail segment ({len(tail.segments)}), "
            f"got {len(actuation.segments)}"
        )
    joints = tail.joints
    names, seg, cable, end, pos, comp = [], [], [], [], [], []
    for i, layout in enumerate(actuation.segments):
        for k, r in enumerate(layout.positions()):
            names.append(f"s{i + 1}_{layout.kind}{k}")
            seg.append(i)
            cable.append(layout.kind == "cable")
            end.append(joints[i + 1])
            pos.append(r)
            comp.append(layout.compliance(float(joints[i + 1])))
    return Actuators(
        names=tuple(names),
        segment=np.array(seg, dtype=np.intp),
        cable=np.array(cable, dtype=bool),
        end=np.array(end, dtype=float),
        position=np.array(pos, dtype=float).reshape(-1, 2),
        compliance=np.array(comp, dtype=float),
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class RequiredActuation:
    """What the actuators must deliver for a prescribed motion.

    Attributes
    ----------
    time : ndarray, shape (n_t,)
        Times [s].
    actuators : Actuators
        The actuators (columns of the arrays below).
    force : ndarray, shape (n_t, n_a)
        Actuator force [N], tension > 0; cables >= 0.
    displacement : ndarray, shape (n_t, n_a)
        Actuator displacement at the servo [m], > 0 pulled into the robot: the
        geometric one (path length) plus the stretch.
    stretch : ndarray, shape (n_t, n_a)
        Elongation of each actuator under its force, ``force / k`` [m] (0 when rigid).
    servo_angle : ndarray, shape (n_t, n_a)
        Servo angle ``displacement / r_p`` [rad].
    servo_torque : ndarray, shape (n_t, n_a)
        Servo torque ``force r_p`` [N m].
    servo_speed : ndarray, shape (n_t, n_a)
        Servo speed ``d servo_angle / dt`` [rad/s].
    residual : ndarray, shape (n_t,)
        RMS over the arc length of the bending moment the actuators cannot supply [N m].
    core_strain : ndarray, shape (n_t,)
        Peak strain of the core over the arc length, ``|kappa| r_c + |eps|`` [-].
    strain_limit : float
        The core's strain limit [-] (:attr:`Material.strain_limit`; ``inf``: none).
    torque_ok, angle_ok, speed_ok : ndarray of bool, shape (n_t, n_a)
        Whether each servo is within its torque, angle and speed limit.
    envelope : ndarray, shape (n_t, n_a)
        ``|torque| / max_torque + |speed| / max_speed`` [-]: a DC servo's straight
        torque-speed line from the stall torque to the no-load speed is ``1`` (NaN
        unless both limits are given); :meth:`Servo.envelope`.
    envelope_ok : ndarray of bool, shape (n_t, n_a)
        Whether each servo is within that line (True when the envelope is NaN).
    strain_ok : ndarray of bool, shape (n_t,)
        Whether the core's peak strain is within its limit.
    feasible : ndarray of bool, shape (n_t,)
        True where every servo is within its limits and the core within its strain
        limit (cables never push by construction).
    """

    time: Array
    actuators: Actuators
    force: Array
    displacement: Array
    stretch: Array
    servo_angle: Array
    servo_torque: Array
    servo_speed: Array
    residual: Array
    core_strain: Array
    strain_limit: float
    torque_ok: NDArray[np.bool_]
    angle_ok: NDArray[np.bool_]
    speed_ok: NDArray[np.bool_]
    envelope: Array
    envelope_ok: NDArray[np.bool_]
    strain_ok: NDArray[np.bool_]
    feasible: NDArray[np.bool_]

    def columns(self) -> list[str]:
        """CSV header: ``t``, then per actuator force, displacement, servo angle and
        torque, then ``residual_moment``, ``feasible``, ``core_strain``, ``strain_ok``
        and per actuator ``servo_speed``."""
        names = self.actuators.names
        cols = ["t"]
        for what in ("force", "displacement", "servo_angle", "servo_torque"):
            cols += [f"{what}_{name}" for name in names]
        cols += ["residual_moment", "feasible", "core_strain", "strain_ok"]
        return cols + [f"servo_speed_{name}" for name in names]

    def table(self) -> Array:
        """The arrays as one table ``(n_t, 4 + 5 n_a)`` in the order of :meth:`columns`."""
        return (
            np.column_stack(
                [
                    self.time,
                    self.force,
                    self.displacement,
                    self.servo_angle,
                    self.servo_torque,
                    self.residual,
                    self.feasible.astype(float),
                    self.core_strain,
                    self.strain_ok.astype(float),
                    self.servo_speed,
                ]
            )
            + 0.0
        )

    def limits_exceeded(self) -> list[str]:
        """The limits broken at some sample, by name: some of ``"core strain"``,
        ``"servo torque"``, ``"servo angle"``, ``"servo speed"``, ``"servo torque-speed
        line"`` (empty: none)."""
        flags = {
            "core strain": self.strain_ok,
            "servo torque": self.torque_ok,
            "servo angle": self.angle_ok,
            "servo speed": self.speed_ok,
            "servo torque-speed line": self.envelope_ok,
        }
        return [name for name, ok in flags.items() if not np.all(ok)]

    def units(self) -> dict[str, tuple[str, str]]:
        """Unit and description of every column of :meth:`columns`."""
        out = {"t": ("s", "time")}
        per = {
            "force": ("N", "actuator force, tension > 0"),
            "displacement": ("m", "actuator displacement at the servo, pulled in > 0"),
            "servo_angle": ("rad", "servo angle, displacement / pulley radius"),
            "servo_torque": ("N m", "servo torque, force x pulley radius"),
        }
        names = self.actuators.names
        for what, (unit, text) in per.items():
            out |= {f"{what}_{name}": (unit, f"{text} ({name})") for name in names}
        out["residual_moment"] = ("N m", "RMS bending moment the actuators cannot supply")
        out["feasible"] = ("1", "1 where every servo and the core are within their limits")
        out["core_strain"] = ("1", "peak core strain |kappa| r_core + |axial strain|")
        out["strain_ok"] = ("1", "1 where the core strain is within the material's limit")
        out |= {
            f"servo_speed_{name}": ("rad/s", f"servo speed, d angle / dt ({name})")
            for name in names
        }
        return out


def _fit_points(tail: Tail, per_segment: int) -> tuple[Array, Array]:
    """Gauss-Legendre points and weights per segment [m], [m]."""
    x, w = np.polynomial.legendre.leggauss(per_segment)
    s, wt = [], []
    for a, b in zip(tail.joints[:-1], tail.joints[1:]):
        s.append(0.5 * (a + b) + 0.5 * (b - a) * x)
        wt.append(0.5 * (b - a) * w)
    return np.concatenate(s), np.concatenate(wt)


def moment_matrix(acts: Actuators, s: Array) -> Array:
    """Bending moment of unit actuator forces at arc lengths ``s``.

    Returns
    -------
    ndarray, shape (n_s, 2, n_a)
        ``(r_k x e3)_{x,y} = (r_y, -r_x)`` [m] where actuator ``k`` crosses ``s``
        (``s < end_k``), else 0; cross-section frame.
    """
    crosses = (s[:, None] < acts.end[None, :] * (1.0 - 1e-12)).astype(float)
    col = np.stack([acts.position[:, 1], -acts.position[:, 0]])  # (2, n_a)
    return crosses[:, None, :] * col[None, :, :]


def shape_displacement(tail: Tail, acts: Actuators, curvature: Array) -> Array:
    """Actuator displacements of constant-curvature segments.

    Parameters
    ----------
    tail : Tail
        The tail (segment lengths).
    acts : Actuators
        The actuators.
    curvature : ndarray, shape (n_t, n_seg, 2)
        ``(beta, gamma)`` per segment [1/m].

    Returns
    -------
    ndarray, shape (n_t, n_a)
        ``delta_k = sum_{j <= seg_k} L_j (beta_j r_x + gamma_j r_y)`` [m].
    """
    lengths = np.array([seg.length for seg in tail.segments])
    upto = (np.arange(len(tail.segments))[:, None] <= acts.segment[None, :]).astype(float)
    # (n_t, n_seg, 2) x (n_a, 2) -> (n_t, n_seg, n_a)
    per = np.einsum("tjc,ac->tja", curvature, acts.position) * lengths[None, :, None]
    return np.einsum("tja,ja->ta", per, upto)


def _check_stretch(actuation: Actuation, acts: Actuators, stretch: Array, t: Array) -> None:
    """Refuse a stretch ``tau / k`` longer than the actuator itself (a strain above 100 %).

    The free length is the lead plus the run to the last disk (``lead_length + end``), or
    the run alone when the whole actuator's ``stiffness`` is given; a linear spring
    stretched beyond it describes no real rod or cable, so the stiffness is wrong (often
    its unit: N/m).
    """
    lead = np.array([actuation.segments[i].lead_length for i in acts.segment], dtype=float)
    free = acts.end + lead  # (a rigid actuator stretches by 0: never beyond)
    size = np.abs(stretch)
    over = np.any(size > free[None, :], axis=0)
    if not np.any(over):
        return
    ia = int(np.argmax(over))  # the first actuator that does
    i = int(acts.segment[ia])
    k = int(np.argmax(size[:, ia]))
    key = "stiffness" if actuation.segments[i].stiffness is not None else "youngs_modulus"
    raise ValueError(
        f"actuation.segments[{i}].{key}: actuator {acts.names[ia]} would stretch "
        f"{size[k, ia]:.3g} m (force / stiffness) at t = {t[k]:g} s, longer than the "
        f"actuator itself ({free[ia]:.3g} m): no linear rod or cable does that; check "
        "the value and its unit (stiffness in N/m, youngs_modulus in Pa)"
    )


def required_actuation(
    tail: Tail,
    trajectory: Trajectory,
    t: ArrayLike,
    *,
    material: Material,
    actuation: Actuation,
    servo: Servo | None = None,
    points_per_segment: int = 16,
) -> RequiredActuation:
    """Actuator forces and displacements that produce a prescribed motion.

    Parameters
    ----------
    tail : Tail
        The tail (mass, gravity, bodies).
    trajectory : Trajectory
        The prescribed motion.
    t : array_like, shape (n_t,)
        Times [s].
    material : Material
        The elastic core.
    actuation : Actuation
        The actuator layout.
    servo : Servo, optional
        Pulley and limits; default ``Servo()``.
    points_per_segment : int
        Gauss points per segment of the least-squares fit, >= 1. Default 16.

    Returns
    -------
    RequiredActuation
        Arrays ``(n_t, n_a)``; see the module notes for the method.
    """
    servo = servo or Servo()
    if points_per_segment < 1:
        raise ValueError(f"points_per_segment: must be >= 1, got {points_per_segment}")
    acts = actuators(tail, actuation)
    for i, layout in enumerate(actuation.segments):
        if not layout.radius > material.core_radius:
            raise ValueError(
                f"actuation.segments[{i}].radius: must exceed material.core_radius "
                f"({material.core_radius:g} m), got {layout.radius:g} m"
            )
    t_arr = np.atleast_1d(np.asarray(t, dtype=float))
    s, w = _fit_points(tail, points_per_segment)
    internal = internal_loading(tail, trajectory, t_arr, s)
    kin = compute_kinematics(tail, trajectory, t_arr, s)
    # body-frame total moment R^T m, (n_t, n_s, 3)
    m_body = np.einsum("tsji,tsj->tsi", kin.rotation, internal.total.moment)
    state = trajectory.evaluate(t_arr)
    seg = tail.segment_index(s)
    k_bt = material.stiffness_bending_torsion()
    b_bt = material.damping_bending_torsion()

    def bend(c: Array) -> Array:  # (beta, gamma) -> (u_x, u_y) = (-gamma, beta)
        return np.stack([-c[..., 1], c[..., 0]], axis=-1)

    u = bend(state.curvature)[:, seg]  # (n_t, n_s, 2)
    u_t = bend(state.rate)[:, seg]
    core = k_bt[None, None, :2] * u + b_bt[None, None, :2] * u_t
    rhs = m_body[..., :2] - core  # moment the actuators must supply, (n_t, n_s, 2)
    a_mat = moment_matrix(acts, s)  # (n_s, 2, n_a)
    sw = np.sqrt(w)[:, None]
    a_w = (a_mat * sw[:, :, None]).reshape(-1, acts.count)
    b_w = (rhs * sw[None]).reshape(t_arr.size, -1)
    pinv = np.linalg.pinv(a_w)
    force = b_w @ pinv.T  # min-norm least squares, (n_t, n_a)
    for i in range(len(tail.segments)):
        mask = acts.cable & (acts.segment == i)
        if np.any(mask):
            shift = np.maximum(0.0, -np.min(force[:, mask], axis=1))
            force[:, mask] += shift[:, None]
    resid = b_w - force @ a_w.T
    residual = np.sqrt(np.sum(resid**2, axis=1) / tail.length)
    # path-length change: bending, minus the core's axial strain under the load
    # (eps = n_core,z / EA, with n_core = R^T n - sum of the actuators' pulls)
    n_axial = np.einsum("tsj,tsj->ts", kin.rotation[..., 2], internal.total.force)
    crossing = s[:, None] < acts.end[None, :] * (1.0 - 1e-12)  # (n_s, n_a): actuator crosses s
    n_core = n_axial - force @ crossing.T.astype(float)
    strain = n_core / material.axial_stiffness
    upto = (seg[:, None] <= acts.segment[None, :]).astype(float)  # (n_s, n_a)
    disp = shape_displacement(tail, acts, state.curvature) - (strain * w) @ upto
    stretch = force * acts.compliance[None, :]
    _check_stretch(actuation, acts, stretch, t_arr)
    if np.any(acts.compliance > 0.0):  # (rigid actuators: the geometric one, untouched)
        disp = disp + stretch
    angle = disp / servo.pulley_radius
    torque = force * servo.pulley_radius
    speed = _rate(angle, t_arr)
    kappa = np.hypot(state.curvature[..., 0], state.curvature[..., 1])[:, seg]  # (n_t, n_s)
    core_strain = np.max(kappa * material.core_radius + np.abs(strain), axis=1)
    torque_ok = np.abs(torque) <= servo.max_torque
    angle_ok = np.abs(angle) <= servo.max_angle
    speed_ok = np.abs(speed) <= servo.max_speed
    envelope = servo.envelope(torque, speed)
    envelope_ok = ~(envelope > 1.0)
    strain_ok = core_strain <= material.strain_limit
    return RequiredActuation(
        time=t_arr,
        actuators=acts,
        force=force,
        displacement=disp,
        stretch=stretch,
        servo_angle=angle,
        servo_torque=torque,
        servo_speed=speed,
        residual=residual,
        core_strain=core_strain,
        strain_limit=material.strain_limit,
        torque_ok=torque_ok,
        angle_ok=angle_ok,
        speed_ok=speed_ok,
        envelope=envelope,
        envelope_ok=envelope_ok,
        strain_ok=strain_ok,
        feasible=np.all(torque_ok & angle_ok & speed_ok & envelope_ok, axis=1) & strain_ok,
    )


def _rate(values: Array, t: Array) -> Array:
    """Time derivative of sampled values ``(n_t, n)`` by second-order differences
    (``numpy.gradient``, one-sided of second order at the ends; first order on two
    samples, zero on one)."""
    if t.size < 2:
        return np.zeros_like(values)
    return np.gradient(values, t, axis=0, edge_order=2 if t.size > 2 else 1)

"""Closed-form kinematics of a piecewise-constant-curvature tail.

Every cross-section's position, orientation, velocity, angular velocity,
acceleration and angular acceleration, in the base frame B (``docs/conventions.md``,
"Frames and signs"), vectorised over time and arc length.

Method
------
Within segment ``i`` (start frame ``R_i, p_i``, local arc length ``sigma``) the
curvature ``u = (-gamma, beta, 0)`` is constant in ``s``, so with
``theta = u sigma = (a, b, 0)``, ``x = |theta|^2`` and ``H = hat(theta)``:

- ``R = R_i E``, ``E = exp(H) = I + F_1 H + F_2 H^2`` (Rodrigues),
- ``p = p_i + R_i d``, ``d = int_0^sigma E e3 = sigma (F_2 b, -F_2 a, F_1)``,
- ``hat(w_loc) = E_t E^T``, ``w_loc = J_l(theta) theta_t`` with the left Jacobian
  ``J_l = I + F_2 H + F_3 H^2`` (equivalently ``w_s = R u_t``, ``docs/conventions.md``),

where ``F_m`` are the entire functions of :mod:`tailload.model.special_functions` (stable at
zero curvature and for any bending angle). Time derivatives are exact: they follow
from the chain rule through ``x(t)`` with ``dF_m/dx = (m F_{m+2} - F_{m+1})/2``.
Segment ``i + 1`` starts from the frame, velocities and accelerations at the end
of segment ``i``; at the base all vanish and ``R = I``.

Array convention (``docs/conventions.md``): time first, arc length next,
components last: position ``(n_t, n_s, 3)``, rotation ``(n_t, n_s, 3, 3)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailload.model.base_frame import BaseMotion
from tailload.model.special_functions import angle_functions
from tailload.model.tail import Tail
from tailload.model.trajectory import CurvatureState, Trajectory, WaypointTrajectory

__all__ = ["Kinematics", "compute_kinematics", "FrameState", "propagate"]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class Kinematics:
    """Kinematics of cross-sections at times ``time`` and arc lengths ``s``.

    Attributes
    ----------
    time : ndarray, shape (n_t,)
        Times [s].
    s : ndarray, shape (n_s,)
        Arc lengths from the base [m].
    position : ndarray, shape (n_t, n_s, 3)
        ``p`` [m], base frame.
    rotation : ndarray, shape (n_t, n_s, 3, 3)
        ``R`` [-], columns are the cross-section axes in the base frame; the third
        column is the tangent ``p_s``.
    velocity : ndarray, shape (n_t, n_s, 3)
        ``p_t`` [m/s], base frame.
    angular_velocity : ndarray, shape (n_t, n_s, 3)
        ``w`` with ``R_t = hat(w) R`` [rad/s], base frame.
    acceleration : ndarray, shape (n_t, n_s, 3)
        ``p_tt`` [m/s^2], base frame.
    angular_acceleration : ndarray, shape (n_t, n_s, 3)
        ``w_t`` [rad/s^2], base frame.
    """

    time: Array
    s: Array
    position: Array
    rotation: Array
    velocity: Array
    angular_velocity: Array
    acceleration: Array
    angular_acceleration: Array


@dataclass(frozen=True, slots=True)
class FrameState:
    """Kinematic state of a set of cross-sections, arrays ``(n_t, n, ...)``, base frame.

    ``rotation`` may be ``None`` when only the tangent was requested.
    """

    position: Array
    velocity: Array
    acceleration: Array
    angular_velocity: Array
    angular_acceleration: Array
    tangent: Array
    rotation: Array | None


def _cross(a: Array, b: Array) -> Array:
    """Cross product over the last axis (explicit components: faster than np.cross)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


Vec = tuple[Array, Array, Array]  # components of a vector field, each (n_t, n)
Mat = tuple[Vec, Vec, Vec]  # rows of a matrix field


def _vcross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _vrot(r: Mat, v: Vec) -> Vec:
    """``R v`` with R given by rows."""
    return tuple(row[0] * v[0] + row[1] * v[1] + row[2] * v[2] for row in r)  # type: ignore[return-value]


def _vadd(*vs: Vec) -> Vec:
    x, y, z = (sum(c[1:], c[0]) for c in zip(*vs))
    return (x, y, z)


def _vend(v: Vec) -> Vec:
    """The last node of every component, kept two-dimensional: (n_t, 1)."""
    return (v[0][:, -1:], v[1][:, -1:], v[2][:, -1:])


def _vhead(v: Vec) -> Vec:
    """Every node but the appended segment end."""
    return (v[0][:, :-1], v[1][:, :-1], v[2][:, :-1])


def _mhead(m: Mat) -> Mat:
    return (_vhead(m[0]), _vhead(m[1]), _vhead(m[2]))


def _local(sigma: Array, state: CurvatureState, seg: int, want_rotation: bool) -> dict[str, tuple]:
    """Segment-local kinematics at local arc lengths ``sigma`` (shape (n,)) [m].

    Returns component tuples of arrays (n_t, n) in the frame of the segment's
    start (``E``: rows of the local rotation).
    """
    beta = state.curvature[:, seg, 0][:, None]
    gamma = state.curvature[:, seg, 1][:, None]
    beta_t = state.rate[:, seg, 0][:, None]
    gamma_t = state.rate[:, seg, 1][:, None]
    beta_tt = state.acceleration[:, seg, 0][:, None]
    gamma_tt = state.acceleration[:, seg, 1][:, None]
    sg = sigma[None, :]
    # theta = u sigma = (a, b, 0), u = (-gamma, beta, 0)  (docs/conventions.md, "Curvature")
    a, b = -gamma * sg, beta * sg
    a_t, b_t = -gamma_t * sg, beta_t * sg
    a_tt, b_tt = -gamma_tt * sg, beta_tt * sg
    x = a * a + b * b
    e = a * a_t + b * b_t  # theta . theta_t = x_t / 2
    e_t = a_t * a_t + b_t * b_t + a * a_tt + b * b_tt  # = x_tt / 2
    x_t, x_tt = 2.0 * e, 2.0 * e_t
    f = angle_functions(x, 6)
    # first and second x-derivatives (see tailload.model.special_functions)
    f1_x = 0.5 * (f[3] - f[2])
    f2_x = 0.5 * (2.0 * f[4] - f[3])
    f3_x = 0.5 * (3.0 * f[5] - f[4])
    f1_xx = 0.25 * (f[3] - 3.0 * f[4] + 3.0 * f[5])
    f2_xx = 0.25 * (f[4] - 5.0 * f[5] + 8.0 * f[6])
    A, B, C = f[1], f[2], f[3]
    A_t, B_t, C_t = f1_x * x_t, f2_x * x_t, f3_x * x_t
    A_tt = f1_xx * x_t * x_t + f1_x * x_tt
    B_tt = f2_xx * x_t * x_t + f2_x * x_tt
    # displacement d = sigma (B b, -B a, A) and its time derivatives
    d = (sg * (B * b), sg * (-B * a), sg * A)
    d_t = (sg * (B_t * b + B * b_t), -sg * (B_t * a + B * a_t), sg * A_t)
    d_tt = (
        sg * (B_tt * b + 2.0 * B_t * b_t + B * b_tt),
        -sg * (B_tt * a + 2.0 * B_t * a_t + B * a_tt),
        sg * A_tt,
    )
    tangent = (A * b, -A * a, f[0])
    # w_loc = J_l theta_t: theta x theta_t = (0, 0, c); theta x (theta x theta_t) = theta e - theta_t x
    c = a * b_t - b * a_t
    c_t = a * b_tt - b * a_tt
    gx = a * e - a_t * x
    gy = b * e - b_t * x
    gx_t = a_t * e + a * e_t - a_tt * x - a_t * x_t
    gy_t = b_t * e + b * e_t - b_tt * x - b_t * x_t
    w = (a_t + C * gx, b_t + C * gy, B * c)
    w_t = (a_tt + C_t * gx + C * gx_t, b_tt + C_t * gy + C * gy_t, B_t * c + B * c_t)
    out: dict[str, tuple] = {
        "d": d,
        "d_t": d_t,
        "d_tt": d_tt,
        "tangent": tangent,
        "w": w,
        "w_t": w_t,
    }
    if want_rotation:
        ab = B * a * b
        out["E"] = (
            (1.0 - B * b * b, ab, A * b),
            (ab, 1.0 - B * a * a, -A * a),
            (-A * b, A * a, f[0]),
        )
    return out


@dataclass(frozen=True, slots=True)
class NodeState:
    """Kinematics at nodes as component tuples of arrays (n_t, n), base frame.

    The hot path of :mod:`tailload.model.loading` works on these directly; ``rotation``
    (rows of R) is ``None`` unless requested.
    """

    position: Vec
    velocity: Vec | None
    acceleration: Vec
    angular_velocity: Vec
    angular_acceleration: Vec
    tangent: Vec
    rotation: Mat | None


def propagate_nodes(
    tail: Tail,
    state: CurvatureState,
    sigmas: list[Array],
    *,
    want_rotation: bool = False,
    want_velocity: bool = True,
) -> list[NodeState]:
    """Kinematics at local arc lengths ``sigmas[i]`` of every segment ``i``.

    Parameters
    ----------
    tail : Tail
        The tail (segment lengths).
    state : CurvatureState
        Curvatures, rates and accelerations, shape ``(n_t, n_seg, 2)``.
    sigmas : list of ndarray
        For each segment, local arc lengths ``0 <= sigma <= l_i`` [m].
    want_rotation : bool
        Also return the rotation matrices.
    want_velocity : bool
        Also return the velocities.

    Returns
    -------
    list of NodeState
        One per segment, components of shape ``(n_t, len(sigmas[i]))``, base frame.

    Notes
    -----
    With the segment's start frame ``(R_i, p_i, v_i, a_i, w_i, w_t,i)`` and the local
    quantities of :func:`_local`:
    ``p = p_i + R_i d``, ``v = v_i + w_i x R_i d + R_i d_t``,
    ``a = a_i + w_t,i x R_i d + w_i x (w_i x R_i d) + 2 w_i x R_i d_t + R_i d_tt``,
    ``w = w_i + R_i w_loc``, ``w_t = w_t,i + w_i x R_i w_loc + R_i w_loc,t``,
    ``R = R_i E``.
    """
    n_t = state.curvature.shape[0]
    one, zero = np.ones((n_t, 1)), np.zeros((n_t, 1))
    rot: Mat = ((one, zero, zero), (zero, one, zero), (zero, zero, one))
    p0: Vec = (zero, zero, zero)
    v0, a0, w0, wt0 = p0, p0, p0, p0
    out: list[NodeState] = []
    last = len(tail.segments) - 1
    for i, seg in enumerate(tail.segments):
        sigma = np.concatenate([np.asarray(sigmas[i], dtype=float), [seg.length]])
        need_e = want_rotation or i < last
        loc = _local(sigma, state, i, need_e)
        if i == 0:  # the base frame: R = I, every velocity and acceleration zero
            position, velocity, acceleration = loc["d"], loc["d_t"], loc["d_tt"]
            angular_velocity, angular_acceleration = loc["w"], loc["w_t"]
            tangent = loc["tangent"]
        else:
            rd = _vrot(rot, loc["d"])
            rdt = _vrot(rot, loc["d_t"])
            rw = _vrot(rot, loc["w"])
            w_rd = _vcross(w0, rd)
            w_rdt = _vcross(w0, rdt)
            position = _vadd(p0, rd)
            acceleration = _vadd(
                a0,
                _vcross(wt0, rd),
                _vcross(w0, w_rd),
                w_rdt,
                w_rdt,
                _vrot(rot, loc["d_tt"]),
            )
            velocity = _vadd(v0, w_rd, rdt)
            angular_velocity = _vadd(w0, rw)
            angular_acceleration = _vadd(wt0, _vcross(w0, rw), _vrot(rot, loc["w_t"]))
            tangent = _vrot(rot, loc["tangent"])
        rotation: Mat | None = None
        if need_e and i == 0:
            rotation = loc["E"]
        elif need_e:
            e_cols = tuple(zip(*loc["E"]))  # columns of E
            rotation = tuple(  # type: ignore[assignment]
                tuple(row[0] * col[0] + row[1] * col[1] + row[2] * col[2] for col in e_cols)
                for row in rot
            )
        out.append(
            NodeState(
                _vhead(position),
                _vhead(velocity) if want_velocity else None,
                _vhead(acceleration),
                _vhead(angular_velocity),
                _vhead(angular_acceleration),
                _vhead(tangent),
                _mhead(rotation) if (want_rotation and rotation is not None) else None,
            )
        )
        if rotation is not None:
            rot = tuple(_vend(row) for row in rotation)  # type: ignore[assignment]
        p0, v0, a0 = _vend(position), _vend(velocity), _vend(acceleration)
        w0, wt0 = _vend(angular_velocity), _vend(angular_acceleration)
    return out


def _stack(v: Vec) -> Array:
    return np.stack(v, axis=-1)


def propagate(
    tail: Tail,
    state: CurvatureState,
    sigmas: list[Array],
    *,
    want_rotation: bool = False,
) -> list[FrameState]:
    """:func:`propagate_nodes` with stacked arrays ``(n_t, n, 3)`` (``R``: ``(n_t, n, 3, 3)``)."""
    out = []
    for node in propagate_nodes(tail, state, sigmas, want_rotation=want_rotation):
        assert node.velocity is not None
        rotation = None
        if node.rotation is not None:
            rotation = np.stack([_stack(row) for row in node.rotation], axis=-2)
        out.append(
            FrameState(
                _stack(node.position),
                _stack(node.velocity),
                _stack(node.acceleration),
                _stack(node.angular_velocity),
                _stack(node.angular_acceleration),
                _stack(node.tangent),
                rotation,
            )
        )
    return out


def compute_kinematics(
    tail: Tail,
    trajectory: Trajectory,
    t: ArrayLike,
    s: ArrayLike,
    *,
    base_motion: BaseMotion | None = None,
) -> Kinematics:
    """Kinematics of the cross-sections at arc lengths ``s`` and times ``t``.

    Parameters
    ----------
    tail : Tail
        The tail.
    trajectory : Trajectory
        Its motion; must drive ``len(tail.segments)`` segments.
    t : array_like, shape (n_t,)
        Times [s].
    s : array_like, shape (n_s,)
        Arc lengths from the base [m], each in ``[0, L]``; at a joint the distal
        segment's formula is used (both agree: the tail is continuous).
    base_motion : BaseMotion, optional
        Motion of the base frame. None: the rates relative to the base frame.

    Returns
    -------
    Kinematics
        Arrays ``(n_t, n_s, ...)`` in base-frame components. Without a base motion,
        the motion relative to the base frame. With one, ``acceleration``,
        ``angular_velocity`` and ``angular_acceleration`` are absolute (with respect
        to the inertial frame), and ``velocity`` is ``v + Omega x p``, the velocity
        relative to a non-rotating frame moving with the base point (the base point's
        own velocity is not part of a :class:`BaseMotion`); ``position`` and
        ``rotation`` stay relative to the base frame.

    Notes
    -----
    With ``Omega``, ``dOmega``, ``a0`` of the base motion (``docs/conventions.md``,
    "Moving base"): ``a_abs = a0 + a + 2 Omega x v + dOmega x p + Omega x (Omega x p)``,
    ``w_abs = Omega + w``, ``w_t,abs = dOmega + w_t + Omega x w``.

    Examples
    --------
    >>> import numpy as np
    >>> from tailload import Tail, WaypointTrajectory
    >>> tail = Tail.uniform(length=0.5, mass=2.25)
    >>> traj = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 2 * np.pi]])
    >>> kin = compute_kinematics(tail, traj, [1.0], [0.5])
    >>> np.round(kin.position[0, 0], 6) + 0.0  # a half circle: the tip at 2/k = 1/pi m up
    array([0.31831, 0.     , 0.     ])
    """
    t_arr = np.atleast_1d(np.asarray(t, dtype=float))
    s_arr = np.atleast_1d(np.asarray(s, dtype=float))
    check_trajectory(tail, trajectory)
    tail.check_arc_lengths(s_arr)
    state = trajectory.evaluate(t_arr)
    seg_idx = tail.segment_index(s_arr)
    joints = tail.joints
    sigmas = [s_arr[seg_idx == i] - joints[i] for i in range(len(tail.segments))]
    with np.errstate(over="ignore", invalid="ignore"):  # reported below, by time
        frames = propagate(tail, state, sigmas, want_rotation=True)
    n_t, n_s = t_arr.shape[0], s_arr.shape[0]
    fields = {
        name: np.empty((n_t, n_s, 3))
        for name in (
            "position",
            "velocity",
            "acceleration",
            "angular_velocity",
            "angular_acceleration",
        )
    }
    rotation = np.empty((n_t, n_s, 3, 3))
    for i, frame in enumerate(frames):
        mask = seg_idx == i
        for name, arr in fields.items():
            arr[:, mask] = getattr(frame, name)
        assert frame.rotation is not None
        rotation[:, mask] = frame.rotation
    bad = ~np.all([np.isfinite(a).all(axis=(1, 2)) for a in fields.values()], axis=0)
    if np.any(bad):
        raise ValueError(
            f"trajectory: the motion is too fast to represent: the kinematics overflow at "
            f"t = {t_arr[np.argmax(bad)]:g} s (check the span durations and the curvature changes)"
        )
    if base_motion is not None:
        fields = _absolute_fields(fields, base_motion.samples(t_arr, tail.gravity))
    return Kinematics(time=t_arr, s=s_arr, rotation=rotation, **fields)


def _absolute_fields(fields: dict[str, Array], base: Array) -> dict[str, Array]:
    """The relative fields ``(n_t, n_s, 3)`` made absolute by ``base (n_t, 12)``."""
    omega, d_omega, a0 = (base[:, None, k : k + 3] for k in (0, 3, 6))
    p, v, a = fields["position"], fields["velocity"], fields["acceleration"]
    w, w_t = fields["angular_velocity"], fields["angular_acceleration"]
    omega_p = _cross(np.broadcast_to(omega, p.shape), p)
    om = np.broadcast_to(omega, p.shape)
    return {
        "position": p,
        "velocity": v + omega_p,
        "acceleration": a0
        + a
        + _cross(om, 2.0 * v + omega_p)
        + _cross(np.broadcast_to(d_omega, p.shape), p),
        "angular_velocity": omega + w,
        "angular_acceleration": d_omega + w_t + _cross(om, w),
    }


def check_trajectory(tail: Tail, trajectory: Trajectory) -> None:
    """Raise ValueError unless ``trajectory`` drives exactly the tail's segments."""
    if type(trajectory) is not WaypointTrajectory and not isinstance(trajectory, Trajectory):
        raise ValueError("trajectory: must provide n_segments, duration and evaluate(t)")
    if trajectory.n_segments != len(tail.segments):
        raise ValueError(
            f"trajectory.segments: need one per tail segment ({len(tail.segments)}), "
            f"got {trajectory.n_segments}"
        )

"""Animations of a robot and its tail together, in the world frame.

The robot's body is drawn as the uniform box with its mass and principal moments of
inertia (sides ``a_i = sqrt(6 (I_j + I_k - I_i) / m)`` along the principal axes,
centred on its centre of mass), its feet (when it stands) as points with a leg up to
the height of the centre of mass, and the tail's centre line from its mount, all in
the world frame (z up). The robot's pose per sample is given (floating or prescribed
motion) or the robot stays where the world frame puts it (stance); with a pose, a
panel beside the view shows roll, pitch and heading over time with a cursor.

Computing (:func:`robot_animation_data`) and drawing (:func:`render_robot_animation`)
are separate; GIF (pillow) or MP4 (ffmpeg), written atomically with the writers of
:mod:`tailload.plotting.animation` (a failed run leaves no file).
:func:`flight_figure` draws a free flight as a still figure: snapshots seen from
above beside the attitude changes, against other flights (the robot with its tail
held still, for one).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailload.model.kinematics import compute_kinematics
from tailload.model.tail import Tail
from tailload.model.trajectory import Trajectory
from tailload.plotting.animation import _check_out, _check_rates, write_frames
from tailload.robot.body import Robot
from tailload.robot.floating import FloatingMotion, attitude_angles, quaternion_rotation

__all__ = [
    "RobotAnimationData",
    "flight_figure",
    "body_box",
    "robot_animation_data",
    "render_robot_animation",
    "animate_robot",
]

Array = NDArray[np.float64]

#: Corner pairs of the box's 12 edges (corners indexed by the bits of (x, y, z)).
_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]


def body_box(robot: Robot) -> Array:
    """Corners (8, 3) [m], robot frame, of the uniform box with the body's inertia.

    Parameters
    ----------
    robot : Robot
        Its body's mass, centre of mass and inertia are read.

    Returns
    -------
    ndarray, shape (8, 3)
        Corner ``k`` at ``com + E (s_0 a_0, s_1 a_1, s_2 a_2) / 2`` with ``s_i`` the
        signs given by the bits of ``k`` and ``E`` the principal axes.
    """
    moments, axes = np.linalg.eigh(np.asarray(robot.body.inertia, dtype=float))
    total = float(moments.sum())
    sides = np.sqrt(np.maximum(6.0 * (total - 2.0 * moments) / robot.body.mass, 0.0))
    signs = np.array([[(k >> i) & 1 for i in range(3)] for k in range(8)], dtype=float) * 2 - 1
    return np.asarray(robot.body.com) + (0.5 * signs * sides) @ axes.T


@dataclass(frozen=True, slots=True, kw_only=True)
class RobotAnimationData:
    """What a robot animation shows, computed once; positions in the world frame [m].

    Attributes
    ----------
    name : str
        Title.
    time : ndarray, shape (n_t,)
        Sample times [s].
    attitude : ndarray, shape (n_t, 3) or None
        Roll, pitch, heading [rad] at every sample, when the robot moves.
    frame_time : ndarray, shape (n_f,)
        Times of the frames [s] (samples of ``time``).
    box : ndarray, shape (n_f, 8, 3)
        The body's box corners.
    tail : ndarray, shape (n_f, n_s, 3)
        The tail's centre line.
    joints : ndarray, shape (n_f, n_seg + 1, 3)
        Mount, segment joints and tip.
    feet : ndarray, shape (n_f, n_feet, 3) or None
        Feet, when the robot has a stance.
    hips : ndarray, shape (n_f, n_feet, 3) or None
        The top of every leg (above the foot, at the centre of mass's height).
    com : ndarray, shape (n_f, 3)
        The body's centre of mass.
    """

    name: str
    time: Array
    attitude: Array | None
    frame_time: Array
    box: Array
    tail: Array
    joints: Array
    feet: Array | None
    hips: Array | None
    com: Array


def robot_animation_data(
    robot: Robot,
    tail: Tail,
    trajectory: Trajectory,
    time: ArrayLike,
    *,
    position: ArrayLike | None = None,
    quaternion: ArrayLike | None = None,
    frames: int = 100,
    points: int = 61,
    name: str = "robot",
) -> RobotAnimationData:
    """Compute what an animation of the robot and its tail shows.

    Parameters
    ----------
    robot : Robot
        Body, mount and stance.
    tail : Tail
        The tail.
    trajectory : Trajectory
        Its shape relative to the robot.
    time : array_like, shape (n_t,)
        Sample times [s].
    position, quaternion : array_like, shape (n_t, 3) and (n_t, 4), optional
        The robot frame's origin in the world [m] and the quaternion ``(w, x, y, z)``
        of ``R_world<-robot`` at every sample; both omitted: the robot stands still
        on the world frame.
    frames : int
        Number of frames, >= 2: samples evenly spread over ``time``.
    points : int
        Points along the tail per frame, >= 2.
    name : str
        Title.

    Raises
    ------
    ValueError
        ``--frames`` below 2, or a pose of the wrong shape.
    """
    if frames < 2:
        raise ValueError(f"--frames: must be >= 2, got {frames}")
    if points < 2:
        raise ValueError(f"points: must be >= 2, got {points}")
    t = np.atleast_1d(np.asarray(time, dtype=float))
    n_t = t.size
    if (position is None) != (quaternion is None):
        raise ValueError("position, quaternion: give both (a moving robot) or neither")
    moving = position is not None and quaternion is not None
    if moving:
        pos = np.asarray(position, dtype=float)
        quat = np.asarray(quaternion, dtype=float)
        if pos.shape != (n_t, 3) or quat.shape != (n_t, 4):
            raise ValueError(
                f"position, quaternion: must be ({n_t}, 3) and ({n_t}, 4), "
                f"got {pos.shape} and {quat.shape}"
            )
        rot = quaternion_rotation(quat)
    else:
        pos = np.zeros((n_t, 3))
        rot = np.broadcast_to(np.eye(3), (n_t, 3, 3))
    pick = np.unique(np.round(np.linspace(0, n_t - 1, min(frames, n_t))).astype(int))
    tf = t[pick]
    r_f, x_f = rot[pick], pos[pick]

    def world(points_robot: Array) -> Array:  # (n_f, n, 3) robot frame -> world
        return x_f[:, None, :] + np.einsum("fij,fnj->fni", r_f, points_robot)

    mount_r, mount_p = robot.mount.rotation, robot.mount.position
    s = np.linspace(0.0, tail.length, points)
    shape = compute_kinematics(tail, trajectory, tf, s).position @ mount_r.T + mount_p
    joints = compute_kinematics(tail, trajectory, tf, tail.joints).position @ mount_r.T + mount_p
    n_f = tf.size
    box = world(np.broadcast_to(body_box(robot), (n_f, 8, 3)))
    com = world(np.broadcast_to(np.asarray(robot.body.com), (n_f, 1, 3)))[:, 0]
    feet = hips = None
    if robot.stance is not None:
        foot = np.asarray(robot.stance.feet)
        hip = foot.copy()
        hip[:, 2] = robot.body.com[2]
        feet = world(np.broadcast_to(foot, (n_f,) + foot.shape))
        hips = world(np.broadcast_to(hip, (n_f,) + hip.shape))
    return RobotAnimationData(
        name=name,
        time=t,
        attitude=attitude_angles(rot) if moving else None,
        frame_time=tf,
        box=box,
        tail=world(shape),
        joints=world(joints),
        feet=feet,
        hips=hips,
        com=com,
    )


def _edges(corners: Array) -> tuple[Array, Array, Array]:
    """The box's 12 edges as one polyline with NaN breaks (x, y, z)."""
    nan = np.full(3, np.nan)
    pts = np.concatenate([np.stack([corners[a], corners[b], nan]) for a, b in _EDGES])
    return pts[:, 0], pts[:, 1], pts[:, 2]


def _legs(feet: Array, hips: Array) -> tuple[Array, Array, Array]:
    nan = np.full((feet.shape[0], 1, 3), np.nan)
    pts = np.concatenate([feet[:, None], hips[:, None], nan], axis=1).reshape(-1, 3)
    return pts[:, 0], pts[:, 1], pts[:, 2]


def render_robot_animation(
    data: RobotAnimationData, out: str | Path, *, fps: float = 20.0, dpi: float = 90.0
) -> Path:
    """Draw the animation and write it to ``out`` (.gif or .mp4), atomically.

    Parameters
    ----------
    data : RobotAnimationData
        From :func:`robot_animation_data`.
    out : str or Path
        Target file; ``.gif`` (pillow) or ``.mp4`` (ffmpeg).
    fps : float
        Frames per second, > 0.
    dpi : float
        Resolution [dots per inch], > 0 (the figure is 10 x 4.8 in with the attitude
        panel, 6 x 4.8 in without).

    Raises
    ------
    ValueError
        Bad ``--out`` suffix or directory, no ffmpeg for .mp4, bad ``--fps`` or ``--dpi``.
    """
    out = Path(out)
    _check_rates(fps, dpi)
    suffix = _check_out(out)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tailload.plotting.style import style

    with style():
        wide = data.attitude is not None
        fig = plt.figure(figsize=(10.0 if wide else 6.0, 4.8), layout="constrained")
        grid = fig.add_gridspec(1, 2 if wide else 1, width_ratios=(1.4, 1.0) if wide else None)
        ax: Any = fig.add_subplot(grid[0, 0], projection="3d")
        everything = [data.box.reshape(-1, 3), data.tail.reshape(-1, 3)]
        if data.feet is not None and data.hips is not None:
            everything += [data.feet.reshape(-1, 3), data.hips.reshape(-1, 3)]
        cloud = np.concatenate(everything)
        centre = 0.5 * (cloud.min(axis=0) + cloud.max(axis=0))
        half = 0.55 * max(float(np.ptp(cloud, axis=0).max()), 1e-3)
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1.0, 1.0, 1.0))
        ax.set_xlabel("world $x$ [m]")
        ax.set_ylabel("world $y$ [m]")
        ax.set_zlabel("world $z$ (up) [m]")
        ax.view_init(elev=20, azim=-60)
        ax.plot(*data.tail[:, -1].T, color="0.75", lw=0.8, ls="--")  # tip path
        if data.attitude is not None:
            ax.plot(*data.com.T, color="0.55", lw=0.8, ls=":")  # path of the centre of mass
        (box_line,) = ax.plot([], [], [], color="0.25", lw=1.2)
        (tail_line,) = ax.plot([], [], [], color="C0", lw=2.5)
        (joint_dots,) = ax.plot([], [], [], "o", color="C0", ms=4)
        (leg_line,) = ax.plot([], [], [], color="0.45", lw=1.0)
        (foot_dots,) = ax.plot([], [], [], "s", color="0.2", ms=4)
        title = ax.set_title("")
        cursors: list[Any] = []
        dots: list[Any] = []
        frame_change = np.zeros((data.frame_time.size, 3))
        if data.attitude is not None:
            a = fig.add_subplot(grid[0, 1])
            change = np.degrees(data.attitude - data.attitude[0])
            for j, label in enumerate(("roll", "pitch", "heading")):
                a.plot(data.time, change[:, j], color=f"C{j + 1}", lw=1.3, label=label)
                (dot,) = a.plot([], [], "o", color=f"C{j + 1}", ms=5)
                dots.append(dot)
            cursors.append(a.axvline(data.frame_time[0], color="0.3", lw=0.8))
            a.set_xlabel("time $t$ [s]")
            a.set_ylabel("change from the start [deg]")
            a.set_title("robot attitude", fontsize=8.5)
            a.margins(x=0)
            a.legend(loc="best")
            frame_change = np.degrees(
                np.array([data.attitude[np.searchsorted(data.time, tf)] for tf in data.frame_time])
                - data.attitude[0]
            )
        fig.suptitle(f"{data.name}: robot and tail (world frame)")

        def draw(k: int) -> list[Any]:
            artists: list[Any] = [box_line, tail_line, joint_dots, title]
            box_line.set_data_3d(*_edges(data.box[k]))
            tail_line.set_data_3d(*data.tail[k].T)
            joint_dots.set_data_3d(*data.joints[k, 1:].T)
            if data.feet is not None and data.hips is not None:
                leg_line.set_data_3d(*_legs(data.feet[k], data.hips[k]))
                foot_dots.set_data_3d(*data.feet[k].T)
                artists += [leg_line, foot_dots]
            title.set_text(f"$t$ = {data.frame_time[k]:.2f} s")
            for cursor in cursors:
                cursor.set_xdata([data.frame_time[k]] * 2)
            for j, dot in enumerate(dots):
                dot.set_data([data.frame_time[k]], [frame_change[k, j]])
            return artists + cursors + dots

        moving = [box_line, tail_line, joint_dots, leg_line, foot_dots, title, *cursors, *dots]
        try:
            write_frames(fig, moving, draw, len(data.frame_time), out, suffix, fps, dpi)
        finally:
            plt.close(fig)
    return out


def animate_robot(
    robot: Robot,
    tail: Tail,
    trajectory: Trajectory,
    time: ArrayLike,
    out: str | Path,
    *,
    position: ArrayLike | None = None,
    quaternion: ArrayLike | None = None,
    frames: int = 100,
    fps: float = 20.0,
    dpi: float = 90.0,
    name: str = "robot",
) -> Path:
    """Compute and write the animation (see :func:`robot_animation_data`, :func:`render_robot_animation`)."""
    _check_rates(fps, dpi)  # fail before any work
    _check_out(Path(out))
    data = robot_animation_data(
        robot,
        tail,
        trajectory,
        time,
        position=position,
        quaternion=quaternion,
        frames=frames,
        name=name,
    )
    return render_robot_animation(data, out, fps=fps, dpi=dpi)


def flight_figure(
    flight: FloatingMotion,
    tail: Tail,
    trajectory: Trajectory,
    *,
    others: dict[str, FloatingMotion] | None = None,
    label: str = "with the tail stroke",
    times: ArrayLike | None = None,
    name: str = "",
) -> Any:
    """Figure of a free flight: the robot seen from above at a few instants, its attitude.

    Parameters
    ----------
    flight : FloatingMotion
        The flight drawn in the top view and as solid lines.
    tail, trajectory : Tail, Trajectory
        The tail and its shape relative to the robot during ``flight``.
    others : dict of str to FloatingMotion, optional
        Flights to compare with (dashed), by label.
    label : str
        Label of ``flight``.
    times : array_like, optional
        Instants of the top view [s] (the nearest samples); default: the first, middle
        and last samples.
    name : str
        Title prefix.

    Returns
    -------
    matplotlib.figure.Figure
        :data:`~tailload.plotting.style.PAGE` wide, in the one style; save it with
        :func:`~tailload.plotting.style.save_figure`.
    """
    from tailload.plotting.style import PAGE, case_colors, legend_below, matplotlib_agg, style

    _, plt = matplotlib_agg()
    n_t = flight.time.size
    if times is None:
        idx = np.unique([0, n_t // 2, n_t - 1])
    else:
        wanted = np.atleast_1d(np.asarray(times, dtype=float))
        idx = np.unique(np.abs(flight.time[None, :] - wanted[:, None]).argmin(axis=1))
    data = robot_animation_data(
        flight.robot,
        tail,
        trajectory,
        flight.time[idx],
        position=flight.position[idx],
        quaternion=flight.quaternion[idx],
        frames=max(idx.size, 2),
    )
    pick = np.arange(data.frame_time.size)
    with style():
        fig, (top, att) = plt.subplots(
            1, 2, figsize=(PAGE, 3.0), width_ratios=(1.0, 1.25), layout="constrained"
        )
        colors = case_colors(pick.size)
        for k, color in zip(pick, colors):
            x, y, _ = _edges(data.box[k])
            top.plot(x, y, color=color, lw=1.0)
            top.plot(data.tail[k, :, 0], data.tail[k, :, 1], color=color, lw=2.0)
            top.plot(*data.com[k, :2], "+", color=color, ms=5)
            tip = data.tail[k, -1, :2]
            top.annotate(
                f"{data.frame_time[k]:.2f} s",
                tip,
                textcoords="offset points",
                xytext=(3, 3),
                color=color,
                fontsize=8,
            )
        top.set_aspect("equal", adjustable="datalim")
        top.set_xlabel("world $x$ [m]")
        top.set_ylabel("world $y$ [m]")
        top.set_title("seen from above (body box, tail, centre of mass)")
        handles, labels = [], []
        for j, angle in enumerate(("roll", "pitch", "heading")):
            change = np.degrees(flight.attitude()[:, j] - flight.attitude()[0, j])
            (line,) = att.plot(flight.time, change, color=f"C{j + 1}", lw=1.4)
            handles.append(line)
            labels.append(f"{angle}, {label}")
            for i, (other_label, other) in enumerate((others or {}).items()):
                ang = other.attitude()[:, j]
                (dash,) = att.plot(
                    other.time,
                    np.degrees(ang - ang[0]),
                    color=f"C{j + 1}",
                    lw=1.0,
                    ls=("--", ":", "-.")[i % 3],
                )
                if j == 2:
                    handles.append(dash)
                    labels.append(f"{other_label} (all three)")
        att.set_xlabel("time $t$ [s]")
        att.set_ylabel("change from the start [deg]")
        att.set_title("robot attitude (z-y-x angles)")
        att.margins(x=0)
        legend_below(att, handles, labels, ncol=2)
        if name:
            fig.suptitle(name)
    return fig

"""Curvature trajectories: waypoints with rest-to-rest quintics, or any user function.

A trajectory gives, for every tail segment, the body-frame curvature components
``(beta, gamma)`` [1/m] and their first and second time derivatives
[1/(m s)], [1/(m s^2)] (``docs/conventions.md``, "Curvature" and "Trajectories").
Arrays are time-first and component-last: shape ``(n_t, n_seg, 2)`` with the last
axis ``(beta, gamma)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailload.model import pickling
from tailload.model.checks import check_finite, check_positive

__all__ = [
    "CurvatureState",
    "Trajectory",
    "WaypointTrajectory",
    "FunctionTrajectory",
    "quintic_blend",
]


class CurvatureState(NamedTuple):
    """Segment curvatures at a set of times, each of shape ``(n_t, n_seg, 2)``.

    Attributes
    ----------
    curvature : ndarray
        ``(beta, gamma)`` [1/m].
    rate : ndarray
        Their time derivative [1/(m s)].
    acceleration : ndarray
        Their second time derivative [1/(m s^2)].
    """

    curvature: NDArray[np.float64]
    rate: NDArray[np.float64]
    acceleration: NDArray[np.float64]


@runtime_checkable
class Trajectory(Protocol):
    """Anything that yields segment curvatures and their rates at given times."""

    @property
    def n_segments(self) -> int:
        """Number of tail segments the trajectory drives."""
        ...

    @property
    def duration(self) -> float:
        """Total duration [s] (the natural end of the default time grid)."""
        ...

    def evaluate(self, t: ArrayLike) -> CurvatureState:
        """Curvature state at times ``t`` [s], shape ``(n_t,)``."""
        ...


def quintic_blend(tau: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """Rest-to-rest quintic ``h = 10 tau^3 - 15 tau^4 + 6 tau^5`` and its derivatives.

    Parameters
    ----------
    tau : ndarray
        Normalised time in ``[0, 1]``.

    Returns
    -------
    h, dh, ddh : ndarray
        The blend and its first and second derivatives with respect to ``tau``.

    Notes
    -----
    ``docs/conventions.md``, "Trajectories" (the paper's "sixth-order polynomials": six
    coefficients, degree five); ``h(0) = 0``, ``h(1) = 1``, zero first and second
    derivatives at both ends.
    """
    tau2 = tau * tau
    h = tau2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
    dh = 30.0 * tau2 * (1.0 + tau * (-2.0 + tau))
    ddh = 60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau))
    return h, dh, ddh


def _rows(name: str, values: ArrayLike) -> NDArray[np.float64]:
    """A (n_seg, n_points) array of numbers, with errors naming the row."""
    if isinstance(values, (list, tuple)) and values and isinstance(values[0], (list, tuple)):
        lengths = [len(row) for row in values]
        for i, n in enumerate(lengths):
            if n != lengths[0]:
                raise ValueError(
                    f"{name}[{i}]: every segment needs the same number of waypoints "
                    f"({lengths[0]}), got {n}"
                )
    try:
        return np.atleast_2d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be numbers, one row per segment") from None


@dataclass(frozen=True, slots=True, kw_only=True)
class WaypointTrajectory:
    """Waypoints at span boundaries joined by rest-to-rest quintics.

    Parameters
    ----------
    durations : sequence of float
        Duration of every span [s], each > 0.
    waypoints : array_like
        Curvature ``(beta, gamma)`` [1/m] of every segment at every span boundary,
        shape ``(n_seg, n_spans + 1, 2)``.

    Notes
    -----
    Within span ``j`` each component moves as
    ``q_j + (q_{j+1} - q_j) h((t - t_j) / T_j)`` with :func:`quintic_blend`.
    Before ``t = 0`` and after the last span the tail rests at the end waypoints.

    Examples
    --------
    >>> import numpy as np
    >>> traj = WaypointTrajectory.from_beta(durations=[2.5, 2.5], beta=[[0.0, np.pi, 0.0]])
    >>> float(traj.evaluate([2.5]).curvature[0, 0, 0])
    3.141592653589793
    """

    __getstate__ = pickling.getstate
    __setstate__ = pickling.setstate

    durations: tuple[float, ...]
    waypoints: NDArray[np.float64]

    def __post_init__(self) -> None:
        durations = self.durations
        if type(durations) is not tuple or not all(type(d) is float for d in durations):
            durations = tuple(float(d) for d in np.atleast_1d(np.asarray(durations, float)))
        if len(durations) < 1:
            raise ValueError("durations: need at least one span")
        if not all(0.0 < d < math.inf for d in durations):  # then name the first bad one
            for i, d in enumerate(durations):
                check_positive(f"durations[{i}]", d)
        object.__setattr__(self, "durations", durations)
        wp = np.array(self.waypoints, dtype=float)
        if wp.ndim != 3 or wp.shape[2] != 2:
            raise ValueError(f"waypoints: must have shape (n_seg, n_spans + 1, 2), got {wp.shape}")
        if wp.shape[0] < 1:
            raise ValueError("waypoints: need at least one segment")
        if wp.shape[1] != len(durations) + 1:
            raise ValueError(
                f"waypoints: need one per span boundary ({len(durations) + 1} for "
                f"{len(durations)} spans), got {wp.shape[1]}"
            )
        check_finite("waypoints", wp)
        wp.setflags(write=False)
        object.__setattr__(self, "waypoints", wp)

    @classmethod
    def from_beta(
        cls,
        *,
        durations: Sequence[float],
        beta: ArrayLike,
        gamma: ArrayLike | None = None,
    ) -> WaypointTrajectory:
        """Waypoints from per-segment ``beta`` and ``gamma`` lists [1/m].

        Parameters
        ----------
        durations : sequence of float
            Span durations [s].
        beta : array_like
            Shape ``(n_seg, n_spans + 1)`` [1/m].
        gamma : array_like, optional
            Same shape [1/m]; zeros when omitted.
        """
        b = _rows("beta", beta)
        g = np.zeros_like(b) if gamma is None else _rows("gamma", gamma)
        if g.shape != b.shape:
            raise ValueError(f"gamma: must have the shape of beta {b.shape}, got {g.shape}")
        return cls(durations=tuple(durations), waypoints=np.stack([b, g], axis=-1))

    @classmethod
    def from_curvature_plane(
        cls,
        *,
        durations: Sequence[float],
        curvature: ArrayLike,
        plane: ArrayLike = 0.0,
    ) -> WaypointTrajectory:
        """Waypoints from bending magnitude ``k`` [1/m] and plane angle ``phi`` [rad].

        ``beta = k cos(phi)``, ``gamma = k sin(phi)`` (paper Eq. 6). ``plane`` is a
        scalar, one value per segment, or the full ``(n_seg, n_spans + 1)`` array.
        """
        k = _rows("curvature", curvature)
        phi = np.asarray(plane, dtype=float)
        if phi.ndim == 1 and phi.shape[0] == k.shape[0]:
            phi = phi[:, None]
        phi = np.broadcast_to(phi, k.shape)
        return cls.from_beta(durations=durations, beta=k * np.cos(phi), gamma=k * np.sin(phi))

    @property
    def n_segments(self) -> int:
        """Number of tail segments."""
        return len(self.waypoints)  # a three-dimensional array: its first axis

    @property
    def duration(self) -> float:
        """Total duration of all spans [s]."""
        return math.fsum(self.durations)

    @property
    def boundaries(self) -> NDArray[np.float64]:
        """Times of the span boundaries [s], shape ``(n_spans + 1,)``."""
        return np.concatenate([[0.0], np.cumsum(self.durations)])

    def evaluate(self, t: ArrayLike) -> CurvatureState:
        """Curvatures, rates and accelerations at times ``t`` [s].

        Returns
        -------
        CurvatureState
            Arrays of shape ``(n_t, n_seg, 2)``.
        """
        t_arr = np.atleast_1d(np.asarray(t, dtype=float))
        check_finite("t", t_arr)
        edges = self.boundaries
        dur = np.asarray(self.durations)
        span = np.clip(np.searchsorted(edges, t_arr, side="right") - 1, 0, len(dur) - 1)
        tau = np.clip((t_arr - edges[span]) / dur[span], 0.0, 1.0)
        h, dh, ddh = quintic_blend(tau)
        q0 = self.waypoints[:, span, :].transpose(1, 0, 2)  # (n_t, n_seg, 2)
        dq = (self.waypoints[:, span + 1, :] - self.waypoints[:, span, :]).transpose(1, 0, 2)
        # outside [0, total] the tail rests: rates vanish (tau is clipped, dh = ddh = 0 there)
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            inv_t = (1.0 / dur[span])[:, None, None]
            curvature = q0 + dq * h[:, None, None]
            rate = dq * dh[:, None, None] * inv_t
            acceleration = dq * ddh[:, None, None] * inv_t * inv_t
        finite = np.isfinite(rate) & np.isfinite(acceleration)
        if not np.all(finite):
            j = int(span[np.argwhere(~finite)[0, 0]])
            raise ValueError(
                f"durations[{j}]: span of {dur[j]:g} s is too short for its waypoint change: "
                "the curvature rate or acceleration overflows"
            )
        return CurvatureState(curvature, rate, acceleration)

    def max_curvature(self) -> NDArray[np.float64]:
        """Largest bending magnitude ``k`` [1/m] reached by each segment, shape ``(n_seg,)``.

        Exact: within a span ``(beta, gamma)`` moves along the straight line between
        its waypoints, so ``k`` peaks at a waypoint.
        """
        return np.hypot(self.waypoints[..., 0], self.waypoints[..., 1]).max(axis=1)


@dataclass(frozen=True, slots=True, kw_only=True)
class FunctionTrajectory:
    """A user trajectory given by a function of time.

    Parameters
    ----------
    function : callable
        ``function(t) -> (curvature, rate, acceleration)`` for ``t`` of shape
        ``(n_t,)`` [s], each returned array of shape ``(n_t, n_seg, 2)`` holding
        ``(beta, gamma)`` [1/m], their rate [1/(m s)] and acceleration [1/(m s^2)].
    n_segments : int
        Number of segments the function drives.
    duration : float
        Natural duration [s] of the motion (the end of the default time grid).

    Examples
    --------
    >>> import numpy as np
    >>> def wave(t):
    ...     c = np.stack([np.sin(t), 0 * t], -1)[:, None, :]
    ...     r = np.stack([np.cos(t), 0 * t], -1)[:, None, :]
    ...     return c, r, -c
    >>> traj = FunctionTrajectory(function=wave, n_segments=1, duration=2 * np.pi)
    >>> traj.evaluate([0.0]).rate.shape
    (1, 1, 2)
    """

    function: Callable[[NDArray[np.float64]], tuple[ArrayLike, ArrayLike, ArrayLike]]
    n_segments: int
    duration: float

    def __post_init__(self) -> None:
        if not callable(self.function):
            raise ValueError("function: must be callable")
        if not isinstance(self.n_segments, int) or self.n_segments < 1:
            raise ValueError(f"n_segments: must be an integer >= 1, got {self.n_segments!r}")
        check_positive("duration", self.duration)

    def evaluate(self, t: ArrayLike) -> CurvatureState:
        """Call the function and check the shapes and values it returns."""
        t_arr = np.atleast_1d(np.asarray(t, dtype=float))
        check_finite("t", t_arr)
        result = self.function(t_arr)
        if not isinstance(result, tuple) or len(result) != 3:
            raise ValueError("function: must return (curvature, rate, acceleration)")
        shape = (t_arr.shape[0], self.n_segments, 2)
        arrays = []
        for name, value in zip(("curvature", "rate", "acceleration"), result):
            arr = np.asarray(value, dtype=float)
            if arr.shape != shape:
                raise ValueError(f"function: {name} must have shape {shape}, got {arr.shape}")
            check_finite(f"function {name}", arr)
            arrays.append(arr)
        return CurvatureState(arrays[0], arrays[1], arrays[2])

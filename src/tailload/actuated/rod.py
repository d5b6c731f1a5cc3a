"""Forward Cosserat-rod model of the actuated tail: statics and dynamics by shooting.

The tail's core is an extensible, shearable Cosserat rod (``tailload.actuated.material``)
carrying rigid disks (``tailload.Body``) and driven by rods and cables
(``tailload.actuated.actuation``), with gravity along ``-x``, the base fixed (``p = 0``,
``R = I``, at rest) and the tip free.

Equations (all vectors in the base frame unless marked body frame ``^b``):

    p_s = R v                                      (v^b: shear/extension strain)
    R_s = R hat(u)                                 (u^b: curvature/twist)
    n_s = rhoA (p_tt + g x)                        (docs/conventions.md, "Loading")
    m_s = R (rhoJ w_t + w x rhoJ w) - p_s x n      (w^b: angular velocity)
    w_s = u_t - u x w                              (compatibility, Till et al. 2019)

``n`` and ``m`` are the *total* internal force and moment of a cross-section
(the load that the distal part applies to the proximal part, core and every
actuator crossing the section). Splitting them into the core's visco-elastic
load and the actuators' pulls is the tendon model of Rucker & Webster (IEEE T-RO
27(6), 2011): an actuator ``k`` with tension ``tau_k`` routed at ``r_k^b`` has the
unit tangent ``t_k = (v + u x r_k) / |v + u x r_k|`` (body frame) and

    R^T n = K_se (v - e3) + B_se v_t + sum_k tau_k t_k
    R^T m = K_bt u        + B_bt u_t + sum_k (r_k x tau_k t_k)

(the total-wrench form: the tendon's distributed and terminal loads of Rucker &
Webster's Eqs. 15-17 become internal, so ``n`` and ``m`` are continuous where an
actuator ends). The pair is solved for ``(v, u)`` by a fixed-point iteration on
the tangents (relaxed in shear and torsion, started from the previous evaluation
point's tendon loads: ``tailload.actuated.rod_kernels.strains``), and by Newton's
method where that does not converge in 30 iterations. A body at ``s_b`` makes ``n`` jump by ``m_b (p_tt + g x)`` and
``m`` by ``R (J_b w_t + w x J_b w)`` (the same jumps as ``tailload.model.loading``).

Time: the implicit BDF-alpha discretisation of Till, Aloi & Rucker (IJRR 38(6),
2019, Eq. 5), ``y_t = c0 y + y^h`` with ``y^h = c1 y(i-1) + c2 y(i-2) + d1
y_t(i-1)``, applied to ``p`` (giving ``p_t``), ``p_t`` (giving ``p_tt``), ``u``,
``v`` and ``w``. ``alpha = 0`` is BDF2, ``alpha = -0.5`` the trapezoidal rule
(no numerical dissipation). At every time step the boundary-value problem in
``s`` is solved by shooting: the unknown base wrench ``(n(0), m(0))`` (and, under
position control, the actuator tensions) are found by Newton's method such that
``n(L) = m(L) = 0`` (and every actuator has its prescribed length). The space
integrator is the fourth-order Runge-Kutta-Munthe-Kaas method (classical RK4 on
``p``, ``n``, ``m``, ``w``; RK4 in the Lie algebra of SO(3) for the rotation, every
rotation an exact exponential; :mod:`tailload.actuated.rod_kernels`) in steps of two
intervals, the node between them being the middle stage (one interval next to a
joint, density break, body or actuator end); the history variables live at the four
stages of every step (start, middle twice, end).
Statics is the same problem with ``c0 = 0`` and no history. A simulation refuses
``alpha < -0.49`` (:data:`TRAPEZOIDAL_REFUSED`). Short steps make plain shooting
ill-conditioned; the rod is then shot in segments (:meth:`RodModel.shooting_segments`),
and a step that Newton's method does not solve is reached from longer ones
(``tailload.actuated.rod_stepping.solve_step_by_continuation``).

Layout: :mod:`tailload.actuated.rod_grid` lays the nodes and the data of every
evaluation point, :mod:`tailload.actuated.rod_kernels` integrates one shot,
:mod:`tailload.actuated.rod_stepping` runs Newton's method and the time steps; this
module holds the model, its inputs' checks and its results.

Outputs follow ``tailload.base_loading``: the base wrench is what the tail exerts
on the robot, ``f = n(0)``, ``m = m(0)``, base frame.

The shots, Newton's method and the time steps are compiled with numba when it is
installed (cached on disk); without numba (or with ``TAILLOAD_NO_NUMBA=1``) the same
code runs as plain Python, far slower.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailload.actuated import rod_kernels, rod_stepping
from tailload.actuated.actuation import Actuation, Actuators, actuators
from tailload.actuated.material import Material
from tailload.actuated.rod_grid import build_grid
from tailload.actuated.rod_kernels import INTERIOR
from tailload.actuated.rod_stepping import OK, PAST
from tailload.actuated.time_scheme import (  # re-exported: the bounds live below numba
    ALPHA_MIN,
    TRAPEZOIDAL_REFUSED,
    time_grid,
    time_steps,
)
from tailload.actuated.time_scheme import MAX_STEPS as MAX_STEPS
from tailload.model.tail import Tail
from tailload.native import ahead

__all__ = [
    "ConvergenceError",
    "RodModel",
    "time_grid",
    "time_steps",
    "RodState",
    "StaticSolution",
    "DynamicSolution",
    "bdf_alpha_coefficients",
]

Array = NDArray[np.float64]

#: What to try when the shooting does not converge (named by the case-file keys).
CONVERGENCE_HINT = (
    "try a stiffer core (material.youngs_modulus), a smaller or larger "
    "simulation.time_step, more simulation.nodes, or simulation.alpha nearer -0.49 "
    "(less numerical damping) or 0 (more), and inputs within what the core can bend to"
)

#: Largest scaled tip residual accepted from the statics (and, dynamics, at a round-off floor).
STATIC_ACCEPT = 1e-6

#: Largest growth exponent ``lambda L`` of one shooting segment (``RodModel.shooting_segments``).
SEGMENT_GROWTH = 17.0


#: The compiled kernels the model calls, and the modules that define them.
_ROD_KERNELS = {
    "advance": rod_stepping,
    "record": rod_stepping,
    "actuator_base_wrench": rod_stepping,
    "shoot_residual": rod_kernels,
}


@functools.cache
def _kernel(name: str) -> Callable[..., Any]:
    """Kernel ``name`` of :data:`_ROD_KERNELS`: built ahead of time (``tailload compile``) or numba's."""
    module = _ROD_KERNELS[name]

    def jitted() -> Callable[..., Any]:
        rod_kernels.compile_kernels()  # numba's dispatchers replace the plain functions
        kernel: Callable[..., Any] = getattr(module, name)
        return kernel

    return ahead.function(f"{module.__name__}.{name}", jitted)


class ConvergenceError(RuntimeError):
    """The shooting method found no equilibrium (statics) or no step (dynamics).

    The message says where (``t`` [s], the scaled tip residual) and what to try.
    Raised instead of returning a state that does not satisfy the boundary conditions.
    """


# ---------------------------------------------------------------------------------------
# time discretisation
# ---------------------------------------------------------------------------------------
def bdf_alpha_coefficients(dt: float, alpha: float) -> tuple[float, float, float, float]:
    """BDF-alpha coefficients ``(c0, c1, c2, d1)`` (Till, Aloi & Rucker 2019, Eq. 5).

    ``y_t(i) = c0 y(i) + c1 y(i-1) + c2 y(i-2) + d1 y_t(i-1)``;
    ``c0 = (1.5 + alpha) / (dt (1 + alpha))``, ``c1 = -2 / dt``,
    ``c2 = (0.5 + alpha) / (dt (1 + alpha))``, ``d1 = alpha / (1 + alpha)``.
    """
    if not -0.5 <= alpha <= 0.0:
        raise ValueError(f"alpha: must satisfy -0.5 <= alpha <= 0, got {alpha}")
    if not dt > 0:
        raise ValueError(f"time_step: must be > 0, got {dt}")
    c0 = (1.5 + alpha) / (dt * (1.0 + alpha))
    c1 = -2.0 / dt
    c2 = (0.5 + alpha) / (dt * (1.0 + alpha))
    d1 = alpha / (1.0 + alpha)
    return c0, c1, c2, d1


# ---------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class RodState:
    """The rod at one instant (nodes ``s``, shape ``(n_nodes,)``).

    Attributes
    ----------
    s : ndarray, shape (n_nodes,)
        Arc length of the nodes in the reference (straight, unstrained) state [m].
    position : ndarray, shape (n_nodes, 3)
        Centre line [m], base frame.
    rotation : ndarray, shape (n_nodes, 3, 3)
        Cross-section frames (columns in the base frame).
    internal_force, internal_moment : ndarray, shape (n_nodes, 3)
        Total ``n`` [N], ``m`` [N m] on the proximal side of each node, base frame.
    angular_velocity : ndarray, shape (n_nodes, 3)
        Body-frame angular velocity ``w`` [rad/s].
    velocity : ndarray, shape (n_nodes, 3)
        ``p_t`` [m/s], base frame.
    curvature, strain : ndarray, shape (4 n_steps, 3)
        ``u`` [1/m] and ``v`` [-] (body frame) at the evaluation points: the four
        stages of every Runge-Kutta step (start, middle twice, end; :attr:`RodModel.point_s`).
    actuator_force : ndarray, shape (n_a,)
        Tensions [N].
    actuator_length : ndarray, shape (n_a,)
        Path length of each actuator from the base to its end [m].
    points : ndarray, shape (5, 4 n_steps, 3)
        ``(p, p_t, u, v, w)`` at the evaluation points (the history of a simulation
        started from this state).
    """

    s: Array
    position: Array
    rotation: Array
    internal_force: Array
    internal_moment: Array
    angular_velocity: Array
    velocity: Array
    curvature: Array
    strain: Array
    actuator_force: Array
    actuator_length: Array
    points: Array = field(repr=False)

    @property
    def base_force(self) -> Array:
        """Force the tail exerts on the robot, ``n(0)`` [N], shape (3,), base frame."""
        return self.internal_force[0]

    @property
    def base_moment(self) -> Array:
        """Moment the tail exerts on the robot about the base point, ``m(0)`` [N m], shape (3,)."""
        return self.internal_moment[0]


@dataclass(frozen=True, slots=True, kw_only=True)
class StaticSolution:
    """A static equilibrium: the state, the tip residual and the solver's report."""

    state: RodState
    residual: float
    iterations: int


@dataclass(frozen=True, slots=True, kw_only=True)
class DynamicSolution:
    """A forward simulation; arrays time first.

    Attributes
    ----------
    time : ndarray, shape (n_t,)
        Times [s].
    s : ndarray, shape (n_nodes,)
        Node arc lengths [m].
    base_force, base_moment : ndarray, shape (n_t, 3)
        Wrench the tail exerts on the robot [N], [N m], base frame.
    position, velocity : ndarray, shape (n_t, n_nodes, 3)
        Centre line [m] and its velocity [m/s], base frame.
    rotation : ndarray, shape (n_t, n_nodes, 3, 3)
        Cross-section frames.
    angular_velocity : ndarray, shape (n_t, n_nodes, 3)
        Body-frame angular velocity [rad/s].
    internal_force, internal_moment : ndarray, shape (n_t, n_nodes, 3)
        Total internal loads [N], [N m], base frame.
    curvature, strain, point_velocity, point_angular_velocity : ndarray, shape (n_t, 4 n_steps, 3)
        At the evaluation points (:attr:`RodModel.point_s`, quadrature weights
        :attr:`RodModel.point_weight`): ``u`` [1/m], ``v`` [-] (body frame), ``p_t``
        [m/s] (base frame) and ``w`` [rad/s] (body frame), for energies.
    actuator_force, actuator_displacement : ndarray, shape (n_t, n_a)
        Tensions [N] and displacements at the servo [m]: reference length minus path
        length, plus the stretch ``tau / k`` of a compliant actuator.
    iterations : ndarray of int, shape (n_t,)
        Residual evaluations (kernel calls) spent on each step; at step 0 those of the
        initial statics when the step loop solved it (0 when it was given, or solved by
        :meth:`RodModel.statics` after the loop's attempt failed).
    base_force_gravity, base_moment_gravity : ndarray, shape (n_t, 3)
        Gravitational part of the base wrench [N], [N m], base frame: the weight of
        the current shape (core and bodies, the rod's own mass discretisation;
        :meth:`RodModel.weight`). The inertial part is the total minus this.
    internal_force_gravity, internal_moment_gravity : ndarray, shape (n_t, n_nodes, 3)
        The same for the internal loads: the weight of the part distal to each node.
    """

    time: Array
    s: Array
    base_force: Array
    base_moment: Array
    position: Array
    velocity: Array
    rotation: Array
    angular_velocity: Array
    internal_force: Array
    internal_moment: Array
    curvature: Array
    strain: Array
    point_velocity: Array
    point_angular_velocity: Array
    actuator_force: Array
    actuator_displacement: Array
    iterations: NDArray[np.int64]
    base_force_gravity: Array
    base_moment_gravity: Array
    internal_force_gravity: Array
    internal_moment_gravity: Array

    @property
    def tip_position(self) -> Array:
        """Tip path [m], shape (n_t, 3), base frame."""
        return self.position[:, -1]

    @property
    def base_force_inertia(self) -> Array:
        """Inertial part of the base force, total minus gravity [N], shape (n_t, 3)."""
        return self.base_force - self.base_force_gravity

    @property
    def base_moment_inertia(self) -> Array:
        """Inertial part of the base moment, total minus gravity [N m], shape (n_t, 3)."""
        return self.base_moment - self.base_moment_gravity

    @property
    def internal_force_inertia(self) -> Array:
        """Inertial part of the internal force [N], shape (n_t, n_nodes, 3)."""
        return self.internal_force - self.internal_force_gravity

    @property
    def internal_moment_inertia(self) -> Array:
        """Inertial part of the internal moment [N m], shape (n_t, n_nodes, 3)."""
        return self.internal_moment - self.internal_moment_gravity


# ---------------------------------------------------------------------------------------
# the model: setup
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class RodModel:
    """The actuated tail as a Cosserat rod, discretised on ``nodes`` nodes.

    Parameters
    ----------
    tail : Tail
        Segments (mass distribution), outer radius (rotary inertia), gravity, bodies.
    material : Material
        The elastic core.
    actuation : Actuation, optional
        Rods and cables; none when omitted (a passive rod).
    nodes : int
        Uniform grid size, >= 3; joints, density breaks and bodies are added as nodes.
        Default 51.

    Examples
    --------
    >>> from tailload import Tail
    >>> from tailload.actuated.material import Material
    >>> tail = Tail.uniform(length=0.5, mass=2.25, segments=2)
    >>> rod = RodModel(tail=tail, material=Material(youngs_modulus=200e9, core_radius=0.0025))
    >>> sol = rod.statics()
    >>> round(float(sol.state.base_force[0]), 4)  # the weight, -M g
    -22.0725
    """

    tail: Tail
    material: Material
    actuation: Actuation | None = None
    nodes: int = 51
    _grid: dict[str, Array] = field(init=False, repr=False, compare=False)
    _acts: Actuators | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.tail, Tail):
            raise ValueError(f"tail: must be a Tail, got {type(self.tail).__name__}")
        if not isinstance(self.material, Material):
            raise ValueError(f"material: must be a Material, got {type(self.material).__name__}")
        if isinstance(self.nodes, bool) or not isinstance(self.nodes, int) or self.nodes < 3:
            raise ValueError(f"nodes: must be an integer >= 3, got {self.nodes!r}")
        acts = None
        if self.actuation is not None:
            acts = actuators(self.tail, self.actuation)
            for i, layout in enumerate(self.actuation.segments):
                if not layout.radius > self.material.core_radius:
                    raise ValueError(
                        f"actuation.segments[{i}].radius: must exceed material.core_radius "
                        f"({self.material.core_radius:g} m), got {layout.radius:g} m"
                    )
        object.__setattr__(self, "_acts", acts)
        object.__setattr__(self, "_grid", build_grid(self.tail, self.material, acts, self.nodes))

    # -- properties ---------------------------------------------------------------------
    @property
    def s(self) -> Array:
        """Node arc lengths [m], shape (n_nodes,)."""
        return self._grid["s"]

    @property
    def point_s(self) -> Array:
        """Arc lengths of the evaluation points [m], shape (4 n_steps,).

        The stages of every Runge-Kutta step: start, middle twice, end (a step spans
        two intervals, or one next to a joint, density break, body or actuator end).
        """
        return self._grid["point_s"]

    @property
    def point_weight(self) -> Array:
        """Quadrature weights of the evaluation points [m], shape (4 n_steps,): ``H (1, 2, 2, 1) / 6``."""
        return self._grid["point_weight"]

    @property
    def actuator_set(self) -> Actuators | None:
        """The flattened actuators (None for a passive rod)."""
        return self._acts

    @property
    def n_actuators(self) -> int:
        """Number of actuators."""
        return 0 if self._acts is None else self._acts.count

    def _force_scale(self) -> float:
        tail = self.tail
        return tail.mass * max(tail.gravity, 1.0) + self.material.bending_stiffness / tail.length**2

    # -- what the kernels take ----------------------------------------------------------
    def _kernel_grid(self) -> tuple[Array, ...]:
        g = self._grid
        keys = ("step_h", "rho_a", "rho_j", "kse", "kbt", "bse", "bbt", "active", "rpos")
        return tuple(g[k] for k in keys) + (g["mass_n"], g["inertia_n"], g["step_node"])

    def _work(self) -> tuple[Array, ...]:
        """What one shot writes: node p, R, n, m, w; evaluation points; lengths; tip wrench."""
        n_nodes = self.s.size
        return (
            np.zeros((n_nodes, 3)),
            np.zeros((n_nodes, 3, 3)),
            np.zeros((n_nodes, 3)),
            np.zeros((n_nodes, 3)),
            np.zeros((n_nodes, 3)),
            np.zeros((5, self.point_s.size, 3)),
            np.zeros(self.n_actuators),
            np.zeros(6),
        )

    def _solver_data(self) -> tuple[NDArray[np.bool_], Array, Array, Array, Array]:
        """``cable`` (bool), ``ends`` [m], ``k_len`` (scaled tension per length [1/m]),
        ``scales`` (force [N], length [m]) and ``scale_x`` of the shooting unknowns."""
        f_scale = self._force_scale()
        length = self.tail.length
        n_a = self.n_actuators
        scale_x = np.concatenate(
            [np.full(3, f_scale), np.full(3, f_scale * length), np.full(n_a, f_scale)]
        )
        if self._acts is None:
            return np.zeros(0, bool), np.zeros(0), np.zeros(0), np.array([f_scale, length]), scale_x
        # tension per unit pulled length of a bending tendon: EI / (r^2 L)
        r2 = np.sum(self._acts.position**2, axis=1)
        k_len = self.material.bending_stiffness / (r2 * length) / f_scale
        cable = np.ascontiguousarray(self._acts.cable, dtype=np.bool_)
        ends = np.ascontiguousarray(self._acts.end, dtype=float)
        return cable, ends, k_len, np.array([f_scale, length]), scale_x

    def _compliance(self) -> Array:
        """Axial compliance of every actuator [m/N], shape (n_a,) (0: rigid)."""
        if self._acts is None:
            return np.zeros(0)
        return np.ascontiguousarray(self._acts.compliance, dtype=float)

    def _residual_fn(
        self,
        control: str,
        target: Array,
        c0: float,
        hist_e: Array,
        hist_n: Array,
        work: tuple[Array, ...],
        taut: NDArray[np.bool_] | None = None,
    ) -> Callable[[Array], Array]:
        """Scaled residual of the shooting unknowns ``x`` (base wrench [, tensions]).

        Under position control every rod and every ``taut`` cable must have its
        prescribed length; a slack cable has zero tension instead.
        """
        cable, ends, k_len, scales, scale_x = self._solver_data()
        hold = ~cable if taut is None else (~cable | taut)
        compliance = self._compliance()
        target = np.ascontiguousarray(target, dtype=float)
        grid = self._kernel_grid()
        g = float(self.tail.gravity)
        starts = np.array([0, self._grid["step_h"].size], dtype=np.int64)
        ref_rot = np.eye(3)[None]

        kernel: list[Callable[..., Any]] = []

        def residual(xs: Array) -> Array:
            out = np.empty(xs.size)
            x = np.array(xs, dtype=float)  # a new writable C array: the same types every call
            args = (
                x, target, target, hold, k_len, ends, compliance, scales, c0, g, hist_e, hist_n,
                grid, work, out, starts, ref_rot,
            )  # fmt: skip
            if not kernel:  # the kernel for these argument types, looked up once
                kernel.append(ahead.resolve(_kernel("shoot_residual"), args))
            kernel[0](*args)
            return out

        residual.scale = scale_x  # type: ignore[attr-defined]
        return residual

    # -- statics ------------------------------------------------------------------------
    def statics(
        self,
        *,
        forces: ArrayLike | None = None,
        displacements: ArrayLike | None = None,
        guess: Array | None = None,
        tol: float = 1e-12,
    ) -> StaticSolution:
        """Static equilibrium under actuator forces or displacements (or neither).

        Parameters
        ----------
        forces : array_like, shape (n_a,), optional
            Actuator tensions [N] (force control).
        displacements : array_like, shape (n_a,), optional
            Actuator displacements at the servos [m] (position control: the tensions
            are solved for; cables may go slack; a compliant actuator's path is
            shorter than the servo's pull by its stretch ``tau / k``).
        guess : ndarray, optional
            Initial base wrench ``(n(0), m(0))`` [N, N m] (and tensions [N]).
        tol : float
            Tolerance on the scaled tip residual.

        Returns
        -------
        StaticSolution

        Raises
        ------
        ConvergenceError
            When no equilibrium is found (scaled residual above 1e-6).
        """
        from scipy.optimize import root

        control, target = self._inputs(forces, displacements)
        work = self._work()
        hist_e = np.zeros((5, self.point_s.size, 3))
        hist_n = np.zeros((3, self.s.size, 3))
        x0 = self._static_guess(control, target) if guess is None else np.asarray(guess, float)
        taut = None
        if control == "position":
            taut = x0[6:] > 0.0
        x_start = x0.copy()
        nfev = 0
        for _ in range(2 * self.n_actuators + 2):  # active set of the cables
            fun = self._residual_fn(control, target, 0.0, hist_e, hist_n, work, taut)
            scale = fun.scale[: x0.size]  # type: ignore[attr-defined]
            starts = [x0 / scale]
            if control == "position" and taut is not None:
                # fallback: the straight pose's guess with the taut cables pulling
                alt = x_start.copy()
                alt[6:][taut] = np.maximum(alt[6:][taut], self._force_scale())
                starts.append(alt / scale)
            best = None
            for xs0 in starts:
                sol = root(fun, xs0, method="hybr", tol=tol * 1e-2, options={"xtol": 1e-14})
                if not np.all(np.abs(fun(sol.x)) < max(tol, 1e-10)):
                    sol = root(fun, sol.x, method="lm", options={"xtol": 1e-15, "ftol": 1e-15})
                nfev += int(sol.nfev)
                norm = float(np.max(np.abs(fun(sol.x))))
                if best is None or norm < best[0]:
                    best = (norm, sol.x)
                if norm <= max(tol, STATIC_ACCEPT):
                    break
            assert best is not None
            res = fun(best[1])  # leaves the chosen state in the work arrays
            x0 = best[1] * scale
            if control != "position":
                break
            new_taut = self._taut(x0[6:], target, work[6], taut)
            if taut is not None and np.array_equal(new_taut, taut):
                break
            taut = new_taut
        x = x0
        tau = x[6:] if control == "position" else target
        residual = float(np.max(np.abs(res)))
        if not residual <= max(tol, STATIC_ACCEPT):  # also catches NaN
            raise ConvergenceError(
                f"rod: statics did not converge at t = 0 s (the initial equilibrium; scaled "
                f"tip residual {residual:.3g}); {CONVERGENCE_HINT}"
            )
        state = self._state(work, tau)
        return StaticSolution(state=state, residual=residual, iterations=nfev)

    def _taut(
        self, tau: Array, target: Array, lengths: Array, taut: NDArray[np.bool_] | None
    ) -> NDArray[np.bool_]:
        """Cables that must hold their length: pulling (tau > 0) or too short to be slack."""
        assert self._acts is not None
        gap = (self._acts.end - target) - lengths
        scale = 1e-12 * self.tail.length
        old = np.zeros(self.n_actuators, dtype=bool) if taut is None else taut
        return np.where(old, tau > 0.0, gap < -scale)

    def _inputs(
        self, forces: ArrayLike | None, displacements: ArrayLike | None
    ) -> tuple[str, Array]:
        n_a = self.n_actuators
        if forces is not None and displacements is not None:
            raise ValueError("forces: give forces or displacements, not both")
        if displacements is not None:
            d = np.asarray(displacements, dtype=float)
            if d.shape != (n_a,) or n_a == 0:
                raise ValueError(f"displacements: need shape ({n_a},), got {d.shape}")
            return "position", d
        f = np.zeros(n_a) if forces is None else np.asarray(forces, dtype=float)
        if f.shape != (n_a,):
            raise ValueError(f"forces: need shape ({n_a},), got {f.shape}")
        if self._acts is not None and np.any(f[self._acts.cable] < 0):
            raise ValueError("forces: cables cannot push (tension must be >= 0)")
        return "force", f

    def _static_guess(self, control: str, target: Array) -> Array:
        """Base wrench of the straight, weighted tail (and tensions from the pose)."""
        tail = self.tail
        w = tail.mass * tail.gravity
        s = self._grid["s"]
        x = np.zeros(6 + (self.n_actuators if control == "position" else 0))
        x[0] = -w
        x[4] = -tail.gravity * float(np.sum(self._grid["mass_node_total"] * s))
        if control == "position" and self._acts is not None:
            # constant-curvature estimate: tau ~ EI delta / (r^2 L_k), projected
            r2 = np.sum(self._acts.position**2, axis=1)
            x[6:] = self.material.bending_stiffness * target / (r2 * self._acts.end)
            comp = self._acts.compliance
            if np.any(comp > 0.0):  # the core's bending and the actuator in series
                bend = r2 * self._acts.end / self.material.bending_stiffness
                x[6:] = target / (bend + comp)
            x[6:][self._acts.cable] = np.maximum(x[6:][self._acts.cable], 0.0)
        return x

    def _state(self, work: tuple[Array, ...], tau: Array) -> RodState:
        """The static state left in the work arrays (at rest)."""
        p, r, n, m, w, e, lengths, _ = work
        return RodState(
            s=self.s.copy(),
            position=p.copy(),
            rotation=r.copy(),
            internal_force=n.copy(),
            internal_moment=m.copy(),
            angular_velocity=w.copy(),
            velocity=np.zeros_like(p),
            curvature=e[2].copy(),
            strain=e[3].copy(),
            actuator_force=np.array(tau, dtype=float),
            actuator_length=lengths.copy(),
            points=e.copy(),
        )

    # -- dynamics -----------------------------------------------------------------------
    def simulate(
        self,
        *,
        duration: float,
        time_step: float = 0.005,
        alpha: float = -0.2,
        forces: Callable[[float], ArrayLike] | None = None,
        displacements: Callable[[float], ArrayLike] | None = None,
        initial: StaticSolution | None = None,
        tol: float = 1e-9,
        max_iterations: int = 30,
        progress: Callable[[int, int], None] | None = None,
    ) -> DynamicSolution:
        """Integrate the motion from static rest under actuator inputs over time.

        Parameters
        ----------
        duration : float
            Simulated time [s], > 0, a whole number of time steps (within 1e-9
            relative; :func:`time_grid`).
        time_step : float
            Time step [s], ``0 < time_step <= duration``, at most 10,000,000 steps.
        alpha : float
            BDF-alpha parameter, ``-0.49 <= alpha <= 0`` (:data:`ALPHA_MIN`; the
            trapezoidal rule, -0.5, is refused: :data:`TRAPEZOIDAL_REFUSED`).
        forces : callable, optional
            ``forces(t) -> (n_a,)`` tensions [N] (force control).
        displacements : callable, optional
            ``displacements(t) -> (n_a,)`` [m] (position control).
        initial : StaticSolution, optional
            Starting equilibrium; default: the statics of the inputs at ``t = 0``, solved
            as step 0 of the compiled step loop (:meth:`statics` if that fails).
        tol : float
            Tolerance on the scaled residual of every step.
        max_iterations : int
            Newton iterations per step before giving up (:class:`ConvergenceError`).
        progress : callable, optional
            Called as ``progress(step, steps)`` (every few hundred steps and at the end).

        Returns
        -------
        DynamicSolution
            Every step from ``t = 0`` (the initial equilibrium) to the end.

        Raises
        ------
        ValueError
            A time step that does not fit ``duration`` (:func:`time_grid`), or
            ``alpha < -0.49``.
        ConvergenceError
            When the shooting finds no solution of a step (or of the initial statics).
        """
        times = time_grid(duration, time_step)
        bdf_alpha_coefficients(time_step, alpha)  # checks alpha and the step
        if alpha < ALPHA_MIN:
            raise ValueError(TRAPEZOIDAL_REFUSED.format(alpha=alpha))
        control, target_at = self._drive(forces, displacements)
        steps = times.size - 1
        starts = self.shooting_segments(time_step, alpha)
        n_interior = starts.size - 2
        cable, ends, k_len, scales, scale_x = self._solver_data()
        if control != "position":
            scale_x = scale_x[:6]
        n_static = scale_x.size
        f_scale, length = scales
        interior = np.repeat([length, 1.0, f_scale, f_scale * length, 1.0], 3)
        scale_x = np.concatenate([scale_x, np.tile(interior, n_interior)])
        ref_rot = np.tile(np.eye(3), (starts.size - 1, 1, 1))
        solver = (
            float(tol),
            int(max_iterations),
            1e-6,
            cable,
            ends,
            k_len,
            scales,
            scale_x,
            starts,
            ref_rot,
            self._compliance(),
        )
        results = self._results(steps)
        iters = np.zeros(steps + 1, dtype=np.int64)
        target0 = target_at(0.0)
        if initial is None:  # the statics as step 0 of the compiled loop
            if control == "position":  # the inputs' checks of the statics
                self._inputs(None, target0)
            else:
                self._inputs(target0, None)
            n_x = scale_x.size
            work, memory = self._work(), self._blank_memory(n_x)
            start = self._static_guess(control, target0) / scale_x[:n_static]
            first_step = 0
        else:
            work, memory = self._start(initial.state, control, target0, n_interior)
            self._record_initial(initial, work, ends, results)
            start, first_step = np.zeros(n_static), 1
        grid = self._kernel_grid()
        # a progress bar is updated between calls of the step loop; without one, calls of
        # up to 50,000 steps (the inputs of a call are gathered first)
        chunk = max(1, min(500, steps // 20)) if progress is not None else 50_000
        first = first_step
        while first <= steps:
            last = min(first + chunk, steps + 1)
            targets = np.array([target_at(t) for t in times[first:last]], dtype=float)
            status, step, norm = _kernel("advance")(
                first,
                last,
                targets.reshape(last - first, self.n_actuators),
                control == "position",
                float(time_step),
                float(alpha),
                solver,
                float(self.tail.gravity),
                grid,
                work,
                memory,
                results,
                iters,
                start,
            )
            if status != OK and step == 0:  # the statics by the more robust solver
                if control == "position":
                    initial = self.statics(displacements=target0)
                else:
                    initial = self.statics(forces=target0)
                work, memory = self._start(initial.state, control, target0, n_interior)
                self._record_initial(initial, work, ends, results)
                first = 1
                continue
            if status != OK:
                raise ConvergenceError(
                    f"rod: shooting did not converge at t = {times[step]:g} s (scaled tip "
                    f"residual {norm:.3g} after {max_iterations} Newton iterations); "
                    f"{CONVERGENCE_HINT}"
                )
            if progress is not None:
                progress(last - 1, steps)
            first = last
        return self._solution(times, results, iters)

    def _drive(
        self,
        forces: Callable[[float], ArrayLike] | None,
        displacements: Callable[[float], ArrayLike] | None,
    ) -> tuple[str, Callable[[float], Array]]:
        """The control mode and the inputs as a function of time, shape (n_a,)."""
        if forces is not None and displacements is not None:
            raise ValueError("forces: give forces or displacements, not both")
        n_a = self.n_actuators
        if displacements is not None:
            return "position", lambda t: np.asarray(displacements(t), dtype=float).reshape(n_a)
        if forces is None:
            return "force", lambda t: np.zeros(n_a)
        return "force", lambda t: np.asarray(forces(t), dtype=float).reshape(n_a)

    def shooting_segments(self, time_step: float, alpha: float) -> NDArray[np.int64]:
        """The shooting segments of a time step, (n_seg + 1,): their first Runge-Kutta steps
        (``_grid["step_node"]`` gives the nodes) and the number of steps.

        A time step ``dt`` makes the bending solutions along the rod grow like
        ``exp(lambda s)`` with ``lambda = (rhoA c0^2 / EI)^(1/4)`` (the beam equation
        ``EI d4p/ds4 = -rhoA c0^2 p``, ``c0 = (1.5 + alpha) / (dt (1 + alpha))``): plain
        shooting is ill-conditioned by about ``exp(lambda L)``. The rod is split into
        as many equal segments as keep every one's growth ``lambda L / n_seg`` within
        :data:`SEGMENT_GROWTH` (multiple shooting: each segment's start is an unknown,
        matched to the end of the one before).
        """
        c0 = (1.5 + alpha) / (time_step * (1.0 + alpha))
        g = self._grid
        ei = float(np.min(g["kbt"][:, :2]))
        lam = (float(np.max(g["rho_a"])) * c0**2 / ei) ** 0.25
        n_steps = g["step_h"].size
        n_seg = int(min(max(1, math.ceil(lam * self.tail.length / SEGMENT_GROWTH)), n_steps))
        return np.round(np.linspace(0, n_steps, n_seg + 1)).astype(np.int64)

    def _start(
        self, st0: RodState, control: str, target0: Array, n_interior: int
    ) -> tuple[tuple[Array, ...], tuple[NDArray[np.generic], ...]]:
        """Work arrays holding the initial state and the memory of the steps (at rest)."""
        n_nodes, n_e = self.s.size, self.point_s.size
        if st0.points.shape != (5, n_e, 3) or st0.position.shape != (n_nodes, 3):
            raise ValueError("initial: must be a state of a rod with the same grid")
        work = self._work()
        work[0][...] = st0.position
        work[1][...] = st0.rotation
        work[2][...] = st0.internal_force
        work[3][...] = st0.internal_moment
        work[6][...] = st0.actuator_length
        y_e = st0.points.copy()  # (p, p_t, u, v, w) at the evaluation points, at rest
        y_e[1] = 0.0
        y_e[4] = 0.0
        work[5][...] = y_e
        y_n = np.stack([st0.position, np.zeros((n_nodes, 3)), np.zeros((n_nodes, 3))])
        n_a = self.n_actuators
        tau0 = np.ascontiguousarray(st0.actuator_force, dtype=float)
        base = np.concatenate([st0.base_force, st0.base_moment])
        wrench = np.empty(6)
        _kernel("actuator_base_wrench")(tau0, y_e[2, 0], y_e[3, 0], self._grid["rpos"], wrench)
        taut = np.zeros(n_a, dtype=np.bool_)
        if control == "position" and self._acts is not None:
            gap0 = (self._acts.end - target0) - st0.actuator_length
            taut = (st0.actuator_force > 0.0) | (gap0 < -1e-12 * self.tail.length)
        n_x = 6 + (n_a if control == "position" else 0) + INTERIOR * n_interior
        memory = (
            y_e,
            y_e.copy(),
            np.zeros_like(y_e),
            y_n,
            y_n.copy(),
            np.zeros_like(y_n),
            np.zeros_like(y_e),
            np.zeros_like(y_n),
            np.tile(base - wrench, (PAST, 1)),  # past core wrenches, newest first
            np.tile(tau0, (PAST, 1)),  # past tensions
            np.ascontiguousarray(taut, dtype=np.bool_),
            np.zeros((n_x, n_x)),  # the Jacobian
            np.zeros(1, dtype=np.bool_),  # whether it is set
        )
        return work, memory

    def _record_initial(
        self,
        initial: StaticSolution,
        work: tuple[Array, ...],
        ends: Array,
        results: tuple[Array, ...],
    ) -> None:
        """Store a given starting equilibrium as step 0 of ``results``."""
        n_nodes = self.s.size
        _kernel("record")(
            0, work, np.zeros((3, n_nodes, 3)), 0.0, initial.state.actuator_force, ends, results
        )
        results[8][0] = 0.0  # point velocity at rest

    def _blank_memory(self, n_x: int) -> tuple[NDArray[np.generic], ...]:
        """The memory of the steps (see ``rod_stepping.advance``), zeroed: step 0 fills it."""
        n_nodes, n_e, n_a = self.s.size, self.point_s.size, self.n_actuators
        e, nd = (5, n_e, 3), (3, n_nodes, 3)
        return (
            np.zeros(e), np.zeros(e), np.zeros(e), np.zeros(nd), np.zeros(nd), np.zeros(nd),
            np.zeros(e), np.zeros(nd), np.zeros((PAST, 6)), np.zeros((PAST, n_a)),
            np.zeros(n_a, dtype=np.bool_), np.zeros((n_x, n_x)), np.zeros(1, dtype=np.bool_),
        )  # fmt: skip

    def _results(self, steps: int) -> tuple[Array, ...]:
        """Zeroed result arrays, in the order of :data:`_RESULTS`, time first."""
        n_nodes, n_e, n_a = self.s.size, self.point_s.size, self.n_actuators
        shapes = {
            "position": (n_nodes, 3),
            "velocity": (n_nodes, 3),
            "rotation": (n_nodes, 3, 3),
            "angular_velocity": (n_nodes, 3),
            "internal_force": (n_nodes, 3),
            "internal_moment": (n_nodes, 3),
            "curvature": (n_e, 3),
            "strain": (n_e, 3),
            "point_velocity": (n_e, 3),
            "point_angular_velocity": (n_e, 3),
            "actuator_force": (n_a,),
            "actuator_displacement": (n_a,),
        }
        return tuple(np.zeros((steps + 1,) + shapes[k]) for k in _RESULTS)

    def _solution(
        self, times: Array, results: tuple[Array, ...], iters: NDArray[np.int64]
    ) -> DynamicSolution:
        out = dict(zip(_RESULTS, results, strict=True))
        comp = self._compliance()
        if np.any(comp > 0.0):  # at the servo: the path's displacement plus the stretch
            out["actuator_displacement"] = (
                out["actuator_displacement"] + out["actuator_force"] * comp[None, :]
            )
        f_grv, m_grv = self.weight(out["position"])
        return DynamicSolution(
            time=times,
            s=self.s.copy(),
            base_force=out["internal_force"][:, 0].copy(),
            base_moment=out["internal_moment"][:, 0].copy(),
            iterations=iters,
            base_force_gravity=f_grv[:, 0].copy(),
            base_moment_gravity=m_grv[:, 0].copy(),
            internal_force_gravity=f_grv,
            internal_moment_gravity=m_grv,
            **out,
        )

    def weight(self, position: ArrayLike) -> tuple[Array, Array]:
        """Gravitational loads of shapes: the weight of the part distal to every node.

        The rod's own mass discretisation: the core's density at the stages of every
        interval, lumped at its two nodes so that the interval's mass is Simpson's
        rule (what the shooting integrates, so a static internal force is exactly the
        weight of the distal part) and, for a linear density, its first moment is
        exact (``tailload.actuated.rod_grid.left_share``); the bodies at their nodes.
        On the proximal side of node ``k`` (as the internal loads), the distal part is
        interval ``k`` (its share lumped at node ``k``), every later node's lumped
        mass and the body at ``k``; its weight ``-dm g x`` acts at the node positions.

        Parameters
        ----------
        position : array_like, shape (n_t, n_nodes, 3)
            Node positions [m], base frame (e.g. ``DynamicSolution.position``).

        Returns
        -------
        force, moment : ndarray, shape (n_t, n_nodes, 3)
            Force [N] and moment about each node [N m] that the weight of the distal
            part applies on the proximal part, base frame; ``[:, 0]`` is the
            gravitational part of the base wrench the tail exerts on the robot.
        """
        g = self._grid
        p = np.asarray(position, dtype=float)
        n_nodes = g["s"].size
        if p.ndim != 3 or p.shape[1:] != (n_nodes, 3):
            raise ValueError(f"position: need shape (n_t, {n_nodes}, 3), got {p.shape}")
        lumped = g["mass_node_total"]  # (n_nodes,) kg
        # mass strictly distal of node k (nodes k+1 ...) and its first moment
        later = np.concatenate([np.cumsum(lumped[::-1])[::-1][1:], [0.0]])
        wp = lumped[None, :, None] * p
        later_p = np.concatenate(
            [np.cumsum(wp[:, ::-1], axis=1)[:, ::-1][:, 1:], np.zeros((p.shape[0], 1, 3))], axis=1
        )
        # at node k itself: interval k's share lumped there and the body (no arm)
        own = g["mass_n"].copy()
        own[:-1] += g["mass_node_left"]
        gravity = self.tail.gravity
        force = np.zeros(p.shape)
        force[..., 0] = -gravity * (own + later)[None, :]
        # sum_j (p_j - p_k) x (-w_j g e_x), e_x = (1, 0, 0): c x e_x = (0, c_z, -c_y)
        arm = later_p - later[None, :, None] * p
        moment = np.zeros(p.shape)
        moment[..., 1] = -gravity * arm[..., 2]
        moment[..., 2] = gravity * arm[..., 1]
        return force, moment

    # -- energies (for checks) ------------------------------------------------------------
    def energies(self, sol: DynamicSolution) -> dict[str, Array]:
        """Kinetic, elastic and gravitational energy of a simulation [J], each shape (n_t,).

        Sums over the evaluation points with the Runge-Kutta weights
        (:attr:`point_weight`, Simpson's rule on every step); bodies' kinetic
        energy from the node velocities. The elastic energy is the core's,
        ``1/2 (u K_bt u + (v - e3) K_se (v - e3))``.
        """
        g = self._grid
        wq = g["point_weight"]
        v_rel = sol.strain - np.array([0.0, 0.0, 1.0])
        elastic = 0.5 * np.einsum(
            "e,tec->t", wq, sol.curvature**2 * g["kbt"][None] + v_rel**2 * g["kse"][None]
        )
        kinetic = 0.5 * np.einsum("e,tec->t", wq * g["rho_a"], sol.point_velocity**2)
        kinetic += 0.5 * np.einsum("e,tec->t", wq, sol.point_angular_velocity**2 * g["rho_j"][None])
        kinetic += 0.5 * np.einsum("j,tjc->t", g["mass_n"], sol.velocity**2)
        kinetic += 0.5 * np.einsum("jc,tjc->t", g["inertia_n"], sol.angular_velocity**2)
        gx = self.tail.gravity * g["mass_node_total"]
        gravity = np.einsum("j,tj->t", gx, sol.position[..., 0])
        return {"kinetic": kinetic, "elastic": elastic, "gravity": gravity}


#: Names of the result arrays of a simulation, in the kernels' order.
_RESULTS = (
    "position",
    "velocity",
    "rotation",
    "angular_velocity",
    "internal_force",
    "internal_moment",
    "curvature",
    "strain",
    "point_velocity",
    "point_angular_velocity",
    "actuator_force",
    "actuator_displacement",
)

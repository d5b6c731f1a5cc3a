"""The forward rod model's discretisation: nodes, evaluation points and their data.

:func:`build_grid` lays the nodes (a uniform grid plus the joints, the ends of the
density's linear pieces and the bodies, so the data are smooth inside every
interval), groups the intervals into Runge-Kutta steps (two equal intervals, the
middle node being the middle stage, where the data allow; one interval otherwise) and
evaluates, at the four stages of every step (its start, its middle twice, its end),
the linear and rotary density and the core's stiffness and damping; the actuators
crossing each step; the bodies at their nodes; the quadrature weights of the stages
and the lumped node masses.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tailload.actuated.actuation import Actuators
from tailload.actuated.material import Material
from tailload.actuated.rod_kernels import STAGES
from tailload.model.tail import Tail

Array = NDArray[np.float64]

#: Stage positions within an interval (fractions of its length) and the RK4 weights.
STAGE_FRACTION = np.array([0.0, 0.5, 0.5, 1.0])
STAGE_WEIGHT = np.array([1.0, 2.0, 2.0, 1.0]) / 6.0


def node_positions(tail: Tail, nodes: int) -> Array:
    """Node arc lengths [m]: ``nodes`` uniform, the joints, density breaks and bodies."""
    length = tail.length
    extra = [b.s for b in tail.bodies] + list(tail.joints)
    extra += [p.start for p in tail.density_pieces()]
    # sorted (not numpy.unique, which imports numpy.ma: 25 ms of a command's start); the
    # merge below drops repeated positions as numpy.unique would
    s = np.sort(np.clip(np.concatenate([np.linspace(0.0, length, nodes), extra]), 0.0, length))
    # merge nodes closer than 1e-9 L (a body next to a grid point)
    keep = np.concatenate([[True], np.diff(s) > 1e-9 * length])
    s = s[keep]
    s[-1] = length
    return s


def rk_steps(tail: Tail, acts: Actuators | None, s: Array) -> NDArray[np.int64]:
    """First node of every Runge-Kutta step (and the last node), (n_steps + 1,).

    A step spans two intervals of equal length, its middle node being the stage at
    the middle, unless that node is a joint, a density break, a body or where an
    actuator ends (the rod's data change there): then one interval.
    """
    length = tail.length
    marks = [b.s for b in tail.bodies] + list(tail.joints)
    marks += [p.start for p in tail.density_pieces()]
    if acts is not None:
        marks += list(acts.end)
    breaks = {int(np.argmin(np.abs(s - m))) for m in marks}
    h = np.diff(s)
    nodes = [0]
    j = 0
    while j < h.size:
        pair = j + 1 < h.size and (j + 1) not in breaks
        pair = pair and abs(h[j] - h[j + 1]) <= 1e-9 * length
        j += 2 if pair else 1
        nodes.append(j)
    return np.array(nodes, dtype=np.int64)


def _density_at(tail: Tail, where: Array, inside_of: Array) -> Array:
    """``rhoA`` at ``where`` from the linear piece holding ``inside_of`` (same shape)."""
    out = np.empty(where.shape)
    for p in tail.density_pieces():
        inside = (inside_of >= p.start) & (inside_of <= p.end)
        frac = (where[inside] - p.start) / (p.end - p.start)
        out[inside] = p.rho_start + (p.rho_end - p.rho_start) * frac
    return out


def build_grid(
    tail: Tail, material: Material, acts: Actuators | None, nodes: int
) -> dict[str, Array]:
    """The arrays of the shooting kernels (``tailload.actuated.rod_kernels``) and more.

    Keys: ``s`` (n_nodes,), ``h`` (n_int,) interval lengths; the Runge-Kutta steps'
    first nodes ``step_node`` (n_steps + 1,) and lengths ``step_h`` (n_steps,)
    (:func:`rk_steps`); at the ``4 n_steps`` evaluation points (the stages of every
    step: start, middle twice, end) ``point_s``, ``point_weight`` (quadrature weight
    [m], ``H (1, 2, 2, 1) / 6``), ``rho_a`` [kg/m], ``rho_j`` [kg m] (n_e, 3), ``kse``,
    ``kbt``, ``bse``, ``bbt`` (n_e, 3), ``active`` (n_e, n_a) bool; ``rpos`` (n_a, 2)
    [m]; ``mass_n`` [kg], ``inertia_n`` [kg m^2] (bodies at nodes); ``mass_node_total``
    [kg] (core and bodies lumped at the nodes) and ``mass_node_left`` (every interval's
    core mass lumped at its proximal node; see
    :meth:`tailload.actuated.rod.RodModel.weight`).
    """
    s = node_positions(tail, nodes)
    h = np.diff(s)
    step_node = rk_steps(tail, acts, s)
    step_h = s[step_node[1:]] - s[step_node[:-1]]
    n_steps = step_h.size
    point_s = (s[step_node[:-1], None] + STAGE_FRACTION[None, :] * step_h[:, None]).ravel()
    point_weight = (step_h[:, None] * STAGE_WEIGHT[None, :]).ravel()
    mid = np.repeat(0.5 * (s[step_node[:-1]] + s[step_node[1:]]), STAGES)
    rho_a = _density_at(tail, point_s, mid)
    rho_j = rho_a[:, None] * (tail.radius**2 / 4.0) * np.array([1.0, 1.0, 2.0])[None, :]
    n_e = STAGES * n_steps
    kse = np.tile(material.stiffness_shear_extension(), (n_e, 1))
    kbt = np.tile(material.stiffness_bending_torsion(), (n_e, 1))
    bse = np.tile(material.damping_shear_extension(), (n_e, 1))
    bbt = np.tile(material.damping_bending_torsion(), (n_e, 1))
    if acts is None:
        active = np.zeros((n_e, 0), dtype=np.bool_)
        rpos = np.zeros((0, 2))
    else:
        ends = s[step_node[1:]]
        inside = ends[:, None] <= acts.end[None, :] * (1.0 + 1e-12)  # (n_steps, n_a)
        active = np.repeat(inside, STAGES, axis=0)
        rpos = acts.position.copy()
    mass_n = np.zeros(s.size)
    inertia_n = np.zeros((s.size, 3))
    for b in tail.bodies:
        j = int(np.argmin(np.abs(s - b.s)))
        mass_n[j] += b.mass
        inertia_n[j] += np.array(b.inertia)
    # every interval's density at its start, middle and end (for the lumped masses)
    centre = 0.5 * (s[:-1] + s[1:])
    rho3 = np.stack(
        [_density_at(tail, x, centre) for x in (s[:-1], centre, s[1:])], axis=-1
    )  # (n_int, 3)
    return {
        "s": s,
        "h": h,
        "step_node": step_node,
        "step_h": step_h,
        "point_s": point_s,
        "point_weight": point_weight,
        "rho_a": rho_a,
        "rho_j": rho_j,
        "kse": kse,
        "kbt": kbt,
        "bse": bse,
        "bbt": bbt,
        "active": np.ascontiguousarray(active),
        "rpos": rpos,
        "mass_n": mass_n,
        "inertia_n": inertia_n,
        "mass_node_total": core_node_masses(h, rho3) + mass_n,
        "mass_node_left": left_share(h, rho3),
    }


def left_share(h: Array, rho3: Array) -> Array:
    """Core mass of every interval lumped at its proximal node [kg], shape (n_int,).

    Simpson's rule on the density at the interval's start, middle and end ``rho3``
    (n_int, 3), ``h/6 (rho_0 + 4 rho_mid + rho_1)`` (what the shooting integrates:
    exact for the linear pieces), split as ``h (rho_0 / 6 + rho_mid / 3)`` to the
    proximal and ``h (rho_mid / 3 + rho_1 / 6)`` to the distal node: for a linear
    density this keeps both the mass and its first moment along the interval exact.
    """
    return h * (rho3[:, 0] / 6.0 + rho3[:, 1] / 3.0)


def core_node_masses(h: Array, rho3: Array) -> Array:
    """The core's lumped node masses [kg], shape (n_int + 1,) (see :func:`left_share`)."""
    out = np.zeros(h.size + 1)
    out[:-1] += left_share(h, rho3)
    out[1:] += h * (rho3[:, 1] / 3.0 + rho3[:, 2] / 6.0)
    return out

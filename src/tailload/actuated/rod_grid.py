"""The forward rod model's discretisation: nodes, evaluation points and their data.

:func:`build_grid` lays the nodes (a uniform grid plus the joints, the ends of the
density's linear pieces and the bodies, so the data are smooth inside every
interval) and evaluates, at the four Runge-Kutta stages of every interval (its
start, its middle twice, its end), the linear and rotary density and the core's
stiffness and damping; the actuators crossing each interval; the bodies at their
nodes; the quadrature weights of the stages and the lumped node masses.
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
    s = np.unique(np.clip(np.concatenate([np.linspace(0.0, length, nodes), extra]), 0.0, length))
    # merge nodes closer than 1e-9 L (a body next to a grid point)
    keep = np.concatenate([[True], np.diff(s) > 1e-9 * length])
    s = s[keep]
    s[-1] = length
    return s


def build_grid(
    tail: Tail, material: Material, acts: Actuators | None, nodes: int
) -> dict[str, Array]:
    """The arrays of the shooting kernels (``tailload.actuated.rod_kernels``) and more.

    Keys: ``s`` (n_nodes,), ``h`` (n_int,); at the ``4 n_int`` evaluation points
    ``point_s``, ``point_weight`` (quadrature weight [m], ``h (1, 2, 2, 1) / 6``),
    ``rho_a`` [kg/m], ``rho_j`` [kg m] (n_e, 3), ``kse``, ``kbt``, ``bse``, ``bbt``
    (n_e, 3), ``active`` (n_e, n_a) bool; ``rpos`` (n_a, 2) [m]; ``mass_n`` [kg],
    ``inertia_n`` [kg m^2] (bodies at nodes); ``mass_node_total`` [kg] (core and
    bodies lumped at the nodes, see :meth:`tailload.actuated.rod.RodModel.weight`).
    """
    s = node_positions(tail, nodes)
    h = np.diff(s)
    n_int = h.size
    point_s = (s[:-1, None] + STAGE_FRACTION[None, :] * h[:, None]).ravel()
    point_weight = (h[:, None] * STAGE_WEIGHT[None, :]).ravel()
    # density: the linear piece holding each interval, evaluated at its stages
    mid = np.repeat(0.5 * (s[:-1] + s[1:]), STAGES)
    rho_a = np.empty(STAGES * n_int)
    for p in tail.density_pieces():
        inside = (mid >= p.start) & (mid <= p.end)
        frac = (point_s[inside] - p.start) / (p.end - p.start)
        rho_a[inside] = p.rho_start + (p.rho_end - p.rho_start) * frac
    rho_j = rho_a[:, None] * (tail.radius**2 / 4.0) * np.array([1.0, 1.0, 2.0])[None, :]
    n_e = STAGES * n_int
    kse = np.tile(material.stiffness_shear_extension(), (n_e, 1))
    kbt = np.tile(material.stiffness_bending_torsion(), (n_e, 1))
    bse = np.tile(material.damping_shear_extension(), (n_e, 1))
    bbt = np.tile(material.damping_bending_torsion(), (n_e, 1))
    if acts is None:
        active = np.zeros((n_e, 0), dtype=np.bool_)
        rpos = np.zeros((0, 2))
    else:
        inside = s[1:, None] <= acts.end[None, :] * (1.0 + 1e-12)  # (n_int, n_a)
        active = np.repeat(inside, STAGES, axis=0)
        rpos = acts.position.copy()
    mass_n = np.zeros(s.size)
    inertia_n = np.zeros((s.size, 3))
    for b in tail.bodies:
        j = int(np.argmin(np.abs(s - b.s)))
        mass_n[j] += b.mass
        inertia_n[j] += np.array(b.inertia)
    return {
        "s": s,
        "h": h,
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
        "mass_node_total": core_node_masses(h, rho_a) + mass_n,
        "mass_node_left": left_share(h, rho_a),
    }


def left_share(h: Array, rho_a: Array) -> Array:
    """Core mass of every interval lumped at its proximal node [kg], shape (n_int,).

    Simpson's rule on the stage densities, ``h/6 (rho_0 + 4 rho_mid + rho_1)`` (what
    the shooting integrates), split as ``h (rho_0 / 6 + rho_mid / 3)`` to the proximal
    and ``h (rho_mid / 3 + rho_1 / 6)`` to the distal node: for a linear density
    this keeps both the mass and its first moment along the interval exact.
    """
    r = rho_a.reshape(-1, STAGES)
    return h * (r[:, 0] / 6.0 + (r[:, 1] + r[:, 2]) / 6.0)


def core_node_masses(h: Array, rho_a: Array) -> Array:
    """The core's lumped node masses [kg], shape (n_int + 1,) (see :func:`left_share`)."""
    r = rho_a.reshape(-1, STAGES)
    left = left_share(h, rho_a)
    right = h * ((r[:, 1] + r[:, 2]) / 6.0 + r[:, 3] / 6.0)
    out = np.zeros(h.size + 1)
    out[:-1] += left
    out[1:] += right
    return out

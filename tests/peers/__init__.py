"""Independent reference methods for tailload (test and benchmark use only).

Written from ``docs/conventions.md`` alone: they take tailload's input descriptions
(:class:`tailload.Tail`, its segments and bodies, and a trajectory's
``evaluate(t)``) but none of tailload's kinematics, density or loading code.

- :mod:`peers.ivp`: the paper's method, an initial-value solve of the rod balance
  (paper Eq. 2) from the tip to the base for every time sample, with the
  kinematics integrated along the arc from the base (scipy ``solve_ivp``).
- :mod:`peers.pinocchio_chain`: a rigid-link chain in Pinocchio whose base wrench
  (RNEA) converges to the continuum answer as the links get shorter.

This module holds the one piece both need: the linear mass density ``rhoA(s)``
of ``docs/conventions.md`` ("Mass"), rebuilt from the segment fields.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Piece", "density_pieces", "rho_moments"]

#: Relative difference above which the density is taken to jump at a joint.
JUMP_RTOL = 1e-12


@dataclass(frozen=True, slots=True, kw_only=True)
class Piece:
    """A stretch ``[start, end]`` [m] of arc length with linear ``rhoA`` [kg/m].

    ``rho0``, ``rho1`` are the densities at its ends; ``segment`` the index of the
    segment (constant curvature) that holds it.
    """

    start: float
    end: float
    rho0: float
    rho1: float
    segment: int

    def rho(self, s: float) -> float:
        """``rhoA(s)`` [kg/m] for ``start <= s <= end``."""
        return self.rho0 + (self.rho1 - self.rho0) * (s - self.start) / (self.end - self.start)


def _segment_density(segment) -> tuple[float, float]:
    """Absolute density at a segment's start and end [kg/m] (``docs/conventions.md``, "Mass")."""
    a, b = segment.density
    # linear between a c and b c, integrating to the mass: (a + b) c L / 2 = M
    c = 2.0 * segment.mass / ((a + b) * segment.length)
    return a * c, b * c


def density_pieces(tail) -> list[Piece]:
    """Linear pieces of ``rhoA(s)`` from base to tip, blends at density jumps.

    Parameters
    ----------
    tail : tailload.Tail
        Only ``segments`` (length, mass, density) and ``blend`` are read.

    Returns
    -------
    list of Piece
        Contiguous, covering ``[0, L]``, each within one segment. Where the density
        jumps at an interior joint ``s_j`` it is replaced on ``[s_j - w, s_j + w]``
        by the straight line between its values at ``s_j - w`` and ``s_j + w``.
    """
    segs = tail.segments
    w = float(tail.blend)
    edges = [0.0]
    for seg in segs:
        edges.append(edges[-1] + seg.length)
    dens = [_segment_density(seg) for seg in segs]

    def raw(i: int, s: float) -> float:
        r0, r1 = dens[i]
        return r0 + (r1 - r0) * (s - edges[i]) / segs[i].length

    jumps = set()
    for j in range(len(segs) - 1):
        left, right = dens[j][1], dens[j + 1][0]
        if w > 0.0 and abs(left - right) > JUMP_RTOL * max(abs(left), abs(right)):
            jumps.add(j)
    pieces: list[Piece] = []
    for i in range(len(segs)):
        lo, hi = edges[i], edges[i + 1]
        a = lo + w if (i - 1) in jumps else lo
        b = hi - w if i in jumps else hi
        if (i - 1) in jumps:  # distal half of the blend at the joint lo
            r_minus, r_plus = raw(i - 1, lo - w), raw(i, lo + w)
            pieces.append(
                Piece(start=lo, end=a, rho0=0.5 * (r_minus + r_plus), rho1=r_plus, segment=i)
            )
        pieces.append(Piece(start=a, end=b, rho0=raw(i, a), rho1=raw(i, b), segment=i))
        if i in jumps:  # proximal half of the blend at the joint hi
            r_minus, r_plus = raw(i, hi - w), raw(i + 1, hi + w)
            pieces.append(
                Piece(start=b, end=hi, rho0=r_minus, rho1=0.5 * (r_minus + r_plus), segment=i)
            )
    return pieces


def rho_moments(pieces: list[Piece], lo: float, hi: float) -> tuple[float, float, float]:
    """Exact moments ``int_lo^hi rhoA(s) (s - lo)^k ds`` for k = 0, 1, 2.

    Units kg, kg m, kg m^2. Two-point Gauss-Legendre on every overlap with a
    linear piece (exact: the integrands are cubic at most).
    """
    x = np.array([-1.0, 1.0]) / np.sqrt(3.0)
    m0 = m1 = m2 = 0.0
    for p in pieces:
        a, b = max(lo, p.start), min(hi, p.end)
        if b <= a:
            continue
        s = 0.5 * (a + b) + 0.5 * (b - a) * x
        rho = p.rho0 + (p.rho1 - p.rho0) * (s - p.start) / (p.end - p.start)
        wgt = 0.5 * (b - a) * rho
        m0 += float(np.sum(wgt))
        m1 += float(np.sum(wgt * (s - lo)))
        m2 += float(np.sum(wgt * (s - lo) ** 2))
    return m0, m1, m2

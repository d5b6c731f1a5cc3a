"""Tail description: segments, mass distribution, rigid bodies, gravity.

Conventions are those of ``docs/conventions.md`` ("Mass"): the linear mass density
``rhoA(s)`` [kg/m] is piecewise linear; a segment of mass ``M_i`` with relative
density ``[a, b]`` at its start and end has a density linear in arc length that
integrates to ``M_i``; where the density jumps at an interior joint it is replaced
by the straight line between its values at ``s_j - w`` and ``s_j + w``. The rotary
inertia density of the solid circular core is ``rhoJ = rhoA r^2 / 4 diag(1, 1, 2)``
[kg m^2 / m] in the cross-section frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from tailload.model import pickling
from tailload.model.checks import check_finite, check_nonnegative, check_positive

__all__ = ["Segment", "Body", "Tail", "DensityPiece"]

#: Relative tolerance under which two densities meeting at a joint count as equal.
_CONTINUITY_RTOL = 1e-12


@dataclass(frozen=True, slots=True, kw_only=True)
class Segment:
    """One constant-curvature segment of the tail.

    Parameters
    ----------
    length : float
        Arc length of the segment [m], > 0.
    mass : float
        Mass of the segment's core [kg], > 0 (discrete bodies are separate).
    density : tuple of float, optional
        Relative linear density ``(start, end)`` [-], each >= 0 and not both zero.
        The absolute density is linear in arc length between them and scaled so
        that it integrates to ``mass``. Default ``(1.0, 1.0)`` (uniform).
    """

    __getstate__ = pickling.getstate
    __setstate__ = pickling.setstate

    length: float
    mass: float
    density: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        check_positive("length", self.length)
        check_positive("mass", self.mass)
        if len(self.density) != 2:
            raise ValueError(
                f"density: must have exactly 2 values [start, end], got {len(self.density)}"
            )
        object.__setattr__(self, "density", (float(self.density[0]), float(self.density[1])))
        for name, value in zip(("density[0]", "density[1]"), self.density):
            check_nonnegative(name, value)
        if self.density[0] + self.density[1] <= 0.0:
            raise ValueError("density: start and end cannot both be zero (the mass must be > 0)")

    def linear_density(self) -> tuple[float, float]:
        """Absolute linear density at the segment's start and end [kg/m]."""
        a, b = self.density
        scale = self.mass / (self.length * 0.5 * (a + b))
        return a * scale, b * scale


@dataclass(frozen=True, slots=True, kw_only=True)
class Body:
    """A rigid body fixed to the tail's core (a disk, a tip payload).

    Parameters
    ----------
    s : float
        Arc-length position from the base [m], ``0 <= s <= L``.
    mass : float
        Mass [kg], >= 0.
    inertia : tuple of float
        Principal moments of inertia about the body's centre (on the core axis)
        [kg m^2], in the cross-section frame (x, y, z = tangent). Default zeros.
    """

    __getstate__ = pickling.getstate
    __setstate__ = pickling.setstate

    s: float
    mass: float
    inertia: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        check_nonnegative("s", self.s)
        check_nonnegative("mass", self.mass)
        if len(self.inertia) != 3:
            raise ValueError(f"inertia: must have exactly 3 values, got {len(self.inertia)}")
        object.__setattr__(self, "inertia", tuple(float(v) for v in self.inertia))
        for i, value in enumerate(self.inertia):
            check_nonnegative(f"inertia[{i}]", value)


@dataclass(frozen=True, slots=True)
class DensityPiece:
    """A stretch ``[start, end]`` of arc length [m] where ``rhoA`` is linear.

    ``rho_start`` and ``rho_end`` are the densities at its ends [kg/m];
    ``segment`` is the index of the segment that holds it.
    """

    start: float
    end: float
    rho_start: float
    rho_end: float
    segment: int


@dataclass(frozen=True, slots=True, kw_only=True)
class Tail:
    """A continuum tail: segments from base to tip, core radius, gravity, bodies.

    Parameters
    ----------
    segments : sequence of Segment
        At least one, ordered from the base to the tip.
    radius : float
        Core radius [m], >= 0, for the rotary inertia density
        ``rhoJ = rhoA r^2/4 diag(1, 1, 2)``. Default 0.01.
    gravity : float
        Gravitational acceleration [m/s^2], >= 0, acting along ``-x`` of the base
        frame. Default 9.81.
    blend : float
        Half-width [m] of the linear density blend at interior joints where the
        density jumps; >= 0 and, at every joint where it applies, below half of the
        shorter neighbouring segment (0 keeps the jumps sharp). Default 0.01.
    bodies : sequence of Body
        Rigid bodies on the tail, each with ``0 <= s <= L``. Default none.

    Examples
    --------
    >>> tail = Tail.uniform(length=0.5, mass=2.25, segments=2)
    >>> tail.length, tail.mass
    (0.5, 2.25)
    """

    __getstate__ = pickling.getstate
    __setstate__ = pickling.setstate

    segments: tuple[Segment, ...]
    radius: float = 0.01
    gravity: float = 9.81
    blend: float = 0.01
    bodies: tuple[Body, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        object.__setattr__(self, "segments", tuple(self.segments))
        object.__setattr__(self, "bodies", tuple(self.bodies))
        if len(self.segments) < 1:
            raise ValueError("segments: a tail needs at least one segment")
        for i, seg in enumerate(self.segments):
            if not isinstance(seg, Segment):
                raise ValueError(f"segments[{i}]: must be a Segment, got {type(seg).__name__}")
        check_nonnegative("radius", self.radius)
        check_nonnegative("gravity", self.gravity)
        check_nonnegative("blend", self.blend)
        total = self.length
        for i, body in enumerate(self.bodies):
            if not isinstance(body, Body):
                raise ValueError(f"bodies[{i}]: must be a Body, got {type(body).__name__}")
            if body.s > total * (1.0 + 1e-12):
                raise ValueError(
                    f"bodies[{i}].s: must lie on the tail, 0 <= s <= L = {total:g} m, "
                    f"got {body.s:g} m"
                )
        for j in self.jump_joints():  # w < half the shorter neighbour, where the density jumps
            left = self.segments[j].length
            right = self.segments[j + 1].length
            if not self.blend < 0.5 * min(left, right):
                raise ValueError(
                    f"blend: must be below half the shorter segment at the joint between "
                    f"segments {j} and {j + 1} ({0.5 * min(left, right):g} m), got {self.blend:g} m"
                )

    # -- named constructors -------------------------------------------------
    @classmethod
    def uniform(
        cls,
        *,
        length: float,
        mass: float,
        segments: int = 1,
        radius: float = 0.01,
        gravity: float = 9.81,
    ) -> Tail:
        """A tail of ``segments`` equal segments with uniform density.

        Parameters
        ----------
        length : float
            Total length [m].
        mass : float
            Total mass [kg].
        segments : int
            Number of equal segments.
        radius, gravity : float
            As in the class [m], [m/s^2].
        """
        if segments < 1:
            raise ValueError("segments: a tail needs at least one segment")
        seg = Segment(length=length / segments, mass=mass / segments)
        return cls(segments=(seg,) * segments, radius=radius, gravity=gravity)

    # -- derived quantities -------------------------------------------------
    @property
    def length(self) -> float:
        """Total arc length L [m]."""
        return math.fsum(seg.length for seg in self.segments)

    @property
    def joints(self) -> NDArray[np.float64]:
        """Arc length of every segment boundary, base and tip included, shape (n_seg + 1,) [m]."""
        return np.array(self._joint_list())

    def _joint_list(self) -> list[float]:
        """:attr:`joints` as Python floats [m]: the running sum of the segment lengths (the
        additions of ``numpy.cumsum``, in its order)."""
        out = [0.0]
        for seg in self.segments:
            out.append(out[-1] + seg.length)
        return out

    @property
    def mass(self) -> float:
        """Total mass of the core and the bodies [kg] (after density blending)."""
        core = math.fsum(
            0.5 * (p.rho_start + p.rho_end) * (p.end - p.start) for p in self.density_pieces()
        )
        return core + math.fsum(body.mass for body in self.bodies)

    def jump_joints(self) -> list[int]:
        """Indices ``j`` of interior joints (segment j to j+1) where the density jumps."""
        return _jumps([seg.linear_density() for seg in self.segments])

    def density_pieces(self) -> list[DensityPiece]:
        """The linear pieces of ``rhoA(s)``, base to tip, blends included.

        Returns
        -------
        list of DensityPiece
            Contiguous pieces covering ``[0, L]``; each lies within one segment (the
            compiled layout of the sweeps computes the same pieces, with the same
            operations: ``tailload.model.loading_kernel._density_rows``).
        """
        joints = self._joint_list()
        ends = [seg.linear_density() for seg in self.segments]
        blended = set(_jumps(ends)) if self.blend > 0.0 else set()
        w = self.blend

        def rho(i: int, s: float) -> float:
            r0, r1 = ends[i]
            return r0 + (r1 - r0) * (s - joints[i]) / self.segments[i].length

        pieces: list[DensityPiece] = []
        for i in range(len(self.segments)):
            lo, hi = joints[i], joints[i + 1]
            start_blend = (i - 1) in blended
            end_blend = i in blended
            a = lo + w if start_blend else lo
            b = hi - w if end_blend else hi
            if start_blend:
                sj = lo
                r_lo = rho(i - 1, sj - w)
                r_hi = rho(i, sj + w)
                mid = 0.5 * (r_lo + r_hi)
                pieces.append(DensityPiece(sj, sj + w, mid, r_hi, i))
            pieces.append(DensityPiece(a, b, rho(i, a), rho(i, b), i))
            if end_blend:
                sj = hi
                r_lo = rho(i, sj - w)
                r_hi = rho(i + 1, sj + w)
                mid = 0.5 * (r_lo + r_hi)
                pieces.append(DensityPiece(sj - w, sj, r_lo, mid, i))
        return pieces

    def linear_density(
        self, s: NDArray[np.float64] | Sequence[float] | float
    ) -> NDArray[np.float64]:
        """Linear mass density ``rhoA(s)`` [kg/m] of the core at arc lengths ``s`` [m].

        At a joint the value of the distal piece is returned.
        """
        s_arr = np.asarray(s, dtype=float)
        out = np.zeros_like(s_arr)
        for p in self.density_pieces():
            inside = (s_arr >= p.start) & (s_arr <= p.end)
            frac = (s_arr - p.start) / (p.end - p.start)
            out = np.where(inside, p.rho_start + (p.rho_end - p.rho_start) * frac, out)
        return out

    def segment_index(self, s: NDArray[np.float64]) -> NDArray[np.intp]:
        """Index of the segment holding each arc length ``s`` [m] (joints go distal, tip to last)."""
        idx = np.searchsorted(self.joints, np.asarray(s, dtype=float), side="right") - 1
        return np.clip(idx, 0, len(self.segments) - 1)

    def check_arc_lengths(self, s: NDArray[np.float64], name: str = "s") -> None:
        """Raise ValueError unless every ``s`` is finite and within ``[0, L]``."""
        check_finite(name, s)
        length = self.length
        if np.any(s < 0.0) or np.any(s > length * (1.0 + 1e-12)):
            raise ValueError(f"{name}: arc lengths must lie within [0, L = {length:g} m]")


def _jumps(ends: list[tuple[float, float]]) -> list[int]:
    """Indices ``j`` of the joints where the density jumps, from every segment's
    :meth:`Segment.linear_density` (start, end) [kg/m]."""
    out = []
    for j in range(len(ends) - 1):
        left, right = ends[j][1], ends[j + 1][0]
        if abs(left - right) > _CONTINUITY_RTOL * max(abs(left), abs(right)):
            out.append(j)
    return out

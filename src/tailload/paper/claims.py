"""The paper's claims, checked in numbers on computed study runs.

:func:`check_claims` measures every claim the paper makes about its studies on
computed study runs (:mod:`tailload.paper.studies`), with a few extra engine runs
where a claim needs them (an independent gravity/inertia split, exact span averages,
mirrored bending planes). Each :class:`Claim` carries the measured value, the
criterion and whether it holds.

:func:`check_closed_loop` measures tailload's own check (not a claim of the paper):
the forward Cosserat model driven open loop by the required actuation of a paper mode
follows the prescribed motion and its base loading. Those checks are kept apart from
the paper's claims (their own table and count in the report).

Tolerances: an identity that holds exactly in the model ("identical", "= 0") is
judged against ``ROUND_OFF`` (1e-9 N or N m, about 1e-10 of the loads involved);
the engine's quadrature is at round-off level (``tailload.model.loading``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from tailload.cases.tail_case import Case
from tailload.model.loading import base_loading
from tailload.model.trajectory import FunctionTrajectory, WaypointTrajectory
from tailload.paper.studies import CaseRun, StudyRun

if TYPE_CHECKING:
    from tailload.results.closed_loop import ClosedLoop

__all__ = [
    "ROUND_OFF",
    "QUARTER_CIRCLE_DROP",
    "LOOP_TOLERANCE",
    "Claim",
    "moment_range",
    "span_means",
    "check_claims",
    "swing",
    "PAPER_INERTIA_REMARK",
    "check_closed_loop",
]

Array = NDArray[np.float64]


#: Absolute tolerance [N or N m] for identities that hold exactly in the model.
ROUND_OFF = 1e-9


#: Drop of the gravitational base moment of a uniform quarter circle relative to the
#: straight tail: the centre of mass moves from L/2 to 4L/pi^2 along z, so the moment
#: falls by 1 - 8/pi^2 = 0.18943 (the paper's 18.94 %; not "1 - 4/pi^2", which is 59.47 %).
QUARTER_CIRCLE_DROP = 1.0 - 8.0 / math.pi**2


#: Closing the loop: the forward model "follows" the prescribed motion when the RMS
#: difference of the tip path, the base force and the base moment are each below this
#: fraction of the swing of the prescribed series (:func:`swing`). Our criterion: the
#: paper states none (it only asks for a higher-fidelity model).
LOOP_TOLERANCE = 0.05


@dataclass(frozen=True, slots=True, kw_only=True)
class Claim:
    """One claim of the paper and what the reproduction measures for it.

    Attributes
    ----------
    id : str
        Stable identifier (``fig8-gravity-duration``).
    figure : str
        The figure it concerns (``"8"``, ``"12a"``).
    statement : str
        The claim, in the paper's words or close to them, with its source.
    measured : str
        What was measured, with numbers and units.
    criterion : str
        How "holds" is decided.
    holds : bool
        Whether the measurement supports the claim.
    values : dict of str to float
        The key numbers (for tests and the NetCDF file), units in the key names.
    """

    id: str
    figure: str
    statement: str
    measured: str
    criterion: str
    holds: bool
    values: dict[str, float] = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        """``"holds"`` or ``"does not hold"``."""
        return "holds" if self.holds else "does not hold"


# -- measurements ------------------------------------------------------------------------
def moment_range(run: CaseRun, part: str = "gravity") -> tuple[float, float]:
    """Range of ``m_y`` over the motion [N m] and as % of ``|m_y(0)|`` (straight tail)."""
    my = run.part(part).moment[:, 1]  # type: ignore[arg-type]
    span = float(np.max(my) - np.min(my))
    return span, 100.0 * span / abs(float(my[0]))


def _gauss_span_means(case: Case, nodes: int) -> tuple[Array, Array]:
    """Exact-to-round-off time means of the inertial force and moment over each span."""
    traj = case.trajectory
    x, w = np.polynomial.legendre.leggauss(nodes)
    edges = traj.boundaries
    t = np.concatenate(
        [0.5 * (a + b) + 0.5 * (b - a) * x for a, b in zip(edges[:-1], edges[1:], strict=True)]
    )
    inertia = base_loading(case.tail, traj, t).inertia
    n_span = len(traj.durations)
    f = inertia.force.reshape(n_span, nodes, 3)
    m = inertia.moment.reshape(n_span, nodes, 3)
    # mean over [a, b] = (1/(b-a)) int = (1/2) sum_k w_k f(t_k)
    return 0.5 * np.einsum("k,jkc->jc", w, f), 0.5 * np.einsum("k,jkc->jc", w, m)


def _simpson_span_means(run: CaseRun) -> tuple[Array, Array]:
    """Time means over each span from Simpson's rule on the plotted sample grid."""
    from scipy.integrate import simpson

    traj = run.study.case.trajectory
    edges = traj.boundaries
    fs, ms = [], []
    tol = 1e-9 * traj.duration
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        inside = (run.time >= a - tol) & (run.time <= b + tol)
        t = run.time[inside]
        fs.append(simpson(run.inertia.force[inside], x=t, axis=0) / (b - a))
        ms.append(simpson(run.inertia.moment[inside], x=t, axis=0) / (b - a))
    return np.array(fs), np.array(ms)


def span_means(run: CaseRun, *, nodes: int = 48) -> dict[str, Array]:
    """Time means of the inertial base force [N] and moment [N m] over every span.

    Returns ``force_gauss``, ``moment_gauss`` (Gauss-Legendre with ``nodes`` nodes per
    span: the loading is analytic in t, so this is exact to round-off) and
    ``force_simpson``, ``moment_simpson`` (Simpson's rule on the run's own samples),
    each ``(n_spans, 3)``; their difference is Simpson's discretisation error.
    """
    fg, mg = _gauss_span_means(run.study.case, nodes)
    fs, ms = _simpson_span_means(run)
    return {"force_gauss": fg, "moment_gauss": mg, "force_simpson": fs, "moment_simpson": ms}


def _static(trajectory: WaypointTrajectory) -> FunctionTrajectory:
    """The same path with every rate and acceleration set to zero (a sequence of statics)."""

    def frozen(t: Array) -> tuple[Array, Array, Array]:
        c = trajectory.evaluate(t).curvature
        return c, np.zeros_like(c), np.zeros_like(c)

    return FunctionTrajectory(
        function=frozen, n_segments=trajectory.n_segments, duration=trajectory.duration
    )


def _independent_split(run: CaseRun) -> float:
    """Largest |total - (static gravity + gravity-free dynamics)| [N or N m], two separate runs."""
    case = run.study.case
    t = run.time
    grav = base_loading(case.tail, _static(case.trajectory), t).total
    zero_g = dataclasses.replace(case.tail, gravity=0.0)
    inr = base_loading(zero_g, case.trajectory, t).total
    return max(
        float(np.max(np.abs(run.total.force - grav.force - inr.force))),
        float(np.max(np.abs(run.total.moment - grav.moment - inr.moment))),
    )


def _mirror(run: CaseRun) -> Case:
    """The case with its bending plane reflected, phi -> -phi (gamma -> -gamma)."""
    case = run.study.case
    wp = case.trajectory.waypoints * np.array([1.0, -1.0])
    traj = WaypointTrajectory(durations=case.trajectory.durations, waypoints=wp)
    return Case(tail=case.tail, trajectory=traj, samples=case.samples, name=f"{case.name} mirrored")


def _peak_index(run: CaseRun) -> int:
    return int(np.argmin(np.abs(run.time - run.peak_time)))


def _monotone(values: Sequence[float], decreasing: bool) -> bool:
    d = np.diff(np.asarray(values, float))
    return bool(np.all(d < 0)) if decreasing else bool(np.all(d > 0))


def _fmt(x: float, digits: int = 3) -> str:
    if x == 0.0:
        return "0"
    if abs(x) < 1e-3 or abs(x) >= 1e5:
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}" if abs(x) < 1 else f"{x:.{digits + 1}g}"


def _list(labels: Sequence[str], values: Sequence[float], unit: str, digits: int = 4) -> str:
    return ", ".join(
        f"{_plain(lab)}: {v:.{digits}g}{unit}" for lab, v in zip(labels, values, strict=True)
    )


def _plain(label: str) -> str:
    """A mathtext legend label as plain text (``$\\phi$ = $\\pi/6$`` -> ``phi = pi/6``)."""
    out = label.replace("$", "").replace("\\", "")
    return out.replace("_1", "1")


def _uniform_arc_moment(theta: Array, mass: float, length: float, g: float) -> Array:
    """Closed-form gravitational m_y [N m] of a uniform arc of angle theta, bent toward +x.

    ``m_y = -M g z_c``, ``z_c = L (1 - cos theta) / theta^2 = (L/2) sinc(theta / 2 pi)^2``.
    """
    return -mass * g * 0.5 * length * np.sinc(theta / (2.0 * math.pi)) ** 2


def check_claims(runs: Mapping[str, StudyRun], *, gauss_nodes: int = 48) -> list[Claim]:
    """Measure every claim about the paper's studies.

    Parameters
    ----------
    runs : mapping of str to StudyRun
        The computed studies, keyed by study name (all of ``STUDY_NAMES``).
    gauss_nodes : int
        Gauss-Legendre nodes per span for the exact span means.

    Returns
    -------
    list of Claim
        In the order of the paper's figures.
    """
    claims: list[Claim] = []
    add = claims.append
    modes, speed = runs["modes"].runs, runs["speed"].runs
    angle, plane = runs["bending-angle"].runs, runs["bending-plane"].runs
    length, seglen = runs["length"].runs, runs["segment-length"].runs
    density, split = runs["density"].runs, runs["mass-split"].runs

    # Fig. 7 ------------------------------------------------------------------------
    off = max(
        float(np.max(np.abs(np.column_stack([r.total.force[:, 1], r.total.moment[:, [0, 2]]]))))
        for r in modes
    )
    peak = max(float(np.max(np.abs(r.total.force))) for r in modes)
    add(
        Claim(
            id="fig7-in-plane",
            figure="7",
            statement="Motion in the vertical x-z plane: all components other than f_x, f_z and m_y "
            "are zero (p. 4, Fig. 7).",
            measured=f"largest |f_y|, |m_x|, |m_z| over S1, M1-M4: {_fmt(off)} N or N m "
            f"(peak |f| {peak:.4g} N)",
            criterion=f"below {ROUND_OFF:g}",
            holds=off < ROUND_OFF,
            values={"max_out_of_plane": off},
        )
    )

    # Fig. 8 ------------------------------------------------------------------------
    ref = speed[0]
    dg_f = max(float(np.max(np.abs(r.gravity.force - ref.gravity.force))) for r in speed)
    dg_m = max(float(np.max(np.abs(r.gravity.moment - ref.gravity.moment))) for r in speed)
    grid = max(float(np.max(np.abs(r.time / r.duration - ref.time / ref.duration))) for r in speed)
    add(
        Claim(
            id="fig8-gravity-duration",
            figure="8",
            statement="The gravitational loading depends only on the path: identical for total "
            "spans of 3, 4, 5, 6 and 7 s against normalised time (Fig. 8a-c).",
            measured=f"largest difference from the 3 s case: force {_fmt(dg_f)} N, moment {_fmt(dg_m)} N m "
            f"(normalised grids agree to {_fmt(grid)})",
            criterion=f"both below {ROUND_OFF:g}",
            holds=max(dg_f, dg_m) < ROUND_OFF,
            values={"max_force_difference_N": dg_f, "max_moment_difference_Nm": dg_m},
        )
    )
    peaks = [float(np.max(np.abs(r.inertia.force[:, 0]))) for r in speed]
    scaled = max(
        float(np.max(np.abs(r.duration**2 * r.inertia.force - ref.duration**2 * ref.inertia.force)))
        / float(np.max(np.abs(ref.duration**2 * ref.inertia.force)))
        for r in speed
    )
    add(
        Claim(
            id="fig8-inertia-speed",
            figure="8",
            statement="The inertial effects grow as the span gets shorter (greater accelerations) "
            "(Fig. 8d-f). Our sharper check: the inertial wrench is quadratic in the rates, so "
            "T^2 f_inr(t/T) is the same for every T.",
            measured=f"peak |f_x inertial|: {_list([r.label for r in speed], peaks, ' N')}; "
            f"largest relative difference of T^2 f_inr between durations {_fmt(scaled)}",
            criterion="peaks strictly decrease with T and the T^2 scaling holds to 1e-9",
            holds=_monotone(peaks, decreasing=True) and scaled < 1e-9,
            values={
                "max_relative_T2_difference": scaled,
                **{f"peak_fx_inertia_{r.name}_N": p for r, p in zip(speed, peaks, strict=True)},
            },
        )
    )
    dynamic = [*modes, *speed, *plane]
    split_err = max(
        max(
            float(np.max(np.abs(r.total.force - r.gravity.force - r.inertia.force))),
            float(np.max(np.abs(r.total.moment - r.gravity.moment - r.inertia.moment))),
        )
        for r in dynamic
    )
    indep = max(_independent_split(r) for r in dynamic)
    add(
        Claim(
            id="fig8-sum",
            figure="8",
            statement="The gravitational and inertial base loadings add up to the total base loading "
            "(p. 5, 'secondary verification').",
            measured=f"independent runs (gravity from a sequence of statics, inertia from a "
            f"gravity-free tail) vs the total, all {len(dynamic)} dynamic cases: largest difference "
            f"{_fmt(indep)} N or N m; the engine's own split: {_fmt(split_err)}",
            criterion=f"both below {ROUND_OFF:g}",
            holds=max(indep, split_err) < ROUND_OFF,
            values={"max_difference_independent": indep, "max_difference_split": split_err},
        )
    )
    means = [(r, span_means(r, nodes=gauss_nodes)) for r in dynamic]
    fg = max(float(np.max(np.abs(m["force_gauss"]))) for _, m in means)
    mg = max(float(np.max(np.abs(m["moment_gauss"]))) for _, m in means)
    fs = max(float(np.max(np.abs(m["force_simpson"]))) for _, m in means)
    ms = max(float(np.max(np.abs(m["moment_simpson"]))) for _, m in means)
    err = max(
        max(
            float(np.max(np.abs(m["force_simpson"] - m["force_gauss"]))),
            float(np.max(np.abs(m["moment_simpson"] - m["moment_gauss"]))),
        )
        for _, m in means
    )
    peak_f = max(float(np.max(np.abs(r.inertia.force))) for r in dynamic)
    peak_m = max(float(np.max(np.abs(r.inertia.moment))) for r in dynamic)
    add(
        Claim(
            id="fig8-mean-inertia",
            figure="8",
            statement="The average of the inertial force and moment over each time span is zero: "
            "every span starts and ends at rest (p. 5).",
            measured=f"largest |span mean| over {len(dynamic)} cases x 2 spans, Gauss-Legendre "
            f"({gauss_nodes} nodes/span, exact to round-off): force {_fmt(fg)} N, moment {_fmt(mg)} N m "
            f"(peaks {peak_f:.3g} N, {peak_m:.3g} N m); Simpson on the plotted grid: {_fmt(fs)} N, "
            f"{_fmt(ms)} N m, i.e. Simpson's discretisation error is {_fmt(err)}",
            criterion=f"Gauss means below {ROUND_OFF:g}",
            holds=max(fg, mg) < ROUND_OFF,
            values={
                "max_mean_force_N": fg,
                "max_mean_moment_Nm": mg,
                "max_mean_force_simpson_N": fs,
                "max_mean_moment_simpson_Nm": ms,
                "simpson_error": err,
            },
        )
    )

    # Fig. 9 ------------------------------------------------------------------------
    dev = 0.0
    for r in angle:
        w = r.gravity
        mass, g = r.study.case.tail.mass, r.study.case.tail.gravity
        dev = max(
            dev,
            float(np.max(np.abs(w.force[:, 0] + mass * g))),
            float(np.max(np.abs(w.force[:, 1:]))),
            float(np.max(np.abs(w.moment[:, [0, 2]]))),
        )
    add(
        Claim(
            id="fig9-time-invariant",
            figure="9",
            statement="Gravity only: all components other than m_y are time invariant (p. 5).",
            measured=f"largest deviation of f_x from -M g and of f_y, f_z, m_x, m_z from 0: {_fmt(dev)} N or N m",
            criterion=f"below {ROUND_OFF:g}",
            holds=dev < ROUND_OFF,
            values={"max_deviation": dev},
        )
    )
    at_peak = [abs(float(r.gravity.moment[_peak_index(r), 1])) for r in angle]
    closed = 0.0
    for r in angle + length:
        tail = r.study.case.tail
        theta = r.curvature[:, 0, 0] * tail.length
        exact = _uniform_arc_moment(theta, tail.mass, tail.length, tail.gravity)
        closed = max(closed, float(np.max(np.abs(r.gravity.moment[:, 1] - exact))))
    add(
        Claim(
            id="fig9-magnitude",
            figure="9",
            statement="The largest bending-moment magnitude decreases as the bending angle increases: "
            "the moment arm of the centre of mass shrinks (p. 5).",
            measured=f"|m_y| at the largest bend: {_list([r.label for r in angle], at_peak, ' N m')}; "
            f"closed form -M g L (1 - cos theta)/theta^2 matched to {_fmt(closed)} N m (Figs. 9, 12a)",
            criterion=f"strictly decreasing, closed form within {ROUND_OFF:g}",
            holds=_monotone(at_peak, decreasing=True) and closed < ROUND_OFF,
            values={
                "closed_form_difference_Nm": closed,
                **{f"my_at_peak_{r.name}_Nm": v for r, v in zip(angle, at_peak, strict=True)},
            },
        )
    )

    # Fig. 10 -----------------------------------------------------------------------
    fz0 = plane[0].total.force[:, 2]
    dfz = max(float(np.max(np.abs(r.total.force[:, 2] - fz0))) for r in plane)
    add(
        Claim(
            id="fig10-fz",
            figure="10",
            statement="f_z does not depend on the bending-plane angle phi (p. 6).",
            measured=f"largest |f_z(phi) - f_z(0)|: {_fmt(dfz)} N (peak |f_z| {float(np.max(np.abs(fz0))):.3g} N)",
            criterion=f"below {ROUND_OFF:g}",
            holds=dfz < ROUND_OFF,
            values={"max_difference_N": dfz},
        )
    )
    n = len(plane)
    dmz = max(
        float(np.max(np.abs(plane[i].total.moment[:, 2] - plane[n - 1 - i].total.moment[:, 2])))
        for i in range(n)
    )
    mz_peak = max(float(np.max(np.abs(r.total.moment[:, 2]))) for r in plane)
    add(
        Claim(
            id="fig10-mz-supplementary",
            figure="10",
            statement="m_z depends only on the angle between the bending plane and the vertical plane: "
            "m_z(phi) = m_z(pi - phi) (p. 6).",
            measured=f"largest |m_z(phi) - m_z(pi - phi)|: {_fmt(dmz)} N m (peak |m_z| {mz_peak:.4g} N m)",
            criterion=f"below {ROUND_OFF:g}",
            holds=dmz < ROUND_OFF,
            values={"max_difference_Nm": dmz, "peak_mz_Nm": mz_peak},
        )
    )
    odd = 0.0
    for r in plane:
        mirrored = _mirror(r)
        w = base_loading(mirrored.tail, mirrored.trajectory, r.time).total
        odd = max(odd, float(np.max(np.abs(w.moment[:, 2] + r.total.moment[:, 2]))))
    add(
        Claim(
            id="fig10-mz-odd",
            figure="10",
            statement="Bending to the other side of the x-z plane changes the sign of m_z: "
            "m_z(-phi) = -m_z(phi) (p. 6).",
            measured=f"seven extra runs with phi -> -phi: largest |m_z(-phi) + m_z(phi)| = {_fmt(odd)} N m",
            criterion=f"below {ROUND_OFF:g}",
            holds=odd < ROUND_OFF,
            values={"max_difference_Nm": odd},
        )
    )
    f0 = plane[0].inertia.force
    k0 = int(np.argmax(np.abs(f0[:, 0])))
    rot = 0.0
    sx, sy = [], []
    for r in plane:
        phi = r.study.value
        expect_x, expect_y = math.cos(phi) * f0[:, 0], math.sin(phi) * f0[:, 0]
        rot = max(
            rot,
            float(np.max(np.abs(r.inertia.force[:, 0] - expect_x))),
            float(np.max(np.abs(r.inertia.force[:, 1] - expect_y))),
        )
        sx.append(float(r.inertia.force[k0, 0]))
        sy.append(float(r.inertia.force[k0, 1]))
    tiny = 1e-9 * abs(float(f0[k0, 0]))
    below = [r.study.value < math.pi / 2 - 1e-9 for r in plane]
    above = [r.study.value > math.pi / 2 + 1e-9 for r in plane]
    sign0 = math.copysign(1.0, sx[0])
    x_flips = all(v * sign0 > tiny for v, b in zip(sx, below, strict=True) if b) and all(
        v * sign0 < -tiny for v, a in zip(sx, above, strict=True) if a
    )
    inner = [v for r, v in zip(plane, sy, strict=True) if 0.0 < r.study.value < math.pi]
    y_keeps = all(v > tiny for v in inner) or all(v < -tiny for v in inner)
    add(
        Claim(
            id="fig10-fx-fy-signs",
            figure="10",
            statement="Over phi from 0 to pi, f_x changes sign as the bending plane passes the y-z plane "
            "while f_y does not (p. 6; the inertial part: gravity adds the constant -M g to f_x).",
            measured=f"inertial f_x, f_y at t = {plane[0].time[k0]:.3g} s: f_x "
            f"{_list([r.label for r in plane], sx, ' N', 3)}; f_y {_list([r.label for r in plane], sy, ' N', 3)}; "
            f"f_inr(phi) = Rz(phi) f_inr(0) to {_fmt(rot)} N",
            criterion="f_x has opposite signs for phi < pi/2 and phi > pi/2, f_y one sign for 0 < phi < pi, "
            "rotation within 1e-9",
            holds=x_flips and y_keeps and rot < ROUND_OFF,
            values={"max_rotation_difference_N": rot},
        )
    )

    # Fig. 12 -----------------------------------------------------------------------
    pct = [moment_range(r)[1] for r in length]
    dev_pct = max(abs(p - 100.0 * QUARTER_CIRCLE_DROP) for p in pct)
    add(
        Claim(
            id="fig12a-range-constant",
            figure="12a",
            statement="One segment bent to pi/(2L): the moment range is 18.94 % of the fully extended "
            "moment for every L (p. 6).",
            measured=f"range of m_y as % of |m_y(0)|: {_list([r.label for r in length], pct, ' %', 6)}; "
            f"closed form 100 (1 - 8/pi^2) = {100 * QUARTER_CIRCLE_DROP:.4f} % (the formula "
            f"'1 - 4/pi^2' = {100 * (1 - 4 / math.pi**2):.2f} % is a slip; the paper's 18.94 % is right)",
            criterion="every L within 1e-6 percentage points of 100 (1 - 8/pi^2)",
            holds=dev_pct < 1e-6,
            values={
                "max_deviation_pp": dev_pct,
                **{f"range_pct_{r.name}": p for r, p in zip(length, pct, strict=True)},
            },
        )
    )
    ref_l = length[0]
    lin = max(
        float(
            np.max(
                np.abs(r.gravity.moment / r.study.value - ref_l.gravity.moment / ref_l.study.value)
            )
        )
        for r in length
    )
    add(
        Claim(
            id="fig12a-linear",
            figure="12a",
            statement="The moment profiles grow linearly with the tail length at fixed mass (p. 6; "
            "this holds for the gravitational moments the figure shows).",
            measured=f"largest |m_grv(t; L)/L - m_grv(t; 0.3 m)/0.3 m|: {_fmt(lin)} N",
            criterion=f"below {ROUND_OFF:g}",
            holds=lin < ROUND_OFF,
            values={"max_difference_N": lin},
        )
    )
    seg_rng = [moment_range(r) for r in seglen]
    add(
        Claim(
            id="fig12b-shorter-l1",
            figure="12b",
            statement="A shorter first segment gives a greater range of moments (p. 7, conclusion b).",
            measured="range of m_y: "
            + ", ".join(
                f"{_plain(r.label)}: {a:.4g} N m ({p:.4g} %)"
                for r, (a, p) in zip(seglen, seg_rng, strict=True)
            ),
            criterion="ranges strictly decrease as L1 grows",
            holds=_monotone([a for a, _ in seg_rng], decreasing=True),
            values={f"range_Nm_{r.name}": a for r, (a, _) in zip(seglen, seg_rng, strict=True)}
            | {f"range_pct_{r.name}": p for r, (_, p) in zip(seglen, seg_rng, strict=True)},
        )
    )

    # Fig. 13 -----------------------------------------------------------------------
    den_rng = [moment_range(r) for r in density]
    add(
        Claim(
            id="fig13a-tip-mass",
            figure="13a",
            statement="Moving more of the mass toward the tip increases the moment range (p. 7).",
            measured="range of m_y (cases from most tip-heavy to fully tapered): "
            + ", ".join(
                f"{_plain(r.label)}: {a:.4g} N m ({p:.4g} %)"
                for r, (a, p) in zip(density, den_rng, strict=True)
            ),
            criterion="ranges in N m and in % strictly decrease from 50%-to-100% to 100%-to-0%",
            holds=_monotone([a for a, _ in den_rng], True)
            and _monotone([p for _, p in den_rng], True),
            values={f"range_Nm_{r.name}": a for r, (a, _) in zip(density, den_rng, strict=True)}
            | {f"range_pct_{r.name}": p for r, (_, p) in zip(density, den_rng, strict=True)},
        )
    )
    base = [abs(float(r.gravity.moment[0, 1])) for r in density]
    com = 0.0
    for r, b in zip(density, base, strict=True):
        seg = r.study.case.tail.segments[0]
        a0, a1 = seg.density
        z_c = seg.length * (a0 + 2.0 * a1) / (3.0 * (a0 + a1))
        com = max(com, abs(b - seg.mass * r.study.case.tail.gravity * z_c))
    add(
        Claim(
            id="fig13a-taper-baseline",
            figure="13a",
            statement="The more tapered the mass distribution, the greater its effect on the baseline "
            "(straight-tail) moment (p. 7).",
            measured=f"|m_y(0)|: {_list([r.label for r in density], base, ' N m')}; closed form "
            f"M g L (a + 2b)/(3 (a + b)) matched to {_fmt(com)} N m",
            criterion=f"strictly decreasing with taper, closed form within {ROUND_OFF:g}",
            holds=_monotone(base, decreasing=True) and com < ROUND_OFF,
            values={"closed_form_difference_Nm": com},
        )
    )
    split_rng = [moment_range(r) for r in split]
    split_base = [abs(float(r.gravity.moment[0, 1])) for r in split]
    p30, p70 = split_rng[0][1], split_rng[-1][1]
    add(
        Claim(
            id="fig13b-segment2-mass",
            figure="13b",
            statement="More mass in segment 2 increases the moment loading, and the moment range as % of "
            "the fully extended moment is larger for the 30%-70% split than for 70%-30% (p. 7; the paper "
            "withholds the two percentages).",
            measured="|m_y(0)| and range of m_y: "
            + ", ".join(
                f"{_plain(r.label)}: {b:.4g} N m, {a:.4g} N m ({p:.4g} %)"
                for r, b, (a, p) in zip(split, split_base, split_rng, strict=True)
            )
            + f"; 30%-70%: {p30:.2f} %, 70%-30%: {p70:.2f} %",
            criterion="|m_y(0)| strictly decreases from 30%-70% to 70%-30%, and range % (30-70) > range % (70-30)",
            holds=_monotone(split_base, decreasing=True) and p30 > p70,
            values={"range_pct_30_70": p30, "range_pct_70_30": p70}
            | {f"range_Nm_{r.name}": a for r, (a, _) in zip(split, split_rng, strict=True)},
        )
    )
    return claims


# -- closing the loop ----------------------------------------------------------------------
def swing(series: Array) -> float:
    """Largest distance between two values of a vector series.

    Parameters
    ----------
    series : ndarray, shape (n_t, 3)
        A tip path [m], base force [N] or base moment [N m] over time.

    Returns
    -------
    float
        ``max |series(t) - series(t')|`` over all sample pairs, in the series' unit; for a
        series with one non-zero component (m_y of in-plane motion) its range.
    """
    from scipy.spatial.distance import pdist

    return float(np.max(pdist(np.asarray(series, dtype=float))))


#: Paper's own remark on what a higher-fidelity model is for (p. 5 and conclusion (d)).
PAPER_INERTIA_REMARK = (
    "The paper (p. 5): 'a higher accuracy mechanics model of the continuum tail is needed to "
    "more accurately represent the inertial effects of the tail', one 'that accounts for the "
    "specific actuation mechanism used, with inputs specifying cable or rod displacements'; and "
    "conclusion (d): 'a higher fidelity mechanics model is required for further analysis of the "
    "inertial effects'. The forward model here is such a model: its differences from the "
    "prescribed motion and loading (the core's sag under gravity, the vibration excited by the "
    "motion, the cables handing over) are effects the prescribed-shape model cannot show."
)


def check_closed_loop(
    loops: Mapping[str, ClosedLoop], *, figure: str = "fig_closed_loop"
) -> list[Claim]:
    """Measure how closely the forward model follows each prescribed paper mode.

    Parameters
    ----------
    loops : mapping of str to ClosedLoop
        Mode name (``"M1"``) -> :func:`tailload.results.closed_loop.close_loop` result.
    figure : str
        Stored as :attr:`Claim.figure`: the stem of the figure the checks belong to.

    Returns
    -------
    list of Claim
        One check per mode, id ``loop-<mode>``. ``values`` holds, forward minus
        prescribed, ``tip_rms_m``, ``tip_max_m``, ``force_rms_N``, ``force_max_N``,
        ``moment_rms_Nm``, ``moment_max_Nm`` (RMS over time of the vector norm, as
        :meth:`ClosedLoop.summary`), the swings of the prescribed series
        ``tip_swing_m``, ``force_swing_N``, ``moment_swing_Nm`` (:func:`swing`) and the
        ratios ``*_pct`` [%].

    Notes
    -----
    Holds when each of the three RMS differences is below :data:`LOOP_TOLERANCE` of
    the swing of the prescribed series.
    """
    checks = []
    for mode, loop in loops.items():
        s = loop.summary()
        tip_sw = swing(loop.prescribed_tip)
        force_sw = swing(loop.prescribed_base_force)
        moment_sw = swing(loop.prescribed_base_moment)
        pct = {
            "tip": 100.0 * s["tip_rms"] / tip_sw,
            "force": 100.0 * s["force_rms"] / force_sw,
            "moment": 100.0 * s["moment_rms"] / moment_sw,
        }
        settings = loop.actuated.simulation
        span = float(loop.actuated.case.trajectory.durations[0])
        limit = 100.0 * LOOP_TOLERANCE
        checks.append(
            Claim(
                id=f"loop-{mode}",
                figure=figure,
                statement=f"Forward model driven by the required actuation follows the prescribed motion: "
                f"mode {mode} ({span:g} s spans), the servo displacements the prescribed shape needs fed "
                f"open loop ({loop.control} control) to the forward Cosserat rod (tailload's check, "
                "the paper makes no claim on it).",
                measured=f"forward - prescribed, RMS over {loop.time.size} samples {settings.time_step * 1e3:g} ms apart: "
                f"tip {1e3 * s['tip_rms']:.2f} mm ({pct['tip']:.2f} % of the {tip_sw:.3f} m tip swing; "
                f"largest {1e3 * s['tip_max']:.2f} mm), base force {s['force_rms']:.4f} N ({pct['force']:.2f} % "
                f"of the {force_sw:.3f} N swing; largest {s['force_max']:.4f} N), base moment "
                f"{s['moment_rms']:.4f} N m ({pct['moment']:.2f} % of the {moment_sw:.3f} N m m_y swing; "
                f"largest {s['moment_max']:.4f} N m)",
                criterion=f"each RMS below {limit:g} % of the swing of the prescribed series (largest "
                "distance between two of its values)",
                holds=all(p < limit for p in pct.values()),
                values={
                    "tip_rms_m": s["tip_rms"],
                    "tip_max_m": s["tip_max"],
                    "tip_swing_m": tip_sw,
                    "force_rms_N": s["force_rms"],
                    "force_max_N": s["force_max"],
                    "force_swing_N": force_sw,
                    "moment_rms_Nm": s["moment_rms"],
                    "moment_max_Nm": s["moment_max"],
                    "moment_swing_Nm": moment_sw,
                    "tip_pct": pct["tip"],
                    "force_pct": pct["force"],
                    "moment_pct": pct["moment"],
                },
            )
        )
    return checks

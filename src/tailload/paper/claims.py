"""The paper's claims, a registry of small measuring functions on computed study runs.

Every claim of the paper is one function registered once with :func:`claim`, which
records its id, figure, statement, criterion and, for a claim that holds by
construction of the model or of the study, why (:data:`CLAIMS`, in the order of the
paper's figures). :func:`check_claims` runs every registered function on the computed
studies (:mod:`tailload.paper.studies`), with a few extra engine runs where a claim
needs them (an independent gravity/inertia split, exact span averages, mirrored
bending planes, segment 2 held straight, the required actuation); each returns
:class:`Measured` (text, verdict, key numbers), and each :class:`Claim` carries all of
it. Claims are measured over the whole profile of every case, never at one instant.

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
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from tailload.cases.tail_case import Case
from tailload.model.kinematics import compute_kinematics
from tailload.model.loading import Wrench, base_loading
from tailload.model.trajectory import FunctionTrajectory, WaypointTrajectory
from tailload.paper.studies import CaseRun, StudyRun

if TYPE_CHECKING:
    from tailload.results.closed_loop import ClosedLoop

__all__ = [
    "ROUND_OFF",
    "QUARTER_CIRCLE_DROP",
    "LOOP_TOLERANCE",
    "SHAPE_CORRELATION",
    "SEGMENT1_CORRELATION",
    "Claim",
    "Measured",
    "Evidence",
    "ClaimSpec",
    "CLAIMS",
    "claim",
    "moment_range",
    "tip_path",
    "required_displacement",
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
#: falls by 1 - 8/pi^2 = 0.18943 (the paper's 18.94 %; "1 - 4/pi^2", as it is sometimes
#: written, is 59.47 %: a slip).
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
    construction : str
        Why the claim holds by construction of the model or of the study (an
        identity the equations or the case files impose, which a correct engine
        cannot miss); empty for a claim that is a finding.
    """

    id: str
    figure: str
    statement: str
    measured: str
    criterion: str
    holds: bool
    values: dict[str, float] = field(default_factory=dict)
    construction: str = ""

    @property
    def verdict(self) -> str:
        """``"holds"`` or ``"does not hold"``."""
        return "holds" if self.holds else "does not hold"

    @property
    def by_construction(self) -> bool:
        """True if the claim holds by construction (:attr:`construction` says why)."""
        return bool(self.construction)


@dataclass(frozen=True, slots=True, kw_only=True)
class Measured:
    """What a claim's measuring function returns.

    Attributes
    ----------
    measured : str
        What was measured, with numbers and units.
    holds : bool
        Whether the criterion is met.
    values : dict of str to float
        The key numbers, units in the key names.
    """

    measured: str
    holds: bool
    values: dict[str, float]


@dataclass(frozen=True, slots=True)
class Evidence:
    """The computed studies a claim is measured on, with shared extra runs cached.

    Attributes
    ----------
    runs : mapping of str to StudyRun
        Every study of ``STUDY_NAMES``, computed.
    gauss_nodes : int
        Gauss-Legendre nodes per span for exact span means.
    """

    runs: Mapping[str, StudyRun]
    gauss_nodes: int = 48
    _cache: dict[str, object] = field(default_factory=dict, repr=False, compare=False)

    def study(self, name: str) -> tuple[CaseRun, ...]:
        """The case runs of one study."""
        return self.runs[name].runs

    def dynamic(self) -> list[CaseRun]:
        """Every case whose loading the paper shows in full (modes, speed, bending plane)."""
        return [*self.study("modes"), *self.study("speed"), *self.study("bending-plane")]


MeasureFunction = Callable[[Evidence], Measured]


@dataclass(frozen=True, slots=True, kw_only=True)
class ClaimSpec:
    """A registered claim: what the paper says and how it is measured.

    Attributes
    ----------
    id, figure, statement, criterion, construction : str
        As :class:`Claim`.
    measure : callable
        ``measure(evidence) -> Measured``.
    """

    id: str
    figure: str
    statement: str
    criterion: str
    construction: str
    measure: MeasureFunction

    def check(self, evidence: Evidence) -> Claim:
        """Measure the claim on ``evidence``."""
        m = self.measure(evidence)
        return Claim(
            id=self.id,
            figure=self.figure,
            statement=self.statement,
            measured=m.measured,
            criterion=self.criterion,
            holds=bool(m.holds),
            values=dict(m.values),
            construction=self.construction,
        )


#: Every claim of the paper, by id, in the order of the paper's figures.
CLAIMS: dict[str, ClaimSpec] = {}


def claim(
    *, id: str, figure: str, statement: str, criterion: str, construction: str = ""
) -> Callable[[MeasureFunction], MeasureFunction]:
    """Register a claim's measuring function in :data:`CLAIMS`.

    Parameters
    ----------
    id : str
        Unique, stable identifier.
    figure : str
        The paper's figure (``"10"``, ``"12a"``).
    statement : str
        The claim, in the paper's words or close to them, with its page.
    criterion : str
        How "holds" is decided.
    construction : str
        Why the claim holds by construction, if it does (empty for a finding).

    Raises
    ------
    ValueError
        If ``id`` is already registered or a text field is empty.
    """
    if id in CLAIMS:
        raise ValueError(f"claim id: {id!r} is registered twice")
    for name, text in (("id", id), ("figure", figure), ("statement", statement)):
        if not text.strip():
            raise ValueError(f"claim {name}: must not be empty")
    if not criterion.strip():
        raise ValueError("claim criterion: must not be empty")

    def register(measure: MeasureFunction) -> MeasureFunction:
        CLAIMS[id] = ClaimSpec(
            id=id,
            figure=figure,
            statement=statement,
            criterion=criterion,
            construction=construction,
            measure=measure,
        )
        return measure

    return register


def check_claims(runs: Mapping[str, StudyRun], *, gauss_nodes: int = 48) -> list[Claim]:
    """Measure every registered claim about the paper's studies.

    Parameters
    ----------
    runs : mapping of str to StudyRun
        The computed studies, keyed by study name (all of ``STUDY_NAMES``).
    gauss_nodes : int
        Gauss-Legendre nodes per span for the exact span means.

    Returns
    -------
    list of Claim
        One per entry of :data:`CLAIMS`, in its order (the paper's figures).
    """
    evidence = Evidence(runs=runs, gauss_nodes=gauss_nodes)
    return [spec.check(evidence) for spec in CLAIMS.values()]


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


# -- Fig. 7 --------------------------------------------------------------------------------
@claim(
    id="fig7-in-plane",
    figure="7",
    statement="Motion in the vertical x-z plane: all components other than f_x, f_z and m_y "
    "are zero (p. 4, Fig. 7).",
    criterion=f"below {ROUND_OFF:g}",
    construction="every cross-section moves in the x-z plane and gravity lies in it, so f_y, m_x "
    "and m_z vanish identically",
)
def _fig7_in_plane(ev: Evidence) -> Measured:
    modes = ev.study("modes")
    off = max(
        float(np.max(np.abs(np.column_stack([r.total.force[:, 1], r.total.moment[:, [0, 2]]]))))
        for r in modes
    )
    peak = max(float(np.max(np.abs(r.total.force))) for r in modes)
    return Measured(
        measured=f"largest |f_y|, |m_x|, |m_z| over S1, M1-M4: {_fmt(off)} N or N m "
        f"(peak |f| {peak:.4g} N)",
        holds=off < ROUND_OFF,
        values={"max_out_of_plane": off},
    )


_FIG7_KEYS = (("fx", "force", 0), ("fz", "force", 2), ("my", "moment", 1))
#: Our criterion for "similar shapes": the Pearson correlation over the whole profile.
SHAPE_CORRELATION = 0.9
#: Our criterion for "segment 1 controls the motion": correlation with segment 1 alone.
SEGMENT1_CORRELATION = 0.95


def _profile(w: Wrench, field_name: str, index: int) -> Array:
    """A base-wrench component minus its straight-tail value, over the whole motion."""
    series = np.asarray(getattr(w, field_name)[:, index], dtype=float)
    return series - series[0]


def _correlation(a: Array, b: Array) -> float:
    return float(np.corrcoef(a, b)[0, 1])


@claim(
    id="fig7-similar-shapes",
    figure="7",
    statement="Regardless of the segment curvature magnitudes or the relative signs between the two "
    "segments, the force and moment loading profiles all have similar shapes (p. 4, Fig. 7).",
    criterion=f"over the whole 5 s profile, the Pearson correlation of f_x, f_z and m_y (each minus "
    f"its straight value) of every mode with that of S1 is at least {SHAPE_CORRELATION:g} (ours; the "
    "paper gives no measure)",
)
def _fig7_similar_shapes(ev: Evidence) -> Measured:
    modes = ev.study("modes")
    ref = modes[0]
    values: dict[str, float] = {}
    parts = []
    for key, fld, idx in _FIG7_KEYS:
        a = _profile(ref.total, fld, idx)
        cs = [_correlation(a, _profile(r.total, fld, idx)) for r in modes[1:]]
        values |= {f"correlation_{key}_{r.name}": c for r, c in zip(modes[1:], cs, strict=True)}
        parts.append(
            f"{key}: " + ", ".join(f"{r.name} {c:.4f}" for r, c in zip(modes[1:], cs, strict=True))
        )
    low = min(values.values())
    values["min_correlation"] = low
    return Measured(
        measured="correlation with S1 over the whole profile, "
        + "; ".join(parts)
        + f" (lowest {low:.4f})",
        holds=low >= SHAPE_CORRELATION,
        values=values,
    )


def _segment1_only(run: CaseRun) -> Wrench:
    """Base wrench of a two-segment case with segment 2 held straight (beta_2 = gamma_2 = 0)."""
    case = run.study.case
    wp = np.array(case.trajectory.waypoints, dtype=float)
    wp[1:] = 0.0
    traj = WaypointTrajectory(durations=case.trajectory.durations, waypoints=wp)
    return base_loading(case.tail, traj, run.time).total


@claim(
    id="fig7-segment1-dominates",
    figure="7",
    statement="The segment 1 bending controls the overall tail motion, whereas the segment 2 bending "
    "is a perturbation of this loading (p. 4, Fig. 7).",
    criterion=f"over the whole profile, f_x, f_z and m_y (minus the straight values) of M1-M4 "
    f"correlate at least {SEGMENT1_CORRELATION:g} with the same mode run with segment 2 held straight "
    "(ours; the size of the perturbation is reported, not judged)",
)
def _fig7_segment1(ev: Evidence) -> Measured:
    modes = ev.study("modes")[1:]
    values: dict[str, float] = {}
    corr, share = [], []
    for r in modes:
        alone = _segment1_only(r)
        for key, fld, idx in _FIG7_KEYS:
            full, one = _profile(r.total, fld, idx), _profile(alone, fld, idx)
            c = _correlation(full, one)
            p = float(np.sqrt(np.mean((full - one) ** 2) / np.mean(full**2)))
            values[f"correlation_{key}_{r.name}"] = c
            values[f"perturbation_{key}_{r.name}"] = p
            corr.append(c)
            share.append((p, r.name, key))
    low = min(corr)
    values["min_correlation"] = low
    big = max(share)
    per_mode = ", ".join(
        f"{r.name} {100 * max(values[f'perturbation_{k}_{r.name}'] for k, _, _ in _FIG7_KEYS):.0f} %"
        for r in modes
    )
    return Measured(
        measured=f"four extra runs with segment 2 straight: lowest correlation with the full mode "
        f"{low:.4f}; segment 2's share (RMS of the difference over RMS of the full profile, largest "
        f"component): {per_mode}; largest {100 * big[0]:.0f} % ({big[2]} of {big[1]}): segment 2 "
        "changes the size of the loading much more than its shape",
        holds=low >= SEGMENT1_CORRELATION,
        values=values,
    )


# -- Fig. 8 --------------------------------------------------------------------------------
@claim(
    id="fig8-gravity-duration",
    figure="8",
    statement="The gravitational loading depends only on the path: identical for total "
    "spans of 3, 4, 5, 6 and 7 s against normalised time (Fig. 8a-c).",
    criterion=f"both below {ROUND_OFF:g}",
    construction="the gravitational loading (Eq. 4) depends on the shape only, and the five cases "
    "follow the same path in normalised time",
)
def _fig8_gravity_duration(ev: Evidence) -> Measured:
    speed = ev.study("speed")
    ref = speed[0]
    dg_f = max(float(np.max(np.abs(r.gravity.force - ref.gravity.force))) for r in speed)
    dg_m = max(float(np.max(np.abs(r.gravity.moment - ref.gravity.moment))) for r in speed)
    grid = max(float(np.max(np.abs(r.time / r.duration - ref.time / ref.duration))) for r in speed)
    return Measured(
        measured=f"largest difference from the 3 s case: force {_fmt(dg_f)} N, moment {_fmt(dg_m)} N m "
        f"(normalised grids agree to {_fmt(grid)})",
        holds=max(dg_f, dg_m) < ROUND_OFF,
        values={"max_force_difference_N": dg_f, "max_moment_difference_Nm": dg_m},
    )


@claim(
    id="fig8-inertia-speed",
    figure="8",
    statement="The inertial effects grow as the span gets shorter (greater accelerations) "
    "(Fig. 8d-f). Our sharper check: the inertial wrench is quadratic in the rates, so "
    "T^2 f_inr(t/T) is the same for every T.",
    criterion="peaks strictly decrease with T and the T^2 scaling holds to 1e-9",
    construction="the five cases are one path run at five speeds, and the inertial wrench (Eq. 5) "
    "is quadratic in the rates, so it scales as 1/T^2",
)
def _fig8_inertia_speed(ev: Evidence) -> Measured:
    speed = ev.study("speed")
    ref = speed[0]
    peaks = [float(np.max(np.abs(r.inertia.force[:, 0]))) for r in speed]
    scaled = max(
        float(np.max(np.abs(r.duration**2 * r.inertia.force - ref.duration**2 * ref.inertia.force)))
        / float(np.max(np.abs(ref.duration**2 * ref.inertia.force)))
        for r in speed
    )
    return Measured(
        measured=f"peak |f_x inertial|: {_list([r.label for r in speed], peaks, ' N')}; "
        f"largest relative difference of T^2 f_inr between durations {_fmt(scaled)}",
        holds=_monotone(peaks, decreasing=True) and scaled < 1e-9,
        values={
            "max_relative_T2_difference": scaled,
            **{f"peak_fx_inertia_{r.name}_N": p for r, p in zip(speed, peaks, strict=True)},
        },
    )


@claim(
    id="fig8-sum",
    figure="8",
    statement="The gravitational and inertial base loadings add up to the total base loading "
    "(p. 5, 'secondary verification').",
    criterion=f"both below {ROUND_OFF:g}",
    construction="the loading equations are linear in their sources, so gravity-only plus "
    "inertia-only is the total",
)
def _fig8_sum(ev: Evidence) -> Measured:
    dynamic = ev.dynamic()
    split_err = max(
        max(
            float(np.max(np.abs(r.total.force - r.gravity.force - r.inertia.force))),
            float(np.max(np.abs(r.total.moment - r.gravity.moment - r.inertia.moment))),
        )
        for r in dynamic
    )
    indep = max(_independent_split(r) for r in dynamic)
    return Measured(
        measured=f"independent runs (gravity from a sequence of statics, inertia from a "
        f"gravity-free tail) vs the total, all {len(dynamic)} dynamic cases: largest difference "
        f"{_fmt(indep)} N or N m; the engine's own split: {_fmt(split_err)}",
        holds=max(indep, split_err) < ROUND_OFF,
        values={"max_difference_independent": indep, "max_difference_split": split_err},
    )


@claim(
    id="fig8-mean-inertia",
    figure="8",
    statement="The average of the inertial force and moment over each time span is zero: "
    "every span starts and ends at rest (p. 5).",
    criterion=f"Gauss means below {ROUND_OFF:g}",
    construction="the inertial wrench is the rate of change of the tail's momentum about the fixed "
    "base, which is zero at both ends of a rest-to-rest span",
)
def _fig8_mean_inertia(ev: Evidence) -> Measured:
    dynamic = ev.dynamic()
    nodes = ev.gauss_nodes
    means = [span_means(r, nodes=nodes) for r in dynamic]
    fg = max(float(np.max(np.abs(m["force_gauss"]))) for m in means)
    mg = max(float(np.max(np.abs(m["moment_gauss"]))) for m in means)
    fs = max(float(np.max(np.abs(m["force_simpson"]))) for m in means)
    ms = max(float(np.max(np.abs(m["moment_simpson"]))) for m in means)
    err = max(
        max(
            float(np.max(np.abs(m["force_simpson"] - m["force_gauss"]))),
            float(np.max(np.abs(m["moment_simpson"] - m["moment_gauss"]))),
        )
        for m in means
    )
    peak_f = max(float(np.max(np.abs(r.inertia.force))) for r in dynamic)
    peak_m = max(float(np.max(np.abs(r.inertia.moment))) for r in dynamic)
    return Measured(
        measured=f"largest |span mean| over {len(dynamic)} cases x 2 spans, Gauss-Legendre "
        f"({nodes} nodes/span, exact to round-off): force {_fmt(fg)} N, moment {_fmt(mg)} N m "
        f"(peaks {peak_f:.3g} N, {peak_m:.3g} N m); Simpson on the plotted grid: {_fmt(fs)} N, "
        f"{_fmt(ms)} N m, i.e. Simpson's discretisation error is {_fmt(err)}",
        holds=max(fg, mg) < ROUND_OFF,
        values={
            "max_mean_force_N": fg,
            "max_mean_moment_Nm": mg,
            "max_mean_force_simpson_N": fs,
            "max_mean_moment_simpson_Nm": ms,
            "simpson_error": err,
        },
    )


# -- Fig. 9 and conclusion (a) ----------------------------------------------------------------
@claim(
    id="fig9-time-invariant",
    figure="9",
    statement="Gravity only: all components other than m_y are time invariant (p. 5).",
    criterion=f"below {ROUND_OFF:g}",
    construction="gravity is -M g along x whatever the shape, and in-plane shapes give no m_x or m_z",
)
def _fig9_time_invariant(ev: Evidence) -> Measured:
    dev = 0.0
    for r in ev.study("bending-angle"):
        w = r.gravity
        mass, g = r.study.case.tail.mass, r.study.case.tail.gravity
        dev = max(
            dev,
            float(np.max(np.abs(w.force[:, 0] + mass * g))),
            float(np.max(np.abs(w.force[:, 1:]))),
            float(np.max(np.abs(w.moment[:, [0, 2]]))),
        )
    return Measured(
        measured=f"largest deviation of f_x from -M g and of f_y, f_z, m_x, m_z from 0: {_fmt(dev)} N or N m",
        holds=dev < ROUND_OFF,
        values={"max_deviation": dev},
    )


@claim(
    id="fig9-magnitude",
    figure="9",
    statement="The largest bending-moment magnitude decreases as the bending angle increases: "
    "the moment arm of the centre of mass shrinks (p. 5).",
    criterion=f"strictly decreasing, closed form within {ROUND_OFF:g}",
)
def _fig9_magnitude(ev: Evidence) -> Measured:
    angle, length = ev.study("bending-angle"), ev.study("length")
    # over the whole profile: the smallest |m_y| (reached at the largest bend, t = 2.5 s)
    low = [float(np.min(np.abs(r.gravity.moment[:, 1]))) for r in angle]
    when = [float(r.time[int(np.argmin(np.abs(r.gravity.moment[:, 1])))]) for r in angle]
    closed = 0.0
    for r in angle + length:
        tail = r.study.case.tail
        theta = r.curvature[:, 0, 0] * tail.length
        exact = _uniform_arc_moment(theta, tail.mass, tail.length, tail.gravity)
        closed = max(closed, float(np.max(np.abs(r.gravity.moment[:, 1] - exact))))
    at = sorted(set(when))
    return Measured(
        measured=f"|m_y| at the largest bend (the smallest |m_y| over the whole profile, reached at "
        f"t = {', '.join(f'{t:g}' for t in at)} s): {_list([r.label for r in angle], low, ' N m')}; "
        f"closed form -M g L (1 - cos theta)/theta^2 matched over the whole profile to {_fmt(closed)} N m "
        "(Figs. 9, 12a)",
        holds=_monotone(low, decreasing=True) and closed < ROUND_OFF,
        values={
            "closed_form_difference_Nm": closed,
            **{f"my_at_peak_{r.name}_Nm": v for r, v in zip(angle, low, strict=True)},
        },
    )


@claim(
    id="concl-a-straight-largest",
    figure="9",
    statement="Conclusion (a): the fully extended tail gives the largest gravitational moment "
    "magnitude |m_y|, so gravity cannot raise |m_y| from a straight tail and a non-straight "
    "reference configuration should be used (pp. 5-6, 7).",
    criterion="in every one of the 45 cases, the largest gravitational |m_y| over the whole profile "
    "is the straight tail's, to 1e-12 relative",
    construction="m_y^grv = -g int rho z ds and z(s) <= s, with equality only for a straight tail: "
    "no bent shape can exceed the straight moment",
)
def _concl_a(ev: Evidence) -> Measured:
    grav, total = [], []
    for sr in ev.runs.values():
        for r in sr.runs:
            g = np.abs(r.gravity.moment[:, 1])
            t = np.abs(r.total.moment[:, 1])
            grav.append(float(np.max(g) / g[0]))
            total.append((float(np.max(t) / t[0]), r.name, sr.name))
    top = max(total)
    return Measured(
        measured=f"largest gravitational |m_y| over the profile / straight |m_y|, all {len(grav)} "
        f"cases: at most {max(grav):.15g}; with inertia (total m_y) the peak exceeds the straight "
        f"value by up to {100 * (top[0] - 1):.2f} % ({top[2]} {_plain(top[1])}): only inertia can "
        "raise |m_y| beyond the straight tail's, as the paper notes",
        holds=max(grav) <= 1.0 + 1e-12,
        values={"max_ratio_gravity": max(grav), "max_ratio_total": top[0]},
    )


# -- Fig. 10 -------------------------------------------------------------------------------
@claim(
    id="fig10-fz",
    figure="10",
    statement="f_z does not depend on the bending-plane angle phi (p. 6).",
    criterion=f"below {ROUND_OFF:g}",
    construction="turning the bending plane about z turns the whole motion about z, which leaves "
    "z-components unchanged (gravity has none along z)",
)
def _fig10_fz(ev: Evidence) -> Measured:
    plane = ev.study("bending-plane")
    fz0 = plane[0].total.force[:, 2]
    dfz = max(float(np.max(np.abs(r.total.force[:, 2] - fz0))) for r in plane)
    return Measured(
        measured=f"largest |f_z(phi) - f_z(0)|: {_fmt(dfz)} N (peak |f_z| {float(np.max(np.abs(fz0))):.3g} N)",
        holds=dfz < ROUND_OFF,
        values={"max_difference_N": dfz},
    )


@claim(
    id="fig10-mz-supplementary",
    figure="10",
    statement="m_z depends only on the angle between the bending plane and the vertical plane: "
    "m_z(phi) = m_z(pi - phi) (p. 6).",
    criterion=f"below {ROUND_OFF:g}",
    construction="phi and pi - phi are mirror images about the y-z plane, a reflection that keeps m_z",
)
def _fig10_mz_supplementary(ev: Evidence) -> Measured:
    plane = ev.study("bending-plane")
    n = len(plane)
    dmz = max(
        float(np.max(np.abs(plane[i].total.moment[:, 2] - plane[n - 1 - i].total.moment[:, 2])))
        for i in range(n)
    )
    mz_peak = max(float(np.max(np.abs(r.total.moment[:, 2]))) for r in plane)
    return Measured(
        measured=f"largest |m_z(phi) - m_z(pi - phi)|: {_fmt(dmz)} N m (peak |m_z| {mz_peak:.4g} N m)",
        holds=dmz < ROUND_OFF,
        values={"max_difference_Nm": dmz, "peak_mz_Nm": mz_peak},
    )


@claim(
    id="fig10-mz-out-of-plane",
    figure="10",
    statement="The greater the out-of-plane bending, the greater the torsional moment m_z, a "
    "positive rolling moment on the robot for bending planes 0 < phi < pi (p. 6).",
    criterion=f"over the whole profile: the peak of m_z strictly increases with |sin phi| (0, pi/6, "
    f"pi/3, pi/2), m_z > 0 at every sample strictly inside the motion for 0 < phi < pi, and "
    f"|m_z| < {ROUND_OFF:g} for phi = 0 and pi",
)
def _fig10_mz_out_of_plane(ev: Evidence) -> Measured:
    plane = ev.study("bending-plane")
    peaks = [float(np.max(r.total.moment[:, 2])) for r in plane]
    inside = [r for r in plane if 1e-9 < r.study.value < math.pi - 1e-9]
    lowest = min(float(np.min(r.total.moment[1:-1, 2])) for r in inside)
    edge = max(float(np.max(np.abs(r.total.moment[:, 2]))) for r in plane if r not in inside)
    half = [p for r, p in zip(plane, peaks, strict=True) if r.study.value <= math.pi / 2 + 1e-9]
    other = [p for r, p in zip(plane, peaks, strict=True) if r.study.value >= math.pi / 2 - 1e-9]
    rising = _monotone(half, decreasing=False) and _monotone(other, decreasing=True)
    return Measured(
        measured=f"peak m_z over the profile: {_list([r.label for r in plane], peaks, ' N m')}; "
        f"smallest m_z inside the motion for 0 < phi < pi: {_fmt(lowest)} N m (positive: a positive "
        f"rolling moment); phi = 0, pi: |m_z| <= {_fmt(edge)} N m",
        holds=rising and lowest > 0.0 and edge < ROUND_OFF,
        values={
            "min_mz_inside_Nm": lowest,
            "max_abs_mz_in_plane_Nm": edge,
            **{f"peak_mz_{r.name}_Nm": p for r, p in zip(plane, peaks, strict=True)},
        },
    )


@claim(
    id="fig10-mz-odd",
    figure="10",
    statement="Bending to the other side of the x-z plane changes the sign of m_z: "
    "m_z(-phi) = -m_z(phi) (p. 6).",
    criterion=f"below {ROUND_OFF:g}",
    construction="phi -> -phi is the mirror image about the x-z plane, a reflection that reverses m_z",
)
def _fig10_mz_odd(ev: Evidence) -> Measured:
    odd = 0.0
    for r in ev.study("bending-plane"):
        mirrored = _mirror(r)
        w = base_loading(mirrored.tail, mirrored.trajectory, r.time).total
        odd = max(odd, float(np.max(np.abs(w.moment[:, 2] + r.total.moment[:, 2]))))
    return Measured(
        measured=f"seven extra runs with phi -> -phi: largest |m_z(-phi) + m_z(phi)| = {_fmt(odd)} N m",
        holds=odd < ROUND_OFF,
        values={"max_difference_Nm": odd},
    )


@claim(
    id="fig10-fx-fy-signs",
    figure="10",
    statement="Over phi from 0 to pi, f_x changes sign as the bending plane passes the y-z plane "
    "while f_y does not (p. 6; the inertial part: gravity adds the constant -M g to f_x).",
    criterion="over the whole profile: the inertial f_x has the sign of the phi = 0 case for "
    "phi < pi/2 and the opposite sign for phi > pi/2, f_y one sign for all 0 < phi < pi at every "
    "sample, rotation within 1e-9",
)
def _fig10_fx_fy_signs(ev: Evidence) -> Measured:
    plane = ev.study("bending-plane")
    f0 = plane[0].inertia.force
    rot = 0.0
    for r in plane:
        phi = r.study.value
        rot = max(
            rot,
            float(np.max(np.abs(r.inertia.force[:, 0] - math.cos(phi) * f0[:, 0]))),
            float(np.max(np.abs(r.inertia.force[:, 1] - math.sin(phi) * f0[:, 0]))),
        )
    # samples where the phi = 0 case's inertial f_x is clearly non-zero
    live = np.abs(f0[:, 0]) > 1e-6 * float(np.max(np.abs(f0[:, 0])))
    ref = np.sign(f0[live, 0])
    x_same, x_flip, y_sign = [], [], []
    for r in plane:
        phi = r.study.value
        sx = np.sign(r.inertia.force[live, 0]) * ref
        sy = np.sign(r.inertia.force[live, 1]) * ref
        if phi < math.pi / 2 - 1e-9:
            x_same.append(bool(np.all(sx > 0)))
        elif phi > math.pi / 2 + 1e-9:
            x_flip.append(bool(np.all(sx < 0)))
        if 1e-9 < phi < math.pi - 1e-9:
            y_sign.append(bool(np.all(sy > 0)))
    x_ok = all(x_same) and all(x_flip)
    y_ok = all(y_sign)
    return Measured(
        measured=f"inertial f_x at all {int(live.sum())} samples where it is non-zero: same sign as "
        f"phi = 0 for phi < pi/2 {'in every case' if all(x_same) else 'NOT in every case'}, opposite "
        f"for phi > pi/2 {'in every case' if all(x_flip) else 'NOT in every case'}; inertial f_y "
        f"{'keeps one sign' if y_ok else 'changes sign'} over 0 < phi < pi; "
        f"f_inr(phi) = Rz(phi) f_inr(0) to {_fmt(rot)} N",
        holds=x_ok and y_ok and rot < ROUND_OFF,
        values={"max_rotation_difference_N": rot},
    )


# -- Figs. 11-12 and conclusion (b) ------------------------------------------------------------
@claim(
    id="fig12a-range-constant",
    figure="12a",
    statement="One segment bent to pi/(2L): the moment range is 18.94 % of the fully extended "
    "moment for every L (p. 6).",
    criterion="every L within 1e-6 percentage points of 100 (1 - 8/pi^2)",
    construction="at fixed mass and bending angle the shapes are scaled copies, so the moment "
    "scales with L and its range in % does not change",
)
def _fig12a_range(ev: Evidence) -> Measured:
    length = ev.study("length")
    pct = [moment_range(r)[1] for r in length]
    dev_pct = max(abs(p - 100.0 * QUARTER_CIRCLE_DROP) for p in pct)
    return Measured(
        measured=f"range of m_y as % of |m_y(0)|: {_list([r.label for r in length], pct, ' %', 6)}; "
        f"closed form 100 (1 - 8/pi^2) = {100 * QUARTER_CIRCLE_DROP:.4f} % (the formula "
        f"'1 - 4/pi^2' = {100 * (1 - 4 / math.pi**2):.2f} % is a slip; the paper's 18.94 % is right)",
        holds=dev_pct < 1e-6,
        values={
            "max_deviation_pp": dev_pct,
            **{f"range_pct_{r.name}": p for r, p in zip(length, pct, strict=True)},
        },
    )


@claim(
    id="fig12a-linear",
    figure="12a",
    statement="The moment profiles grow linearly with the tail length at fixed mass (p. 6; "
    "this holds for the gravitational moments the figure shows).",
    criterion=f"below {ROUND_OFF:g}",
    construction="scaled copies of one shape at fixed mass: every moment arm scales with L",
)
def _fig12a_linear(ev: Evidence) -> Measured:
    length = ev.study("length")
    ref = length[0]
    lin = max(
        float(
            np.max(np.abs(r.gravity.moment / r.study.value - ref.gravity.moment / ref.study.value))
        )
        for r in length
    )
    return Measured(
        measured=f"largest |m_grv(t; L)/L - m_grv(t; 0.3 m)/0.3 m|: {_fmt(lin)} N",
        holds=lin < ROUND_OFF,
        values={"max_difference_N": lin},
    )


@claim(
    id="fig12b-shorter-l1",
    figure="12b",
    statement="A shorter first segment gives a greater range of moments (p. 7, conclusion b).",
    criterion="ranges strictly decrease as L1 grows",
)
def _fig12b(ev: Evidence) -> Measured:
    seglen = ev.study("segment-length")
    rng = [moment_range(r) for r in seglen]
    return Measured(
        measured="range of m_y: "
        + ", ".join(
            f"{_plain(r.label)}: {a:.4g} N m ({p:.4g} %)"
            for r, (a, p) in zip(seglen, rng, strict=True)
        ),
        holds=_monotone([a for a, _ in rng], decreasing=True),
        values={f"range_Nm_{r.name}": a for r, (a, _) in zip(seglen, rng, strict=True)}
        | {f"range_pct_{r.name}": p for r, (_, p) in zip(seglen, rng, strict=True)},
    )


def tip_path(run: CaseRun) -> Array:
    """Tip position [m], ``(n_t, 3)``, base frame, over the whole motion of a case."""
    case = run.study.case
    kin = compute_kinematics(case.tail, case.trajectory, run.time, [case.tail.length])
    return np.asarray(kin.position[:, 0, :])


def _tip_ranges(ev: Evidence) -> list[float]:
    key = "tip_ranges"
    if key not in ev._cache:
        ev._cache[key] = [swing(tip_path(r)) for r in ev.study("segment-length")]
    return ev._cache[key]  # type: ignore[return-value]


@claim(
    id="concl-b-tip-range",
    figure="11b",
    statement="Conclusion (b): a shorter L1 in a two-segment tail provides a greater range of motion "
    "of the tail tip for a given segment 1 bending angle (p. 7; segment-length study, segment 1 "
    "bent to pi/4, segment 2 to pi/2).",
    criterion="the tip's range of motion (largest distance between two tip positions over the "
    "whole profile) strictly decreases as L1 grows",
)
def _concl_b_tip(ev: Evidence) -> Measured:
    seglen = ev.study("segment-length")
    ranges = _tip_ranges(ev)
    return Measured(
        measured="tip range of motion: "
        + _list([r.label for r in seglen], [1e3 * x for x in ranges], " mm", 4),
        holds=_monotone(ranges, decreasing=True),
        values={f"tip_range_m_{r.name}": x for r, x in zip(seglen, ranges, strict=True)},
    )


def required_displacement(run: CaseRun) -> dict[str, float]:
    """What the paper's actuated tail needs for a case's motion, over the whole profile.

    The case's tail and motion on the design of
    :func:`tailload.paper.closed_loop.paper_actuation` (rods on segment 1, cables on
    segment 2, 2 mm steel core), by :func:`tailload.actuated.actuation.required_actuation`.

    Returns
    -------
    dict of str to float
        ``displacement_m``: the largest |actuator displacement| [m];
        ``geometric_m``: the same from the bent shape alone, without the core's axial
        strain (:func:`tailload.actuated.actuation.shape_displacement`) [m];
        ``force_N``: the largest |actuator force| [N].
    """
    from tailload.actuated.actuation import actuators, required_actuation, shape_displacement
    from tailload.paper.closed_loop import paper_actuation

    act = paper_actuation(run.study.case)
    tail = act.case.tail
    req = required_actuation(
        tail,
        act.case.trajectory,
        run.time,
        material=act.material,
        actuation=act.actuation,
        servo=act.servo,
    )
    geometric = shape_displacement(tail, actuators(tail, act.actuation), run.curvature)
    return {
        "displacement_m": float(np.max(np.abs(req.displacement))),
        "geometric_m": float(np.max(np.abs(geometric))),
        "force_N": float(np.max(np.abs(req.force))),
    }


def _trend(values: Sequence[float]) -> str:
    """How a series over growing L1 changes as L1 shrinks."""
    if _monotone(values, decreasing=False):
        return "falls"
    if _monotone(values, decreasing=True):
        return "grows"
    return "is not monotone"


@claim(
    id="concl-b-actuation",
    figure="11b",
    statement="Conclusion (b): a shorter L1 will enable more rapid tail motions due to less "
    "required actuation displacement (p. 7; same study).",
    criterion="the largest actuator displacement over the whole profile strictly decreases as L1 "
    "shrinks (the paper's actuated tail: rods on segment 1, cables on segment 2, the 2 mm steel "
    "core of the closed loop)",
)
def _concl_b_actuation(ev: Evidence) -> Measured:
    seglen = ev.study("segment-length")
    labels = [r.label for r in seglen]
    need = [required_displacement(r) for r in seglen]
    disp = [n["displacement_m"] for n in need]
    geo = [n["geometric_m"] for n in need]
    force = [n["force_N"] for n in need]
    ranges = _tip_ranges(ev)
    per = [d / x for d, x in zip(disp, ranges, strict=True)]
    geo_spread = (max(geo) - min(geo)) / max(geo)
    spread = (max(disp) - min(disp)) / max(disp)
    holds = _monotone(disp, decreasing=False)
    return Measured(
        measured="largest actuator displacement: "
        + _list(labels, [1e3 * d for d in disp], " mm", 5)
        + f" ({_trend(disp)} as L1 shrinks, by {100 * spread:.2g} % over the study); from the bent "
        f"shape alone it is the same for every L1 ({1e3 * geo[0]:.4f} mm, to {_fmt(geo_spread)} relative: "
        "the routing radius times the bending angles L_j beta_j = pi/4 and pi/2, which the study "
        "fixes), the rest is the core's axial strain under the actuator forces. "
        + (
            "A shorter L1 needs less displacement. "
            if holds
            else "A shorter L1 does not need less. "
        )
        + "Per metre of tip range the displacement "
        + _trend(per)
        + " as L1 shrinks ("
        + ", ".join(f"{1e3 * p:.3g}" for p in per)
        + " mm/m); the largest actuator force "
        + _trend(force)
        + " as L1 shrinks ("
        + ", ".join(f"{f:.3g}" for f in force)
        + " N)",
        holds=holds,
        values={f"displacement_m_{r.name}": d for r, d in zip(seglen, disp, strict=True)}
        | {f"geometric_displacement_m_{r.name}": g for r, g in zip(seglen, geo, strict=True)}
        | {f"force_N_{r.name}": f for r, f in zip(seglen, force, strict=True)}
        | {f"displacement_per_tip_range_{r.name}": p for r, p in zip(seglen, per, strict=True)}
        | {"relative_spread": spread, "geometric_relative_spread": geo_spread},
    )


# -- Fig. 13 -------------------------------------------------------------------------------
@claim(
    id="fig13a-tip-mass",
    figure="13a",
    statement="Moving more of the mass toward the tip increases the moment range (p. 7).",
    criterion="ranges in N m and in % strictly decrease from 50%-to-100% to 100%-to-0%",
)
def _fig13a_tip_mass(ev: Evidence) -> Measured:
    density = ev.study("density")
    rng = [moment_range(r) for r in density]
    return Measured(
        measured="range of m_y (cases from most tip-heavy to fully tapered): "
        + ", ".join(
            f"{_plain(r.label)}: {a:.4g} N m ({p:.4g} %)"
            for r, (a, p) in zip(density, rng, strict=True)
        ),
        holds=_monotone([a for a, _ in rng], True) and _monotone([p for _, p in rng], True),
        values={f"range_Nm_{r.name}": a for r, (a, _) in zip(density, rng, strict=True)}
        | {f"range_pct_{r.name}": p for r, (_, p) in zip(density, rng, strict=True)},
    )


@claim(
    id="fig13a-taper-baseline",
    figure="13a",
    statement="The more tapered the mass distribution, the greater its effect on the baseline "
    "(straight-tail) moment (p. 7).",
    criterion=f"strictly decreasing with taper, closed form within {ROUND_OFF:g}",
)
def _fig13a_taper(ev: Evidence) -> Measured:
    density = ev.study("density")
    base = [abs(float(r.gravity.moment[0, 1])) for r in density]
    com = 0.0
    for r, b in zip(density, base, strict=True):
        seg = r.study.case.tail.segments[0]
        a0, a1 = seg.density
        z_c = seg.length * (a0 + 2.0 * a1) / (3.0 * (a0 + a1))
        com = max(com, abs(b - seg.mass * r.study.case.tail.gravity * z_c))
    return Measured(
        measured=f"|m_y(0)|: {_list([r.label for r in density], base, ' N m')}; closed form "
        f"M g L (a + 2b)/(3 (a + b)) matched to {_fmt(com)} N m",
        holds=_monotone(base, decreasing=True) and com < ROUND_OFF,
        values={"closed_form_difference_Nm": com},
    )


@claim(
    id="fig13b-segment2-mass",
    figure="13b",
    statement="More mass in segment 2 increases the moment loading, and the moment range as % of "
    "the fully extended moment is larger for the 30%-70% split than for 70%-30% (p. 7; the paper "
    "withholds the two percentages).",
    criterion="|m_y(0)| strictly decreases from 30%-70% to 70%-30%, and range % (30-70) > range % (70-30)",
)
def _fig13b(ev: Evidence) -> Measured:
    split = ev.study("mass-split")
    rng = [moment_range(r) for r in split]
    base = [abs(float(r.gravity.moment[0, 1])) for r in split]
    p30, p70 = rng[0][1], rng[-1][1]
    return Measured(
        measured="|m_y(0)| and range of m_y: "
        + ", ".join(
            f"{_plain(r.label)}: {b:.4g} N m, {a:.4g} N m ({p:.4g} %)"
            for r, b, (a, p) in zip(split, base, rng, strict=True)
        )
        + f"; 30%-70%: {p30:.2f} %, 70%-30%: {p70:.2f} %",
        holds=_monotone(base, decreasing=True) and p30 > p70,
        values={"range_pct_30_70": p30, "range_pct_70_30": p70}
        | {f"range_Nm_{r.name}": a for r, (a, _) in zip(split, rng, strict=True)},
    )


# -- closing the loop ------------------------------------------------------------------------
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
                f"open loop ({loop.control} control) to the forward Cosserat rod (tailload's check; "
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

"""The studies of Rone & Ben-Tzvi (IDETC 2014), as data: case files plus a small table.

Every case of every study is a case file (TOML, ``docs/case-format.md``) shipped in
this package, so that a user can run, copy or change it (``case_path("modes-M4")``;
``tailload reproduce`` also copies every file to ``<out>/cases/``, e.g.
``tailload run tailload-results/cases/modes-M4.toml --out m4.csv``).
This module holds only what the files cannot: which files form a study, the
legend label of each case, the parameter it varies and which part of the loading
the paper's figure shows (``docs/reproduce.md``, "The studies and their case files").

:func:`run_study` computes a study (base wrench series of every case and the
tail's shape at its largest deformation); it never plots. Plotting lives in
:mod:`tailload.paper.figures`, checking claims in :mod:`tailload.paper.report`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailload.cases.tail_case import Case, load_case
from tailload.model.kinematics import compute_kinematics
from tailload.model.loading import Wrench, base_loading

__all__ = [
    "STUDY_TABLE",
    "STUDY_NAMES",
    "Study",
    "StudyCase",
    "CaseRun",
    "StudyRun",
    "case_path",
    "case_files",
    "load_study",
    "load_studies",
    "run_case",
    "run_study",
    "tail_shape",
]

Array = NDArray[np.float64]
Part = Literal["total", "gravity", "inertia"]

_PI = "\\pi"
#: Legend labels of n pi/6 for n = 0..6 (matplotlib mathtext).
_PI_SIXTHS = (
    "0",
    f"${_PI}/6$",
    f"${_PI}/3$",
    f"${_PI}/2$",
    f"$2{_PI}/3$",
    f"$5{_PI}/6$",
    f"${_PI}$",
)

#: The studies, as data. Each entry: ``name``, ``title``, ``figures`` (paper figure
#: numbers), ``part`` (the loading the figure shows: total or gravity), ``parameter``
#: (what varies, with unit) and ``cases``: (case-file stem, legend label in matplotlib
#: mathtext, numeric value of the parameter).
STUDY_TABLE: tuple[dict[str, object], ...] = (
    {
        "name": "modes",
        "title": "Mode shapes S1 and M1-M4 (Table 2)",
        "figures": ("5", "6", "7"),
        "part": "total",
        "parameter": "mode shape",
        "cases": (
            ("modes-S1", "S1", 0.0),
            ("modes-M1", "M1", 1.0),
            ("modes-M2", "M2", 2.0),
            ("modes-M3", "M3", 3.0),
            ("modes-M4", "M4", 4.0),
        ),
    },
    {
        "name": "speed",
        "title": "Gravity and inertia: S1 over total spans of 3-7 s",
        "figures": ("8",),
        "part": "total",
        "parameter": "total duration T [s]",
        "cases": tuple((f"speed-{T}s", f"$T$ = {T} s", float(T)) for T in (3, 4, 5, 6, 7)),
    },
    {
        "name": "bending-angle",
        "title": "Bending magnitude: theta = beta L from pi/6 to pi (gravity)",
        "figures": ("9",),
        "part": "gravity",
        "parameter": "bending angle theta [rad]",
        "cases": tuple(
            (f"bending-angle-{n}pi6", f"$\\theta$ = {lab}", n * math.pi / 6)
            for n, lab in enumerate(_PI_SIXTHS)
            if n >= 1
        ),
    },
    {
        "name": "bending-plane",
        "title": "Bending plane: phi from 0 to pi, k = pi/(2L)",
        "figures": ("10", "3D"),
        "part": "total",
        "parameter": "bending-plane angle phi [rad]",
        "cases": tuple(
            (f"bending-plane-{n}pi6", f"$\\phi$ = {lab}", n * math.pi / 6)
            for n, lab in enumerate(_PI_SIXTHS)
        ),
    },
    {
        "name": "length",
        "title": "Tail length: one segment, L = 0.3-0.7 m, mass 2.25 kg (gravity)",
        "figures": ("11a", "12a"),
        "part": "gravity",
        "parameter": "tail length L [m]",
        "cases": tuple(
            (f"length-{L:.2f}", f"$L$ = {L:.1f} m", L) for L in (0.3, 0.4, 0.5, 0.6, 0.7)
        ),
    },
    {
        "name": "segment-length",
        "title": "Segment length: L1 = 0.15-0.35 m, L2 = 0.5 m - L1, uniform density (gravity)",
        "figures": ("11b", "12b"),
        "part": "gravity",
        "parameter": "segment-1 length L1 [m]",
        "cases": tuple(
            (f"segment-length-{L1:.2f}", f"$L_1$ = {L1:.2f} m", L1)
            for L1 in (0.15, 0.20, 0.25, 0.30, 0.35)
        ),
    },
    {
        "name": "density",
        "title": "Mass distribution along one segment, Base%-to-Tip% (gravity)",
        "figures": ("13a",),
        "part": "gravity",
        "parameter": "tip density relative to base density [-]",
        "cases": tuple(
            (f"density-{b}-{t}", f"{b}%-to-{t}%", t / b)
            for b, t in (
                (50, 100),
                (75, 100),
                (100, 100),
                (100, 75),
                (100, 50),
                (100, 25),
                (100, 0),
            )
        ),
    },
    {
        "name": "mass-split",
        "title": "Mass split between two segments, M1-type motion (gravity)",
        "figures": ("13b",),
        "part": "gravity",
        "parameter": "share of the mass in segment 1 [%]",
        "cases": tuple(
            (f"mass-split-{p}-{100 - p}", f"{p}%-{100 - p}%", float(p))
            for p in (30, 40, 50, 60, 70)
        ),
    },
)

#: Study names in the order of the paper.
STUDY_NAMES: tuple[str, ...] = tuple(str(entry["name"]) for entry in STUDY_TABLE)


@dataclass(frozen=True, slots=True, kw_only=True)
class StudyCase:
    """One case of a study.

    Attributes
    ----------
    file : str
        Stem of the case file in this package (``case_path(file)``).
    label : str
        Legend label (matplotlib mathtext).
    value : float
        The study's varied parameter for this case (unit in :attr:`Study.parameter`).
    case : Case
        The loaded case.
    """

    file: str
    label: str
    value: float
    case: Case


@dataclass(frozen=True, slots=True, kw_only=True)
class Study:
    """A study of the paper: its cases and what its figures show.

    Attributes
    ----------
    name : str
        Short name (``STUDY_NAMES``).
    title : str
        One line describing the study.
    figures : tuple of str
        The paper's figure numbers it reproduces.
    part : {"total", "gravity"}
        The part of the loading the paper's figure shows.
    parameter : str
        What varies between the cases, with unit.
    cases : tuple of StudyCase
        The cases, in the order of the paper's legend.
    """

    name: str
    title: str
    figures: tuple[str, ...]
    part: Part
    parameter: str
    cases: tuple[StudyCase, ...]

    def __post_init__(self) -> None:
        if self.part not in ("total", "gravity", "inertia"):
            raise ValueError(f"part: must be total, gravity or inertia, got {self.part!r}")
        if not self.cases:
            raise ValueError("cases: a study needs at least one case")


def case_files() -> list[str]:
    """Stems of every case file shipped in the package, sorted."""
    root = resources.files(__name__)
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def case_path(file: str) -> Path:
    """Path of the packaged case file ``<file>.toml``.

    Raises
    ------
    ValueError
        If there is no such file (the message lists the available ones).
    """
    path = Path(str(resources.files(__name__).joinpath(f"{file}.toml")))
    if not path.is_file():
        raise ValueError(f"study case: no case file '{file}', available: {', '.join(case_files())}")
    return path


def load_study(name: str, *, samples: int | None = None) -> Study:
    """Load a study and its case files.

    Parameters
    ----------
    name : str
        One of :data:`STUDY_NAMES`.
    samples : int, optional
        Override the number of time samples of every case (default: the files' 501).

    Raises
    ------
    ValueError
        Unknown study name, naming the known ones.
    """
    for entry in STUDY_TABLE:
        if entry["name"] == name:
            break
    else:
        raise ValueError(f"study: unknown study '{name}', known: {', '.join(STUDY_NAMES)}")
    cases = []
    for file, label, value in entry["cases"]:  # type: ignore[attr-defined]
        case = load_case(case_path(file))
        if samples is not None:
            case = Case(tail=case.tail, trajectory=case.trajectory, samples=samples, name=case.name)
        cases.append(StudyCase(file=file, label=label, value=float(value), case=case))
    return Study(
        name=name,
        title=str(entry["title"]),
        figures=tuple(entry["figures"]),  # type: ignore[arg-type]
        part=entry["part"],  # type: ignore[arg-type]
        parameter=str(entry["parameter"]),
        cases=tuple(cases),
    )


def load_studies(*, samples: int | None = None) -> list[Study]:
    """Every study of :data:`STUDY_NAMES`, in order."""
    return [load_study(name, samples=samples) for name in STUDY_NAMES]


# -- computing -------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class CaseRun:
    """The computed loading of one study case.

    Attributes
    ----------
    study : StudyCase
        The case.
    time : ndarray, shape (n_t,)
        Times [s].
    total, gravity, inertia : Wrench
        Base force [N] and moment about the base point [N m] the tail exerts on the
        robot, arrays ``(n_t, 3)``, base frame (paper Eqs. 2, 4, 5).
    curvature : ndarray, shape (n_t, n_seg, 2)
        Segment curvatures ``(beta, gamma)`` [1/m].
    peak_time : float
        Time of the largest deformation [s] (the waypoint of largest bending).
    peak_s : ndarray, shape (n_s,)
        Arc lengths of ``peak_shape`` [m]: ``linspace(0, L, n_s)``.
    peak_shape : ndarray, shape (n_s, 3)
        Centre line at ``peak_time`` [m], base frame, on ``peak_s``.
    joints : ndarray, shape (n_seg + 1,)
        Arc lengths of the base, the joints and the tip [m].
    peak_joints : ndarray, shape (n_seg + 1, 3)
        Positions of the base, the joints and the tip at ``peak_time`` [m], base frame.
    """

    study: StudyCase
    time: Array
    total: Wrench
    gravity: Wrench
    inertia: Wrench
    curvature: Array
    peak_time: float
    peak_s: Array
    peak_shape: Array
    joints: Array
    peak_joints: Array

    @property
    def name(self) -> str:
        """The case name."""
        return self.study.case.name

    @property
    def label(self) -> str:
        """The legend label."""
        return self.study.label

    @property
    def duration(self) -> float:
        """Total duration of the trajectory [s]."""
        return self.study.case.trajectory.duration

    def part(self, part: Part) -> Wrench:
        """The wrench of one part: ``"total"``, ``"gravity"`` or ``"inertia"``."""
        return {"total": self.total, "gravity": self.gravity, "inertia": self.inertia}[part]


@dataclass(frozen=True, slots=True, kw_only=True)
class StudyRun:
    """A computed study: the study and one :class:`CaseRun` per case, in order."""

    study: Study
    runs: tuple[CaseRun, ...] = field(default_factory=tuple)

    @property
    def name(self) -> str:
        """The study name."""
        return self.study.name


def tail_shape(case: Case, times: ArrayLike, points: int = 101) -> tuple[Array, Array]:
    """The tail's centre line at given times, on a uniform arc-length grid.

    Parameters
    ----------
    case : Case
        The case.
    times : array_like, shape (n_t,)
        Times [s].
    points : int
        Points of the grid ``linspace(0, L, points)``, >= 2.

    Returns
    -------
    s : ndarray, shape (points,)
        Arc lengths [m].
    position : ndarray, shape (n_t, n_s, 3)
        Centre-line positions [m], base frame.
    """
    tail = case.tail
    s = np.linspace(0.0, tail.length, points)
    kin = compute_kinematics(tail, case.trajectory, np.atleast_1d(np.asarray(times, float)), s)
    return s, kin.position


def _peak_time(case: Case) -> float:
    wp = case.trajectory.waypoints  # (n_seg, n_points, 2)
    bend = np.sum(np.hypot(wp[..., 0], wp[..., 1]), axis=0)
    return float(case.trajectory.boundaries[int(np.argmax(bend))])


def run_case(study_case: StudyCase, *, shape_points: int = 101) -> CaseRun:
    """Compute the base loading and the peak shape of one study case."""
    case = study_case.case
    t = case.times()
    loading = base_loading(case.tail, case.trajectory, t)
    peak = _peak_time(case)
    s, pos = tail_shape(case, [peak], shape_points)
    joints = case.tail.joints
    joint_pos = compute_kinematics(case.tail, case.trajectory, [peak], joints).position[0]
    return CaseRun(
        study=study_case,
        time=t,
        total=loading.total,
        gravity=loading.gravity,
        inertia=loading.inertia,
        curvature=case.trajectory.evaluate(t).curvature,
        peak_time=peak,
        peak_s=s,
        peak_shape=pos[0],
        joints=joints,
        peak_joints=joint_pos,
    )


def run_study(study: Study) -> StudyRun:
    """Compute every case of a study (no plotting, no files)."""
    return StudyRun(study=study, runs=tuple(run_case(c) for c in study.cases))

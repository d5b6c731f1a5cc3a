"""``tailload reproduce``: every study of the paper as figures, data and a report.

Runs the studies of :mod:`tailload.paper.studies`, checks the paper's claims in numbers
(:mod:`tailload.paper.report`) and writes into ``--out`` (default ``./tailload-results``):

- ``figNN_*.png`` and ``.svg``: the paper's Figs. 5-13 and a 3D view of bending
  out of the vertical plane;
- ``fig_closed_loop.*``: closing the paper's loop: the required actuation of
  modes M1 and M4 fed open loop to the forward Cosserat model, its motion and base
  loading against the prescribed ones (skipped with ``--no-forward``);
- ``figNN_*.csv``: the data of each figure, tidy (one row per sample, case and part);
- ``tailload-results.nc``: everything in one NetCDF file (base wrench series of every
  case, curvatures, shapes at maximum deformation, the case files, the claims);
- ``report.md`` and ``report.html`` (self-contained): each figure beside the claims
  about it and the numbers measured now;
- ``cases/*.toml``: the case files of every study, ready for ``tailload run``.

Every file is written atomically. See ``docs/reproduce.md``.
"""

from __future__ import annotations

import os
import platform
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tailload.paper.claims import PAPER_INERTIA_REMARK, check_claims, check_closed_loop
from tailload.paper.report import Claim, FigureEntry, render_html, render_markdown
from tailload.paper.studies import (
    STUDY_NAMES,
    CaseRun,
    Part,
    StudyRun,
    case_path,
    load_study,
    run_study,
    tail_shape,
)
from tailload.plotting.style import readable
from tailload.results.files import atomic_path, write_dataset

if TYPE_CHECKING:
    import pandas
    import xarray

    from tailload.results.closed_loop import ClosedLoop

__all__ = [
    "FORWARD_MODES",
    "reproduce",
    "Reproduction",
    "prepare_out_dir",
    "run_closed_loops",
    "closed_loop_frame",
]


DEFAULT_OUT = Path("tailload-results")
NETCDF_NAME = "tailload-results.nc"
_LOADING_COLUMNS = ("fx", "fy", "fz", "mx", "my", "mz")
_PARTS: tuple[Part, ...] = ("total", "gravity", "inertia")

#: Paper modes whose required actuation is fed to the forward model (closing the loop).
FORWARD_MODES: tuple[str, ...] = ("M1", "M4")
#: Span [s] of each half of the closed-loop motion (out, back): the paper's 2.5 s.
LOOP_SPAN = 2.5
LOOP_STEM = "fig_closed_loop"
_LOOP_KINDS = ("prescribed", "forward")
#: Colours of the modes in Figs. 5 and 7 (categorical, in the order S1, M1 ... M4).
_MODE_INDEX = {"S1": 0, "M1": 1, "M2": 2, "M3": 3, "M4": 4}


@dataclass(frozen=True, slots=True, kw_only=True)
class Reproduction:
    """What ``reproduce`` produced.

    Attributes
    ----------
    out : Path
        The output directory.
    files : tuple of Path
        Every file written.
    claims : tuple of Claim
        The measured claims.
    figures : tuple of FigureEntry
        The figures, in order.
    runs : dict of str to StudyRun
        The computed studies.
    elapsed : float
        Wall time of the whole reproduction [s].
    checks : tuple of Claim
        Closing the loop: one check per forward-simulated mode (empty with
        ``forward=()``); not claims of the paper.
    loops : dict of str to ClosedLoop
        The closed-loop runs, keyed by mode.
    loop_elapsed : float
        Wall time of the closed-loop runs [s] (including numba's compile on first use).
    """

    out: Path
    files: tuple[Path, ...]
    claims: tuple[Claim, ...]
    figures: tuple[FigureEntry, ...]
    runs: dict[str, StudyRun]
    elapsed: float
    checks: tuple[Claim, ...] = ()
    loops: dict[str, ClosedLoop] = field(default_factory=dict)
    loop_elapsed: float = 0.0


# -- output directory ------------------------------------------------------------------
def prepare_out_dir(out: str | Path, option: str = "--out") -> Path:
    """Create the output directory if needed and check that it is a writable directory.

    Raises
    ------
    ValueError
        Naming ``option``: the path is a file, cannot be created, or is not writable.
    """
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option}: must be a directory, got the file {path}")
    for parent in path.parents:
        if parent.exists() and not parent.is_dir():
            raise ValueError(f"{option}: {parent} is a file, so {path} cannot be a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(
            f"{option}: cannot create directory {path} ({exc.strerror or exc})"
        ) from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".tailload-probe.", dir=path)
    except OSError as exc:
        raise ValueError(
            f"{option}: directory {path} is not writable ({exc.strerror or exc})"
        ) from None
    os.close(fd)
    os.unlink(probe)
    return path


# -- tidy tables -----------------------------------------------------------------------
def loading_frame(runs: Sequence[CaseRun], study: str) -> pandas.DataFrame:
    """Tidy base-wrench table: one row per sample, case and part.

    Columns ``study, case, part, t [s], t_normalised [-], fx, fy, fz [N], mx, my, mz [N m]``
    (base frame, the wrench the tail exerts on the robot; ``part`` is total, gravity or
    inertia).
    """
    import pandas as pd

    frames = []
    for run in runs:
        for part in _PARTS:
            w = run.part(part)
            data = np.column_stack([w.force, w.moment]) + 0.0
            df = pd.DataFrame(data, columns=list(_LOADING_COLUMNS))
            df.insert(0, "t_normalised", run.time / run.duration)
            df.insert(0, "t", run.time)
            df.insert(0, "part", part)
            df.insert(0, "case", run.name)
            df.insert(0, "study", study)
            frames.append(df)
    return pd.concat(frames, ignore_index=True)


def shape_frame(rows: Sequence[tuple[str, str, float, np.ndarray, np.ndarray]]) -> pandas.DataFrame:
    """Tidy shape table from ``(study, case, t, s (n_s,), positions (n_s, 3))`` rows.

    Columns ``study, case, t [s], s [m], x, y, z [m]`` (base frame).
    """
    import pandas as pd

    frames = []
    for study, case, t, s, pos in rows:
        df = pd.DataFrame(
            {"s": s, "x": pos[:, 0] + 0.0, "y": pos[:, 1] + 0.0, "z": pos[:, 2] + 0.0}
        )
        df.insert(0, "t", t)
        df.insert(0, "case", case)
        df.insert(0, "study", study)
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def _peak_rows(run: StudyRun) -> list[tuple[str, str, float, np.ndarray, np.ndarray]]:
    return [(run.name, r.name, r.peak_time, r.peak_s, r.peak_shape) for r in run.runs]


def _write_csv(frame: pandas.DataFrame, path: Path) -> Path:
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, float_format="%.10g")
        readable(tmp)
    return path


def _write_text(text: str, path: Path) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
        readable(tmp)
    return path


# -- closing the loop ------------------------------------------------------------------
def run_closed_loops(
    modes: Sequence[str] = FORWARD_MODES,
    *,
    span: float = LOOP_SPAN,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, ClosedLoop]:
    """Feed the required actuation of paper modes to the forward model.

    Each mode is :func:`tailload.results.closed_loop.paper_actuated_case` (the paper's tail,
    Table 1, on its stated steel core with rods on segment 1 and cables on segment 2),
    out in ``span`` seconds and back, run by :func:`tailload.results.closed_loop.close_loop` with
    servo position control and the default simulation settings (51 nodes, 5 ms steps)
    -- the same run as :func:`tailload.results.closed_loop.paper_closed_loop_figure`.

    Parameters
    ----------
    modes : sequence of str
        Two-segment modes of Table 2 (``"M1"`` ... ``"M4"``).
    span : float
        Duration [s] of each of the two spans.
    progress : callable, optional
        ``progress(done, total)``: time steps done over all modes.

    Returns
    -------
    dict of str to ClosedLoop
    """
    from tailload.cases.actuated_case import SimulationSettings
    from tailload.paper.closed_loop import paper_actuated_case
    from tailload.results.closed_loop import close_loop

    cases = [
        paper_actuated_case(m, span=span, settings=SimulationSettings(control="position"))
        for m in modes
    ]
    steps = [int(round(c.case.trajectory.duration / c.simulation.time_step)) for c in cases]
    total = sum(steps)
    loops: dict[str, ClosedLoop] = {}
    done = 0
    for mode, actuated, n in zip(modes, cases, steps, strict=True):
        offset = done

        def report(step: int, _steps: int, offset: int = offset) -> None:
            if progress is not None:
                progress(offset + step, total)

        loops[mode] = close_loop(actuated, progress=report)
        done += n
        if progress is not None:
            progress(done, total)
    return loops


def _prescribed_peak_shape(loop: ClosedLoop, points: int = 101) -> np.ndarray:
    """Prescribed centre line [m], (points, 3), at the sample of the highest prescribed tip."""
    peak = int(np.argmax(loop.prescribed_tip[:, 0]))
    _, pos = tail_shape(loop.actuated.case, [float(loop.time[peak])], points)
    return np.asarray(pos[0])


def closed_loop_frame(loops: Mapping[str, ClosedLoop]) -> pandas.DataFrame:
    """Tidy closed-loop table: one row per time step, mode and kind.

    Columns ``case`` (mode), ``kind`` (``prescribed`` or ``forward``), ``t [s]``,
    ``tip_x, tip_y, tip_z [m]`` (tip position), ``fx, fy, fz [N]``, ``mx, my, mz [N m]``
    (the wrench the tail exerts on the robot), all in the base frame.
    """
    import pandas as pd

    frames = []
    for mode, loop in loops.items():
        fw = loop.forward
        series = {
            "prescribed": (
                loop.prescribed_tip,
                loop.prescribed_base_force,
                loop.prescribed_base_moment,
            ),
            "forward": (fw.tip_position, fw.base_force, fw.base_moment),
        }
        for kind in _LOOP_KINDS:
            tip, force, moment = series[kind]
            df = pd.DataFrame(
                np.column_stack([tip, force, moment]) + 0.0,
                columns=["tip_x", "tip_y", "tip_z", *_LOADING_COLUMNS],
            )
            df.insert(0, "t", loop.time)
            df.insert(0, "kind", kind)
            df.insert(0, "case", mode)
            frames.append(df)
    return pd.concat(frames, ignore_index=True)


def _loop_variables(
    loops: Mapping[str, ClosedLoop], checks: Sequence[Claim]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """NetCDF variables and coordinates of the closed-loop runs (dims ``loop_case``,
    ``loop_kind``, ``loop_sample``, ``component``)."""
    modes = list(loops)
    n = max(loop.time.size for loop in loops.values())
    shape = (len(modes), 2, n, 3)
    tip, force, moment = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    t = np.full((len(modes), n), np.nan)
    for i, loop in enumerate(loops.values()):
        k = loop.time.size
        t[i, :k] = loop.time
        fw = loop.forward
        tip[i, 0, :k], tip[i, 1, :k] = loop.prescribed_tip, fw.tip_position
        force[i, 0, :k], force[i, 1, :k] = loop.prescribed_base_force, fw.base_force
        moment[i, 0, :k], moment[i, 1, :k] = loop.prescribed_base_moment, fw.base_moment
    dims = ("loop_case", "loop_kind", "loop_sample", "component")
    by_mode = {c.id.removeprefix("loop-"): c for c in checks}
    chk = [by_mode[m] for m in modes]
    first = next(iter(loops.values()))
    mat, sim = first.actuated.material, first.actuated.simulation
    model = (
        f"forward Cosserat rod (Rucker & Webster tendons, Till et al. implicit dynamics), "
        f"{sim.nodes} nodes, {sim.time_step * 1e3:g} ms steps, alpha {sim.alpha:g}, "
        f"{first.control} control; core radius {mat.core_radius * 1e3:g} mm, E {mat.youngs_modulus / 1e9:g} GPa"
    )
    data: dict[str, Any] = {
        "loop_time": (
            ("loop_case", "loop_sample"),
            t,
            {"units": "s", "long_name": "closed loop: time"},
        ),
        "loop_tip": (
            dims,
            tip,
            {"units": "m", "long_name": "closed loop: tip position, base frame"},
        ),
        "loop_base_force": (
            dims,
            force,
            {
                "units": "N",
                "long_name": "closed loop: force the tail exerts on the robot, base frame",
            },
        ),
        "loop_base_moment": (
            dims,
            moment,
            {
                "units": "N m",
                "long_name": "closed loop: moment about the base point "
                "the tail exerts on the robot, base frame",
            },
        ),
        "loop_statement": (("loop_case",), np.array([c.statement for c in chk], dtype=object)),
        "loop_measured": (("loop_case",), np.array([c.measured for c in chk], dtype=object)),
        "loop_criterion": (("loop_case",), np.array([c.criterion for c in chk], dtype=object)),
        "loop_holds": (
            ("loop_case",),
            np.array([int(c.holds) for c in chk], dtype=np.int8),
            {
                "long_name": "1 if the forward model follows the prescribed motion (criterion), else 0"
            },
        ),
    }
    for quantity, unit in (("tip", "m"), ("force", "N"), ("moment", "N m")):
        suffix = unit.replace(" ", "")
        for stat, meaning in (
            ("rms", "RMS over time of |forward - prescribed|"),
            ("max", "largest |forward - prescribed|"),
            ("swing", "largest distance between two prescribed values"),
        ):
            data[f"loop_{quantity}_{stat}"] = (
                ("loop_case",),
                np.array([c.values[f"{quantity}_{stat}_{suffix}"] for c in chk]),
                {"units": unit, "long_name": f"closed loop: {quantity}, {meaning}"},
            )
        data[f"loop_{quantity}_pct"] = (
            ("loop_case",),
            np.array([c.values[f"{quantity}_pct"] for c in chk]),
            {"units": "%", "long_name": f"closed loop: {quantity} RMS as % of its swing"},
        )
    coords = {
        "loop_case": ("loop_case", np.array(modes, dtype=object), {"long_name": model}),
        "loop_kind": (
            "loop_kind",
            np.array(_LOOP_KINDS, dtype=object),
            {"long_name": "prescribed (Eqs. 2-5) or forward (driven by the required actuation)"},
        ),
    }
    return data, coords


# -- NetCDF ----------------------------------------------------------------------------
def build_dataset(
    runs: Mapping[str, StudyRun],
    claims: Sequence[Claim],
    loops: Mapping[str, ClosedLoop] | None = None,
    checks: Sequence[Claim] = (),
) -> xarray.Dataset:
    """Everything in one labelled dataset.

    Dimensions: ``case`` (every case of every study, named by its file), ``sample``
    (time samples), ``part`` (total, gravity, inertia), ``component`` (x, y, z),
    ``segment``, ``curvature_component`` (beta, gamma), ``shape_point``, ``claim``.
    Units are attributes; the case files are stored verbatim in ``case_toml``.

    With ``loops`` (closing the loop, :func:`run_closed_loops`) and their ``checks``
    also ``loop_case`` (mode), ``loop_kind`` (prescribed, forward) and
    ``loop_sample``: ``loop_time``, ``loop_tip``, ``loop_base_force``,
    ``loop_base_moment``, the RMS, peak and swing figures (``loop_tip_rms`` ...) and
    the verdicts (``loop_holds``).
    """
    import xarray as xr

    import tailload

    all_runs = [r for sr in runs.values() for r in sr.runs]
    n_case = len(all_runs)
    n_t = max(r.time.size for r in all_runs)
    n_seg = max(r.curvature.shape[1] for r in all_runs)
    n_s = max(r.peak_s.size for r in all_runs)
    force = np.full((n_case, 3, n_t, 3), np.nan)
    moment = np.full((n_case, 3, n_t, 3), np.nan)
    t = np.full((n_case, n_t), np.nan)
    curv = np.full((n_case, n_t, n_seg, 2), np.nan)
    shape = np.full((n_case, n_s, 3), np.nan)
    shape_s = np.full((n_case, n_s), np.nan)
    for i, r in enumerate(all_runs):
        k = r.time.size
        t[i, :k] = r.time
        for j, part in enumerate(_PARTS):
            w = r.part(part)
            force[i, j, :k] = w.force
            moment[i, j, :k] = w.moment
        curv[i, :k, : r.curvature.shape[1]] = r.curvature
        shape[i, : r.peak_s.size] = r.peak_shape
        shape_s[i, : r.peak_s.size] = r.peak_s
    study_of = [sr.name for sr in runs.values() for _ in sr.runs]
    files = [r.study.file for r in all_runs]
    ds = xr.Dataset(
        data_vars={
            "base_force": (
                ("case", "part", "sample", "component"),
                force,
                {"units": "N", "long_name": "force the tail exerts on the robot, base frame"},
            ),
            "base_moment": (
                ("case", "part", "sample", "component"),
                moment,
                {
                    "units": "N m",
                    "long_name": "moment about the base point the tail exerts on the robot, base frame",
                },
            ),
            "time": (("case", "sample"), t, {"units": "s", "long_name": "time"}),
            "curvature": (
                ("case", "sample", "segment", "curvature_component"),
                curv,
                {"units": "1/m", "long_name": "segment curvature (beta, gamma), body frame"},
            ),
            "peak_time": (
                ("case",),
                np.array([r.peak_time for r in all_runs]),
                {"units": "s", "long_name": "time of the largest deformation"},
            ),
            "peak_shape": (
                ("case", "shape_point", "component"),
                shape,
                {"units": "m", "long_name": "centre line at the largest deformation, base frame"},
            ),
            "peak_s": (
                ("case", "shape_point"),
                shape_s,
                {"units": "m", "long_name": "arc length of peak_shape"},
            ),
            "duration": (("case",), np.array([r.duration for r in all_runs]), {"units": "s"}),
            "tail_mass": (
                ("case",),
                np.array([r.study.case.tail.mass for r in all_runs]),
                {"units": "kg"},
            ),
            "tail_length": (
                ("case",),
                np.array([r.study.case.tail.length for r in all_runs]),
                {"units": "m"},
            ),
            "parameter": (
                ("case",),
                np.array([r.study.value for r in all_runs]),
                {"long_name": "the study's varied parameter (see study_parameter)"},
            ),
            "study": (("case",), np.array(study_of, dtype=object)),
            "case_name": (("case",), np.array([r.name for r in all_runs], dtype=object)),
            "case_label": (
                ("case",),
                np.array([r.label for r in all_runs], dtype=object),
                {"long_name": "legend label (matplotlib mathtext)"},
            ),
            "study_parameter": (
                ("case",),
                np.array(
                    [sr.study.parameter for sr in runs.values() for _ in sr.runs], dtype=object
                ),
            ),
            "case_toml": (
                ("case",),
                np.array([case_path(f).read_text(encoding="utf-8") for f in files], dtype=object),
                {"long_name": "the case file, verbatim"},
            ),
            "claim_figure": (("claim",), np.array([c.figure for c in claims], dtype=object)),
            "claim_statement": (("claim",), np.array([c.statement for c in claims], dtype=object)),
            "claim_measured": (("claim",), np.array([c.measured for c in claims], dtype=object)),
            "claim_holds": (
                ("claim",),
                np.array([int(c.holds) for c in claims], dtype=np.int8),
                {"long_name": "1 if the claim holds, else 0"},
            ),
        },
        coords={
            "case": ("case", np.array(files, dtype=object)),
            "part": (
                "part",
                np.array(["total", "gravity", "inertia"], dtype=object),
                {"long_name": "total = gravity (Eq. 4) + inertia (Eq. 5)"},
            ),
            "component": ("component", np.array(["x", "y", "z"], dtype=object)),
            "curvature_component": (
                "curvature_component",
                np.array(["beta", "gamma"], dtype=object),
            ),
            "claim": ("claim", np.array([c.id for c in claims], dtype=object)),
        },
    )
    if loops:
        data, coords = _loop_variables(loops, checks)
        ds = ds.assign_coords(coords).assign(data)
    ds.attrs.update(
        {
            "title": "tailload reproduction of Rone & Ben-Tzvi, IDETC 2014 (DETC2014-34678)",
            "frame": "base frame B: x up (gravity along -x), straight tail along +z",
            "source": f"tailload {tailload.__version__}",
            "references": "Rone & Ben-Tzvi, ASME IDETC 2014, DETC2014-34678",
        }
    )
    return ds


def _write_netcdf(ds: xarray.Dataset, path: Path) -> Path:
    write_dataset(ds, path)  # made in memory: a full disk is an error, never a crash
    return path


# -- figures ---------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class _FigureJob:
    entry: FigureEntry
    draw: Callable[[], object]
    tables: Callable[[], dict[str, pandas.DataFrame]]


def _even_progress_times(span: float, count: int) -> np.ndarray:
    """Times [s] in ``[0, span]`` at which a rest-to-rest quintic has covered equal steps of its path."""
    from tailload.model.trajectory import quintic_blend

    tau = np.linspace(0.0, 1.0, 4001)
    h = quintic_blend(tau)[0]
    return span * np.interp(np.linspace(0.0, 1.0, count), h, tau)


def _time_lapse_data(run: CaseRun, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from tailload.model.kinematics import compute_kinematics

    case = run.study.case
    s, pos = tail_shape(case, times, 101)
    joints = compute_kinematics(case.tail, case.trajectory, times, case.tail.joints).position
    return s, pos, joints


def _cable_handovers(loop: ClosedLoop) -> np.ndarray:
    """Times [s] at which the most-tensioned cable of a cable-driven segment changes."""
    req = loop.required
    names = req.actuators.names
    times: list[float] = []
    for seg in sorted({n.split("_")[0] for n in names if "cable" in n}):
        cols = [i for i, n in enumerate(names) if n.startswith(f"{seg}_") and "cable" in n]
        tension = req.force[:, cols]
        lead = np.argmax(tension, axis=1)
        loaded = np.max(tension, axis=1) > 0.0
        change = np.nonzero((lead[1:] != lead[:-1]) & loaded[1:] & loaded[:-1])[0] + 1
        times += [float(t) for t in req.time[change]]
    return np.array(sorted(times))


def _loop_job(loops: Mapping[str, ClosedLoop]) -> _FigureJob:
    from tailload.paper import figures as pl
    from tailload.paper.claims import LOOP_TOLERANCE

    modes = list(loops)
    first = next(iter(loops.values()))
    mat, sim = first.actuated.material, first.actuated.simulation
    colors = pl.case_colors(len(_MODE_INDEX), ordered=False)
    names = " and ".join(modes)
    sag = float(np.linalg.norm(first.forward.tip_position[0] - first.prescribed_tip[0]))
    switches = {m: _cable_handovers(loop) for m, loop in loops.items()}
    handover = "; ".join(
        f"{m} at t = {', '.join(f'{t:.2f}' for t in ts)} s" for m, ts in switches.items() if ts.size
    )
    if handover:
        handover = (
            f" Spikes where the cable that carries a segment's load changes ({handover}): one cable "
            "goes slack and another takes up as that segment's required moment changes direction."
        )
    entry = FigureEntry(
        stem=LOOP_STEM,
        paper="Closing the loop",
        title="required actuation fed to the forward Cosserat model",
        caption=f"Modes {names} (Table 2, {LOOP_SPAN:g} s out and {LOOP_SPAN:g} s back): the servo "
        "displacements that the prescribed shape needs (tailload actuation: rods on segment 1, cables on "
        f"segment 2, a {mat.core_radius * 1e3:g} mm steel core of E = {mat.youngs_modulus / 1e9:g} GPa, "
        "the paper gives none) are fed open loop to the forward Cosserat rod (Rucker & Webster tendons, "
        f"implicit dynamics of Till et al.; {sim.nodes} nodes, {sim.time_step * 1e3:g} ms steps, from static "
        "rest). Wide light lines: the prescribed motion and its base loading (paper Eqs. 2-5); thin lines "
        "(dashed, solid for the forward tip paths): the forward model. (a) tip paths and both centre lines at the highest tip, (b-d) base f_x, f_z, m_y, "
        "(e-h) forward minus prescribed. The forward tail bends slightly less (the actuators' moment cannot "
        "fit the varying gravity moment along each segment; the straight tail's tip sags "
        f"{1e3 * sag:.1f} mm at rest) and rings a little where the quintic's jerk jumps (the start and the "
        f"turn at {LOOP_SPAN:g} s).{handover} Criterion (ours; the paper states none): each RMS difference "
        f"below {100 * LOOP_TOLERANCE:g} % of the swing of the prescribed series.",
        csv=(f"{LOOP_STEM}.csv",),
        note=PAPER_INERTIA_REMARK,
    )
    shapes = [_prescribed_peak_shape(loop) for loop in loops.values()]
    return _FigureJob(
        entry=entry,
        draw=lambda: pl.figure_closed_loop(
            list(loops.values()),
            modes,
            shapes,
            colors=[colors[_MODE_INDEX.get(m, 0)] for m in modes],
            title=f"Closing the loop: required actuation of {names} fed to the forward Cosserat model",
        ),
        tables=lambda: {f"{LOOP_STEM}.csv": closed_loop_frame(loops)},
    )


def _figure_jobs(runs: Mapping[str, StudyRun]) -> list[_FigureJob]:
    from tailload.paper import figures as pl

    modes, speed = runs["modes"], runs["speed"]
    angle, plane = runs["bending-angle"], runs["bending-plane"]
    length, seglen = runs["length"], runs["segment-length"]
    density, split = runs["density"], runs["mass-split"]
    m4 = next(r for r in modes.runs if r.name == "M4")
    lapse_t = _even_progress_times(m4.peak_time, 9)
    lapse = _time_lapse_data(m4, lapse_t)
    p3 = 2  # phi = pi/3
    plane_case = plane.runs[p3]
    plane_t = _even_progress_times(plane_case.peak_time, 7)
    plane_s, plane_pos, _ = _time_lapse_data(plane_case, plane_t)

    def lapse_rows(
        run: CaseRun, ts: np.ndarray, s: np.ndarray, pos: np.ndarray, study: str
    ) -> pandas.DataFrame:
        return shape_frame([(study, run.name, float(t), s, pos[k]) for k, t in enumerate(ts)])

    def curvature_table() -> pandas.DataFrame:
        import pandas as pd

        c = m4.curvature
        return pd.DataFrame(
            {
                "study": "modes",
                "case": m4.name,
                "t": m4.time,
                "beta_1": c[:, 0, 0],
                "gamma_1": c[:, 0, 1] + 0.0,
                "beta_2": c[:, 1, 0],
                "gamma_2": c[:, 1, 1] + 0.0,
            }
        )

    def pair(*frames: pandas.DataFrame) -> pandas.DataFrame:
        import pandas as pd

        return pd.concat(frames, ignore_index=True)

    jobs = [
        _FigureJob(
            entry=FigureEntry(
                stem="fig05_mode_shapes",
                paper="Fig. 5",
                title="Mode shapes at maximum deformation",
                caption="Centre lines of S1 (one segment, beta = pi/2L) and M1-M4 (two segments, "
                "Table 2) at t = 2.5 s, in the vertical x-z plane (x up, gravity along -x). "
                "Circles mark the joint between the segments, squares the tip.",
                csv=("fig05_mode_shapes.csv",),
            ),
            draw=lambda: pl.figure_mode_shapes(modes),
            tables=lambda: {"fig05_mode_shapes.csv": shape_frame(_peak_rows(modes))},
        ),
        _FigureJob(
            entry=FigureEntry(
                stem="fig06_m4_time_lapse",
                paper="Fig. 6",
                title="Time-lapse of mode M4",
                caption="M4 from straight (t = 0) to its largest deformation (t = 2.5 s) in nine "
                "snapshots; the inset shows the segment curvatures beta_1, beta_2 over the whole "
                "5 s motion (rest-to-rest quintics, out and back).",
                csv=("fig06_m4_time_lapse.csv", "fig06_m4_curvature.csv"),
            ),
            draw=lambda: pl.figure_time_lapse(
                lapse[0],
                lapse[1],
                lapse_t,
                lapse[2],
                m4.time,
                m4.curvature,
                title="Mode M4: $\\beta_1 = \\pi/2L_1$, $\\beta_2 = -\\pi/4L_2$, out in 2.5 s",
            ),
            tables=lambda: {
                "fig06_m4_time_lapse.csv": lapse_rows(m4, lapse_t, lapse[0], lapse[1], "modes"),
                "fig06_m4_curvature.csv": curvature_table(),
            },
        ),
        _FigureJob(
            entry=FigureEntry(
                stem="fig07_mode_loading",
                paper="Fig. 7",
                title="Base loading of the five mode shapes",
                caption="Total force x- and z-components and moment y-component the tail exerts on the "
                "robot for S1 and M1-M4 (2.5 s out, 2.5 s back). The other three components are zero "
                "for motion in the vertical plane.",
                csv=("fig07_mode_loading.csv",),
            ),
            draw=lambda: pl.figure_loading(
                modes,
                ("fx", "fz", "my"),
                title="Mode shapes S1, M1-M4: total base loading",
                ordered=False,
            ),
            tables=lambda: {"fig07_mode_loading.csv": loading_frame(modes.runs, modes.name)},
        ),
        _FigureJob(
            entry=FigureEntry(
                stem="fig08_gravity_inertia",
                paper="Fig. 8",
                title="Gravitational and inertial loading for 3-7 s spans",
                caption="S1 over total durations of 3, 4, 5, 6 and 7 s (two equal spans), against "
                "normalised time: the gravitational part (a-c, Eq. 4) is the same for every "
                "duration (the lines lie on top of each other), the inertial part (d-f, Eq. 5) "
                "grows as 1/T^2.",
                csv=("fig08_gravity_inertia.csv",),
            ),
            draw=lambda: pl.figure_gravity_inertia(speed),
            tables=lambda: {"fig08_gravity_inertia.csv": loading_frame(speed.runs, speed.name)},
        ),
        _FigureJob(
            entry=FigureEntry(
                stem="fig09_bending_angle",
                paper="Fig. 9",
                title="Gravitational moment for bending angles pi/6 to pi",
                caption="One segment (L = 0.5 m) bent to theta = beta L from pi/6 to pi and back; "
                "gravitational moment y-component (all other gravitational components are constant).",
                csv=("fig09_bending_angle.csv",),
            ),
            draw=lambda: pl.figure_loading(
                angle,
                ("my",),
                part="gravity",
                title="Bending angle $\\theta = \\beta L$ (one segment, 0.5 m): gravitational $m_y$",
            ),
            tables=lambda: {"fig09_bending_angle.csv": loading_frame(angle.runs, angle.name)},
        ),
        _FigureJob(
            entry=FigureEntry(
                stem="fig10_bending_plane",
                paper="Fig. 10",
                title="All six components for bending planes 0 to pi",
                caption="One segment bent to k = pi/2L in the plane phi = 0 (up) ... pi/2 (sideways) ... "
                "pi (down), total loading; dashed: phi > pi/2, the mirror images of the solid cases "
                "about the y-z plane. f_z is the same for every phi; m_z is symmetric about phi = pi/2.",
                csv=("fig10_bending_plane.csv",),
            ),
            draw=lambda: pl.figure_loading(
                plane,
                ("fx", "fy", "fz", "mx", "my", "mz"),
                ncols=3,
                styles=["-" if r.study.value <= np.pi / 2 + 1e-9 else "--" for r in plane.runs],
                title="Bending plane $\\phi$ from 0 to $\\pi$, $k = \\pi/2L$: total base loading",
            ),
            tables=lambda: {"fig10_bending_plane.csv": loading_frame(plane.runs, plane.name)},
        ),
        _FigureJob(
            entry=FigureEntry(
                stem="fig11_length_shapes",
                paper="Fig. 11",
                title="Shapes at maximum curvature, length studies",
                caption="(a) One segment of L = 0.3-0.7 m bent to pi/2L (quarter circles); (b) two segments "
                "with L1 = 0.15-0.35 m, L2 = 0.5 m - L1, bent to pi/4L1 and pi/2L2.",
                csv=("fig11_length_shapes.csv",),
            ),
            draw=lambda: pl.figure_pair_shapes(
                length,
                seglen,
                titles=("one segment, $L$ varies", "two segments, $L_1$ varies"),
                suptitle="Tail length studies at maximum curvature ($t$ = 2.5 s)",
            ),
            tables=lambda: {
                "fig11_length_shapes.csv": shape_frame(_peak_rows(length) + _peak_rows(seglen))
            },
        ),
        _FigureJob(
            entry=FigureEntry(
                stem="fig12_length_moment",
                paper="Fig. 12",
                title="Gravitational moment, length studies",
                caption="Gravitational moment y-component: (a) one segment of 2.25 kg, L = 0.3-0.7 m; "
                "(b) two segments, L1 = 0.15-0.35 m, total 2.25 kg at uniform density.",
                csv=("fig12_length_moment.csv",),
            ),
            draw=lambda: pl.figure_pair_loading(
                length,
                seglen,
                titles=("one segment, $L$ varies", "two segments, $L_1$ varies"),
                suptitle="Tail length: gravitational moment $m_y$",
            ),
            tables=lambda: {
                "fig12_length_moment.csv": pair(
                    loading_frame(length.runs, length.name), loading_frame(seglen.runs, seglen.name)
                )
            },
        ),
        _FigureJob(
            entry=FigureEntry(
                stem="fig13_mass_moment",
                paper="Fig. 13",
                title="Gravitational moment, mass-distribution studies",
                caption="Gravitational moment y-component: (a) one segment with linear density "
                "Base%-to-Tip%; (b) two segments with 30-70 % of the mass in segment 1 (M1-type "
                "motion, density blended over +-0.01 m at the joint).",
                csv=("fig13_mass_moment.csv",),
            ),
            draw=lambda: pl.figure_pair_loading(
                density,
                split,
                titles=(
                    "one segment, Base%-to-Tip% density",
                    "two segments, mass share seg. 1-seg. 2",
                ),
                suptitle="Mass distribution: gravitational moment $m_y$",
            ),
            tables=lambda: {
                "fig13_mass_moment.csv": pair(
                    loading_frame(density.runs, density.name), loading_frame(split.runs, split.name)
                )
            },
        ),
        _FigureJob(
            entry=FigureEntry(
                stem="fig_3d_bending_plane",
                paper="Extra (Fig. 10 cases)",
                title="3D view of bending out of the vertical plane",
                caption="(a) The phi = pi/3 case of the bending-plane study from straight to k = pi/2L in "
                "seven snapshots; (b) all seven bending planes at maximum curvature. Vertical axis: x "
                "(up, against gravity).",
                csv=("fig_3d_bending_plane.csv",),
            ),
            draw=lambda: pl.figure_3d(
                plane_pos,
                plane_t,
                [r.peak_shape for r in plane.runs],
                [r.label for r in plane.runs],
                highlight=p3,
                title="$\\phi = \\pi/3$, $k$ from 0 to $\\pi/2L$",
            ),
            tables=lambda: {
                "fig_3d_bending_plane.csv": pair(
                    lapse_rows(plane_case, plane_t, plane_s, plane_pos, plane.name),
                    shape_frame(_peak_rows(plane)),
                )
            },
        ),
    ]
    return jobs


# -- the whole reproduction ----------------------------------------------------------------
def _progress(enabled: bool) -> Any:
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    console = Console(stderr=True)
    return Progress(
        TextColumn("[bold]{task.description:<28}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        disable=not (enabled and console.is_terminal),
        transient=False,
    )


def reproduce(
    out: str | Path = DEFAULT_OUT,
    *,
    progress: bool = False,
    formats: Sequence[str] = ("png", "svg"),
    forward: Sequence[str] = FORWARD_MODES,
) -> Reproduction:
    """Run every study, check the claims and write figures, data and the report.

    Parameters
    ----------
    out : str or Path
        Output directory (created if missing).
    progress : bool
        Show a progress bar on stderr (only when stderr is a terminal).
    formats : sequence of str
        Image formats of every figure (PNG is always written: the report embeds it).
    forward : sequence of str
        Paper modes to close the loop for (:func:`run_closed_loops`); empty to skip
        the forward model (``--no-forward``).

    Returns
    -------
    Reproduction

    Raises
    ------
    ValueError
        If ``out`` is not a writable directory (the message names ``--out``).
    """
    start = time.perf_counter()
    out_dir = prepare_out_dir(out)
    formats = tuple(dict.fromkeys(("png", *formats)))
    forward = tuple(forward)
    files: list[Path] = []
    runs: dict[str, StudyRun] = {}
    with _progress(progress) as bar:
        task = bar.add_task("studies", total=len(STUDY_NAMES))
        for name in STUDY_NAMES:
            bar.update(task, description=f"study {name}")
            runs[name] = run_study(load_study(name))
            bar.advance(task)
        bar.update(task, description="studies")
        check = bar.add_task("claims", total=1)
        claims = check_claims(runs)
        bar.advance(check)
        loops: dict[str, ClosedLoop] = {}
        checks: list[Claim] = []
        loop_elapsed = 0.0
        if forward:
            loop_start = time.perf_counter()
            loop_task = bar.add_task(f"closing the loop {', '.join(forward)}", total=None)

            def loop_progress(done: int, total: int) -> None:
                bar.update(loop_task, completed=done, total=total)

            loops = run_closed_loops(forward, progress=loop_progress)
            checks = check_closed_loop(loops, figure=LOOP_STEM)
            loop_elapsed = time.perf_counter() - loop_start
        jobs = _figure_jobs(runs) + ([_loop_job(loops)] if loops else [])
        fig_task = bar.add_task("figures and data", total=len(jobs))
        from tailload.plotting.style import save_figure

        for job in jobs:
            bar.update(fig_task, description=f"figure {job.entry.stem}")
            files += save_figure(job.draw(), out_dir / job.entry.stem, formats)  # type: ignore[arg-type]
            for fname, frame in job.tables().items():
                files.append(_write_csv(frame, out_dir / fname))
            bar.advance(fig_task)
        bar.update(fig_task, description="figures and data")
        write = bar.add_task("NetCDF, report, cases", total=3)
        files.append(
            _write_netcdf(build_dataset(runs, claims, loops, checks), out_dir / NETCDF_NAME)
        )
        bar.advance(write)
        cases_dir = out_dir / "cases"
        cases_dir.mkdir(exist_ok=True)
        for sr in runs.values():
            for r in sr.runs:
                files.append(
                    _write_text(
                        case_path(r.study.file).read_text(encoding="utf-8"),
                        cases_dir / f"{r.study.file}.toml",
                    )
                )
        bar.advance(write)
        entries = tuple(job.entry for job in jobs)
        elapsed = time.perf_counter() - start
        import tailload

        meta = {
            "tailload": tailload.__version__,
            "cases": f"{sum(len(sr.runs) for sr in runs.values())} in {len(runs)} studies, "
            f"{runs['modes'].runs[0].time.size} time samples each",
            "run time (studies, claims, figures, data; report excluded)": f"{elapsed:.1f} s",
            "closing the loop (forward model)": (
                f"{', '.join(forward)}, {loop_elapsed:.1f} s of the run time (numba compiles the kernel on "
                "first use, about 5 s, cached afterwards)"
                if forward
                else "skipped (--no-forward)"
            ),
            "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}",
            "NetCDF with everything": NETCDF_NAME,
            "case files of every study": "cases/*.toml (run any with `tailload run`)",
        }
        files.append(
            _write_text(render_markdown(entries, claims, meta, checks), out_dir / "report.md")
        )
        png = {e.stem: (out_dir / f"{e.stem}.png").read_bytes() for e in entries}
        files.append(
            _write_text(
                render_html(entries, claims, meta, png.__getitem__, checks), out_dir / "report.html"
            )
        )
        bar.advance(write)
    return Reproduction(
        out=out_dir,
        files=tuple(files),
        claims=tuple(claims),
        figures=entries,
        runs=runs,
        elapsed=time.perf_counter() - start,
        checks=tuple(checks),
        loops=loops,
        loop_elapsed=loop_elapsed,
    )

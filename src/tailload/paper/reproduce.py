"""``tailload reproduce``: every study of the paper as figures, data and a report.

Runs the studies of :mod:`tailload.paper.studies`, checks the paper's claims in numbers
(:mod:`tailload.paper.claims`), draws every registered figure
(:data:`tailload.paper.figures.FIGURES`) and writes into ``--out`` (default
``./tailload-results``):

- ``figNN_*.png`` (300 dpi) and, on request, ``.pdf`` and ``.svg`` (editable text):
  the paper's Figs. 5-13 and a 3D view of bending out of the vertical plane;
- ``fig_closed_loop.*``: closing the paper's loop: the required actuation of modes M1
  and M4 fed open loop to the forward Cosserat model, its motion and base loading
  against the prescribed ones (skipped with ``--no-forward``);
- ``figNN_*.csv``: the data of each figure, tidy (one row per sample, case and part),
  units in the column names;
- ``tailload-results.nc``: everything in one NetCDF file (base wrench series of every
  case, curvatures, shapes at maximum deformation, the case files, the claims);
- ``report.md`` and ``report.html`` (self-contained): every claim once with the numbers
  measured now, the readings of the paper, each figure with links to its claims;
- ``cases/*.toml``: the case files of every study, ready for ``tailload run``.

The closed loop and the figures run in worker processes (two by default) while the
main process computes the studies, the claims and the NetCDF file. Every file is
written atomically. See ``docs/reproduce.md``.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tailload.paper.claims import check_claims, check_closed_loop
from tailload.paper.figures import (
    FIGURES,
    LOOP_SPAN,
    LOOP_STEM,
    FigureData,
    closed_loop_frame,
    loading_frame,
    render_figure,
    shape_frame,
)
from tailload.paper.report import Claim, FigureEntry, render_html, render_markdown
from tailload.paper.studies import STUDY_NAMES, Part, StudyRun, case_path, load_study, run_study
from tailload.plotting.style import FORMATS, readable
from tailload.results.files import atomic_path, probe_directory, write_dataset

if TYPE_CHECKING:
    import xarray

    from tailload.results.closed_loop import ClosedLoop

__all__ = [
    "FORWARD_MODES",
    "DEFAULT_FORMATS",
    "LOOP_SPAN",
    "LOOP_STEM",
    "reproduce",
    "Reproduction",
    "prepare_out_dir",
    "parse_formats",
    "run_closed_loops",
    "closed_loop_frame",
    "loading_frame",
    "shape_frame",
    "build_dataset",
]


DEFAULT_OUT = Path("tailload-results")
NETCDF_NAME = "tailload-results.nc"
_PARTS: tuple[Part, ...] = ("total", "gravity", "inertia")
_LOOP_KINDS = ("prescribed", "forward")

#: Paper modes whose required actuation is fed to the forward model (closing the loop).
FORWARD_MODES: tuple[str, ...] = ("M1", "M4")
#: Image formats written by default: PNG at 300 dpi (the report embeds it). The vector
#: files for a paper, PDF and SVG with editable text, on request
#: (``--formats png,pdf,svg``): they take longer to write than the rest of the run.
DEFAULT_FORMATS: tuple[str, ...] = ("png",)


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
        probe_directory(path, ".tailload-probe.")
    except OSError as exc:
        raise ValueError(
            f"{option}: directory {path} is not writable ({exc.strerror or exc})"
        ) from None
    return path


def parse_formats(text: str | Sequence[str], option: str = "--formats") -> tuple[str, ...]:
    """Image formats from ``"png,pdf,svg"`` (or a sequence): PNG first (the report embeds it).

    Raises
    ------
    ValueError
        Naming ``option``: an empty list or a format not in ``png, pdf, svg``.
    """
    items = text.split(",") if isinstance(text, str) else list(text)
    names = [x.strip().lower() for x in items if x.strip()]
    bad = [x for x in names if x not in FORMATS]
    if bad or not names:
        got = ", ".join(bad) if bad else "nothing"
        raise ValueError(
            f"{option}: must be a comma-separated list of {', '.join(FORMATS)}, got {got}"
        )
    return tuple(dict.fromkeys(["png", *names]))


# -- text files ---------------------------------------------------------------------------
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
            "claim_criterion": (("claim",), np.array([c.criterion for c in claims], dtype=object)),
            "claim_by_construction": (
                ("claim",),
                np.array([int(c.by_construction) for c in claims], dtype=np.int8),
                {"long_name": "1 if the claim holds by construction of the model or study, else 0"},
            ),
            "claim_construction": (
                ("claim",),
                np.array([c.construction for c in claims], dtype=object),
                {"long_name": "why the claim holds by construction (empty for a finding)"},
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


def _closed_loops_job(modes: Sequence[str], span: float) -> tuple[dict[str, ClosedLoop], float]:
    """Worker job: :func:`run_closed_loops` and its wall time [s]."""
    start = time.perf_counter()
    loops = run_closed_loops(modes, span=span)
    return loops, time.perf_counter() - start


def _import_plotting() -> None:
    """Import matplotlib (Agg), pyplot, pandas and xarray: done once before the workers
    fork, so that they start with them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import pandas  # noqa: F401
    import xarray  # noqa: F401


def _ready() -> None:
    """Worker job that does nothing: it starts the workers (fork) before any thread."""


class _Inline(Executor):
    """An executor that runs each job at once in this process (``workers=1``)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        future: Future[Any] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # handed to the caller by future.result()
            future.set_exception(exc)
        return future


def _executor(workers: int) -> Executor:
    """Worker processes, or inline for one worker."""
    if workers <= 1:
        return _Inline()
    import multiprocessing
    import sys

    # fork (Linux): the workers start with this process's imports; elsewhere spawn
    # (fork is unsafe with macOS system frameworks), the jobs pickle either way
    method = "fork" if sys.platform.startswith("linux") else "spawn"
    context = multiprocessing.get_context(method)
    return ProcessPoolExecutor(max_workers=workers, mp_context=context)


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


def _figure_data(
    stem: str, runs: Mapping[str, StudyRun], loops: Mapping[str, ClosedLoop]
) -> FigureData:
    spec = FIGURES[stem]
    return FigureData(
        runs={name: runs[name] for name in spec.studies},
        loops=dict(loops) if spec.loops else {},
    )


def reproduce(
    out: str | Path = DEFAULT_OUT,
    *,
    progress: bool = False,
    formats: Sequence[str] = DEFAULT_FORMATS,
    forward: Sequence[str] = FORWARD_MODES,
    workers: int | None = None,
) -> Reproduction:
    """Run every study, check the claims and write figures, data and the report.

    Parameters
    ----------
    out : str or Path
        Output directory (created if missing).
    progress : bool
        Show a progress bar on stderr (only when stderr is a terminal).
    formats : sequence of str
        Image formats of every figure, among ``png``, ``pdf``, ``svg`` (PNG is always
        written: the report embeds it).
    forward : sequence of str
        Paper modes to close the loop for (:func:`run_closed_loops`); empty to skip
        the forward model (``--no-forward``).
    workers : int, optional
        Processes that run the closed loop and draw the figures beside the main one
        (default: 2, or 1 on a one-CPU machine; 1 runs everything in this process).
        The files do not depend on it.

    Returns
    -------
    Reproduction

    Raises
    ------
    ValueError
        If ``out`` is not a writable directory (the message names ``--out``), or for
        an unknown format (``--formats``) or ``workers`` below 1.
    """
    start = time.perf_counter()
    formats = parse_formats(formats)
    if workers is not None and workers < 1:
        raise ValueError(f"workers: must be >= 1, got {workers}")
    out_dir = prepare_out_dir(out)
    forward = tuple(forward)
    n_workers = workers if workers is not None else min(2, os.cpu_count() or 1)
    files: list[Path] = []
    runs: dict[str, StudyRun] = {}
    _import_plotting()
    pool = _executor(n_workers)
    try:
        # the workers start now, before the progress bar's thread; the forward model runs
        # first, in a worker, while this process computes the studies
        pool.submit(_ready)
        loop_job = pool.submit(_closed_loops_job, forward, LOOP_SPAN) if forward else None
        with _progress(progress) as bar:
            task = bar.add_task("studies", total=len(STUDY_NAMES))
            for name in STUDY_NAMES:
                bar.update(task, description=f"study {name}")
                runs[name] = run_study(load_study(name))
                bar.advance(task)
            bar.update(task, description="studies")
            stems = [s for s, spec in FIGURES.items() if not spec.loops or forward]
            fig_task = bar.add_task("figures and data", total=len(stems))
            jobs: dict[str, Future[tuple[FigureEntry, list[Path]]]] = {}
            for stem in stems:
                if not FIGURES[stem].loops:
                    data = _figure_data(stem, runs, {})
                    jobs[stem] = pool.submit(render_figure, stem, data, out_dir, formats)
            check = bar.add_task("claims", total=1)
            claims = check_claims(runs)
            bar.advance(check)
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
            loops: dict[str, ClosedLoop] = {}
            checks: list[Claim] = []
            loop_elapsed = 0.0
            if loop_job is not None:
                loop_task = bar.add_task(f"closing the loop {', '.join(forward)}", total=1)
                loops, loop_elapsed = loop_job.result()
                checks = check_closed_loop(loops, figure=LOOP_STEM)
                bar.advance(loop_task)
                for stem in stems:
                    if FIGURES[stem].loops:
                        data = _figure_data(stem, runs, loops)
                        jobs[stem] = pool.submit(render_figure, stem, data, out_dir, formats)
            write = bar.add_task("NetCDF, report", total=2)
            files.append(
                _write_netcdf(build_dataset(runs, claims, loops, checks), out_dir / NETCDF_NAME)
            )
            bar.advance(write)
            entries = []
            for stem in stems:
                bar.update(fig_task, description=f"figure {stem}")
                entry, written = jobs[stem].result()
                entries.append(entry)
                files += written
                bar.advance(fig_task)
            bar.update(fig_task, description="figures and data")
            elapsed = time.perf_counter() - start
            import tailload

            meta = {
                "tailload": tailload.__version__,
                "cases": f"{sum(len(sr.runs) for sr in runs.values())} in {len(runs)} studies, "
                f"{runs['modes'].runs[0].time.size} time samples each",
                "run time (studies, claims, figures, data; report excluded)": f"{elapsed:.1f} s",
                "closing the loop (forward model)": (
                    f"{', '.join(forward)}, {loop_elapsed:.1f} s "
                    + (
                        "in a worker process beside the studies and figures"
                        if n_workers > 1
                        else "in this process, before the studies"
                    )
                    + " (numba compiles the kernel on first use, about 5 s, cached afterwards)"
                    if forward
                    else "skipped (--no-forward)"
                ),
                "figures": f"{len(entries)}, as {', '.join(formats)} (PNG at 300 dpi), drawn in "
                f"{n_workers} process{'es' if n_workers > 1 else ''}",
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
                    render_html(entries, claims, meta, png.__getitem__, checks),
                    out_dir / "report.html",
                )
            )
            bar.advance(write)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return Reproduction(
        out=out_dir,
        files=tuple(files),
        claims=tuple(claims),
        figures=tuple(entries),
        runs=runs,
        elapsed=time.perf_counter() - start,
        checks=tuple(checks),
        loops=loops,
        loop_elapsed=loop_elapsed,
    )

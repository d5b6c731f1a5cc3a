"""Running a sweep: chunks of cases on local processes or a Dask cluster, resumable.

The cases of a :class:`~tailload.sweeps.design.Design` are cut into chunks of contiguous
case indices. Each chunk is one task (:func:`run_chunk`): it builds its cases from
the base table and computes their metrics (and, if asked, series) with
:func:`tailload.sweeps.metrics.case_metrics`. Tasks run

- in this process when there is one worker,
- on local processes (``concurrent.futures.ProcessPoolExecutor``, all cores by
  default), or
- on a Dask distributed cluster given by its scheduler address (``dask`` and
  ``distributed`` are imported only then; workers need tailload installed).

Every finished chunk is written atomically to ``PARTS/cases-START-STOP.nc`` beside
the output (a NetCDF-4 file made with h5py from the chunk's arrays, without xarray:
:func:`tailload.results.netcdf4_writer.arrays_bytes`), with a ``manifest.json`` that
fingerprints the design. An interrupted
sweep keeps its finished chunks; ``resume=True`` computes only the missing cases
(with any chunk size). Results are placed by case index, so they do not depend on
the chunk size, the number of workers or the order in which tasks finish.

The parts directory is tailload's own (:class:`PartsDirectory`): it carries a marker file,
and a directory without it (or a symbolic link) is never used or deleted; one sweep at a
time holds it (an exclusive lock on a file inside, for the whole run), so two sweeps
writing the same output cannot mix their cases; every part carries the design's
fingerprint and a part of another design is an error, never assembled. Local workers
die with the process that started them (Linux: ``PR_SET_PDEATHSIG``; elsewhere a
watchdog on the parent process) and leave Ctrl-C to it.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import pickle
import re
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Generator, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

import tailload
from tailload.cases.tail_case import Case, parse_case
from tailload.model.loading import QuadratureOptions
from tailload.results.files import atomic_path, deferred_signals, write_bytes
from tailload.sweeps.design import (
    Design,
    SweepError,
    TablePatcher,
    apply_values,
    first_invalid,
    parameter_unit,
    validate_design,
)
from tailload.sweeps.metrics import (
    SERIES,
    PreparedCase,
    case_metrics,
    metric_attributes,
    metric_names,
    prepare_case,
    prepared_metrics,
)
from tailload.sweeps.robot_metrics import (
    append_robot_metrics,
    robot_metric_attributes,
    robot_metric_names,
)

if TYPE_CHECKING:
    import xarray

    from tailload.results.netcdf4_writer import Variable

__all__ = [
    "ChunkTask",
    "run_chunk",
    "run_design",
    "compute_design",
    "SweepResults",
    "sweep_results",
    "validate_cases",
    "plan_chunks",
    "default_chunk",
    "default_workers",
    "parts_directory",
    "PartsDirectory",
    "PARTS_MARKER",
    "build_dataset",
    "result_bytes",
    "check_result_size",
    "MAX_RESULT_BYTES",
    "mp_context",
    "worker_init",
    "stop_workers",
]

_PART_RE = re.compile(r"cases-(\d{8})-(\d{8})\.nc")
MANIFEST = "manifest.json"

#: The file that marks a parts directory as tailload's own (made with it, removed last).
PARTS_MARKER = ".tailload-sweep-parts"
_LOCK = ".lock"
_MARKER_TEXT = (
    "tailload keeps the finished cases of an unfinished sweep here and removes this directory\n"
    "when the sweep completes; continue the sweep with `tailload sweep ... --resume`.\n"
)

#: Most memory [bytes] the assembled results of a sweep may need (4 GiB): the metrics,
#: parameters and, with ``series``, the time and 18 base series of every case are held
#: in memory as float64 while the dataset is assembled and written.
MAX_RESULT_BYTES = 4 * 2**30


@dataclass(frozen=True, slots=True, kw_only=True)
class ChunkTask:
    """One task: cases ``start .. stop - 1`` of a design.

    Parameters
    ----------
    base : dict
        The base case table.
    names : tuple of str
        Parameter paths.
    values : ndarray, shape (stop - start, len(names))
        The chunk's parameter values (SI).
    start : int
        Index of the chunk's first case.
    series : bool
        Also return the base series.
    options : QuadratureOptions or None
        Numerical settings.
    cases : bytes or None
        The chunk's cases already built and checked from these values (a pickled list of
        :class:`~tailload.cases.tail_case.Case`, see :func:`validate_cases`), or None:
        the task builds them from ``base`` and ``values``.
    """

    base: dict[str, Any]
    names: tuple[str, ...]
    values: NDArray[np.float64]
    start: int
    series: bool = False
    options: QuadratureOptions | None = None
    cases: bytes | None = None

    @property
    def stop(self) -> int:
        """One past the chunk's last case index."""
        return self.start + int(self.values.shape[0])


def run_chunk(task: ChunkTask) -> dict[str, Any]:
    """Compute one chunk (runs on a worker).

    Returns
    -------
    dict
        ``start``, ``stop``; ``metrics`` ``(n, n_metrics)``; ``cpu_seconds`` (process
        CPU time spent); with ``task.series`` also ``time`` ``(n, n_t)`` [s] and
        ``series`` ``(n, n_t, 18)`` [N], [N m].
    """
    cpu0 = time.process_time()
    rows: list[Any] = []
    times: list[Any] = []
    series: list[Any] = []
    patch = TablePatcher(task.base, task.names, shared=True)  # the tables are only read
    built: list[Case] | None = None
    if task.cases is not None:
        built = pickle.loads(task.cases)
        if len(built) != task.values.shape[0]:
            raise RuntimeError(
                f"sweep: chunk {task.start}..{task.stop - 1} carries {len(built)} built cases"
            )
    n = task.values.shape[0]
    for a in range(0, n, PREPARED_BLOCK):
        block = range(a, min(a + PREPARED_BLOCK, n))
        prepared = [_prepare(task, patch, built, i) for i in block]
        for i, ready in zip(block, prepared):
            row = task.values[i]
            try:
                if isinstance(ready, Exception):  # raised here, in the order of the cases
                    raise ready
                result = prepared_metrics(ready, series=task.series)
                values = append_robot_metrics(
                    result.values, task.base, patch, row, ready.case, task.options
                )
            except (ValueError, ArithmeticError) as exc:  # name the design that failed
                pairs = ", ".join(f"{n}={v:.6g}" for n, v in zip(task.names, row))
                raise SweepError(f"design {task.start + i} ({pairs}): {exc}") from exc
            rows.append(values)
            if task.series:
                times.append(result.time)
                series.append(result.series)
    out: dict[str, Any] = {
        "start": task.start,
        "stop": task.stop,
        "metrics": np.stack(rows),
        "cpu_seconds": time.process_time() - cpu0,
    }
    if task.series:
        out["time"] = np.stack(times)
        out["series"] = np.stack(series)
    return out


#: Cases of a task prepared (built if need be, checked, laid out: :func:`prepare_case`)
#: before their loads and metrics are computed: the Python work of a few cases in a row
#: runs with its code in the processor's caches (about 60 us a case less on a 2 GHz core).
PREPARED_BLOCK = 16


def _prepare(
    task: ChunkTask, patch: TablePatcher, built: list[Case] | None, i: int
) -> PreparedCase | ValueError | ArithmeticError:
    """Case ``i`` of a task prepared, or the error it raised (for :func:`run_chunk` to raise
    in its turn, so that the design named is the first that fails)."""
    if built is None:
        table = patch(task.values[i])
        table["name"] = f"design-{task.start + i}"
    try:
        case = built[i] if built is not None else parse_case(table)
        return prepare_case(case, options=task.options)
    except (ValueError, ArithmeticError) as exc:
        return exc


def warm_engine(task: ChunkTask) -> None:
    """Load the compiled loading loop in this process by computing the task's first case.

    Done once before local workers are forked (they inherit it instead of each loading
    numba's cache, about 0.3 s); a case that fails is left for the task to report.
    """
    table = apply_values(task.base, task.names, task.values[0])
    table["name"] = f"design-{task.start}"
    with contextlib.suppress(ValueError, ArithmeticError):
        case_metrics(parse_case(table), options=task.options)


# -- validation ------------------------------------------------------------------------
#: Fewest cases worth validating on worker processes (below, starting them costs more).
PARALLEL_VALIDATION_CASES = 2000


#: Most cases whose built form :func:`validate_cases` keeps for the computation (a case
#: pickles to about 300 bytes: 60 MB at most); beyond, the tasks build their cases again.
KEEP_BUILT_CASES = 200_000

#: Built cases by chunk: ``(start, stop)`` -> the pickled list of their
#: :class:`~tailload.cases.tail_case.Case` (see :attr:`ChunkTask.cases`).
BuiltCases = dict[tuple[int, int], bytes]


def _validate_block(
    base: dict[str, Any],
    names: tuple[str, ...],
    values: NDArray[np.float64],
    start: int,
    keep: bool,
) -> tuple[tuple[int, str] | None, bytes | None]:
    """:func:`~tailload.sweeps.design.first_invalid` of a block, and, with ``keep`` and
    every case valid, the cases it built, pickled (runs on a worker)."""
    parsed: list[Case] | None = [] if keep else None
    bad = first_invalid(base, names, values, start, parsed=parsed)
    if bad is not None or parsed is None:
        return bad, None
    return None, pickle.dumps(parsed, protocol=pickle.HIGHEST_PROTOCOL)


def validate_cases(
    design: Design,
    workers: int | None = None,
    *,
    chunk: int | None = None,
    keep: bool = False,
    warm: bool = False,
    meanwhile: Callable[[], None] | None = None,
) -> BuiltCases:
    """:func:`~tailload.sweeps.design.validate_design` on local worker processes.

    Every case is built and checked before this returns; the error raised is the one
    :func:`~tailload.sweeps.design.validate_design` raises (the bad case of lowest index),
    whatever order the blocks finish in. With one worker, or fewer than
    :data:`PARALLEL_VALIDATION_CASES` cases, it runs in this process. Nothing is computed
    or written.

    Parameters
    ----------
    design : Design
        The design.
    workers : int, optional
        Local worker processes; default all cores.
    chunk : int, optional
        Cases per task of the computation that follows (default :func:`default_chunk`):
        with ``keep``, the cases are checked in these chunks.
    keep : bool
        Return the built cases, so that :func:`run_design` (``built=``) computes them
        without building them again (a case is built and checked once). Not beyond
        :data:`KEEP_BUILT_CASES` cases (an empty result).
    warm : bool
        Meanwhile load the compiled engine in this process (:func:`warm_engine`; local
        workers forked by :func:`run_design` then inherit it); only when the workers are
        forked.
    meanwhile : callable, optional
        Called once in this process while worker processes validate (not when it
        validates alone), e.g. to import the modules that will write the results.

    Returns
    -------
    BuiltCases
        With ``keep``, the pickled cases of every chunk; else empty.

    Raises
    ------
    SweepError
        ``design 12 (path=value, ...): key: rule`` for the first case that breaks a rule.
    """
    n = design.n_cases
    workers = workers or default_workers()
    keep = keep and n <= KEEP_BUILT_CASES
    parallel = workers > 1 and n >= PARALLEL_VALIDATION_CASES
    base, names = design.sweep.base, design.names
    built: BuiltCases = {}
    if not parallel:
        if not keep:
            validate_design(design)
            return built
        for a, b in plan_chunks(n, chunk or default_chunk(n, workers)):
            bad, blob = _validate_block(base, names, design.values[a:b], a, True)
            if bad is not None:
                raise SweepError(bad[1])
            assert blob is not None
            built[(a, b)] = blob
        return built
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    size = (chunk or default_chunk(n, workers)) if keep else math.ceil(n / (4 * workers))
    blocks = plan_chunks(n, size)
    context = mp_context()
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=context,
        initializer=worker_init,
        initargs=(os.getpid(), context.get_start_method()),
    )
    first: tuple[int, str] | None = None
    finished_all = False
    try:
        pending = {
            pool.submit(_validate_block, base, names, design.values[a:b], a, keep): (a, b)
            for a, b in blocks
        }
        if warm and context.get_start_method() == "fork":
            warm_engine(ChunkTask(base=base, names=names, values=design.values[:1], start=0))
        if meanwhile is not None:
            meanwhile()
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                where = pending.pop(fut)
                bad, blob = fut.result()
                if bad is not None and (first is None or bad[0] < first[0]):
                    first = bad
                if blob is not None:
                    built[where] = blob
            if first is not None:  # blocks after the bad case cannot change the answer
                for fut in [f for f, (a, _b) in pending.items() if a > first[0]]:
                    fut.cancel()
                    del pending[fut]
        finished_all = True  # blocks still running after a bad case are waited for (< 1 s)
    finally:
        if not finished_all:  # interrupted or failed: stop the running blocks now
            stop_workers(pool)
        pool.shutdown(wait=True, cancel_futures=True)
    if first is not None:
        raise SweepError(first[1])
    return built


# -- planning ----------------------------------------------------------------------------
def default_workers() -> int:
    """Cores available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def default_chunk(n_cases: int, workers: int) -> int:
    """Cases per task: about 8 tasks per worker, at most 1,000 cases (about 1.5 s) each.

    Every task costs the sweep process a part file to write (about 13 ms for 625 cases on
    a slow 2-core machine, most of it the flush to disk): fewer, larger tasks leave the
    cores to the workers.
    """
    return int(min(1000, max(1, math.ceil(n_cases / (8 * max(1, workers))))))


def plan_chunks(
    n_cases: int, chunk: int, done: Iterable[tuple[int, int]] = ()
) -> list[tuple[int, int]]:
    """``(start, stop)`` ranges of at most ``chunk`` cases covering what is not ``done``."""
    if chunk < 1:
        raise ValueError(f"chunk: must be >= 1, got {chunk}")
    todo = np.ones(n_cases, dtype=bool)
    for a, b in done:
        todo[a:b] = False
    out: list[tuple[int, int]] = []
    i = 0
    while i < n_cases:
        if not todo[i]:
            i += 1
            continue
        j = i
        while j < n_cases and todo[j] and j - i < chunk:
            j += 1
        out.append((i, j))
        i = j
    return out


def parts_directory(out: str | Path) -> Path:
    """Where the finished chunks of a sweep writing ``out`` are kept: ``OUT.parts``."""
    out = Path(out)
    return out.with_name(out.name + ".parts")


class PartsDirectory:
    """The directory of a sweep's finished chunks, locked by this process while it runs.

    Parameters
    ----------
    path : str or Path
        ``OUT.parts`` (see :func:`parts_directory`).
    command : str
        The command that writes it (``"sweep"``, ``"optimize"``), named when another
        run holds the lock.

    Notes
    -----
    :meth:`acquire` creates the directory with its marker file (:data:`PARTS_MARKER`,
    made in a hidden directory that is renamed into place, so no other process sees it
    without its marker) or takes an existing one that has the marker, and holds an
    exclusive lock (``fcntl.flock``) on a file in it until :meth:`release`. A path that is
    a symbolic link, not a directory, or a directory without the marker is refused, as is
    a directory another sweep holds. :meth:`remove` deletes only the files tailload
    makes there, and the directory if nothing else is left.
    """

    def __init__(self, path: str | Path, command: str = "sweep") -> None:
        self.path = Path(path)
        self.command = command  # named in the message when another run holds the lock
        self.created = False
        self._fd: int | None = None

    # -- checks -----------------------------------------------------------------------
    def check(self) -> None:
        """Refuse a path tailload must not use (before any work; no lock taken).

        Raises
        ------
        SweepError
            The path is a symbolic link, not a directory, or a directory without the marker.
        """
        p = self.path
        away = "move it away or choose another --out"
        if os.path.islink(p):
            raise SweepError(
                f"--out: {p} is a symbolic link; a sweep keeps its finished cases in a directory "
                f"of that name and never follows a link there: {away}"
            )
        if not os.path.lexists(p):
            return
        if not p.is_dir():
            raise SweepError(
                f"--out: {p} exists and is not a directory; a sweep keeps its finished cases in "
                f"a directory of that name: {away}"
            )
        marker = p / PARTS_MARKER
        if os.path.islink(marker) or not marker.is_file():
            raise SweepError(
                f"--out: {p} is a directory that tailload did not make (it has no "
                f"{PARTS_MARKER} file); a sweep keeps its finished cases there and deletes the "
                f"directory when done: {away}"
            )

    def _busy(self) -> SweepError:
        out = self.path.with_name(self.path.name.removesuffix(".parts"))
        return SweepError(
            f"--out: another tailload {self.command} is writing {out} (it holds {self.path}); wait for it "
            f"to finish or choose another --out"
        )

    # -- locking ----------------------------------------------------------------------
    def acquire(self) -> PartsDirectory:
        """Create or take the directory and lock it (see the class notes); returns ``self``."""
        if self._fd is not None:
            return self
        for _ in range(20):  # only a sweep removing the directory meanwhile makes us retry
            self.check()
            if not os.path.lexists(self.path):
                if self._create():
                    return self
                continue
            try:
                fd = os.open(self.path / _LOCK, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o666)
            except FileNotFoundError:  # removed meanwhile
                continue
            if not _lock(fd):
                os.close(fd)
                raise self._busy()
            try:  # the sweep that held it may have removed the directory meanwhile
                same = (
                    os.stat(self.path / _LOCK, follow_symlinks=False).st_ino == os.fstat(fd).st_ino
                )
            except FileNotFoundError:
                same = False
            if same and (self.path / PARTS_MARKER).is_file():
                self._fd = fd
                return self
            os.close(fd)
        raise self._busy()

    def _create(self) -> bool:
        parent = self.path.parent if str(self.path.parent) else Path(".")
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", dir=parent))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)
        (tmp / PARTS_MARKER).write_text(_MARKER_TEXT)
        fd = os.open(tmp / _LOCK, os.O_RDWR | os.O_CREAT, 0o666)
        _lock(fd)
        try:
            if os.path.lexists(self.path):
                raise FileExistsError(self.path)
            os.rename(tmp, self.path)
        except OSError:
            os.close(fd)
            _remove_ours(tmp)
            return False
        self._fd = fd
        self.created = True
        return True

    def release(self) -> None:
        """Let other sweeps use the directory (if it is still there)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def remove(self) -> None:
        """Delete the directory: only the files tailload makes there, then the directory if empty.

        The directory is first renamed to a hidden name beside it, so no other sweep can
        take it while its files go. The lock is released.
        """
        if self._fd is None:
            self.check()
        if os.path.islink(self.path) or not self.path.is_dir():
            self.release()
            return
        parent = self.path.parent if str(self.path.parent) else Path(".")
        doomed = parent / f".{self.path.name}.removing.{os.getpid()}.{os.urandom(4).hex()}"
        try:
            os.rename(self.path, doomed)
        except OSError:
            doomed = self.path
        _remove_ours(doomed)
        if doomed != self.path and doomed.is_dir():  # someone else's files were left: put back
            with contextlib.suppress(OSError):
                os.rename(doomed, self.path)
        self.release()

    def __enter__(self) -> PartsDirectory:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def _lock(fd: int) -> bool:
    """An exclusive lock on an open file, without waiting; False if another process holds it."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no locking
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


_OURS = re.compile(
    r"(cases-\d{8}-\d{8}\.nc|manifest\.json|\.lock|\.(cases-\d{8}-\d{8}|manifest)\..+\.tmp(\.nc|\.json)?)"
)


def _remove_ours(directory: Path) -> None:
    """Unlink the files tailload makes in a parts directory (never following a link), the
    marker last, then the directory if nothing else is in it."""
    for entry in os.scandir(directory):
        if entry.name != PARTS_MARKER and _OURS.fullmatch(entry.name):
            if entry.is_symlink() or entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
    with contextlib.suppress(FileNotFoundError):
        os.unlink(directory / PARTS_MARKER)
    with contextlib.suppress(OSError):  # not empty: someone else's files stay, and so does it
        os.rmdir(directory)


def _existing_parts(parts: Path) -> list[tuple[int, int, Path]]:
    found = []
    for p in sorted(parts.glob("cases-*.nc")):
        m = _PART_RE.fullmatch(p.name)
        if m:
            found.append((int(m.group(1)), int(m.group(2)), p))
    return found


def _manifest(design: Design, series: bool, names: tuple[str, ...]) -> dict[str, Any]:
    return {
        "fingerprint": design.fingerprint(),
        "n_cases": design.n_cases,
        "series": bool(series),
        "metrics": list(names),
        "tailload": tailload.__version__,
    }


# -- memory ---------------------------------------------------------------------------------
def result_bytes(design: Design, series: bool = False) -> dict[str, int]:
    """Memory the assembled results of a design need, by part, without computing anything.

    Parameters
    ----------
    design : Design
        The design.
    series : bool
        Whether the base series are kept.

    Returns
    -------
    dict
        ``metrics`` (``n_cases x n_metrics x 8``), ``parameters``
        (``n_cases x n_names x 8``), ``series`` (``n_cases x samples x 19 x 8``: time and
        the 18 series; 0 without ``series``), ``samples`` (time samples per case) and
        ``total`` [bytes].
    """
    n = design.n_cases
    n_metrics = len(metric_names(len(design.sweep.base["tail"]["segments"])))
    n_metrics += len(robot_metric_names(design.sweep.base))
    samples = int(design.sweep.base["trajectory"]["samples"])
    if "trajectory.samples" in design.names:
        samples = int(np.max(design.values[:, design.names.index("trajectory.samples")]))
    out = {
        "metrics": n * n_metrics * 8,
        "parameters": n * len(design.names) * 8,
        "series": n * samples * (1 + len(SERIES)) * 8 if series else 0,
        "samples": samples,
    }
    out["total"] = out["metrics"] + out["parameters"] + out["series"]
    return out


def check_result_size(design: Design, series: bool = False) -> None:
    """Refuse a sweep whose results would need more than :data:`MAX_RESULT_BYTES`.

    Raises
    ------
    SweepError
        With the estimate: cases, samples, series and bytes (before any work starts).
    """
    need = result_bytes(design, series)
    if need["total"] <= MAX_RESULT_BYTES:
        return
    n = design.n_cases
    limit = f"{MAX_RESULT_BYTES / 2**30:.1f} GiB (tailload.sweeps.execution.MAX_RESULT_BYTES)"
    total = f"{need['total'] / 2**30:.1f} GiB"
    if series and need["series"] > 0:
        raise SweepError(
            f"--series: {n:,} cases x {need['samples']:,} samples (trajectory.samples) x "
            f"{1 + len(SERIES)} series (time and the 18 base series) x 8 bytes = "
            f"{need['series'] / 2**30:.1f} GiB of series ({total} with the metrics), more than "
            f"the limit of {limit}; run without --series, or with fewer cases or samples"
        )
    raise SweepError(
        f"design: {n:,} cases x {need['metrics'] // (8 * n):,} metrics x 8 bytes = {total} of "
        f"results, more than the limit of {limit}; split the sweep into smaller ones"
    )


# -- running -------------------------------------------------------------------------------
def run_design(
    design: Design,
    *,
    parts_dir: str | Path | PartsDirectory,
    series: bool = False,
    workers: int | None = None,
    chunk: int | None = None,
    scheduler: Any = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    on_chunk: Callable[[int], None] | None = None,
    options: QuadratureOptions | None = None,
    keep_parts: bool = False,
    stats: dict[str, Any] | None = None,
    built: BuiltCases | None = None,
) -> xarray.Dataset:
    """Compute every case of a design and return the results as a dataset.

    :func:`compute_design` (same arguments), as an ``xarray.Dataset``
    (:meth:`SweepResults.to_dataset`; see :func:`build_dataset`).
    """
    return compute_design(
        design,
        parts_dir=parts_dir,
        series=series,
        workers=workers,
        chunk=chunk,
        scheduler=scheduler,
        resume=resume,
        progress=progress,
        on_chunk=on_chunk,
        options=options,
        keep_parts=keep_parts,
        stats=stats,
        built=built,
    ).to_dataset()


def compute_design(
    design: Design,
    *,
    parts_dir: str | Path | PartsDirectory,
    series: bool = False,
    workers: int | None = None,
    chunk: int | None = None,
    scheduler: Any = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    on_chunk: Callable[[int], None] | None = None,
    options: QuadratureOptions | None = None,
    keep_parts: bool = False,
    stats: dict[str, Any] | None = None,
    built: BuiltCases | None = None,
) -> SweepResults:
    """Compute every case of a design and return the results as arrays.

    Parameters
    ----------
    design : Design
        The validated design (see :func:`tailload.sweeps.design.validate_design`).
    parts_dir : str, Path or PartsDirectory
        Directory for finished chunks (created with its marker; removed at the end unless
        ``keep_parts``). A path is locked for the call; a :class:`PartsDirectory` the
        caller holds stays locked after it (to write the outputs before removing it).
    series : bool
        Keep the full base series of every case.
    workers : int, optional
        Local worker processes; default all cores. Ignored with ``scheduler``.
    chunk : int, optional
        Cases per task; default :func:`default_chunk`.
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (or a connected client): run the tasks there.
    resume : bool
        Continue an interrupted sweep from the chunks in ``parts_dir``; without
        it, existing chunks are an error (nothing is overwritten silently).
    progress : callable(done, total), optional
        Called with the number of finished cases after every chunk (and once at start).
    on_chunk : callable(count), optional
        Called after each chunk is stored, with the number stored in this run
        (a test hook: raising there simulates an interruption).
    options : QuadratureOptions, optional
        Numerical settings of the engine.
    keep_parts : bool
        Keep ``parts_dir`` after success.
    stats : dict, optional
        Filled with ``cases_computed``, ``chunks``, ``chunk``, ``cpu_seconds`` (worker CPU
        time of this run), ``compute_seconds`` and ``assemble_seconds`` (wall clock).
    built : BuiltCases, optional
        Cases already built and checked, by chunk (:func:`validate_cases` with ``keep``
        and the same ``chunk``): a task of the same range computes them as they are.

    Returns
    -------
    SweepResults
        The variables and attributes of the dataset of :func:`build_dataset`; its
        :meth:`~SweepResults.netcdf_bytes` is the output file, made without xarray.

    Raises
    ------
    SweepError
        Another sweep holds ``parts_dir``; it is not tailload's (no marker, a symbolic
        link); it holds chunks and ``resume`` is false; a part belongs to another design.
    """
    names = metric_names(len(design.sweep.base["tail"]["segments"]))
    names += robot_metric_names(design.sweep.base)
    if series and "trajectory.samples" in design.names:
        raise SweepError(
            "parameters.trajectory.samples: --series needs the same number of samples in every case"
        )
    check_result_size(design, series)
    own = not isinstance(parts_dir, PartsDirectory)
    holder = parts_dir if isinstance(parts_dir, PartsDirectory) else PartsDirectory(parts_dir)
    holder.acquire()
    try:
        results = _run_locked(
            design,
            holder,
            names,
            series=series,
            workers=workers,
            chunk=chunk,
            scheduler=scheduler,
            resume=resume,
            progress=progress,
            on_chunk=on_chunk,
            options=options,
            stats=stats,
            built=built or {},
        )
        if not keep_parts:
            holder.remove()
    finally:
        if own:
            holder.release()
    return results


def _run_locked(
    design: Design,
    holder: PartsDirectory,
    names: tuple[str, ...],
    *,
    series: bool,
    workers: int | None,
    chunk: int | None,
    scheduler: Any,
    resume: bool,
    progress: Callable[[int, int], None] | None,
    on_chunk: Callable[[int], None] | None,
    options: QuadratureOptions | None,
    stats: dict[str, Any] | None,
    built: BuiltCases,
) -> SweepResults:
    parts = holder.path
    manifest = _manifest(design, series, names)
    existing = _existing_parts(parts)
    if existing:  # a directory with only a manifest holds nothing to lose: start afresh
        if not resume:
            raise SweepError(
                f"--resume: {parts} holds chunks of an unfinished sweep; pass --resume to continue "
                f"it, or delete the directory to start again"
            )
        try:
            old = json.loads((parts / MANIFEST).read_text())
        except (OSError, ValueError):
            raise SweepError(f"--resume: {parts / MANIFEST} is missing or unreadable") from None
        for key in ("fingerprint", "series", "metrics"):
            if old.get(key) != manifest[key]:
                what = {
                    "fingerprint": "the design",
                    "series": "--series",
                    "metrics": "the metrics",
                }[key]
                raise SweepError(
                    f"--resume: {what} changed since the interrupted sweep in {parts}; "
                    f"delete the directory to start again"
                )
    else:
        with atomic_path(parts / MANIFEST) as tmp:
            tmp.write_text(json.dumps(manifest, indent=1))
    n = design.n_cases
    done_ranges = [(a, b) for a, b, _ in existing]
    done = sum(b - a for a, b in done_ranges)
    n_workers = workers or default_workers()
    size = chunk or default_chunk(n, n_workers)
    todo = plan_chunks(n, size, done_ranges)
    if progress is not None:
        progress(done, n)
    base, keys = design.sweep.base, design.names

    def tasks() -> Iterator[ChunkTask]:
        for a, b in todo:
            yield ChunkTask(
                base=base,
                names=keys,
                values=design.values[a:b],
                start=a,
                series=series,
                options=options,
                cases=built.get((a, b)),
            )

    collected = _Results(n, len(names), series)
    stored, cpu, computed = 0, 0.0, 0
    t0 = time.perf_counter()
    try:
        with contextlib.closing(_execute(tasks(), len(todo), n_workers, scheduler)) as results:
            for result in results:
                _write_part(parts, result, manifest["fingerprint"])
                collected.add(result)
                done += result["stop"] - result["start"]
                computed += result["stop"] - result["start"]
                cpu += result["cpu_seconds"]
                stored += 1
                if progress is not None:
                    progress(done, n)
                if on_chunk is not None:
                    on_chunk(stored)
    except BaseException:
        if not existing and stored == 0:  # nothing finished: leave no directory behind
            holder.remove()
        raise
    t1 = time.perf_counter()
    # the chunks of this run are in memory; the parts of an earlier run are read back
    _assemble(parts, existing, collected, manifest["fingerprint"])
    assembled = sweep_results(
        design, collected.metrics, collected.times, collected.series, metric_list=names
    )
    if stats is not None:
        stats.update(
            cases_computed=computed,
            chunks=stored,
            chunk=size,
            cpu_seconds=cpu,
            compute_seconds=t1 - t0,
            assemble_seconds=time.perf_counter() - t1,
        )
    return assembled


def _execute(
    tasks: Iterator[ChunkTask], n_tasks: int, workers: int, scheduler: Any
) -> Generator[dict[str, Any], None, None]:
    """Run tasks and yield results as they finish (any order)."""
    if n_tasks == 0:
        return
    if scheduler is not None:
        yield from _execute_dask(tasks, scheduler)
        return
    if workers == 1 or n_tasks == 1:
        for task in tasks:
            yield run_chunk(task)
        return
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    queue = iter(tasks)
    first = next(queue, None)
    if first is None:  # pragma: no cover - n_tasks counts the tasks
        return
    context = mp_context()
    if context.get_start_method() == "fork":
        warm_engine(first)  # forked workers inherit the loaded engine
    elif context.get_start_method() == "forkserver":
        # the fork server imports numpy, scipy and tailload once, not every worker
        context.set_forkserver_preload(["__main__", "tailload.sweeps.execution"])
    pool = ProcessPoolExecutor(
        max_workers=min(workers, n_tasks),
        mp_context=context,
        initializer=worker_init,
        initargs=(os.getpid(), context.get_start_method()),
    )
    finished_all = False
    try:
        pending = {pool.submit(run_chunk, first)}
        for task in queue:  # keep at most 2 tasks per worker in flight
            pending.add(pool.submit(run_chunk, task))
            if len(pending) >= 2 * workers:
                break
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                nxt = next(queue, None)
                if nxt is not None:
                    pending.add(pool.submit(run_chunk, nxt))
                yield fut.result()
        finished_all = True
    finally:
        if not finished_all:  # interrupted or failed: stop the running tasks now
            stop_workers(pool)
        pool.shutdown(wait=True, cancel_futures=True)


#: ``prctl`` option: the signal a process gets when its parent dies (Linux).
_PR_SET_PDEATHSIG = 1


def worker_init(parent: int, method: str) -> None:
    """Set up a local worker process: it dies with the sweep process and ignores Ctrl-C.

    Ctrl-C reaches the whole process group; the sweep process handles it and stops the
    workers, which would otherwise print tracebacks of their own. With ``fork`` or
    ``spawn`` the kernel kills a worker whose parent (the sweep) dies, even by SIGKILL
    (Linux: ``PR_SET_PDEATHSIG``). With ``forkserver`` the parent is the fork server, which
    lives on as long as any worker does; so, and as a fallback everywhere, a watchdog
    thread ends the worker as soon as the sweep process has ended.

    Parameters
    ----------
    parent : int
        Process id of the sweep process.
    method : str
        Start method of the pool.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    ppid = os.getppid()
    if method != "forkserver" and ppid != parent:  # the sweep died before the prctl
        os._exit(1)
    threading.Thread(
        target=_watch_parent, args=(parent, ppid, method), daemon=True, name="parent-watch"
    ).start()


def _watch_parent(parent: int, ppid: int, method: str, interval: float = 0.5) -> None:
    """End this worker as soon as the sweep process ``parent`` has ended.

    Waits on a process file descriptor where there is one (Linux: immediate, also while the
    ended process is not yet reaped); otherwise polls every ``interval`` seconds whether this
    process was re-parented (``fork``, ``spawn``) or ``parent`` is gone (``forkserver``).
    """
    import select

    try:
        pidfd = os.pidfd_open(parent)  # type: ignore[attr-defined, unused-ignore]
    except (AttributeError, OSError):
        pidfd = None
    if pidfd is not None:
        select.select([pidfd], [], [])  # readable once the process has ended
        os._exit(1)
    while True:
        time.sleep(interval)
        if method != "forkserver" and os.getppid() != ppid:
            os._exit(1)
        try:
            os.kill(parent, 0)
        except ProcessLookupError:
            os._exit(1)
        except PermissionError:  # pragma: no cover - a process of another user took the id
            os._exit(1)


def stop_workers(pool: Any) -> None:
    """Kill a process pool's workers (their tasks are abandoned) and reap them.

    Parameters
    ----------
    pool : concurrent.futures.ProcessPoolExecutor
        The pool; its workers get SIGKILL and are joined (5 s each at most).
    """
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for proc in procs:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            proc.kill()
    for proc in procs:
        with contextlib.suppress(OSError, ValueError, AttributeError, AssertionError):
            proc.join(5.0)


def mp_context() -> Any:
    """The multiprocessing context of the local worker pools (sweeps, optimisation).

    ``fork`` when this process runs no other thread (fast, no re-import of ``__main__``);
    otherwise ``forkserver`` (never fork a process with running threads, e.g. a progress bar),
    which, like ``spawn``, imports the main script again: guard it with ``if __name__ == "__main__"``.

    Returns
    -------
    multiprocessing.context.BaseContext
    """
    import multiprocessing
    import threading

    methods = multiprocessing.get_all_start_methods()
    if "fork" in methods and threading.active_count() == 1:
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _execute_dask(tasks: Iterator[ChunkTask], scheduler: Any) -> Iterator[dict[str, Any]]:
    try:
        from distributed import Client, as_completed
    except ImportError:  # pragma: no cover - depends on the environment
        raise SweepError(
            "--scheduler: needs dask and distributed (pip install 'tailload[cluster]')"
        ) from None
    own = not isinstance(scheduler, Client)
    if own:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise SweepError(f"--scheduler: cannot connect to {scheduler}: {exc}") from None
    else:
        client = scheduler
    futures = []
    try:
        for task in tasks:
            futures.append(client.submit(run_chunk, task, pure=False))
        for fut in as_completed(futures):
            yield fut.result()
            fut.release()
    finally:
        for fut in futures:
            fut.cancel()
        if own:
            client.close()


# -- chunk files ------------------------------------------------------------------------
def _write_part(parts: Path, result: dict[str, Any], fingerprint: str) -> Path:
    """Write one finished chunk as ``PARTS/cases-START-STOP.nc``, atomically.

    The file is the NetCDF-4 file xarray would write of the chunk (variables ``metrics``
    (case, metric), with series ``time`` (case, sample) and ``series`` (case, sample,
    series), coordinate ``case``; attributes ``start``, ``stop``, ``fingerprint``), made
    by :func:`tailload.results.netcdf4_writer.arrays_bytes` with h5py alone: the sweep
    process never loads xarray while its workers compute.
    """
    from tailload.results.netcdf4_writer import Variable, arrays_bytes

    a, b = int(result["start"]), int(result["stop"])
    variables = {"metrics": Variable(("case", "metric"), np.asarray(result["metrics"]))}
    if "series" in result:
        variables["time"] = Variable(("case", "sample"), np.asarray(result["time"]))
        variables["series"] = Variable(("case", "sample", "series"), np.asarray(result["series"]))
    variables["case"] = Variable(("case",), np.arange(a, b, dtype=np.int64))
    target = parts / f"cases-{a:08d}-{b:08d}.nc"
    with atomic_path(target) as tmp:
        with deferred_signals():  # an interrupt inside HDF5's cleanup would be lost
            data = arrays_bytes(variables, {"start": a, "stop": b, "fingerprint": fingerprint})
        with deferred_signals():
            write_bytes(tmp, data)
    return target


@dataclass(frozen=True)
class _Part:
    """What a part file holds, as read back (arrays absent from the file are ``None``)."""

    fingerprint: Any
    start: int
    stop: int
    case: NDArray[np.int64]
    metrics: NDArray[np.float64] | None
    time: NDArray[np.float64] | None
    series: NDArray[np.float64] | None


def _read_part(path: Path) -> _Part:
    """Read a part file with h5py (parts of earlier tailload versions, written by xarray
    through h5netcdf, have the same layout).

    Raises
    ------
    OSError, KeyError, ValueError, TypeError
        Not an HDF5 file, or not laid out as a part.
    """
    import h5py

    from tailload.results.netcdf4_writer import NOT_A_VARIABLE

    def number(value: Any) -> int:
        values = np.asarray(value).reshape(-1)
        if values.size != 1 or values.dtype.kind not in "iu":
            return -1
        return int(values[0])

    def array(f: h5py.File, name: str) -> Any:
        # a variable named as a dimension ("series") is stored under a prefixed name
        obj = f.get(f"_nc4_non_coord_{name}")
        if obj is None:
            obj = f.get(name)
        if not isinstance(obj, h5py.Dataset):
            return None
        label = obj.attrs.get("NAME", b"")
        if isinstance(label, bytes) and label.startswith(NOT_A_VARIABLE):
            return None  # a dimension without a variable
        return obj[()]

    with h5py.File(path, "r") as f:
        found = f.attrs.get("fingerprint")
        if isinstance(found, bytes):
            found = found.decode("utf-8", "replace")
        case = array(f, "case")
        return _Part(
            fingerprint=found,
            start=number(f.attrs.get("start", -1)),
            stop=number(f.attrs.get("stop", -1)),
            case=np.empty(0, dtype=np.int64) if case is None else np.asarray(case),
            metrics=array(f, "metrics"),
            time=array(f, "time"),
            series=array(f, "series"),
        )


class _Results:
    """The results of a sweep, placed by case index as the chunks come."""

    def __init__(self, n: int, n_metrics: int, series: bool) -> None:
        self.n, self.n_metrics, self.with_series = n, n_metrics, series
        self.metrics = np.full((n, n_metrics), np.nan)
        self.times: NDArray[np.float64] | None = None
        self.series: NDArray[np.float64] | None = None
        self.covered = np.zeros(n, dtype=bool)

    def add(self, result: Mapping[str, Any]) -> None:
        """Place one chunk (``start``, ``stop``, ``metrics`` and, with series, ``time``,
        ``series``, as :func:`run_chunk` returns them)."""
        a, b = int(result["start"]), int(result["stop"])
        self.metrics[a:b] = result["metrics"]
        if self.with_series:
            time_, series = np.asarray(result["time"]), np.asarray(result["series"])
            if self.times is None or self.series is None:
                self.times = np.empty((self.n, time_.shape[1]))
                self.series = np.empty((self.n, time_.shape[1], len(SERIES)))
            self.times[a:b] = time_
            self.series[a:b] = series
        self.covered[a:b] = True


def _assemble(
    parts: Path, existing: list[tuple[int, int, Path]], results: _Results, fingerprint: str
) -> None:
    """Read the parts of an earlier run into ``results``; one of another design, not
    holding the cases its name says, or unreadable is an error (never assembled)."""
    for a, b, path in existing:
        again = f"it is not assembled: delete {parts} and run the sweep again"
        try:
            part = _read_part(path)
        except (OSError, KeyError, ValueError, TypeError) as exc:
            raise SweepError(
                f"--resume: {path} cannot be read as a part ({exc}); {again}"
            ) from None
        if part.fingerprint != fingerprint:
            raise SweepError(
                f"--resume: {path} holds cases of another sweep (design fingerprint "
                f"{str(part.fingerprint)[:12]}, this sweep's is {fingerprint[:12]}); {again}"
            )
        n = b - a
        wrong = (
            part.start != a
            or part.stop != b
            or not np.array_equal(part.case, np.arange(a, b))
            or part.metrics is None
            or part.metrics.shape != (n, results.n_metrics)
            or part.metrics.dtype != np.float64
        )
        if results.with_series and not wrong:
            wrong = (
                part.time is None
                or part.series is None
                or part.time.ndim != 2
                or part.time.shape[0] != n
                or part.series.shape != part.time.shape + (len(SERIES),)
                or (results.times is not None and part.time.shape[1] != results.times.shape[1])
            )
        if wrong:
            raise SweepError(
                f"--resume: {path} does not hold cases {a} to {b - 1} as its name says; {again}"
            )
        chunk: dict[str, Any] = {"start": a, "stop": b, "metrics": part.metrics}
        if results.with_series:
            chunk["time"], chunk["series"] = part.time, part.series
        results.add(chunk)
    if not results.covered.all():  # pragma: no cover - guarded by plan_chunks
        missing = int(np.flatnonzero(~results.covered)[0])
        raise RuntimeError(f"sweep: case {missing} has no result in {parts}")


# -- the result dataset ---------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class SweepResults:
    """The results of a sweep as plain arrays: the variables and attributes of its dataset.

    What :func:`compute_design` returns; :meth:`to_dataset` is the dataset
    :func:`run_design` returns, and :meth:`netcdf_bytes` its NetCDF file, made without
    importing xarray (which, with pandas, takes a second or more to import).

    Attributes
    ----------
    variables : mapping of str to Variable
        The data variables, then the coordinates, in the file's order (see
        :func:`build_dataset` for what they are).
    attrs : mapping of str to str or int
        Global attributes.
    """

    variables: Mapping[str, Variable]
    attrs: Mapping[str, Any]

    def to_dataset(self) -> xarray.Dataset:
        """The results as an ``xarray.Dataset`` (:func:`build_dataset`)."""
        import xarray as xr

        coords = {n: v for n, v in self.variables.items() if v.dims == (n,)}
        data = {n: v for n, v in self.variables.items() if n not in coords}
        ds = xr.Dataset(
            {n: (v.dims, v.data, dict(v.attrs)) for n, v in data.items()},
            coords={n: (v.dims, v.data, dict(v.attrs)) for n, v in coords.items()},
        )
        ds.attrs.update(self.attrs)
        return ds

    def netcdf_bytes(self) -> memoryview:
        """The file :func:`tailload.results.files.dataset_bytes` makes of :meth:`to_dataset`,
        made from the arrays without xarray when h5netcdf is installed
        (:func:`tailload.results.files.variables_bytes`)."""
        from tailload.results.files import variables_bytes

        return variables_bytes(self.variables, self.attrs, self.to_dataset)


def sweep_results(
    design: Design,
    metrics: NDArray[np.float64],
    time: NDArray[np.float64] | None = None,
    series: NDArray[np.float64] | None = None,
    *,
    metric_list: tuple[str, ...],
) -> SweepResults:
    """The results as the variables and attributes of :func:`build_dataset` (same arguments)."""
    from tailload.cases.tail_case import dump_toml
    from tailload.results.netcdf4_writer import Variable

    dims, shape = design.dims, design.shape
    coords: dict[str, Variable] = {}
    data: dict[str, Variable] = {}
    grid = dims != ("case",)
    if grid:
        for name in dims:
            unit, long = parameter_unit(name)
            coords[name] = Variable(
                (name,),
                np.asarray(design.coordinate(name)),
                {"units": unit, "long_name": long, "role": "parameter"},
            )
    else:
        coords["case"] = Variable(
            ("case",), np.arange(design.n_cases, dtype=np.int64), {"long_name": "design index"}
        )
    swept = set(design.swept)
    for j, name in enumerate(design.names):
        if grid and name in dims:
            continue
        unit, long = parameter_unit(name)
        role = "parameter" if name in swept else "derived"
        attrs = {"units": unit, "long_name": long, "role": role}
        if role == "derived":
            attrs["expression"] = next(d.expression for d in design.sweep.derived if d.path == name)
        data[name] = Variable(dims, design.values[:, j].reshape(shape), attrs)
    for k, name in enumerate(metric_list):
        attrs = dict(robot_metric_attributes(name) or metric_attributes(name), role="metric")
        data[name] = Variable(dims, metrics[:, k].reshape(shape), attrs)
    if series is not None and time is not None:
        n_t = time.shape[1]
        data["time"] = Variable(
            dims + ("sample",),
            time.reshape(shape + (n_t,)),
            {"units": "s", "long_name": "time", "role": "series"},
        )
        for k, name in enumerate(SERIES):
            quantity = "force" if name[0] == "f" else "moment"
            part = {"": "total", "_grv": "gravitational part", "_inr": "inertial part"}[name[2:]]
            data[name] = Variable(
                dims + ("sample",),
                series[:, :, k].reshape(shape + (n_t,)),
                {
                    "units": "N" if quantity == "force" else "N m",
                    "role": "series",
                    "long_name": f"base {quantity} {name[1]} on the robot ({part}), base frame",
                },
            )
    sw = design.sweep
    attrs_all: dict[str, Any] = {
        "title": f"tailload sweep {sw.name}",
        "sweep": sw.name,
        "design": sw.method,
        "n_cases": design.n_cases,
        "parameters": json.dumps(list(design.swept)),
        "derived": json.dumps({d.path: d.expression for d in sw.derived}),
        "base_case": dump_toml(sw.base),
        "frame": "base frame B: x up (gravity along -x), straight tail along +z",
        "source": f"tailload {tailload.__version__}",
        "references": "Rone & Ben-Tzvi, ASME IDETC 2014, DETC2014-34678",
    }
    if sw.size is not None:
        attrs_all["size"] = sw.size
    if sw.seed is not None:
        attrs_all["seed"] = sw.seed
    return SweepResults({**data, **coords}, attrs_all)


def build_dataset(
    design: Design,
    metrics: NDArray[np.float64],
    time: NDArray[np.float64] | None = None,
    series: NDArray[np.float64] | None = None,
    *,
    metric_list: tuple[str, ...],
) -> xarray.Dataset:
    """The results as a labelled dataset.

    Parameters
    ----------
    design : Design
        The design.
    metrics : ndarray, shape (n_cases, n_metrics)
        In the order of ``metric_list``.
    time : ndarray, shape (n_cases, n_t), optional
        Sample times [s] of every case.
    series : ndarray, shape (n_cases, n_t, 18), optional
        Base series in :data:`tailload.sweeps.metrics.SERIES` order.
    metric_list : tuple of str
        Metric names.

    Returns
    -------
    xarray.Dataset
        A grid has one dimension per swept parameter (its coordinate holds the
        values); zipped and sampled designs have a ``case`` dimension with the
        parameters as variables. Derived parameters and metrics are variables over
        the same dimensions; series add a ``sample`` dimension. Every variable has
        ``units`` and ``long_name``; ``role`` is ``parameter``, ``derived``,
        ``metric`` or ``series``.
    """
    return sweep_results(design, metrics, time, series, metric_list=metric_list).to_dataset()


def metrics_frame(ds: xarray.Dataset) -> Any:
    """A tidy ``pandas.DataFrame``: one row per case, parameter and metric columns."""
    keep = [
        v for v in ds.data_vars if ds[v].attrs.get("role") in ("parameter", "derived", "metric")
    ]
    frame = ds[keep].to_dataframe().reset_index()
    return frame

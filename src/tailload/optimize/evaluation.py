"""Evaluating cases for a solver: in batches on worker processes, counted, cached, logged.

An :class:`Evaluator` computes the quantities of points (rows of variable values) with
:func:`~tailload.optimize.objectives.evaluate_points`, on local worker processes like a
sweep's (the same process start method and worker set-up as
:mod:`tailload.sweeps.execution`) when a batch is worth it, in this process otherwise.
Every distinct point is computed once (points are compared exactly), counted against the
budget, kept as a :class:`Record` of the history, and appended to a log file (JSON lines,
numbers in their shortest round-trip form) so that an interrupted optimisation replays its
evaluations from the log instead of computing them again (``--resume``): the solvers are
deterministic, so the resumed run follows the same path and ends where the uninterrupted
run would have.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tailload.optimize.objectives import Evaluation, Smoothing, evaluate_points
from tailload.optimize.problem import OptimizeError, Problem

__all__ = [
    "Record",
    "BudgetExhausted",
    "Evaluator",
    "violation",
    "problem_fingerprint",
    "PARALLEL_SECONDS",
    "FEASIBILITY",
]

Array = NDArray[np.float64]

#: A batch goes to worker processes when computing it here would take longer than this [s].
PARALLEL_SECONDS = 0.5

#: Largest relative constraint violation of a point counted as feasible.
FEASIBILITY = 1e-6


class BudgetExhausted(Exception):
    """The evaluation budget (``solver.evaluations``) is spent."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Record:
    """One computed case.

    Attributes
    ----------
    x : ndarray, shape (n_variables,)
    values, smooth : ndarray, shape (n_quantities,)
        True and smooth quantities (objectives, then constraints).
    violation : float
        Largest relative constraint violation (0 when feasible; NaN if the case failed).
    stage : str
        What asked for it (``centre``, ``start 2``, ``polish``, ``trial`` ...).
    kind : str
        ``point`` (a solver's iterate or trial) or ``difference`` (a finite-difference point).
    error : str or None
    """

    x: Array
    values: Array
    smooth: Array
    violation: float
    stage: str
    kind: str
    error: str | None = None


def violation(problem: Problem, values: Array) -> float:
    """Largest violation of the constraints, each relative to ``max(|bound|, 1e-12)``.

    Parameters
    ----------
    problem : Problem
        The problem (its constraints and their bounds).
    values : ndarray, shape (n_quantities,)
        Objectives, then constraints.
    """
    n_obj = len(problem.objectives)
    worst = 0.0
    for c, v in zip(problem.constraints, values[n_obj:]):
        if not math.isfinite(v):
            return math.nan
        if c.low is not None and v < c.low:
            worst = max(worst, (c.low - v) / max(abs(c.low), 1e-12))
        if c.high is not None and v > c.high:
            worst = max(worst, (v - c.high) / max(abs(c.high), 1e-12))
    return worst


def problem_fingerprint(problem: Problem) -> str:
    """A hash of everything that decides the evaluations and the solver's path (the budget and
    the worker count aside: a resumed run or study may be given more evaluations)."""
    from dataclasses import replace

    h = hashlib.sha256()
    h.update(json.dumps(problem.base, sort_keys=True).encode())
    solver = replace(problem.solver, evaluations=0, workers=None)
    h.update(
        repr((problem.variables, problem.derived, problem.objectives, problem.constraints)).encode()
    )
    h.update(repr(solver).encode())
    h.update(
        repr(
            [(e.text, [t.values.tolist() for t in e.targets]) for e in problem.quantities]
        ).encode()
    )
    return h.hexdigest()


class Evaluator:
    """Batches of points -> :class:`~tailload.optimize.objectives.Evaluation`, counted.

    Parameters
    ----------
    problem : Problem
    budget : int
        Most distinct cases computed (replayed ones included).
    workers : int or None
        Worker processes; None: all cores when a batch is worth it (:data:`PARALLEL_SECONDS`).
    log : Path or None
        Log of the evaluations (appended); with ``resume`` its entries are replayed.
    resume : bool
        Read ``log`` first.
    progress : callable, optional
        ``progress(evaluator)`` after every batch.
    """

    def __init__(
        self,
        problem: Problem,
        *,
        budget: int,
        workers: int | None = None,
        log: Path | None = None,
        resume: bool = False,
        progress: Callable[[Evaluator], None] | None = None,
    ) -> None:
        self.problem = problem
        self.budget = budget
        self.workers = workers
        self.smoothing: Smoothing | None = None
        self.records: list[Record] = []
        self.stage = "centre"
        #: Cases computed outside the records (the series at the centre for the smoothing).
        self.side = 0
        self._cache: dict[tuple[tuple[float, ...], bool], Evaluation] = {}
        self._replay: dict[tuple[tuple[float, ...], bool], Evaluation] = {}
        self._progress = progress
        self._pool: Any = None
        self._seconds: float | None = None
        self._log = log
        self._fingerprint = problem_fingerprint(problem)
        if log is not None and resume and log.exists():
            self._read_log(log)
        if log is not None:
            if not (resume and log.exists()):
                with open(log, "w", encoding="utf-8") as fh:
                    fh.write(json.dumps({"fingerprint": self._fingerprint}) + "\n")
            self._fh: Any = open(log, "a", encoding="utf-8")  # noqa: SIM115  (closed in close())
        else:
            self._fh = None

    # -- the log ----------------------------------------------------------------------------
    def _read_log(self, log: Path) -> None:
        with open(log, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
        try:
            head = json.loads(lines[0]) if lines else {}
        except json.JSONDecodeError:
            head = {}
        if head.get("fingerprint") != self._fingerprint:
            raise OptimizeError(
                f"--resume: {log.parent} holds the evaluations of another problem (the file or "
                "the base case changed); start again without --resume"
            )
        for line in lines[1:]:
            try:
                e = json.loads(line)
            except json.JSONDecodeError:  # the last line of an interrupted write
                break
            key = (tuple(float(v) for v in e["x"]), bool(e["smooth_on"]))
            self._replay[key] = Evaluation(
                values=np.array(e["values"], dtype=float),
                smooth=np.array(e["smooth"], dtype=float),
                error=e["error"],
            )

    def _append(self, x: Array, ev: Evaluation) -> None:
        if self._fh is None:
            return
        entry = {
            "x": [float(v) for v in x],
            "smooth_on": self.smoothing is not None,
            "values": [float(v) for v in ev.values],
            "smooth": [float(v) for v in ev.smooth],
            "error": ev.error,
        }
        self._fh.write(json.dumps(entry) + "\n")

    # -- evaluating -------------------------------------------------------------------------
    @property
    def count(self) -> int:
        """Cases computed so far: the records and the side evaluations."""
        return len(self.records) + self.side

    def one(self, x: Array, kind: str = "point") -> Evaluation:
        """The evaluation of one point."""
        return self.batch(np.asarray(x, dtype=float)[None, :], kind)[0]

    def batch(self, points: Array, kind: str = "point") -> list[Evaluation]:
        """Evaluations of the rows of ``points`` (cached ones are not computed again).

        Raises
        ------
        BudgetExhausted
            When the batch would take the count past the budget (nothing of it computed).
        """
        points = np.atleast_2d(np.asarray(points, dtype=float))
        smooth_on = self.smoothing is not None
        keys = [(tuple(float(v) for v in p), smooth_on) for p in points]
        todo: list[int] = []
        seen: set[tuple[tuple[float, ...], bool]] = set()
        for i, k in enumerate(keys):
            if k not in self._cache and k not in seen:
                todo.append(i)
                seen.add(k)
        if todo and self.count + len(todo) > self.budget:
            raise BudgetExhausted
        fresh = [i for i in todo if keys[i] not in self._replay]
        computed = dict(zip(fresh, self._compute(points[fresh]))) if fresh else {}
        for i in todo:
            ev = computed.get(i) or self._replay[keys[i]]
            self._cache[keys[i]] = ev
            self.records.append(
                Record(
                    x=points[i].copy(),
                    values=ev.values,
                    smooth=ev.smooth,
                    violation=violation(self.problem, ev.values),
                    stage=self.stage,
                    kind=kind,
                    error=ev.error,
                )
            )
            if i in computed:
                self._append(points[i], ev)
        if fresh and self._fh is not None:
            self._fh.flush()
            os.fsync(self._fh.fileno())
        if todo and self._progress is not None:
            self._progress(self)
        return [self._cache[k] for k in keys]

    def _compute(self, points: Array) -> list[Evaluation]:
        n = points.shape[0]
        workers = self._workers_for(n)
        if workers <= 1:
            t0 = time.perf_counter()
            out = evaluate_points(self.problem, points, self.smoothing)
            self._seconds = (time.perf_counter() - t0) / n
            return out
        pool = self._start_pool(workers)
        blocks = np.array_split(np.arange(n), min(workers, n))
        futures = [
            pool.submit(evaluate_points, self.problem, points[b], self.smoothing)
            for b in blocks
            if b.size
        ]
        results: list[Evaluation] = []
        for f in futures:
            results.extend(f.result())
        return results

    def _workers_for(self, n: int) -> int:
        from tailload.sweeps.execution import default_workers

        if self.workers is not None:
            return min(self.workers, n)
        if self._seconds is None or n < 2:
            return 1
        return min(default_workers(), n) if self._seconds * n > PARALLEL_SECONDS else 1

    def _start_pool(self, workers: int) -> Any:
        if self._pool is None:
            from concurrent.futures import ProcessPoolExecutor

            from tailload.sweeps.execution import mp_context, worker_init

            context = mp_context()
            self._pool = ProcessPoolExecutor(
                max_workers=workers,
                mp_context=context,
                initializer=worker_init,
                initargs=(os.getpid(), context.get_start_method()),
            )
        return self._pool

    def close(self, *, interrupted: bool = False) -> None:
        """Stop the workers and close the log."""
        if self._pool is not None:
            if interrupted:
                from tailload.sweeps.execution import stop_workers

                stop_workers(self._pool)
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    @contextlib.contextmanager
    def running(self) -> Iterator[Evaluator]:
        """``with evaluator.running():`` closes it (workers stopped at once on an error)."""
        ok = False
        try:
            yield self
            ok = True
        finally:
            self.close(interrupted=not ok)

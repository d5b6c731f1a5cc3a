"""``tailload sweep``: run a design-space sweep file, write NetCDF (and a tidy table).

See ``docs/sweeps.md``. The sweep file and every generated case are validated
before any work starts; finished chunks are kept in ``OUT.parts`` so that an
interrupted sweep continues with ``--resume``.
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from contextlib import nullcontext
from pathlib import Path
from typing import Any

from tailload.cli.options import interruptible

__all__ = ["COMMAND", "HELP", "add_arguments", "main", "write_table"]

COMMAND = "sweep"
#: In a process of its own the command ends without the interpreter's teardown (see
#: ``tailload.cli._quick_exit``): its outputs are complete and closed when it returns.
QUICK_EXIT = True

HELP = "run a design-space sweep (grid, zip, Latin hypercube, random); write NetCDF metrics"

TABLE_SUFFIXES = (".csv", ".parquet")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``tailload sweep``."""
    parser.add_argument("sweep", type=Path, help="sweep file (TOML), see docs/sweeps.md")
    parser.add_argument("--out", type=Path, required=True, help="results file (.nc, xarray/NetCDF)")
    parser.add_argument("--series", action="store_true", help="also store every case's base series")
    parser.add_argument(
        "--table", type=Path, help="also write a tidy metrics table (.csv or .parquet)"
    )
    parser.add_argument(
        "--scheduler", help="Dask distributed scheduler address (e.g. tcp://host:8786)"
    )
    parser.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    parser.add_argument("--chunk", type=int, help="cases per task (default: from the sweep size)")
    parser.add_argument(
        "--resume", action="store_true", help="continue an interrupted sweep from OUT.parts"
    )


def write_table(ds: Any, path: Path) -> None:
    """Write the tidy metrics table of a results dataset (CSV or Parquet), atomically."""
    from tailload.results.files import atomic_path

    with atomic_path(path) as tmp:
        _write_table_to(ds, path.suffix.lower(), tmp)


def _write_table_to(ds: Any, suffix: str, tmp: Path) -> None:
    from tailload.sweeps.execution import metrics_frame

    frame = metrics_frame(ds)
    if suffix == ".parquet":
        frame.to_parquet(tmp, engine="pyarrow", index=False)
    else:
        frame.to_csv(tmp, index=False, float_format="%.17g")


def _check_outputs(args: argparse.Namespace) -> None:
    """Every output path, the parts directory and the counts, before any work."""
    from tailload.cli.options import check_count_option
    from tailload.results.files import check_output
    from tailload.sweeps.execution import PartsDirectory, parts_directory

    out = check_output(args.out, "--out", (".nc",))
    if args.table is not None:
        table = check_output(args.table, "--table", TABLE_SUFFIXES)
        if table.resolve() == out.resolve():
            raise ValueError(f"--table: must not be the --out file ({args.out})")
        if args.table.suffix.lower() == ".parquet":
            try:
                import pyarrow  # noqa: F401
            except ImportError:  # pragma: no cover - depends on the environment
                raise ValueError(
                    "--table: .parquet needs pyarrow (pip install 'tailload[parquet]')"
                ) from None
    for name in ("workers", "chunk"):
        check_count_option(getattr(args, name), f"--{name}")
    PartsDirectory(parts_directory(args.out)).check()


@interruptible
def main(args: argparse.Namespace) -> int:
    """Run ``tailload sweep``.

    Every case is built and checked once, on the local cores (meanwhile this process loads
    the compiled engine that forked workers inherit); local workers then compute those
    same cases. In a process of its own, without a Dask scheduler, dask is kept out
    (:func:`tailload.results.files.without_dask`: xarray would load it, and distributed,
    to find no dask array).
    """
    from tailload.results.files import without_dask
    from tailload.sweeps.design import SweepError, generate_design, load_sweep
    from tailload.sweeps.execution import check_result_size, default_chunk, default_workers

    _check_outputs(args)
    sweep = load_sweep(args.sweep)
    try:
        design = generate_design(sweep)
        if args.series and "trajectory.samples" in design.names:
            raise SweepError(
                "parameters.trajectory.samples: --series needs the same number of samples in "
                "every case"
            )
        check_result_size(design, args.series)  # before validating millions of cases
    except SweepError as exc:
        raise SweepError(f"{args.sweep.name}: {exc}") from None
    exe = sweep.execution
    scheduler = args.scheduler or exe.scheduler
    workers = args.workers or exe.workers or default_workers()
    chunk = args.chunk or exe.chunk or default_chunk(design.n_cases, workers)
    local = not scheduler
    quiet = without_dask() if local and getattr(args, "_own_process", False) else nullcontext()
    with quiet:
        return _run(args, sweep, design, scheduler, workers, chunk)


def _run(
    args: argparse.Namespace, sweep: Any, design: Any, scheduler: Any, workers: int, chunk: int
) -> int:
    """Validate, compute and write the sweep (``main`` after the design is made)."""
    from tailload.results.files import (
        atomic_paths,
        dataset_bytes,
        deferred_signals,
        import_writers,
        write_bytes,
    )
    from tailload.sweeps.design import SweepError
    from tailload.sweeps.execution import (
        PartsDirectory,
        compute_design,
        parts_directory,
        validate_cases,
    )

    try:  # every case, before any work starts (on the local cores), kept for the computation
        built = validate_cases(  # the writer's imports while the workers validate
            design,
            workers,
            chunk=chunk,
            keep=not args.resume,
            warm=not scheduler,
            meanwhile=functools.partial(import_writers, with_xarray=args.table is not None),
        )
    except SweepError as exc:
        raise SweepError(f"{args.sweep.name}: {exc}") from None
    where = f"Dask scheduler {scheduler}" if scheduler else f"{workers} local worker(s)"
    stats: dict[str, Any] = {}
    done = [0]
    parts = PartsDirectory(parts_directory(args.out))
    with parts:  # one sweep at a time writes this output, until its files are in place
        print(f"{sweep.name}: {design.n_cases} cases ({sweep.method}) on {where}", file=sys.stderr)
        start = time.perf_counter()
        try:
            with _progress_bar(design.n_cases) as progress:

                def report(finished: int, total: int) -> None:
                    done[0] = finished
                    progress(finished, total)

                results = compute_design(
                    design,
                    parts_dir=parts,
                    series=args.series,
                    workers=workers,
                    chunk=chunk,
                    scheduler=scheduler,
                    resume=args.resume,
                    progress=report,
                    keep_parts=True,
                    stats=stats,
                    built=built,
                )
            targets = [args.out] if args.table is None else [args.out, args.table]
            with atomic_paths(targets) as tmps:
                if args.table is None:  # the file from the arrays, without xarray
                    data = results.netcdf_bytes()
                else:  # the table is pandas'; the file is the same
                    ds = results.to_dataset()
                    data = dataset_bytes(ds)
                with deferred_signals():
                    write_bytes(tmps[0], data)
                del data
                if args.table is not None:
                    _write_table_to(ds, args.table.suffix.lower(), tmps[1])
        except KeyboardInterrupt as exc:
            raise type(exc)(_interrupted(exc, args, parts.path, done[0], design.n_cases)) from None
        parts.remove()
    elapsed = time.perf_counter() - start
    targets_text = f"{args.out} and {args.table}" if args.table else f"{args.out}"
    summary = _summary(
        sweep.name,
        design.n_cases,
        stats["cases_computed"],
        elapsed,
        targets_text,
        parts_directory(args.out).name,
    )
    print(summary, file=sys.stderr)
    return 0


def _interrupted(
    exc: KeyboardInterrupt, args: argparse.Namespace, parts: Path, done: int, total: int
) -> str:
    """The one line of an interrupted sweep: what is kept and how to continue."""
    import shlex

    what = str(exc) or "interrupted"
    if not parts.is_dir() or done == 0:
        return f"{what}; no case had finished, nothing is kept"
    command = ["tailload", "sweep", str(args.sweep), "--out", str(args.out), "--resume"]
    if args.series:
        command.append("--series")
    if args.table is not None:
        command += ["--table", str(args.table)]
    return (
        f"{what}; {done:,} of {total:,} cases are kept in {parts}: continue with "
        f"`{shlex.join(command)}`"
    )


def _summary(name: str, total: int, computed: int, elapsed: float, targets: str, parts: str) -> str:
    """The closing line; the rate counts only the cases computed in this run (not resumed ones).

    Parameters
    ----------
    name : str
        Sweep name.
    total : int
        Cases in the results.
    computed : int
        Cases computed in this run (``total`` minus those resumed from ``parts``).
    elapsed : float
        Wall time of this run [s].
    targets : str
        Files written.
    parts : str
        Name of the parts directory the other cases came from.
    """
    rate = f"{computed / elapsed:.1f} cases/s" if computed and elapsed > 0 else "-- cases/s"
    if computed == total:
        return f"{name}: {total} cases in {elapsed:.1f} s ({rate}) -> {targets}"
    return (
        f"{name}: {total} cases ({computed} computed in this run, {total - computed} resumed "
        f"from {parts}) in {elapsed:.1f} s ({rate}) -> {targets}"
    )


class _progress_bar:
    """A rich progress bar on stderr: cases, rate and ETA; silent when stderr is not a terminal.

    The rate is the cases computed in this run over the time since it started (cases
    resumed from disk do not count), so it is steady even when chunks finish in bursts.
    """

    def __init__(self, total: int, clock: Any = time.perf_counter) -> None:
        self.total = total
        self.clock = clock
        self.progress: Any = None
        self.task: Any = None
        self.first_done: int | None = None
        self.start = clock()

    def __enter__(self) -> Any:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
        )

        console = Console(stderr=True)
        self.progress = Progress(
            TextColumn("sweep"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[rate]}"),
            TimeElapsedColumn(),
            TextColumn("ETA {task.fields[eta]}"),
            console=console,
            disable=not console.is_terminal,
        )
        self.progress.__enter__()
        self.task = self.progress.add_task(
            "sweep", total=self.total, rate="-- cases/s", eta="--:--"
        )
        self.start = self.clock()
        return self.update

    def update(self, done: int, total: int) -> None:
        if self.first_done is None:  # the first call reports the cases resumed from disk
            self.first_done = done
            self.start = self.clock()
        elapsed = self.clock() - self.start
        computed = done - self.first_done
        rate = computed / elapsed if computed and elapsed > 0 else None
        if rate is None:
            text, eta = "-- cases/s", "--:--"
        else:
            seconds = int(round((total - done) / rate))
            text = f"{rate:.1f} cases/s"
            eta = f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"
        self.progress.update(self.task, completed=done, total=total, rate=text, eta=eta)

    def __exit__(self, *exc: Any) -> None:
        self.progress.__exit__(*exc)

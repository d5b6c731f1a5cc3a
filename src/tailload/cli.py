"""The ``tailload`` command line.

Every sub-command lives in a module that provides ``COMMAND`` (its name), ``HELP``
(one line), ``add_arguments(parser)`` and ``main(args) -> int``; this module only
dispatches. Bad input of any kind ends with one line ``tailload: error: ...`` on
stderr and exit status 2, never a traceback, never a partial output file.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from types import ModuleType

__all__ = ["main_cli", "build_parser"]

#: Modules that provide sub-commands, in the order ``--help`` lists them.
COMMAND_MODULES: tuple[str, ...] = (
    "tailload.cli",
    "tailload.sweep_cli",
    "tailload.sweep_plot",
    "tailload.reproduce",
    "tailload.animate",
    "tailload.actuation_cli",
    "tailload.simulate",
)

#: Sample counts from which `tailload run` shows a progress bar.
PROGRESS_THRESHOLD = 100_000
#: Largest internal-load array set `tailload run --out X.nc` builds in memory [bytes].
NETCDF_LIMIT = 4_000_000_000

COMMAND = "run"
HELP = "compute the base loading of a case file; write CSV or NetCDF"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``tailload run``."""
    parser.add_argument("case", type=Path, help="case file (TOML), see docs/case-format.md")
    parser.add_argument(
        "--out",
        type=Path,
        required=True,
        help="output file: .csv (base wrench series) or .nc (NetCDF: series + internal loads)",
    )
    parser.add_argument(
        "--s-points",
        type=int,
        default=101,
        help="arc-length grid points for internal loads in .nc output (joints and bodies added); default 101",
    )


def main(args: argparse.Namespace) -> int:
    """Run ``tailload run``."""
    from tailload.case import load_case
    from tailload.io import OUTPUT_SUFFIXES, write_solution
    from tailload.results import default_arc_lengths, solve

    suffix = args.out.suffix.lower()
    if suffix not in OUTPUT_SUFFIXES:
        raise ValueError(
            f"--out: suffix must be one of {', '.join(OUTPUT_SUFFIXES)}, got '{suffix}'"
        )
    if args.s_points < 2:
        raise ValueError(f"--s-points: must be >= 2, got {args.s_points}")
    case = load_case(args.case)
    arc = default_arc_lengths(case, args.s_points) if suffix == ".nc" else None
    if arc is not None:
        size = 6 * 3 * 8 * case.samples * arc.shape[0]  # six (time, s, 3) float64 arrays
        if size > NETCDF_LIMIT:
            raise ValueError(
                f"--s-points: internal loads of {case.samples} samples x {arc.shape[0]} arc "
                f"lengths would take {size / 1e9:.1f} GB (limit {NETCDF_LIMIT / 1e9:.0f} GB); "
                "use fewer --s-points, fewer samples, or .csv for the base series only"
            )
    with progress_bar(f"{case.name}", enabled=case.samples >= PROGRESS_THRESHOLD) as update:
        solution = solve(case, arc_lengths=arc, progress=update)
    write_solution(solution, args.out)
    print(f"{case.name}: {case.samples} samples -> {args.out}", file=sys.stderr)
    return 0


@contextlib.contextmanager
def progress_bar(label: str, *, enabled: bool = True) -> Iterator[Callable[[int, int], None]]:
    """A rich progress bar on stderr; yields ``update(done, total)``.

    Disabled (a no-op) when ``enabled`` is false or stderr is not a terminal.
    """
    if not enabled or not sys.stderr.isatty():
        yield lambda done, total: None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns = (
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:,}/{task.total:,} samples"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(label, total=None)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield update


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"tailload: error: {message}\n")


def _modules() -> list[ModuleType]:
    return [importlib.import_module(name) for name in COMMAND_MODULES]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every sub-command."""
    from tailload import __version__

    parser = _Parser(
        prog="tailload",
        description="Loading a continuum robotic tail exerts on the robot carrying it "
        "(Rone & Ben-Tzvi, IDETC 2014).",
    )
    parser.add_argument("--version", action="version", version=f"tailload {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in _modules():
        p = sub.add_parser(module.COMMAND, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_module=module)
    return parser


def main_cli(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``tailload`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._module.main(args))
    except ValueError as exc:  # includes CaseError: bad input, named
        print(f"tailload: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print(
            "tailload: error: out of memory: the run is too large for this machine "
            "(fewer samples, arc lengths or cases)",
            file=sys.stderr,
        )
        return 1
    except RuntimeError as exc:
        from tailload.rod import ConvergenceError

        if not isinstance(exc, ConvergenceError):
            raise
        print(f"tailload: error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # unwritable output and the like
        name = f" {exc.filename}" if exc.filename else ""
        print(f"tailload: error:{name} {exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("tailload: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main_cli())

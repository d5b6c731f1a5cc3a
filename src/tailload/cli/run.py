"""``tailload run``: the base loading of a case file, as CSV or NetCDF."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tailload.cli.options import interruptible
from tailload.cli.progress import progress_bar

__all__ = [
    "PROGRESS_THRESHOLD",
    "NETCDF_LIMIT",
    "COMMAND",
    "HELP",
    "add_arguments",
    "main",
]

#: Sample counts from which `tailload run` shows a progress bar.
PROGRESS_THRESHOLD = 100_000


#: Largest internal-load array set `tailload run --out X.nc` builds in memory [bytes]; the
#: NetCDF file is made in memory too before it is written, so the peak is about twice this.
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


@interruptible
def main(args: argparse.Namespace) -> int:
    """Run ``tailload run``."""
    from tailload.cases.tail_case import load_case
    from tailload.cli.options import check_count_option
    from tailload.results.files import OUTPUT_SUFFIXES, check_output, write_solution
    from tailload.results.solution import default_arc_lengths, solve

    check_output(args.out, "--out", OUTPUT_SUFFIXES)
    suffix = args.out.suffix.lower()
    check_count_option(args.s_points, "--s-points")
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

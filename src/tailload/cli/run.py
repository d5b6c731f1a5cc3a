"""``tailload run``: the base loading of a case file, as CSV or NetCDF."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from tailload.cli.options import interruptible
from tailload.cli.progress import progress_bar

if TYPE_CHECKING:
    from tailload.results.solution import InternalStorage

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
    store = parser.add_argument_group(
        "internal loads in .nc output",
        "By default the internal loads n(s, t), m(s, t) are kept at every k-th time sample, "
        "the smallest k under which their six float64 arrays fit in 100 MB (k = 1 for cases "
        "of a few thousand samples); the base series are always float64 at every sample. "
        "The file's attributes say what was stored.",
    )
    store.add_argument(
        "--full-internal",
        action="store_true",
        help="internal loads at every time sample (same as --internal-stride 1)",
    )
    store.add_argument(
        "--internal-stride",
        type=int,
        metavar="K",
        help="internal loads at every K-th time sample (the first included)",
    )
    store.add_argument(
        "--internal-dtype",
        choices=("float64", "float32"),
        default="float64",
        help="storage type of the internal loads (computed in float64); default float64",
    )
    store.add_argument(
        "--internal-compression",
        type=int,
        default=0,
        metavar="LEVEL",
        help="zlib level 0-9 of the internal-load variables; default 0 (none)",
    )


@interruptible
def main(args: argparse.Namespace) -> int:
    """Run ``tailload run``."""
    from tailload.cases.tail_case import load_case
    from tailload.cli.options import check_count_option
    from tailload.results.files import OUTPUT_SUFFIXES, check_output, write_solution
    from tailload.results.solution import (
        default_arc_lengths,
        solve,
    )

    check_output(args.out, "--out", OUTPUT_SUFFIXES)
    suffix = args.out.suffix.lower()
    check_count_option(args.s_points, "--s-points")
    storage = _storage(args)
    case = load_case(args.case)
    arc = default_arc_lengths(case, args.s_points) if suffix == ".nc" else None
    if arc is not None:
        kept = storage.kept_samples(case.samples, arc.shape[0])
        size = storage.computed_bytes(case.samples, arc.shape[0])  # float64, whatever is stored
        if size > NETCDF_LIMIT:
            raise ValueError(
                f"--s-points: internal loads of {kept} samples x {arc.shape[0]} arc "
                f"lengths would take {size / 1e9:.1f} GB (limit {NETCDF_LIMIT / 1e9:.0f} GB); "
                "use fewer --s-points, a larger --internal-stride, fewer samples, or .csv "
                "for the base series only"
            )
    with progress_bar(f"{case.name}", enabled=case.samples >= PROGRESS_THRESHOLD) as update:
        solution = solve(case, arc_lengths=arc, progress=update, storage=storage)
    write_solution(solution, args.out)
    print(f"{case.name}: {case.samples} samples -> {args.out}", file=sys.stderr)
    return 0


def _storage(args: argparse.Namespace) -> InternalStorage:
    """The internal-load storage the options ask for (named errors for bad values)."""
    from tailload.cli.options import check_count_option
    from tailload.results.solution import InternalStorage

    if args.full_internal and args.internal_stride not in (None, 1):
        raise ValueError("--full-internal: cannot be combined with --internal-stride > 1")
    stride = 1 if args.full_internal else args.internal_stride
    check_count_option(stride, "--internal-stride")
    check_count_option(args.internal_compression, "--internal-compression")
    return InternalStorage(
        time_stride=stride, dtype=args.internal_dtype, compression=args.internal_compression
    )

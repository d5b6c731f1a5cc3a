"""``tailload reproduce``: every study of the paper, its figures, data and report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tailload.cli.options import interruptible
from tailload.paper.reproduce import DEFAULT_OUT, FORWARD_MODES, reproduce

__all__ = [
    "COMMAND",
    "HELP",
    "add_arguments",
    "main",
]

COMMAND = "reproduce"


HELP = "run every study of the paper: figures (PNG, SVG), data (CSV, NetCDF), report (MD, HTML)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``tailload reproduce``."""
    parser.add_argument(
        "--out",
        type=Path,
        default=DEFAULT_OUT,
        help=f"output directory (created if missing); default ./{DEFAULT_OUT}",
    )
    parser.add_argument(
        "--no-svg",
        action="store_true",
        help="write PNG figures only (default: PNG and SVG)",
    )
    parser.add_argument(
        "--no-forward",
        action="store_true",
        help="skip closing the loop (the forward Cosserat model driven by the required actuation "
        f"of {' and '.join(FORWARD_MODES)}; about 3-8 s)",
    )


@interruptible
def main(args: argparse.Namespace) -> int:
    """Run ``tailload reproduce``."""
    result = reproduce(
        args.out,
        progress=True,
        formats=("png",) if args.no_svg else ("png", "svg"),
        forward=() if args.no_forward else FORWARD_MODES,
    )
    held = sum(c.holds for c in result.claims)
    loop = ""
    if result.checks:
        loop = f"; closing the loop: {sum(c.holds for c in result.checks)} of {len(result.checks)} hold"
    print(
        f"{len(result.figures)} figures, {len(result.files)} files in {result.out} "
        f"({result.elapsed:.1f} s); {held} of {len(result.claims)} claims hold{loop}; "
        f"open {result.out / 'report.html'}",
        file=sys.stderr,
    )
    for c in (*result.claims, *result.checks):
        if not c.holds:
            print(f"  does not hold: {c.id}: {c.measured}", file=sys.stderr)
    return 0

"""``tailload animate``: the tail's shape beside its base loading, as GIF or MP4."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tailload.cli.options import interruptible
from tailload.plotting.animation import _check_out, animate_case

__all__ = [
    "COMMAND",
    "HELP",
    "add_arguments",
    "main",
]

COMMAND = "animate"


HELP = "animate a case: tail shape beside the base force and moment, as GIF or MP4"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``tailload animate``."""
    parser.add_argument("case", type=Path, help="case file (TOML), see docs/case-format.md")
    parser.add_argument(
        "--out",
        type=Path,
        required=True,
        help="output animation: .gif (pillow) or .mp4 (needs ffmpeg)",
    )
    parser.add_argument(
        "--frames",
        type=int,
        default=100,
        help="number of frames over the whole motion; default 100",
    )
    parser.add_argument("--fps", type=float, default=20.0, help="frames per second; default 20")
    parser.add_argument(
        "--dpi", type=float, default=90.0, help="resolution of the 10 x 4.8 in frames; default 90"
    )


@interruptible
def main(args: argparse.Namespace) -> int:
    """Run ``tailload animate``."""
    from tailload.cases.tail_case import load_case

    _check_out(args.out)
    case = load_case(args.case)
    out = animate_case(case, args.out, frames=args.frames, fps=args.fps, dpi=args.dpi)
    print(f"{case.name}: {args.frames} frames -> {out}", file=sys.stderr)
    return 0

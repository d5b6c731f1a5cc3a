"""``tailload robot``: a robot case (stance, prescribed motion or free flight), as CSV or NetCDF."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from tailload.cli.options import interruptible, named_by_case
from tailload.cli.progress import progress_bar

__all__ = ["COMMAND", "HELP", "PROGRESS_THRESHOLD", "add_arguments", "main"]

COMMAND = "robot"

HELP = (
    "the robot carrying the tail: stance stability, prescribed motion or free flight; "
    "write CSV or NetCDF"
)

#: Sample counts from which ``tailload robot`` shows a progress bar.
PROGRESS_THRESHOLD = 100_000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``tailload robot``."""
    parser.add_argument(
        "case", type=Path, help="case file (TOML) with a [robot] table, see docs/robot.md"
    )
    parser.add_argument(
        "--out",
        type=Path,
        required=True,
        help="output: .csv (the mode's table) or .nc (NetCDF: everything, units, the robot)",
    )
    parser.add_argument("--figure", type=Path, help="also save the figure (.png, .pdf, .svg)")
    parser.add_argument(
        "--animate", type=Path, help="also write an animation of robot and tail (.gif or .mp4)"
    )


def _figure_formats() -> tuple[str, ...]:
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(f".{k}" for k in FigureCanvasBase.get_supported_filetypes())


@interruptible
def main(args: argparse.Namespace) -> int:
    """Run ``tailload robot``."""
    from tailload.cases.robot_case import load_robot_case
    from tailload.results.files import OUTPUT_SUFFIXES, atomic_paths, check_output
    from tailload.results.robot_files import write_robot
    from tailload.results.robot_solution import solve_robot

    out = check_output(args.out, "--out", OUTPUT_SUFFIXES)
    extra = {"--figure": args.figure, "--animate": args.animate}
    if args.figure is not None:
        figure = check_output(args.figure, "--figure", _figure_formats())
    if args.animate is not None:
        check_output(args.animate, "--animate", (".gif", ".mp4"))
        if args.animate.suffix.lower() == ".mp4":
            from matplotlib import animation

            if not animation.writers.is_available("ffmpeg"):
                raise ValueError(
                    "--animate: writing .mp4 needs ffmpeg on the PATH, which was not found; "
                    "install ffmpeg or write a .gif"
                )
    seen = {out.resolve(): "--out"}
    for option, path in extra.items():
        if path is None:
            continue
        target = check_output(path, option).resolve()
        if target in seen:
            raise ValueError(f"{option}: must not be the {seen[target]} file ({path})")
        seen[target] = option
    case = load_robot_case(args.case)
    name = case.case.name
    with progress_bar(
        f"{name} ({case.mode})", enabled=case.case.samples >= PROGRESS_THRESHOLD
    ) as update:
        with named_by_case(args.case):
            result = solve_robot(case, progress=update)
    targets = [args.out] + [p for p in (args.figure, args.animate) if p is not None]
    with atomic_paths(targets) as tmps:  # every output, or none
        write_robot(result, tmps[0], case)
        if args.animate is not None:
            _animate(case, result, tmps[-1])
        if args.figure is not None:
            import matplotlib.pyplot as plt

            from tailload.plotting.robot import plot_robot

            fig = plot_robot(result, title=f"{name}: {case.mode}")
            try:
                fig.savefig(tmps[1], format=figure.suffix.lower().lstrip("."), dpi=150)
            finally:
                plt.close(fig)
    print(
        f"{name} ({case.mode}): {case.case.samples} samples -> {args.out}; {_summary(result)}",
        file=sys.stderr,
    )
    return 0


def _animate(case: Any, result: Any, out: Path) -> None:
    """The animation of robot body and tail; a floating robot moves with its computed pose."""
    from tailload.plotting.robot_animation import animate_robot

    pose: dict[str, Any] = {}
    table = result.table()
    if "qw" in table:  # free flight
        pose["position"] = np.column_stack([table[c] for c in ("x", "y", "z")])
        pose["quaternion"] = np.column_stack([table[c] for c in ("qw", "qx", "qy", "qz")])
    elif hasattr(result, "motion"):  # prescribed
        pose["position"] = result.motion.position
        pose["quaternion"] = result.motion.orientation
    animate_robot(
        case.robot,
        case.case.tail,
        case.case.trajectory,
        table["t"],
        out,
        name=case.case.name,
        **pose,
    )


def _summary(result: Any) -> str:
    """One line of the result's headline numbers."""
    from tailload.results.robot_metrics import metrics_of

    m = metrics_of(result)
    if hasattr(result, "margin") and np.any(result.liftoff):
        lift = float(result.time[np.argmax(result.liftoff)])
        return (
            f"the feet leave the ground at t = {lift:.3g} s: the tail lifts the robot (the "
            f"ground would have to pull with up to {-m['normal_force_min']:.3g} N; no support "
            "margin while the feet are off)"
        )
    if hasattr(result, "margin"):
        events = [
            f"{what} at t = {m[key]:.3g} s"
            for what, key in (("tips", "tip_time"), ("slips", "slip_time"))
            if np.isfinite(m[key])
        ]
        return (
            f"margin >= {1e3 * m['margin_min']:.1f} mm, friction needed <= "
            f"{m['mu_required_max']:.3f}" + (f" ({', '.join(events)})" if events else "")
        )
    if np.isfinite(m["heading_final"]):
        return (
            f"final roll {np.degrees(m['roll_final']):.2f} deg, pitch "
            f"{np.degrees(m['pitch_final']):.2f} deg, heading {np.degrees(m['heading_final']):.2f} deg"
        )
    return (
        f"peak moments about the COM: roll {m['roll_moment_peak']:.3g}, pitch "
        f"{m['pitch_moment_peak']:.3g}, yaw {m['yaw_moment_peak']:.3g} N m"
    )

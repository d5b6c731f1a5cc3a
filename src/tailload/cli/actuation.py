"""``tailload actuation``: what the actuators must deliver for a case's prescribed motion.

Reads an actuated case file (a normal case plus ``[material]``, ``[actuation]``
and optionally ``[servo]``; see ``docs/actuation.md``) and writes one CSV row per
time sample: actuator forces [N], displacements [m], servo angles [rad] and
torques [N m], the unsupplied moment [N m] and a feasibility flag. Samples where a
servo limit is broken are summarised on stderr.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tailload.cli.options import interruptible

COMMAND = "actuation"
HELP = "required actuator forces, displacements and servo torques for a case's motion (CSV)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``tailload actuation``."""
    parser.add_argument("case", type=Path, help="actuated case file (TOML), see docs/actuation.md")
    parser.add_argument("--out", type=Path, required=True, help="output file (.csv)")
    parser.add_argument(
        "--points",
        type=int,
        default=16,
        help="Gauss points per segment for the least-squares fit; default 16",
    )


@interruptible
def main(args: argparse.Namespace) -> int:
    """Run ``tailload actuation``."""
    from tailload.actuated.actuation import required_actuation
    from tailload.cases.actuated_case import load_actuated_case
    from tailload.cli.options import check_count_option
    from tailload.results.files import check_output, write_table_csv

    check_output(args.out, "--out", (".csv",))
    check_count_option(args.points, "--points")
    actuated = load_actuated_case(args.case)
    case = actuated.case
    result = required_actuation(
        case.tail,
        case.trajectory,
        case.times(),
        material=actuated.material,
        actuation=actuated.actuation,
        servo=actuated.servo,
        points_per_segment=args.points,
    )
    write_table_csv(args.out, result.columns(), result.table())
    bad = ~result.feasible
    print(f"{case.name}: {case.samples} samples -> {args.out}", file=sys.stderr)
    if bad.any():
        t_bad = result.time[bad]
        torque = int((~result.torque_ok).any(axis=1).sum())
        angle = int((~result.angle_ok).any(axis=1).sum())
        print(
            f"{case.name}: infeasible at {int(bad.sum())} of {bad.size} samples "
            f"(t = {t_bad[0]:g} .. {t_bad[-1]:g} s; torque limit broken at {torque}, "
            f"angle limit at {angle})",
            file=sys.stderr,
        )
    return 0

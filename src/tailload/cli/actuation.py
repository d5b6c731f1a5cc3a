"""``tailload actuation``: what the actuators must deliver for a case's prescribed motion.

Reads an actuated case file (a normal case plus ``[material]``, ``[actuation]``
and optionally ``[servo]``; see ``docs/actuation.md``) and writes one CSV row per
time sample: actuator forces [N], displacements [m], servo angles [rad] and
torques [N m], the unsupplied moment [N m], a feasibility flag, the core's peak
strain and its flag, and the servo speeds [rad/s]. The peaks are printed on stderr,
with a warning for every limit broken (servo torque, angle and speed, the servo's
torque-speed line, core strain).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from tailload.cli.options import interruptible, named_by_case

if TYPE_CHECKING:
    from tailload.actuated.actuation import RequiredActuation, Servo
    from tailload.actuated.material import Material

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
    with named_by_case(args.case):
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
    print(f"{case.name}: {case.samples} samples -> {args.out}", file=sys.stderr)
    for line in limit_report(case.name, result, actuated.servo, actuated.material):
        print(line, file=sys.stderr)
    return 0


def limit_report(
    name: str, result: RequiredActuation, servo: Servo, material: Material
) -> list[str]:
    """Lines for stderr: the peaks, then one warning per limit broken and a summary.

    Parameters
    ----------
    name : str
        The case's name (each line's prefix).
    result : RequiredActuation
        The required actuation.
    servo : Servo
        Its servo (the limits).
    material : Material
        Its core (the key of the strain limit).

    Returns
    -------
    list of str
        ``"<name>: peaks: ..."``, then for each broken limit ``"<name>: warning: ..."``
        (the peak, the limit, at how many samples and when), then the infeasible
        samples' summary when there are any.
    """
    import numpy as np

    from tailload.results.actuation_metrics import metrics_of_required

    m = metrics_of_required(result, servo)
    lines = [
        f"{name}: peaks: core strain {100 * m['core_strain_peak']:.3g} %, "
        f"tension {m['tension_peak']:.4g} N, displacement {1e3 * m['displacement_peak']:.4g} mm "
        f"(stretch {1e3 * m['stretch_peak']:.3g} mm), servo torque "
        f"{m['servo_torque_peak']:.4g} N m, angle {m['servo_angle_peak']:.3g} rad, "
        f"speed {m['servo_speed_peak']:.3g} rad/s"
        + (
            f", torque-speed line {m['servo_envelope_ratio']:.3g}"
            if math.isfinite(m["servo_envelope_ratio"])
            else ""
        )
    ]
    t = result.time
    strain_key = (
        "material.yield_strain"
        if material.yield_strain is not None
        else "material.yield_stress / youngs_modulus"
    )
    checks = (
        ("core strain", result.strain_ok[:, None], 100 * m["core_strain_peak"],
         100 * result.strain_limit, "%", strain_key),
        ("servo torque", result.torque_ok, m["servo_torque_peak"], servo.max_torque, "N m",
         "servo.max_torque"),
        ("servo angle", result.angle_ok, m["servo_angle_peak"], servo.max_angle, "rad",
         "servo.max_angle"),
        ("servo speed", result.speed_ok, m["servo_speed_peak"], servo.max_speed, "rad/s",
         "servo.max_speed"),
    )  # fmt: skip
    for what, ok, peak, limit, unit, key in checks:
        broken = ~np.all(ok, axis=1)
        if broken.any():
            lines.append(
                f"{name}: warning: {what} {peak:.3g} {unit} exceeds its limit "
                f"{limit:.3g} {unit} ({key}) at {int(broken.sum())} of {broken.size} samples "
                f"(t = {t[broken][0]:g} .. {t[broken][-1]:g} s)"
            )
    broken = ~np.all(result.envelope_ok, axis=1)
    if broken.any():
        lines.append(
            f"{name}: warning: servo torque and speed {m['servo_envelope_ratio']:.3g} of the "
            f"torque-speed line (|torque| / servo.max_torque + |speed| / servo.max_speed "
            f"<= 1) at {int(broken.sum())} of {broken.size} samples "
            f"(t = {t[broken][0]:g} .. {t[broken][-1]:g} s)"
        )
    bad = ~result.feasible
    if bad.any():
        t_bad = t[bad]
        torque = int((~result.torque_ok).any(axis=1).sum())
        angle = int((~result.angle_ok).any(axis=1).sum())
        speed = int((~result.speed_ok).any(axis=1).sum())
        line = int(broken.sum())
        strain = int((~result.strain_ok).sum())
        lines.append(
            f"{name}: infeasible at {int(bad.sum())} of {bad.size} samples "
            f"(t = {t_bad[0]:g} .. {t_bad[-1]:g} s; torque limit broken at {torque}, "
            f"angle limit at {angle}, speed limit at {speed}, torque-speed line at {line}, "
            f"core strain limit at {strain})"
        )
    return lines

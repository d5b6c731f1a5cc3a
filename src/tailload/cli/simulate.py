"""``tailload simulate``: forward Cosserat dynamics of an actuated case."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from tailload.cli.options import interruptible, named_by_case

__all__ = [
    "COMMAND",
    "HELP",
    "add_arguments",
    "main",
]

COMMAND = "simulate"


#: In a process of its own the command ends without the interpreter's teardown (see
#: ``tailload.cli._quick_exit``): its outputs are complete and closed when it returns.
QUICK_EXIT = True

HELP = "forward Cosserat dynamics of an actuated case driven by its required actuation (NetCDF)"


# -- command line ------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``tailload simulate``."""
    parser.add_argument("case", type=Path, help="actuated case file (TOML), see docs/actuation.md")
    parser.add_argument(
        "--out", type=Path, required=True, help="output: .nc (everything) or .csv (base series)"
    )
    parser.add_argument(
        "--control", choices=("position", "force"), help="override [simulation].control"
    )
    parser.add_argument("--nodes", type=int, help="override [simulation].nodes")
    parser.add_argument("--time-step", type=float, help="override [simulation].time_step [s]")
    parser.add_argument("--alpha", type=float, help="override [simulation].alpha")
    parser.add_argument("--figure", type=Path, help="also save the comparison figure (e.g. .png)")
    parser.add_argument(
        "--inputs",
        type=Path,
        help="drive with this CSV (t, displacement_<actuator> or force_<actuator> columns, "
        "e.g. an edited output of tailload actuation) instead of the required actuation",
    )


def _figure_formats() -> dict[str, str]:
    """Figure formats matplotlib can save, by suffix (``.png``...)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return {f".{k}": v for k, v in FigureCanvasBase.get_supported_filetypes().items()}


@interruptible
def main(args: argparse.Namespace) -> int:
    """Run ``tailload simulate``.

    Libraries load when needed: h5netcdf only to write NetCDF (directly, without xarray:
    :func:`tailload.results.closed_loop.closed_loop_netcdf`; xarray only without
    h5netcdf), matplotlib only for ``--figure``; in a process of its own the command keeps
    dask out (:func:`tailload.results.files.without_dask`: xarray would load it to find no
    dask array).
    """
    from contextlib import nullcontext

    from tailload.results.files import without_dask

    with without_dask() if getattr(args, "_own_process", False) else nullcontext():
        return _main(args)


def _main(args: argparse.Namespace) -> int:
    from dataclasses import replace

    import numpy as np

    from tailload.actuated.time_scheme import time_steps
    from tailload.cases.actuated_case import load_actuated_case
    from tailload.cli.options import check_count_option
    from tailload.results.closed_loop import (
        SIMULATE_CSV_COLUMNS,
        close_loop,
        closed_loop_netcdf,
        forward_table,
        read_inputs,
    )
    from tailload.results.files import atomic_paths, check_output, deferred_signals, write_bytes

    out = check_output(args.out, "--out", (".nc", ".csv"))
    suffix = args.out.suffix.lower()
    if args.figure is not None:
        figure = check_output(args.figure, "--figure", tuple(_figure_formats()))
        if figure.resolve() == out.resolve():
            raise ValueError(f"--figure: must not be the --out file ({args.out})")
    check_count_option(args.nodes, "--nodes")
    actuated = load_actuated_case(args.case)
    overrides = {
        name: value
        for name, value in (
            ("control", args.control),
            ("nodes", args.nodes),
            ("time_step", args.time_step),
            ("alpha", args.alpha),
        )
        if value is not None
    }
    try:
        settings = replace(actuated.simulation, **overrides)
    except ValueError as exc:
        raise ValueError(f"--{str(exc).replace('_', '-')}") from None
    try:
        actuated = replace(actuated, simulation=settings)
    except ValueError as exc:
        where = " (--time-step)" if args.time_step is not None else ""
        raise ValueError(f"{args.case.name}: {exc}{where}") from None
    steps = time_steps(actuated.case.trajectory.duration, settings.time_step)
    inputs = None
    if args.inputs is not None:
        from tailload.actuated.actuation import actuators

        names = actuators(actuated.case.tail, actuated.actuation).names
        inputs = read_inputs(args.inputs, names, settings.control)
    with _progress(steps, actuated.case.name) as progress:
        with named_by_case(args.case):
            result = close_loop(actuated, inputs=inputs, progress=progress)
    targets = [args.out] if args.figure is None else [args.out, args.figure]
    with atomic_paths(targets) as tmps:  # both files, or neither
        if suffix == ".nc":
            data = closed_loop_netcdf(result)
            with deferred_signals():
                write_bytes(tmps[0], data)
            del data
        else:
            table = np.column_stack(
                [
                    forward_table(result),
                    result.prescribed_base_force,
                    result.prescribed_base_moment,
                    result.forward.tip_position,
                ]
            )
            header = ",".join(SIMULATE_CSV_COLUMNS)
            np.savetxt(tmps[0], table + 0.0, delimiter=",", header=header, comments="", fmt="%.17g")
        if args.figure is not None:
            import matplotlib.pyplot as plt

            from tailload.plotting.closed_loop import plot_closed_loop

            fig = plot_closed_loop(result)
            try:
                fig.savefig(tmps[1], format=args.figure.suffix.lower().lstrip("."), dpi=150)
            finally:
                plt.close(fig)
    s = result.summary()
    print(
        f"{actuated.case.name}: {steps} steps ({settings.control} control) -> {args.out}; "
        f"forward - prescribed: tip {1e3 * s['tip_rms']:.2f} mm RMS, "
        f"force {s['force_rms']:.3g} N RMS, moment {s['moment_rms']:.3g} N m RMS",
        file=sys.stderr,
    )
    return 0


class _progress:
    """A rich progress bar on stderr (silent when stderr is not a terminal)."""

    def __init__(self, total: int, name: str) -> None:
        self.total, self.name = total, name
        self._bar: Any = None

    def __enter__(self) -> Any:
        if not sys.stderr.isatty():
            return None
        from rich.progress import Progress

        self._bar = Progress(transient=True)
        self._bar.start()
        task = self._bar.add_task(f"simulate {self.name}", total=self.total)

        def update(step: int, steps: int) -> None:
            self._bar.update(task, completed=step)

        return update

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.stop()

"""``tailload plot``: figures of a sweep's results."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tailload.sweeps.plots import (
    FIGURE_SUFFIXES,
    SHOWN_ROLES,
    _check_var,
    _select,
    design_array,
    heatmap_figure,
    line_figure,
    pareto_figure,
    scatter_figure,
)

__all__ = [
    "COMMAND",
    "HELP",
    "add_arguments",
    "main",
]

COMMAND = "plot"


HELP = "plot sweep results: heat map over two parameters, line over one, Pareto view of two metrics"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``tailload plot``."""
    parser.add_argument("results", type=Path, help="results of tailload sweep (.nc)")
    parser.add_argument(
        "--metric",
        help="quantity to show or, with --pareto, to colour the points by: a metric "
        "(e.g. my_grv_range_pct, see docs/sweeps.md), a parameter path or a derived value",
    )
    parser.add_argument("--x", help="parameter path on the x axis")
    parser.add_argument("--y", help="parameter path on the y axis (heat map)")
    parser.add_argument(
        "--pareto",
        nargs=2,
        metavar=("METRIC_A", "METRIC_B"),
        help="Pareto view of two metrics (both minimised)",
    )
    parser.add_argument(
        "--at",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="fix another grid dimension at its nearest value (repeatable)",
    )
    parser.add_argument("--out", type=Path, required=True, help="figure file (.png, .pdf, .svg)")


def main(args: argparse.Namespace) -> int:
    """Run ``tailload plot``."""
    import xarray as xr

    from tailload.results.files import atomic_path, netcdf_engine

    suffix = args.out.suffix.lower()
    if suffix not in FIGURE_SUFFIXES:
        raise ValueError(
            f"--out: suffix must be one of {', '.join(FIGURE_SUFFIXES)}, got '{suffix}'"
        )
    if not args.results.is_file():
        raise ValueError(f"{args.results}: file not found")
    try:
        ds = xr.open_dataset(args.results, engine=netcdf_engine()).load()
    except (OSError, ValueError) as exc:
        raise ValueError(f"{args.results}: not a tailload sweep result ({exc})") from None
    if "sweep" not in ds.attrs:
        raise ValueError(f"{args.results}: not a tailload sweep result (no 'sweep' attribute)")
    params = ("parameter", "derived")
    if args.metric is not None:
        _check_var(ds, args.metric, "--metric", SHOWN_ROLES)
    for option in ("x", "y"):
        value = getattr(args, option)
        if value is not None:
            _check_var(ds, value, f"--{option}", params)
    ds = _select(ds, args.at)
    if args.pareto:
        for name in args.pareto:
            _check_var(ds, name, "--pareto", ("metric",))
        metric_a, metric_b = args.pareto
        fig = pareto_figure(ds, metric_a, metric_b, color=args.metric)
    else:
        if args.metric is None:
            raise ValueError("--metric: required (or give --pareto METRIC_A METRIC_B)")
        grid_dims = [str(d) for d in design_array(ds, args.metric).dims]
        x, y = args.x, args.y
        if x is None:
            if grid_dims == ["case"]:
                raise ValueError("--x: required for a sampled design (a parameter path)")
            x = grid_dims[0]
            if y is None and len(grid_dims) == 2:
                y = grid_dims[1]
        if y is not None:
            if x in ds.dims and y in ds.dims:
                extra = [d for d in grid_dims if d not in (x, y)]
                if extra:
                    raise ValueError(
                        f"--at: fix the other grid dimensions first: {', '.join(extra)}"
                    )
                fig = heatmap_figure(ds, args.metric, x, y)
            else:
                fig = scatter_figure(ds, args.metric, x, y)
        else:
            extra = [d for d in grid_dims if d != x] if x in ds.dims else []
            if len(extra) > 1:
                raise ValueError(
                    f"--at: a line plot allows one more grid dimension; fix the others: {', '.join(extra[1:])}"
                )
            fig = line_figure(ds, args.metric, x)
    directory = args.out.parent if str(args.out.parent) else Path(".")
    if not directory.is_dir():
        raise ValueError(f"--out: directory {directory} does not exist")
    with atomic_path(args.out) as tmp:
        fig.savefig(tmp, format=suffix[1:], dpi=150)
    print(f"{args.results} -> {args.out}", file=sys.stderr)
    return 0

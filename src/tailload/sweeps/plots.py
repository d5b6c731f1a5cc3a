"""``tailload plot``: figures of a sweep's results (heat map, line plot, Pareto view).

- two parameters of a grid (``--x A --y B``): a heat map of the metric;
- one parameter (``--x A``): a line plot, one line per value of a second grid
  dimension if there is one; a scatter for zipped and sampled designs;
- ``--pareto METRIC_A METRIC_B``: every design as a point, the non-dominated
  ones (smallest A and B) joined as the Pareto front;
- other grid dimensions are fixed with ``--at PATH=VALUE`` (nearest value).

The figure functions take an ``xarray.Dataset`` (as written by ``tailload sweep``)
and return a matplotlib ``Figure``; the command writes it with the Agg backend.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "pareto_front",
    "heatmap_figure",
    "line_figure",
    "pareto_figure",
]


FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def pareto_front(
    a: Sequence[float] | NDArray[np.float64], b: Sequence[float] | NDArray[np.float64]
) -> NDArray[np.intp]:
    """Indices of the non-dominated points when both ``a`` and ``b`` are minimised.

    A point is dominated when another is no worse in both and better in one.
    NaNs are never on the front. Returned sorted by increasing ``a``.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ok = np.flatnonzero(np.isfinite(a) & np.isfinite(b))
    order = ok[np.lexsort((b[ok], a[ok]))]
    front: list[int] = []
    best = np.inf
    for i in order:
        if b[i] < best:
            if (
                front and a[front[-1]] == a[i]
            ):  # pragma: no cover - lexsort puts the smaller b first
                continue
            front.append(int(i))
            best = b[i]
    return np.asarray(front, dtype=np.intp)


def _label(ds: Any, name: str) -> str:
    attrs = ds[name].attrs
    unit = attrs.get("units", "")
    return f"{name} [{unit}]" if unit and unit != "1" else name


def _check_var(ds: Any, name: str, option: str, roles: tuple[str, ...]) -> None:
    if name not in ds.variables or ds[name].attrs.get("role") not in roles:
        options = sorted(v for v in ds.variables if ds[v].attrs.get("role") in roles)
        shown = ", ".join(options[:12]) + (", ..." if len(options) > 12 else "")
        raise ValueError(f"{option}: unknown {'/'.join(roles)} '{name}'; available: {shown}")


def _select(ds: Any, at: Sequence[str]) -> Any:
    for item in at:
        if "=" not in item:
            raise ValueError(f"--at: must be PATH=VALUE, got '{item}'")
        path, text = item.split("=", 1)
        if path not in ds.dims:
            raise ValueError(
                f"--at: '{path}' is not a grid dimension; dimensions: {', '.join(map(str, ds.dims))}"
            )
        try:
            value = float(text)
        except ValueError:
            raise ValueError(f"--at: {path}: value must be a number, got '{text}'") from None
        ds = ds.sel({path: value}, method="nearest")
    return ds


def heatmap_figure(ds: Any, metric: str, x: str, y: str) -> Any:
    """A heat map of ``metric`` over grid dimensions ``x`` and ``y`` (others already fixed)."""
    from matplotlib.figure import Figure

    da = ds[metric].transpose(y, x)
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    xs, ys = ds[x].values, ds[y].values
    mesh = ax.pcolormesh(xs, ys, da.values, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=_label(ds, metric))
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel(_label(ds, y))
    ax.set_title(ds[metric].attrs.get("long_name", metric), fontsize=9)
    return fig


def line_figure(ds: Any, metric: str, x: str) -> Any:
    """``metric`` against parameter ``x``: lines over a grid, points for sampled designs."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    da = ds[metric]
    if x in ds.dims:
        others = [d for d in da.dims if d != x]
        if not others:
            ax.plot(ds[x].values, da.values, marker="o")
        else:
            (other,) = others
            for value in ds[other].values:
                ax.plot(
                    ds[x].values,
                    da.sel({other: value}).values,
                    marker="o",
                    label=f"{other} = {value:.4g}",
                )
            ax.legend(fontsize=8)
    else:
        ax.scatter(ds[x].values.ravel(), da.values.ravel(), s=8)
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel(_label(ds, metric))
    ax.set_title(da.attrs.get("long_name", metric), fontsize=9)
    ax.grid(True, alpha=0.3)
    return fig


def scatter_figure(ds: Any, metric: str, x: str, y: str) -> Any:
    """Sampled designs over parameters ``x`` and ``y``, coloured by ``metric``."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    xs, ys, cs = np.broadcast_arrays(ds[x].values, ds[y].values, ds[metric].values)
    pts = ax.scatter(xs.ravel(), ys.ravel(), c=cs.ravel(), s=10, cmap="viridis")
    fig.colorbar(pts, ax=ax, label=_label(ds, metric))
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel(_label(ds, y))
    return fig


def pareto_figure(ds: Any, a: str, b: str, color: str | None = None) -> Any:
    """Every design in the plane of metrics ``a`` and ``b``, the Pareto front highlighted."""
    from matplotlib.figure import Figure

    va, vb = (v.ravel() for v in np.broadcast_arrays(ds[a].values, ds[b].values))
    front = pareto_front(va, vb)
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    if color is not None:
        vc = np.broadcast_to(ds[color].values, ds[a].shape).ravel()
        pts = ax.scatter(va, vb, c=vc, s=8, cmap="viridis", alpha=0.7)
        fig.colorbar(pts, ax=ax, label=_label(ds, color))
    else:
        ax.scatter(va, vb, s=8, color="0.6", alpha=0.7, label="designs")
    ax.plot(va[front], vb[front], "o-", color="C3", ms=4, label=f"Pareto front ({front.size})")
    ax.set_xlabel(_label(ds, a))
    ax.set_ylabel(_label(ds, b))
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return fig

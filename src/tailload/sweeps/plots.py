"""``tailload plot``: figures of a sweep's results (heat map, line plot, Pareto view).

- two parameters of a grid (``--x A --y B``): a heat map of the metric;
- one parameter (``--x A``): a line plot, one line per value of a second grid
  dimension if there is one; a scatter for zipped and sampled designs;
- ``--pareto METRIC_A METRIC_B``: every design as a point, the non-dominated
  ones (smallest A and B) joined as the Pareto front;
- other grid dimensions are fixed with ``--at PATH=VALUE`` (nearest value).

The quantity shown (``--metric``, a colour in the scatter and Pareto views) may be
a metric, a swept parameter or a derived value. A quantity that is constant to
round-off (spread below :data:`FLAT_RTOL` of its mean) is drawn flat at its value,
on an axis without offset and with limits around the value, not as an axis of
round-off noise.

The figure functions take an ``xarray.Dataset`` (as written by ``tailload sweep``)
and return a matplotlib ``Figure``; the command writes it with the Agg backend.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tailload.cases.fields import shown
from tailload.sweeps.design import parse_assignment

__all__ = [
    "FLAT_RTOL",
    "SHOWN_ROLES",
    "design_array",
    "flat_value",
    "pareto_front",
    "heatmap_figure",
    "line_figure",
    "pareto_figure",
    "scatter_figure",
]


FIGURE_SUFFIXES = (".png", ".pdf", ".svg")

#: Roles of the dataset variables ``--metric`` may name (shown, or used as a colour).
SHOWN_ROLES = ("metric", "parameter", "derived")

#: A quantity whose spread (max - min) is at most this fraction of its mean's magnitude
#: is constant to round-off and drawn flat at its value.
FLAT_RTOL = 1e-9

#: Half-height of the axis (or colour range) around a flat value, as a fraction of it.
FLAT_MARGIN = 0.05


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
    """Raise ValueError unless ``name`` is a variable of one of ``roles``, listing the known ones."""
    if name in ds.variables and ds[name].attrs.get("role") in roles:
        return
    nor = f" (nor a {' or '.join(roles[1:])} value)" if len(roles) > 1 else ""
    lists = []
    for role in roles:
        known = sorted(str(v) for v in ds.variables if ds[v].attrs.get("role") == role)
        if known:
            lists.append(f"{role}: " + ", ".join(known[:12]) + (", ..." if len(known) > 12 else ""))
    raise ValueError(
        f"{option}: unknown {roles[0]} '{name}'{nor}; available {'; '.join(lists) or 'none'}"
    )


def design_array(ds: Any, name: str) -> Any:
    """Variable ``name`` over the design's dimensions (a parameter broadcast like a metric)."""
    reference = next((v for v in ds.data_vars if ds[v].attrs.get("role") == "metric"), None)
    da = ds[name]
    return da if reference is None else da.broadcast_like(ds[reference])


def flat_value(values: Any) -> float | None:
    """The value of a quantity constant to round-off, else None.

    Parameters
    ----------
    values : array_like
        The values shown (NaNs ignored).

    Returns
    -------
    float or None
        The mean of the finite values when their spread is at most
        :data:`FLAT_RTOL` of its magnitude (or exactly zero), else None.
    """
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    mean = float(np.mean(v))
    spread = float(np.max(v) - np.min(v))
    return mean if spread <= FLAT_RTOL * abs(mean) else None


def _flat_limits(value: float) -> tuple[float, float]:
    pad = FLAT_MARGIN * abs(value) if value != 0.0 else 1.0
    return value - pad, value + pad


def _flat_note(ax: Any, value: float, values: Any) -> None:
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    spread = float(np.max(v) - np.min(v))
    text = f"constant: {value:.6g}" + (
        f" (relative spread {spread / abs(value):.1e})" if spread > 0.0 else ""
    )
    ax.text(0.02, 0.97, text, transform=ax.transAxes, va="top", fontsize=8)


def _colorbar(fig: Any, mappable: Any, ax: Any, label: str, flat: float | None) -> None:
    bar = fig.colorbar(mappable, ax=ax, label=label)
    if flat is not None:
        bar.formatter.set_useOffset(False)
        bar.update_ticks()


def _select(ds: Any, at: Sequence[str]) -> Any:
    for item in at:
        path, value = parse_assignment(item, "--at")
        if path not in ds.dims:
            raise ValueError(
                f"--at: {shown(path)} is not a grid dimension; dimensions: "
                f"{', '.join(map(str, ds.dims))}"
            )
        ds = ds.sel({path: value}, method="nearest")
    return ds


def heatmap_figure(ds: Any, metric: str, x: str, y: str) -> Any:
    """A heat map of ``metric`` over grid dimensions ``x`` and ``y`` (others already fixed)."""
    from matplotlib.figure import Figure

    da = design_array(ds, metric).transpose(y, x)
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    xs, ys = ds[x].values, ds[y].values
    flat = flat_value(da.values)
    limits = _flat_limits(flat) if flat is not None else (None, None)
    mesh = ax.pcolormesh(
        xs, ys, da.values, shading="nearest", cmap="viridis", vmin=limits[0], vmax=limits[1]
    )
    _colorbar(fig, mesh, ax, _label(ds, metric), flat)
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel(_label(ds, y))
    ax.set_title(ds[metric].attrs.get("long_name", metric), fontsize=9)
    return fig


def line_figure(ds: Any, metric: str, x: str) -> Any:
    """``metric`` against parameter ``x``: lines over a grid, points for sampled designs."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    da = design_array(ds, metric)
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
        ax.scatter(design_array(ds, x).values.ravel(), da.values.ravel(), s=8)
    flat = flat_value(da.values)
    if flat is not None:  # constant to round-off: flat at its value, no offset axis of noise
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.set_ylim(*_flat_limits(flat))
        _flat_note(ax, flat, da.values)
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel(_label(ds, metric))
    ax.set_title(ds[metric].attrs.get("long_name", metric), fontsize=9)
    ax.grid(True, alpha=0.3)
    return fig


def scatter_figure(ds: Any, metric: str, x: str, y: str) -> Any:
    """Sampled designs over parameters ``x`` and ``y``, coloured by ``metric``."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    xs, ys, cs = (design_array(ds, name).values.ravel() for name in (x, y, metric))
    flat = flat_value(cs)
    limits = _flat_limits(flat) if flat is not None else (None, None)
    pts = ax.scatter(xs, ys, c=cs, s=10, cmap="viridis", vmin=limits[0], vmax=limits[1])
    _colorbar(fig, pts, ax, _label(ds, metric), flat)
    ax.set_xlabel(_label(ds, x))
    ax.set_ylabel(_label(ds, y))
    return fig


def pareto_figure(ds: Any, a: str, b: str, color: str | None = None) -> Any:
    """Every design in the plane of metrics ``a`` and ``b``, the Pareto front highlighted."""
    from matplotlib.figure import Figure

    va, vb = (design_array(ds, name).values.ravel() for name in (a, b))
    front = pareto_front(va, vb)
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    if color is not None:  # a metric, a parameter or a derived value
        vc = design_array(ds, color).values.ravel()
        flat = flat_value(vc)
        limits = _flat_limits(flat) if flat is not None else (None, None)
        pts = ax.scatter(
            va, vb, c=vc, s=8, cmap="viridis", alpha=0.7, vmin=limits[0], vmax=limits[1]
        )
        _colorbar(fig, pts, ax, _label(ds, color), flat)
    else:
        ax.scatter(va, vb, s=8, color="0.6", alpha=0.7, label="designs")
    ax.plot(va[front], vb[front], "o-", color="C3", ms=4, label=f"Pareto front ({front.size})")
    ax.set_xlabel(_label(ds, a))
    ax.set_ylabel(_label(ds, b))
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return fig

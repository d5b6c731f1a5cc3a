"""The paper's figures: drawing functions and the figure registry.

The drawing functions take computed study runs (:mod:`tailload.paper.studies`) or
arrays and return a matplotlib ``Figure`` drawn at its printed size (7 in page or
3.5 in column wide, no text under 8 pt, :mod:`tailload.plotting.style`); they never
compute loads. One style for every figure: SI units on every axis, the paper's
symbols, the legend below the plot, no suptitle (what a figure shows and supports is
said in its caption).

The registry (:data:`FIGURES`) holds one small function per figure of the
reproduction, registered once with :func:`paper_figure` with its file stem, the
paper's figure, title, caption, CSV files and the studies it needs. Each function
returns the drawn figure and its tidy tables (:class:`Drawn`); :func:`render_figure`
draws one, writes its images and CSVs, and is what ``tailload reproduce`` runs, in
worker processes (its arguments pickle).

Conventions (``docs/conventions.md``): base frame B with x up (gravity along -x) and
the straight tail along +z; shapes in the x-z plane are drawn with z to the right
and x up, the way the paper draws them. CSV column names carry their units
(``t [s]``, ``fx [N]``, ``my [N m]``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from tailload.paper.report import FigureEntry
from tailload.paper.studies import CaseRun, Part, StudyRun, tail_shape
from tailload.plotting.style import (
    COLUMN,
    COMPONENTS,
    PAGE,
    case_colors,
    legend_below,
    matplotlib_agg,
    readable,
    save_figure,
    sequential_cmap,
    style,
)

if TYPE_CHECKING:
    import pandas
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from tailload.results.closed_loop import ClosedLoop

__all__ = [
    "plot_component",
    "plot_shapes",
    "figure_mode_shapes",
    "figure_time_lapse",
    "figure_loading",
    "figure_gravity_inertia",
    "figure_pair_loading",
    "figure_pair_shapes",
    "figure_3d",
    "figure_closed_loop",
    "LOADING_UNITS",
    "loading_frame",
    "shape_frame",
    "closed_loop_frame",
    "FigureData",
    "Drawn",
    "FigureSpec",
    "FIGURES",
    "paper_figure",
    "render_figure",
    "LOOP_STEM",
    "LOOP_SPAN",
]

Array = NDArray[np.float64]


_NAMES = {
    "fx": "force $f_x$",
    "fy": "force $f_y$",
    "fz": "force $f_z$",
    "mx": "moment $m_x$",
    "my": "moment $m_y$",
    "mz": "moment $m_z$",
}

_PART_NAMES = {"total": "total", "gravity": "gravitational", "inertia": "inertial"}

#: Stem of the closed-loop figure and span [s] of each half of its motion.
LOOP_STEM = "fig_closed_loop"
LOOP_SPAN = 2.5
#: Colours of the modes in Figs. 5, 7 and the closed loop (categorical, S1, M1 ... M4).
_MODE_INDEX = {"S1": 0, "M1": 1, "M2": 2, "M3": 3, "M4": 4}
#: Fig. 5: line widths [pt] and styles per mode, wide to thin, solid then dashed, so that
#: segments that coincide (segment 1 of M1 and M3, of M2 and M4) stay visible.
_MODE_LINES = {
    "S1": (3.2, "-"),
    "M1": (3.2, "-"),
    "M2": (3.2, "-"),
    "M3": (1.3, (0, (3.0, 1.6))),
    "M4": (1.3, (0, (3.0, 1.6))),
}
_MODE_MARKERS = {"S1": "o", "M1": "o", "M2": "o", "M3": "D", "M4": "D"}


def _value(run: CaseRun, part: str, key: str) -> Array:
    field_name, index, _ = COMPONENTS[key]
    return np.asarray(getattr(run.part(part), field_name)[:, index])  # type: ignore[arg-type]


def plot_component(
    ax: Axes,
    runs: Sequence[CaseRun],
    key: str,
    *,
    part: str = "total",
    normalise: bool = False,
    colors: Sequence[object] | None = None,
    styles: Sequence[object] | None = None,
    widths: Sequence[float] | None = None,
) -> None:
    """Draw one base-wrench component of several cases against time.

    Parameters
    ----------
    ax : Axes
        Target axes.
    runs : sequence of CaseRun
        Computed cases; each gives one line labelled with its case label.
    key : str
        Component, one of :data:`COMPONENTS` (``"fx"`` ... ``"mz"``).
    part : {"total", "gravity", "inertia"}
        Which part of the loading.
    normalise : bool
        Plot against ``t / T`` (T the case's total duration) instead of ``t`` [s].
    colors, styles, widths : sequence, optional
        Line colours, line styles and line widths [pt], one per run.
    """
    colors = colors if colors is not None else case_colors(len(runs))
    for i, run in enumerate(runs):
        t = run.time / run.duration if normalise else run.time
        ls = styles[i] if styles is not None else "-"
        lw = widths[i] if widths is not None else None
        ax.plot(t, _value(run, part, key), color=colors[i], ls=ls, lw=lw, label=run.label)
    ax.set_xlabel("normalised time $t/T$ [-]" if normalise else "time $t$ [s]")
    ax.set_ylabel(COMPONENTS[key][2])
    ax.margins(x=0)
    _pad_flat(ax)


def _pad_flat(ax: Axes) -> None:
    """Keep a constant line from being drawn as round-off noise on a 1e-15 axis."""
    lo, hi = ax.get_ylim()
    mid = 0.5 * (lo + hi)
    span = hi - lo
    floor = 1e-6 * max(1.0, abs(mid))
    if span < floor:
        ax.set_ylim(mid - 1.0, mid + 1.0) if abs(mid) < 1e-9 else ax.set_ylim(
            mid - 0.05 * abs(mid), mid + 0.05 * abs(mid)
        )


def plot_shapes(
    ax: Axes,
    shapes: Sequence[Array],
    labels: Sequence[str],
    *,
    joints: Sequence[Array] | None = None,
    colors: Sequence[object] | None = None,
    straight: float | None = None,
    widths: Sequence[float] | None = None,
    styles: Sequence[object] | None = None,
    markers: Sequence[str] | None = None,
) -> None:
    """Draw tail centre lines in the x-z plane (z to the right, x up).

    Parameters
    ----------
    ax : Axes
        Target axes.
    shapes : sequence of ndarray, each (n_s, 3)
        Centre lines [m], base frame.
    labels : sequence of str
        One legend label per shape.
    joints : sequence of ndarray, each (n_seg + 1, 3), optional
        Base, joint and tip positions [m] to mark (joints with ``markers``, tips
        with squares).
    colors : sequence, optional
        One colour per shape.
    straight : float, optional
        Draw the straight tail of this length [m] as a grey reference.
    widths, styles, markers : sequence, optional
        Line widths [pt], line styles and joint markers, one per shape.
    """
    colors = colors if colors is not None else case_colors(len(shapes), ordered=False)
    if straight is not None:
        ax.plot([0.0, straight], [0.0, 0.0], color="0.55", ls=":", lw=1.0, label="straight")
    for i, (shape, label) in enumerate(zip(shapes, labels, strict=True)):
        lw = widths[i] if widths is not None else 1.8
        ls = styles[i] if styles is not None else "-"
        ax.plot(shape[:, 2], shape[:, 0], color=colors[i], label=label, lw=lw, ls=ls)
        if joints is not None:
            jp = joints[i]
            mk = markers[i] if markers is not None else "o"
            ax.plot(jp[1:-1, 2], jp[1:-1, 0], mk, color=colors[i], ms=4, mec="white", mew=0.6)
            ax.plot(jp[-1:, 2], jp[-1:, 0], "s", color=colors[i], ms=3.5, mec="white", mew=0.5)
    ax.plot([0.0], [0.0], "k^", ms=6, zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("$z$ [m]")
    ax.set_ylabel("$x$ (up) [m]")


# -- the paper's figures -------------------------------------------------------------
def _legend_of(fig: Figure, ax: Axes, ncol: int) -> None:
    handles, labels = ax.get_legend_handles_labels()
    legend_below(fig, handles, labels, ncol=ncol)


def figure_mode_shapes(run: StudyRun) -> Figure:
    """Fig. 5: shapes of S1 and M1-M4 at their largest deformation (x-z plane, column wide).

    Modes that share segment 1 (M1 and M3, M2 and M4) are drawn wide and solid, then
    thin and dashed on top, with different joint markers, so that both stay visible
    where they coincide.
    """
    _, plt = matplotlib_agg()
    with style():
        fig, ax = plt.subplots(figsize=(COLUMN, 3.1))
        names = [r.name for r in run.runs]
        colors = case_colors(len(_MODE_INDEX), ordered=False)
        plot_shapes(
            ax,
            [r.peak_shape for r in run.runs],
            [r.label for r in run.runs],
            joints=[r.peak_joints for r in run.runs],
            straight=float(run.runs[0].joints[-1]),
            colors=[colors[_MODE_INDEX.get(n, 0)] for n in names],
            widths=[_MODE_LINES.get(n, (1.8, "-"))[0] for n in names],
            styles=[_MODE_LINES.get(n, (1.8, "-"))[1] for n in names],
            markers=[_MODE_MARKERS.get(n, "o") for n in names],
        )
        _legend_of(fig, ax, ncol=3)
    return fig


def figure_time_lapse(
    s: Array,
    positions: Array,
    times: Array,
    joint_positions: Array,
    curve_time: Array,
    curvature: Array,
) -> Figure:
    """Fig. 6: time-lapse of a two-segment motion with an inset of the curvatures.

    Parameters
    ----------
    s : ndarray, shape (n_s,)
        Arc lengths [m] of ``positions``.
    positions : ndarray, shape (n_snap, n_s, 3)
        Centre lines [m] at the snapshot times, base frame.
    times : ndarray, shape (n_snap,)
        Snapshot times [s].
    joint_positions : ndarray, shape (n_snap, n_seg + 1, 3)
        Base, joint and tip positions [m] at the snapshot times.
    curve_time : ndarray, shape (n_t,)
        Times [s] of the inset.
    curvature : ndarray, shape (n_t, n_seg, 2)
        Segment curvatures ``(beta, gamma)`` [1/m] for the inset.
    """
    matplotlib, plt = matplotlib_agg()
    with style():
        # a fixed layout: the colorbar is attached to the equal-aspect axes box itself
        fig, ax = plt.subplots(figsize=(COLUMN, 3.9), layout="none")
        fig.subplots_adjust(left=0.165, right=0.80, bottom=0.105, top=0.985)
        ax.set_anchor("W")
        cmap = sequential_cmap("plasma")
        norm = matplotlib.colors.Normalize(vmin=float(times[0]), vmax=float(times[-1]))
        for k, t in enumerate(times):
            c = cmap(norm(t))
            ax.plot(positions[k, :, 2], positions[k, :, 0], color=c, lw=1.5)
            ax.plot(joint_positions[k, 1:-1, 2], joint_positions[k, 1:-1, 0], "o", color=c, ms=3)
        ax.plot([0.0], [0.0], "k^", ms=6, zorder=5)
        ax.set_xlabel("$z$ [m]")
        ax.set_ylabel("$x$ (up) [m]")
        # room for the inset below the straight tail: the tail sweeps up from the base
        z_hi = float(np.max(positions[..., 2]))
        x_lo, x_hi = float(np.min(positions[..., 0])), float(np.max(positions[..., 0]))
        height = x_hi - x_lo
        ax.set_xlim(-0.03, z_hi + 0.03)
        ax.set_ylim(x_lo - 1.05 * height, x_hi + 0.03)
        ax.set_aspect("equal", adjustable="box")
        cax = ax.inset_axes((1.03, 0.0, 0.05, 1.0))
        cb = fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), cax=cax)
        cb.set_label("snapshot time $t$ [s]")
        inset = ax.inset_axes((0.33, 0.14, 0.63, 0.27))
        n_seg = curvature.shape[1]
        lines = []
        for i in range(n_seg):
            (line,) = inset.plot(curve_time, curvature[:, i, 0], lw=1.2, color=f"C{i}")
            lines.append(line)
        inset.set_xlabel("$t$ [s]", labelpad=1)
        inset.set_ylabel("$\\beta$ [1/m]", labelpad=1)
        inset.margins(x=0)
        inset.grid(True, alpha=0.3)
        # legend above the inset, off its curves
        inset.legend(
            lines,
            [f"$\\beta_{i + 1}$" for i in range(n_seg)],
            loc="lower center",
            bbox_to_anchor=(0.5, 1.0),
            ncol=n_seg,
            borderaxespad=0.1,
        )
    return fig


def figure_loading(
    run: StudyRun,
    keys: Sequence[str],
    *,
    part: str = "total",
    ncols: int | None = None,
    ordered: bool = True,
    colors: Sequence[object] | None = None,
    styles: Sequence[object] | None = None,
    width: float = PAGE,
    height: float | None = None,
    legend_columns: int | None = None,
) -> Figure:
    """Base-wrench components of every case of a study against time (Figs. 7, 9, 10).

    Parameters
    ----------
    run : StudyRun
        The computed study; one line per case.
    keys : sequence of str
        Components to draw, one panel each, labelled (a), (b), ... when more than one.
    part : {"total", "gravity", "inertia"}
        Which part of the loading.
    ncols : int, optional
        Panel columns (default: all in one row).
    ordered : bool
        Sequential colours (an ordered parameter) or categorical ones.
    colors : sequence, optional
        One colour per case (overrides ``ordered``).
    styles : sequence, optional
        Line styles, one per case (e.g. dashed for cases that mirror others).
    width, height : float
        Figure size [in]; the height defaults to 2.2 in per row plus the legend.
    legend_columns : int, optional
        Columns of the legend (default: one row).
    """
    _, plt = matplotlib_agg()
    n = len(keys)
    ncols = ncols or n
    nrows = -(-n // ncols)
    with style():
        size = (width, height or 2.05 * nrows + 0.55)
        fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False)
        colors = colors or case_colors(len(run.runs), ordered=ordered)
        for j, key in enumerate(keys):
            ax = axes.flat[j]
            plot_component(ax, run.runs, key, part=part, colors=colors, styles=styles)
            if n > 1:
                ax.set_title(f"({chr(97 + j)}) {_PART_NAMES[part]} {_NAMES[key]}")
        for ax in axes.flat[n:]:
            ax.set_visible(False)
        _legend_of(fig, axes.flat[0], ncol=legend_columns or len(run.runs))
    return fig


def figure_gravity_inertia(run: StudyRun, keys: Sequence[str] = ("fx", "fz", "my")) -> Figure:
    """Fig. 8: gravitational (a-c) and inertial (d-f) parts against normalised time."""
    _, plt = matplotlib_agg()
    with style():
        fig, axes = plt.subplots(2, len(keys), figsize=(PAGE, 4.55), squeeze=False)
        colors = case_colors(len(run.runs))
        for row, part in enumerate(("gravity", "inertia")):
            for j, key in enumerate(keys):
                ax = axes[row, j]
                # identical gravity curves: drawn wide-to-thin so that every one stays visible
                widths = list(np.linspace(4.5, 0.9, len(run.runs))) if part == "gravity" else None
                plot_component(
                    ax, run.runs, key, part=part, normalise=True, colors=colors, widths=widths
                )
                ax.set_title(f"({chr(97 + 3 * row + j)}) {_PART_NAMES[part]} {_NAMES[key]}")
        _legend_of(fig, axes[1, 0], ncol=len(run.runs))
    return fig


def _range_marker(
    ax: Axes, t: float, top: float, bottom: float, text: str, *, color: object, where: str
) -> None:
    """A double arrow from the straight value to the value at the largest bend, at time ``t``.

    A dotted line marks the straight value over the whole motion; the label sits on a
    white ground beside the arrow at mid height (``where="mid"``), just beyond its end
    at the largest bend (``"end"``) or just beyond its start at the straight value
    (``"start"``).
    """
    ax.axhline(bottom, color=color, lw=0.7, ls=":", zorder=1)
    ax.annotate(
        "",
        xy=(t, top),
        xytext=(t, bottom),
        arrowprops={"arrowstyle": "<->", "color": color, "lw": 0.9, "shrinkA": 0, "shrinkB": 0},
    )
    up = 1.0 if top > bottom else -1.0
    anchor = {"mid": 0.5 * (top + bottom), "end": top, "start": bottom}[where]
    away = {"mid": 0.0, "end": up, "start": -up}[where]
    ax.annotate(
        text,
        xy=(t, anchor),
        xytext=(3, 0) if where == "mid" else (0, 3 * away),
        textcoords="offset points",
        ha="left" if where == "mid" else "center",
        va="center" if where == "mid" else ("bottom" if away > 0 else "top"),
        color=color,
        fontsize=8,
        bbox={"boxstyle": "square,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85},
    )


def figure_pair_loading(
    first: StudyRun,
    second: StudyRun,
    *,
    key: str = "my",
    part: str = "gravity",
    titles: tuple[str, str],
    ranges: Sequence[Sequence[tuple[int, str, str]]] = ((), ()),
) -> Figure:
    """Figs. 12 and 13: one component of two related studies, side by side.

    Parameters
    ----------
    first, second : StudyRun
        The studies of panels (a) and (b).
    key, part : str
        Component and part of the loading.
    titles : tuple of str
        Panel titles (after "(a) ", "(b) ").
    ranges : pair of sequences of (int, str, str)
        Per panel, the cases whose range (from the straight value to the value at the
        largest bend) is marked with a double arrow at the largest bend: case index,
        label, and where the label goes (``"mid"``, ``"end"`` or ``"start"``, see the
        arrow).
    """
    _, plt = matplotlib_agg()
    with style():
        fig, axes = plt.subplots(1, 2, figsize=(PAGE, 3.15))
        for j, (ax, run, ttl) in enumerate(zip(axes, (first, second), titles, strict=True)):
            colors = case_colors(len(run.runs))
            plot_component(ax, run.runs, key, part=part, colors=colors)
            ax.set_title(f"({chr(97 + j)}) {ttl}")
            for index, text, where in ranges[j]:
                r = run.runs[index]
                series = _value(r, part, key)
                k = int(np.argmax(np.abs(series - series[0])))
                _range_marker(
                    ax,
                    float(r.time[k]),
                    float(series[k]),
                    float(series[0]),
                    text,
                    color=colors[index],
                    where=where,
                )
            if ranges[j]:
                ax.margins(y=0.1)
            handles, labels = ax.get_legend_handles_labels()
            legend_below(ax, handles, labels, ncol=3)
    return fig


def figure_pair_shapes(first: StudyRun, second: StudyRun, *, titles: tuple[str, str]) -> Figure:
    """Fig. 11: shapes at maximum curvature of two related studies, side by side."""
    _, plt = matplotlib_agg()
    with style():
        fig, axes = plt.subplots(1, 2, figsize=(PAGE, 3.0))
        for j, (ax, run, ttl) in enumerate(zip(axes, (first, second), titles, strict=True)):
            plot_shapes(
                ax,
                [r.peak_shape for r in run.runs],
                [r.label for r in run.runs],
                joints=[r.peak_joints for r in run.runs],
                colors=case_colors(len(run.runs)),
            )
            ax.set_title(f"({chr(97 + j)}) {ttl}")
            handles, labels = ax.get_legend_handles_labels()
            legend_below(ax, handles, labels, ncol=3)
    return fig


def figure_3d(
    positions: Array,
    times: Array,
    fan: Sequence[Array],
    fan_labels: Sequence[str],
    *,
    title: str,
    highlight: int | None = None,
    fan_colors: Sequence[object] | None = None,
    fan_styles: Sequence[object] | None = None,
) -> Figure:
    """A 3D view of bending out of the vertical plane.

    Parameters
    ----------
    positions : ndarray, shape (n_snap, n_s, 3)
        Time-lapse centre lines [m] of one case, base frame.
    times : ndarray, shape (n_snap,)
        Their times [s].
    fan : sequence of ndarray, each (n_s, 3)
        Shapes at maximum curvature of the cases of the bending-plane study [m].
    fan_labels : sequence of str
        Their labels.
    title : str
        Title of panel (a).
    highlight : int, optional
        Index in ``fan`` of the time-lapse case.
    fan_colors, fan_styles : sequence, optional
        Colours and line styles of the fan.
    """
    matplotlib, plt = matplotlib_agg()
    with style():
        fig = plt.figure(figsize=(PAGE, 3.9))
        cmap = sequential_cmap("plasma")
        ax1 = fig.add_subplot(1, 2, 1, projection="3d")
        ax2 = fig.add_subplot(1, 2, 2, projection="3d")
        # plot axes: (z, y, x) so that x (up, against gravity) is vertical
        for k, t in enumerate(times):
            frac = k / max(len(times) - 1, 1)
            p = positions[k]
            ax1.plot(p[:, 2], p[:, 1], np.full_like(p[:, 0], -0.25), color="0.8", lw=0.9)
            ax1.plot(
                p[:, 2],
                p[:, 1],
                p[:, 0],
                color=cmap(frac),
                lw=1.5,
                label=f"$t$ = {t:.2f} s" if k in (0, len(times) - 1) else None,
            )
        ax1.set_title(f"(a) {title}")
        colors = fan_colors or case_colors(len(fan))
        for i, (p, label) in enumerate(zip(fan, fan_labels, strict=True)):
            lw = 2.6 if i == highlight else 1.4
            ls = fan_styles[i] if fan_styles is not None else "-"
            ax2.plot(p[:, 2], p[:, 1], np.full_like(p[:, 0], -0.25), color="0.8", lw=0.9)
            ax2.plot(p[:, 2], p[:, 1], p[:, 0], color=colors[i], lw=lw, ls=ls, label=label)
        ax2.set_title("(b) all bending planes at maximum curvature")
        for ax in (ax1, ax2):
            ax.plot([0], [0], [0], "k^", ms=5)
            ax.quiver(
                0.05, -0.25, 0.25, 0.0, 0.0, -0.12, color="0.3", lw=1.0, arrow_length_ratio=0.3
            )
            ax.text(0.05, -0.25, 0.27, "$g$", color="0.3")
            ax.set_xlabel("$z$ [m]", labelpad=-4)
            ax.set_ylabel("$y$ [m]", labelpad=-4)
            ax.set_zlabel("$x$ (up) [m]", labelpad=-4)
            ax.set_xlim(0.0, 0.5)
            ax.set_ylim(-0.25, 0.25)
            ax.set_zlim(-0.25, 0.25)
            ax.set_box_aspect((1.0, 1.0, 1.0))
            ax.view_init(elev=22, azim=-58)
            ax.tick_params(pad=-2)
            for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
                axis.set_major_locator(matplotlib.ticker.MaxNLocator(3))
        for ax, ncol in ((ax1, 2), (ax2, 4)):
            handles, labels = ax.get_legend_handles_labels()
            ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=ncol)
    return fig


def figure_closed_loop(
    loops: Sequence[ClosedLoop],
    labels: Sequence[str],
    prescribed_shapes: Sequence[Array],
    *,
    colors: Sequence[object] | None = None,
) -> Figure:
    """Closing the loop: prescribed motion vs the forward model driven by its actuation.

    Top row: (a) tip paths in the x-z plane with both centre lines at the largest
    deformation, (b-d) base ``f_x``, ``f_z``, ``m_y`` over time; bottom row: (e) tip
    distance forward - prescribed [mm], (f-h) the differences of the base loading.
    Prescribed: wide, light, solid; forward: thin, dashed, same colour.

    Parameters
    ----------
    loops : sequence of ClosedLoop
        :func:`tailload.results.closed_loop.close_loop` results, one per mode.
    labels : sequence of str
        One legend label per loop (the mode's name).
    prescribed_shapes : sequence of ndarray, each (n_s, 3)
        Prescribed centre line [m] of each loop at its largest tip height, base frame.
    colors : sequence, optional
        One colour per loop.
    """
    _, plt = matplotlib_agg()
    colors = colors if colors is not None else case_colors(len(loops), ordered=False)
    pres_kw: dict[str, Any] = {"lw": 3.0, "alpha": 0.35, "solid_capstyle": "butt"}
    fw_kw: dict[str, Any] = {"lw": 1.0, "ls": "--"}
    with style():
        fig, axes = plt.subplots(2, 4, figsize=(PAGE, 4.6))
        ax = axes[0, 0]
        for loop, shape, c in zip(loops, prescribed_shapes, colors, strict=True):
            fw = loop.forward
            peak = int(np.argmax(loop.prescribed_tip[:, 0]))
            ax.plot(shape[:, 2], shape[:, 0], color=c, **pres_kw)
            ax.plot(fw.position[peak, :, 2], fw.position[peak, :, 0], color=c, **fw_kw)
            ax.plot(loop.prescribed_tip[:, 2], loop.prescribed_tip[:, 0], color=c, **pres_kw)
            ax.plot(fw.tip_position[:, 2], fw.tip_position[:, 0], color=c, lw=0.8)
        ax.plot([0.0], [0.0], "k^", ms=6, zorder=5)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("$z$ [m]")
        ax.set_ylabel("$x$ (up) [m]")
        ax.set_title("(a) tip paths, shapes")
        panels = (
            ("force", 0, "$f_x$ [N]", "$f_x$", "$\\Delta f_x$ [N]"),
            ("force", 2, "$f_z$ [N]", "$f_z$", "$\\Delta f_z$ [N]"),
            ("moment", 1, "$m_y$ [N m]", "$m_y$", "$\\Delta m_y$ [N m]"),
        )
        for j, (field_name, index, ylabel, name, dlabel) in enumerate(panels, start=1):
            top, bottom = axes[0, j], axes[1, j]
            for loop, label, c in zip(loops, labels, colors, strict=True):
                pres = getattr(loop, f"prescribed_base_{field_name}")[:, index]
                forw = getattr(loop.forward, f"base_{field_name}")[:, index]
                top.plot(loop.time, pres, color=c, **pres_kw, label=f"{label} prescribed")
                top.plot(loop.time, forw, color=c, **fw_kw, label=f"{label} forward")
                bottom.plot(loop.time, forw - pres, color=c, lw=0.9)
            top.set_title(f"({chr(97 + j)}) base {name}")
            bottom.set_title(f"({chr(101 + j)}) {dlabel.split(' [')[0]}")
            top.set_ylabel(ylabel)
            bottom.set_ylabel(dlabel)
            for a in (top, bottom):
                a.set_xlabel("time $t$ [s]")
                a.margins(x=0)
            bottom.axhline(0.0, color="0.5", lw=0.6)
        ax = axes[1, 0]
        for loop, c in zip(loops, colors, strict=True):
            d = np.linalg.norm(loop.forward.tip_position - loop.prescribed_tip, axis=1)
            ax.plot(loop.time, 1e3 * d, color=c, lw=0.9)
        ax.set_xlabel("time $t$ [s]")
        ax.set_ylabel("tip distance [mm]")
        ax.set_title("(e) tip distance")
        ax.margins(x=0)
        ax.set_ylim(bottom=0.0)
        _legend_of(fig, axes[0, 1], ncol=2 * len(loops))
    return fig


# -- tidy tables (CSV column names carry their units) ------------------------------------
#: Units of the loading columns of every figure CSV.
LOADING_UNITS = {"fx": "N", "fy": "N", "fz": "N", "mx": "N m", "my": "N m", "mz": "N m"}
_PARTS: tuple[Part, ...] = ("total", "gravity", "inertia")


def _loading_columns() -> list[str]:
    return [f"{k} [{u}]" for k, u in LOADING_UNITS.items()]


def loading_frame(runs: Sequence[CaseRun], study: str) -> pandas.DataFrame:
    """Tidy base-wrench table: one row per sample, case and part.

    Columns ``study, case, part, t [s], t_normalised [-], fx [N], fy [N], fz [N],
    mx [N m], my [N m], mz [N m]`` (base frame, the wrench the tail exerts on the
    robot; ``part`` is total, gravity or inertia).
    """
    import pandas as pd

    frames = []
    for run in runs:
        for part in _PARTS:
            w = run.part(part)
            data = np.column_stack([w.force, w.moment]) + 0.0
            df = pd.DataFrame(data, columns=_loading_columns())
            df.insert(0, "t_normalised [-]", run.time / run.duration)
            df.insert(0, "t [s]", run.time)
            df.insert(0, "part", part)
            df.insert(0, "case", run.name)
            df.insert(0, "study", study)
            frames.append(df)
    return pd.concat(frames, ignore_index=True)


def shape_frame(rows: Sequence[tuple[str, str, float, np.ndarray, np.ndarray]]) -> pandas.DataFrame:
    """Tidy shape table from ``(study, case, t, s (n_s,), positions (n_s, 3))`` rows.

    Columns ``study, case, t [s], s [m], x [m], y [m], z [m]`` (base frame).
    """
    import pandas as pd

    frames = []
    for study, case, t, s, pos in rows:
        df = pd.DataFrame(
            {
                "s [m]": s,
                "x [m]": pos[:, 0] + 0.0,
                "y [m]": pos[:, 1] + 0.0,
                "z [m]": pos[:, 2] + 0.0,
            }
        )
        df.insert(0, "t [s]", t)
        df.insert(0, "case", case)
        df.insert(0, "study", study)
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


_LOOP_KINDS = ("prescribed", "forward")


def closed_loop_frame(loops: Mapping[str, ClosedLoop]) -> pandas.DataFrame:
    """Tidy closed-loop table: one row per time step, mode and kind.

    Columns ``case`` (mode), ``kind`` (``prescribed`` or ``forward``), ``t [s]``,
    ``tip_x [m], tip_y [m], tip_z [m]`` (tip position), ``fx [N]`` ... ``mz [N m]``
    (the wrench the tail exerts on the robot), all in the base frame.
    """
    import pandas as pd

    frames = []
    for mode, loop in loops.items():
        fw = loop.forward
        series = {
            "prescribed": (
                loop.prescribed_tip,
                loop.prescribed_base_force,
                loop.prescribed_base_moment,
            ),
            "forward": (fw.tip_position, fw.base_force, fw.base_moment),
        }
        for kind in _LOOP_KINDS:
            tip, force, moment = series[kind]
            df = pd.DataFrame(
                np.column_stack([tip, force, moment]) + 0.0,
                columns=["tip_x [m]", "tip_y [m]", "tip_z [m]", *_loading_columns()],
            )
            df.insert(0, "t [s]", loop.time)
            df.insert(0, "kind", kind)
            df.insert(0, "case", mode)
            frames.append(df)
    return pd.concat(frames, ignore_index=True)


def _peak_rows(run: StudyRun) -> list[tuple[str, str, float, np.ndarray, np.ndarray]]:
    return [(run.name, r.name, r.peak_time, r.peak_s, r.peak_shape) for r in run.runs]


def _lapse_rows(run: CaseRun, ts: Array, s: Array, pos: Array, study: str) -> pandas.DataFrame:
    return shape_frame([(study, run.name, float(t), s, pos[k]) for k, t in enumerate(ts)])


def _concat(*frames: pandas.DataFrame) -> pandas.DataFrame:
    import pandas as pd

    return pd.concat(frames, ignore_index=True)


def _even_progress_times(span: float, count: int) -> Array:
    """Times [s] in ``[0, span]`` at which a rest-to-rest quintic has covered equal steps of its path."""
    from tailload.model.trajectory import quintic_blend

    tau = np.linspace(0.0, 1.0, 4001)
    h = quintic_blend(tau)[0]
    return span * np.interp(np.linspace(0.0, 1.0, count), h, tau)


def _time_lapse_data(run: CaseRun, times: Array) -> tuple[Array, Array, Array]:
    from tailload.model.kinematics import compute_kinematics

    case = run.study.case
    s, pos = tail_shape(case, times, 101)
    joints = compute_kinematics(case.tail, case.trajectory, times, case.tail.joints).position
    return s, pos, joints


# -- the registry --------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class FigureData:
    """What the figures are drawn from (pickles: sent to worker processes).

    Attributes
    ----------
    runs : dict of str to StudyRun
        Computed studies, by name (those a figure needs, or all).
    loops : dict of str to ClosedLoop
        Closed-loop runs by mode (the closed-loop figure only).
    """

    runs: dict[str, StudyRun] = field(default_factory=dict)
    loops: dict[str, ClosedLoop] = field(default_factory=dict)


@dataclass(frozen=True, slots=True, kw_only=True)
class Drawn:
    """A drawn figure and its data.

    Attributes
    ----------
    figure : Figure
        The matplotlib figure.
    tables : dict of str to DataFrame
        CSV file name -> tidy table.
    caption : str, optional
        Replaces the registered caption when it quotes computed numbers.
    """

    figure: Figure
    tables: dict[str, pandas.DataFrame]
    caption: str | None = None


DrawFunction = Callable[[FigureData], Drawn]


@dataclass(frozen=True, slots=True, kw_only=True)
class FigureSpec:
    """A registered figure.

    Attributes
    ----------
    stem, paper, title, caption, note : str
        As :class:`tailload.paper.report.FigureEntry`.
    csv : tuple of str
        The CSV files it writes.
    studies : tuple of str
        The studies it is drawn from.
    loops : bool
        Whether it needs the closed-loop runs.
    draw : callable
        ``draw(data) -> Drawn``.
    """

    stem: str
    paper: str
    title: str
    caption: str
    csv: tuple[str, ...]
    studies: tuple[str, ...]
    loops: bool
    note: str
    draw: DrawFunction

    def entry(self, caption: str | None = None, formats: Sequence[str] = ("png",)) -> FigureEntry:
        """The report's entry for this figure."""
        return FigureEntry(
            stem=self.stem,
            paper=self.paper,
            title=self.title,
            caption=caption or self.caption,
            csv=self.csv,
            note=self.note,
            formats=tuple(formats),
        )


#: Every figure of the reproduction, by stem, in the order of the report.
FIGURES: dict[str, FigureSpec] = {}


def paper_figure(
    *,
    stem: str,
    paper: str,
    title: str,
    caption: str,
    csv: Sequence[str],
    studies: Sequence[str] = (),
    loops: bool = False,
    note: str = "",
) -> Callable[[DrawFunction], DrawFunction]:
    """Register a figure's drawing function in :data:`FIGURES`.

    Raises
    ------
    ValueError
        If ``stem`` is already registered.
    """
    if stem in FIGURES:
        raise ValueError(f"figure stem: {stem!r} is registered twice")

    def register(draw: DrawFunction) -> DrawFunction:
        FIGURES[stem] = FigureSpec(
            stem=stem,
            paper=paper,
            title=title,
            caption=caption,
            csv=tuple(csv),
            studies=tuple(studies),
            loops=loops,
            note=note,
            draw=draw,
        )
        return draw

    return register


def _csv_column(values: Any) -> list[str]:
    """One column as CSV text: floats as ``%.10g`` (empty for NaN), anything else as ``str``."""
    arr = np.asarray(values)
    if arr.dtype.kind == "f":
        return ["" if v != v else f"{v:.10g}" for v in arr.tolist()]
    return [str(v) for v in arr.tolist()]


def _write_csv(frame: pandas.DataFrame, path: Path) -> Path:
    """Write a table as CSV, atomically: the text of ``frame.to_csv(index=False,
    float_format="%.10g")``, formatted column by column (several times faster)."""
    import csv

    from tailload.results.files import atomic_path

    columns = [_csv_column(frame[name].to_numpy()) for name in frame.columns]
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            writer = csv.writer(fh, lineterminator="\n")
            writer.writerow([str(c) for c in frame.columns])
            writer.writerows(zip(*columns, strict=True))
        readable(tmp)
    return path


def render_figure(
    stem: str, data: FigureData, out_dir: str | Path, formats: Sequence[str]
) -> tuple[FigureEntry, list[Path]]:
    """Draw one registered figure, write its images and CSVs (atomically).

    Parameters
    ----------
    stem : str
        A key of :data:`FIGURES`.
    data : FigureData
        The studies (and closed loops) it needs.
    out_dir : str or Path
        Output directory.
    formats : sequence of str
        Image formats (:data:`tailload.plotting.style.FORMATS`).

    Returns
    -------
    entry : FigureEntry
        The report's entry (caption with the computed numbers).
    files : list of Path
        The files written.
    """
    spec = FIGURES[stem]
    out = Path(out_dir)
    drawn = spec.draw(data)
    files = save_figure(drawn.figure, out / stem, formats)
    files += [_write_csv(frame, out / name) for name, frame in drawn.tables.items()]
    return spec.entry(drawn.caption, formats), files


def _pct(value: float) -> str:
    return f"{value:.2f} %"


# -- the figures, in the order of the paper ----------------------------------------------------
@paper_figure(
    stem="fig05_mode_shapes",
    paper="Fig. 5",
    title="Mode shapes at maximum deformation",
    caption="Centre lines of S1 (one segment, beta = pi/2L) and M1-M4 (two segments, Table 2) at "
    "t = 2.5 s, in the vertical x-z plane (x up, gravity along -x); dotted: the straight tail. "
    "Circles and diamonds mark the joint between the segments, squares the tip. M1 and M3 share "
    "segment 1 (pi/4L1), as do M2 and M4 (pi/2L1): M3 and M4 are drawn thin and dashed over the "
    "wide M1 and M2, so both stay visible where they coincide.",
    csv=("fig05_mode_shapes.csv",),
    studies=("modes",),
)
def _fig05(data: FigureData) -> Drawn:
    modes = data.runs["modes"]
    return Drawn(
        figure=figure_mode_shapes(modes),
        tables={"fig05_mode_shapes.csv": shape_frame(_peak_rows(modes))},
    )


@paper_figure(
    stem="fig06_m4_time_lapse",
    paper="Fig. 6",
    title="Time-lapse of mode M4",
    caption="M4 (beta_1 = pi/2L_1, beta_2 = -pi/4L_2) from straight (t = 0) to its largest "
    "deformation (t = 2.5 s) in nine snapshots at equal steps of the path; the inset shows the "
    "segment curvatures beta_1, beta_2 over the whole 5 s motion (rest-to-rest quintics, out and "
    "back).",
    csv=("fig06_m4_time_lapse.csv", "fig06_m4_curvature.csv"),
    studies=("modes",),
)
def _fig06(data: FigureData) -> Drawn:
    import pandas as pd

    m4 = next(r for r in data.runs["modes"].runs if r.name == "M4")
    lapse_t = _even_progress_times(m4.peak_time, 9)
    s, pos, joints = _time_lapse_data(m4, lapse_t)
    c = m4.curvature
    curvature = pd.DataFrame(
        {
            "study": "modes",
            "case": m4.name,
            "t [s]": m4.time,
            "beta_1 [1/m]": c[:, 0, 0],
            "gamma_1 [1/m]": c[:, 0, 1] + 0.0,
            "beta_2 [1/m]": c[:, 1, 0],
            "gamma_2 [1/m]": c[:, 1, 1] + 0.0,
        }
    )
    return Drawn(
        figure=figure_time_lapse(s, pos, lapse_t, joints, m4.time, m4.curvature),
        tables={
            "fig06_m4_time_lapse.csv": _lapse_rows(m4, lapse_t, s, pos, "modes"),
            "fig06_m4_curvature.csv": curvature,
        },
    )


@paper_figure(
    stem="fig07_mode_loading",
    paper="Fig. 7",
    title="Base loading of the five mode shapes",
    caption="Total force x- and z-components and moment y-component the tail exerts on the robot "
    "for S1 and M1-M4 (2.5 s out, 2.5 s back). The other three components are zero for motion in "
    "the vertical plane. Whatever the curvatures and their signs, the profiles have similar shapes: "
    "segment 1 sets the shape, segment 2 mostly its size.",
    csv=("fig07_mode_loading.csv",),
    studies=("modes",),
)
def _fig07(data: FigureData) -> Drawn:
    modes = data.runs["modes"]
    colors = case_colors(len(_MODE_INDEX), ordered=False)
    return Drawn(
        figure=figure_loading(
            modes,
            ("fx", "fz", "my"),
            colors=[colors[_MODE_INDEX.get(r.name, 0)] for r in modes.runs],
        ),
        tables={"fig07_mode_loading.csv": loading_frame(modes.runs, modes.name)},
    )


@paper_figure(
    stem="fig08_gravity_inertia",
    paper="Fig. 8",
    title="Gravitational and inertial loading for 3-7 s",
    caption="S1 over total durations T of 3, 4, 5, 6 and 7 s (two equal spans), against normalised "
    "time: the gravitational part (a-c, Eq. 4) is the same for every duration (the lines lie on top "
    "of each other, drawn wide to thin), the inertial part (d-f, Eq. 5) grows as 1/T^2.",
    csv=("fig08_gravity_inertia.csv",),
    studies=("speed",),
)
def _fig08(data: FigureData) -> Drawn:
    speed = data.runs["speed"]
    return Drawn(
        figure=figure_gravity_inertia(speed),
        tables={"fig08_gravity_inertia.csv": loading_frame(speed.runs, speed.name)},
    )


@paper_figure(
    stem="fig09_bending_angle",
    paper="Fig. 9",
    title="Gravitational moment for bending angles pi/6 to pi",
    caption="One segment (L = 0.5 m) bent to theta = beta L from pi/6 to pi and back; gravitational "
    "moment y-component (all other gravitational components are constant). The larger the bend, "
    "the smaller |m_y| at the largest bend, and no bend exceeds the straight tail's |m_y| "
    "(conclusion (a)).",
    csv=("fig09_bending_angle.csv",),
    studies=("bending-angle",),
)
def _fig09(data: FigureData) -> Drawn:
    angle = data.runs["bending-angle"]
    return Drawn(
        figure=figure_loading(
            angle, ("my",), part="gravity", width=COLUMN, height=3.0, legend_columns=3
        ),
        tables={"fig09_bending_angle.csv": loading_frame(angle.runs, angle.name)},
    )


def _plane_groups(plane: StudyRun) -> tuple[list[object], list[object]]:
    """Fig. 10 colours and styles: phi and pi - phi share a colour; solid phi <= pi/2, dashed beyond."""
    groups = [min(k, len(plane.runs) - 1 - k) for k in range(len(plane.runs))]
    palette = case_colors(max(groups) + 1)
    colors: list[object] = [palette[g] for g in groups]
    styles: list[object] = [
        "-" if r.study.value <= math.pi / 2 + 1e-9 else (0, (3.2, 1.6)) for r in plane.runs
    ]
    return colors, styles


@paper_figure(
    stem="fig10_bending_plane",
    paper="Fig. 10",
    title="All six components for bending planes 0 to pi",
    caption="One segment bent to k = pi/2L in the plane phi = 0 (up) ... pi/2 (sideways) ... pi "
    "(down), total loading. Each mirror pair phi, pi - phi has one colour: solid phi <= pi/2, dashed "
    "phi > pi/2 (the mirror image about the y-z plane). f_z is the same for every phi; m_z is the "
    "same for phi and pi - phi, positive for 0 < phi < pi and the larger the more the bend leaves "
    "the vertical plane.",
    csv=("fig10_bending_plane.csv",),
    studies=("bending-plane",),
)
def _fig10(data: FigureData) -> Drawn:
    plane = data.runs["bending-plane"]
    colors, styles = _plane_groups(plane)
    return Drawn(
        figure=figure_loading(
            plane,
            ("fx", "fy", "fz", "mx", "my", "mz"),
            ncols=3,
            colors=colors,
            styles=styles,
        ),
        tables={"fig10_bending_plane.csv": loading_frame(plane.runs, plane.name)},
    )


@paper_figure(
    stem="fig11_length_shapes",
    paper="Fig. 11",
    title="Shapes at maximum curvature, length studies",
    caption="(a) One segment of L = 0.3-0.7 m bent to pi/2L (quarter circles); (b) two segments with "
    "L1 = 0.15-0.35 m, L2 = 0.5 m - L1, bent to pi/4L1 and pi/2L2, at t = 2.5 s. In (b) a shorter "
    "L1 carries the tip further for the same segment-1 bending angle (conclusion (b)).",
    csv=("fig11_length_shapes.csv",),
    studies=("length", "segment-length"),
)
def _fig11(data: FigureData) -> Drawn:
    length, seglen = data.runs["length"], data.runs["segment-length"]
    return Drawn(
        figure=figure_pair_shapes(
            length, seglen, titles=("one segment, $L$ varies", "two segments, $L_1$ varies")
        ),
        tables={"fig11_length_shapes.csv": shape_frame(_peak_rows(length) + _peak_rows(seglen))},
    )


@paper_figure(
    stem="fig12_length_moment",
    paper="Fig. 12",
    title="Gravitational moment, length studies",
    caption="Gravitational moment y-component: (a) one segment of 2.25 kg, L = 0.3-0.7 m; (b) two "
    "segments, L1 = 0.15-0.35 m, total 2.25 kg at uniform density.",
    csv=("fig12_length_moment.csv",),
    studies=("length", "segment-length"),
)
def _fig12(data: FigureData) -> Drawn:
    from tailload.paper.claims import moment_range

    length, seglen = data.runs["length"], data.runs["segment-length"]
    pct = [moment_range(r)[1] for r in length.runs]
    last = len(length.runs) - 1
    b_pct = [moment_range(r)[1] for r in seglen.runs]
    caption = (
        "Gravitational moment y-component: (a) one segment of 2.25 kg, L = 0.3-0.7 m: the moment "
        "grows linearly with L and its range (arrow) is "
        f"{_pct(min(pct))} of the straight value for every L (1 - 8/pi^2); (b) two segments, "
        "L1 = 0.15-0.35 m, total 2.25 kg at uniform density: the shorter L1, the larger the range "
        f"({_pct(b_pct[0])} for L1 = 0.15 m down to {_pct(b_pct[-1])} for 0.35 m)."
    )
    return Drawn(
        figure=figure_pair_loading(
            length,
            seglen,
            titles=("one segment, $L$ varies", "two segments, $L_1$ varies"),
            ranges=(((last, f"{pct[last]:.2f} % for every $L$", "start"),), ()),
        ),
        tables={
            "fig12_length_moment.csv": _concat(
                loading_frame(length.runs, length.name), loading_frame(seglen.runs, seglen.name)
            )
        },
        caption=caption,
    )


@paper_figure(
    stem="fig13_mass_moment",
    paper="Fig. 13",
    title="Gravitational moment, mass-distribution studies",
    caption="Gravitational moment y-component: (a) one segment with linear density Base%-to-Tip%; "
    "(b) two segments with 30-70 % of the mass in segment 1 (M1-type motion, density blended over "
    "+-0.01 m at the joint).",
    csv=("fig13_mass_moment.csv",),
    studies=("density", "mass-split"),
)
def _fig13(data: FigureData) -> Drawn:
    from tailload.paper.claims import moment_range

    density, split = data.runs["density"], data.runs["mass-split"]
    pct = [moment_range(r)[1] for r in split.runs]
    last = len(split.runs) - 1
    caption = (
        "Gravitational moment y-component: (a) one segment with linear density Base%-to-Tip%: the "
        "more mass toward the tip, the larger the moment range; (b) two segments with 30-70 % of the "
        "mass in segment 1 (M1-type motion, density blended over +-0.01 m at the joint): the range "
        f"(arrows) is {_pct(pct[0])} of the straight value for 30%-70% and {_pct(pct[last])} for "
        "70%-30% (values the paper withholds)."
    )
    return Drawn(
        figure=figure_pair_loading(
            density,
            split,
            titles=("one segment, Base%-to-Tip% density", "two segments, mass share seg. 1-seg. 2"),
            ranges=((), ((0, f"{pct[0]:.2f} %", "mid"), (last, f"{pct[last]:.2f} %", "end"))),
        ),
        tables={
            "fig13_mass_moment.csv": _concat(
                loading_frame(density.runs, density.name), loading_frame(split.runs, split.name)
            )
        },
        caption=caption,
    )


@paper_figure(
    stem="fig_3d_bending_plane",
    paper="Extra (Fig. 10 cases)",
    title="3D view of bending out of the vertical plane",
    caption="(a) The phi = pi/3 case of the bending-plane study from straight to k = pi/2L in seven "
    "snapshots; (b) all seven bending planes at maximum curvature (colours and line styles as in "
    "Fig. 10). Vertical axis: x (up, against gravity); grey: shadows on the floor.",
    csv=("fig_3d_bending_plane.csv",),
    studies=("bending-plane",),
)
def _fig3d(data: FigureData) -> Drawn:
    plane = data.runs["bending-plane"]
    p3 = 2  # phi = pi/3
    case = plane.runs[p3]
    times = _even_progress_times(case.peak_time, 7)
    s, pos, _ = _time_lapse_data(case, times)
    colors, styles = _plane_groups(plane)
    return Drawn(
        figure=figure_3d(
            pos,
            times,
            [r.peak_shape for r in plane.runs],
            [r.label for r in plane.runs],
            highlight=p3,
            title="$\\phi = \\pi/3$, $k$ from 0 to $\\pi/2L$",
            fan_colors=colors,
            fan_styles=styles,
        ),
        tables={
            "fig_3d_bending_plane.csv": _concat(
                _lapse_rows(case, times, s, pos, plane.name), shape_frame(_peak_rows(plane))
            )
        },
    )


# -- closing the loop ----------------------------------------------------------------------
def _cable_handovers(loop: ClosedLoop) -> Array:
    """Times [s] at which the most-tensioned cable of a cable-driven segment changes."""
    req = loop.required
    names = req.actuators.names
    times: list[float] = []
    for seg in sorted({n.split("_")[0] for n in names if "cable" in n}):
        cols = [i for i, n in enumerate(names) if n.startswith(f"{seg}_") and "cable" in n]
        tension = req.force[:, cols]
        lead = np.argmax(tension, axis=1)
        loaded = np.max(tension, axis=1) > 0.0
        change = np.nonzero((lead[1:] != lead[:-1]) & loaded[1:] & loaded[:-1])[0] + 1
        times += [float(t) for t in req.time[change]]
    return np.array(sorted(times))


def _prescribed_peak_shape(loop: ClosedLoop, points: int = 101) -> Array:
    """Prescribed centre line [m], (points, 3), at the sample of the highest prescribed tip."""
    peak = int(np.argmax(loop.prescribed_tip[:, 0]))
    _, pos = tail_shape(loop.actuated.case, [float(loop.time[peak])], points)
    return np.asarray(pos[0])


def _loop_note() -> str:
    from tailload.paper.claims import PAPER_INERTIA_REMARK

    return PAPER_INERTIA_REMARK


@paper_figure(
    stem=LOOP_STEM,
    paper="Closing the loop",
    title="required actuation fed to the forward Cosserat model",
    caption="The required actuation of paper modes fed open loop to the forward Cosserat model.",
    csv=(f"{LOOP_STEM}.csv",),
    loops=True,
    note=_loop_note(),
)
def _fig_loop(data: FigureData) -> Drawn:
    from tailload.paper.claims import LOOP_TOLERANCE

    loops = data.loops
    modes = list(loops)
    first = next(iter(loops.values()))
    mat, sim = first.actuated.material, first.actuated.simulation
    colors = case_colors(len(_MODE_INDEX), ordered=False)
    names = " and ".join(modes)
    sag = float(np.linalg.norm(first.forward.tip_position[0] - first.prescribed_tip[0]))
    switches = {m: _cable_handovers(loop) for m, loop in loops.items()}
    handover = "; ".join(
        f"{m} at t = {', '.join(f'{t:.2f}' for t in ts)} s" for m, ts in switches.items() if ts.size
    )
    if handover:
        handover = (
            f" Spikes where the cable that carries a segment's load changes ({handover}): one cable "
            "goes slack and another takes up as that segment's required moment changes direction."
        )
    caption = (
        f"Modes {names} (Table 2, {LOOP_SPAN:g} s out and {LOOP_SPAN:g} s back): the servo "
        "displacements that the prescribed shape needs (tailload actuation: rods on segment 1, cables on "
        f"segment 2, a {mat.core_radius * 1e3:g} mm steel core of E = {mat.youngs_modulus / 1e9:g} GPa, "
        "the paper gives none) are fed open loop to the forward Cosserat rod (Rucker & Webster tendons, "
        f"implicit dynamics of Till et al.; {sim.nodes} nodes, {sim.time_step * 1e3:g} ms steps, from static "
        "rest). Wide light lines: the prescribed motion and its base loading (paper Eqs. 2-5); thin lines "
        "(dashed, solid for the forward tip paths): the forward model. (a) tip paths and both centre lines "
        "at the highest tip, (b-d) base f_x, f_z, m_y, (e-h) forward minus prescribed. The forward tail "
        "bends slightly less (the actuators' moment cannot fit the varying gravity moment along each "
        f"segment; the straight tail's tip sags {1e3 * sag:.1f} mm at rest) and rings a little where the "
        f"quintic's jerk jumps (the start and the turn at {LOOP_SPAN:g} s).{handover} Criterion (ours; the "
        f"paper states none): each RMS difference below {100 * LOOP_TOLERANCE:g} % of the swing of the "
        "prescribed series."
    )
    shapes = [_prescribed_peak_shape(loop) for loop in loops.values()]
    return Drawn(
        figure=figure_closed_loop(
            list(loops.values()),
            modes,
            shapes,
            colors=[colors[_MODE_INDEX.get(m, 0)] for m in modes],
        ),
        tables={f"{LOOP_STEM}.csv": closed_loop_frame(loops)},
        caption=caption,
    )

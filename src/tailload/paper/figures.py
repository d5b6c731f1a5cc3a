"""Figures of the paper's studies, drawn from computed data (never computing loads).

Every function takes arrays or computed study runs (:mod:`tailload.paper.studies`) and
returns a matplotlib ``Figure``; :func:`save_figure` writes it atomically as PNG
and SVG. Matplotlib is imported lazily, with the non-interactive Agg backend, so
that importing :mod:`tailload` never needs it. One style (:func:`style`) for every
figure: SI units on every axis, the paper's symbols, a legend naming the cases.

Conventions (``docs/conventions.md``): base frame B with x up (gravity along -x) and the
straight tail along +z; shapes in the x-z plane are drawn with z to the right and
x up, the way the paper draws them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from tailload.plotting.style import COMPONENTS, _mpl, case_colors, style

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from tailload.paper.studies import CaseRun, StudyRun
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


def _value(run: CaseRun, part: str, key: str) -> Array:
    field, index, _ = COMPONENTS[key]
    return np.asarray(getattr(run.part(part), field)[:, index])  # type: ignore[arg-type]


def plot_component(
    ax: Axes,
    runs: Sequence[CaseRun],
    key: str,
    *,
    part: str = "total",
    normalise: bool = False,
    colors: Sequence[object] | None = None,
    styles: Sequence[str] | None = None,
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
        Base, joint and tip positions [m] to mark.
    colors : sequence, optional
        One colour per shape.
    straight : float, optional
        Draw the straight tail of this length [m] as a grey reference.
    """
    colors = colors if colors is not None else case_colors(len(shapes), ordered=False)
    if straight is not None:
        ax.plot([0.0, straight], [0.0, 0.0], color="0.6", ls="--", lw=1.0, label="straight")
    for i, (shape, label) in enumerate(zip(shapes, labels, strict=True)):
        ax.plot(shape[:, 2], shape[:, 0], color=colors[i], label=label, lw=2.0)
        if joints is not None:
            jp = joints[i]
            ax.plot(jp[1:-1, 2], jp[1:-1, 0], "o", color=colors[i], ms=4, mec="white", mew=0.6)
            ax.plot(jp[-1:, 2], jp[-1:, 0], "s", color=colors[i], ms=3.5)
    ax.plot([0.0], [0.0], "k^", ms=7, zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("$z$ [m]")
    ax.set_ylabel("$x$ (up) [m]")


# -- the paper's figures -------------------------------------------------------------
def _legend_outside(fig: Figure, ax: Axes, ncol: int) -> None:
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=ncol)


def figure_mode_shapes(run: StudyRun) -> Figure:
    """Fig. 5: shapes of S1 and M1-M4 at their largest deformation (x-z plane)."""
    _, plt = _mpl()
    with style():
        fig, ax = plt.subplots(figsize=(6.0, 3.6))
        shapes = [r.peak_shape for r in run.runs]
        plot_shapes(
            ax,
            shapes,
            [r.label for r in run.runs],
            joints=[r.peak_joints for r in run.runs],
            straight=float(run.runs[0].joints[-1]),
        )
        ax.set_title(
            "Mode shapes at maximum deformation ($t$ = 2.5 s); circles: joint, squares: tip"
        )
        ax.legend(loc="upper right", ncol=2)
    return fig


def figure_time_lapse(
    s: Array,
    positions: Array,
    times: Array,
    joint_positions: Array,
    curve_time: Array,
    curvature: Array,
    *,
    title: str,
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
    title : str
        Figure title.
    """
    matplotlib, plt = _mpl()
    with style():
        fig, ax = plt.subplots(figsize=(5.6, 5.2))
        cmap = matplotlib.colormaps["plasma"]
        norm = matplotlib.colors.Normalize(vmin=float(times[0]), vmax=float(times[-1]))
        for k, t in enumerate(times):
            c = cmap(0.85 * norm(t))
            ax.plot(positions[k, :, 2], positions[k, :, 0], color=c, lw=1.8)
            ax.plot(joint_positions[k, 1:-1, 2], joint_positions[k, 1:-1, 0], "o", color=c, ms=3.5)
        ax.plot([0.0], [0.0], "k^", ms=7, zorder=5)
        sm = matplotlib.cm.ScalarMappable(
            norm=matplotlib.colors.Normalize(
                float(times[0]), float(times[0]) + (times[-1] - times[0]) / 0.85
            ),
            cmap=cmap,
        )
        cb = fig.colorbar(sm, ax=ax, shrink=0.8, pad=0.02)
        cb.set_label("snapshot time $t$ [s]")
        cb.ax.set_ylim(float(times[0]), float(times[-1]))
        ax.set_xlabel("$z$ [m]")
        ax.set_ylabel("$x$ (up) [m]")
        ax.set_title(title)
        # room for the inset below the straight tail: the tail sweeps up from the base
        z_hi = float(np.max(positions[..., 2]))
        x_lo, x_hi = float(np.min(positions[..., 0])), float(np.max(positions[..., 0]))
        height = x_hi - x_lo
        ax.set_xlim(-0.03, z_hi + 0.03)
        ax.set_ylim(x_lo - 0.75 * height, x_hi + 0.03)
        ax.set_aspect("equal", adjustable="box")
        inset = ax.inset_axes((0.40, 0.09, 0.56, 0.27))
        n_seg = curvature.shape[1]
        for i in range(n_seg):
            inset.plot(curve_time, curvature[:, i, 0], label=f"$\\beta_{i + 1}$", lw=1.3)
        inset.set_xlabel("$t$ [s]", fontsize=7, labelpad=1)
        inset.set_ylabel("$\\beta$ [1/m]", fontsize=7, labelpad=1)
        inset.tick_params(labelsize=6.5)
        inset.legend(fontsize=7, loc="lower right", ncol=n_seg)
        inset.margins(x=0)
        inset.grid(True, alpha=0.3)
        inset.set_title("segment curvatures, whole motion", fontsize=7, pad=2)
    return fig


def figure_loading(
    run: StudyRun,
    keys: Sequence[str],
    *,
    part: str = "total",
    title: str,
    ncols: int | None = None,
    ordered: bool = True,
    styles: Sequence[str] | None = None,
) -> Figure:
    """Base-wrench components of every case of a study against time (Figs. 7, 9, 10).

    Parameters
    ----------
    run : StudyRun
        The computed study; one line per case.
    keys : sequence of str
        Components to draw, one panel each, labelled (a), (b), ...
    part : {"total", "gravity", "inertia"}
        Which part of the loading.
    title : str
        Figure title.
    ncols : int, optional
        Panel columns (default: all in one row).
    ordered : bool
        Sequential colours (an ordered parameter) or categorical ones.
    styles : sequence of str, optional
        Line styles, one per case (e.g. dashed for cases that mirror others).
    """
    _, plt = _mpl()
    n = len(keys)
    ncols = ncols or n
    nrows = -(-n // ncols)
    with style():
        size = (6.4, 3.6) if n == 1 else (2.75 * ncols + 0.4, 2.45 * nrows + 0.7)
        fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False)
        colors = case_colors(len(run.runs), ordered=ordered)
        for j, key in enumerate(keys):
            ax = axes.flat[j]
            plot_component(ax, run.runs, key, part=part, colors=colors, styles=styles)
            ax.set_title(f"({chr(97 + j)}) {_PART_NAMES[part]} {_NAMES[key]}" if n > 1 else "")
        for ax in axes.flat[n:]:
            ax.set_visible(False)
        if n == 1:
            axes.flat[0].legend(loc="upper left", ncol=2)
        else:
            _legend_outside(fig, axes.flat[0], ncol=len(run.runs))
        fig.suptitle(title)
    return fig


def figure_gravity_inertia(run: StudyRun, keys: Sequence[str] = ("fx", "fz", "my")) -> Figure:
    """Fig. 8: gravitational (a-c) and inertial (d-f) parts against normalised time."""
    _, plt = _mpl()
    with style():
        fig, axes = plt.subplots(2, len(keys), figsize=(9.0, 5.4), squeeze=False)
        colors = case_colors(len(run.runs))
        for row, part in enumerate(("gravity", "inertia")):
            for j, key in enumerate(keys):
                ax = axes[row, j]
                # identical gravity curves: drawn wide-to-thin so that every one stays visible
                widths = list(np.linspace(6.0, 1.0, len(run.runs))) if part == "gravity" else None
                plot_component(
                    ax, run.runs, key, part=part, normalise=True, colors=colors, widths=widths
                )
                ax.set_title(f"({chr(97 + 3 * row + j)}) {_PART_NAMES[part]} {_NAMES[key]}")
        _legend_outside(fig, axes[0, 0], ncol=len(run.runs))
        fig.suptitle(
            "S1 over total durations $T$ of 3-7 s: gravity (a-c) is the same for every $T$"
        )
    return fig


def figure_pair_loading(
    first: StudyRun,
    second: StudyRun,
    *,
    key: str = "my",
    part: str = "gravity",
    titles: tuple[str, str],
    suptitle: str,
) -> Figure:
    """Figs. 12 and 13: one component of two related studies, side by side."""
    _, plt = _mpl()
    with style():
        fig, axes = plt.subplots(1, 2, figsize=(8.4, 4.0))
        for j, (ax, run, ttl) in enumerate(zip(axes, (first, second), titles, strict=True)):
            plot_component(ax, run.runs, key, part=part, colors=case_colors(len(run.runs)))
            ax.set_title(f"({chr(97 + j)}) {ttl}")
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=3, fontsize=7.5)
        fig.suptitle(suptitle)
    return fig


def figure_pair_shapes(
    first: StudyRun, second: StudyRun, *, titles: tuple[str, str], suptitle: str
) -> Figure:
    """Fig. 11: shapes at maximum curvature of two related studies, side by side."""
    _, plt = _mpl()
    with style():
        fig, axes = plt.subplots(1, 2, figsize=(8.4, 3.6))
        for j, (ax, run, ttl) in enumerate(zip(axes, (first, second), titles, strict=True)):
            plot_shapes(
                ax,
                [r.peak_shape for r in run.runs],
                [r.label for r in run.runs],
                joints=[r.peak_joints for r in run.runs],
                colors=case_colors(len(run.runs)),
            )
            ax.set_title(f"({chr(97 + j)}) {ttl}")
            ax.legend(loc="upper left", fontsize=7.5)
        fig.suptitle(suptitle)
    return fig


def figure_3d(
    positions: Array,
    times: Array,
    fan: Sequence[Array],
    fan_labels: Sequence[str],
    *,
    title: str,
    highlight: int | None = None,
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
        Figure title.
    highlight : int, optional
        Index in ``fan`` of the time-lapse case.
    """
    matplotlib, plt = _mpl()
    with style():
        fig = plt.figure(figsize=(8.4, 4.2))
        cmap = matplotlib.colormaps["plasma"]
        ax1 = fig.add_subplot(1, 2, 1, projection="3d")
        ax2 = fig.add_subplot(1, 2, 2, projection="3d")
        # plot axes: (z, y, x) so that x (up, against gravity) is vertical
        for k, t in enumerate(times):
            frac = k / max(len(times) - 1, 1)
            p = positions[k]
            ax1.plot(p[:, 2], p[:, 1], np.full_like(p[:, 0], -0.25), color="0.8", lw=1.0)
            ax1.plot(
                p[:, 2],
                p[:, 1],
                p[:, 0],
                color=cmap(0.85 * frac),
                lw=1.8,
                label=f"$t$ = {t:.2f} s" if k in (0, len(times) - 1) else None,
            )
        ax1.set_title(f"(a) {title}; grey: shadow on the floor")
        colors = case_colors(len(fan))
        for i, (p, label) in enumerate(zip(fan, fan_labels, strict=True)):
            lw = 3.0 if i == highlight else 1.6
            ax2.plot(p[:, 2], p[:, 1], np.full_like(p[:, 0], -0.25), color="0.8", lw=1.0)
            ax2.plot(p[:, 2], p[:, 1], p[:, 0], color=colors[i], lw=lw, label=label)
        ax2.set_title("(b) all bending planes at maximum curvature")
        for ax in (ax1, ax2):
            ax.plot([0], [0], [0], "k^", ms=6)
            ax.quiver(
                0.05, -0.25, 0.25, 0.0, 0.0, -0.12, color="0.3", lw=1.2, arrow_length_ratio=0.3
            )
            ax.text(0.05, -0.25, 0.27, "$g$", color="0.3")
            ax.set_xlabel("$z$ [m]", labelpad=-2)
            ax.set_ylabel("$y$ [m]", labelpad=-2)
            ax.set_zlabel("$x$ (up) [m]", labelpad=-2)
            ax.set_xlim(0.0, 0.5)
            ax.set_ylim(-0.25, 0.25)
            ax.set_zlim(-0.25, 0.25)
            ax.set_box_aspect((1.0, 1.0, 1.0))
            ax.view_init(elev=22, azim=-58)
            ax.tick_params(labelsize=7, pad=0)
        ax1.legend(loc="upper left", fontsize=7)
        ax2.legend(loc="upper left", fontsize=7, ncol=2)
    return fig


def figure_closed_loop(
    loops: Sequence[ClosedLoop],
    labels: Sequence[str],
    prescribed_shapes: Sequence[Array],
    *,
    colors: Sequence[object] | None = None,
    title: str,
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
    title : str
        Figure title.
    """
    _, plt = _mpl()
    colors = colors if colors is not None else case_colors(len(loops), ordered=False)
    pres_kw: dict[str, Any] = {"lw": 3.2, "alpha": 0.35, "solid_capstyle": "butt"}
    fw_kw: dict[str, Any] = {"lw": 1.2, "ls": "--"}
    with style():
        fig, axes = plt.subplots(2, 4, figsize=(11.0, 5.6))
        ax = axes[0, 0]
        for loop, shape, c in zip(loops, prescribed_shapes, colors, strict=True):
            fw = loop.forward
            peak = int(np.argmax(loop.prescribed_tip[:, 0]))
            ax.plot(shape[:, 2], shape[:, 0], color=c, **pres_kw)
            ax.plot(fw.position[peak, :, 2], fw.position[peak, :, 0], color=c, **fw_kw)
            ax.plot(loop.prescribed_tip[:, 2], loop.prescribed_tip[:, 0], color=c, **pres_kw)
            ax.plot(fw.tip_position[:, 2], fw.tip_position[:, 0], color=c, lw=0.9)
        ax.plot([0.0], [0.0], "k^", ms=7, zorder=5)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("$z$ [m]")
        ax.set_ylabel("$x$ (up) [m]")
        ax.set_title("(a) tip paths; shapes at the highest tip")
        panels = (
            ("force", 0, "$f_x$ [N]", "force $f_x$", "$\\Delta f_x$ [N]"),
            ("force", 2, "$f_z$ [N]", "force $f_z$", "$\\Delta f_z$ [N]"),
            ("moment", 1, "$m_y$ [N m]", "moment $m_y$", "$\\Delta m_y$ [N m]"),
        )
        for j, (field, index, ylabel, name, dlabel) in enumerate(panels, start=1):
            top, bottom = axes[0, j], axes[1, j]
            for loop, label, c in zip(loops, labels, colors, strict=True):
                pres = getattr(loop, f"prescribed_base_{field}")[:, index]
                forw = getattr(loop.forward, f"base_{field}")[:, index]
                top.plot(
                    loop.time, pres, color=c, **pres_kw, label=f"{label} prescribed (Eqs. 2-5)"
                )
                top.plot(loop.time, forw, color=c, **fw_kw, label=f"{label} forward Cosserat")
                bottom.plot(loop.time, forw - pres, color=c, lw=1.0)
            top.set_title(f"({chr(97 + j)}) base {name}")
            bottom.set_title(f"({chr(101 + j)}) {dlabel.split(' [')[0]} = forward $-$ prescribed")
            top.set_ylabel(ylabel)
            bottom.set_ylabel(dlabel)
            for a in (top, bottom):
                a.set_xlabel("time $t$ [s]")
                a.margins(x=0)
            bottom.axhline(0.0, color="0.5", lw=0.6)
        ax = axes[1, 0]
        for loop, c in zip(loops, colors, strict=True):
            d = np.linalg.norm(loop.forward.tip_position - loop.prescribed_tip, axis=1)
            ax.plot(loop.time, 1e3 * d, color=c, lw=1.0)
        ax.set_xlabel("time $t$ [s]")
        ax.set_ylabel("tip distance [mm]")
        ax.set_title("(e) tip distance, forward to prescribed")
        ax.margins(x=0)
        ax.set_ylim(bottom=0.0)
        _legend_outside(fig, axes[0, 1], ncol=2 * len(loops))
        fig.suptitle(title)
    return fig

"""The one style of every tailload figure, and atomic, reproducible figure files.

Figures are drawn at their printed size, :data:`COLUMN` (3.5 in) or :data:`PAGE`
(7 in) wide, with no text smaller than :data:`MIN_FONT` (8 pt), so that nothing is
scaled when they are placed in a paper. :func:`save_figure` writes PNG at
:data:`DPI` (300 dpi), PDF and SVG with editable text (TrueType fonts in PDF, real
text elements in SVG), byte-identical from one run to the next (fixed SVG hash salt,
no dates). Sequential colours stop short of the pale end of their map
(:data:`MAX_LUMINANCE`). Matplotlib is imported lazily, with the non-interactive Agg
backend, so that importing :mod:`tailload` never needs it.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "matplotlib_agg",
    "COMPONENTS",
    "COLUMN",
    "PAGE",
    "DPI",
    "MIN_FONT",
    "FORMATS",
    "MAX_LUMINANCE",
    "style",
    "case_colors",
    "sequential_cmap",
    "luminance",
    "legend_below",
    "readable",
    "save_figure",
]


#: Base-wrench components: key -> (wrench field, axis index, axis label with unit).
COMPONENTS: dict[str, tuple[str, int, str]] = {
    "fx": ("force", 0, "$f_x$ [N]"),
    "fy": ("force", 1, "$f_y$ [N]"),
    "fz": ("force", 2, "$f_z$ [N]"),
    "mx": ("moment", 0, "$m_x$ [N m]"),
    "my": ("moment", 1, "$m_y$ [N m]"),
    "mz": ("moment", 2, "$m_z$ [N m]"),
}


#: Width [in] of a figure that spans one column of a two-column page.
COLUMN = 3.5
#: Width [in] of a figure that spans the whole page.
PAGE = 7.0
#: Resolution of PNG files [dots per inch].
DPI = 300
#: Smallest font size [pt] of any text in a figure (drawn at its printed size).
MIN_FONT = 8.0
#: Image formats :func:`save_figure` can write.
FORMATS = ("png", "pdf", "svg")
#: Largest relative luminance (WCAG, 0 black .. 1 white) of a line colour on white.
MAX_LUMINANCE = 0.45
#: Fractions of the sequential maps used: dark to mid, never the pale end.
_SEQUENTIAL = {"viridis": (0.0, 0.72), "plasma": (0.0, 0.75)}

_RC = {
    "font.size": 8.0,
    "axes.titlesize": 8.5,
    "axes.labelsize": 8.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "figure.titlesize": 9.0,
    "lines.linewidth": 1.3,
    "lines.markersize": 4.0,
    "axes.linewidth": 0.6,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.titlepad": 3.0,
    "legend.frameon": False,
    "legend.handlelength": 2.4,
    "legend.columnspacing": 1.2,
    "figure.dpi": 100.0,
    "savefig.dpi": float(DPI),
    "svg.fonttype": "none",
    "svg.hashsalt": "tailload",
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
    "mathtext.fontset": "dejavusans",
    "figure.constrained_layout.use": True,
    "figure.constrained_layout.h_pad": 0.03,
    "figure.constrained_layout.w_pad": 0.03,
}


def matplotlib_agg() -> tuple[Any, Any]:
    """matplotlib on its file backend (Agg) and pyplot, imported on first use.

    Returns
    -------
    tuple
        ``(matplotlib, matplotlib.pyplot)``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return matplotlib, plt


@contextlib.contextmanager
def style() -> Iterator[None]:
    """The one style of every tailload figure (a matplotlib rc context)."""
    matplotlib, _ = matplotlib_agg()
    with matplotlib.rc_context(_RC):
        yield


def sequential_cmap(name: str = "viridis") -> Any:
    """A sequential colormap cut to its dark-to-mid part (no pale end), for lines and colorbars."""
    matplotlib, _ = matplotlib_agg()
    lo, hi = _SEQUENTIAL[name]
    base = matplotlib.colormaps[name]
    return matplotlib.colors.ListedColormap(base(np.linspace(lo, hi, 256)), name=f"{name}_dark")


def case_colors(n: int, *, ordered: bool = True) -> list[tuple[float, float, float, float]]:
    """Colours for ``n`` cases: a sequential map for an ordered parameter, else categorical.

    The sequential colours span :func:`sequential_cmap` (dark to mid viridis); every
    colour has a relative luminance of at most :data:`MAX_LUMINANCE`.
    """
    matplotlib, _ = matplotlib_agg()
    if ordered:
        cmap = sequential_cmap("viridis")
        return [tuple(cmap(x)) for x in np.linspace(0.0, 1.0, max(n, 2))[:n]]
    cmap = matplotlib.colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def luminance(color: Sequence[float]) -> float:
    """Relative luminance (WCAG 2) of an RGB(A) colour with components in [0, 1]."""
    c = np.asarray(color[:3], dtype=float)
    lin = np.where(c <= 0.03928, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return float(0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2])


def legend_below(owner: Any, handles: Sequence[Any], labels: Sequence[str], ncol: int) -> Any:
    """The one legend placement of every figure: below the plot, centred, without a frame.

    ``owner`` is a Figure (one legend for all panels, under the whole figure) or an
    Axes (a legend for that panel, under its x label).
    """
    from matplotlib.figure import Figure

    if isinstance(owner, Figure):
        return owner.legend(handles, labels, loc="outside lower center", ncol=ncol)
    return owner.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=ncol)


def readable(path: str | Path) -> None:
    """Give a file written through a private temporary file the usual ``0666 & ~umask`` mode."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


def save_figure(fig: Figure, base: str | Path, formats: Sequence[str] = ("png",)) -> list[Path]:
    """Write ``fig`` as ``base.<fmt>`` for every format, each atomically; close it.

    PNG at :data:`DPI`; PDF with TrueType (editable) text; SVG with text as text.
    No dates and a fixed hash salt: the same figure gives the same bytes on every run.

    Parameters
    ----------
    fig : Figure
        The figure.
    base : str or Path
        Path without suffix.
    formats : sequence of str
        Any of :data:`FORMATS`.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    ValueError
        For a format not in :data:`FORMATS` (nothing written).
    """
    from tailload.results.files import atomic_path

    for fmt in formats:
        if fmt not in FORMATS:
            raise ValueError(f"formats: must be among {', '.join(FORMATS)}, got {fmt!r}")
    matplotlib, plt = matplotlib_agg()
    base = Path(base)
    metadata: dict[str, dict[str, Any]] = {
        "png": {},
        "pdf": {"CreationDate": None, "ModDate": None},
        "svg": {"Date": None},
    }
    written = []
    try:
        with matplotlib.rc_context(_RC):
            # lay the figure out once, then keep that layout for every format (each
            # savefig would otherwise draw twice: once to lay out, once to render)
            fig.draw_without_rendering()
            with matplotlib.rc_context({"figure.constrained_layout.use": False}):
                fig.set_layout_engine(None)
            for fmt in formats:
                target = base.with_name(f"{base.name}.{fmt}")
                with atomic_path(target) as tmp:
                    fig.savefig(tmp, format=fmt, dpi=DPI, metadata=metadata[fmt] or None)
                    readable(tmp)
                written.append(target)
    finally:
        plt.close(fig)
    return written

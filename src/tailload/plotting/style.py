"""The one style of every tailload figure, and atomic figure files.

Matplotlib is imported lazily, with the non-interactive Agg backend, so that
importing :mod:`tailload` never needs it.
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
    "COMPONENTS",
    "style",
    "case_colors",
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


_RC = {
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "lines.linewidth": 1.5,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
    "figure.dpi": 100.0,
    "savefig.dpi": 150.0,
    "svg.fonttype": "none",
    "mathtext.fontset": "dejavusans",
    "figure.constrained_layout.use": True,
}


def _mpl() -> tuple[Any, Any]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return matplotlib, plt


@contextlib.contextmanager
def style() -> Iterator[None]:
    """The one style of every tailload figure (a matplotlib rc context)."""
    matplotlib, _ = _mpl()
    with matplotlib.rc_context(_RC):
        yield


def case_colors(n: int, *, ordered: bool = True) -> list[tuple[float, float, float, float]]:
    """Colours for ``n`` cases: a sequential map for an ordered parameter, else categorical."""
    matplotlib, _ = _mpl()
    if ordered:
        cmap = matplotlib.colormaps["viridis"]
        return [cmap(x) for x in np.linspace(0.0, 0.88, max(n, 2))[:n]]
    cmap = matplotlib.colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def readable(path: str | Path) -> None:
    """Give a file written through a private temporary file the usual ``0666 & ~umask`` mode."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


def save_figure(
    fig: Figure, base: str | Path, formats: Sequence[str] = ("png", "svg")
) -> list[Path]:
    """Write ``fig`` as ``base.<fmt>`` for every format, each atomically; close it.

    Returns
    -------
    list of Path
        The files written.
    """
    from tailload.results.files import atomic_path

    _, plt = _mpl()
    base = Path(base)
    written = []
    try:
        for fmt in formats:
            target = base.with_name(f"{base.name}.{fmt}")
            with atomic_path(target) as tmp:
                fig.savefig(
                    tmp,
                    format=fmt,
                    dpi=_RC["savefig.dpi"],
                    metadata={"Date": None} if fmt == "svg" else None,
                )
                readable(tmp)
            written.append(target)
    finally:
        plt.close(fig)
    return written

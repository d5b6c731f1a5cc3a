"""Figure of a closed loop: prescribed vs forward tip path and base loading."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from tailload.results.closed_loop import ClosedLoop

__all__ = [
    "plot_closed_loop",
]


def plot_closed_loop(result: ClosedLoop, path: str | Path | None = None) -> Any:
    """Figure: prescribed vs forward tip path (x-z) and base f_x, f_z, m_y over time.

    Parameters
    ----------
    result : ClosedLoop
        From :func:`close_loop`.
    path : str or Path, optional
        Where to save the figure (any matplotlib format); not saved when omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result.time
    fw = result.forward
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), layout="constrained")
    ax = axes[0, 0]
    ax.plot(result.prescribed_tip[:, 2], result.prescribed_tip[:, 0], "k-", label="prescribed")
    ax.plot(
        fw.tip_position[:, 2], fw.tip_position[:, 0], "C1--", label=f"forward ({result.control})"
    )
    peak = int(np.argmax(result.prescribed_tip[:, 0]))
    ax.plot(fw.position[peak, :, 2], fw.position[peak, :, 0], "C1-", lw=0.8, alpha=0.7)
    ax.set_xlabel("z [m]")
    ax.set_ylabel("x [m]")
    ax.set_aspect("equal")
    ax.set_title("tip path (and the forward shape at the peak)")
    ax.legend(fontsize=8)
    panels = [
        (axes[0, 1], result.prescribed_base_force[:, 0], fw.base_force[:, 0], "$f_x$ [N]"),
        (axes[1, 0], result.prescribed_base_force[:, 2], fw.base_force[:, 2], "$f_z$ [N]"),
        (axes[1, 1], result.prescribed_base_moment[:, 1], fw.base_moment[:, 1], "$m_y$ [N m]"),
    ]
    for ax, pres, forw, label in panels:
        ax.plot(t, pres, "k-", label="prescribed (Eqs. 2-5)")
        ax.plot(t, forw, "C1--", label="forward Cosserat")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0, 1].legend(fontsize=8)
    fig.suptitle(f"{result.actuated.case.name}: required actuation fed to the forward model")
    if path is not None:
        fig.savefig(path, dpi=150)
    return fig

"""Solving a case and holding its results: base wrench series and internal loads.

:func:`solve` is the one-call entry point of the library; :class:`Solution`
holds typed arrays of fixed shapes (time first, components last) and converts to
a labelled ``xarray.Dataset`` (imported lazily, only when asked for).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tailload.cases.tail_case import Case
from tailload.model.loading import (
    BaseLoading,
    InternalLoading,
    QuadratureOptions,
    base_loading,
    internal_loading,
)

if TYPE_CHECKING:
    import xarray

__all__ = [
    "Solution",
    "solve",
    "default_arc_lengths",
    "csv_series_variables",
    "wrench_variables",
    "CSV_COLUMNS",
]

#: Header of the CSV written by ``tailload run`` (N, N m, s; base frame).
CSV_COLUMNS = (
    "t,fx,fy,fz,mx,my,mz,fx_grv,fy_grv,fz_grv,mx_grv,my_grv,mz_grv,"
    "fx_inr,fy_inr,fz_inr,mx_inr,my_inr,mz_inr"
).split(",")


def wrench_variables(
    prefix: str,
    dims: tuple[str, ...],
    parts: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]],
    labels: dict[str, str],
    *,
    force_name: str,
    moment_name: str,
) -> dict[str, object]:
    """Force [N] and moment [N m] dataset variables ``{prefix}force{suffix}``, ``{prefix}moment{suffix}``.

    Parameters
    ----------
    prefix : str
        E.g. ``"base_"`` or ``"internal_"``.
    dims : tuple of str
        Dimensions of every array, components last.
    parts : dict
        ``{suffix: (force, moment)}``, e.g. suffixes ``""``, ``"_gravity"``, ``"_inertia"``.
    labels : dict
        ``{suffix: text}`` put in place of ``{part}`` in the long names.
    force_name, moment_name : str
        Long-name templates with a ``{part}`` field.
    """
    out: dict[str, object] = {}
    for suffix, (force, moment) in parts.items():
        part = labels[suffix]
        out[f"{prefix}force{suffix}"] = (
            dims,
            force,
            {"units": "N", "long_name": force_name.format(part=part)},
        )
        out[f"{prefix}moment{suffix}"] = (
            dims,
            moment,
            {"units": "N m", "long_name": moment_name.format(part=part)},
        )
    return out


def csv_series_variables(table: NDArray[np.float64], note: str = "") -> dict[str, object]:
    """The 18 base-wrench series of a ``(n_t, 19)`` table as ``(time,)`` dataset variables.

    Parameters
    ----------
    table : ndarray, shape (n_t, 19)
        Columns in :data:`CSV_COLUMNS` order (time [s], then forces [N] and moments [N m]).
    note : str
        Appended to every long name (e.g. ``" (forward model)"``).

    Returns
    -------
    dict
        ``{column: (("time",), values, {"units": ..., "long_name": ...})}`` for xarray.
    """
    out: dict[str, object] = {}
    labels = {"total": "total", "grv": "gravitational part", "inr": "inertial part"}
    for j, column in enumerate(CSV_COLUMNS[1:], start=1):
        quantity, part = (column.split("_") + ["total"])[:2]
        kind = "force" if quantity[0] == "f" else "moment"
        out[column] = (
            ("time",),
            table[:, j],
            {
                "units": "N" if kind == "force" else "N m",
                "long_name": f"base {kind}, {quantity[1]} component, {labels[part]}{note}",
            },
        )
    return out


def default_arc_lengths(case: Case, points: int = 101) -> NDArray[np.float64]:
    """Arc lengths for internal loads: a uniform grid plus every joint and body [m]."""
    tail = case.tail
    grid = np.linspace(0.0, tail.length, points)
    extra = np.concatenate([tail.joints, [b.s for b in tail.bodies]])
    return np.unique(np.concatenate([grid, np.clip(extra, 0.0, tail.length)]))


@dataclass(frozen=True, slots=True, kw_only=True)
class Solution:
    """The loading of one case.

    Attributes
    ----------
    case : Case
        What was solved.
    base : BaseLoading
        Base wrench series, arrays ``(n_t, 3)``.
    internal : InternalLoading or None
        Internal loads ``(n_t, n_s, 3)`` when requested.
    """

    case: Case
    base: BaseLoading
    internal: InternalLoading | None = None

    @property
    def time(self) -> NDArray[np.float64]:
        """Time samples [s], shape (n_t,)."""
        return self.base.time

    def table(self) -> NDArray[np.float64]:
        """The base series as one array ``(n_t, 19)`` in the order of :data:`CSV_COLUMNS`."""
        b = self.base
        table = np.column_stack(
            [
                b.time,
                b.total.force,
                b.total.moment,
                b.gravity.force,
                b.gravity.moment,
                b.inertia.force,
                b.inertia.moment,
            ]
        )
        return table + 0.0  # no negative zeros in files

    def to_dataset(self) -> xarray.Dataset:
        """A labelled dataset: dims ``time``, ``s``, ``component``; units as attributes."""
        import xarray as xr

        import tailload

        b = self.base
        coords: dict[str, object] = {
            "time": ("time", b.time, {"units": "s", "long_name": "time"}),
            "component": ("component", np.array(["x", "y", "z"]), {"long_name": "base-frame axis"}),
        }
        data: dict[str, object] = {}
        parts = {"": b.total, "_gravity": b.gravity, "_inertia": b.inertia}
        what = {
            "": "total",
            "_gravity": "gravitational part (Eq. 4)",
            "_inertia": "inertial part (Eq. 5)",
        }
        data.update(
            wrench_variables(
                "base_",
                ("time", "component"),
                {k: (w.force, w.moment) for k, w in parts.items()},
                what,
                force_name="force the tail exerts on the robot, {part}",
                moment_name="moment about the base point the tail exerts on the robot, {part}",
            )
        )
        if self.internal is not None:
            il = self.internal
            coords["s"] = ("s", il.s, {"units": "m", "long_name": "arc length from the base"})
            iparts = {"": il.total, "_gravity": il.gravity, "_inertia": il.inertia}
            data.update(
                wrench_variables(
                    "internal_",
                    ("time", "s", "component"),
                    {k: (w.force, w.moment) for k, w in iparts.items()},
                    what,
                    force_name="internal force n(s, t), {part}",
                    moment_name="internal moment m(s, t), {part}",
                )
            )
        # the CSV's columns as named series too, so both files read alike
        data.update(csv_series_variables(self.table()))
        ds = xr.Dataset(data_vars=data, coords=coords)
        ds.attrs.update(
            {
                "title": f"tailload loading of case {self.case.name}",
                "case": self.case.name,
                "frame": "base frame B: x up (gravity along -x), straight tail along +z",
                "source": f"tailload {tailload.__version__}",
                "references": "Rone & Ben-Tzvi, ASME IDETC 2014, DETC2014-34678, Eqs. 2-5",
            }
        )
        return ds


def solve(
    case: Case,
    *,
    times: ArrayLike | None = None,
    arc_lengths: ArrayLike | None = None,
    options: QuadratureOptions | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Solution:
    """Solve a case: its base wrench and, if asked, the internal loads.

    Parameters
    ----------
    case : Case
        The case.
    times : array_like, optional
        Times [s]; default ``case.times()``.
    arc_lengths : array_like, optional
        Arc lengths [m] for the internal loads; none computed when omitted.
    options : QuadratureOptions, optional
        Numerical settings.
    progress : callable, optional
        Called as ``progress(done, total)`` while the work proceeds (base series
        first, then the internal loads; ``total`` counts both).

    Returns
    -------
    Solution

    Examples
    --------
    >>> from tailload import load_case, solve  # doctest: +SKIP
    >>> sol = solve(load_case("examples/m4.toml"))  # doctest: +SKIP
    >>> sol.base.total.moment.shape  # doctest: +SKIP
    (501, 3)
    """
    t = case.times() if times is None else np.atleast_1d(np.asarray(times, dtype=float))
    n_t = t.shape[0]
    parts = 1 if arc_lengths is None else 2

    def report(offset: int) -> Callable[[int, int], None] | None:
        if progress is None:
            return None
        return lambda done, _total: progress(offset + done, parts * n_t)

    base = base_loading(case.tail, case.trajectory, t, options=options, progress=report(0))
    internal = None
    if arc_lengths is not None:
        internal = internal_loading(
            case.tail, case.trajectory, t, arc_lengths, options=options, progress=report(n_t)
        )
    return Solution(case=case, base=base, internal=internal)

"""Solving a case and holding its results: base wrench series and internal loads.

:func:`solve` is the one-call entry point of the library; :class:`Solution`
holds typed arrays of fixed shapes (time first, components last) and converts to
a labelled ``xarray.Dataset`` (imported lazily, only when asked for).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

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
    "InternalStorage",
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


#: Internal-load bytes (float64, uncompressed) under which every time sample is kept.
INTERNAL_BYTES = 100_000_000


@dataclass(frozen=True, slots=True, kw_only=True)
class InternalStorage:
    """How the internal loads of a solution are computed and stored in NetCDF.

    Parameters
    ----------
    time_stride : int or None
        Keep every ``time_stride``-th time sample (the first one included) for the
        internal loads, >= 1; the base series always keep every sample. ``None``
        (default): 1 while the six internal arrays (float64) fit in ``max_bytes``, else
        the smallest stride under which they do. ``1`` keeps everything.
    max_bytes : int
        Budget of the automatic stride [bytes], >= 1. Default 100,000,000.
    dtype : {"float64", "float32"}
        Storage type of the internal loads in the file (computed in float64).
        Default ``"float64"``.
    compression : int
        zlib level 0..9 of the internal-load variables in the file (0: none, the
        default; higher levels write smaller files, slowly).

    Examples
    --------
    >>> InternalStorage().stride(50_001, 101)  # 6 x 50,001 x 101 x 3 x 8 B = 727 MB
    8
    >>> InternalStorage(time_stride=1).stride(50_001, 101)  # full float64 at every sample
    1
    """

    time_stride: int | None = None
    max_bytes: int = INTERNAL_BYTES
    dtype: Literal["float64", "float32"] = "float64"
    compression: int = 0

    def __post_init__(self) -> None:
        if self.time_stride is not None and (
            not isinstance(self.time_stride, int) or self.time_stride < 1
        ):
            raise ValueError(f"time_stride: must be an integer >= 1, got {self.time_stride!r}")
        if not isinstance(self.max_bytes, int) or self.max_bytes < 1:
            raise ValueError(f"max_bytes: must be an integer >= 1, got {self.max_bytes!r}")
        if self.dtype not in ("float64", "float32"):
            raise ValueError(f"dtype: must be 'float64' or 'float32', got {self.dtype!r}")
        if not isinstance(self.compression, int) or not 0 <= self.compression <= 9:
            raise ValueError(f"compression: must be an integer 0..9, got {self.compression!r}")

    def stride(self, n_t: int, n_s: int) -> int:
        """The time stride for ``n_t`` samples and ``n_s`` arc lengths."""
        if self.time_stride is not None:
            return self.time_stride
        full = internal_bytes(n_t, n_s)
        return max(1, math.ceil(full / self.max_bytes))

    def kept_samples(self, n_t: int, n_s: int) -> int:
        """How many of ``n_t`` time samples keep their internal loads (the first included)."""
        return len(range(0, n_t, self.stride(n_t, n_s)))

    def computed_bytes(self, n_t: int, n_s: int) -> int:
        """Bytes of the six internal-load arrays as computed (float64, kept samples only)."""
        return internal_bytes(self.kept_samples(n_t, n_s), n_s)

    def stored_bytes(self, n_t: int, n_s: int) -> int:
        """Uncompressed bytes of the six internal-load arrays as stored."""
        return self.computed_bytes(n_t, n_s) // (2 if self.dtype == "float32" else 1)


def _ordinal(n: int) -> str:
    """``1st``, ``2nd``, ``3rd``, ``8th``, ``11th``, ``21st`` ..."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def internal_bytes(n_t: int, n_s: int) -> int:
    """Bytes of the six float64 internal-load arrays ``(n_t, n_s, 3)``."""
    return 6 * n_t * n_s * 3 * 8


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
        Internal loads ``(n_i, n_s, 3)`` when requested: at every time sample
        (``n_i = n_t``), or at every ``storage.stride``-th one.
    storage : InternalStorage or None
        How the internal loads were sampled and are to be stored; ``None``: every
        sample, float64, uncompressed.
    """

    case: Case
    base: BaseLoading
    internal: InternalLoading | None = None
    storage: InternalStorage | None = None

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

        data, coords, attrs, encodings = self.dataset_parts()
        ds = xr.Dataset(data_vars=data, coords=coords)
        ds.attrs.update(attrs)
        for name, encoding in encodings.items():
            ds[name].encoding.update(encoding)
        return ds

    def dataset_parts(
        self,
    ) -> tuple[dict[str, Any], dict[str, Any], dict[str, object], dict[str, dict[str, object]]]:
        """What :meth:`to_dataset` is made of, as plain data.

        Returns
        -------
        data, coords : dict
            The data variables and the coordinates, ``{name: (dims, values, attrs)}``
            (values in N, N m, s, m as their ``units`` attribute says).
        attrs : dict
            The dataset's attributes.
        encodings : dict
            ``{name: encoding}`` of the internal-load variables stored as float32 or
            compressed (xarray's ``encoding`` keys ``dtype``, ``zlib``, ``complevel``).
        """
        import tailload

        b = self.base
        coords: dict[str, Any] = {
            "time": ("time", b.time, {"units": "s", "long_name": "time"}),
            "component": ("component", np.array(["x", "y", "z"]), {"long_name": "base-frame axis"}),
        }
        data: dict[str, Any] = {}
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
        internal_names: list[str] = []
        if self.internal is not None:
            il = self.internal
            coords["s"] = ("s", il.s, {"units": "m", "long_name": "arc length from the base"})
            every = il.time.shape == b.time.shape and bool(np.array_equal(il.time, b.time))
            tdim = "time" if every else "internal_time"
            if not every:
                coords[tdim] = (
                    tdim,
                    il.time,
                    {"units": "s", "long_name": "times of the internal loads (every stride-th)"},
                )
            iparts = {"": il.total, "_gravity": il.gravity, "_inertia": il.inertia}
            internal = wrench_variables(
                "internal_",
                (tdim, "s", "component"),
                {k: (w.force, w.moment) for k, w in iparts.items()},
                what,
                force_name="internal force n(s, t), {part}",
                moment_name="internal moment m(s, t), {part}",
            )
            internal_names = list(internal)
            data.update(internal)
        # the CSV's columns as named series too, so both files read alike
        data.update(csv_series_variables(self.table()))
        attrs: dict[str, object] = {
            "title": f"tailload loading of case {self.case.name}",
            "case": self.case.name,
            "frame": "base frame B: x up (gravity along -x), straight tail along +z",
            "source": f"tailload {tailload.__version__}",
            "references": "Rone & Ben-Tzvi, ASME IDETC 2014, DETC2014-34678, Eqs. 2-5",
        }
        encodings: dict[str, dict[str, object]] = {}
        if self.storage is not None and self.internal is not None:
            st = self.storage
            stride = self.internal_stride()
            attrs.update(
                {
                    "internal_time_stride": stride,
                    "internal_dtype": st.dtype,
                    "internal_compression": f"zlib level {st.compression}"
                    if st.compression
                    else "none",
                    "internal_storage": (
                        f"internal loads at every {_ordinal(stride)} time sample "
                        f"({self.internal.time.shape[0]} of {b.time.shape[0]}), stored as "
                        f"{st.dtype}"
                        + (f", zlib level {st.compression}" if st.compression else "")
                        + "; computed in float64; the base series are float64 at every sample"
                    ),
                }
            )
            for name in internal_names:
                encoding: dict[str, object] = {}
                if st.dtype == "float32":
                    encoding["dtype"] = "float32"
                if st.compression:
                    encoding.update(zlib=True, complevel=st.compression)
                if encoding:
                    encodings[name] = encoding
        return data, coords, attrs, encodings

    def internal_stride(self) -> int:
        """The time stride of the internal loads (1: every sample)."""
        il, b = self.internal, self.base
        if il is None or self.storage is None or np.array_equal(il.time, b.time):
            return 1
        return self.storage.stride(b.time.shape[0], il.s.shape[0])


def solve(
    case: Case,
    *,
    times: ArrayLike | None = None,
    arc_lengths: ArrayLike | None = None,
    options: QuadratureOptions | None = None,
    progress: Callable[[int, int], None] | None = None,
    storage: InternalStorage | None = None,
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
    storage : InternalStorage, optional
        Sampling and storage of the internal loads: they are computed at every
        ``storage.stride(n_t, n_s)``-th time only (the first included). Default: at
        every time, stored as float64 without compression.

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
    t_internal = t
    if arc_lengths is not None and storage is not None:
        n_s = np.atleast_1d(np.asarray(arc_lengths)).shape[0]
        t_internal = t[:: storage.stride(n_t, n_s)]
    total = n_t + (0 if arc_lengths is None else t_internal.shape[0])

    def report(offset: int) -> Callable[[int, int], None] | None:
        if progress is None:
            return None
        return lambda done, _total: progress(offset + done, total)

    base = base_loading(case.tail, case.trajectory, t, options=options, progress=report(0))
    internal = None
    if arc_lengths is not None:
        internal = internal_loading(
            case.tail,
            case.trajectory,
            t_internal,
            arc_lengths,
            options=options,
            progress=report(n_t),
        )
    return Solution(case=case, base=base, internal=internal, storage=storage)

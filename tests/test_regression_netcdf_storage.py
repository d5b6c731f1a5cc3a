"""Storage of the internal loads in NetCDF: time stride, float32, compression, attributes.

The base series stay float64 at every sample whatever the storage; the internal loads
kept are exactly those computed at their times; the file says what it holds.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from tailload import internal_loading
from tailload.cases.tail_case import parse_case
from tailload.results.files import write_solution
from tailload.results.solution import (
    InternalStorage,
    _ordinal,
    default_arc_lengths,
    internal_bytes,
    solve,
)

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "m4.toml"


def _case(samples: int):
    table = tomllib.loads(EXAMPLE.read_text())
    table["trajectory"]["samples"] = samples
    return parse_case(table)


def test_automatic_stride_keeps_the_budget():
    storage = InternalStorage()
    assert storage.stride(501, 101) == 1  # 7.3 MB: everything
    assert internal_bytes(50_001, 101) == 6 * 50_001 * 101 * 3 * 8
    stride = storage.stride(50_001, 101)
    assert stride == 8
    assert storage.stored_bytes(50_001, 101) <= storage.max_bytes
    assert InternalStorage(time_stride=7).stride(50_001, 101) == 7
    assert InternalStorage(time_stride=1, dtype="float32").stored_bytes(10, 5) == 6 * 10 * 5 * 12


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"time_stride": 0}, "time_stride: must be an integer >= 1"),
        ({"dtype": "float16"}, "dtype: must be 'float64' or 'float32'"),
        ({"compression": 10}, "compression: must be an integer 0..9"),
        ({"max_bytes": 0}, "max_bytes: must be an integer >= 1"),
    ],
)
def test_bad_storage_is_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        InternalStorage(**kwargs)


def test_small_case_is_unchanged_by_the_default_storage(tmp_path):
    """501 samples fit the budget: the same dataset as without a storage choice."""
    import xarray as xr

    case = _case(501)
    arc = default_arc_lengths(case, 11)
    a, b = tmp_path / "a.nc", tmp_path / "b.nc"
    write_solution(solve(case, arc_lengths=arc), a)
    write_solution(solve(case, arc_lengths=arc, storage=InternalStorage()), b)
    with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
        assert db["internal_force"].dims == ("time", "s", "component")
        for name in da.data_vars:
            np.testing.assert_array_equal(da[name], db[name])
        assert db.attrs["internal_time_stride"] == 1
        assert db.attrs["internal_dtype"] == "float64"


@pytest.mark.parametrize(
    "storage",
    [
        InternalStorage(time_stride=3),
        InternalStorage(time_stride=4, dtype="float32", compression=1),
        InternalStorage(max_bytes=200_000),
    ],
)
def test_strided_internal_loads_are_those_at_their_times(tmp_path, storage):
    import xarray as xr

    case = _case(301)
    arc = default_arc_lengths(case, 21)
    sol = solve(case, arc_lengths=arc, storage=storage)
    stride = storage.stride(301, arc.shape[0])
    assert stride > 1 and sol.internal_stride() == stride
    out = tmp_path / "x.nc"
    write_solution(sol, out)
    t = case.times()
    direct = internal_loading(case.tail, case.trajectory, t[::stride], arc)
    with xr.open_dataset(out) as ds:
        assert ds["internal_force"].dims == ("internal_time", "s", "component")
        np.testing.assert_array_equal(ds["internal_time"], t[::stride])
        assert ds.attrs["internal_time_stride"] == stride
        assert ds.attrs["internal_dtype"] == storage.dtype
        assert f"every {_ordinal(stride)} time sample" in ds.attrs["internal_storage"]
        assert ds["internal_moment"].encoding["dtype"] == np.dtype(storage.dtype)
        # base series: float64 at every sample, identical to the unstrided solution
        full = solve(case)
        assert ds["base_force"].dtype == np.float64 and ds.sizes["time"] == 301
        np.testing.assert_array_equal(ds["base_moment"], full.base.total.moment)
        np.testing.assert_array_equal(ds["my"], full.base.total.moment[:, 1])
        for name, ref in (
            ("internal_force", direct.total.force),
            ("internal_moment_inertia", direct.inertia.moment),
        ):
            if storage.dtype == "float64":
                np.testing.assert_array_equal(ds[name], ref)
            else:  # float32: the nearest float32 of every value
                np.testing.assert_array_equal(ds[name], ref.astype(np.float32))


def test_compression_shrinks_the_file(tmp_path):
    case = _case(401)
    arc = default_arc_lengths(case, 21)
    plain, packed = tmp_path / "p.nc", tmp_path / "z.nc"
    write_solution(solve(case, arc_lengths=arc, storage=InternalStorage(time_stride=1)), plain)
    write_solution(
        solve(case, arc_lengths=arc, storage=InternalStorage(time_stride=1, compression=4)),
        packed,
    )
    assert packed.stat().st_size < 0.9 * plain.stat().st_size

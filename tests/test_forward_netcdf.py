"""``tailload simulate``'s NetCDF file written with h5netcdf directly, without xarray.

:func:`tailload.results.closed_loop.closed_loop_netcdf` must give the file that xarray
writes from :func:`tailload.results.closed_loop.closed_loop_dataset`: the same variables,
dimensions, attributes, dtypes, units and encodings once read back, and the same HDF5
attributes on every object.
"""

import io
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
import xarray as xr

from tailload.cases.actuated_case import load_actuated_case
from tailload.results import files
from tailload.results.closed_loop import close_loop, closed_loop_dataset, closed_loop_netcdf
from tailload.results.files import dataset_bytes

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module", params=["actuated_m1.toml", "actuated_gfrp.toml"])
def result(request):
    # the example (no strength set) and the buildable tail (a strain limit: one more attribute)
    actuated = load_actuated_case(EXAMPLES / request.param)
    settings = replace(actuated.simulation, nodes=11, time_step=0.05)
    return close_loop(replace(actuated, simulation=settings))


ENCODING = ("dtype", "_FillValue", "chunksizes", "zlib", "compression", "contiguous", "shuffle")


def _open(data) -> xr.Dataset:
    return xr.open_dataset(io.BytesIO(bytes(data)), engine="h5netcdf").load()


def test_reads_back_identical_to_the_xarray_file(result):
    direct = _open(closed_loop_netcdf(result))
    written = _open(dataset_bytes(closed_loop_dataset(result)))
    xr.testing.assert_identical(direct, written)
    xr.testing.assert_identical(direct, closed_loop_dataset(result))
    assert dict(direct.sizes) == dict(written.sizes)
    assert list(direct.sizes) == list(written.sizes)  # dimension order too
    for name in written.variables:
        assert direct[name].dtype == written[name].dtype, name
        assert direct[name].attrs.get("units") == written[name].attrs.get("units"), name
        for key in ENCODING:
            assert str(direct[name].encoding.get(key)) == str(written[name].encoding.get(key)), (
                name,
                key,
            )
    assert direct.attrs == written.attrs


def _hdf5_attributes(data) -> dict[str, dict[str, str]]:
    """Every object's attributes (values as text; object references by their count)."""
    out: dict[str, dict[str, str]] = {}
    with h5py.File(io.BytesIO(bytes(data)), "r") as f:

        def visit(name, obj):
            row = {"dtype": str(obj.dtype), "fillvalue": repr(obj.fillvalue)}
            for key, value in obj.attrs.items():
                if key in ("DIMENSION_LIST", "REFERENCE_LIST"):
                    row[key] = str(len(value))
                else:
                    row[key] = f"{getattr(value, 'dtype', type(value).__name__)} {value!r}"
            out[name] = row

        f.visititems(visit)
        out["/"] = {key: repr(value) for key, value in f.attrs.items()}
    return out


def test_the_hdf5_objects_carry_the_same_attributes(result):
    direct = _hdf5_attributes(closed_loop_netcdf(result))
    # xarray's own h5netcdf file (dataset_bytes may make it with tailload's writer too)
    written = _hdf5_attributes(closed_loop_dataset(result).to_netcdf(engine="h5netcdf"))
    # the one difference: _NCProperties names the library that wrote the file
    assert "tailload=" in direct["/"].pop("_NCProperties")
    assert "h5netcdf=" in written["/"].pop("_NCProperties")
    assert direct == written


def test_without_h5netcdf_the_xarray_writer_is_used(result, monkeypatch):
    monkeypatch.setattr(files, "netcdf_engine", lambda: "scipy")
    data = bytes(closed_loop_netcdf(result))
    assert data[:3] == b"CDF"  # NetCDF-3, scipy's
    ds = xr.open_dataset(io.BytesIO(data), engine="scipy").load()
    ref = closed_loop_dataset(result)
    assert set(ds.variables) == set(ref.variables)
    np.testing.assert_array_equal(ds["base_force"].values, ref["base_force"].values)

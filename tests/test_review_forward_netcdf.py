"""Review of ``tailload simulate``'s NetCDF writer beyond the example's settings.

:func:`tailload.results.closed_loop.closed_loop_netcdf` against xarray's ``to_netcdf`` of
:func:`tailload.results.closed_loop.closed_loop_dataset` (both built from
:func:`tailload.results.closed_loop.closed_loop_variables`) under force control, with
inputs read from a CSV and with compliant actuators; the dimension scales resolved to
their names; and the command's file left absent when the write fails.
"""

import io
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
import xarray as xr

from tailload.actuated.actuation import actuators
from tailload.cases.actuated_case import load_actuated_case
from tailload.cli import main_cli
from tailload.results import closed_loop as closed_loop_module
from tailload.results import files
from tailload.results.closed_loop import close_loop, closed_loop_dataset, closed_loop_netcdf
from tailload.results.files import dataset_bytes

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ENCODING = ("dtype", "_FillValue", "chunksizes", "zlib", "compression", "contiguous", "shuffle")


def _case(name: str, **settings):
    actuated = load_actuated_case(EXAMPLES / name)
    return replace(actuated, simulation=replace(actuated.simulation, nodes=11, **settings))


def _inputs_from_csv(tmp_path_factory):
    # displacements of the example's first 0.5 s written as the CSV ``--inputs`` reads
    actuated = _case("actuated_m1.toml", time_step=0.05)
    names = actuators(actuated.case.tail, actuated.actuation).names
    first = close_loop(actuated)
    t = first.forward.time
    header = ",".join(["t"] + [f"displacement_{n}" for n in names])
    path = tmp_path_factory.mktemp("inputs") / "inputs.csv"
    rows = np.column_stack([t, first.forward.actuator_displacement])
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.17g")
    inputs = closed_loop_module.read_inputs(path, names, "position")
    return close_loop(actuated, inputs=inputs)


@pytest.fixture(scope="module", params=["force", "csv_inputs", "gfrp_fast"])
def result(request, tmp_path_factory):
    if request.param == "force":
        return close_loop(_case("actuated_m1.toml", time_step=0.05, control="force"))
    if request.param == "csv_inputs":
        return _inputs_from_csv(tmp_path_factory)
    return close_loop(_case("actuated_gfrp_fast.toml", time_step=0.05))


def _open(data) -> xr.Dataset:
    return xr.open_dataset(io.BytesIO(bytes(data)), engine="h5netcdf").load()


def test_reads_back_as_the_xarray_file(result):
    direct = _open(closed_loop_netcdf(result))
    written = _open(dataset_bytes(closed_loop_dataset(result)))
    xr.testing.assert_identical(direct, written)
    assert list(direct.sizes) == list(written.sizes)
    assert direct.attrs == written.attrs
    for name in written.variables:
        assert direct[name].dtype == written[name].dtype, name
        for key in ENCODING:
            assert str(direct[name].encoding.get(key)) == str(written[name].encoding.get(key)), (
                name,
                key,
            )
    for flag in ("feasible", "strain_ok"):
        assert direct[flag].dtype == np.int8
    assert direct["time"].dtype == np.float64 and direct["time"].attrs["units"] == "s"
    assert list(direct["component"].values) == list("xyz")


def _scales(data) -> dict[str, object]:
    """Each dataset's dimension scales by name, and the root's attributes."""
    out: dict[str, object] = {}
    with h5py.File(io.BytesIO(bytes(data)), "r") as f:
        out["/"] = {k: repr(v) for k, v in f.attrs.items()}
        for name, obj in f.items():
            dims = [[f[ref].name for ref in axis] for axis in obj.dims] if obj.dims else []
            refs = obj.attrs.get("REFERENCE_LIST")
            users = sorted(f[r[0]].name for r in refs) if refs is not None else []
            out[name] = (dims, users, obj.is_scale, obj.chunks, obj.compression)
    return out


def test_dimension_scales_and_root_attributes_as_xarray_writes_them(result):
    # xarray's own h5netcdf file: the files differ only in the library _NCProperties names
    ours = _scales(closed_loop_netcdf(result))
    theirs = _scales(closed_loop_dataset(result).to_netcdf(engine="h5netcdf"))
    assert "tailload=" in ours["/"].pop("_NCProperties")  # type: ignore[attr-defined]
    assert "h5netcdf=" in theirs["/"].pop("_NCProperties")  # type: ignore[attr-defined]
    assert ours == theirs


def _no_space(*args):
    raise OSError(28, "No space left on device")


def _interrupt(*args):
    raise KeyboardInterrupt


@pytest.mark.parametrize(
    ("module", "name", "fault"),
    [
        (closed_loop_module, "closed_loop_netcdf", _no_space),  # making the file
        (closed_loop_module, "closed_loop_netcdf", _interrupt),  # Ctrl-C while making it
        (files, "write_bytes", _no_space),  # writing it: a full disk
    ],
)
def test_a_failing_write_leaves_no_file_and_the_old_one(tmp_path, monkeypatch, module, name, fault):
    # the NetCDF file is made in memory, written beside --out and moved onto it at the end
    out = tmp_path / "run.nc"
    out.write_bytes(b"old")
    monkeypatch.setattr(module, name, fault)
    case = EXAMPLES / "actuated_m1.toml"
    args = ["simulate", str(case), "--out", str(out), "--nodes", "11", "--time-step", "0.05"]
    try:
        status = main_cli(args)
    except KeyboardInterrupt:
        status = 130
    assert status != 0
    assert [p.name for p in tmp_path.iterdir()] == ["run.nc"]
    assert out.read_bytes() == b"old"


@pytest.mark.parametrize(
    ("times", "rule"),
    [
        ([0.0, 0.2, 0.1, 0.3], "strictly increasing"),
        ([0.0, 0.1, 0.1, 0.3], "strictly increasing"),
        ([0.0, np.nan, 0.2, 0.3], "finite"),
    ],
)
def test_inputs_with_bad_times_are_refused(times, rule):
    """np.interp would read unsorted or non-finite times silently wrong: refused instead."""
    actuated = _case("actuated_m1.toml", time_step=0.05)
    n_a = len(actuators(actuated.case.tail, actuated.actuation).names)
    with pytest.raises(ValueError, match=f"inputs: .*{rule}"):
        close_loop(actuated, inputs=(np.array(times), np.zeros((len(times), n_a))))

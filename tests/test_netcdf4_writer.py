"""tailload's NetCDF-4 writer against ``to_netcdf(engine="h5netcdf")``, object by object.

:func:`tailload.results.netcdf4_writer.netcdf4_bytes` must make the file h5netcdf makes
through xarray: both files are walked with h5py and every object (in link order), HDF5
type (string types: variable or fixed length, ASCII or UTF-8, padding), shape, chunking,
filter, fill value, data bit, attribute (in creation order, with its HDF5 type and
dataspace) and dimension-scale attachment (which variable's axis refers to which scale)
must be the same; ``_NCProperties`` may name another writer but keeps netCDF's
``version=2`` form. Both files must also read back identical with xarray and h5netcdf.
"""

from __future__ import annotations

import io
import tomllib
from dataclasses import replace
from pathlib import Path
from typing import Any

import h5netcdf
import h5py
import numpy as np
import pandas as pd
import pytest
import xarray as xr

from tailload.results import files
from tailload.results.netcdf4_writer import Unsupported, netcdf4_bytes

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

GRID = """
name = "small"
[base.tail]
[[base.tail.segments]]
length = 0.25
mass = 1.125
[[base.tail.segments]]
length = 0.25
mass = 1.125
[base.trajectory]
durations = [1.0, 1.0]
samples = 21
[[base.trajectory.segments]]
beta = [0.0, 6.0, 0.0]
[[base.trajectory.segments]]
beta = [0.0, -3.0, 0.0]

[parameters]
"tail.segments.0.length" = [0.2, 0.25, 0.3]
"trajectory.segments.1.beta.1" = [-3.0, 0.0, 3.0, 6.0]
[derived]
"tail.segments.1.length" = "0.5 - tail.segments.0.length"
"""

SAMPLED = GRID.replace(
    """[parameters]
"tail.segments.0.length" = [0.2, 0.25, 0.3]
"trajectory.segments.1.beta.1" = [-3.0, 0.0, 3.0, 6.0]""",
    """[design]
method = "lhs"
size = 7
seed = 3
[parameters]
"tail.segments.0.length" = { distribution = "uniform", low = 0.2, high = 0.3 }
"trajectory.segments.1.beta.1" = { distribution = "uniform", low = -3.0, high = 6.0 }""",
)


# -- the files, as h5py sees them --------------------------------------------------------

#: The writer lays files out as h5netcdf 1.9 does. Other versions of h5netcdf write a
#: variable's attributes in another order and not always the same ones (1.8 also gives
#: every variable a ``_Netcdf4Dimid``): with them the HDF5 attributes are not compared,
#: only the objects, their types, data and scales, and what xarray and h5netcdf read.
SAME_LAYOUT = h5netcdf.__version__.split(".")[:2] == ["1", "9"]


def _in_order(names: list[Any]) -> list[Any]:
    return names if SAME_LAYOUT else sorted(names, key=str)


def _type(t: Any) -> dict[str, Any]:
    """An HDF5 datatype, by what defines it."""
    out: dict[str, Any] = {"class": t.get_class(), "size": t.get_size()}
    if isinstance(t, h5py.h5t.TypeStringID):
        out.update(
            variable=t.is_variable_str(),
            cset=t.get_cset(),
            strpad=t.get_strpad(),
            size=t.get_size(),
        )
    elif isinstance(t, h5py.h5t.TypeAtomicID):
        out.update(order=t.get_order())
        if isinstance(t, h5py.h5t.TypeIntegerID):
            out.update(sign=t.get_sign())
        if isinstance(t, h5py.h5t.TypeFloatID):
            out.update(fields=t.get_fields(), ebias=t.get_ebias())
    elif isinstance(t, h5py.h5t.TypeCompoundID):
        out["members"] = [
            (t.get_member_name(i), t.get_member_offset(i), _type(t.get_member_type(i)))
            for i in range(t.get_nmembers())
        ]
    elif isinstance(t, h5py.h5t.TypeVlenID):
        out["base"] = _type(t.get_super())
    if t.get_class() == h5py.h5t.STRING and t.is_variable_str():
        out.pop("size")  # the size of a variable-length string type is a pointer's
    return out


def _name(f: h5py.File, ref: Any) -> str:
    return f[ref].name


def _value(f: h5py.File, key: str, value: Any) -> Any:
    """An attribute's value, comparable bit for bit (references by the names they point to)."""
    if key == "DIMENSION_LIST":
        return [[_name(f, r) for r in row] for row in value]
    if key == "REFERENCE_LIST":
        return [(_name(f, r), int(axis)) for r, axis in value]
    if isinstance(value, (str, bytes)):
        return value
    array = np.asarray(value)
    if array.dtype.kind == "O":
        return array.tolist()
    return (array.dtype.str, array.shape, array.tobytes())


def _attributes(f: h5py.File, obj: Any) -> list[tuple[Any, ...]]:
    rows = []
    for key in obj.attrs:  # creation order (the files track it)
        attr = obj.attrs.get_id(key)
        space = attr.get_space()
        value = _value(f, key, obj.attrs[key])
        if key == "_NCProperties":
            text = value.decode("ascii")
            assert text.startswith("version=2,") and len(text.split(",")) == 4, text
            kind = _type(attr.get_type())
            assert kind.pop("size") == len(text)  # fixed-length ASCII, as long as the text
            value = ("version=2,...", kind)
            rows.append((key, value, space.get_simple_extent_type()))
            continue
        rows.append(
            (
                key,
                _type(attr.get_type()),
                space.get_simple_extent_type(),
                space.get_simple_extent_dims(),
                value,
            )
        )
    return _in_order(rows)


def _creation(obj: Any) -> tuple[Any, ...]:
    plist = obj.id.get_create_plist()
    out: tuple[Any, ...] = (plist.get_attr_creation_order(), plist.get_attr_phase_change())
    if isinstance(obj, h5py.Group):
        out += (plist.get_link_creation_order(),)
    return out


def _dataset(f: h5py.File, d: h5py.Dataset) -> dict[str, Any]:
    plist = d.id.get_create_plist()
    filters = [plist.get_filter(i) for i in range(plist.get_nfilters())]
    out = {
        "type": _type(d.id.get_type()),
        "shape": d.shape,
        "maxshape": d.maxshape,
        "chunks": d.chunks,
        "layout": plist.get_layout(),
        "filters": filters,
        "fill_defined": plist.fill_value_defined(),
        "fill_time": plist.get_fill_time(),
        "alloc_time": plist.get_alloc_time(),
        "fillvalue": np.asarray(d.fillvalue).tobytes() if d.dtype.kind != "O" else d.fillvalue,
        "track_times": plist.get_obj_track_times(),
        "is_scale": h5py.h5ds.is_scale(d.id),
    }
    if d.dtype.kind == "O":
        out["data"] = d.asstr()[()].tolist() if d.shape else d.asstr()[()]
    else:
        out["data"] = d[()].tobytes() if d.size else b""
    out["scales"] = [[s.name for s in dim.values()] for dim in d.dims]
    return out


def layout(data: bytes | memoryview) -> list[tuple[Any, ...]]:
    """Every object of a file, depth first in link order, with all it holds."""
    rows: list[tuple[Any, ...]] = []
    with h5py.File(io.BytesIO(bytes(data)), "r") as f:
        rows.append(("/", "group", list(f), _creation(f), _attributes(f, f)))

        def walk(group: h5py.Group) -> None:
            for key in group:
                link = group.get(key, getlink=True)
                obj = group[key]
                kind = type(obj).__name__
                row: tuple[Any, ...] = (obj.name, kind, type(link).__name__, _creation(obj))
                if isinstance(obj, h5py.Dataset):
                    row += (_dataset(f, obj),)
                elif isinstance(obj, h5py.Group):
                    row += (list(obj),)
                rows.append(row + (_attributes(f, obj),))
                if isinstance(obj, h5py.Group):
                    walk(obj)

        walk(f)
    return rows


def assert_same_file(ours: bytes | memoryview, theirs: bytes | memoryview) -> None:
    mine, reference = layout(ours), layout(theirs)
    assert [r[0] for r in mine] == [r[0] for r in reference]  # the same objects, in link order
    for a, b in zip(mine, reference):
        if SAME_LAYOUT:
            assert a == b, a[0]
        else:  # without the attributes (the last item of each row)
            assert a[:-1] == b[:-1], a[0]
    opened = [
        xr.open_dataset(io.BytesIO(bytes(d)), engine="h5netcdf").load() for d in (ours, theirs)
    ]
    xr.testing.assert_identical(*opened)
    for name in opened[1].variables:
        enc = [{k: v for k, v in o[name].encoding.items() if k != "source"} for o in opened]
        assert str(enc[0]) == str(enc[1]), name
    with (
        h5netcdf.File(io.BytesIO(bytes(ours)), "r") as a,
        h5netcdf.File(io.BytesIO(bytes(theirs)), "r") as b,
    ):
        assert dict(a.dimensions.items()).keys() == dict(b.dimensions.items()).keys()
        assert {k: v.size for k, v in a.dimensions.items()} == {
            k: v.size for k, v in b.dimensions.items()
        }
        assert list(a.variables) == list(b.variables)
        for name in b.variables:
            va, vb = a.variables[name], b.variables[name]
            assert va.dimensions == vb.dimensions, name
            assert _in_order(list(va.attrs)) == _in_order(list(vb.attrs)), name
        assert _in_order(list(a.attrs)) == _in_order(list(b.attrs))


def check(ds: xr.Dataset) -> bytes:
    """Write with both writers and compare; returns tailload's file."""
    ours = bytes(netcdf4_bytes(ds))
    theirs = bytes(ds.to_netcdf(engine="h5netcdf"))
    assert_same_file(ours, theirs)
    return ours


# -- the datasets tailload writes --------------------------------------------------------
def _sweep_results(text: str, series: bool, tmp_path: Path) -> Any:
    from tailload.sweeps.design import generate_design, parse_sweep
    from tailload.sweeps.execution import compute_design

    design = generate_design(parse_sweep(tomllib.loads(text)))
    return compute_design(design, parts_dir=tmp_path / "parts", workers=1, series=series)


def _sweep(text: str, series: bool, tmp_path: Path) -> xr.Dataset:
    return _sweep_results(text, series, tmp_path).to_dataset()


@pytest.mark.parametrize("series", [False, True], ids=["metrics", "series"])
@pytest.mark.parametrize("text", [SAMPLED, GRID], ids=["sampled", "grid"])
def test_sweep_results(text, series, tmp_path):
    results = _sweep_results(text, series, tmp_path)
    ds = results.to_dataset()
    assert ("sample" in ds.dims) == series
    theirs = check(ds)
    assert bytes(files.dataset_bytes(ds)) == bytes(netcdf4_bytes(ds))  # the one used
    # the command's file, from the arrays without xarray: the same file
    assert_same_file(results.netcdf_bytes(), theirs)
    if "lhs" not in text:  # a grid: a dimension per parameter, its values the coordinate
        assert list(ds.sizes.items())[:2] == [
            ("tail.segments.0.length", 3),
            ("trajectory.segments.1.beta.1", 4),
        ]


def test_sweep_results_the_writer_refuses_go_through_xarray(tmp_path, monkeypatch):
    """Arrays the plain writer refuses, and a machine without h5netcdf, still get a file
    (xarray's)."""
    from tailload.results import netcdf4_writer

    results = _sweep_results(SAMPLED, False, tmp_path)
    theirs = bytes(files.dataset_bytes(results.to_dataset()))

    def refuse(variables, attrs):
        raise Unsupported("something new")

    monkeypatch.setattr(netcdf4_writer, "arrays_bytes", refuse)
    assert bytes(results.netcdf_bytes()) == theirs
    monkeypatch.setattr(files, "netcdf_engine", lambda: "scipy")
    nc3 = bytes(results.netcdf_bytes())
    assert nc3.startswith(b"CDF")  # NetCDF-3, scipy's
    with xr.open_dataset(io.BytesIO(nc3), engine="scipy") as back:
        xr.testing.assert_identical(back.load(), xr.open_dataset(io.BytesIO(theirs)).load())


@pytest.mark.parametrize(
    "storage",
    [{}, {"dtype": "float32", "compression": 4}, {"compression": 1, "time_stride": 3}],
    ids=["float64", "float32-zlib", "zlib-stride"],
)
def test_run_results_with_internal_loads(storage):
    from tailload.cases.tail_case import parse_case
    from tailload.results.solution import InternalStorage, default_arc_lengths, solve

    table = tomllib.loads((EXAMPLES / "m4.toml").read_text())
    table["trajectory"]["samples"] = 61
    case = parse_case(table)
    solution = solve(
        case, arc_lengths=default_arc_lengths(case, 9), storage=InternalStorage(**storage)
    )
    ds = solution.to_dataset()
    if storage.get("compression"):
        assert any(v.encoding.get("zlib") for v in ds.variables.values())
    theirs = check(ds)
    # the command's file, from the arrays without xarray (float32 and zlib included)
    assert_same_file(files.solution_bytes(solution), theirs)
    with h5py.File(io.BytesIO(bytes(files.solution_bytes(solution))), "r") as f:
        stored = f["internal_force"]
        assert stored.dtype == np.dtype(storage.get("dtype", "float64"))
        assert stored.compression == ("gzip" if storage.get("compression") else None)
        assert f["base_force"].dtype == np.float64


def test_run_results_without_h5netcdf_go_through_xarray(monkeypatch):
    """A machine without h5netcdf still gets the run's file: scipy's NetCDF-3 of the dataset."""
    from tailload.cases.tail_case import parse_case
    from tailload.results.solution import InternalStorage, default_arc_lengths, solve

    table = tomllib.loads((EXAMPLES / "m4.toml").read_text())
    table["trajectory"]["samples"] = 21
    case = parse_case(table)
    solution = solve(case, arc_lengths=default_arc_lengths(case, 5), storage=InternalStorage())
    monkeypatch.setattr(files, "netcdf_engine", lambda: "scipy")
    nc3 = bytes(files.solution_bytes(solution))
    assert nc3.startswith(b"CDF")
    with xr.open_dataset(io.BytesIO(nc3), engine="scipy") as back:
        xr.testing.assert_allclose(back.load(), solution.to_dataset(), rtol=0, atol=0)


def test_closed_loop_results():
    """Both ways ``tailload simulate`` can write its file: through xarray's pipeline and from
    its plain arrays (floats, int8 flags, text coordinates), the file xarray writes."""
    from tailload.cases.actuated_case import load_actuated_case
    from tailload.results.closed_loop import close_loop, closed_loop_dataset, closed_loop_netcdf

    actuated = load_actuated_case(EXAMPLES / "actuated_m1.toml")
    settings = replace(actuated.simulation, nodes=7, time_step=0.1)
    result = close_loop(replace(actuated, simulation=settings))
    ds = closed_loop_dataset(result)
    assert {ds[v].dtype.kind for v in ds.variables} == {"f", "i", "U"}
    xarrays = check(ds)
    assert_same_file(closed_loop_netcdf(result), xarrays)


# -- what else the writer must get right -------------------------------------------------
def mixed() -> xr.Dataset:
    """Several dimensions, coordinates before and after the data, NaNs, every attribute
    and variable type the writer takes, CF-encoded times, encodings."""
    rng = np.random.default_rng(1)
    x = np.linspace(0.0, 1.0, 5)
    grid = rng.standard_normal((5, 4))
    grid[1, 2] = np.nan
    data = {
        "grid": (("x", "y"), grid, {"units": "N", "long_name": "a grid", "flag": np.int8(3)}),
        "counts": ("x", np.arange(5, dtype=np.int32), {"levels": [1, 2, 3]}),
        "small": ("y", np.array([1, -2, 3, 4], dtype=np.int8)),
        "unsigned": ("y", np.array([1, 2, 3, 4], dtype=np.uint16)),
        "single": (("y", "z"), rng.standard_normal((4, 3)).astype(np.float32)),
        "noscale": (("z", "w"), rng.standard_normal((3, 2))),
        "w": (("x", "w"), rng.standard_normal((5, 2)), {"long_name": "named as a dimension"}),
        "flags": ("x", np.array([True, False, True, True, False])),
        "names": ("y", np.array(["a", "bb", "ccc", "é"])),
        "scalar": ((), 2.5, {"units": "s"}),
        "integer_scalar": ((), np.int64(7)),
        "times": ("t", pd.date_range("2026-01-01", periods=3, freq="h")),
        "durations": ("t", pd.to_timedelta([1, 2, 3], unit="s")),
        "packed": (
            ("x", "y"),
            grid,
            {"long_name": "chunked, shuffled, compressed"},
        ),
    }
    coords = {
        "x": ("x", x, {"units": "m", "long_name": "position"}),
        "label": ("y", ["p", "q", "r", "s"]),
        "z": ("z", np.array([10, 20, 30])),
    }
    ds = xr.Dataset(data, coords=coords)
    ds = ds.assign_coords(y=("y", np.array([0.5, 1.5, 2.5, 3.5]), {"units": "rad"}))
    ds["late"] = ("y", np.array([np.nan, 1.0, np.nan, 2.0]), {"_FillValue": -999.0})
    ds["packed"].encoding.update(zlib=True, complevel=6, shuffle=True, chunksizes=(2, 2))
    ds["checked"] = (("z",), np.array([1.0, 2.0, 3.0]))
    ds["checked"].encoding.update(fletcher32=True, dtype="float32")
    ds["single"].encoding.update(compression="gzip", compression_opts=2)
    ds["grid"].encoding["_FillValue"] = None  # no fill value
    ds.attrs.update(
        title="mixed",
        count=3,
        ratio=0.25,
        vector=np.array([1.0, 2.0]),
        items=[1, 2],
        zero_d=np.array(4.5),
        text_unicode="ü",
        numpy_int=np.int32(5),
    )
    return ds


def test_several_dimensions_coordinates_nans_and_attribute_types():
    check(mixed())


def test_coordinates_first_and_dimensions_without_coordinates():
    ds = xr.Dataset(
        {"b": (("u", "v"), np.ones((2, 3))), "a": ("u", [1.0, np.nan])},
        coords={"u": [5, 6]},
    )
    reordered = xr.Dataset(coords={"u": [5, 6]}).assign(b=ds["b"], a=ds["a"])
    check(ds)
    check(reordered)
    check(xr.Dataset({"only": ("n", np.arange(3.0))}))
    check(xr.Dataset(attrs={"title": "empty"}))


def _unsupported() -> list[tuple[str, xr.Dataset]]:
    base = xr.Dataset({"a": ("x", np.arange(3.0))})
    unlimited = base.copy()
    unlimited.encoding["unlimited_dims"] = {"x"}
    lzf = base.copy(deep=True)
    lzf["a"].encoding["compression"] = "lzf"
    return [
        ("unlimited", unlimited),
        ("complex", xr.Dataset({"c": ("x", np.array([1 + 2j, 3j]))})),
        ("lzf", lzf),
        ("bytes attribute", base.assign_attrs(raw=b"abc")),
        ("string list attribute", base.assign_attrs(names=["a", "b"])),
        ("empty dimension", xr.Dataset({"e": ("x", np.zeros(0))})),
        ("fixed strings", xr.Dataset({"s": ("x", np.array([b"ab", b"c"]))})),
    ]


@pytest.mark.parametrize("case", _unsupported(), ids=lambda c: c[0])
def test_what_it_does_not_write_goes_to_h5netcdf(case):
    name, ds = case
    with pytest.raises(Unsupported):
        netcdf4_bytes(ds)
    try:
        expected = bytes(ds.to_netcdf(engine="h5netcdf"))
    except Exception as exc:  # noqa: BLE001 - then dataset_bytes must fail alike
        with pytest.raises(type(exc)):
            files.dataset_bytes(ds)
        return
    got = bytes(files.dataset_bytes(ds))
    assert layout(got) == layout(expected)
    assert b"h5netcdf=" in got  # h5netcdf's _NCProperties: its file, not ours


def test_invalid_names_and_attributes_are_refused_as_by_to_netcdf():
    for ds in (
        xr.Dataset({"a": ("x", [1.0])}, attrs={"bad": {"a": 1}}),
        xr.Dataset({"a": ("x", [1.0])}, attrs={"": 1}),
    ):
        with pytest.raises((TypeError, ValueError)) as theirs:
            ds.to_netcdf(engine="h5netcdf")
        with pytest.raises(type(theirs.value)):
            netcdf4_bytes(ds)


def test_the_file_names_this_writer():
    with h5py.File(io.BytesIO(bytes(netcdf4_bytes(mixed()))), "r") as f:
        props = f.attrs["_NCProperties"].decode()
    assert props.startswith("version=2,tailload=")
    assert f"hdf5={h5py.version.hdf5_version}" in props


# -- plain arrays: the sweep's part files ----------------------------------------------------
def _part_dataset(a: int, b: int, series: bool) -> tuple[dict[str, Any], xr.Dataset]:
    """A sweep part as plain arrays and as the dataset tailload used to write of it."""
    from tailload.results.netcdf4_writer import Variable

    rng = np.random.default_rng(a)
    metrics = rng.standard_normal((b - a, 5))
    metrics[0, 1] = np.nan
    arrays: dict[str, Any] = {"metrics": (("case", "metric"), metrics)}
    if series:
        arrays["time"] = (("case", "sample"), np.tile(np.linspace(0, 1, 4), (b - a, 1)))
        arrays["series"] = (("case", "sample", "series"), rng.standard_normal((b - a, 4, 18)))
    attrs = {"start": a, "stop": b, "fingerprint": "f" * 64}
    ds = xr.Dataset(arrays, coords={"case": np.arange(a, b)}, attrs=attrs)
    variables = {k: Variable(dims, values) for k, (dims, values) in arrays.items()}
    variables["case"] = Variable(("case",), np.arange(a, b, dtype=np.int64))
    return {"variables": variables, "attrs": attrs}, ds


@pytest.mark.parametrize("series", [False, True])
def test_plain_arrays_give_the_file_xarray_writes(series):
    from tailload.results.netcdf4_writer import arrays_bytes

    plain, ds = _part_dataset(40, 47, series)
    assert_same_file(
        arrays_bytes(plain["variables"], plain["attrs"]), ds.to_netcdf(engine="h5netcdf")
    )


def test_plain_arrays_refuse_what_they_do_not_write():
    from tailload.results.netcdf4_writer import Variable, arrays_bytes

    for variables, message in (
        ({"a": Variable(("x",), np.zeros(2, bool))}, "not numbers or text"),
        ({"a": Variable(("x",), np.zeros(2, complex))}, "not numbers or text"),
        ({"x": Variable(("x",), np.array([b"a", b"b"]))}, "not numbers or text"),
        ({"a": Variable(("x",), np.zeros(2, ">f8"))}, "not numbers or text"),
        ({"a": Variable(("x", "y"), np.zeros(2))}, "2 dimensions for 1 axes"),
        (
            {"a": Variable(("x",), np.zeros(2)), "b": Variable(("x",), np.zeros(3))},
            "dimension 'x' of size 3, not 2",
        ),
    ):
        with pytest.raises(ValueError, match=message):
            arrays_bytes(variables, {})
    for variable, message in (
        (Variable(("x",), np.zeros(2), encoding={"scale_factor": 2.0}), "encoding scale_factor"),
        (Variable(("x",), np.zeros(2), encoding={"dtype": "int16"}), "float64 stored as"),
        (Variable(("x",), np.arange(2), encoding={"dtype": "float32"}), "int64 stored as"),
    ):
        with pytest.raises(Unsupported, match=message):
            arrays_bytes({"a": variable}, {})


def test_plain_arrays_stored_as_float32_and_compressed_as_xarray_stores_them():
    from tailload.results.netcdf4_writer import Variable, arrays_bytes

    values = np.random.default_rng(3).standard_normal((5, 4))
    values[1, 2] = np.nan
    for encoding in (
        {"dtype": "float32"},
        {"zlib": True, "complevel": 3},
        {"dtype": "float32", "zlib": True, "complevel": 9},
    ):
        ds = xr.Dataset({"a": (("x", "y"), values)}, coords={"x": np.arange(5.0)})
        ds["a"].encoding.update(encoding)
        plain = {
            "a": Variable(("x", "y"), values, encoding=encoding),
            "x": Variable(("x",), np.arange(5.0)),
        }
        assert_same_file(arrays_bytes(plain, {}), ds.to_netcdf(engine="h5netcdf"))


@pytest.mark.parametrize("series", [False, True])
def test_sweep_parts_are_the_files_xarray_wrote(series, tmp_path):
    """A sweep's part file, written with h5py from the chunk's arrays, against the dataset
    tailload built of the chunk and wrote with xarray before."""
    from tailload.sweeps.execution import _write_part

    plain, _ = _part_dataset(8, 12, series)
    result: dict[str, Any] = {"start": 8, "stop": 12}
    result.update({k: v.data for k, v in plain["variables"].items() if k != "case"})
    path = _write_part(tmp_path, result, "f" * 64)
    assert path.name == "cases-00000008-00000012.nc"
    data: dict[str, Any] = {"metrics": (("case", "metric"), result["metrics"])}
    if series:
        data["time"] = (("case", "sample"), result["time"])
        data["series"] = (("case", "sample", "series"), result["series"])
    before = xr.Dataset(
        data,
        coords={"case": np.arange(8, 12)},
        attrs={"start": 8, "stop": 12, "fingerprint": "f" * 64},
    )
    assert_same_file(path.read_bytes(), before.to_netcdf(engine="h5netcdf"))


def test_netcdf_c_reads_both_files_alike():
    """netCDF-C (through the netCDF4 package, when installed) sees the same dimensions,
    variable numbers, types, chunking, filters, attributes and data in both files."""
    netCDF4 = pytest.importorskip("netCDF4")

    def describe(data: bytes) -> list[Any]:
        out: list[Any] = []
        with netCDF4.Dataset("inmemory.nc", memory=data) as d:
            out.append([(k, len(v), v.isunlimited()) for k, v in d.dimensions.items()])
            out.append([(k, repr(d.getncattr(k))) for k in d.ncattrs()])
            for name, v in d.variables.items():
                v.set_auto_maskandscale(False)
                values = v[...]
                out.append(
                    (
                        name,
                        v._varid,
                        v.dimensions,
                        str(v.dtype),
                        v.chunking(),
                        v.filters(),
                        [(k, repr(v.getncattr(k))) for k in v.ncattrs()],
                        repr(values) if v.dtype is str else np.asarray(values).tobytes(),
                    )
                )
        return out

    _, part = _part_dataset(0, 4, True)
    for ds in (mixed(), part):
        assert describe(bytes(netcdf4_bytes(ds))) == describe(
            bytes(ds.to_netcdf(engine="h5netcdf"))
        )


def test_a_failure_of_the_writer_falls_back_to_h5netcdf(monkeypatch):
    """Whatever goes wrong in tailload's writer (here: internals of another xarray that
    no longer take the same arguments), ``dataset_bytes`` returns h5netcdf's file."""
    from tailload.results import netcdf4_writer

    def broken(ds):
        raise TypeError("_get_datatype() got an unexpected keyword argument")

    monkeypatch.setattr(netcdf4_writer, "netcdf4_bytes", broken)
    ds = mixed()
    got = bytes(files.dataset_bytes(ds))
    assert b"h5netcdf=" in got
    assert layout(got) == layout(bytes(ds.to_netcdf(engine="h5netcdf")))

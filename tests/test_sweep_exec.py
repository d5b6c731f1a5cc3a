"""Sweep execution: independence of chunking and workers, resume after an interruption,
a Dask LocalCluster, series output, the command line and plots."""

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from tailload import base_loading
from tailload.cases.tail_case import parse_case
from tailload.cli import main_cli
from tailload.sweeps.design import SweepError, generate_design, parse_sweep, validate_design
from tailload.sweeps.execution import parts_directory, plan_chunks, run_design
from tailload.sweeps.metrics import SERIES

SWEEP = """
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
samples = 41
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


@pytest.fixture(scope="module")
def design():
    d = generate_design(parse_sweep(tomllib.loads(SWEEP)))
    validate_design(d)
    return d


@pytest.fixture(scope="module")
def reference(design, tmp_path_factory):
    """Serial, one case per chunk: the baseline every other run must equal exactly."""
    return run_design(design, parts_dir=tmp_path_factory.mktemp("ref") / "p", workers=1, chunk=1)


def assert_identical(a: xr.Dataset, b: xr.Dataset) -> None:
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    xr.testing.assert_identical(a, b)


@pytest.mark.parametrize("shared", [False, True])
def test_table_patcher_equals_apply_values(shared):
    """Rows after the first write at the recorded places: the same tables as walking every
    path (integers, whole arrays, an element of an array set whole just before, auxiliary
    names skipped), and the same error for a non-integral sample count. Shared, the
    tables and arrays written to are new and the others the base's own."""
    from tailload.sweeps.design import TablePatcher, apply_values

    base = tomllib.loads(SWEEP.split("[parameters]")[0].replace("[base.", "["))
    paths = (
        "trajectory.samples",
        "theta",
        "trajectory.durations",
        "trajectory.durations.1",
        "tail.segments.0.length",
        "trajectory.segments.1.beta.1",
    )
    rng = np.random.default_rng(3)
    rows = np.column_stack([rng.integers(2, 500, 20), rng.normal(size=(20, 5))])
    patch = TablePatcher(base, paths, shared=shared)
    for i, row in enumerate(rows):
        table = patch(row)
        assert table == apply_values(base, paths, row)
        assert isinstance(table["trajectory"]["samples"], int)
        written = [
            (table, base),
            (table["tail"], base["tail"]),
            (table["tail"]["segments"], base["tail"]["segments"]),
            (table["tail"]["segments"][0], base["tail"]["segments"][0]),
            (table["trajectory"], base["trajectory"]),
            (table["trajectory"]["durations"], base["trajectory"]["durations"]),
            (table["trajectory"]["segments"][1], base["trajectory"]["segments"][1]),
            (table["trajectory"]["segments"][1]["beta"], base["trajectory"]["segments"][1]["beta"]),
        ]
        assert all(mine is not theirs for mine, theirs in written)
        kept = (table["trajectory"]["segments"][0], base["trajectory"]["segments"][0])
        assert (kept[0] is kept[1]) == (shared and i > 0)  # the first row walks a deep copy
    assert base == tomllib.loads(SWEEP.split("[parameters]")[0].replace("[base.", "["))
    bad = rows[0].copy()
    bad[0] = 40.5
    with pytest.raises(SweepError, match=r"parameters.trajectory.samples: must be an integer"):
        patch(bad)
    with pytest.raises(SweepError, match=r"parameters.trajectory.samples: must be an integer"):
        apply_values(base, paths, bad)


def test_plan_chunks():
    assert plan_chunks(7, 3) == [(0, 3), (3, 6), (6, 7)]
    assert plan_chunks(10, 4, done=[(2, 5), (7, 8)]) == [(0, 2), (5, 7), (8, 10)]
    assert plan_chunks(3, 5, done=[(0, 3)]) == []


def test_grid_dataset(design, reference):
    ds = reference
    assert ds.sizes == {"tail.segments.0.length": 3, "trajectory.segments.1.beta.1": 4}
    assert ds["tail.segments.0.length"].attrs["units"] == "m"
    assert ds["tail.segments.1.length"].attrs["role"] == "derived"
    assert ds["my_peak"].attrs["units"] == "N m" and ds["my_peak"].attrs["role"] == "metric"
    np.testing.assert_allclose(ds["tail.segments.1.length"].values[:, 0], [0.3, 0.25, 0.2])
    # one case checked against a direct call of the engine
    case = parse_case(design.table(6))  # L1 = 0.25 (row 1), beta2 = 3 (column 2)
    b = base_loading(case.tail, case.trajectory, case.times())
    got = ds["my_min"].sel({"tail.segments.0.length": 0.25, "trajectory.segments.1.beta.1": 3.0})
    assert float(got) == pytest.approx(b.total.moment[:, 1].min(), rel=1e-13)


def test_independent_of_chunks_and_workers(design, reference, tmp_path):
    for workers, chunk in ((1, 5), (2, 1), (2, 4), (3, 12)):
        ds = run_design(
            design, parts_dir=tmp_path / f"p{workers}{chunk}", workers=workers, chunk=chunk
        )
        assert_identical(ds, reference)
        assert not (tmp_path / f"p{workers}{chunk}").exists()  # parts removed after success


class Stop(Exception):
    pass


@pytest.mark.parametrize("series", [False, True])
def test_resume_after_interruption(design, reference, tmp_path, series):
    parts = tmp_path / "parts"

    def kill_after_two(count):
        if count == 2:
            raise Stop

    with pytest.raises(Stop):
        run_design(
            design, parts_dir=parts, workers=2, chunk=3, on_chunk=kill_after_two, series=series
        )
    stored = sorted(p.name for p in parts.glob("cases-*.nc"))
    assert len(stored) >= 2
    # without --resume the unfinished parts are an error, not silently overwritten
    with pytest.raises(SweepError, match="--resume"):
        run_design(design, parts_dir=parts, workers=1, series=series)
    seen = []
    ds = run_design(
        design,
        parts_dir=parts,
        workers=1,
        chunk=2,
        resume=True,
        series=series,
        progress=lambda done, total: seen.append(done),
    )
    assert seen[0] >= 6 and seen[-1] == design.n_cases  # finished cases were not recomputed
    if series:
        assert_identical(
            ds, run_design(design, parts_dir=tmp_path / "fresh", workers=1, series=True)
        )
        ds = ds.drop_vars([v for v in ds.data_vars if ds[v].attrs["role"] == "series"])
    assert_identical(ds, reference)


def test_resume_refuses_a_changed_design(design, tmp_path):
    parts = tmp_path / "parts"

    def stop(count):
        raise Stop

    with pytest.raises(Stop):
        run_design(design, parts_dir=parts, workers=1, chunk=4, on_chunk=stop)
    other = generate_design(parse_sweep(tomllib.loads(SWEEP.replace("0.3]", "0.31]"))))
    with pytest.raises(SweepError, match="the design changed"):
        run_design(other, parts_dir=parts, workers=1, resume=True)
    with pytest.raises(SweepError, match="--series changed"):
        run_design(design, parts_dir=parts, workers=1, resume=True, series=True)


PART_ARRAYS = ("metrics", "time", "series")


def _interrupted(design, parts, series):
    """Parts of a sweep stopped after its first two chunks (of 3 cases)."""

    def stop_after_two(count):
        if count == 2:
            raise Stop

    with pytest.raises(Stop):
        run_design(
            design, parts_dir=parts, workers=1, chunk=3, on_chunk=stop_after_two, series=series
        )
    stored = sorted(parts.glob("cases-*.nc"))
    assert [p.name for p in stored] == ["cases-00000000-00000003.nc", "cases-00000003-00000006.nc"]
    return stored


@pytest.mark.parametrize("series", [False, True])
def test_parts_are_the_netcdf_files_xarray_wrote_and_those_resume(
    design, reference, tmp_path, series
):
    """A part is the file earlier versions wrote with xarray (read back identical, and
    written in the same HDF5 layout: tests/test_netcdf4_writer.py); parts written by xarray,
    as by those versions, are resumed from as well."""
    parts = tmp_path / "parts"
    for path in _interrupted(design, parts, series):
        with xr.open_dataset(path, engine="h5netcdf") as part:
            part = part.load()
        a, b = part.attrs["start"], part.attrs["stop"]
        assert part.attrs["fingerprint"] == design.fingerprint()
        np.testing.assert_array_equal(part["case"], np.arange(a, b))
        assert part["metrics"].dims == ("case", "metric") and part["metrics"].dtype == np.float64
        if series:
            assert part["series"].dims == ("case", "sample", "series")
            assert part["time"].dims == ("case", "sample")
        old = xr.Dataset(  # as _write_part built it ("series", named as a dimension, reads
            # back as a coordinate)
            {k: (part[k].dims, part[k].values) for k in PART_ARRAYS if k in part.variables},
            coords={"case": np.arange(a, b)},
            attrs={"start": a, "stop": b, "fingerprint": design.fingerprint()},
        )
        path.write_bytes(bytes(old.to_netcdf(engine="h5netcdf")))  # as xarray wrote it
    ds = run_design(design, parts_dir=parts, workers=1, resume=True, series=series)
    if series:
        fresh = run_design(design, parts_dir=tmp_path / "fresh", workers=1, series=True)
        assert_identical(ds, fresh)
        xr.testing.assert_identical(ds, fresh)
        ds = ds.drop_vars([v for v in ds.data_vars if ds[v].attrs["role"] == "series"])
    assert_identical(ds, reference)


def _rewrite(path, **change):
    """Write a part again with some of its arrays or attributes changed."""
    from tailload.results.netcdf4_writer import Variable, arrays_bytes

    with xr.open_dataset(path, engine="h5netcdf") as part:
        part = part.load()
    arrays = {k: (part[k].dims, part[k].values) for k in PART_ARRAYS if k in part.variables}
    attrs = dict(part.attrs)
    case = part["case"].values
    for key, value in change.items():
        if key in attrs:
            attrs[key] = value
        elif key == "case":
            case = value
        elif value is None:
            del arrays[key]
        else:
            arrays[key] = (arrays[key][0], value)
    variables = {k: Variable(dims, values) for k, (dims, values) in arrays.items()}
    variables["case"] = Variable(("case",), case)
    path.write_bytes(bytes(arrays_bytes(variables, attrs)))


@pytest.mark.parametrize(
    "change, message",
    [
        ({"start": 1}, "does not hold cases 0 to 2 as its name says"),
        ({"stop": 4}, "does not hold cases 0 to 2 as its name says"),
        ({"case": np.array([0, 1, 5])}, "does not hold cases 0 to 2 as its name says"),
        ({"metrics": np.zeros((3, 2))}, "does not hold cases 0 to 2 as its name says"),
        ({"metrics": None}, "does not hold cases 0 to 2 as its name says"),
        ({"series": None}, "does not hold cases 0 to 2 as its name says"),
        ({"time": None}, "does not hold cases 0 to 2 as its name says"),
        ({"series": np.zeros((3, 41, 17))}, "does not hold cases 0 to 2 as its name says"),
        ({"fingerprint": "0" * 64}, "holds cases of another sweep"),
    ],
)
def test_resume_refuses_a_part_that_is_not_what_its_name_says(design, tmp_path, change, message):
    parts = tmp_path / "parts"
    first, _ = _interrupted(design, parts, series=True)
    _rewrite(first, **change)
    with pytest.raises(SweepError, match=message) as err:
        run_design(design, parts_dir=parts, workers=1, resume=True, series=True)
    assert "it is not assembled" in str(err.value) and first.name in str(err.value)


@pytest.mark.parametrize("content", [b"", b"not a part", b"\x89HDF\r\n\x1a\n" + b"\0" * 100])
def test_resume_refuses_an_unreadable_part(design, tmp_path, content):
    parts = tmp_path / "parts"
    _, second = _interrupted(design, parts, series=False)
    second.write_bytes(content)
    with pytest.raises(SweepError, match="cannot be read as a part") as err:
        run_design(design, parts_dir=parts, workers=1, resume=True)
    assert second.name in str(err.value) and "it is not assembled" in str(err.value)


def test_the_sweep_process_loads_no_xarray_while_it_computes(tmp_path):
    """Parts are written with h5py alone: xarray (about 2 s to import with h5netcdf) is
    loaded only to build the result once every chunk is done."""
    code = f"""
import sys, tomllib
from tailload.sweeps.design import generate_design, parse_sweep
from tailload.sweeps.execution import run_design
design = generate_design(parse_sweep(tomllib.loads({SWEEP!r})))
seen = []
run_design(design, parts_dir={str(tmp_path / "p")!r}, workers=1, chunk=4,
           on_chunk=lambda n: seen.append(sorted(m for m in ("xarray", "h5netcdf") if m in sys.modules)))
print(seen, "xarray" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split("]] ")[1].strip() == "True", out.stdout
    assert out.stdout.startswith("[[], [], []] "), out.stdout


def test_the_sweep_command_writes_its_file_without_xarray(tmp_path):
    """Without ``--table`` the command makes its file from the arrays (h5py alone; the
    writer's imports while workers validate leave xarray out too); with one, through
    xarray and pandas. Both files hold the dataset of ``run_design``."""
    sweep = tmp_path / "s.toml"
    sweep.write_text(SWEEP)
    code = f"""
import sys
from tailload.cli import main_cli
from tailload.results.files import import_writers
import_writers(with_xarray=False)
print("h5py" in sys.modules, "xarray" in sys.modules)
args = ["sweep", {str(sweep)!r}, "--out", sys.argv[1], "--workers", "1"] + sys.argv[2:]
assert main_cli(args) == 0
print("xarray" in sys.modules)
"""
    for out, extra, loaded in (
        ("plain.nc", [], "False"),
        ("table.nc", ["--table", "t.csv"], "True"),
    ):
        ran = subprocess.run(
            [sys.executable, "-c", code, str(tmp_path / out), *extra],
            capture_output=True,
            text=True,
            check=True,
            cwd=tmp_path,
        )
        assert ran.stdout.split() == ["True", "False", loaded], ran.stdout
    design = generate_design(parse_sweep(tomllib.loads(SWEEP)))
    ref = run_design(design, parts_dir=tmp_path / "ref", workers=1)
    for out in ("plain.nc", "table.nc"):
        with xr.open_dataset(tmp_path / out) as ds:
            xr.testing.assert_identical(ds.load(), ref)
    assert (tmp_path / "t.csv").read_text().count("\n") == design.n_cases + 1


def test_dask_local_cluster(design, reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        ds = run_design(
            design, parts_dir=tmp_path / "p", chunk=2, scheduler=cluster.scheduler_address
        )
        with distributed.Client(cluster) as client:  # a connected client works as well
            ds2 = run_design(design, parts_dir=tmp_path / "q", chunk=5, scheduler=client)
        sweep = tmp_path / "s.toml"  # and the command line, address from [execution]
        sweep.write_text(
            SWEEP + f'\n[execution]\nscheduler = "{cluster.scheduler_address}"\nchunk = 4\n'
        )
        assert main_cli(["sweep", str(sweep), "--out", str(tmp_path / "r.nc")]) == 0
    assert_identical(ds, reference)
    assert_identical(ds2, reference)
    with xr.open_dataset(tmp_path / "r.nc") as ds3:
        assert_identical(ds3.load(), reference)


def test_series(design, reference, tmp_path):
    ds = run_design(design, parts_dir=tmp_path / "p", workers=2, chunk=5, series=True)
    assert ds["fx"].dims == ("tail.segments.0.length", "trajectory.segments.1.beta.1", "sample")
    assert ds["my_inr"].attrs["units"] == "N m"
    case = parse_case(design.table(7))
    b = base_loading(case.tail, case.trajectory, case.times())
    direct = np.column_stack(
        [
            b.total.force,
            b.total.moment,
            b.gravity.force,
            b.gravity.moment,
            b.inertia.force,
            b.inertia.moment,
        ]
    )
    got = np.stack([ds[name].values.reshape(design.n_cases, -1)[7] for name in SERIES], axis=1)
    np.testing.assert_allclose(got, direct, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(ds["time"].values.reshape(design.n_cases, -1)[7], case.times())
    for name in reference.data_vars:  # metrics unchanged by --series
        np.testing.assert_array_equal(ds[name].values, reference[name].values)


# -- command line ---------------------------------------------------------------------------
def test_cli_sweep_table_and_plots(tmp_path, reference, capsys):
    sweep = tmp_path / "s.toml"
    sweep.write_text(SWEEP)
    out = tmp_path / "r.nc"
    assert (
        main_cli(
            [
                "sweep",
                str(sweep),
                "--out",
                str(out),
                "--table",
                str(tmp_path / "r.csv"),
                "--workers",
                "2",
                "--chunk",
                "4",
            ]
        )
        == 0
    )
    with xr.open_dataset(out) as ds:
        assert_identical(ds.load(), reference)
    import pandas as pd

    table = pd.read_csv(tmp_path / "r.csv")
    assert len(table) == 12 and "my_grv_range_pct" in table and "tail.segments.1.length" in table
    row = table[
        (table["tail.segments.0.length"] == 0.3) & (table["trajectory.segments.1.beta.1"] == 6.0)
    ]
    assert float(row["joint1_moment_peak"].iloc[0]) == float(
        reference["joint1_moment_peak"].sel(
            {"tail.segments.0.length": 0.3, "trajectory.segments.1.beta.1": 6.0}
        )
    )
    assert (
        main_cli(
            [
                "sweep",
                str(sweep),
                "--out",
                str(tmp_path / "r2.nc"),
                "--table",
                str(tmp_path / "r.parquet"),
                "--workers",
                "1",
            ]
        )
        == 0
    )
    pd.testing.assert_frame_equal(
        pd.read_parquet(tmp_path / "r.parquet"), table, check_exact=True, check_dtype=False
    )  # CSV reads -3.0 as -3
    assert not parts_directory(out).exists()
    # plots: heat map over the two grid dimensions, a line over one, a Pareto view
    for extra, name in (
        (["--metric", "my_peak"], "heat.png"),
        (["--metric", "joint1_moment_peak", "--x", "trajectory.segments.1.beta.1"], "line.png"),
        (
            [
                "--metric",
                "my_peak",
                "--x",
                "tail.segments.0.length",
                "--at",
                "trajectory.segments.1.beta.1=3",
            ],
            "line1.png",
        ),
        (["--pareto", "my_inr_peak", "joint1_moment_peak"], "pareto.png"),
    ):
        assert main_cli(["plot", str(out), *extra, "--out", str(tmp_path / name)]) == 0
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    capsys.readouterr()
    assert (
        main_cli(["plot", str(out), "--metric", "my_peek", "--out", str(tmp_path / "x.png")]) == 2
    )
    assert "--metric: unknown metric 'my_peek'" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


def test_cli_errors_before_any_work(tmp_path, capsys):
    sweep = tmp_path / "bad.toml"
    sweep.write_text(
        SWEEP.replace(
            '"tail.segments.0.length" = [0.2, 0.25, 0.3]', '"tail.segments.0.length" = [0.2, 0.6]'
        )
    )
    out = tmp_path / "r.nc"
    assert main_cli(["sweep", str(sweep), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(
        "tailload: error: bad.toml: design 4 (tail.segments.0.length=0.6, "
        "trajectory.segments.1.beta.1=-3, tail.segments.1.length=-0.1): "
        "tail.segments[1].length:"
    ), err
    assert not out.exists() and not parts_directory(out).exists()
    # an empty parameter table is refused (it used to vanish and the sweep ran without it)
    empty = tmp_path / "empty.toml"
    beta = '"trajectory.segments.1.beta.1" = [-3.0, 0.0, 3.0, 6.0]\n'
    empty.write_text(SWEEP.replace(beta, beta + '"tail.segments.0.mass" = {}\n'))
    assert main_cli(["sweep", str(empty), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(
        "tailload: error: empty.toml: parameters.tail.segments.0.mass: empty parameter specification"
    ), err
    assert not out.exists() and not parts_directory(out).exists()
    assert main_cli(["sweep", str(sweep), "--out", str(tmp_path / "r.csv")]) == 2
    assert "--out: suffix must be .nc" in capsys.readouterr().err
    assert (
        main_cli(["sweep", str(sweep), "--out", str(out), "--table", str(tmp_path / "t.xlsx")]) == 2
    )
    assert "--table: suffix must be one of .csv, .parquet" in capsys.readouterr().err


@pytest.mark.parametrize("example", ["tail-length.toml"])
def test_cli_subprocess(example, tmp_path):
    path = Path(__file__).resolve().parents[1] / "examples" / "sweeps" / example
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "tailload.cli",
            "sweep",
            str(path),
            "--out",
            str(tmp_path / "r.nc"),
            "--workers",
            "1",
        ],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert "5 cases" in result.stderr and "cases/s" in result.stderr


def test_sampled_design_dataset_and_plots(tmp_path):
    from tailload.sweeps.plots import pareto_front

    text = (
        SWEEP.split("[parameters]")[0]
        + """
[design]
method = "lhs"
size = 8
seed = 3
[parameters]
"tail.segments.0.length" = {distribution = "uniform", low = 0.15, high = 0.35}
"trajectory.durations" = {distribution = "uniform", low = 0.5, high = 2.0}
[derived]
"tail.segments.1.length" = "0.5 - tail.segments.0.length"
"""
    )
    sweep = tmp_path / "lhs.toml"
    sweep.write_text(text)
    out = tmp_path / "lhs.nc"
    assert main_cli(["sweep", str(sweep), "--out", str(out), "--workers", "1", "--series"]) == 0
    with xr.open_dataset(out) as ds:
        ds = ds.load()
    assert ds["my_peak"].dims == ("case",) and ds.sizes["case"] == 8
    assert ds["trajectory.durations"].attrs == {
        "units": "s",
        "long_name": "span duration",
        "role": "parameter",
    }
    assert ds["fx"].dims == ("case", "sample") and ds["time"].shape == (8, 41)
    np.testing.assert_allclose(ds["time"].values[:, -1], 2 * ds["trajectory.durations"].values)
    # the Pareto front: no design is better in both metrics than a front member
    a, b = ds["my_inr_peak"].values, ds["joint1_moment_peak"].values
    front = pareto_front(a, b)
    assert front.size >= 1
    for i in front:
        assert not np.any((a <= a[i]) & (b <= b[i]) & ((a < a[i]) | (b < b[i])))
    for i in set(range(8)) - set(front.tolist()):
        assert np.any((a <= a[i]) & (b <= b[i]) & ((a < a[i]) | (b < b[i])))
    for extra in (
        ["--pareto", "my_inr_peak", "joint1_moment_peak", "--metric", "tip_path_length"],
        ["--metric", "my_peak", "--x", "trajectory.durations"],
        ["--metric", "my_peak", "--x", "trajectory.durations", "--y", "tail.segments.0.length"],
    ):
        assert main_cli(["plot", str(out), *extra, "--out", str(tmp_path / "f.png")]) == 0
    assert (
        main_cli(["plot", str(out), "--metric", "my_peak", "--out", str(tmp_path / "g.png")]) == 2
    )


def test_pareto_front_by_hand():
    from tailload.sweeps.plots import pareto_front

    a = [1.0, 2.0, 3.0, 2.0, 0.5, np.nan]
    b = [3.0, 2.0, 1.0, 2.5, 4.0, 0.0]
    np.testing.assert_array_equal(pareto_front(a, b), [4, 0, 1, 2])


# -- memory of the results is bounded before any work ----------------------------------
def test_series_memory_estimate_is_refused_before_any_work(tmp_path, capsys):
    import tailload.sweeps.execution as sweep_exec
    from tailload.sweeps.execution import check_result_size, result_bytes
    from tailload.sweeps.metrics import metric_names

    big = SWEEP.replace("samples = 41", "samples = 5000000")
    design = generate_design(parse_sweep(tomllib.loads(big)))
    n_metrics = len(metric_names(2))
    need = result_bytes(design, series=True)
    assert need["samples"] == 5_000_000
    assert need["metrics"] == 12 * n_metrics * 8
    assert need["parameters"] == 12 * 3 * 8  # two swept, one derived
    assert need["series"] == 12 * 5_000_000 * 19 * 8  # time + 18 series, float64
    assert need["total"] == need["metrics"] + need["parameters"] + need["series"]
    assert result_bytes(design)["series"] == 0
    check_result_size(design)  # metrics only: 15 kB, fine
    with pytest.raises(SweepError) as info:
        run_design(design, parts_dir=tmp_path / "p", series=True, workers=1)
    assert str(info.value).startswith(
        "--series: 12 cases x 5,000,000 samples (trajectory.samples) x 19 series (time and the "
        "18 base series) x 8 bytes = 8.5 GiB of series"
    ), info.value
    assert not (tmp_path / "p").exists()
    sweep = tmp_path / "big.toml"
    sweep.write_text(big)
    out = tmp_path / "r.nc"
    assert main_cli(["sweep", str(sweep), "--out", str(out), "--series"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tailload: error: big.toml: --series: 12 cases x 5,000,000 samples"), err
    assert "more than the limit of 4.0 GiB (tailload.sweeps.execution.MAX_RESULT_BYTES)" in err
    assert not out.exists() and not parts_directory(out).exists()
    # the metrics alone count too
    sweep_exec_limit = 12 * n_metrics * 8 + 12 * 3 * 8
    small = generate_design(parse_sweep(tomllib.loads(SWEEP)))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sweep_exec, "MAX_RESULT_BYTES", sweep_exec_limit)
        check_result_size(small)  # exactly at the limit: allowed
        mp.setattr(sweep_exec, "MAX_RESULT_BYTES", sweep_exec_limit - 1)
        with pytest.raises(SweepError, match=rf"^design: 12 cases x {n_metrics} metrics x 8 bytes"):
            run_design(small, parts_dir=tmp_path / "q", workers=1)
    assert not (tmp_path / "q").exists()


# -- a resumed sweep's rate counts only the cases computed in this run -----------------
def test_progress_rate_and_eta_ignore_resumed_cases():
    from tailload.cli.sweep import _progress_bar

    now = [100.0]
    bar = _progress_bar(1000, clock=lambda: now[0])
    update = bar.__enter__()
    try:
        update(600, 1000)  # run_design's first call: 600 cases resumed from disk
        fields = bar.progress.tasks[0].fields
        assert (fields["rate"], fields["eta"]) == ("-- cases/s", "--:--")
        now[0] += 2.0
        update(700, 1000)  # 100 computed in 2 s (not 700 in 2 s)
        fields = bar.progress.tasks[0].fields
        assert fields["rate"] == "50.0 cases/s"
        assert fields["eta"] == "0:00:06"  # 300 left at 50 cases/s
        assert bar.progress.tasks[0].completed == 700
    finally:
        bar.__exit__(None, None, None)


def test_summary_line_counts_only_computed_cases():
    from tailload.cli.sweep import _summary

    assert _summary("s", 12, 12, 2.0, "r.nc", "r.nc.parts") == (
        "s: 12 cases in 2.0 s (6.0 cases/s) -> r.nc"
    )
    assert _summary("s", 12, 4, 2.0, "r.nc", "r.nc.parts") == (
        "s: 12 cases (4 computed in this run, 8 resumed from r.nc.parts) in 2.0 s "
        "(2.0 cases/s) -> r.nc"
    )
    assert "(-- cases/s)" in _summary("s", 12, 0, 0.5, "r.nc", "r.nc.parts")


def test_cli_resume_reports_the_rate_of_new_cases(tmp_path, capsys):
    sweep = tmp_path / "s.toml"
    sweep.write_text(SWEEP)
    out = tmp_path / "r.nc"
    d = generate_design(parse_sweep(tomllib.loads(SWEEP)))

    def stop_after_two(count):
        if count == 2:
            raise Stop

    with pytest.raises(Stop):
        run_design(d, parts_dir=parts_directory(out), workers=1, chunk=4, on_chunk=stop_after_two)
    capsys.readouterr()
    assert main_cli(["sweep", str(sweep), "--out", str(out), "--workers", "1", "--resume"]) == 0
    line = capsys.readouterr().err.strip().splitlines()[-1]
    m = re.fullmatch(
        r"small: 12 cases \((\d+) computed in this run, (\d+) resumed from r\.nc\.parts\) "
        r"in ([\d.]+) s \(([\d.]+) cases/s\) -> .*r\.nc",
        line,
    )
    assert m, line
    computed, resumed, elapsed, rate = int(m[1]), int(m[2]), float(m[3]), float(m[4])
    assert (computed, resumed) == (4, 8)
    # the printed rate is computed / elapsed (both rounded for printing), not 12 / elapsed
    assert computed / (elapsed + 0.05) - 0.05 <= rate <= computed / max(elapsed - 0.05, 1e-3) + 0.05


def _zip_sweep(masses, samples=None) -> str:
    """A zip design over the first segment's mass (and the sample count, if given)."""
    text = SWEEP.split("[parameters]")[0].replace('name = "small"', 'name = "many"')
    text += '[design]\nmethod = "zip"\n[parameters]\n'
    text += f'"tail.segments.0.mass" = {list(map(float, masses))}\n'
    if samples is not None:
        text += f'"trajectory.samples" = {list(map(float, samples))}\n'
    return text


@pytest.mark.parametrize("workers", [2, 3])
def test_parallel_validation_reports_the_lowest_bad_case(monkeypatch, workers):
    """Blocks validated on worker processes, finishing in any order, give the error the serial
    check gives: the bad case of lowest index, whatever kind of rule it breaks."""
    from tailload.sweeps import execution

    monkeypatch.setattr(execution, "PARALLEL_VALIDATION_CASES", 10)
    n = 240
    masses = np.full(n, 1.0)
    samples = np.full(n, 41.0)
    for bad in (230, 97, 181):  # a negative mass in three blocks
        masses[bad] = -1.0
    samples[150] = 40.5  # not an integer, after the first negative mass
    design = generate_design(parse_sweep(tomllib.loads(_zip_sweep(masses, samples))))
    with pytest.raises(SweepError) as serial:
        validate_design(design)
    with pytest.raises(SweepError) as parallel:
        execution.validate_cases(design, workers)
    assert str(parallel.value) == str(serial.value)
    assert str(serial.value).startswith("design 97 (tail.segments.0.mass=-1, ")
    samples[10] = 40.5  # now the integer rule breaks first
    design = generate_design(parse_sweep(tomllib.loads(_zip_sweep(masses, samples))))
    with pytest.raises(SweepError) as serial:
        validate_design(design)
    with pytest.raises(SweepError) as parallel:
        execution.validate_cases(design, workers)
    assert str(parallel.value) == str(serial.value)
    assert str(serial.value).startswith("design 10 (") and "must be an integer" in str(serial.value)
    masses[:] = 1.0
    samples[:] = 41.0
    design = generate_design(parse_sweep(tomllib.loads(_zip_sweep(masses, samples))))
    called = []
    execution.validate_cases(design, workers, meanwhile=lambda: called.append(1))  # no error
    assert called == [1]  # once, while the workers validate
    execution.validate_cases(design, 1, meanwhile=lambda: called.append(2))
    assert called == [1]  # validating alone: nothing runs meanwhile


@pytest.mark.parametrize("workers", [1, 2])
def test_cases_built_once_by_validation_give_the_same_results(monkeypatch, workers, tmp_path):
    """validate_cases(keep=True) returns every chunk's cases, built and checked, pickled;
    run_design computes them as they are: the results equal those of tasks that build
    their cases from the values, to the last bit, on one or two workers. A chunk that
    carries the wrong number of built cases is an error, never a silent mix-up."""
    import pickle

    from tailload.sweeps import execution

    monkeypatch.setattr(execution, "PARALLEL_VALIDATION_CASES", 10)
    design = generate_design(parse_sweep(tomllib.loads(_zip_sweep(np.linspace(0.8, 1.4, 24)))))
    built = execution.validate_cases(design, workers, chunk=5, keep=True)
    assert sorted(built) == plan_chunks(24, 5)
    first = pickle.loads(built[(0, 5)])
    assert [c.name for c in first] == [f"design-{i}" for i in range(5)]
    again = parse_case(dict(design.table(3), name="design-3"))
    assert (first[3].tail, first[3].samples, first[3].name) == (again.tail, 41, "design-3")
    assert first[3].trajectory.durations == again.trajectory.durations
    np.testing.assert_array_equal(first[3].trajectory.waypoints, again.trajectory.waypoints)
    assert execution.validate_cases(design, workers, chunk=5) == {}  # not kept unless asked
    monkeypatch.setattr(execution, "KEEP_BUILT_CASES", 23)  # beyond the bound: nothing kept
    assert execution.validate_cases(design, workers, chunk=5, keep=True) == {}
    ours = run_design(design, parts_dir=tmp_path / "a", workers=workers, chunk=5, built=built)
    plain = run_design(design, parts_dir=tmp_path / "b", workers=workers, chunk=7)
    assert_identical(ours, plain)
    task = execution.ChunkTask(
        base=design.sweep.base,
        names=design.names,
        values=design.values[5:10],
        start=5,
        cases=pickle.dumps(first[:4]),
    )
    with pytest.raises(RuntimeError, match="carries 4 built cases"):
        execution.run_chunk(task)


def test_without_dask_keeps_dask_out_of_a_numpy_only_process():
    """Building and writing a dataset inside results.files.without_dask loads neither dask
    nor distributed (xarray imports both otherwise, to find no dask array), writes the same
    bytes' content, and leaves dask importable afterwards; it nests, and with dask loaded it
    changes nothing."""
    code = """
import sys
import numpy as np
from tailload.results.files import dataset_bytes, without_dask
with without_dask():
    with without_dask():
        import xarray as xr
        ds = xr.Dataset({"a": ("x", np.arange(3.0), {"units": "m"})})
    blob = bytes(dataset_bytes(ds))
    assert sys.modules["dask"] is None
print(sorted(m for m in ("dask", "distributed") if m in sys.modules))
import dask  # importable again after the block
with without_dask():
    assert sys.modules["dask"] is dask
back = xr.open_dataset(__import__("io").BytesIO(blob))
assert back.identical(ds), back
print("ok")
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["[]", "ok"]


def test_cli_parallel_validation_before_any_work(tmp_path, capsys):
    """A design large enough to be validated on the workers: the first bad case is named and
    nothing is written."""
    from tailload.sweeps.execution import PARALLEL_VALIDATION_CASES

    masses = np.full(PARALLEL_VALIDATION_CASES + 500, 1.0)
    masses[[1999, 1500, 2400]] = 0.0
    sweep = tmp_path / "many.toml"
    sweep.write_text(_zip_sweep(masses))
    out = tmp_path / "r.nc"
    assert main_cli(["sweep", str(sweep), "--out", str(out), "--workers", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tailload: error: many.toml: design 1500 (tail.segments.0.mass=0): "), err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists() and not parts_directory(out).exists()


def test_a_held_parts_directory_is_refused_in_the_words_of_its_command(tmp_path):
    """A second run on the same output is refused; the message names the command it runs.

    (Each command's outputs have their own parts directory, so the runs that meet on one
    are runs of the same command: an optimisation is told of another optimisation.)
    """
    from tailload.sweeps.errors import SweepError
    from tailload.sweeps.execution import PartsDirectory

    first = PartsDirectory(tmp_path / "out.parts", command="optimize").acquire()
    try:
        for command in ("optimize", "sweep"):
            with pytest.raises(SweepError, match=f"another tailload {command} is writing"):
                PartsDirectory(tmp_path / "out.parts", command=command).acquire()
    finally:
        first.release()
    assert PartsDirectory(tmp_path / "out.parts").acquire() is not None


def test_a_task_names_the_first_design_that_fails(monkeypatch):
    """The cases of a task are prepared a few at a time before their loads are computed:
    a case that fails in its loads is still named before a later one that fails in its
    preparation (a segment bent too far), and a single failure is named wherever it lies."""
    import pickle

    from tailload import Tail, WaypointTrajectory
    from tailload.cases.tail_case import Case
    from tailload.sweeps import execution

    tail = Tail.uniform(length=0.5, mass=1.0)
    good = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 3.0]])
    bent = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 5000.0]])
    computed = execution.prepared_metrics

    def loads_fail_for_c2(prepared, *, series=False):
        if prepared.case.name == "c2":
            raise ValueError("trajectory: the motion is too fast to represent")
        return computed(prepared, series=series)

    def task(motions):
        cases = [
            Case(tail=tail, trajectory=m, samples=5, name=f"c{i}") for i, m in enumerate(motions)
        ]
        return execution.ChunkTask(
            base={},
            names=("x",),
            values=np.arange(len(cases), dtype=float)[:, None],
            start=10,
            cases=pickle.dumps(cases),
        )

    monkeypatch.setattr(execution, "PREPARED_BLOCK", 4)
    monkeypatch.setattr(execution, "prepared_metrics", loads_fail_for_c2)
    motions = [good, good, good, bent, good]  # c2 fails in its loads, c3 before them
    with pytest.raises(SweepError, match=r"^design 12 \(x=2\): trajectory: the motion is too fast"):
        execution.run_chunk(task(motions))
    monkeypatch.setattr(execution, "prepared_metrics", computed)
    motions = [good, good, good, good, good, bent, good]
    with pytest.raises(SweepError, match=r"^design 15 \(x=5\): trajectory.segments\[0\]: bends"):
        execution.run_chunk(task(motions))
    assert execution.run_chunk(task([good] * 6))["metrics"].shape[0] == 6

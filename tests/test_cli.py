"""`tailload run`: outputs, atomic writes, and one-line errors with exit status 2."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tailload.cli import main_cli
from tailload.results.solution import CSV_COLUMNS

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "m4.toml"


def test_run_csv(tmp_path):
    out = tmp_path / "m4.csv"
    assert main_cli(["run", str(EXAMPLE), "--out", str(out)]) == 0
    header = out.read_text().splitlines()[0]
    assert header.split(",") == CSV_COLUMNS
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (501, 19)
    np.testing.assert_allclose(data[0, 1:7], [-22.0725, 0, 0, 0, -5.518125, 0], atol=1e-12)
    # total = gravity + inertia, column by column
    np.testing.assert_allclose(data[:, 1:7], data[:, 7:13] + data[:, 13:19], atol=1e-12)
    assert list(tmp_path.iterdir()) == [out]  # no temporary files left


def test_run_netcdf(tmp_path):
    import xarray as xr

    out = tmp_path / "m4.nc"
    assert main_cli(["run", str(EXAMPLE), "--out", str(out), "--s-points", "11"]) == 0
    with xr.open_dataset(out) as ds:
        assert ds["internal_moment"].dims == ("time", "s", "component")
        assert ds["base_force"].attrs["units"] == "N" and ds["s"].attrs["units"] == "m"
        np.testing.assert_allclose(ds["internal_force"].isel(s=0), ds["base_force"], atol=1e-12)
        np.testing.assert_allclose(ds["internal_moment"].isel(s=-1), 0.0, atol=1e-12)
        assert ds.sizes["s"] == 11


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda t: t.replace("samples = 501", "samples = 1"), "trajectory.samples: must be >= 2"),
        (
            lambda t: t.replace("length = 0.25", "lenght = 0.25", 1),
            "unknown key (did you mean 'length'?)",
        ),
        (lambda t: "[[tail", "invalid TOML"),
    ],
)
def test_bad_case_exit_2_no_output(tmp_path, capsys, edit, message):
    bad = tmp_path / "bad.toml"
    bad.write_text(edit(EXAMPLE.read_text()))
    out = tmp_path / "out.csv"
    assert main_cli(["run", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tailload: error: ") and message in err and err.count("\n") == 1
    assert not out.exists() and list(tmp_path.iterdir()) == [bad]


def test_bad_options(tmp_path, capsys):
    assert main_cli(["run", str(EXAMPLE), "--out", str(tmp_path / "x.txt")]) == 2
    assert "--out: suffix must be one of .csv, .nc" in capsys.readouterr().err
    assert main_cli(["run", str(EXAMPLE), "--out", str(tmp_path / "no" / "x.csv")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main_cli(["run", str(tmp_path / "none.toml"), "--out", str(tmp_path / "x.csv")]) == 2
    assert "file not found" in capsys.readouterr().err


def test_console_script_has_no_traceback(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "tailload.cli",
            "run",
            str(tmp_path / "nope.toml"),
            "--out",
            str(tmp_path / "o.csv"),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "file not found" in proc.stderr
    proc = subprocess.run(
        [sys.executable, "-m", "tailload.cli", "run"], capture_output=True, text=True
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_netcdf_size_guard(tmp_path, capsys, monkeypatch):
    import tailload.cli.run

    monkeypatch.setattr(tailload.cli.run, "NETCDF_LIMIT", 1000)
    out = tmp_path / "big.nc"
    assert main_cli(["run", str(EXAMPLE), "--out", str(out)]) == 2
    assert "--s-points: internal loads of 501 samples" in capsys.readouterr().err
    assert not out.exists()


def test_output_has_ordinary_permissions(tmp_path):
    import os

    out = tmp_path / "m4.csv"
    umask = os.umask(0o022)
    try:
        assert main_cli(["run", str(EXAMPLE), "--out", str(out)]) == 0
    finally:
        os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o644


def test_netcdf_holds_the_csv_columns(tmp_path):
    import xarray as xr

    csv, nc = tmp_path / "m4.csv", tmp_path / "m4.nc"
    assert main_cli(["run", str(EXAMPLE), "--out", str(csv)]) == 0
    assert main_cli(["run", str(EXAMPLE), "--out", str(nc), "--s-points", "5"]) == 0
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    with xr.open_dataset(nc) as ds:
        np.testing.assert_array_equal(ds["time"], table[:, 0])
        for j, name in enumerate(CSV_COLUMNS[1:], start=1):
            np.testing.assert_array_equal(ds[name], table[:, j])
            assert ds[name].attrs["units"] in ("N", "N m")
        np.testing.assert_array_equal(ds["my_inr"], ds["base_moment_inertia"].sel(component="y"))


def test_solver_failure_is_one_line(tmp_path, capsys, monkeypatch):
    """A forward model that does not converge ends in one line and exit 1, no traceback."""
    import tailload.cli.run
    from tailload.actuated.rod import ConvergenceError

    def fail(args):
        raise ConvergenceError("rod: shooting did not converge at t = 0.005 s (residual 3e-2)")

    monkeypatch.setattr(tailload.cli.run, "main", fail)
    assert main_cli(["run", str(EXAMPLE), "--out", str(tmp_path / "x.csv")]) == 1
    err = capsys.readouterr().err
    assert err == "tailload: error: rod: shooting did not converge at t = 0.005 s (residual 3e-2)\n"


def test_other_runtime_errors_are_not_hidden(tmp_path, monkeypatch):
    import tailload.cli.run

    def bug(args):
        raise RuntimeError("a bug")

    monkeypatch.setattr(tailload.cli.run, "main", bug)
    with pytest.raises(RuntimeError, match="a bug"):
        main_cli(["run", str(EXAMPLE), "--out", str(tmp_path / "x.csv")])


def test_no_command_prints_usage_and_commands(capsys):
    from tailload.cli import COMMAND_MODULES, build_parser

    assert main_cli([]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    err = captured.err
    assert err.startswith("usage: tailload")
    names = [m.rsplit(".", 1)[1] for m in COMMAND_MODULES]
    for name in names:
        assert f"\n    {name}" in err, name
    assert err.endswith(
        "tailload: error: give a command (tailload COMMAND --help for its options)\n"
    )
    assert build_parser().format_help() in err
    # the console script too: usage on stderr, exit 2, no traceback
    proc = subprocess.run([sys.executable, "-m", "tailload.cli"], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith("usage: tailload") and "Traceback" not in proc.stderr
    assert all(f"\n    {name}" in proc.stderr for name in names)


def _long_case(tmp_path, samples):
    text = EXAMPLE.read_text().replace("samples = 501", f"samples = {samples}")
    assert f"samples = {samples}" in text
    path = tmp_path / "long.toml"
    path.write_text(text)
    return path


def test_run_netcdf_keeps_internal_loads_within_the_budget(tmp_path):
    """Long runs keep every k-th internal-load sample (the file says so); base series stay whole."""
    import xarray as xr

    from tailload.results.solution import INTERNAL_BYTES, internal_bytes

    samples = 20_001  # 6 x 20,001 x 101 x 3 x 8 B = 291 MB in full: stride 3 under 100 MB
    case = _long_case(tmp_path, samples)
    out, full = tmp_path / "auto.nc", tmp_path / "full.nc"
    assert main_cli(["run", str(case), "--out", str(out)]) == 0
    assert main_cli(["run", str(case), "--out", str(full), "--full-internal"]) == 0
    stride = -(-internal_bytes(samples, 101) // INTERNAL_BYTES)
    assert stride == 3
    with xr.open_dataset(out) as ds, xr.open_dataset(full) as whole:
        assert ds.attrs["internal_time_stride"] == stride
        assert "every 3rd time sample" in ds.attrs["internal_storage"]
        assert ds.sizes["time"] == samples and ds.sizes["internal_time"] == len(
            range(0, samples, 3)
        )
        assert whole.attrs["internal_time_stride"] == 1
        for name in CSV_COLUMNS[1:]:
            np.testing.assert_array_equal(ds[name], whole[name])
        # the kept samples are exactly those of the full run
        kept = whole["internal_force"].isel(time=slice(None, None, stride)).values
        np.testing.assert_array_equal(ds["internal_force"].values, kept)


def test_run_netcdf_float32_and_compression(tmp_path):
    import xarray as xr

    out = tmp_path / "small.nc"
    argv = ["run", str(EXAMPLE), "--out", str(out), "--s-points", "11"]
    assert main_cli([*argv, "--internal-dtype", "float32", "--internal-compression", "4"]) == 0
    ref = tmp_path / "ref.nc"
    assert main_cli(["run", str(EXAMPLE), "--out", str(ref), "--s-points", "11"]) == 0
    with xr.open_dataset(out) as ds, xr.open_dataset(ref) as full:
        assert ds.attrs["internal_dtype"] == "float32"
        assert "zlib level 4" in ds.attrs["internal_storage"]
        assert ds["internal_moment"].encoding["dtype"] == np.float32
        np.testing.assert_allclose(
            ds["internal_moment"], full["internal_moment"], rtol=1e-6, atol=1e-6
        )
        np.testing.assert_array_equal(ds["my"], full["my"])  # base series float64 as ever


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--internal-stride", "0"], "--internal-stride: must be between 1"),
        (["--internal-stride", "99999999999"], "--internal-stride: must be between 1"),
        (["--full-internal", "--internal-stride", "4"], "--full-internal: cannot be combined"),
        (["--internal-compression", "10"], "--internal-compression: must be between 0 and 9"),
    ],
)
def test_run_storage_options_are_checked(tmp_path, capsys, extra, message):
    out = tmp_path / "x.nc"
    assert main_cli(["run", str(EXAMPLE), "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and not out.exists()

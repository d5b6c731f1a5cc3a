"""A sweep process killed with SIGKILL loses no finished chunk; ``--resume`` completes it with
results identical to an uninterrupted run (different chunk size and worker count)."""

import subprocess
import sys
import time

import numpy as np
import xarray as xr

from tailload.cli import main_cli
from tailload.sweeps.design import generate_design, load_sweep
from tailload.sweeps.execution import parts_directory, run_design

SWEEP = """
name = "kill"
base = "{base}"
[parameters]
"tail.segments.0.length" = {{start = 0.15, stop = 0.35, num = 16}}
"trajectory.segments.1.beta.1" = {{start = -6.0, stop = 6.0, num = 16}}
[derived]
"tail.segments.1.length" = "0.5 - tail.segments.0.length"
"""


def test_resume_after_sigkill(tmp_path):
    from pathlib import Path

    base = Path(__file__).resolve().parents[1] / "examples" / "m4.toml"
    sweep = tmp_path / "s.toml"
    sweep.write_text(SWEEP.format(base=base.as_posix()))
    out = tmp_path / "r.nc"
    parts = parts_directory(out)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tailload.cli",
            "sweep",
            str(sweep),
            "--out",
            str(out),
            "--workers",
            "1",
            "--chunk",
            "8",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 60
        while len(list(parts.glob("cases-*.nc"))) < 3:
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline
            time.sleep(0.01)
        proc.kill()
    finally:
        proc.wait()
    assert proc.returncode != 0 and not out.exists()
    kept = sorted(parts.glob("cases-*.nc"))
    assert 3 <= len(kept) < 32  # 256 cases in chunks of 8: interrupted part way
    # no --resume: refused, the parts are untouched
    assert main_cli(["sweep", str(sweep), "--out", str(out)]) == 2
    assert sorted(parts.glob("cases-*.nc")) == kept
    assert (
        main_cli(
            ["sweep", str(sweep), "--out", str(out), "--resume", "--workers", "2", "--chunk", "13"]
        )
        == 0
    )
    assert not parts.exists()
    design = generate_design(load_sweep(sweep))
    fresh = run_design(design, parts_dir=tmp_path / "fresh", workers=2, chunk=32)
    with xr.open_dataset(out) as resumed:
        resumed = resumed.load()
    for name in fresh.data_vars:
        np.testing.assert_array_equal(resumed[name].values, fresh[name].values, err_msg=name)
    xr.testing.assert_identical(resumed, fresh)

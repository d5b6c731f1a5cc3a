"""Faults, concurrency and outputs: a designer never gets someone else's numbers back, a failed
or interrupted command changes no file, and tailload deletes only what it made.

Each test injects one fault: a second sweep on the same output, a foreign part in the parts
directory, a full disk (a stand-in raising ENOSPC, and a real small tmpfs when it can be
mounted), SIGKILL of a sweep with workers, SIGINT and SIGTERM during a write, symbolic links,
a user's directory where the parts go, bad output paths, and oversized counts.
"""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from tailload.cli import main_cli

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "m4.toml"
ACTUATED = ROOT / "examples" / "actuated_m1.toml"
ENV = {
    **os.environ,
    "PYTHONPATH": os.environ.get("TAILLOAD_SRC", str(ROOT / "src")),
    "MPLBACKEND": "Agg",
}

BASE = """
[base.tail]
[[base.tail.segments]]
length = 0.25
mass = 1.125
[[base.tail.segments]]
length = 0.25
mass = 1.125
[base.trajectory]
durations = [1.0, 1.0]
samples = {samples}
[[base.trajectory.segments]]
beta = [0.0, 6.0, 0.0]
[[base.trajectory.segments]]
beta = [0.0, -3.0, 0.0]
"""


def sweep_file(path: Path, name: str, masses: list[float], samples: int = 41) -> Path:
    """A sweep over the first segment's mass (values chosen by the test)."""
    path.write_text(
        f'name = "{name}"\n'
        + BASE.format(samples=samples)
        + f'[parameters]\n"tail.segments.0.mass" = {masses}\n'
    )
    return path


def cli(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "tailload.cli", *args],
        env=ENV,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def wait_for(condition, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert proc.poll() is None, f"exited {proc.returncode}: {proc.stderr.read()}"
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.005)


def lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip()]


def snapshot(directory: Path) -> dict[str, bytes]:
    """Every file under ``directory`` (links as their target's name) and its bytes."""
    out = {}
    for p in sorted(directory.rglob("*")):
        key = str(p.relative_to(directory))
        if p.is_symlink():
            out[key] = b"-> " + os.readlink(p).encode()
        elif p.is_file():
            out[key] = p.read_bytes()
        else:
            out[key] = b"<dir>"
    return out


# -- concurrency ------------------------------------------------------------------------------
def test_two_sweeps_on_one_output_never_mix(tmp_path):
    """Two different sweeps on one --out, the second started while the first runs (it has
    written its first chunk and has hundreds to go): the second refuses (naming --out), the
    first finishes, and the file holds exactly the cases of the one that ran."""
    masses_a = [round(0.5 + 0.004 * i, 3) for i in range(480)]
    masses_b = [round(3.0 + 0.05 * i, 2) for i in range(48)]
    a = sweep_file(tmp_path / "a.toml", "a", masses_a)
    b = sweep_file(tmp_path / "b.toml", "b", masses_b)
    out = tmp_path / "r.nc"
    common = ("--out", str(out), "--workers", "1", "--chunk", "2")
    first = cli("sweep", str(a), *common)
    parts = tmp_path / "r.nc.parts"
    wait_for(lambda: len(list(parts.glob("cases-*.nc"))) >= 1, first)
    second = cli("sweep", str(b), *common)
    err = {}
    for name, proc in (("a", first), ("b", second)):
        _, err[name] = proc.communicate(timeout=300)
    codes = {"a": first.returncode, "b": second.returncode}
    assert codes["a"] == 0 and codes["b"] in (1, 2), (codes, err)
    winner = "a" if codes["a"] == 0 else "b"
    loser = "b" if winner == "a" else "a"
    assert len(lines(err[loser])) == 1 and "Traceback" not in err[loser]
    assert "--out" in err[loser] and str(out) in err[loser] and "another" in err[loser]
    with xr.open_dataset(out) as ds:
        assert ds.attrs["sweep"] == winner
        np.testing.assert_array_equal(
            ds["tail.segments.0.mass"].values, masses_a if winner == "a" else masses_b
        )
    assert not (tmp_path / "r.nc.parts").exists()


def interrupted_sweep(tmp_path: Path, sweep: Path, out: Path, chunks: int = 1) -> None:
    """Run a sweep in this process and interrupt it after ``chunks`` chunks (parts kept)."""
    from tailload.sweeps.design import generate_design, load_sweep
    from tailload.sweeps.execution import parts_directory, run_design

    def stop(count: int) -> None:
        if count >= chunks:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_design(
            generate_design(load_sweep(sweep)),
            parts_dir=parts_directory(out),
            workers=1,
            chunk=2,
            on_chunk=stop,
        )


def test_a_part_of_another_sweep_is_never_assembled(tmp_path, capsys):
    """A part written by another design (same cases, other values) in the parts directory:
    --resume refuses it by its fingerprint and writes nothing."""
    a = sweep_file(tmp_path / "a.toml", "a", [1.0, 1.1, 1.2, 1.3])
    b = sweep_file(tmp_path / "b.toml", "b", [2.0, 2.1, 2.2, 2.3])
    out_a, out_b = tmp_path / "a.nc", tmp_path / "b.nc"
    interrupted_sweep(tmp_path, a, out_a)  # cases 0-1 of a
    parts_a = tmp_path / "a.nc.parts"
    assert [p.name for p in parts_a.glob("cases-*.nc")] == ["cases-00000000-00000002.nc"]
    # b's cases 2-3, computed by b, slipped into a's directory
    interrupted_sweep(tmp_path, b, out_b, chunks=2)
    (tmp_path / "b.nc.parts" / "cases-00000002-00000004.nc").rename(
        parts_a / "cases-00000002-00000004.nc"
    )
    capsys.readouterr()
    assert main_cli(["sweep", str(a), "--out", str(out_a), "--resume"]) == 2
    err = lines(capsys.readouterr().err)
    assert len(err) == 2 and err[0].startswith("a: 4 cases")  # the start line, then the error
    assert (
        err[1].startswith("tailload: error: --resume: ") and "cases-00000002-00000004.nc" in err[1]
    )
    assert "another sweep" in err[1] and "not assembled" in err[1]
    assert not out_a.exists()


# -- full disk --------------------------------------------------------------------------------
@pytest.fixture
def full_disk(tmp_path, monkeypatch):
    """A stand-in for a full disk under ``tmp_path``: every write there fails with ENOSPC
    after the first bytes (plain writes through ``os.write``, and NetCDF files that the HDF5
    library writes itself, which fail at close as on a real full disk)."""
    real_write = os.write
    real_to_netcdf = xr.Dataset.to_netcdf
    here = str(tmp_path.resolve())

    def under(fd: int) -> bool:
        try:
            return os.readlink(f"/proc/self/fd/{fd}").startswith(here)
        except OSError:
            return False

    def write(fd, data):
        if under(fd):
            real_write(fd, bytes(data)[:100])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_write(fd, data)

    def to_netcdf(self, path=None, *args, **kwargs):
        if path is not None and str(Path(path).resolve()).startswith(here):
            Path(path).write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)  # a truncated file
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_to_netcdf(self, path, *args, **kwargs)

    monkeypatch.setattr(os, "write", write)
    monkeypatch.setattr(xr.Dataset, "to_netcdf", to_netcdf)
    return tmp_path


@pytest.mark.parametrize("suffix", [".nc"])
def test_full_disk_stand_in_run(full_disk, capsys, suffix):
    out = full_disk / f"m4{suffix}"
    assert main_cli(["run", str(EXAMPLE), "--out", str(out), "--s-points", "5"]) == 1
    err = capsys.readouterr().err
    assert lines(err) == [f"tailload: error: {out} No space left on device"], err
    assert list(full_disk.iterdir()) == []


def test_full_disk_stand_in_sweep(full_disk, capsys):
    sweep = sweep_file(full_disk.parent / "s.toml", "s", [1.0, 1.1, 1.2])
    out = full_disk / "r.nc"
    assert main_cli(["sweep", str(sweep), "--out", str(out), "--workers", "1"]) == 1
    err = capsys.readouterr().err
    assert len(lines(err)) == 2 and "No space left on device" in lines(err)[1], err
    assert ".tmp" not in err and str(out) in lines(err)[1]
    assert list(full_disk.iterdir()) == []  # no output, no parts directory


@pytest.fixture
def small_tmpfs(tmp_path):
    """A real 256 KiB tmpfs (needs root and mount permission; skipped otherwise)."""
    where = tmp_path / "disk"
    where.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    proc = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(where)],
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", str(where)], check=False)


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_real_full_disk(small_tmpfs, tmp_path, command):
    """NetCDF output larger than the disk: one line, exit 1, no file, no crash (the HDF5
    library used to crash the process, exit 139)."""
    out = small_tmpfs / "big.nc"
    if command == "run":
        args = ["run", str(EXAMPLE), "--out", str(out)]  # about 7 MB
    else:
        sweep = sweep_file(tmp_path / "s.toml", "s", [1.0, 1.1], samples=2001)
        args = ["sweep", str(sweep), "--out", str(out), "--series", "--workers", "1"]
    proc = cli(*args)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1, err
    assert lines(err)[-1].startswith("tailload: error: ") and "No space left" in err, err
    assert "Traceback" not in err and ".tmp" not in err
    assert len(lines(err)) == (1 if command == "run" else 2)
    assert list(small_tmpfs.iterdir()) == []


# -- workers die with the sweep ------------------------------------------------------------------
def children(pid: int) -> set[int]:
    out: set[int] = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        out |= {int(c) for c in (task / "children").read_text().split()}
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def descendants(pid: int) -> set[int]:
    out: set[int] = set()
    for child in children(pid):
        out |= {child} | descendants(child)
    return out


#: A sweep run from a process that already runs a thread: its pool starts workers through a
#: fork server (never fork a process with threads), which becomes their parent.
WITH_A_THREAD = """
import sys, threading, time
threading.Thread(target=time.sleep, args=(1000,), daemon=True).start()
from tailload.cli import main_cli
sys.exit(main_cli(sys.argv[1:]))
"""


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux /proc")
@pytest.mark.parametrize("start", ["fork", "forkserver"])
def test_workers_die_with_a_killed_sweep(tmp_path, start):
    """SIGKILL of the sweep process: every process it started (workers, and the fork server
    with its resource tracker) is gone within a few seconds."""
    sweep = sweep_file(tmp_path / "s.toml", "s", [round(1.0 + 0.01 * i, 2) for i in range(400)])
    out = tmp_path / "r.nc"
    args = ["sweep", str(sweep), "--out", str(out), "--workers", "2", "--chunk", "2"]
    if start == "fork":
        proc = cli(*args)
    else:
        proc = subprocess.Popen(
            [sys.executable, "-c", WITH_A_THREAD, *args],
            env=ENV,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
    workers: set[int] = set()
    try:
        parts = tmp_path / "r.nc.parts"
        wait_for(lambda: len(list(parts.glob("cases-*.nc"))) >= 2, proc)
        workers = {c for c in descendants(proc.pid) if alive(c)}
        assert len(workers) >= 2, workers
        proc.kill()
        proc.wait()
        deadline = time.monotonic() + 5.0
        while any(alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not [w for w in workers if alive(w)], "processes outlived the sweep"
    finally:
        proc.kill()
        for w in workers:  # clean up after a failure
            if alive(w):
                os.kill(w, signal.SIGKILL)


# -- interruptions ---------------------------------------------------------------------------------
def hidden_temporaries(directory: Path) -> list[Path]:
    return [p for p in directory.iterdir() if p.name.startswith(".") and "tmp" in p.name]


def test_a_signal_while_the_output_is_probed_leaves_no_probe(tmp_path, monkeypatch):
    """The writability probe of an output (a hidden file made and removed at once): an
    interrupt that arrives between the two acts after the probe is gone."""
    import tempfile

    from tailload.results import files

    real = tempfile.mkstemp

    def interrupted(*args, **kwargs):
        made = real(*args, **kwargs)
        signal.raise_signal(signal.SIGINT)  # as if Ctrl-C came right now
        return made

    monkeypatch.setattr(files.tempfile, "mkstemp", interrupted)
    with pytest.raises(KeyboardInterrupt):
        files.check_output(tmp_path / "out.nc", "--out")
    assert hidden_temporaries(tmp_path) == []
    # and the output directory of tailload reproduce, probed the same way
    from tailload.paper.reproduce import prepare_out_dir

    with pytest.raises(KeyboardInterrupt):
        prepare_out_dir(tmp_path / "results")
    assert list((tmp_path / "results").iterdir()) == []


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("old", [False, True])
def test_signal_during_the_netcdf_write_of_run(tmp_path, sig, old):
    """A signal once the temporary file exists (serialising or writing it): exit 130 / 143,
    one line, the old file intact (or no file), no temporary file left."""
    case = tmp_path / "long.toml"
    case.write_text(EXAMPLE.read_text().replace("samples = 501", "samples = 1001"))
    out = tmp_path / "long.nc"
    before = None
    if old:
        assert main_cli(["run", str(EXAMPLE), "--out", str(out), "--s-points", "3"]) == 0
        before = out.read_bytes()
    proc = cli("run", str(case), "--out", str(out), "--s-points", "101")
    wait_for(lambda: bool(hidden_temporaries(tmp_path)), proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig, err
    assert lines(err) == [f"tailload: {'interrupted' if sig == signal.SIGINT else 'terminated'}"]
    assert hidden_temporaries(tmp_path) == []
    if old:
        assert out.read_bytes() == before
    else:
        assert not out.exists()


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="needs Linux /proc")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_during_the_computation_of_run(tmp_path, sig):
    """A signal while the loads are computed or written (1.5 s of CPU: imported, many
    seconds of work left, even on a fast machine): exit 130 / 143, one line, no file at all."""
    case = tmp_path / "long.toml"
    case.write_text(EXAMPLE.read_text().replace("samples = 501", "samples = 3000001"))
    out = tmp_path / "long.csv"
    proc = cli("run", str(case), "--out", str(out))
    wait_for(lambda: cpu_seconds(proc.pid) >= 1.5, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig, err
    assert len(lines(err)) == 1 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == [case]


def test_deferred_signals_raise_after_the_block():
    from tailload.results.files import Terminated, deferred_signals, terminate_as_interrupt

    steps = []
    with pytest.raises(KeyboardInterrupt):
        with deferred_signals():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)
            steps.append("after the signal")
    assert steps == ["after the signal"]
    with terminate_as_interrupt(), pytest.raises(Terminated):
        with deferred_signals():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)
            steps.append("after SIGTERM")
    assert steps[-1] == "after SIGTERM"
    assert Terminated().exit_status == 143
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_sweep_says_how_to_continue(tmp_path, sig):
    sweep = sweep_file(tmp_path / "s.toml", "s", [round(1.0 + 0.01 * i, 2) for i in range(200)])
    out = tmp_path / "r.nc"
    parts = tmp_path / "r.nc.parts"
    proc = cli("sweep", str(sweep), "--out", str(out), "--workers", "2", "--chunk", "2")
    wait_for(lambda: len(list(parts.glob("cases-*.nc"))) >= 2, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig, err
    last = lines(err)[-1]
    assert len(lines(err)) == 2 and "Traceback" not in err  # the start line and this one
    assert last.startswith("tailload: interrupted" if sig == signal.SIGINT else "tailload: term")
    assert f"tailload sweep {sweep} --out {out} --resume" in last
    assert "cases are kept in" in last and not out.exists()
    kept = len(list(parts.glob("cases-*.nc")))
    assert kept >= 2
    assert main_cli(["sweep", str(sweep), "--out", str(out), "--resume", "--workers", "1"]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.sizes["tail.segments.0.mass"] == 200


def test_ctrl_c_to_the_process_group_one_line(tmp_path):
    """Ctrl-C reaches the workers too: they leave it to the sweep (no traceback of theirs)."""
    sweep = sweep_file(tmp_path / "s.toml", "s", [round(1.0 + 0.01 * i, 2) for i in range(200)])
    out = tmp_path / "r.nc"
    parts = tmp_path / "r.nc.parts"
    proc = cli(
        "sweep", str(sweep), "--out", str(out), "--workers", "2", "--chunk", "2",
        start_new_session=True,
    )  # fmt: skip
    wait_for(lambda: len(list(parts.glob("cases-*.nc"))) >= 2, proc)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert len(lines(err)) == 2 and "Traceback" not in err and "--resume" in err


# -- outputs ---------------------------------------------------------------------------------------
def test_simulate_checks_the_figure_before_writing(tmp_path, capsys):
    out, figure = tmp_path / "f.nc", tmp_path / "f.xyz"
    assert main_cli(["simulate", str(ACTUATED), "--out", str(out), "--figure", str(figure)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tailload: error: --figure: suffix must be one of ") and ".png" in err
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def unwritable(tmp_path):
    """A directory nobody can write in (a read-only tmpfs for root, mode 0555 otherwise)."""
    where = tmp_path / "locked"
    where.mkdir()
    if os.geteuid() != 0:
        where.chmod(0o555)
        yield where
        where.chmod(0o755)
        return
    proc = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(where)], capture_output=True
    )
    if proc.returncode != 0:
        pytest.skip("root can write anywhere and no read-only mount is possible here")
    try:
        yield where
    finally:
        subprocess.run(["umount", str(where)], check=False)


def test_sweep_with_an_unwritable_table_changes_no_file(tmp_path, unwritable, capsys):
    sweep = sweep_file(tmp_path / "s.toml", "s", [1.0, 1.1])
    out = tmp_path / "k.nc"
    out.write_bytes(b"the previous results")
    args = ["sweep", str(sweep), "--out", str(out), "--table", str(unwritable / "t.csv")]
    assert main_cli(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("tailload: error: --table: cannot write in directory"), err
    assert out.read_bytes() == b"the previous results"
    assert not (tmp_path / "k.nc.parts").exists()


@pytest.mark.parametrize(
    "command",
    [
        ["run", str(EXAMPLE)],
        ["actuation", str(ACTUATED)],
        ["simulate", str(ACTUATED)],
        ["animate", str(EXAMPLE)],
    ],
)
def test_unwritable_out_refused_first(unwritable, capsys, command):
    suffix = {"run": ".csv", "actuation": ".csv", "simulate": ".nc", "animate": ".gif"}
    out = unwritable / f"x{suffix[command[0]]}"
    assert main_cli([*command, "--out", str(out)]) == 2
    assert capsys.readouterr().err.startswith("tailload: error: --out: cannot write in directory")


def test_sweep_into_a_directory_computes_nothing(tmp_path, capsys, monkeypatch):
    import tailload.sweeps.execution as execution

    calls = []
    real = execution.run_chunk
    monkeypatch.setattr(execution, "run_chunk", lambda task: calls.append(task) or real(task))
    sweep = sweep_file(tmp_path / "s.toml", "s", [1.0, 1.1])
    out = tmp_path / "r.nc"
    out.mkdir()
    assert main_cli(["sweep", str(sweep), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"tailload: error: --out: must be a file name, got the directory {out}")
    assert calls == [] and sorted(tmp_path.iterdir()) == [out, sweep]


def test_errors_name_the_users_path_not_a_temporary_file(tmp_path, capsys, monkeypatch):
    """A failing rename (here: EXDEV, as across devices) is reported on the user's --out."""
    real = os.replace

    def replace(src, dst):
        if Path(dst).name == "m4.csv":
            raise OSError(errno.EXDEV, os.strerror(errno.EXDEV), str(src), str(dst))
        return real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    out = tmp_path / "m4.csv"
    assert main_cli(["run", str(EXAMPLE), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert lines(err) == [f"tailload: error: {out} {os.strerror(errno.EXDEV)}"], err
    assert list(tmp_path.iterdir()) == []


# -- what tailload deletes -------------------------------------------------------------------------
def test_a_users_parts_directory_is_never_used_or_deleted(tmp_path, capsys):
    sweep = sweep_file(tmp_path / "s.toml", "s", [1.0, 1.1])
    out = tmp_path / "r.nc"
    mine = tmp_path / "r.nc.parts"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work")
    before = snapshot(tmp_path)
    assert main_cli(["sweep", str(sweep), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "--out:" in err and "did not make" in err and str(mine) in err
    assert snapshot(tmp_path) == before


def test_a_symlinked_parts_directory_is_never_followed(tmp_path, capsys):
    sweep = sweep_file(tmp_path / "s.toml", "s", [1.0, 1.1])
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "keep.txt").write_text("mine")
    out = tmp_path / "r.nc"
    (tmp_path / "r.nc.parts").symlink_to(elsewhere, target_is_directory=True)
    before = snapshot(tmp_path)
    assert main_cli(["sweep", str(sweep), "--out", str(out), "--workers", "1"]) == 2
    assert "symbolic link" in capsys.readouterr().err
    assert snapshot(tmp_path) == before


def test_files_left_in_a_parts_directory_survive(tmp_path):
    """tailload removes only its own files from its parts directory (and the directory only
    when nothing else is left)."""
    sweep = sweep_file(tmp_path / "s.toml", "s", [1.0, 1.1, 1.2, 1.3])
    out = tmp_path / "r.nc"
    interrupted_sweep(tmp_path, sweep, out)
    parts = tmp_path / "r.nc.parts"
    (parts / "notes.txt").write_text("mine")
    assert main_cli(["sweep", str(sweep), "--out", str(out), "--resume", "--workers", "1"]) == 0
    assert sorted(p.name for p in parts.iterdir()) == ["notes.txt"]
    with xr.open_dataset(out) as ds:
        assert ds.sizes["tail.segments.0.mass"] == 4


# -- symbolic links are written through --------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".csv", ".nc"])
def test_symlinked_output_is_written_through(tmp_path, suffix):
    real_dir = tmp_path / "elsewhere"
    real_dir.mkdir()
    real = real_dir / f"real{suffix}"
    real.write_text("old")
    link = tmp_path / f"out{suffix}"
    link.symlink_to(real)
    assert main_cli(["run", str(EXAMPLE), "--out", str(link), "--s-points", "3"]) == 0
    assert link.is_symlink() and os.readlink(link) == str(real)
    direct = tmp_path / f"direct{suffix}"
    assert main_cli(["run", str(EXAMPLE), "--out", str(direct), "--s-points", "3"]) == 0
    assert real.read_bytes() != b"old"
    if suffix == ".csv":
        assert real.read_bytes() == direct.read_bytes()
    else:
        with xr.open_dataset(real) as a, xr.open_dataset(direct) as b:
            xr.testing.assert_identical(a.load(), b.load())
    assert sorted(p.name for p in real_dir.iterdir()) == [real.name]  # no temporary left


def test_dangling_symlink_creates_its_target(tmp_path):
    real = tmp_path / "d" / "new.csv"
    real.parent.mkdir()
    link = tmp_path / "out.csv"
    link.symlink_to(real)
    assert main_cli(["run", str(EXAMPLE), "--out", str(link)]) == 0
    assert link.is_symlink() and real.is_file()


def test_device_target_is_refused(tmp_path, capsys):
    link = tmp_path / "out.csv"
    link.symlink_to("/dev/null")
    assert main_cli(["run", str(EXAMPLE), "--out", str(link)]) == 2
    assert "not a regular file" in capsys.readouterr().err
    assert Path("/dev/null").is_char_device()


# -- bounded counts ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["run", str(EXAMPLE), "--out", "x.nc", "--s-points", "9223372036854775807"], "--s-points"),
        (["run", str(EXAMPLE), "--out", "x.nc", "--s-points", "1"], "--s-points"),
        (["actuation", str(ACTUATED), "--out", "x.csv", "--points", "10000000000"], "--points"),
        (["simulate", str(ACTUATED), "--out", "x.nc", "--nodes", "9223372036854775807"], "--nodes"),
        (["sweep", "s.toml", "--out", "x.nc", "--workers", "1000000"], "--workers"),
        (["sweep", "s.toml", "--out", "x.nc", "--chunk", "0"], "--chunk"),
        (["sweep", "s.toml", "--out", "x.nc", "--chunk", "99999999999999"], "--chunk"),
    ],
)
def test_count_options_are_bounded(tmp_path, capsys, monkeypatch, args, option):
    monkeypatch.chdir(tmp_path)
    sweep_file(tmp_path / "s.toml", "s", [1.0, 1.1])
    assert main_cli(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"tailload: error: {option}: must be between "), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]

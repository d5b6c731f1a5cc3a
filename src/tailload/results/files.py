"""Writing results: CSV and NetCDF, always atomically (a failed or interrupted write leaves
the old file as it was).

Every writer goes through :func:`atomic_path` (or :func:`atomic_paths` for several
files that belong together): the data is written to a hidden temporary file beside the
target and renamed over it only once complete. The rules, shown by ``tests/test_faults.py``:

- **Checked first.** :func:`check_output` refuses a bad output path (suffix, missing or
  unwritable directory, a directory or other non-regular file in the way) before any
  work, naming the option.
- **Symbolic links are written through.** An output that is a symbolic link keeps being
  one: the file it points to is replaced (temporary file beside the target, rename).
- **Errors name the user's path**, never the hidden temporary file.
- **Interruptions.** SIGTERM is turned into :class:`Terminated` (a
  :class:`KeyboardInterrupt`) by :func:`terminate_as_interrupt`; while a file is
  serialised, written and renamed, SIGINT and SIGTERM are held back
  (:func:`deferred_signals`) and take effect right after, before the rename: an
  interrupted command leaves the old file intact, never a half-written one.
- **A full disk** ends with an :class:`OSError` naming the target; NetCDF files are
  serialised in memory first (HDF5 closing a file on a full disk can crash the process),
  then written with plain system calls.
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from tailload.results.solution import CSV_COLUMNS, Solution

if TYPE_CHECKING:
    import xarray

    from tailload.results.netcdf4_writer import Variable

__all__ = [
    "atomic_path",
    "atomic_paths",
    "check_output",
    "deferred_signals",
    "terminate_as_interrupt",
    "Terminated",
    "real_target",
    "dataset_bytes",
    "variables_bytes",
    "probe_directory",
    "write_bytes",
    "write_dataset",
    "write_csv",
    "write_netcdf",
    "write_solution",
    "write_table_csv",
    "netcdf_engine",
    "without_dask",
    "OUTPUT_SUFFIXES",
]

OUTPUT_SUFFIXES = (".csv", ".nc")


# -- interruptions ---------------------------------------------------------------------------
class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C's :class:`KeyboardInterrupt` (the command line exits 143)."""

    exit_status = 128 + signal.SIGTERM

    def __init__(self, message: str = "terminated") -> None:
        super().__init__(message)


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    raise Terminated()


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` (as SIGINT raises KeyboardInterrupt).

    Cleanup code (``finally``, context managers) then runs on SIGTERM as on Ctrl-C.
    Outside the main thread this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


@contextlib.contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back during the block; act on them when it ends.

    A signal received inside the block is handled once the block is done (also when it
    fails), by the handler that was in place: ``KeyboardInterrupt`` for SIGINT,
    :class:`Terminated` for SIGTERM under :func:`terminate_as_interrupt` (or by default),
    nothing when the signal was ignored. So no interrupt is raised inside a library's
    cleanup code, where Python could only print and ignore it. Nested blocks defer to the
    outermost. Outside the main thread this does nothing.
    """
    if threading.current_thread() is not threading.main_thread() or _DEFERRING:
        yield
        return
    received: list[int] = []

    def hold(signum: int, frame: FrameType | None) -> None:
        received.append(signum)

    old = {s: signal.signal(s, hold) for s in (signal.SIGINT, signal.SIGTERM)}
    _DEFERRING.append(True)
    try:
        yield
    finally:
        _DEFERRING.pop()
        for s, handler in old.items():
            signal.signal(s, handler)
        for s, default in ((signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)):
            if s in received:
                handler = old[s]
                if callable(handler):  # e.g. Python's own SIGINT handler: KeyboardInterrupt
                    handler(s, None)
                elif handler == signal.SIG_DFL:
                    raise default()


_DEFERRING: list[bool] = []


# -- output paths ----------------------------------------------------------------------------
def real_target(path: str | Path) -> Path:
    """The file a write to ``path`` replaces: ``path`` itself, or the end of its symbolic links."""
    path = Path(path)
    if os.path.islink(path):
        return Path(os.path.realpath(path))
    return path


def check_output(
    path: str | Path, option: str = "--out", suffixes: Sequence[str] | None = None
) -> Path:
    """Refuse an output path that cannot be written, before any work is done.

    Parameters
    ----------
    path : str or Path
        The output file as the user gave it.
    option : str
        The option that named it (for the message).
    suffixes : sequence of str, optional
        Allowed suffixes (lower case, with the dot).

    Returns
    -------
    Path
        The file that will be replaced (symbolic links followed, see :func:`real_target`).

    Raises
    ------
    ValueError
        Wrong suffix; the path is a directory or another non-regular file (a device, a
        pipe); its directory is missing, not a directory, or not writable.
    """
    path = Path(path)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        allowed = suffixes[0] if len(suffixes) == 1 else f"one of {', '.join(suffixes)}"
        raise ValueError(f"{option}: suffix must be {allowed}, got '{path.suffix or path.name}'")
    target = real_target(path)
    if target.is_dir():
        raise ValueError(f"{option}: must be a file name, got the directory {path}")
    if target.exists() and not target.is_file():
        raise ValueError(f"{option}: {path} is not a regular file")
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        where = directory if directory == path.parent else f"{directory} (the target of {path})"
        raise ValueError(f"{option}: directory {where} does not exist")
    try:
        probe_directory(directory, f".{target.name}.", ".tmp")
    except OSError as exc:
        raise ValueError(
            f"{option}: cannot write in directory {directory} ({exc.strerror or exc})"
        ) from None
    return target


def probe_directory(directory: Path, prefix: str, suffix: str = "") -> None:
    """Make an empty file in ``directory`` and remove it: the only sure test that a write
    there will succeed. Signals are deferred meanwhile (one between the two steps would
    leave the probe behind).

    Raises
    ------
    OSError
        The file cannot be made.
    """
    with deferred_signals():
        fd, probe = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=directory)
        os.close(fd)
        os.unlink(probe)


def _relabel(exc: OSError, name: str) -> OSError:
    """The same error, naming the user's output instead of a temporary file."""
    code = exc.errno if exc.errno is not None else errno.EIO
    return OSError(code, exc.strerror or os.strerror(code), name)


def _temporary(target: Path) -> Path:
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise ValueError(f"--out: directory {directory} does not exist")
    fd, tmp_name = tempfile.mkstemp(
        prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}", dir=directory
    )
    os.close(fd)
    tmp = Path(tmp_name)
    # mkstemp makes the file private (0600); give it the mode a plain open() would
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    return tmp


@contextlib.contextmanager
def atomic_paths(targets: Sequence[str | Path]) -> Iterator[list[Path]]:
    """Yield temporary paths beside ``targets``; move them onto the targets once all are written.

    A target that is a symbolic link is written through: the file it points to is
    replaced and the link kept. The renames run with signals deferred
    (:func:`deferred_signals`): an interrupt received during them acts once all are done,
    so the targets are either all old or all new. On any exception every temporary file
    is removed and no target is touched. An :class:`OSError` names the target, not the
    temporary file. Each temporary file keeps its target's suffix (``.OUT.XXXX.tmp.nc``)
    so writers that go by the suffix pick the right format.
    """
    users = [Path(t) for t in targets]
    reals = [real_target(t) for t in users]
    tmps: list[Path] = []
    try:
        for user, real in zip(users, reals):
            try:
                # deferred: a signal between making the file and recording it would leak it
                with deferred_signals():
                    tmps.append(_temporary(real))
            except OSError as exc:
                raise _relabel(exc, str(user)) from None
        try:
            yield tmps
            with deferred_signals():
                for tmp, real in zip(tmps, reals):
                    os.replace(tmp, real)
        except OSError as exc:
            name = _which(exc, users, reals, tmps)
            if name is None:
                raise
            raise _relabel(exc, name) from None
    finally:
        with deferred_signals():  # a signal must not cut the clean-up short
            for tmp in tmps:
                if os.path.lexists(tmp):
                    tmp.unlink()


def _which(exc: OSError, users: list[Path], reals: list[Path], tmps: list[Path]) -> str | None:
    """The user's name of the output an error is about: the one whose file or temporary file
    it names, every output when it names no file, ``None`` when it is about another file."""
    if exc.filename is None:
        return " and ".join(str(u) for u in users)
    name = os.fsdecode(exc.filename)
    for user, real, tmp in zip(users, reals, tmps):
        if name in (str(real), str(tmp)):
            return str(user)
    return None


@contextlib.contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; move it onto ``target`` on success.

    On any exception the temporary file is removed and ``target`` is untouched. See
    :func:`atomic_paths` for symbolic links, signals and error messages.
    """
    with atomic_paths([target]) as (tmp,):
        yield tmp


def write_bytes(path: Path, data: bytes | memoryview) -> None:
    """Write ``data`` to ``path`` (truncating) with plain system calls and flush it to disk.

    Raises
    ------
    OSError
        E.g. ``ENOSPC`` on a full disk: always raised here, never at a later close.
    """
    view = memoryview(data).cast("B")
    fd = os.open(path, os.O_WRONLY | os.O_TRUNC | os.O_CREAT, 0o666)
    try:
        done = 0
        while done < len(view):
            done += os.write(fd, view[done : done + (1 << 24)])
        os.fsync(fd)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    finally:
        os.close(fd)


def dataset_bytes(ds: xarray.Dataset) -> memoryview:
    """The NetCDF file of a dataset, made in memory (:func:`netcdf_engine`).

    With h5netcdf installed the file is NetCDF-4, made by
    :func:`tailload.results.netcdf4_writer.netcdf4_bytes` (h5py directly, the file
    h5netcdf would make, several times faster) when it writes everything the dataset
    holds, else by ``to_netcdf(engine="h5netcdf")``; without h5netcdf, scipy's NetCDF-3.
    Signals are deferred meanwhile (:func:`deferred_signals`): an interrupt inside the
    HDF5 library's cleanup would be lost. The dataset must hold its data in memory
    (numpy arrays, no dask chunks).
    """
    engine = netcdf_engine()
    with deferred_signals(), _local_dask():
        if engine == "h5netcdf":
            from tailload.results.netcdf4_writer import netcdf4_bytes

            try:
                return netcdf4_bytes(ds)
            except Exception:  # noqa: BLE001 - h5netcdf writes it, or raises its own error
                # (Unsupported: what tailload's writer does not write; invalid names or
                # attributes: h5netcdf raises the same error; an xarray whose internals the
                # writer uses have changed: a file all the same)
                pass
        data = ds.to_netcdf(engine=engine)
    return memoryview(data)


@contextlib.contextmanager
def without_dask() -> Iterator[None]:
    """Within the block, dask cannot be imported (unless it already is).

    For a command that computes with numpy arrays only: xarray, when it builds a dataset or
    writes a file, imports dask and distributed (about 0.5 s) just to find that no array is
    a dask array and no dask scheduler runs. With the import refused (``sys.modules["dask"]
    = None``, Python's way to mark a module unavailable), xarray behaves as without dask
    installed. xarray remembers that answer for the life of the process, so this is meant
    for a whole command-line process, not around a library call; when dask is already
    loaded (a Dask scheduler is used) the block changes nothing.
    """
    if "dask" in sys.modules:  # loaded, or refused by an enclosing block
        yield
        return
    sys.modules["dask"] = None  # type: ignore[assignment]
    try:
        yield
    finally:
        if "dask" in sys.modules and sys.modules["dask"] is None:  # not loaded meanwhile
            del sys.modules["dask"]


@contextlib.contextmanager
def _local_dask() -> Iterator[None]:
    """Dask's local scheduler while a file is made in memory: with a distributed client
    running, xarray would ask the cluster for a lock named after the in-memory buffer."""
    if sys.modules.get("dask") is None:  # not loaded, or refused (:func:`without_dask`)
        yield
        return
    import dask

    with dask.config.set(scheduler="synchronous"):
        yield


def write_dataset(ds: xarray.Dataset, path: str | Path) -> None:
    """Write a dataset as NetCDF, atomically; a full disk is a plain :class:`OSError`.

    The file is serialised in memory first (:func:`dataset_bytes`) and then written with
    :func:`write_bytes`: the HDF5 library, when its writes fail at close, can crash the
    process, so it never writes to disk itself. Peak memory is the dataset plus its file.
    """
    _write_made(path, lambda: dataset_bytes(ds))


def _write_made(path: str | Path, make: Callable[[], bytes | memoryview]) -> None:
    """Write the bytes ``make()`` returns to ``path``, atomically: made in memory first,
    then written with signals deferred (see :func:`write_dataset`)."""
    with atomic_path(path) as tmp:
        data = make()
        with deferred_signals():
            write_bytes(tmp, data)


def write_table_csv(path: str | Path, columns: Sequence[str], data: NDArray[np.float64]) -> None:
    """Write a numeric table with a header row, atomically (``%.17g``: lossless)."""
    with atomic_path(path) as tmp:
        np.savetxt(tmp, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")


def write_csv(solution: Solution, path: str | Path) -> None:
    """Write the base series, one row per time sample (columns :data:`CSV_COLUMNS`)."""
    write_table_csv(path, CSV_COLUMNS, solution.table())


def solution_bytes(solution: Solution) -> memoryview:
    """The NetCDF file of ``solution.to_dataset()``, made in memory.

    With h5netcdf installed, made from the arrays by
    :func:`tailload.results.netcdf4_writer.arrays_bytes`, without xarray (the file xarray's
    pipeline gives; ``tests/test_netcdf4_writer.py`` compares them object by object, for
    float64, float32 and compressed internal loads); else :func:`dataset_bytes` of the
    dataset (both through :func:`variables_bytes`).
    """
    data, coords, attrs, encodings = solution.dataset_parts()
    return variables_bytes(plain_variables(data, coords, encodings), attrs, solution.to_dataset)


def write_netcdf(solution: Solution, path: str | Path) -> None:
    """Write the solution's dataset (base series and internal loads) as NetCDF-4."""
    _write_made(path, lambda: solution_bytes(solution))


def plain_variables(
    data: Mapping[str, Any],
    coords: Mapping[str, Any],
    encodings: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, Variable]:
    """Data variables and coordinates given as xarray takes them, ``{name: (dims, values,
    attrs)}`` (``dims`` a name or a tuple of names), as :class:`Variable` objects in
    xarray's order (the data variables, then the coordinates), with their ``encodings``."""
    from tailload.results.netcdf4_writer import Variable

    encodings = encodings or {}
    return {
        name: Variable(
            (dims,) if isinstance(dims, str) else tuple(dims),
            np.asarray(values),
            attrs,
            encodings.get(name, {}),
        )
        for name, (dims, values, attrs) in {**data, **coords}.items()
    }


def variables_bytes(
    variables: Mapping[str, Variable],
    attrs: Mapping[str, Any],
    dataset: Callable[[], xarray.Dataset],
) -> memoryview:
    """The NetCDF file of plain variables: the file :func:`dataset_bytes` makes of
    ``dataset()`` (the same variables as an ``xarray.Dataset``).

    With h5netcdf installed, made by :func:`tailload.results.netcdf4_writer.arrays_bytes`
    from the arrays, without xarray (``tests/test_netcdf4_writer.py`` compares the two
    files object by object), signals deferred; else, or should that writer refuse them
    (:class:`~tailload.results.netcdf4_writer.Unsupported`), :func:`dataset_bytes` of
    ``dataset()``.
    """
    if netcdf_engine() == "h5netcdf":
        from tailload.results.netcdf4_writer import Unsupported, arrays_bytes

        try:
            with deferred_signals():  # as dataset_bytes: not inside HDF5's cleanup
                return arrays_bytes(variables, attrs)
        except Unsupported:  # what it does not write: through xarray
            pass
    return dataset_bytes(dataset())


def netcdf_engine() -> Literal["h5netcdf", "scipy"]:
    """``h5netcdf`` (NetCDF-4) when installed, else scipy's NetCDF-3 writer."""
    try:
        import h5netcdf  # noqa: F401
    except ImportError:
        return "scipy"
    return "h5netcdf"


def import_writers(with_xarray: bool = True) -> None:
    """Import now what :func:`dataset_bytes` needs: xarray (with pandas), h5py, h5netcdf.

    About a second on a 2 GHz core, more with pyarrow installed (pandas imports it). A
    command that computes on worker processes calls this while they work, so that the
    file is written as soon as the results are in. With ``with_xarray=False``, only what
    :func:`tailload.results.netcdf4_writer.arrays_bytes` needs (h5py: tens of
    milliseconds); xarray all the same when h5netcdf is missing (scipy's NetCDF-3 writer
    is used through xarray).
    """
    engine = netcdf_engine()
    if with_xarray or engine != "h5netcdf":
        import xarray  # noqa: F401
    if engine == "h5netcdf":
        import h5py  # noqa: F401

        import tailload.results.netcdf4_writer  # noqa: F401

        if with_xarray:
            import xarray.backends.h5netcdf_  # noqa: F401
            import xarray.backends.writers  # noqa: F401


def write_solution(solution: Solution, path: str | Path) -> None:
    """Write by suffix: ``.csv`` (base series) or ``.nc`` (everything)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".csv":
        write_csv(solution, path)
    elif suffix == ".nc":
        write_netcdf(solution, path)
    else:
        raise ValueError(
            f"--out: suffix must be one of {', '.join(OUTPUT_SUFFIXES)}, got '{suffix}'"
        )

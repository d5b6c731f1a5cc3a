"""Writing results: CSV and NetCDF, always atomically (a failed write leaves nothing).

Every writer goes through :func:`atomic_path`: the data is written to a hidden
temporary file beside the target and renamed over it only once complete.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from tailload.results.solution import CSV_COLUMNS, Solution

__all__ = ["atomic_path", "write_csv", "write_netcdf", "write_solution", "OUTPUT_SUFFIXES"]

OUTPUT_SUFFIXES = (".csv", ".nc")


@contextlib.contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; move it onto ``target`` on success.

    On any exception the temporary file is removed and ``target`` is untouched.
    """
    target = Path(target)
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():
        raise ValueError(f"--out: directory {directory} does not exist")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    os.close(fd)
    tmp = Path(tmp_name)
    # mkstemp makes the file private (0600); give it the mode a plain open() would
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield tmp
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_table_csv(path: str | Path, columns: Sequence[str], data: NDArray[np.float64]) -> None:
    """Write a numeric table with a header row, atomically (``%.17g``: lossless)."""
    with atomic_path(path) as tmp:
        np.savetxt(tmp, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")


def write_csv(solution: Solution, path: str | Path) -> None:
    """Write the base series, one row per time sample (columns :data:`CSV_COLUMNS`)."""
    write_table_csv(path, CSV_COLUMNS, solution.table())


def write_netcdf(solution: Solution, path: str | Path) -> None:
    """Write the solution's dataset (base series and internal loads) as NetCDF-4."""
    ds = solution.to_dataset()
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine=netcdf_engine())


def netcdf_engine() -> Literal["h5netcdf", "scipy"]:
    """``h5netcdf`` (NetCDF-4) when installed, else scipy's NetCDF-3 writer."""
    try:
        import h5netcdf  # noqa: F401
    except ImportError:
        return "scipy"
    return "h5netcdf"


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

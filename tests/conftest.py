"""Shared fixtures: the paper's Table 1 tails and mode trajectories (docs/conventions.md)."""

import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

# pytest-xdist's workers start with SIGINT ignored, and a child process inherits that:
# the tests of Ctrl-C need the default of an interactive shell (KeyboardInterrupt here,
# the default disposition in the processes they start)
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

from tailload import Tail, WaypointTrajectory  # noqa: E402

L, M = 0.5, 2.25  # Table 1 of the paper: L = 0.5 m, m = 2.25 kg, r = 0.01 m


@pytest.fixture
def two_segment_tail() -> Tail:
    return Tail.uniform(length=L, mass=M, segments=2)


@pytest.fixture
def m4() -> WaypointTrajectory:
    """Mode M4 (paper Table 2): beta1 -> pi/(2 L1), beta2 -> -pi/(4 L2), 2.5 s spans."""
    return WaypointTrajectory.from_beta(
        durations=[2.5, 2.5],
        beta=[[0.0, np.pi / (2 * 0.25), 0.0], [0.0, -np.pi / (4 * 0.25), 0.0]],
    )


@pytest.fixture
def plain_and_compiled():
    """``run(code) -> (plain, compiled)``: the JSON a Python snippet prints, run in a fresh
    process with ``TAILLOAD_NO_NUMBA=1`` (the kernels as plain Python) and without it."""

    def run(code: str):
        printed = []
        for flag in ("1", ""):
            env = dict(os.environ, TAILLOAD_NO_NUMBA=flag)
            out = subprocess.run(
                [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
            )
            printed.append(json.loads(out.stdout))
        return printed[0], printed[1]

    return run

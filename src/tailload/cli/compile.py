"""``tailload compile``: build the kernels ahead of time, so commands start without numba.

Every command's first kernel call otherwise waits for numba (its import, its type
system, its BLAS check; about a second on a 2 GHz core) even when the machine code is
cached. This command runs a small workload through every kernel under numba (which
compiles them, or loads them from its cache), exports every signature they were
compiled for into one extension module for this CPU (:mod:`tailload.native.build`),
then runs the same workload in a fresh process on the module and requires the outputs
to be bit for bit those of numba's kernels; a module that fails that check is removed.
Calls the module was not built for (other argument types) still go to numba.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["COMMAND", "HELP", "add_arguments", "main", "workload", "jit_kernels"]

COMMAND = "compile"

HELP = "compile the kernels ahead of time for this CPU (commands then start without numba)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``tailload compile``."""
    parser.add_argument(
        "--status",
        action="store_true",
        help="only say whether a current module is built and where (exit 1 if none)",
    )


def workload() -> list[np.ndarray]:
    """Outputs of a small run through every kernel (each call shape the commands use).

    Base and internal loads of the paper's tail (waypoint and function trajectories,
    fixed and moving base), a sweep case's metrics (the sweep's path and the general one),
    and the forward model: statics, position and force control, a given starting
    equilibrium, multiple shooting.
    """
    from tailload import BaseMotion, FunctionTrajectory, base_loading, internal_loading
    from tailload.actuated.rod import RodModel
    from tailload.paper.closed_loop import paper_actuated_case
    from tailload.sweeps.metrics import PreparedCase, case_metrics, prepared_metrics

    out: list[np.ndarray] = []
    ac = paper_actuated_case("M1", span=0.5, samples=41)
    case = ac.case
    tail, traj, t = case.tail, case.trajectory, case.times()
    for base_motion in (None, BaseMotion(angular_velocity=(0.0, 0.0, 0.7))):
        loads = internal_loading(tail, traj, t, [0.0, 0.1, 0.3], base_motion=base_motion)
        out += [loads.total.force, loads.total.moment]
    k = traj.evaluate(t)
    function = FunctionTrajectory(
        function=lambda tt: traj.evaluate(tt), n_segments=2, duration=traj.duration
    )
    out.append(base_loading(tail, function, t).total.moment)
    out.append(np.asarray(k.curvature))
    metrics = case_metrics(case, series=True)
    out += [np.asarray(metrics.values), np.asarray(metrics.series)]
    general = PreparedCase(case=case, time=t, layout=None, options=None)  # the general path
    out.append(np.asarray(prepared_metrics(general).values))
    rod = RodModel(tail=tail, material=ac.material, actuation=ac.actuation, nodes=11)
    zeros = np.zeros(rod.n_actuators)
    pull = np.linspace(0.0, 1.0, rod.n_actuators)
    for kwargs in ({"displacements": lambda _t: zeros}, {"forces": lambda tt: pull * tt}):
        run = rod.simulate(duration=0.02, time_step=0.005, **kwargs)
        out += [run.tip_position, run.base_force, run.actuator_force]
    rest = rod.statics(displacements=zeros)
    run = rod.simulate(
        duration=0.002, time_step=0.001, displacements=lambda _t: zeros, initial=rest
    )
    out += [rest.state.position, run.tip_position, run.base_moment]
    return [np.ascontiguousarray(a, dtype=float) for a in out]


def _digest(arrays: list[np.ndarray]) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def jit_kernels() -> dict[str, Any]:
    """Every kernel with an export, as numba's dispatcher, by qualified name."""
    from tailload.actuated import rod, rod_kernels
    from tailload.model import loading_kernel
    from tailload.sweeps import metrics

    rod_kernels.compile_kernels()
    found: list[Any] = [
        *loading_kernel.jit_vector_kernels().values(),
        *metrics.jit_loops(),
        *(getattr(module, name) for name, module in rod._ROD_KERNELS.items()),
    ]
    return {f"{d.py_func.__module__}.{d.py_func.__name__}": d for d in found}


#: Run in a fresh process on the built module: the workload's digest and how many calls
#: went to the module and to numba.
_VERIFY = r"""
import json, sys
from tailload.cli.compile import _digest, workload
from tailload.native import ahead
outputs = workload()
calls = {"ahead": 0, "jit": 0}
import gc
for obj in gc.get_objects():
    if isinstance(obj, ahead.Ahead):
        calls["ahead"] += obj.calls_ahead
        calls["jit"] += obj.calls_jit
print(json.dumps({"digest": _digest(outputs), "loaded": ahead.loaded(), **calls}))
"""


def _status() -> int:
    """``--status``: whether this process would use a built module (exit 0) or not (1)."""
    from tailload.native import ahead

    _name, library, manifest = ahead.module_paths()
    if not ahead.enabled():
        print("tailload: compiled kernels switched off (TAILLOAD_NO_AOT or TAILLOAD_NO_NUMBA)")
        return 1
    if not ahead.loaded():
        state = "not current or not loadable" if library.exists() else "none built"
        print(
            f"tailload: no current compiled kernels ({state}; expected {library}); "
            "run `tailload compile`"
        )
        return 1
    n = sum(len(v) for v in ahead._load().values())
    try:
        built = json.loads(manifest.read_text()).get("built", "?")
    except (OSError, ValueError):  # pragma: no cover - loaded a moment ago
        built = "?"
    print(f"tailload: {n} compiled kernels, current, in {library} (built {built})")
    return 0


def _fail(message: str) -> int:
    print(f"tailload: error: {message}", file=sys.stderr)
    return 1


def main(args: argparse.Namespace) -> int:
    """Run ``tailload compile``."""
    if args.status:
        return _status()
    from tailload.native import ahead
    from tailload.native.build import (
        BuildError,
        build,
        check_tools,
        publish,
        remove_stale,
        workspace_in,
    )

    if os.environ.get("TAILLOAD_NO_NUMBA"):
        return _fail("TAILLOAD_NO_NUMBA is set: there are no compiled kernels to build")
    try:
        check_tools()
        workspace = workspace_in(ahead.cache_dir())
    except BuildError as exc:
        return _fail(str(exc))
    os.environ["TAILLOAD_NO_AOT"] = "1"  # this process: numba's kernels, to export them
    start = time.perf_counter()
    print("tailload: running every kernel under numba (its first compilation takes minutes)")
    reference = _digest(workload())
    print(f"tailload: kernels ready in {time.perf_counter() - start:.1f} s")
    with workspace as staging_name:
        staging = Path(staging_name)
        try:
            counts = build(jit_kernels(), staging, log=lambda line: print(f"tailload: {line}"))
        except BuildError as exc:
            return _fail(str(exc))
        # the check runs on the staged module: nothing is used before it passes
        env = {k: v for k, v in os.environ.items() if k != "TAILLOAD_NO_AOT"}
        env["TAILLOAD_CACHE_DIR"] = str(staging)
        check = subprocess.run(
            [sys.executable, "-c", _VERIFY], capture_output=True, text=True, env=env, check=False
        )
        report: dict[str, Any] = {}
        if check.returncode == 0:
            report = json.loads(check.stdout.strip().splitlines()[-1])
        if check.returncode != 0:
            lines = check.stderr.strip().splitlines()
            return _fail(f"the compiled module failed its check ({lines[-1] if lines else ''})")
        if not report.get("loaded"):
            return _fail("the compiled module failed its check (it did not load)")
        if report.get("digest") != reference:
            return _fail("the compiled module failed its check (its outputs differ from numba's)")
        if report.get("jit") or not report.get("ahead"):
            return _fail(
                "the compiled module failed its check (the workload's calls did not all reach "
                f"it: {report.get('ahead')} did, {report.get('jit')} went to numba)"
            )
        path = publish(staging)
    removed = remove_stale(path.parent)
    n = sum(counts.values())
    print(
        f"tailload: {n} exports of {len(counts)} kernels in {path}; checked: the workload's "
        f"outputs are bit for bit numba's ({report['ahead']} calls compiled ahead, "
        f"{report['jit']} left to numba); total {time.perf_counter() - start:.1f} s"
    )
    if removed:
        print(f"tailload: removed {removed} module(s) of this installation built before")
    return 0

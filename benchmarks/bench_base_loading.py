"""Speed of the loading: against the numpy implementation, the paper's method and Pinocchio.

Run ``python benchmarks/bench_base_loading.py`` (``--quick`` for a smoke run). It
prints markdown tables and writes ``benchmarks/results/base_loading.json``.

Beside the three methods below, in the same process: the previous, pure-numpy
implementation (``tailload.model.loading_reference``) per sample and per call (one
sample), on M4 and on a two-segment tail with a density jump; the internal loads at
S = 11, 101 and 301 sections against the base loading (and against the numpy
implementation); the start-up of a fresh process (compiling the loop with an empty
numba cache, and loading it from the cache); ``tailload run`` on 50,001 samples to
CSV and to NetCDF (default storage, and full float64 internal loads); the moving base
(``base_motion``: constant rates, and time-varying ones given as functions of t, with a
tilted gravity vector) against the fixed base, on M4 and on a tail with bodies and
turning bending planes, the calls interleaved in the same process.

Mode M4 of the paper (Table 1 tail: two segments of 0.25 m, 1.125 kg, r = 0.01 m;
beta1 0 -> pi/(2 L1) -> 0, beta2 0 -> -pi/(4 L2) -> 0 over spans 2.5 s + 2.5 s),
all in one process:

- tailload ``base_loading`` (gravity/inertia split included) at 50,001 samples;
- the paper's method, ``tests/peers/ivp.py`` (per sample: kinematics from the
  base and Eq. 2 from the tip with scipy DOP853, rtol 1e-12), on a subset;
- the Pinocchio chain of ``tests/peers/pinocchio_chain.py``, 100 links per segment
  (M4 is planar: one RY joint per link, nv = 200), two RNEA calls per sample
  (gravity, total), joint trajectories included, on 2,000 samples.

In-process times are medians of repeats of the process's CPU time
(``time.process_time``: the work is single-threaded, and CPU time is what other jobs
on a shared machine disturb least; ``--wall`` for wall-clock time); the fresh-process
figures (start-up, ``tailload run``) are wall-clock. Accuracy is the
largest deviation from tailload over the compared samples, relative to the peak
force and moment magnitudes. Memory: peak traced allocation (``tracemalloc``) and
peak resident-set growth (Linux ``VmHWM`` after a reset, minus ``VmRSS`` before) of ``base_loading`` on 1,000,000 samples, each in a fresh process.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the peer references live in tests/peers

import pinocchio as pin  # noqa: E402
import scipy  # noqa: E402

import tailload  # noqa: E402
from machine import bytecode, cpu_model, gauge  # noqa: E402
from peers.cases import bodies, density_jump, m4  # noqa: E402
from peers.ivp import base_loading_ivp  # noqa: E402
from peers.pinocchio_chain import build_chain, chain_base_loading  # noqa: E402
from tailload import BaseMotion, base_loading, internal_loading  # noqa: E402
from tailload.model.loading_reference import (  # noqa: E402
    base_loading_reference,
    internal_loading_reference,
)

RESULTS = ROOT / "benchmarks" / "results" / "base_loading.json"

_MEMORY_PROBE = """
import sys, time, tracemalloc
import numpy as np
sys.path.insert(0, {tests!r})
from peers.cases import m4
from tailload import base_loading
tail, traj = m4()
base_loading(tail, traj, np.linspace(0.0, 5.0, 11))  # imports and caches warm
t = np.linspace(0.0, traj.duration, {n})

def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
    return 0

try:  # reset the peak-RSS mark (Linux >= 4.0), so VmHWM below is this call's peak
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
except OSError:
    pass
before = status("VmRSS:")
if {traced}:
    tracemalloc.start()
start = time.perf_counter()
load = base_loading(tail, traj, t)
elapsed = time.perf_counter() - start
peak = tracemalloc.get_traced_memory()[1] if {traced} else 0
after = status("VmHWM:")
out = sum(a.nbytes for w in (load.total, load.gravity, load.inertia) for a in (w.force, w.moment))
print(peak, after - before, out, elapsed)
"""


_clock = time.process_time


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = _clock()
        fn()
        times.append(_clock() - start)
    return statistics.median(times)


def _stack(force_g, moment_g, force_i, moment_i) -> np.ndarray:
    return np.concatenate([force_g, moment_g, force_i, moment_i], axis=-1)  # (n_t, 12)


def _deviation(value: np.ndarray, ref: np.ndarray, peak_f: float, peak_m: float) -> float:
    scale = np.repeat([peak_f, peak_m, peak_f, peak_m], 3)
    return float(np.max(np.abs(value - ref) / scale))


def _memory(n: int, traced: bool) -> dict:
    code = _MEMORY_PROBE.format(tests=str(ROOT / "tests"), n=n, traced=traced)
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    peak, rss, result_bytes, elapsed = (float(x) for x in out.stdout.split())
    return {
        "traced_peak_bytes": peak,
        "rss_growth_bytes": rss,
        "result_bytes": result_bytes,
        "seconds": elapsed,
    }


def _interleaved(fns: dict, repeats: int) -> dict:
    """Median wall time of each function, the functions run in turn ``repeats`` times."""
    times: dict = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = _clock()
            fn()
            times[name].append(_clock() - start)
    return {name: statistics.median(v) for name, v in times.items()}


def _against_numpy(quick: bool) -> dict:
    """Per-sample time and fixed cost, compiled loop vs numpy implementation, same process."""
    out: dict = {}
    n = 5_001 if quick else 50_001
    for label, build in (("M4", m4), ("density_jump", density_jump)):
        tail, traj = build()
        t = np.linspace(0.0, traj.duration, n)
        one = t[n // 3 : n // 3 + 1]
        base_loading(tail, traj, t[:10])
        base_loading_reference(tail, traj, t[:10])
        per = _interleaved(
            {
                "new": lambda tail=tail, traj=traj, t=t: base_loading(tail, traj, t),
                "old": lambda tail=tail, traj=traj, t=t: base_loading_reference(tail, traj, t),
            },
            3 if quick else 5,
        )
        calls = 200 if quick else 2_000
        fixed = _interleaved(
            {
                "new": lambda tail=tail, traj=traj, one=one, calls=calls: [
                    base_loading(tail, traj, one) for _ in range(calls)
                ],
                "old": lambda tail=tail, traj=traj, one=one, calls=calls: [
                    base_loading_reference(tail, traj, one) for _ in range(calls // 10)
                ],
            },
            3 if quick else 5,
        )
        a = base_loading(tail, traj, t)
        b = base_loading_reference(tail, traj, t)
        peak_f = float(np.linalg.norm(b.total.force, axis=1).max())
        peak_m = float(np.linalg.norm(b.total.moment, axis=1).max())
        dev = _deviation(
            _stack(a.gravity.force, a.gravity.moment, a.inertia.force, a.inertia.moment),
            _stack(b.gravity.force, b.gravity.moment, b.inertia.force, b.inertia.moment),
            peak_f,
            peak_m,
        )
        out[label] = {
            "samples": n,
            "us_per_sample": {"tailload": per["new"] / n * 1e6, "numpy": per["old"] / n * 1e6},
            "speedup_per_sample": per["old"] / per["new"],
            "us_per_call_one_sample": {
                "tailload": fixed["new"] / calls * 1e6,
                "numpy": fixed["old"] / (calls // 10) * 1e6,
            },
            "deviation_vs_numpy": dev,
        }
    return out


def _moving_base(quick: bool) -> dict:
    """Per-sample time of the moving base against the fixed base, same process, interleaved."""
    out: dict = {}
    n = 5_001 if quick else 50_001
    constant = BaseMotion(
        angular_velocity=[0.7, -1.2, 2.0],
        angular_acceleration=[1.5, 0.4, -2.5],
        linear_acceleration=[3.0, -1.0, 2.0],
        gravity=[-8.0, 3.0, 4.0],
    )
    varying = BaseMotion(
        angular_velocity=lambda t: np.stack([np.sin(t), np.cos(t), 0.5 * t], axis=1),
        angular_acceleration=lambda t: np.stack([np.cos(t), -np.sin(t), 0.5 + 0 * t], axis=1),
        linear_acceleration=lambda t: np.stack([np.sin(2 * t), 0 * t, np.cos(t)], axis=1),
        gravity=[-9.0, 3.0, 2.0],
    )
    for label, build in (("M4", m4), ("bodies", bodies)):
        tail, traj = build()
        t = np.linspace(0.0, traj.duration, n)
        for bm in (None, constant, varying):
            base_loading(tail, traj, t[:10], base_motion=bm)
        per = _interleaved(
            {
                "fixed": lambda tail=tail, traj=traj, t=t: base_loading(tail, traj, t),
                "constant": lambda tail=tail, traj=traj, t=t: base_loading(
                    tail, traj, t, base_motion=constant
                ),
                "varying": lambda tail=tail, traj=traj, t=t: base_loading(
                    tail, traj, t, base_motion=varying
                ),
            },
            3 if quick else 7,
        )
        out[label] = {
            "samples": n,
            "us_per_sample": {k: v / n * 1e6 for k, v in per.items()},
            "ratio_to_fixed": {
                "constant": per["constant"] / per["fixed"],
                "varying": per["varying"] / per["fixed"],
            },
        }
    return out


def _internal_scaling(quick: bool) -> dict:
    """Internal loads at S sections against the base loading (and the numpy path), M4."""
    tail, traj = m4()
    n = 1_001 if quick else 10_001
    n_old = 201 if quick else 1_001
    t = np.linspace(0.0, traj.duration, n)
    t_old = np.linspace(0.0, traj.duration, n_old)
    base_loading(tail, traj, t[:5])
    out: dict = {"samples": n, "samples_numpy": n_old, "sections": {}}
    for S in (11, 101, 301):
        s = np.linspace(0.0, tail.length, S)
        internal_loading(tail, traj, t[:5], s)
        per = _interleaved(
            {
                "base": lambda: base_loading(tail, traj, t),
                "internal": lambda s=s: internal_loading(tail, traj, t, s),
            },
            5,
        )
        old = _interleaved({"old": lambda s=s: internal_loading_reference(tail, traj, t_old, s)}, 1)
        a = internal_loading(tail, traj, t_old, s)
        b = internal_loading_reference(tail, traj, t_old, s)
        peak_f = float(np.abs(b.total.force).max())
        peak_m = float(np.abs(b.total.moment).max())
        dev = _deviation(
            _stack(a.gravity.force, a.gravity.moment, a.inertia.force, a.inertia.moment),
            _stack(b.gravity.force, b.gravity.moment, b.inertia.force, b.inertia.moment),
            peak_f,
            peak_m,
        )
        out["sections"][str(S)] = {
            "us_per_sample": per["internal"] / n * 1e6,
            "times_base_loading": per["internal"] / per["base"],
            "numpy_us_per_sample": old["old"] / n_old * 1e6,
            "speedup_vs_numpy": (old["old"] / n_old) / (per["internal"] / n),
            "deviation_vs_numpy": dev,
        }
    return out


_START = """
import time
start = time.perf_counter()
import numpy as np
from tailload import base_loading
from tailload.model.loading_kernel import kernels
import sys
sys.path.insert(0, {tests!r})
from peers.cases import m4
tail, traj = m4()
base_loading(tail, traj, [1.0])
elapsed = time.perf_counter() - start
from tailload.native import ahead
print(ahead.loaded(), elapsed)
"""


def _start_up() -> dict:
    """Fresh-process time to import tailload and finish a first call: with numba's kernels
    (an empty cache, then the cache it filled) and with ``tailload compile``'s module, when
    a current one is built (else None)."""
    import tempfile

    code = _START.format(tests=str(ROOT / "tests"))

    def fresh(env: dict) -> tuple[bool, float]:
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True
        )
        loaded, seconds = out.stdout.split()[-2:]
        return loaded == "True", float(seconds)

    with tempfile.TemporaryDirectory() as cache:
        numba_env = dict(os.environ, NUMBA_CACHE_DIR=cache, TAILLOAD_NO_AOT="1")
        runs = [fresh(numba_env)[1] for _ in range(3)]  # first: compiles, fills the cache
    plain_env = {k: v for k, v in os.environ.items() if k != "TAILLOAD_NO_AOT"}
    compiled = [fresh(plain_env) for _ in range(3)]
    return {
        "cold_compile_seconds": runs[0],
        "cached_seconds": min(runs[1:]),
        "compiled_module_seconds": (
            min(t for _, t in compiled) if all(used for used, _ in compiled) else None
        ),
        "note": "fresh process: imports, then one base_loading call; numba's kernels: cold = "
        "empty numba cache (compiles the loop), cached = the cache filled by the cold run; "
        "compiled module = tailload compile's current module (None: none built)",
    }


_RUN = """
import os, sys, time, tomllib
start = time.perf_counter()
from pathlib import Path
from tailload.cases.tail_case import parse_case
from tailload.results.files import write_solution
from tailload.results.solution import InternalStorage, default_arc_lengths, solve
table = tomllib.loads(Path({case!r}).read_text())
table["trajectory"]["samples"] = {samples}
case = parse_case(table)
out = Path({out!r})
mode = {mode!r}
if mode == "csv":
    write_solution(solve(case), out)
else:
    storage = InternalStorage() if mode == "nc" else InternalStorage(time_stride=1)
    write_solution(solve(case, arc_lengths=default_arc_lengths(case), storage=storage), out)
print(time.perf_counter() - start, out.stat().st_size)
"""


def _run_files(quick: bool) -> dict:
    """``tailload run`` of M4 at 50,001 samples to CSV and NetCDF, each in a fresh process.

    The process does what ``tailload run CASE --out X`` does (parse, solve, write) with the
    NetCDF storage given explicitly: the default (internal loads every 8th sample, float64)
    and full float64 at every sample. Also the command itself, as installed.
    """
    import tempfile

    samples = 5_001 if quick else 50_001
    res: dict = {"samples": samples}
    with tempfile.TemporaryDirectory() as tmp:
        for mode, name in (("csv", "m4.csv"), ("nc", "m4.nc"), ("nc-full", "full.nc")):
            code = _RUN.format(
                case=str(ROOT / "examples" / "m4.toml"),
                samples=samples,
                out=str(Path(tmp) / name),
                mode=mode,
            )
            best = None
            for _ in range(1 if quick else 3):
                out = subprocess.run(
                    [sys.executable, "-c", code], check=True, capture_output=True, text=True
                )
                sec, size = out.stdout.split()
                best = float(sec) if best is None else min(best, float(sec))
            res[mode] = {"seconds": best, "bytes": int(size)}
    res["nc_over_csv_time"] = res["nc"]["seconds"] / res["csv"]["seconds"]
    return res


def run(quick: bool = False) -> dict:
    """Time and compare the three methods; return the results as a dict."""
    load0 = os.getloadavg()
    tail, traj = m4()
    n_main = 5_001 if quick else 50_001
    n_ivp = 20 if quick else 100
    n_chain = 200 if quick else 2_000
    links = 100
    repeats = 3 if quick else 5
    t = np.linspace(0.0, traj.duration, n_main)

    # -- tailload --------------------------------------------------------------------
    base_loading(tail, traj, t[:100])  # warm-up
    ours_time = _median_time(lambda: base_loading(tail, traj, t), repeats)
    ours = base_loading(tail, traj, t)
    ref_all = _stack(
        ours.gravity.force, ours.gravity.moment, ours.inertia.force, ours.inertia.moment
    )
    peak_f = float(np.linalg.norm(ours.total.force, axis=1).max())
    peak_m = float(np.linalg.norm(ours.total.moment, axis=1).max())

    # -- the paper's method: per-sample IVP ------------------------------------------------
    idx_ivp = np.linspace(0, n_main - 1, n_ivp).round().astype(int)
    ivp_holder = {}

    def ivp_run():
        ivp_holder["r"] = base_loading_ivp(tail, traj, t[idx_ivp])

    ivp_time = _median_time(ivp_run, max(1, repeats // 2))
    r = ivp_holder["r"]
    ivp_val = _stack(
        r.force_gravity[:, 0], r.moment_gravity[:, 0], r.force_inertia[:, 0], r.moment_inertia[:, 0]
    )
    ivp_dev = _deviation(ivp_val, ref_all[idx_ivp], peak_f, peak_m)

    # -- Pinocchio chain, 100 links per segment ------------------------------------------
    start = time.perf_counter()
    chain = build_chain(tail, links, planar=True)
    chain_build = time.perf_counter() - start
    idx_chain = np.linspace(0, n_main - 1, n_chain).round().astype(int)
    t_chain = t[idx_chain]
    chain_holder = {}

    def chain_run():  # joint trajectories from the curvature state, then RNEA per sample
        chain_holder["r"] = chain_base_loading(chain, *traj.evaluate(t_chain))

    chain_run()  # warm-up
    chain_time = _median_time(chain_run, repeats)
    chain_val = _stack(*chain_holder["r"])
    chain_dev = _deviation(chain_val, ref_all[idx_chain], peak_f, peak_m)
    half = build_chain(tail, links // 2, planar=True)
    half_val = _stack(*chain_base_loading(half, *traj.evaluate(t_chain)))
    rich = (links**2 * chain_val - (links // 2) ** 2 * half_val) / (links**2 - (links // 2) ** 2)
    rich_dev = _deviation(rich, ref_all[idx_chain], peak_f, peak_m)

    # -- memory, fresh processes (the chain's Data would dominate RSS here) -----------------
    n_mem = 100_000 if quick else 1_000_000
    mem_traced = _memory(n_mem, traced=True)
    mem_rss = _memory(n_mem, traced=False)

    numpy_path = _against_numpy(quick)
    moving = _moving_base(quick)
    internal = _internal_scaling(quick)
    start_up = _start_up()
    files = _run_files(quick)

    per = {
        "tailload": ours_time / n_main,
        "ivp": ivp_time / n_ivp,
        "pinocchio": chain_time / n_chain,
    }
    load1 = os.getloadavg()
    return {
        "load_average_end": list(load1),
        "case": "M4 (paper Table 1 tail, two segments 0.25 m / 1.125 kg, r = 0.01 m, spans 2.5 + 2.5 s)",
        "samples": {"tailload": n_main, "ivp": n_ivp, "pinocchio": n_chain},
        "repeats": repeats,
        "clock": "wall (time.perf_counter)"
        if _clock is time.perf_counter
        else "process CPU time (time.process_time)",
        "load_average_start": list(load0),
        "seconds_per_sample": per,
        "speedup": {
            "vs_ivp": per["ivp"] / per["tailload"],
            "vs_pinocchio": per["pinocchio"] / per["tailload"],
        },
        "accuracy_vs_tailload": {
            "ivp": ivp_dev,
            "pinocchio_100": chain_dev,
            "pinocchio_richardson_50_100": rich_dev,
            "note": "max |difference| over samples, components, gravity and inertia parts, "
            "relative to the peak |f| and |m|",
        },
        "peaks": {"force_N": peak_f, "moment_Nm": peak_m},
        "against_numpy_implementation": numpy_path,
        "internal_loading": internal,
        "moving_base": moving,
        "start_up": start_up,
        "run_files": files,
        "pinocchio": {
            "links_per_segment": links,
            "nv": int(chain.model.nv),
            "build_and_data_seconds": chain_build,
            "joints": "RY (planar M4)",
        },
        "ivp": {"method": "DOP853", "rtol": 1e-12, "atol": 1e-14},
        "memory": {
            "samples": n_mem,
            "traced_peak_bytes": mem_traced["traced_peak_bytes"],
            "rss_growth_bytes": mem_rss["rss_growth_bytes"],
            "result_bytes": mem_rss["result_bytes"],
            "seconds": mem_rss["seconds"],
            "note": "peak traced allocation (tracemalloc) and peak RSS growth "
            "(VmHWM - VmRSS, untraced run) of one base_loading call",
        },
        "environment": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "pinocchio": pin.__version__,
            "tailload": tailload.__version__,
            "machine": platform.machine(),
            "processor": platform.processor() or platform.machine(),
            "cpu": cpu_model(),
            "cpus": os.cpu_count(),
            "gauge_seconds_end": gauge(),
        },
    }


def table(res: dict) -> str:
    """The results as a markdown table."""
    per = res["seconds_per_sample"]
    acc = res["accuracy_vs_tailload"]
    n = res["samples"]
    rows = [
        "| method | samples timed | time per sample | tailload is faster by | max deviation from tailload |",
        "|---|---:|---:|---:|---:|",
        f"| tailload `base_loading` (with split) | {n['tailload']:,} | {per['tailload'] * 1e6:.2f} us | 1x | - |",
        f"| paper's method: per-sample IVP (DOP853, rtol 1e-12) | {n['ivp']:,} | "
        f"{per['ivp'] * 1e3:.2f} ms | {res['speedup']['vs_ivp']:,.0f}x | {acc['ivp']:.1e} |",
        f"| Pinocchio chain, {res['pinocchio']['links_per_segment']} links/segment (RNEA x2) | "
        f"{n['pinocchio']:,} | {per['pinocchio'] * 1e6:.1f} us | "
        f"{res['speedup']['vs_pinocchio']:.1f}x | {acc['pinocchio_100']:.1e} "
        f"(Richardson 50/100: {acc['pinocchio_richardson_50_100']:.1e}) |",
    ]
    rows += ["", "Against the previous, pure-numpy implementation (same process):", ""]
    rows += [
        "| case | numpy per sample | tailload per sample | faster by | one-sample call: numpy | tailload | deviation |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for label, r in res["against_numpy_implementation"].items():
        rows.append(
            f"| {label} | {r['us_per_sample']['numpy']:.2f} us | {r['us_per_sample']['tailload']:.2f} us | "
            f"{r['speedup_per_sample']:.1f}x | {r['us_per_call_one_sample']['numpy']:.0f} us | "
            f"{r['us_per_call_one_sample']['tailload']:.1f} us | {r['deviation_vs_numpy']:.1e} |"
        )
    il = res["internal_loading"]
    rows += [
        "",
        f"Internal loads, M4, {il['samples']:,} samples (numpy: {il['samples_numpy']:,}):",
        "",
    ]
    rows += [
        "| sections S | time per sample | x base loading | numpy per sample | faster by | deviation |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for S, r in il["sections"].items():
        rows.append(
            f"| {S} | {r['us_per_sample']:.1f} us | {r['times_base_loading']:.1f}x | "
            f"{r['numpy_us_per_sample']:.0f} us | {r['speedup_vs_numpy']:.1f}x | "
            f"{r['deviation_vs_numpy']:.1e} |"
        )
    rows += ["", "Moving base (`base_motion`) against the fixed base, same process:", ""]
    rows += [
        "| case | fixed base | constant base motion | x fixed | time-varying (functions of t) | x fixed |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for label, r in res["moving_base"].items():
        us, ratio = r["us_per_sample"], r["ratio_to_fixed"]
        rows.append(
            f"| {label} | {us['fixed']:.2f} us | {us['constant']:.2f} us | "
            f"{ratio['constant']:.2f}x | {us['varying']:.2f} us | {ratio['varying']:.2f}x |"
        )
    su = res["start_up"]
    rows.append("")
    compiled = su.get("compiled_module_seconds")
    rows.append(
        f"Start-up (fresh process, imports and a first call): {su['cold_compile_seconds']:.1f} s "
        f"with an empty numba cache (compiles the loop), {su['cached_seconds']:.2f} s cached"
        + (
            f", {compiled:.2f} s with `tailload compile`'s module."
            if compiled is not None
            else " (no compiled module built)."
        )
    )
    rf = res["run_files"]
    rows.append(
        f"`tailload run` of M4, {rf['samples']:,} samples, fresh process: CSV "
        f"{rf['csv']['seconds']:.2f} s ({rf['csv']['bytes'] / 1e6:.0f} MB); NetCDF, default "
        f"storage {rf['nc']['seconds']:.2f} s ({rf['nc']['bytes'] / 1e6:.0f} MB, "
        f"{rf['nc_over_csv_time']:.1f}x CSV); full float64 internal loads "
        f"{rf['nc-full']['seconds']:.2f} s ({rf['nc-full']['bytes'] / 1e6:.0f} MB)."
    )
    mem = res["memory"]
    rows.append("")
    rows.append(
        f"Memory, `base_loading` on {mem['samples']:,} samples: peak traced allocation "
        f"{mem['traced_peak_bytes'] / 2**20:.0f} MiB (of which the result arrays "
        f"{mem['result_bytes'] / 2**20:.0f} MiB), peak RSS growth "
        f"{mem['rss_growth_bytes'] / 2**20:.0f} MiB; {mem['seconds']:.1f} s."
    )
    return "\n".join(rows)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sample counts (smoke run)")
    parser.add_argument("--wall", action="store_true", help="wall-clock instead of CPU time")
    args = parser.parse_args()
    global _clock
    if args.wall:
        _clock = time.perf_counter
    bytecode(ROOT / "src")  # the fresh processes' imports, as after a first run
    res = run(quick=args.quick)
    print(table(res))
    if not args.quick:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        tmp = RESULTS.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(res, indent=2) + "\n")
        tmp.replace(RESULTS)
        print(f"\nwritten {RESULTS.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Speed of the base loading against the paper's method and a Pinocchio chain.

Run ``python benchmarks/bench_base_loading.py`` (``--quick`` for a smoke run). It
prints a markdown table and writes ``benchmarks/results/base_loading.json``.

Mode M4 of the paper (Table 1 tail: two segments of 0.25 m, 1.125 kg, r = 0.01 m;
beta1 0 -> pi/(2 L1) -> 0, beta2 0 -> -pi/(4 L2) -> 0 over spans 2.5 s + 2.5 s),
all in one process:

- tailload ``base_loading`` (gravity/inertia split included) at 50,001 samples;
- the paper's method, ``tests/peers/ivp.py`` (per sample: kinematics from the
  base and Eq. 2 from the tip with scipy DOP853, rtol 1e-12), on a subset;
- the Pinocchio chain of ``tests/peers/pinocchio_chain.py``, 100 links per segment
  (M4 is planar: one RY joint per link, nv = 200), two RNEA calls per sample
  (gravity, total), joint trajectories included, on 2,000 samples.

Times are medians of repeats (wall clock, ``time.perf_counter``). Accuracy is the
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
from peers.cases import m4  # noqa: E402
from peers.ivp import base_loading_ivp  # noqa: E402
from peers.pinocchio_chain import build_chain, chain_base_loading  # noqa: E402
from tailload import base_loading  # noqa: E402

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


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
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


def run(quick: bool = False) -> dict:
    """Time and compare the three methods; return the results as a dict."""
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

    per = {
        "tailload": ours_time / n_main,
        "ivp": ivp_time / n_ivp,
        "pinocchio": chain_time / n_chain,
    }
    return {
        "case": "M4 (paper Table 1 tail, two segments 0.25 m / 1.125 kg, r = 0.01 m, spans 2.5 + 2.5 s)",
        "samples": {"tailload": n_main, "ivp": n_ivp, "pinocchio": n_chain},
        "repeats": repeats,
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
            "cpus": os.cpu_count(),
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
    args = parser.parse_args()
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

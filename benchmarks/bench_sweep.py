"""Benchmark of design-space sweeps: 10,000 two-segment designs x 501 samples, metrics only.

Run from the repository root, on a quiet machine (check ``uptime``: other jobs on the
cores stretch every wall time)::

    python benchmarks/bench_sweep.py            # everything (about 4 minutes on 2 cores)
    python benchmarks/bench_sweep.py --quick    # smaller sizes, no full serial run

Reports cases per second for: the engine alone (one case; against the general path it
replaced, ``case_metrics_reference``, interleaved in this process, with the largest difference
of their results), a worker's task per case (cases built once by the validation against cases
built in the task, and the task on the general path, in this process), serial execution,
local process batches (all cores), and a 2-worker Dask LocalCluster; scaling with the number
of cases and of time samples; the time to generate and validate the design; and the whole
``tailload sweep`` command (fresh processes: start-up, validation, workers, output file),
local and on the Dask cluster, interleaved with the same command of the implementation
before the sweep kernel (``--baseline``, default :data:`BASELINE`, extracted with
``git archive``). A full run writes everything to
``benchmarks/results/sweep.json`` (``--quick`` writes only with ``--json PATH``).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import tempfile
import time
import tomllib
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from scipy.integrate import simpson

from machine import baseline_tree, bytecode, cpu_model, gauge
from tailload.cases.tail_case import parse_case
from tailload.model.kinematics import compute_kinematics
from tailload.model.loading_reference import internal_loading_reference
from tailload.sweeps import execution
from tailload.sweeps.design import generate_design, parse_sweep, validate_design
from tailload.sweeps.execution import (
    ChunkTask,
    default_chunk,
    default_workers,
    run_chunk,
    run_design,
    validate_cases,
)
from tailload.sweeps.metrics import (
    STATISTICS,
    case_metrics,
    case_metrics_reference,
    series_statistics,
)

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "sweep.json"

#: The implementation the whole command is compared with: before the sweep kernel (the loads at
#: the joints on the general path: the numpy layout and the scalar loop then; scipy.stats imported
#: for the Latin hypercube).
BASELINE = "7f26c1b"

SWEEP = """
name = "bench"
base = "{base}"
[design]
method = "lhs"
size = {size}
seed = 1
[parameters]
"tail.segments.0.length" = {{ distribution = "uniform", low = 0.15, high = 0.35 }}
"tail.segments.0.mass" = {{ distribution = "uniform", low = 0.7, high = 1.6 }}
"tail.segments.1.mass" = {{ distribution = "uniform", low = 0.3, high = 1.2 }}
"trajectory.durations" = {{ distribution = "uniform", low = 0.5, high = 3.0 }}
{bend}
[derived]
"tail.segments.1.length" = "0.5 - tail.segments.0.length"
"trajectory.samples" = "{samples}"
{bend_derived}
"""

#: The paper's range: each segment bends by at most pi/2 (modes S1, M1..M4), one angle per segment.
PAPER_BEND = (
    'theta0 = { distribution = "uniform", low = -1.5707963267948966, high = 1.5707963267948966 }\n'
    'theta1 = { distribution = "uniform", low = -1.5707963267948966, high = 1.5707963267948966 }',
    '"trajectory.segments.0.beta.1" = "theta0 / tail.segments.0.length"\n'
    '"trajectory.segments.1.beta.1" = "theta1 / tail.segments.1.length"',
)
#: Strong bends: |beta| up to 8 1/m (up to 2.8 rad per segment: more quadrature pieces).
STRONG_BEND = (
    '"trajectory.segments.0.beta.1" = { distribution = "uniform", low = -8.0, high = 8.0 }\n'
    '"trajectory.segments.1.beta.1" = { distribution = "uniform", low = -8.0, high = 8.0 }',
    "",
)
BEND = PAPER_BEND


def design_of(size: int, samples: int = 501):
    bend, bend_derived = BEND
    text = SWEEP.format(
        base=(ROOT / "examples" / "m4.toml").as_posix(),
        size=size,
        samples=samples,
        bend=bend,
        bend_derived=bend_derived,
    )
    return generate_design(parse_sweep(tomllib.loads(text)))


def case_metrics_numpy(case) -> np.ndarray:
    """The metrics as the previous implementation computed them (numpy loading, separate passes)."""
    tail, traj = case.tail, case.trajectory
    t = case.times()
    joints = np.asarray(tail.joints[:-1], dtype=float)
    il = internal_loading_reference(tail, traj, t, joints)
    parts = (il.total, il.gravity, il.inertia)
    base = np.concatenate([a for w in parts for a in (w.force[:, 0], w.moment[:, 0])], axis=1)
    stats = series_statistics(t, base)
    out = [np.stack([stats[k] for k in STATISTICS], axis=1).ravel()]
    f_mag = np.linalg.norm(il.total.force, axis=-1)
    m_mag = np.linalg.norm(il.total.moment, axis=-1)
    jf, jm = f_mag.argmax(axis=0), m_mag.argmax(axis=0)
    idx = np.arange(joints.shape[0])
    out.append(np.stack([joints, f_mag[jf, idx], t[jf], m_mag[jm, idx], t[jm]], axis=1).ravel())
    kin = compute_kinematics(tail, traj, t, [tail.length])
    out.append(np.array([simpson(np.linalg.norm(kin.velocity[:, 0], axis=-1), x=t)]))
    return np.concatenate(out)


def cpu_timed(fn) -> float:
    """CPU time of ``fn()`` in this process [s]."""
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return time.perf_counter() - t0, out


def run(design, record: dict | None = None, **kwargs):
    """Wall time [s], the dataset, and a description with worker CPU per case.

    ``record`` (a dict) is filled with the figures of the run for the JSON results.
    """
    stats: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        t, ds = timed(run_design, design, parts_dir=Path(tmp) / "parts", stats=stats, **kwargs)
    n = design.n_cases
    load = os.getloadavg()[0]
    info = (
        f"worker CPU {stats['cpu_seconds'] / n * 1e3:.2f} ms/case, {stats['chunks']} chunks of "
        f"<= {stats['chunk']}, assembly {stats['assemble_seconds']:.2f} s, "
        f"load avg {load:.1f}"
    )
    if record is not None:
        record.update(
            cases=n,
            wall_seconds=t,
            cases_per_second=n / t,
            wall_ms_per_case=t / n * 1e3,
            worker_cpu_ms_per_case=stats["cpu_seconds"] / n * 1e3,
            chunks=stats["chunks"],
            chunk=stats["chunk"],
            assemble_seconds=stats["assemble_seconds"],
            load_average_after=load,
        )
    return t, ds, info


def command_line(
    size: int, workers: int, src: Path | None = None, scheduler: str | None = None
) -> dict:
    """The whole ``tailload sweep`` command on ``size`` cases: wall and CPU time of every process.

    A fresh interpreter: imports, design generation and validation, the workers, the parts
    and the output file are all counted (on a Dask ``scheduler``, the CPU of its workers is
    not). ``src``: the source tree to run (default this one); its NetCDF output is returned
    under ``"dataset"`` (loaded) for the comparison of the results.
    """
    import resource
    import subprocess
    import sys

    import xarray as xr

    bend, bend_derived = BEND
    text = SWEEP.format(
        base=(ROOT / "examples" / "m4.toml").as_posix(),
        size=size,
        samples=501,
        bend=bend,
        bend_derived=bend_derived,
    )
    with tempfile.TemporaryDirectory() as tmp:
        sweep = Path(tmp) / "bench.toml"
        sweep.write_text(text)
        command = [
            sys.executable,
            "-c",
            "import sys; from tailload.cli import main_cli; sys.exit(main_cli())",
        ]
        command += ["sweep", str(sweep)]
        command += ["--out", str(Path(tmp) / "bench.nc")]
        command += ["--workers", str(workers)] if scheduler is None else ["--scheduler", scheduler]
        env = dict(os.environ, PYTHONPATH=str(src or ROOT / "src"), MPLBACKEND="Agg")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, env=env, timeout=1800)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        with xr.open_dataset(Path(tmp) / "bench.nc") as ds:
            dataset = ds.load()
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    where = f"--workers {workers}" if scheduler is None else "--scheduler ADDRESS"
    return {
        "dataset": dataset,
        "command": f"tailload sweep bench.toml --out bench.nc {where}",
        "workers": workers,
        "cases": size,
        "wall_seconds": wall,
        "cases_per_second": size / wall,
        "cpu_seconds": cpu,
        "cpu_ms_per_case": cpu / size * 1e3,
        "load_average_after": os.getloadavg()[0],
    }


#: A 2-worker Dask LocalCluster in a process of its own, for one source tree (the workers
#: must run the code of the command that submits to them): prints the scheduler address,
#: runs until its standard input closes.
CLUSTER = r"""
import sys
from distributed import LocalCluster
with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
    print(cl.scheduler_address, flush=True)
    sys.stdin.read()
"""


@contextlib.contextmanager
def tree_cluster(src: Path) -> Iterator[str]:
    """The address of a 2-worker LocalCluster whose processes run the tree ``src``."""
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=str(src), MPLBACKEND="Agg")
    proc = subprocess.Popen(
        [sys.executable, "-c", CLUSTER],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env=env,
    )
    try:
        assert proc.stdout is not None and proc.stdin is not None
        yield proc.stdout.readline().strip()
    finally:
        if proc.stdin is not None:
            proc.stdin.close()
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def compare_commands(res: dict, n: int, workers: int, baseline: str, dask: bool) -> None:
    """The whole command, this tree against ``baseline``, interleaved, best of 2; local
    processes and (with ``dask``) a 2-worker LocalCluster per tree; the outputs compared."""
    with tempfile.TemporaryDirectory() as name, contextlib.ExitStack() as stack:
        trees = {"baseline": baseline_tree(baseline, Path(name)), "current": ROOT / "src"}
        modes: dict[str, dict[str, str | None]] = {"command": dict.fromkeys(trees)}
        if dask:
            modes["command_dask"] = {
                label: stack.enter_context(tree_cluster(src)) for label, src in trees.items()
            }
        for mode, schedulers in modes.items():
            best: dict[str, dict] = {}
            for _ in range(2):
                for label, src in trees.items():
                    rec = command_line(n, workers, src, schedulers[label])
                    if label not in best or rec["wall_seconds"] < best[label]["wall_seconds"]:
                        best[label] = rec
            old, new = best["baseline"].pop("dataset"), best["current"].pop("dataset")
            worst = 0.0
            for v in new.data_vars:
                a, b = old[v].values, new[v].values
                assert np.array_equal(np.isnan(a), np.isnan(b)), v
                finite = np.isfinite(a)
                if finite.any():
                    scale = float(np.max(np.abs(a[finite]))) or 1.0
                    worst = max(worst, float(np.max(np.abs(a[finite] - b[finite]))) / scale)
            rec = dict(best["current"])
            rec.update(
                baseline_commit=baseline,
                baseline_wall_seconds=best["baseline"]["wall_seconds"],
                baseline_cpu_seconds=best["baseline"]["cpu_seconds"],
                speedup_wall=best["baseline"]["wall_seconds"] / rec["wall_seconds"],
                speedup_cpu=best["baseline"]["cpu_seconds"] / rec["cpu_seconds"],
                max_relative_difference_vs_baseline=worst,
                clock="wall and every local process's CPU, best of 2, interleaved",
            )
            res[mode] = rec
            where = "Dask LocalCluster (2 workers)" if mode == "command_dask" else "local"
            print(
                f"tailload sweep, {n} cases, {where}, start-up included: "
                f"{rec['wall_seconds']:.1f} s ({rec['cases_per_second']:.0f} cases/s), local "
                f"CPU {rec['cpu_ms_per_case']:.2f} ms/case; before ({baseline}): "
                f"{rec['baseline_wall_seconds']:.1f} s, CPU {rec['baseline_cpu_seconds']:.1f} s "
                f"(faster by {rec['speedup_wall']:.2f}x wall, {rec['speedup_cpu']:.2f}x CPU); "
                f"results differ by {worst:.1e} (relative to each variable's largest value)"
            )


def write_results(res: dict, path: Path) -> None:
    """Write the results as JSON, atomically (a temporary file renamed into place)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(res, indent=2) + "\n")
    tmp.replace(path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10_000)
    parser.add_argument(
        "--quick", action="store_true", help="smaller sizes, skip the full serial run"
    )
    parser.add_argument("--no-dask", action="store_true")
    parser.add_argument(
        "--baseline", default=BASELINE, help=f"commit to compare the command with ({BASELINE})"
    )
    parser.add_argument(
        "--strong", action="store_true", help="bends up to 8 1/m instead of pi/2 per segment"
    )
    parser.add_argument(
        "--json",
        type=Path,
        help=f"results file (default: {RESULTS.relative_to(ROOT)} for a full run, none with --quick)",
    )
    args = parser.parse_args()
    global BEND
    BEND = STRONG_BEND if args.strong else PAPER_BEND
    bend = "strong bends, |beta| <= 8 1/m" if args.strong else "paper range, |beta L_i| <= pi/2"
    print(f"design: {bend}")
    n = args.cases
    workers = default_workers()
    load0 = os.getloadavg()
    gauge0 = gauge()
    bytecode(ROOT / "src")  # also the worker processes' imports
    print(
        f"machine: {os.cpu_count()} cores, {workers} usable; load average {load0[0]:.2f}; "
        f"speed gauge {gauge0:.3f} s (a 3,000,000-iteration Python loop)"
    )
    res: dict = {
        "benchmark": "benchmarks/bench_sweep.py",
        "design": (
            "Latin hypercube of two-segment designs (examples/m4.toml base): L1 0.15..0.35 m, "
            "L2 = 0.5 - L1, m1 0.7..1.6 kg, m2 0.3..1.2 kg, spans 0.5..3 s, " + bend
        ),
        "samples": 501,
        "metrics": "all (base wrench statistics, joint peaks, tip path)",
        "quick": bool(args.quick),
        "machine": {
            "cores": os.cpu_count(),
            "usable": workers,
            "cpu": cpu_model(),
            "python": platform.python_version(),
            "load_average_start": list(load0),
            "gauge_seconds_start": gauge0,
        },
    }

    # engine alone, 3 x 50 representative cases, in this process (CPU time: single-threaded);
    # every timed call gets a case it has not seen (no reuse of the engine's per-tail layout);
    # the engine against the general path it replaced (case_metrics_reference: the numpy
    # layout, then the same loading loop since the base loading took the vectorised loop;
    # the scalar loop before), interleaved, and the numpy implementation before both
    d1 = design_of(50 * 10)
    rounds = [[parse_case(d1.table(i)) for i in range(50 * k, 50 * (k + 1))] for k in range(10)]
    cases = rounds[0]
    case_metrics(cases[0])
    case_metrics_reference(cases[0])
    case_metrics_numpy(cases[0])
    new, general, old, parse = [], [], [], []
    for k in range(3):
        fresh_new, fresh_general, fresh_old = rounds[1 + 3 * k : 4 + 3 * k]
        new.append(cpu_timed(lambda f=fresh_new: [case_metrics(c) for c in f]) / 50)
        general.append(
            cpu_timed(lambda f=fresh_general: [case_metrics_reference(c) for c in f]) / 50
        )
        old.append(cpu_timed(lambda f=fresh_old: [case_metrics_numpy(c) for c in f]) / 50)
        parse.append(cpu_timed(lambda: [parse_case(d1.table(i)) for i in range(50)]) / 50)
    per, per_general, per_old, per_parse = min(new), min(general), min(old), min(parse)
    all_cases = [c for r in rounds for c in r]
    values = np.stack([case_metrics(c).values for c in all_cases])
    values_general = np.stack([case_metrics_reference(c).values for c in all_cases])
    ref = np.stack([case_metrics_numpy(c) for c in cases])
    finite = np.isfinite(values_general)
    assert np.array_equal(finite, np.isfinite(values))
    scale = np.where(finite, np.abs(values_general), 0.0).max(axis=0)
    diff = np.where(finite, np.abs(values - values_general), 0.0).max(axis=0)
    worst_general = float(np.max(diff / np.where(scale > 0, scale, 1.0)))
    same_general = int(np.sum(np.all((values == values_general) | ~finite, axis=1)))
    print(
        f"case_metrics alone (501 samples, all metrics): {per * 1e3:.3f} ms/case "
        f"-> {1 / per:.0f} cases/s per core; the general path (case_metrics_reference) "
        f"{per_general * 1e3:.3f} ms/case ({per_general / per:.2f}x slower; results "
        f"differ by {worst_general:.1e} of each metric's scale, {same_general} of "
        f"{len(all_cases)} cases bit for bit); previous numpy implementation "
        f"{per_old * 1e3:.2f} ms/case ({per_old / per:.1f}x slower); parse_case "
        f"{per_parse * 1e3:.3f} ms/case; engine + parse {1 / (per + per_parse):.0f} cases/s per core"
    )
    res["engine_ms_per_case"] = per * 1e3
    res["engine_general_path_ms_per_case"] = per_general * 1e3
    res["engine_speedup_vs_general_path"] = per_general / per
    res["engine_max_relative_difference_vs_general_path"] = worst_general
    res["engine_cases_identical_to_general_path"] = [same_general, len(all_cases)]
    res["engine_previous_ms_per_case"] = per_old * 1e3
    res["engine_speedup_vs_previous"] = per_old / per
    res["parse_case_ms_per_case"] = per_parse * 1e3
    res["engine_plus_parse_cases_per_second_per_core"] = 1 / (per + per_parse)
    res["engine_clock"] = (
        "process CPU time, best of 3 x 50 cases, each case timed once, the paths interleaved"
    )
    res["nan_pattern_identical_to_previous"] = bool(
        np.array_equal(np.isnan(values[: len(cases)]), np.isnan(ref))
    )

    # a worker's task, per case (CPU time, this process): the cases built once by the
    # validation (pickled, as the command passes them) against cases built in the task, and
    # the task on the general path (case_metrics_reference in its place), interleaved
    per_task = 400
    d2 = design_of(per_task * 10)
    built2 = validate_cases(d2, 1, chunk=per_task, keep=True)

    def task(k: int, keep: bool) -> ChunkTask:
        a, b = per_task * k, per_task * (k + 1)
        return ChunkTask(
            base=d2.sweep.base,
            names=d2.names,
            values=d2.values[a:b],
            start=a,
            cases=built2[(a, b)] if keep else None,
        )

    def general_task(k: int) -> float:
        saved = execution.prepared_metrics

        def general(prepared, *, series=False):
            return case_metrics_reference(prepared.case, series=series, options=prepared.options)

        execution.prepared_metrics = general
        try:
            return run_chunk(task(k, True))["cpu_seconds"]
        finally:
            execution.prepared_metrics = saved

    run_chunk(task(0, True))
    run_chunk(task(0, False))
    general_task(0)
    kept, rebuilt, kept_general = [], [], []
    for k in range(3):
        kept.append(run_chunk(task(1 + 3 * k, True))["cpu_seconds"] / per_task)
        rebuilt.append(run_chunk(task(2 + 3 * k, False))["cpu_seconds"] / per_task)
        kept_general.append(general_task(3 + 3 * k) / per_task)
    t_kept, t_rebuilt, t_general = min(kept), min(rebuilt), min(kept_general)
    print(
        f"worker task per case: cases built by the validation {t_kept * 1e3:.3f} ms "
        f"({1 / t_kept:.0f} cases/s per core), built in the task {t_rebuilt * 1e3:.3f} ms "
        f"({t_rebuilt / t_kept:.2f}x); on the general path {t_general * 1e3:.3f} ms "
        f"({t_general / t_kept:.2f}x)"
    )
    res["task_ms_per_case_built_once"] = t_kept * 1e3
    res["task_ms_per_case_built_in_task"] = t_rebuilt * 1e3
    res["task_general_path_ms_per_case_built_once"] = t_general * 1e3
    res["task_speedup_vs_general_path"] = t_general / t_kept
    res["task_cases_per_second_per_core"] = 1 / t_kept
    res["task_clock"] = "run_chunk's process CPU time, best of 3 x 400 fresh cases, interleaved"

    t_gen, design = timed(design_of, n)
    t_val, _ = timed(validate_design, design)
    t_par, _ = timed(validate_cases, design, workers)
    size = default_chunk(n, workers)
    t_keep, built = timed(validate_cases, design, workers, chunk=size, keep=True)
    print(
        f"generate {n} designs: {t_gen:.2f} s; validate every case (parse_case): {t_val:.2f} s "
        f"serial, {t_par:.2f} s on {workers} worker processes, {t_keep:.2f} s keeping the "
        f"built cases ({sum(len(b) for b in built.values()) / n:.0f} bytes per case)"
    )
    res["generate_seconds"], res["validate_seconds"] = t_gen, t_val
    res["validate_parallel_seconds"], res["validate_workers"] = t_par, workers
    res["validate_keep_seconds"] = t_keep

    serial_n = 500 if args.quick else 2000
    res["serial"] = {"workers": 1}
    t_ser, ref, info = run(design_of(serial_n), res["serial"], workers=1)
    rate_ser = serial_n / t_ser
    print(f"serial, {serial_n} cases: {t_ser:.1f} s  ({rate_ser:.1f} cases/s); {info}")

    res["local"] = {"workers": workers, "built_once": True}
    t_loc, ds, info = run(design, res["local"], workers=workers, built=built)
    rate_loc = n / t_loc
    res["local"]["speedup_vs_serial"] = rate_loc / rate_ser
    print(
        f"local processes x{workers}, {n} cases: {t_loc:.1f} s  ({rate_loc:.1f} cases/s); "
        f"speed-up vs serial {rate_loc / rate_ser:.2f}; {info}"
    )
    assert int(np.isnan(ds["my_peak"].values).sum()) == 0

    if not args.no_dask:
        from distributed import LocalCluster

        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cl:
            res["dask"] = {
                "workers": 2,
                "cluster": "LocalCluster(n_workers=2, threads_per_worker=1)",
                "built_once": True,
            }
            t_dask, ds_dask, info = run(
                design, res["dask"], scheduler=cl.scheduler_address, built=built
            )
        rate_dask = n / t_dask
        same = all(
            np.array_equal(ds[v].values, ds_dask[v].values, equal_nan=True) for v in ds.data_vars
        )
        res["dask"].update(speedup_vs_serial=rate_dask / rate_ser, identical_to_local=same)
        print(
            f"Dask LocalCluster 2 workers, {n} cases: {t_dask:.1f} s  ({rate_dask:.1f} cases/s); "
            f"speed-up vs serial {rate_dask / rate_ser:.2f}; identical to local: {same}; {info}"
        )

    compare_commands(res, n, workers, args.baseline, dask=not args.no_dask)

    print("scaling with cases (local processes):")
    sizes = (500, 1000, 2000) if args.quick else (1000, 2000, 4000, 8000)
    res["scaling_cases"] = []
    for size in sizes:
        rec: dict = {"workers": workers}
        t, _, info = run(design_of(size), rec, workers=workers)
        res["scaling_cases"].append(rec)
        print(f"  {size:6d} cases: {t:6.1f} s  {t / size * 1e3:6.2f} ms/case; {info}")
    print("scaling with samples (local processes, 1000 cases):")
    res["scaling_samples"] = []
    for samples in (101, 251, 501, 1001):
        rec = {"workers": workers, "samples": samples}
        t, _, info = run(design_of(1000, samples), rec, workers=workers)
        rec["wall_us_per_sample"] = t / 1000 / samples * 1e6
        res["scaling_samples"].append(rec)
        print(
            f"  {samples:5d} samples: {t:6.1f} s  {t / 1000 / samples * 1e6:6.2f} us/sample; {info}"
        )
    res["machine"]["load_average_end"] = list(os.getloadavg())
    res["machine"]["gauge_seconds_end"] = gauge()
    target = args.json if args.json is not None else (None if args.quick else RESULTS)
    if target is not None:
        write_results(res, target)
        print(f"written {target}")


if __name__ == "__main__":
    main()

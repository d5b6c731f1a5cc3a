"""Real-time factor of the forward Cosserat model (``tailload.actuated.rod``).

The paper's two-segment tail (Table 1: L = 0.5 m, 2.25 kg, r = 0.01 m), actuated:
a spring-steel core of 2 mm radius (E = 200 GPa), three rods on segment 1 and three
cables on segment 2 at 8 mm, driven by the required actuation of a mode of Table 2
(2.5 s out, 2.5 s back), 51 nodes, time step 5 ms, alpha = -0.2 (the defaults of
``tailload simulate``). Real-time factor = simulated seconds per wall second.

Run: ``python benchmarks/bench_forward.py`` (add ``--quick`` for M1 only,
``--profile`` for a cProfile summary, ``--pyelastica`` for the side-by-side timing).
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import subprocess
import sys
import time

import numpy as np

from tailload.cases.actuated_case import SimulationSettings
from tailload.paper.closed_loop import paper_actuated_case
from tailload.results.closed_loop import close_loop


def run(mode: str, **settings: object) -> dict[str, float]:
    actuated = paper_actuated_case(mode, settings=SimulationSettings(**settings))
    start = time.perf_counter()
    result = close_loop(actuated)
    wall = time.perf_counter() - start
    fw = result.forward
    simulated = float(fw.time[-1])
    calls = float(fw.iterations[1:].mean())
    summary = result.summary()
    return {
        "wall": wall,
        "rtf": simulated / wall,
        "calls": calls,
        "us_per_call": 1e6 * wall / (calls * (fw.time.size - 1)),
        "tip_rms_mm": 1e3 * summary["tip_rms"],
        "moment_rms": summary["moment_rms"],
    }


def table(rows: list[tuple[str, dict[str, float]]]) -> None:
    print(
        "| case | wall [s] | real-time factor | shots/step | us/shot | tip RMS [mm] | m RMS [N m] |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, r in rows:
        print(
            f"| {name} | {r['wall']:.2f} | {r['rtf']:.2f} | {r['calls']:.1f} | "
            f"{r['us_per_call']:.0f} | {r['tip_rms_mm']:.2f} | {r['moment_rms']:.3f} |"
        )


def pure_python_shot_time() -> float:
    """Seconds per shot without numba (a subprocess with TAILLOAD_NO_NUMBA=1)."""
    code = (
        "import time\n"
        "from tailload.results.closed_loop import paper_actuated_case\n"
        "from tailload.actuated.rod import RodModel\n"
        "a = paper_actuated_case('M1')\n"
        "rod = RodModel(tail=a.case.tail, material=a.material, actuation=a.actuation, nodes=51)\n"
        "import numpy as np\n"
        "ws = rod._workspace(); he = np.zeros((5, ws['e'].shape[1], 3)); hn = np.zeros((3, rod.s.size, 3))\n"
        "x = np.zeros(6); x[0] = -22.0725; x[4] = -5.5\n"
        "tau = np.array([10.0, 5.0, 5.0, 100.0, 0.0, 100.0])\n"
        "t0 = time.perf_counter()\n"
        "for _ in range(20): rod._shoot(x, tau, 300.0, he, hn, ws)\n"
        "print((time.perf_counter() - t0) / 20)\n"
    )
    env = dict(os.environ, TAILLOAD_NO_NUMBA="1")
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    return float(out.stdout.strip())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--pyelastica", action="store_true")
    args = parser.parse_args()

    start = time.perf_counter()
    run("M1", time_step=0.05)  # compile (numba caches to disk; first use ~10 s)
    print(f"warm-up (compile or load the numba cache): {time.perf_counter() - start:.1f} s\n")

    rows = [("M1, position control", run("M1"))]
    if not args.quick:
        rows.append(("M1, force control", run("M1", control="force")))
        for mode in ("M2", "M3", "M4"):
            rows.append((f"{mode}, position control", run(mode)))
        for nodes in (26, 101):
            rows.append((f"M1, {nodes} nodes", run("M1", nodes=nodes)))
        for dt in (0.0025, 0.01):
            rows.append((f"M1, dt = {dt * 1e3:g} ms", run("M1", time_step=dt)))
        rows.append(("M1, alpha = 0 (BDF2)", run("M1", alpha=0.0)))
    table(rows)

    shot = pure_python_shot_time()
    print(
        f"\npure Python (TAILLOAD_NO_NUMBA=1): {1e3 * shot:.1f} ms per shot "
        f"(vs {rows[0][1]['us_per_call']:.0f} us compiled)"
    )

    if args.profile:
        prof = cProfile.Profile()
        prof.enable()
        run("M1")
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(8)

    if args.pyelastica:
        sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
        import test_pyelastica as peer  # the same case as the side-by-side test

        pe = peer.run_pyelastica(50)
        from tailload import Segment, Tail
        from tailload.actuated.rod import RodModel

        tail = Tail(segments=(Segment(length=0.5, mass=2.25),), radius=0.0025)
        straight = Tail(segments=tail.segments, radius=0.0025, gravity=0.0)
        rod = RodModel(tail=tail, material=peer.MAT, nodes=51)
        initial = RodModel(tail=straight, material=peer.MAT, nodes=51).statics()
        t0 = time.perf_counter()
        rod.simulate(duration=peer.DURATION, time_step=0.002, alpha=-0.3, initial=initial)
        ours = time.perf_counter() - t0
        print(
            f"\ngravity-step cantilever, {peer.DURATION} s: tailload (51 nodes, dt 2 ms) {ours:.2f} s "
            f"(real-time factor {peer.DURATION / ours:.2f}); PyElastica (50 elements, dt 2 us) "
            f"{pe['wall']:.2f} s (real-time factor {peer.DURATION / pe['wall']:.3f})"
        )
    np.set_printoptions()


if __name__ == "__main__":
    main()

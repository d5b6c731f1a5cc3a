"""Store the forward model's outputs of the paper's cases (run once, from a chosen commit).

Usage: ``python tests/data/make_forward_snapshot.py OUT.npz`` with ``PYTHONPATH`` set to the
``src`` of the commit to record. Stored per case: ``<case>_time``, ``<case>_base_force``,
``<case>_base_moment``, ``<case>_tip`` (tip path), ``<case>_actuator_force`` (time first),
and ``note`` (which commit, how).
"""

import subprocess
import sys
from pathlib import Path

import numpy as np

from tailload.cases.actuated_case import load_actuated_case
from tailload.paper.closed_loop import paper_actuated_case
from tailload.results.closed_loop import close_loop

ROOT = Path(__file__).resolve().parents[2]
CASES = {
    "example_m1": lambda: load_actuated_case(ROOT / "examples" / "actuated_m1.toml"),
    "paper_m1": lambda: paper_actuated_case("M1"),
    "paper_m4": lambda: paper_actuated_case("M4"),
}


def main(out: str) -> None:
    import tailload

    commit = subprocess.run(
        ["git", "-C", str(Path(tailload.__file__).parent), "rev-parse", "HEAD"],
        capture_output=True,
        text=True,
    ).stdout.strip()
    data: dict[str, np.ndarray] = {}
    for name, make in CASES.items():
        fw = close_loop(make()).forward
        data[f"{name}_time"] = fw.time
        data[f"{name}_base_force"] = fw.base_force
        data[f"{name}_base_moment"] = fw.base_moment
        data[f"{name}_tip"] = fw.tip_position
        data[f"{name}_actuator_force"] = fw.actuator_force
    note = (
        f"forward model at commit {commit} (second-order Heun shooting in arc length), "
        "default simulation settings of each case (51 nodes, 5 ms, alpha -0.2, position "
        "control), written by tests/data/make_forward_snapshot.py"
    )
    np.savez_compressed(out, note=np.array(note), **data)


if __name__ == "__main__":
    main(sys.argv[1])

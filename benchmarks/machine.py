"""What the benchmarks record of the machine they ran on (shared by the scripts here)."""

from __future__ import annotations

import os
import sys


def machine(load_start: tuple[float, float, float]) -> dict[str, object]:
    """Cores, Python, and the load average at the start (given) and now."""
    return {
        "cores": os.cpu_count(),
        "python": sys.version.split()[0],
        "load_average_start": list(load_start),
        "load_average_end": list(os.getloadavg()),
    }

"""Facts about the machine a run is on, shared by the simulator's workers and the trainer's config."""

from __future__ import annotations

import os


def machine_cores() -> int:
    """Cores this process may run on (respects ``taskset`` and container CPU sets)."""
    return len(os.sched_getaffinity(0))

"""Facts about the machine a run is on, shared by the simulator's workers and the trainer's config."""

from __future__ import annotations

import os


def machine_cores() -> int:
    """Cores this process may run on (respects ``taskset`` and container CPU sets)."""
    return len(os.sched_getaffinity(0))


def cpu_ticks() -> tuple[int, int] | None:
    """The machine's (all, steal) CPU ticks since boot from /proc/stat, summed over its CPUs; None where there
    is no /proc/stat. Steal is time the hypervisor gave another guest while this one wanted to run: on a
    shared host it lengthens every wall time without any process here doing more work."""
    try:
        with open("/proc/stat") as f:
            fields = [int(v) for v in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    busy_and_idle = fields[:8]  # user nice system idle iowait irq softirq steal (guest time is inside user)
    return sum(busy_and_idle), fields[7] if len(fields) > 7 else 0


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo ("unknown" where there is none). Floating point in the update
    differs between CPU models, so runs of one seed and config are the same run only on the same model."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"

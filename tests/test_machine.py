"""The machine readings runs record beside their wall times: cores and CPU ticks (steal included)."""

from __future__ import annotations

import os

from prpd_core.machine import cpu_ticks, machine_cores


def test_machine_cores_is_this_process_affinity() -> None:
    assert machine_cores() == len(os.sched_getaffinity(0)) >= 1


def test_cpu_ticks_count_up_and_steal_is_a_part_of_them() -> None:
    first = cpu_ticks()
    assert first is not None  # Linux: /proc/stat
    sum(i * i for i in range(2_000_000))  # some CPU time passes
    second = cpu_ticks()
    assert second[0] > first[0] and 0 <= second[1] <= second[0] and second[1] >= first[1]

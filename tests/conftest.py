"""Test-session environment: localhost-only DDS discovery and a ROS domain of this test process's own."""

from __future__ import annotations

import os
import signal
import sys

# Must be set before rclpy is imported anywhere: default discovery sends multicast off the machine.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
# Tests send Ctrl-C (SIGINT) to the processes they start. Started from a background job (`make test &`,
# nohup), this process and so its children would ignore SIGINT; a Python handler here is reset to the
# default in every child at exec, so children behave as in a terminal either way.
signal.signal(signal.SIGINT, signal.default_int_handler)


def _domain_id() -> int:
    """A ROS domain (10-209) of this test process's own: the session's pid spreads concurrent `make test` runs
    apart, and each pytest-xdist worker (``gwN``, whose parent is the session) takes its own slot of that pid's."""
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if worker is None:
        return 10 + os.getpid() % 200
    count = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    index = int(worker.removeprefix("gw"))
    if count > 200:
        raise RuntimeError(f"{count} pytest-xdist workers: at most 200 fit the ROS domains 10-209")
    return 10 + (os.getppid() % (200 // count)) * count + index


os.environ["ROS_DOMAIN_ID"] = str(_domain_id())

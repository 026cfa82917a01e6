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
# One domain per test process (0-232); the pid spreads concurrent runs apart.
os.environ["ROS_DOMAIN_ID"] = str(10 + os.getpid() % 200)

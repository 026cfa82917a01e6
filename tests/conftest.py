"""Test-session environment: localhost-only DDS discovery and a ROS domain of this test process's own."""

from __future__ import annotations

import os
import sys

# Must be set before rclpy is imported anywhere: default discovery sends multicast off the machine.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
# One domain per test process (0-232); the pid spreads concurrent runs apart.
os.environ["ROS_DOMAIN_ID"] = str(10 + os.getpid() % 200)

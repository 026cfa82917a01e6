"""ROS test helpers: a fresh rclpy Context per test with an executor spinning in a thread."""

from __future__ import annotations

import os
import threading
import time

import pytest

from prpd_core.ros.launcher import FASTDDS_PROFILE

# Before any participant exists: the project's Fast DDS profile (16 MB SHM + loopback UDP).
os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))


class RosHarness:
    def __init__(self) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes = []
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def node(self, name: str):
        return self.add(self.rclpy.create_node(name, context=self.context))

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=2.0)
        self.thread.join(timeout=2.0)
        for n in self.nodes:
            n.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


def wait_for(pred, timeout: float = 10.0, period: float = 0.01) -> bool:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if pred():
            return True
        time.sleep(period)
    return bool(pred())


def params(**kw):
    from rclpy.parameter import Parameter

    return [Parameter(k, value=v) for k, v in kw.items()]


@pytest.fixture
def ros():
    h = RosHarness()
    yield h
    h.close()

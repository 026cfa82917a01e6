"""Small helpers shared by the thin rclpy nodes: parameter declaration and the standard ``main``."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from prpd_core.errors import PrpdError


def declare(node: Node, params: dict[str, tuple[object, str]]) -> dict[str, object]:
    """Declare ``{name: (default, description)}`` and return the values (YAML / --ros-args applied)."""
    out = {}
    for name, (default, description) in params.items():
        node.declare_parameter(name, default, ParameterDescriptor(description=description))
        out[name] = node.get_parameter(name).value
    return out


def run(node_factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """init / spin / clean shutdown. SIGINT and SIGTERM end the spin (rclpy's signal handlers); a bad
    parameter (PrpdError while constructing) prints one line and exits 2; ``close()`` (if the node has
    one) runs before the node is destroyed."""
    rclpy.init(args=args)
    node = None
    try:
        node = node_factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except PrpdError as exc:
        print(f"prpd node: error: {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if close is not None:
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0

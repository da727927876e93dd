"""What every node's ``main()`` shares: QoS of the trial topics and the Jazzy-demo shutdown."""
from __future__ import annotations

from typing import Callable

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def run_node(make_node: Callable[[], Node], name: str, args: list[str] | None = None,
             before_destroy: Callable[[Node], None] | None = None) -> None:
    """Spin a node until shutdown; exit 2 with a one-line reason on a bad parameter (rclpy's
    range and type checks, or our ValueError, ModelError included), or with the code of a
    SystemExit the node raised."""
    rclpy.init(args=args)  # rclpy turns SIGINT and SIGTERM into a shutdown
    node = None
    code = 0
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except SystemExit as exc:
        code = int(exc.code or 0)
    except (ValueError, ParameterException) as exc:
        print(f"{name}: error: {exc}", flush=True)
        code = 2
    finally:
        if node is not None:
            if before_destroy is not None:
                before_destroy(node)
            node.destroy_node()
        rclpy.try_shutdown()
    raise SystemExit(code)

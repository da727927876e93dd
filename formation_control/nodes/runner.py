"""What every node's ``main()`` shares: QoS of the trial topics and the Jazzy-demo shutdown."""

from __future__ import annotations

import gc
from typing import Callable

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from formation_control.nodes.stop import STOP

SHUTDOWN_S = 2.0  # the executor's shutdown waits at most this long for its spin to end
RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def make_executor(kind: str) -> Executor:
    """'events': rclpy's EventsExecutor (an event queue in C++; experimental in Jazzy), or
    'single': the SingleThreadedExecutor, which rebuilds its wait set in Python on every wake."""
    return EventsExecutor() if kind == "events" else SingleThreadedExecutor()


def spin(
    node: Node, executor: Executor, exit_code_of: Callable[[Node], int | None] | None = None
) -> int:
    """``executor.spin_once`` in a loop until a stop request, an external shutdown or, if
    given, ``exit_code_of(node)`` is not None (a node that ends itself: its code, else 0)
    (also: in Jazzy, rclpy 7.1.5, ``EventsExecutor.spin()`` busy-loops a core after SIGINT)."""
    executor.add_node(node)
    code = None
    while rclpy.ok() and not STOP.received and code is None:
        executor.spin_once(timeout_sec=0.1)
        code = exit_code_of(node) if exit_code_of is not None else None
    return code or 0


def run_node(
    make_node: Callable[[], Node],
    name: str,
    args: list[str] | None = None,
    before_destroy: Callable[[Node], None] | None = None,
    executor_of: Callable[[Node], Executor] | None = None,
    exit_code_of: Callable[[Node], int | None] | None = None,
) -> None:
    """Spin a node until SIGINT/SIGTERM (``STOP``) or shutdown, on ``executor_of(node)`` if
    given, else a SingleThreadedExecutor; exit 0 then, whatever the signals. A node that ends
    itself sets what ``exit_code_of(node)`` reads (not None), and the process exits with it.

    Exit 2 with a one-line reason on a bad parameter while starting (rclpy's range and type
    checks, or our ValueError, ModelError included), or with the code of a SystemExit the
    node raised. An error while spinning is a bug: it keeps its traceback.

    Everything made while starting (modules, the model) is frozen out of the garbage
    collector: a full collection then no longer scans it. Unfrozen, one full collection in a
    process running the controller's step took 28 ms (measured), over five times the 5 ms
    scan -> cmd target."""
    STOP.install()  # done already when started by an entry point (formation_control.nodes.entry)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    executor = None
    code = 0
    try:
        try:
            node = make_node()
            executor = executor_of(node) if executor_of is not None else SingleThreadedExecutor()
        except (ValueError, ParameterException) as exc:  # a bad parameter or model, at start only
            print(f"{name}: error: {exc}", flush=True)
            code = 2
        else:
            gc.freeze()
            code = spin(node, executor, exit_code_of)
    except ExternalShutdownException:
        pass
    except SystemExit as exc:
        code = int(exc.code or 0)
    finally:
        if executor is not None and not executor.shutdown(timeout_sec=SHUTDOWN_S):
            print(f"{name}: executor shutdown timed out after {SHUTDOWN_S} s", flush=True)
        if node is not None:
            if before_destroy is not None:
                before_destroy(node)
            node.destroy_node()
        rclpy.try_shutdown()
        STOP.ignore()
    raise SystemExit(code)

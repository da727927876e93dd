"""SIGINT and SIGTERM as a request to stop, for the nodes (standard library only: it is
installed before a node imports anything heavy).

rclpy's own handlers, which shut the context down at once, are not installed
(``runner.run_node``): the spin loop sees the request within 0.1 s and the node is torn down
on a live context, so nothing publishes on an invalid one and the recorder's last log line
still reaches /rosout. The first signal sets both to be ignored, so further ones, however
close together (a terminal's Ctrl-C and launch's own SIGINT reach a node milliseconds apart),
interrupt neither teardown nor the interpreter's exit (where Python would restore the default
action and the process would die of the signal: exit -2). A process still alive ``STUCK_S``
after the request prints every thread's stack (``faulthandler``) to stderr, so that a stop
that hangs (once, under ros2 launch, a controller ignored SIGINT and SIGTERM until SIGKILL; not
reproduced) says where.
"""

from __future__ import annotations

import faulthandler
import signal

SIGNALS = (signal.SIGINT, signal.SIGTERM)
STUCK_S = 4.0  # ros2 launch escalates to SIGTERM after 5 s


class StopSignals:
    def __init__(self) -> None:
        self.received = False
        self.installed = False

    def __call__(self, signum: int, frame: object) -> None:
        self.received = True
        self.ignore()
        faulthandler.dump_traceback_later(STUCK_S, exit=False)

    @staticmethod
    def ignore() -> None:
        """From now on; also called by a node about to exit, so that a signal arriving while
        the interpreter finalises (which restores the default action) cannot kill it."""
        for sig in SIGNALS:
            signal.signal(sig, signal.SIG_IGN)

    def install(self) -> None:
        """Once per process: after a signal, installing again would undo the ignoring."""
        if not self.installed:
            self.installed = True
            for sig in SIGNALS:
                signal.signal(sig, self)


STOP = StopSignals()

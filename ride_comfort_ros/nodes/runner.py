# Copyright 2026 ride_comfort_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The ``main`` of both nodes: init, build, spin; SIGINT and SIGTERM are a normal stop.

rclpy's own signal handlers are not installed (``SignalHandlerOptions.NO``): on a signal
they shut every context down from a thread of theirs, at any instant of the main thread's
work, so a publish or a wait already under way failed with ``RCLError ... context is not
valid`` (1 in 5 simulator stops), SIGTERM (systemd, docker stop) ended the spin with
ExternalShutdownException (exit 1), and nothing computed after the last drain went out.
Here a signal only sets a flag (``StopSignals``), read after each ``spin_once``; the
context stays valid while the node ends its input (``end_input``: the estimator evaluates
what it holds and publishes it) and its readers acknowledge what was sent; then exit 0.
"""

from __future__ import annotations

import signal
import threading
import time
from typing import Callable

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from .recorder import ACK_TIMEOUT
from ..errors import RideComfortError

EXIT_OK, EXIT_SHUTDOWN, EXIT_BAD_PARAMETER = 0, 1, 2
SPIN_TIMEOUT = 0.5      # s: the longest a signal waits to be seen (the wait is in rcl, where
#                         Python's handler cannot run; a timer callback returns it sooner)
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)   # a normal stop: ros2 launch, systemd
ACK_SLICE = 0.1         # s: the acknowledgement wait, in slices a second signal can cut


class StopSignals:
    """
    SIGINT and SIGTERM as a flag: the first asks for a normal stop, a second cuts it short.

    The handler runs between two bytecodes of the main thread, in the middle of whatever the
    node does; it only counts, so no work is cut in half. Installed even where the parent
    ignored SIGINT (a launch under ``nohup``): for a node, SIGINT is ``ros2 launch``'s stop.
    """

    def __init__(self):
        self.count = 0
        self.signum = 0
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                signal.signal(signum, self._handler)

    def _handler(self, signum, _frame) -> None:
        self.count += 1
        self.signum = self.signum or signum


def wait_for_acknowledgements(publishers, timeout: float, stop: StopSignals) -> list[str]:
    """Wait up to ``timeout`` s for every reader's acknowledgement, until a second signal."""
    end = time.monotonic() + timeout
    short = []
    for publisher in publishers:
        while not publisher.wait_for_all_acked(Duration(nanoseconds=int(ACK_SLICE * 1e9))):
            if time.monotonic() >= end or stop.count > 1:
                short.append(publisher.topic_name)
                break
    return short


def run(name: str, factory: Callable[[], Node], args=None) -> int:
    """
    Run a node until a signal, external shutdown, or its ``finished`` flag turns true.

    A bad parameter (RideComfortError at start-up) is one FATAL log line and exit code 2.
    At a stop the node's ``end_input()`` (if it has one) runs, then the readers get
    ACK_TIMEOUT s to acknowledge what was published.
    """
    stop = StopSignals()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    code = EXIT_OK
    # One executor holding the node for the whole run, not rclpy.spin_once(node) in the
    # loop: that adds the node to the global executor and removes it again on every call,
    # and each change triggers the executor's guard condition, so every call built and
    # waited on the whole wait set twice more for nothing (rclpy/__init__.py spin_once,
    # Executor.add_node/remove_node).
    executor = SingleThreadedExecutor()
    try:
        node = factory()
        executor.add_node(node)
        while rclpy.ok() and not stop.count and not getattr(node, 'finished', False):
            # each return rebuilds the wait set: the nodes' timers and `finished` (set in a
            # callback) return sooner than the timeout
            executor.spin_once(timeout_sec=SPIN_TIMEOUT)
        if not rclpy.ok():      # shut down from outside (rclpy.shutdown): nothing to send on
            raise ExternalShutdownException()
        if stop.count:
            node.get_logger().info(f'{signal.Signals(stop.signum).name}: stopping')
        if hasattr(node, 'end_input'):
            node.end_input()
        # the whole run is published: hand it over (a reliable sample the transport
        # dropped is resent only while its writer lives)
        short = wait_for_acknowledgements(node.publishers, ACK_TIMEOUT, stop)
        if short:
            node.get_logger().warning(f'at the stop a reader of {", ".join(short)} still '
                                      'lacked messages')
    except RideComfortError as exc:
        rclpy.logging.get_logger(name).fatal(str(exc))
        code = EXIT_BAD_PARAMETER
    except ExternalShutdownException:
        code = EXIT_SHUTDOWN
    finally:
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        # the node has ended: a signal from here on (launch stopping a node that finished
        # its duration, Ctrl-C reaching both the terminal's group and ros2 launch,
        # systemd's KillMode=control-group) is ignored. Python resets a handler of its own
        # to the default while it finalises (0.05-0.3 s of unloading rclpy, numpy,
        # scipy; an ignored signal it leaves ignored), and a signal there ended the node
        # with -2 instead of 0. Blocking it is not enough: the DDS threads take it
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                signal.signal(signum, signal.SIG_IGN)
    return code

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

"""The ``main`` of both nodes: init, build, spin; Ctrl-C is a normal stop."""

from __future__ import annotations

from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from .recorder import ACK_TIMEOUT, unacknowledged
from ..errors import RideComfortError

EXIT_OK, EXIT_SHUTDOWN, EXIT_BAD_PARAMETER = 0, 1, 2


def run(name: str, factory: Callable[[], Node], args=None) -> int:
    """
    Run a node until Ctrl-C, external shutdown, or its ``finished`` flag turns true.

    A bad parameter (RideComfortError at start-up) is one FATAL log line and exit code 2.
    """
    rclpy.init(args=args)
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
        while rclpy.ok() and not getattr(node, 'finished', False):
            # a long timeout: each return rebuilds the wait set; the nodes' timers, a
            # signal (rclpy's handler wakes the wait) and `finished` (set in a callback)
            # return sooner
            executor.spin_once(timeout_sec=1.0)
        if getattr(node, 'finished', False):     # the whole run is published: hand it over
            short = unacknowledged(node.publishers, ACK_TIMEOUT)
            if short:
                node.get_logger().warning(f'after {ACK_TIMEOUT:g} s a reader of '
                                          + ', '.join(short) + ' still lacked messages')
    except RideComfortError as exc:
        rclpy.logging.get_logger(name).fatal(str(exc))
        code = EXIT_BAD_PARAMETER
    except KeyboardInterrupt:
        pass
    except ExternalShutdownException:
        code = EXIT_SHUTDOWN
    finally:
        try:   # a second Ctrl-C while closing must not turn into a traceback
            executor.shutdown()
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
        except KeyboardInterrupt:
            pass
    return code

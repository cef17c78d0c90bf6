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
Recording topics to a rosbag2 MCAP bag with rclpy alone (no rosbag2): raw subscriptions.

Why not one executor callback per message: rclpy's executor runs a coroutine per taken
message (``Executor._take_subscription`` wraps each in ``async def _execute``), which tops
out near 8 500 msg/s here, while a run at ``rate_factor`` 8 sends 16 000. So the recorder's
node is never spun: ``drain`` takes every waiting message of each subscription itself
(``Subscription.handle.take_message(type, raw=True)``, as the executor does, until it
returns None), and writes each topic's batch in one call. The messages stay the bytes that
arrived (the bag holds what was on the wire).

Log time is the receive time (``message_info['received_timestamp']``), or with ``sim_time``
the latest ``/clock`` taken, as ``ros2 bag record --use-sim-time`` stamps them.
"""

from __future__ import annotations

import importlib
import time
from typing import Iterable, Mapping

import numpy as np
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..bags.writer import BagWriter
from ..interface.topics import CLOCK_TOPIC, CLOCK_TYPE, LATCHED, RELIABLE, SENSOR, STREAM_DEPTH

NS = 1_000_000_000
ACK_TIMEOUT = 10.0      # s a finished publisher waits for its readers' acknowledgements
_DEEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=STREAM_DEPTH,
                   reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# the package offers its 500 Hz streams reliable too, so both kinds take the same profile
QOS = {SENSOR: _DEEP, RELIABLE: _DEEP,
       LATCHED: QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)}


def message_class(msgtype: str):
    """Return the rclpy message class of ``pkg/msg/Name``."""
    package, _, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


def stamp_ns(data: bytes) -> int:
    """
    Return the first stamp of a serialised message, in ns.

    That is int32 sec, uint32 nanosec right after the CDR header: a rosgraph_msgs/Clock, or
    any message that begins with a Header.
    """
    sec, nanosec = np.frombuffer(data, '<i4', 1, 4)[0], np.frombuffer(data, '<u4', 1, 8)[0]
    return int(sec) * NS + int(nanosec)


class Recorder:
    """Raw subscriptions of ``topics`` (topic -> (type, QoS kind)) written into ``writer``."""

    def __init__(self, node: Node, writer: BagWriter, topics: Mapping[str, tuple[str, str]],
                 sim_time: bool = False):
        self.node, self.writer, self.sim_time = node, writer, sim_time
        self.counts = dict.fromkeys(topics, 0)
        self._topics = dict(topics)
        self._subscriptions = {}
        for topic, (msgtype, kind) in topics.items():
            # the package offers every topic reliable (the 500 Hz streams too, so that the
            # transport resends what it drops under load); a latched topic needs reliable +
            # transient local to be handed what was published before
            self._subscriptions[topic] = node.create_subscription(
                message_class(msgtype), topic, never_called, QOS[kind], raw=True)
        self._clock = None
        if sim_time and CLOCK_TOPIC not in topics:
            self._clock = node.create_subscription(message_class(CLOCK_TYPE), CLOCK_TOPIC,
                                                   never_called, QOS[RELIABLE], raw=True)
        self.now_ns = 0                   # sim time: the latest /clock taken
        self._held: list[tuple[str, list]] = []    # taken before the first /clock

    def drain(self) -> int:
        """Write every message waiting now; return how many were taken."""
        total = 0
        if self._clock is not None:
            for data, _ in take_all(self._clock):
                self.now_ns = max(self.now_ns, stamp_ns(data))
        for topic, subscription in self._subscriptions.items():
            taken = take_all(subscription)
            if not taken:
                continue
            total += len(taken)
            if topic == CLOCK_TOPIC and self.sim_time:
                self.now_ns = max(self.now_ns, max(stamp_ns(d) for d, _ in taken))
            if self.sim_time and not self.now_ns:
                # no sim time before the first /clock: logged at 0, the bag spanned 1.8e9 s
                # of log time and play waited for ever. Held, and written at the sim time
                # of the drain where the clock first comes (they were published before it)
                self._held.append((topic, taken))
                continue
            self._release_held()
            self._write(topic, taken)
        if self.now_ns:
            self._release_held()
        # a stream that paused must still reach the file within the flush interval (a kill
        # -9 loses at most that): the writer flushes on a write, so ask it here too
        self.writer.flush_if_due()
        return total

    def finish(self) -> int:
        """Drain a last time; with no /clock ever, write what was held at its receive time."""
        total = self.drain()
        if self._held:
            self.sim_time = False       # no sim time at all: the bag's times are wall times
            self._release_held()
        return total

    def _release_held(self) -> None:
        held, self._held = self._held, []
        for topic, taken in held:
            self._write(topic, taken)

    def _write(self, topic: str, taken: list) -> None:
        if not self.counts[topic]:
            # declared at its first message, as rosbag2 does, with what its publishers
            # offer (known by then): ros2 bag play offers the same
            msgtype, kind = self._topics[topic]
            self.writer.add_topic(topic, msgtype, transient_local=kind == LATCHED,
                                  offered=offered_qos(self.node, topic))
        if self.sim_time:
            times = np.full(len(taken), self.now_ns, dtype=np.int64)
        else:
            times = np.array([info['received_timestamp'] for _, info in taken], np.int64)
        self.writer.write_serialized(topic, times, [data for data, _ in taken])
        self.counts[topic] += len(taken)

    def drain_for(self, seconds: float, period: float = 0.005) -> int:
        """Drain every ``period`` for ``seconds`` of wall time."""
        end, total = time.monotonic() + seconds, 0
        while time.monotonic() < end:
            total += self.drain()
            time.sleep(period)
        return total


def unacknowledged(publishers: Iterable[Publisher], timeout: float) -> list[str]:
    """Wait up to ``timeout`` s in all for every reader's acknowledgements; topics still short."""
    # a reliable sample the transport dropped is resent only while its writer lives: a
    # player or simulator that quits on its last publish loses the tail for a reader that
    # is behind a gap under CPU load (13 of 400 /clock messages recorded in CI, 1.3 s of
    # each 500 Hz stream under a loaded run). ros2 bag play waits so only with
    # --wait-for-all-acked; a publisher whose job is to hand over every byte always waits
    end = time.monotonic() + timeout
    short = []
    for publisher in publishers:
        left = Duration(nanoseconds=int(max(0.0, end - time.monotonic()) * NS))
        if not publisher.wait_for_all_acked(left):
            short.append(publisher.topic_name)
    return short


def offered_qos(node: Node, topic: str) -> list:
    """Return the QoS each publisher of ``topic`` offers, as rosbags ``Qos`` (discovered)."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)

    def span(duration) -> QosTime:
        return QosTime(*divmod(duration.nanoseconds, NS))
    # rclpy's policy enums carry rmw's values, which rosbags' enums share
    return [Qos(QosHistory(int(q.history)), q.depth, QosReliability(int(q.reliability)),
                QosDurability(int(q.durability)), span(q.deadline), span(q.lifespan),
                QosLiveliness(int(q.liveliness)), span(q.liveliness_lease_duration),
                q.avoid_ros_namespace_conventions)
            for q in (info.qos_profile for info in node.get_publishers_info_by_topic(topic))]


def take_all(subscription) -> list[tuple[bytes, dict]]:
    """Every message waiting on a raw subscription: (bytes, message_info) in arrival order."""
    taken = []
    with subscription.handle:
        while (item := subscription.handle.take_message(subscription.msg_type, True)):
            taken.append(item)
    return taken


def never_called(_message) -> None:
    """Stand in as a drained subscription's callback: no executor takes from it."""

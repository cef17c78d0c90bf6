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
The package's ROS graph without a ROS install: ``record`` and ``run`` on the pip wheels.

``run`` starts the simulator and the estimator as **processes of their own** (the console
entry points a launch file would start) and records in this one. Own processes because
each node is Python bound by its GIL: the simulator at ``rate_factor`` 8 publishes 16 000
messages per second and the estimator decodes 12 000, which one executor in one process
cannot serve beside a recorder taking 16 000 more; as processes they use both cores, and
the graph is the one ``ride_comfort.launch.py`` builds.

Start order, so that nothing is lost (the IMU streams are best effort: a sample sent before
a subscriber has matched is gone): recorder subscriptions, then the estimator, then the
simulator with ``wait_for_subscribers`` 2, which holds its first sample until the recorder
and the estimator have both matched every IMU topic.

Signals: rclpy's handlers are not installed (``SignalHandlerOptions.NO``); SIGINT/SIGTERM
reach ``interrupts``, which stops the recording between two writes; the nodes are stopped
with SIGINT (their clean stop) and the bag is closed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any, Mapping, Sequence

import numpy as np

from .recorder import ACK_TIMEOUT, message_class, QOS, Recorder, unacknowledged
from .. import interrupts
from ..bags.reader import iter_batches, open_bag
from ..bags.writer import BagWriter
from ..errors import RideComfortError
from ..interface import messages
from ..interface.topics import (CLOCK_TOPIC, CLOCK_TYPE, imu_topic, package_topics, RELIABLE,
                                resolve)

NS = 1_000_000_000
# s of wall time the estimator gets, once the simulator is done, to evaluate the samples it
# has not taken yet (at most its 60 000-message reader history: ~4 s of CPU) and to have
# its last messages acknowledged (ACK_TIMEOUT)
END_TIMEOUT = 30.0
STARTUP_TIMEOUT = 60.0  # s for a node to come up and match


class LiveError(RideComfortError):
    """A node of the live graph failed (its last log lines are in the message)."""


@dataclass
class LiveResult:
    """What a live recording did."""

    counts: dict[str, int] = field(default_factory=dict)    # messages recorded per topic
    interrupted: int = 0                                      # signal that stopped it, or 0
    wall_seconds: float = 0.0
    unacknowledged: list[str] = field(default_factory=list)   # play: topics not all acked


def _init():
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    return rclpy, context


def record(out: Path, topics: Mapping[str, tuple[str, str]], duration: float = 0.0,
           custom_data: dict[str, str] | None = None, force: bool = False,
           compression: str = 'zstd') -> LiveResult:
    """Record ``topics`` into ``out`` until ``duration`` s of wall time (0: a signal)."""
    rclpy, context = _init()
    result = LiveResult()
    start = time.monotonic()
    try:
        node = rclpy.create_node('ride_comfort_recorder', context=context)
        with BagWriter(out, compression, custom_data, force, '--out') as writer:
            recorder = Recorder(node, writer, topics)
            try:
                while not duration or time.monotonic() - start < duration:
                    interrupts.check()
                    recorder.drain()
                    time.sleep(0.005)
            except KeyboardInterrupt as exc:
                result.interrupted = interrupts.signum(exc)
            recorder.finish()
            result.counts = dict(recorder.counts)
        node.destroy_node()
    finally:
        context.try_shutdown()
    result.wall_seconds = time.monotonic() - start
    return result


def ros_value(value: Any) -> str:
    """Format a parameter value as ``-p name:=VALUE`` types it (YAML: 250 is an integer)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(ros_value(v) if not isinstance(v, str) else repr(v)
                               for v in value) + ']'
    return str(value) if value != '' else "''"     # an empty string, not a missing value


def _node_process(module: str, parameters: Mapping[str, Any], log) -> subprocess.Popen:
    argv = [sys.executable, '-m', f'ride_comfort_ros.nodes.{module}', '--ros-args']
    for name, value in parameters.items():
        argv += ['-p', f'{name}:={ros_value(value)}']
    # its own process group: a Ctrl-C at the terminal reaches this process, which stops
    # the nodes in order (estimator after the simulator) instead of all at once
    return subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            start_new_session=True)


def _tail(log) -> str:
    log.flush()
    lines = Path(log.name).read_text(errors='replace').strip().splitlines()
    return lines[-1] if lines else 'no output'


def _end_input(process: subprocess.Popen, recorder: Recorder) -> bool:
    """SIGINT the estimator and record until it exits; False: not within END_TIMEOUT s."""
    process.send_signal(signal.SIGINT)
    deadline = time.monotonic() + END_TIMEOUT
    while process.poll() is None and time.monotonic() < deadline:
        recorder.drain()
        time.sleep(0.005)
    recorder.drain()           # what it published last, acknowledged before it exited
    return process.poll() is not None


def _stop(process: subprocess.Popen, timeout: float = 10.0) -> None:
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def run(out: Path, points: Sequence[str], simulator: Mapping[str, Any],
        estimator: Mapping[str, Any], custom_data: dict[str, str] | None = None,
        force: bool = False, compression: str = 'zstd') -> LiveResult:
    """
    Run simulator and estimator as nodes, recorded into ``out`` until the simulation ends.

    ``simulator`` / ``estimator``: ROS parameters, name -> Python value (``ros_value``).
    """
    rclpy, context = _init()
    result = LiveResult()
    start = time.monotonic()
    processes: list[subprocess.Popen] = []
    with tempfile.NamedTemporaryFile('w+', suffix='.log', delete=False) as sim_log, \
            tempfile.NamedTemporaryFile('w+', suffix='.log', delete=False) as est_log:
        try:
            node = rclpy.create_node('ride_comfort_run', context=context)
            with BagWriter(out, compression, custom_data, force, '--out') as writer:
                recorder = Recorder(node, writer, package_topics(points), sim_time=True)
                try:
                    est = _node_process('comfort_estimator',
                                        {'use_sim_time': True, **estimator}, est_log)
                    processes.append(est)
                    _wait(lambda: all(node.count_subscribers(imu_topic(p)) >= 2
                                      for p in points), est, est_log, 'comfort_estimator')
                    sim = _node_process('track_vehicle_sim',
                                        {'publish_clock': True, 'wait_for_subscribers': 2,
                                         **simulator}, sim_log)
                    processes.append(sim)
                    while sim.poll() is None:
                        interrupts.check()
                        recorder.drain()
                        if est.poll() is not None:
                            raise LiveError(f'comfort_estimator stopped: {_tail(est_log)}')
                        time.sleep(0.005)
                    if sim.returncode != 0:
                        raise LiveError(f'track_vehicle_sim exited with {sim.returncode}: '
                                        f'{_tail(sim_log)}')
                    # every sample is in the estimator's reader now (the simulator waited
                    # for the acknowledgements): its stop is the end of its input, it
                    # evaluates what it holds, publishes it and waits for our acks
                    if not _end_input(est, recorder):
                        raise LiveError(f'comfort_estimator did not end its input within '
                                        f'{END_TIMEOUT:g} s: {_tail(est_log)}')
                    if est.returncode != 0:
                        raise LiveError(f'comfort_estimator exited with {est.returncode}: '
                                        f'{_tail(est_log)}')
                except KeyboardInterrupt as exc:
                    result.interrupted = interrupts.signum(exc)
                finally:
                    with interrupts.uninterrupted():
                        for process in reversed(processes):
                            _stop(process)
                    recorder.finish()
                    result.counts = dict(recorder.counts)
            node.destroy_node()
        finally:
            context.try_shutdown()
            for log in (sim_log, est_log):
                os.unlink(log.name)
    result.wall_seconds = time.monotonic() - start
    return result


def _wait(condition, process: subprocess.Popen, log, name: str) -> None:
    """Wait for ``condition`` (a node matched); fail with its log if it stops first."""
    deadline = time.monotonic() + STARTUP_TIMEOUT
    while not condition():
        interrupts.check()
        if process.poll() is not None:
            raise LiveError(f'{name} stopped at start-up: {_tail(log)}')
        if time.monotonic() > deadline:
            raise LiveError(f'{name} did not subscribe within {STARTUP_TIMEOUT:g} s')
        time.sleep(0.02)


def play(path: Path, topics: Sequence[str] | None = None, rate: float = 1.0,
         clock: bool = False, delay: float = 1.0) -> LiveResult:
    """
    Publish a bag's topics at the pace of their log times (``rate`` times faster).

    Messages are published as the bytes the bag holds (publish_raw), in log-time order
    across topics: the reader's batches (one topic at a time) are merged up to the log
    time every topic has reached. With ``clock``, ``/clock`` carries the log time (every
    25 ms of bag time, 40 Hz as ``ros2 bag play --clock``). ``delay``: wall seconds for
    discovery before the first message.
    """
    bag = open_bag(path)
    wanted = list(bag.topics) if topics is None else [resolve(t) for t in topics]
    missing = [t for t in wanted if t not in bag.topics]
    if missing:
        raise RideComfortError(f'bag {bag.path}: no topic {missing[0]} (it has '
                               + ', '.join(bag.topics) + ')')
    if clock:
        wanted = [t for t in wanted if t != CLOCK_TOPIC]   # the played clock replaces it
    kinds = package_topics([])
    rclpy, context = _init()
    result = LiveResult(counts=dict.fromkeys(wanted, 0))
    start = time.monotonic()
    try:
        node = rclpy.create_node('ride_comfort_player', context=context)
        player = _Player(
            {t: node.create_publisher(message_class(bag.topics[t]), t,
                                      QOS[kinds.get(t, (None, RELIABLE))[1]]) for t in wanted},
            node.create_publisher(message_class(CLOCK_TYPE), CLOCK_TOPIC, QOS[RELIABLE])
            if clock else None, rate, result)
        time.sleep(delay)
        try:
            reached: dict[str, int] = {}
            for topic, payloads, times, encoding in iter_batches(bag, wanted):
                interrupts.check()
                if encoding != 'cdr':
                    raise RideComfortError(f'bag {bag.path}: topic {topic} is {encoding}, '
                                           'not CDR: a ROS 1 bag cannot be played as ROS 2')
                player.add(topic, times, payloads)
                reached[topic] = int(times[-1])
                player.publish_until(min(reached.values()))
            player.publish_until(None)
            result.unacknowledged = player.wait_for_acknowledgements(ACK_TIMEOUT)
        except KeyboardInterrupt as exc:
            result.interrupted = interrupts.signum(exc)
        node.destroy_node()
    finally:
        context.try_shutdown()
    result.wall_seconds = time.monotonic() - start
    return result


class _Player:
    """Pending messages of several topics, published in log-time order at a pace."""

    CLOCK_STEP = 25_000_000     # ns of bag time between two /clock messages

    def __init__(self, publishers, clock_publisher, rate: float, result: LiveResult):
        self.publishers, self.clock_publisher = publishers, clock_publisher
        self.rate, self.result = rate, result
        self.pending: list[tuple[np.ndarray, str, list[bytes]]] = []
        self.t0: int | None = None
        self.wall0 = 0.0
        self.next_clock: int | None = None

    def add(self, topic: str, times: Sequence[int], payloads: list[bytes]) -> None:
        self.pending.append((np.asarray(times, np.int64), topic, payloads))

    def wait_for_acknowledgements(self, timeout: float) -> list[str]:
        """Wait up to ``timeout`` s in all; return the topics whose readers lack messages."""
        publishers = dict(self.publishers)
        if self.clock_publisher is not None:
            publishers[CLOCK_TOPIC] = self.clock_publisher
        return unacknowledged(publishers.values(), timeout)

    def _wait(self, t: int) -> None:
        if self.t0 is None:
            self.t0, self.wall0 = t, time.monotonic()
        ahead = self.wall0 + (t - self.t0) / (NS * self.rate) - time.monotonic()
        if ahead > 0.002:        # below 2 ms the sleep costs more than it paces
            time.sleep(ahead)

    def publish_until(self, limit: int | None) -> None:
        """Publish what is pending up to log time ``limit`` (None: everything)."""
        if not self.pending:
            return
        times = np.concatenate([p[0] for p in self.pending])
        source = np.concatenate([np.full(len(p[0]), i) for i, p in enumerate(self.pending)])
        index = np.concatenate([np.arange(len(p[0])) for p in self.pending])
        order = np.argsort(times, kind='stable')
        if limit is not None:
            order = order[times[order] <= limit]
        for n, k in enumerate(order):
            stamp = int(times[k])
            self._wait(stamp)
            if self.clock_publisher is not None:
                if self.next_clock is None:
                    self.next_clock = stamp
                if stamp >= self.next_clock:     # on a 25-ms grid of bag time, not after each
                    self.clock_publisher.publish(messages.cdr(messages.clock_message(stamp)))
                    self.next_clock += self.CLOCK_STEP * (1 + (stamp - self.next_clock)
                                                          // self.CLOCK_STEP)
            _, topic, payloads = self.pending[source[k]]
            self.publishers[topic].publish(bytes(payloads[index[k]]))
            self.result.counts[topic] += 1
            if n % 256 == 255:
                interrupts.check()
        if limit is None:
            self.pending = []
            return
        kept = []
        for t, topic, payloads in self.pending:
            later = np.flatnonzero(t > limit)
            if len(later):
                kept.append((t[later], topic, [payloads[j] for j in later]))
        self.pending = kept

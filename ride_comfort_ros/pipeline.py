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
Whole experiments without ROS: simulate into a bag, replay a bag through the estimator.

Both stream in chunks with bounded memory and write through ``bag.BagWriter``, which
closes the bag on any exit: an error or Ctrl-C keeps everything written so far.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from pathlib import Path
import sys
from typing import Callable, Sequence

import numpy as np

from .bag import BagMessages, BagWriter, iter_batches, open_bag, typestore
from .cdr import LITTLE_ENDIAN_CDR
from .diagnostics import point_status
from .errors import BagError
from .estimator import BlockCollator, ComfortMonitor, ComfortUpdate, DataIncident
from .imu import imu_samples
from .messages import (comfort_message, diagnostics_message, float64_message, imu_codec,
                       ImuEncoder, joined_stamps, predicted_message, TrackEncoder)
from .parameters import VehicleParameters
from .simulation import TrackVehicleSimulation
from .spectral import predict
from .topics import (COMFORT_TOPIC, DIAGNOSTICS_TOPIC, DIAGNOSTICS_TYPE, FLOAT64_TYPE, imu_topic,
                     IMU_TYPE, JOINT_STATE_TYPE, point_comfort_topic, PREDICTED_TOPIC, TRACK_TOPIC)
from .vehicle import POINT_NAMES

NS = 1_000_000_000
START_NS = 1_000 * NS        # simulated runs start at t = 1000 s (a valid ROS time, not 0)


@dataclass
class ComfortRecord:
    """Everything the estimator produced over a run."""

    points: list[str]
    updates: list[ComfortUpdate] = field(default_factory=list)
    incidents: list[DataIncident] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    summary: dict[str, dict[str, float]] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)      # messages read per topic
    truncated: bool = False


class ComfortOutputs:
    """Writes the estimator's outputs to a bag: /comfort/n_mv, per-point, /diagnostics."""

    def __init__(self, writer: BagWriter, points: Sequence[str]):
        self.writer = writer
        self.points = list(points)
        writer.add_topic(COMFORT_TOPIC, JOINT_STATE_TYPE)
        writer.add_topic(DIAGNOSTICS_TOPIC, DIAGNOSTICS_TYPE)
        for p in self.points:
            writer.add_topic(point_comfort_topic(p), FLOAT64_TYPE)
        self.collator = BlockCollator(self.points)

    def add(self, updates: Sequence[ComfortUpdate]) -> None:
        for u in updates:
            self.writer.write(point_comfort_topic(u.point), u.stamp_ns,
                              float64_message(u.n_mv_en12299))
        self._write(self.collator.add(list(updates)))

    def flush(self) -> None:
        self._write(self.collator.flush())

    def _write(self, blocks: list[tuple[int, list[ComfortUpdate]]]) -> None:
        for stamp, latest in blocks:
            self.writer.write(COMFORT_TOPIC, stamp, comfort_message(stamp, latest))
            by_point = {u.point: u for u in latest}
            self.writer.write(DIAGNOSTICS_TOPIC, stamp, diagnostics_message(
                stamp, [point_status(p, by_point.get(p)) for p in self.points]))


def _progress(done: float, total: float, width: int = 40) -> None:
    if not sys.stderr.isatty():
        return
    filled = int(width * done / total) if total else width
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done:7.1f} / "
                     f'{total:g} s simulated')
    if done >= total:
        sys.stderr.write('\n')
    sys.stderr.flush()


def simulate(vehicle: VehicleParameters, speed: float, duration: float,
             roughness: float, seed: int, sample_rate: float, out: Path,
             weighting: str = 'en12299', block_duration: float = 5.0,
             evaluation_blocks: int = 60, chunk_seconds: float = 1.0,
             progress: Callable[[float, float], None] = _progress) -> ComfortRecord:
    """Run track -> vehicle -> IMU -> estimator at ``speed`` (m/s), recording to ``out``."""
    sim = TrackVehicleSimulation(vehicle, speed, roughness, seed, sample_rate, START_NS)
    points = list(POINT_NAMES)
    monitor = ComfortMonitor(points, sample_rate, weighting, block_duration, evaluation_blocks)
    record = ComfortRecord(points)
    predicted = predict(sim.model, speed, roughness, weighting).n_mv[0, 0]
    encoders = [ImuEncoder(p) for p in points]
    track = TrackEncoder()
    total = int(round(duration * sample_rate))
    chunk = max(1, int(round(chunk_seconds * sample_rate)))
    with BagWriter(out) as writer:
        for p in points:
            writer.add_topic(imu_topic(p), IMU_TYPE, reliable=False)
        writer.add_topic(TRACK_TOPIC, JOINT_STATE_TYPE, reliable=False)
        writer.add_topic(PREDICTED_TOPIC, JOINT_STATE_TYPE, transient_local=True)
        outputs = ComfortOutputs(writer, points)
        writer.write(PREDICTED_TOPIC, START_NS, predicted_message(START_NS, points, predicted))
        done = 0
        while done < total:
            n = min(chunk, total - done)
            c = sim.step(n)
            for i, p in enumerate(points):
                samples = imu_samples(c.carbody, i)
                rows = encoders[i].encode(c.stamps_ns, samples)
                writer.write_rows(imu_topic(p), c.stamps_ns, rows)
                updates, incidents = monitor.step(p, c.stamps_ns,
                                                  samples.linear_acceleration[:, 2])
                record.updates += updates
                record.incidents += incidents
                outputs.add(updates)
            writer.write_rows(TRACK_TOPIC, c.stamps_ns,
                              track.encode(c.stamps_ns, c.irregularity, c.irregularity_rate))
            done += n
            progress(done / sample_rate, duration)
        updates, incidents = monitor.finish()
        record.updates += updates
        record.incidents += incidents
        outputs.add(updates)
        outputs.flush()
    record.summary = _summaries(monitor)
    record.summary['predicted'] = dict(zip(points, map(float, predicted)))
    return record


def _summaries(monitor: ComfortMonitor) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {'n_mv_en12299': {}, 'n_mv_gaussian': {},
                                        'valid_blocks': {}}
    for p, est in monitor.estimators.items():
        s = est.record_summary()
        for key in out:
            out[key][p] = s[key]
    return out


class ImuDecoder:
    """Header stamps and z specific force from raw Imu CDR: batched when layouts agree."""

    def __init__(self, topic: str):
        self.topic = topic
        self._codecs: dict[int, object] = {}

    def decode(self, raw: list[bytes]) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """(stamps_ns, a_z) for a batch; messages that cannot be decoded are reported."""
        problems: list[str] = []
        stamps = np.empty(len(raw), dtype=np.int64)
        values = np.empty(len(raw))
        lengths = np.fromiter(map(len, raw), dtype=np.int64, count=len(raw))
        for length in np.unique(lengths):
            idx = np.flatnonzero(lengths == length)
            codec = self._codec(int(length), raw[idx[0]], problems)
            rows = np.frombuffer(b''.join(raw[i] for i in idx), np.uint8).reshape(len(idx), -1)
            # the batch layout is little-endian CDR; anything else goes through rosbags
            batch = np.all(rows[:, :4] == np.frombuffer(LITTLE_ENDIAN_CDR, np.uint8), axis=1) \
                if codec is not None else np.zeros(len(idx), bool)
            if batch.any():
                cols = codec.decode(rows[batch], ['header.stamp.sec', 'header.stamp.nanosec',
                                                  'linear_acceleration.z'])
                stamps[idx[batch]] = joined_stamps(cols)
                values[idx[batch]] = cols['linear_acceleration.z']
            for i in idx[~batch]:
                stamps[i], values[i] = self._one(raw[i], problems)
        good = stamps >= 0
        if not good.all():
            problems.append(f'{self.topic}: {int((~good).sum())} message(s) undecodable or '
                            'stamped before 1970; skipped')
        return stamps[good], values[good], problems

    def _one(self, data: bytes, problems: list[str]) -> tuple[int, float]:
        try:
            message = typestore().deserialize_cdr(bytes(data), IMU_TYPE)
        except Exception:   # noqa: BLE001 - counted and reported by the caller
            return -1, math.nan
        stamp = message.header.stamp
        return stamp.sec * NS + stamp.nanosec, message.linear_acceleration.z

    def _codec(self, length: int, example: bytes, problems: list[str]):
        if length not in self._codecs:
            try:
                message = typestore().deserialize_cdr(bytes(example), IMU_TYPE)
                codec = imu_codec(message.header.frame_id)
                self._codecs[length] = codec if codec.size == length else None
            except Exception as exc:   # noqa: BLE001 - any undecodable message is reported
                problems.append(f'{self.topic}: message of {length} bytes is not a valid '
                                f'sensor_msgs/msg/Imu ({type(exc).__name__}); skipped')
                self._codecs[length] = None
        return self._codecs[length]


def replay(path: Path, topics: Sequence[str], points: Sequence[str], sample_rate: float,
           weighting: str = 'en12299', block_duration: float = 5.0,
           evaluation_blocks: int = 60, out_bag: Path | None = None,
           batch: int = 20000) -> ComfortRecord:
    """Evaluate the Imu topics of a recorded bag; ``topics[i]`` is carbody point ``points[i]``."""
    bag = open_bag(path)
    record = ComfortRecord(list(points))
    problems: list[str] = []
    chosen = _choose_topics(bag, topics, points, problems)
    record.points = list(chosen.values())
    monitor = ComfortMonitor(list(chosen.values()), sample_rate, weighting, block_duration,
                             evaluation_blocks)
    decoders = {t: ImuDecoder(t) for t in chosen}
    pending: dict[str, list[bytes]] = {t: [] for t in chosen}
    writer = BagWriter(out_bag) if out_bag is not None else None
    outputs = ComfortOutputs(writer, list(chosen.values())) if writer else None
    counts = dict.fromkeys(chosen, 0)

    def drain(topic: str) -> None:
        stamps, values, found = decoders[topic].decode(pending[topic])
        pending[topic] = []
        problems.extend(found)
        updates, incidents = monitor.step(chosen[topic], stamps, values)
        record.updates += updates
        record.incidents += incidents
    try:
        for topic, payloads, _ in iter_batches(bag, list(chosen)):
            queue = pending[topic]
            queue.extend(payloads)
            counts[topic] += len(payloads)
            if len(queue) >= batch:
                drain(topic)
        for topic in chosen:
            drain(topic)
        updates, incidents = monitor.finish()
        record.updates += updates
        record.incidents += incidents
        if outputs:
            # topics are read in batches of their own, so the points' updates arrive out of
            # step: write them in block order, every point of a block together
            outputs.add(sorted(record.updates, key=lambda u: (u.stamp_ns, u.point)))
            outputs.flush()
    finally:
        if writer:
            writer.close()
    if not any(counts.values()):
        raise BagError(f"bag {bag.path}: no messages on the IMU topics {', '.join(chosen)}"
                       + ('; ' + '; '.join(bag.warnings) if bag.warnings else ''))
    for topic, n in counts.items():
        if n == 0:
            problems.append(f'{topic}: no messages')
    record.warnings = bag.warnings + problems + [str(i) for i in record.incidents]
    record.summary = _summaries(monitor)
    record.counts = counts
    record.truncated = bag.truncated
    return record


def _choose_topics(bag: BagMessages, topics: Sequence[str], points: Sequence[str],
                   problems: list[str]) -> dict[str, str]:
    chosen = {t: p for t, p in zip(topics, points) if t in bag.topics}
    for t in chosen:
        if bag.topics[t] != IMU_TYPE:
            raise BagError(f'bag {bag.path}: topic {t} is {bag.topics[t]}, not {IMU_TYPE}')
    if not chosen:
        if not bag.topics:    # truncated, no summary: topics are only met while reading
            return dict(zip(topics, points))
        imu = [t for t, ty in bag.topics.items() if ty == IMU_TYPE]
        raise BagError(f"bag {bag.path}: none of the IMU topics {', '.join(topics)} is in "
                       f"the bag (sensor_msgs/msg/Imu topics: {', '.join(imu) or 'none'}; "
                       'choose them with --topics)')
    for t in topics:
        if t not in chosen:
            problems.append(f'{t}: not in the bag; point skipped')
    return chosen

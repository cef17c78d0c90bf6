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
A recorded bag through the estimator: read in batches, evaluated, its outputs written.

It streams with bounded memory; a Ctrl-C evaluates what was read and keeps the outputs whole.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Sequence

import numpy as np

from .records import (add_summary, closing, ComfortOutputs, ComfortRecord, conclude,
                      conclude_running, EstimatorSettings, NS, OUTPUT_BATCH)
from .ride_sources import choose, RideReader
from .. import interrupts
from ..bags.reader import BagMessages, custom_data as custom_data_of, iter_batches, open_bag
from ..bags.writer import BagWriter
from ..comfort.stamps import StampChoice
from ..errors import BagError
from ..interface.messages import ImuDecoder
from ..interface.seats import seat_points
from ..interface.topics import IMU_TYPE, resolve
from ..ride.running import end_of_input, make_judge


def replay(path: Path, topics: Sequence[str], points: Sequence[str],
           estimator: EstimatorSettings = EstimatorSettings(), out_bag: Path | None = None,
           batch: int = 20000, custom_data: dict[str, str] | None = None,
           keep: Sequence[str] = ()) -> ComfortRecord:
    """
    Evaluate the Imu topics of a recorded bag; ``topics[i]`` is carbody point ``points[i]``.

    The seats of ``estimator.seats`` add their sensors' points (``interface.seats``) and
    their N_VA (``record.seats``).

    A relative topic name (the config's ``carbody/centre/imu``) is the root namespace's.

    ``custom_data``: the provenance of the comfort bag ``out_bag`` (see ``provenance``).
    ``keep``: other topics whose messages to keep as read (``record.kept``), in the same
    pass over the bag (chunks hold every topic, so a second pass would read it all again).
    """
    # a seat's sensors are points too: a topic already evaluated is that point (interface.seats)
    seats = seat_points(topics, points, estimator.seats)
    given = list(points)          # the points per-point mountings are given for, in order
    topics = [resolve(t) for t in seats.topics]   # a relative name is under / in a bag
    points = seats.points
    bag = open_bag(path)
    record = ComfortRecord(list(points))
    record.seat_points = seats.roles
    record.provenance = custom_data_of(bag)
    problems: list[str] = []
    chosen = _choose_topics(bag, topics, points, problems)
    ride, judge = ride_judge(estimator, bag.topics, f'bag {bag.path}')
    record.sources = ride.sources
    extra = [t for t in [*ride.topics, *keep] if t in bag.topics and t not in chosen]
    extra = list(dict.fromkeys(extra))
    record.points = list(chosen.values())
    record.topics = {point: topic for topic, point in chosen.items()}
    monitor = estimator.monitor(list(chosen.values()), seats.backrests, given, judge)
    decoders = {t: ImuDecoder(t) for t in chosen}
    clocks = {t: StampChoice(estimator.stamps, t) for t in chosen}
    pending: dict[str, list] = {t: [] for t in chosen}
    with interrupts.held():     # raised by the reading's first check, with the outputs open
        writer = BagWriter(out_bag, custom_data=custom_data) if out_bag is not None else None
        outputs = ComfortOutputs(writer, list(chosen.values()), estimator.block_duration,
                                 histories=monitor.histories(), seats=seats.roles,
                                 track=ride.track) if writer else None
    counts = dict.fromkeys(chosen, 0)
    spans: list[tuple[int, int]] = []       # first and last stamp of each decoded batch

    def drain(topic: str, final: bool = False) -> None:
        for encoding, raw, times in _runs(pending[topic]):
            header, values, good, found = decoders[topic].decode_rows(raw, encoding)
            problems.extend(found)
            step(topic, *clocks[topic].add(header[good], times[good], values[good]))
        pending[topic] = []
        if final:
            step(topic, *clocks[topic].finish())

    def step(topic: str, stamps: np.ndarray, values: np.ndarray) -> None:
        if len(stamps):
            spans.append((int(stamps.min()), int(stamps.max())))
        with interrupts.held():     # a step is never left half-way: its state is reused
            record.add(monitor.step(chosen[topic], stamps, values))
    try:
        try:
            # each batch read (decompressed, parsed) with signals held: raised by the check
            for topic, payloads, times, encoding in interrupts.held_items(
                    iter_batches(bag, list(chosen) + extra)):
                interrupts.check()
                if topic not in chosen:
                    if topic in ride.topics:    # the speed and positions, as they come
                        with interrupts.held():     # the track is never left half-fed
                            ride.add(topic, payloads, encoding)
                            record.add(monitor.release())
                    if topic in keep:           # read along, kept as they are
                        record.kept.setdefault(topic, []).extend(payloads)
                    continue
                queue = pending[topic]
                queue.append((encoding, payloads, times))
                counts[topic] += len(payloads)
                if sum(len(p) for _, p, _ in queue) >= batch:
                    drain(topic)
        except KeyboardInterrupt as exc:     # evaluate what was read, keep the outputs
            record.interrupted = interrupts.signum(exc)
        # from here a signal is held: what was read is evaluated and written first
        with interrupts.held():
            ride.finish()
            end_of_input(judge)
            for topic in chosen:
                drain(topic, final=True)
            record.add(monitor.finish())
            if outputs and writer:
                # topics are read in batches of their own, so the points' updates arrive out
                # of step: write them in block order, every point of a block together (in
                # batches, so that no list of the whole run's objects is ever built)
                for series, add in ((record.updates, outputs.add),
                                    (record.continuous, lambda c: outputs.add((), c))):
                    ordered = series.in_stamp_order()
                    while rows := list(itertools.islice(ordered, OUTPUT_BATCH)):
                        add(rows)
                outputs.flush()
                add_summary(writer, monitor)
    finally:
        with interrupts.held():
            if writer:
                writer.close()
                record.messages_written = writer.count
                problems += closing(writer)
    record.interrupted = record.interrupted or interrupts.take()
    if spans:
        record.duration = (max(s[1] for s in spans) - min(s[0] for s in spans)) / NS
    if not any(counts.values()) and not record.interrupted:   # a Ctrl-C is no data error
        raise BagError(f"bag {bag.path}: no messages on the IMU topics {', '.join(chosen)}"
                       + ('; ' + '; '.join(bag.warnings) if bag.warnings else ''))
    for topic, n in counts.items():
        if n == 0:
            problems.append(f'{topic}: no messages')
    record.warnings = bag.warnings + problems + ride.problems + \
        [c.note for c in clocks.values() if c.note]
    record.first_stamp = min(s[0] for s in spans) if spans else None
    record.track = ride.track
    conclude(record, monitor, estimator)
    conclude_running(record, monitor, judge, estimator)
    record.counts = counts
    record.truncated = bag.truncated
    record.formats = bag.formats
    return record


def ride_judge(estimator: EstimatorSettings, topics: dict[str, str], where: str):
    """
    Return the reader of the ride's sources among ``topics`` (topic -> type), and the judge.

    ``--running speed`` without a speed source is refused (``BagError``, one line).
    """
    sources = choose(topics, estimator.speed_topic, estimator.gnss_topic, where)
    if estimator.running == 'speed' and not sources:
        raise BagError(f'{where}: --running speed needs a speed source, and it has none (no '
                       'TwistStamped, TwistWithCovarianceStamped, Odometry or NavSatFix '
                       'topic; --running auto takes standstills from the vibration)')
    ride = RideReader(sources)
    judge = make_judge(estimator.running, ride.track, bool(sources), estimator.min_speed)
    return ride, judge


def _runs(queue: list[tuple[str, list, list]]):
    """Join queued batches into runs of one encoding, in order, with their log times."""
    run_encoding: str | None = None
    run: list[bytes] = []
    times: list[np.ndarray] = []
    for encoding, payloads, log in queue:
        if encoding != run_encoding and run:
            yield run_encoding, run, np.concatenate(times)
            run, times = [], []
        run_encoding = encoding
        run.extend(payloads)
        times.append(np.asarray(log, np.int64))
    if run:
        yield run_encoding, run, np.concatenate(times)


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

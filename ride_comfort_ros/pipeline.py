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
import itertools
from pathlib import Path
import sys
from typing import Callable, Sequence

import numpy as np

from . import interrupts, provenance
from .bag import BagWriter, DEFAULT_COMPRESSION
from .bag_reader import BagMessages, custom_data as custom_data_of, iter_batches, open_bag
from .diagnostics import point_status
from .errors import BagError
from .estimator import (BlockCollator, CC_STEP, ComfortMonitor, ComfortUpdate,
                        ContinuousComfort, DataIncident, MOUNTING_WINDOW, RATE_WINDOW,
                        SETTLE_TIME, StepResult)
from .imu import imu_samples
from .messages import (cc_message, comfort_message, diagnostics_message, float64_message,
                       ImuDecoder, ImuEncoder, predicted_message, speed_message, speed_stamps,
                       TrackEncoder)
from .mounting import MountingSpec
from .series import ContinuousSeries, UpdateSeries
from .simulation import TrackVehicleSimulation
from .spectra import WelchSpectrum
from .spectral import predict
from .stamps import StampChoice
from .topics import (CC_TOPIC, COMFORT_TOPIC, DIAGNOSTICS_TOPIC, DIAGNOSTICS_TYPE, FLOAT64_TYPE,
                     imu_topic, IMU_TYPE, JOINT_STATE_TYPE, point_comfort_topic, PREDICTED_TOPIC,
                     SPEED_TOPIC, SPEED_TYPE, TRACK_TOPIC)
from .track import OMEGA_C, OMEGA_R
from .vehicle import POINT_NAMES
from .vehicle_parameters import VehicleParameters

NS = 1_000_000_000
START_NS = 1_000 * NS        # simulated runs start at t = 1000 s (a valid ROS time, not 0)
OUTPUT_BATCH = 4096          # replay's outputs are written this many rows at a time
SUMMARY_KEYS = ('n_mv_en12299', 'n_mv_vertical_en12299', 'n_mv_gaussian', 'a_p95',
                'valid_blocks', 'sample_rate', 'mounting')


@dataclass
class ComfortRecord:
    """Everything the estimator produced over a run."""

    points: list[str]
    # the rolling series as columns: a day of three points is ~15 MB, not ~125 MB of objects
    updates: UpdateSeries = field(default_factory=UpdateSeries)
    incidents: list[DataIncident] = field(default_factory=list)
    continuous: ContinuousSeries = field(default_factory=ContinuousSeries)
    warnings: list[str] = field(default_factory=list)
    summary: dict[str, dict] = field(default_factory=dict)      # key -> point -> value
    periods: dict[str, list[dict]] = field(default_factory=dict)   # point -> its periods
    counts: dict[str, int] = field(default_factory=dict)        # messages read per topic
    truncated: bool = False
    formats: list[str] = field(default_factory=list)            # storage of each bag file
    interrupted: int = 0            # the signal that stopped the run early (0: it ran out)
    duration: float = 0.0           # seconds simulated or read (stamps)
    messages_written: int = 0       # into the output bag
    provenance: dict[str, str] = field(default_factory=dict)   # the read bag's custom_data
    # point -> Welch PSD of its carbody-frame specific force at the rate used longest
    # (only with EstimatorSettings.spectrum_segment)
    spectra: dict[str, WelchSpectrum] = field(default_factory=dict)
    kept: dict[str, list[bytes]] = field(default_factory=dict)  # replay(keep=...): payloads
    reasons: dict[str, str] = field(default_factory=dict)      # point -> why it has no value

    def add(self, result: StepResult) -> None:
        self.updates.extend(result.updates)
        self.incidents += result.incidents
        self.continuous.extend(result.continuous)


class ComfortOutputs:
    """Writes the estimator's outputs to a bag: /comfort/n_mv and /cc, per point, /diagnostics."""

    def __init__(self, writer: BagWriter, points: Sequence[str], block_duration: float = 5.0):
        self.writer = writer
        self.points = list(points)
        writer.add_topic(COMFORT_TOPIC, JOINT_STATE_TYPE)
        writer.add_topic(CC_TOPIC, JOINT_STATE_TYPE)
        writer.add_topic(DIAGNOSTICS_TOPIC, DIAGNOSTICS_TYPE)
        for p in self.points:
            writer.add_topic(point_comfort_topic(p), FLOAT64_TYPE)
        self.collator = BlockCollator(self.points, block_duration)
        self.cc_collator = BlockCollator(self.points, CC_STEP)
        self._latest: dict[str, ComfortUpdate] = {}

    def add(self, updates: Sequence[ComfortUpdate],
            continuous: Sequence[ContinuousComfort] = ()) -> None:
        for u in updates:
            self.writer.write(point_comfort_topic(u.point), u.stamp_ns,
                              float64_message(u.n_mv_en12299))
        self._write(self.collator.add(list(updates)))
        for stamp, latest in self.cc_collator.add(list(continuous)):
            self.writer.write(CC_TOPIC, stamp, cc_message(stamp, latest))

    def flush(self) -> None:
        self._write(self.collator.flush())
        for stamp, latest in self.cc_collator.flush():
            self.writer.write(CC_TOPIC, stamp, cc_message(stamp, latest))

    def _write(self, blocks: list[tuple[int, list[ComfortUpdate]]]) -> None:
        for stamp, block in blocks:
            self.writer.write(COMFORT_TOPIC, stamp, comfort_message(stamp, block))
            # a message holds only its stamp's updates; the status is each point's latest
            self._latest.update((u.point, u) for u in block)
            self.writer.write(DIAGNOSTICS_TOPIC, stamp, diagnostics_message(
                stamp, [point_status(p, self._latest.get(p)) for p in self.points]))


def _progress(done: float, total: float, width: int = 40) -> None:
    if not sys.stderr.isatty():
        return
    filled = int(width * done / total) if total else width
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done:7.1f} / "
                     f'{total:g} s simulated')
    if done >= total:
        sys.stderr.write('\n')
    sys.stderr.flush()


@dataclass(frozen=True)
class EstimatorSettings:
    """How the estimator runs: rate (None = from the stamps), weighting, blocks, mountings."""

    sample_rate: float | None = None
    weighting: str = 'en12299'
    block_duration: float = 5.0
    evaluation_blocks: int = 60
    mountings: tuple[MountingSpec, ...] = ()       # per point, or one for all; () = auto
    spectrum_segment: float | None = None          # s: keep measured spectra (the report)
    units: str = 'auto'                            # of the IMU samples: auto, m/s2 or g
    stamps: str = 'auto'                           # which time stamps them: auto, header, log

    def monitor(self, points: Sequence[str]) -> ComfortMonitor:
        specs = list(self.mountings) * len(points) if len(self.mountings) == 1 \
            else list(self.mountings)
        return ComfortMonitor(list(points), self.sample_rate, self.weighting,
                              self.block_duration, self.evaluation_blocks,
                              dict(zip(points, specs)), self.spectrum_segment, self.units)


def simulate(vehicle: VehicleParameters, speed: float, duration: float,
             roughness: float, seed: int, sample_rate: float, out: Path,
             estimator: EstimatorSettings = EstimatorSettings(), chunk_seconds: float = 1.0,
             progress: Callable[[float, float], None] = _progress,
             compression: str = DEFAULT_COMPRESSION, custom_data: dict[str, str] | None = None,
             force: bool = False) -> ComfortRecord:
    """
    Run track -> vehicle -> IMU -> estimator at ``speed`` (m/s), recording to ``out``.

    The estimator runs as it would on the recorded bag (``replay`` gives the same numbers).
    SIGINT/SIGTERM (``interrupts.Interrupted``) ends the run early: what was simulated is
    evaluated, the bag closed, and ``record.interrupted`` says which signal it was.
    """
    sim = TrackVehicleSimulation(vehicle, speed, roughness, seed, sample_rate, START_NS)
    points = list(POINT_NAMES)
    monitor = estimator.monitor(points)
    record = ComfortRecord(points)
    predicted = predict(sim.model, speed, roughness, estimator.weighting).n_mv[0, 0]
    encoders = [ImuEncoder(p) for p in points]
    track = TrackEncoder()
    total = int(round(duration * sample_rate))
    chunk = max(1, int(round(chunk_seconds * sample_rate)))
    with BagWriter(out, compression, custom_data, force, '--out') as writer:
        for p in points:
            writer.add_topic(imu_topic(p), IMU_TYPE)      # offered as the simulator node does
        writer.add_topic(TRACK_TOPIC, JOINT_STATE_TYPE)
        writer.add_topic(PREDICTED_TOPIC, JOINT_STATE_TYPE, transient_local=True)
        writer.add_topic(SPEED_TOPIC, SPEED_TYPE)
        outputs = ComfortOutputs(writer, points, estimator.block_duration)
        writer.write(PREDICTED_TOPIC, START_NS, predicted_message(START_NS, points, predicted))
        done = 0
        try:
            while done < total:
                interrupts.check()
                n = min(chunk, total - done)
                c = sim.step(n)
                for i, p in enumerate(points):
                    samples = imu_samples(c.carbody, i)
                    rows = encoders[i].encode(c.stamps_ns, samples)
                    writer.write_rows(imu_topic(p), c.stamps_ns, rows)
                    with interrupts.held():     # a step is never left half-way
                        result = monitor.step(p, c.stamps_ns, samples.linear_acceleration)
                    record.add(result)
                    outputs.add(result.updates, result.continuous)
                writer.write_rows(TRACK_TOPIC, c.stamps_ns,
                                  track.encode(c.stamps_ns, c.irregularity, c.irregularity_rate))
                for stamp in speed_stamps(c.stamps_ns, START_NS):
                    writer.write(SPEED_TOPIC, stamp, speed_message(stamp, sim.speed))
                done += n
                progress(done / sample_rate, duration)
        except KeyboardInterrupt as exc:     # evaluate and close what was simulated
            record.interrupted = interrupts.signum(exc)
        record.duration = done / sample_rate
        # from here a signal is held: the evaluation and the bag are completed first
        with interrupts.held():
            result = monitor.finish()
            record.add(result)
            outputs.add(sorted(result.updates, key=lambda u: (u.stamp_ns, u.point)),
                        sorted(result.continuous, key=lambda c: (c.stamp_ns, c.point)))
            outputs.flush()
            _add_summary(writer, monitor, predicted=dict(zip(points, map(float, predicted))))
            writer.close()
    record.interrupted = record.interrupted or interrupts.take()
    record.messages_written = writer.count
    _conclude(record, monitor, estimator)
    record.warnings += _closing(writer)
    record.summary['predicted'] = dict(zip(points, map(float, predicted)))
    return record


def _closing(writer: BagWriter) -> list[str]:
    """Warn when the output bag could only be closed after a failed write."""
    if writer.ending == 'complete':
        return []
    return [f'bag {writer.path}: closed after a failed write ({writer.ending}); it holds the '
            f'{writer.count} messages written before']


def _conclude(record: ComfortRecord, monitor: ComfortMonitor,
              estimator: EstimatorSettings) -> None:
    """Whole-record summary per point, and a warning for every null and short record."""
    record.summary = _summary(monitor)
    record.spectra = measured_spectra(monitor)
    # every point's periods from the record's first valid block: one grid for all points
    firsts = [f for est in monitor.estimators.values()
              if (f := est.first_valid_block_start()) is not None]
    record.periods = {p: est.periods(min(firsts)) for p, est in monitor.estimators.items()} \
        if firsts else {}
    notes: list[str] = []
    for p, est in monitor.estimators.items():
        notes += est.notes
        valid = record.summary['valid_blocks'][p]
        if est.refusal:
            record.reasons[p] = est.refusal         # said in its notes already
        else:
            notes += _explain(p, valid, est, estimator)
            if valid == 0:
                record.reasons[p] = _no_block_reason(est, estimator)
    record.warnings += notes + [str(i) for i in record.incidents]


def no_value(record: ComfortRecord) -> str:
    """Why no point has any value ('' when one has): the reasons of every point."""
    if not record.points or any(p not in record.reasons for p in record.points):
        return ''
    return '; '.join(f'{p}: {record.reasons[p]}' for p in record.points)


def measured_spectra(monitor: ComfortMonitor) -> dict[str, WelchSpectrum]:
    """Point -> its measured spectrum at the rate it was sampled at longest (with spectra on)."""
    return {p: max(est.spectra.values(), key=lambda s: s.segments)
            for p, est in monitor.estimators.items() if est.spectra}


def _summary(monitor: ComfortMonitor) -> dict[str, dict]:
    """Whole-record values: key -> point -> value (what ``replay --json`` reports)."""
    per_point = {p: est.record_summary() for p, est in monitor.estimators.items()}
    return {key: {p: s[key] for p, s in per_point.items()} for key in SUMMARY_KEYS}


def _add_summary(writer: BagWriter, monitor: ComfortMonitor, **extra: dict) -> None:
    """Put the whole-record summary (and ``extra`` keys) into the bag's provenance."""
    if writer.custom_data:
        writer.custom_data.update(provenance.summary_entry({**_summary(monitor), **extra}))


def _explain(point: str, valid: int, est, estimator: EstimatorSettings) -> list[str]:
    """Why a point has no value, or a value that is not yet an EN 12299 N_MV."""
    period = estimator.evaluation_blocks
    if valid >= period:
        return []
    if valid == 0:
        return [f'{point}: no_valid_block: no valid {estimator.block_duration:g}-s block, '
                f'so every value is null; {_no_block_reason(est, estimator)}']
    return [f'{point}: short_record: {valid} valid {estimator.block_duration:g}-s blocks of '
            f'the {period} an evaluation period needs; the values are not an EN 12299 '
            'N_MV (5-min evaluation period)']


def _no_block_reason(est, estimator: EstimatorSettings) -> str:
    """Why a point that was not refused has no valid block."""
    if est.rate is None:
        return 'no sample rate could be measured'
    need = (estimator.block_duration + SETTLE_TIME
            + (RATE_WINDOW if estimator.sample_rate is None else 0.0))
    wait = f'{MOUNTING_WINDOW:g} s for the mounting, ' if est.mounting_spec.auto else ''
    return (f'every block was excluded (see the incidents) or the record is too short: '
            f'the first valid block needs {wait}about {need:g} s of clean data')


def replay(path: Path, topics: Sequence[str], points: Sequence[str],
           estimator: EstimatorSettings = EstimatorSettings(), out_bag: Path | None = None,
           batch: int = 20000, custom_data: dict[str, str] | None = None,
           keep: Sequence[str] = ()) -> ComfortRecord:
    """
    Evaluate the Imu topics of a recorded bag; ``topics[i]`` is carbody point ``points[i]``.

    ``custom_data``: the provenance of the comfort bag ``out_bag`` (see ``provenance``).
    ``keep``: other topics whose messages to keep as read (``record.kept``), in the same
    pass over the bag (chunks hold every topic, so a second pass would read it all again).
    """
    bag = open_bag(path)
    record = ComfortRecord(list(points))
    record.provenance = custom_data_of(bag)
    problems: list[str] = []
    chosen = _choose_topics(bag, topics, points, problems)
    extra = [t for t in keep if t in bag.topics and t not in chosen]
    record.points = list(chosen.values())
    monitor = estimator.monitor(list(chosen.values()))
    decoders = {t: ImuDecoder(t) for t in chosen}
    clocks = {t: StampChoice(estimator.stamps, t) for t in chosen}
    pending: dict[str, list] = {t: [] for t in chosen}
    with interrupts.held():     # raised by the reading's first check, with the outputs open
        writer = BagWriter(out_bag, custom_data=custom_data) if out_bag is not None else None
        outputs = ComfortOutputs(writer, list(chosen.values()), estimator.block_duration) \
            if writer else None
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
            for topic, payloads, times, encoding in iter_batches(bag, list(chosen) + extra):
                interrupts.check()
                if topic not in chosen:          # read along, kept as they are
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
                _add_summary(writer, monitor)
    finally:
        with interrupts.held():
            if writer:
                writer.close()
                record.messages_written = writer.count
                problems += _closing(writer)
    record.interrupted = record.interrupted or interrupts.take()
    if spans:
        record.duration = (max(s[1] for s in spans) - min(s[0] for s in spans)) / NS
    if not any(counts.values()) and not record.interrupted:   # a Ctrl-C is no data error
        raise BagError(f"bag {bag.path}: no messages on the IMU topics {', '.join(chosen)}"
                       + ('; ' + '; '.join(bag.warnings) if bag.warnings else ''))
    for topic, n in counts.items():
        if n == 0:
            problems.append(f'{topic}: no messages')
    record.warnings = bag.warnings + problems + [c.note for c in clocks.values() if c.note]
    _conclude(record, monitor, estimator)
    record.counts = counts
    record.truncated = bag.truncated
    record.formats = bag.formats
    return record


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


def ride_spectra(vehicle: VehicleParameters, speed: float, roughness: float, seed: int,
                 durations: Sequence[float], sample_rate: float = 500.0,
                 segment: float | None = None, noise: float = 0.0,
                 track_shape: tuple[float, float] | None = None) -> dict[float, dict]:
    """
    Return the estimator's spectra of a simulated ride, without a bag: duration -> spectra.

    Track -> vehicle -> IMU -> the estimator's intake (rate from the stamps, mounting from
    the first 120 s, resampler) with spectra on, as ``replay`` runs it on the bag that
    ``simulate`` would write (``test_identify.py`` checks the two agree); one ride, its
    first ``d`` seconds for every ``d`` in ``durations``. ``speed`` in m/s. ``noise``: rms
    (m/s^2) of white sensor noise added to each axis of each IMU (seeded by ``seed``).
    ``track_shape``: the track spectrum's corners (Omega_c, Omega_r), rad/m; ORE B176's
    if None.
    """
    from .identification import SEGMENT
    omega_c, omega_r = (OMEGA_C, OMEGA_R) if track_shape is None else track_shape
    sim = TrackVehicleSimulation(vehicle, speed, roughness, seed, sample_rate, START_NS,
                                 (float(omega_c), float(omega_r)))
    points = list(POINT_NAMES)
    monitors = {d: ComfortMonitor(points, spectrum_segment=segment or SEGMENT)
                for d in durations}
    out: dict[float, dict] = {}
    rng = np.random.default_rng([seed, 12299])
    done, chunk = 0, int(10 * sample_rate)
    while monitors:
        c = sim.step(chunk)
        done += chunk
        forces = [imu_samples(c.carbody, i).linear_acceleration
                  + (rng.normal(0.0, noise, (chunk, 3)) if noise else 0.0)
                  for i in range(len(points))]
        for d, monitor in list(monitors.items()):
            keep = min(chunk, int(round(d * sample_rate)) - (done - chunk))
            for p, force in zip(points, forces):
                monitor.step(p, c.stamps_ns[:keep], force[:keep])
            if keep < chunk or done >= d * sample_rate:
                monitor.finish()
                out[d] = measured_spectra(monitor)
                del monitors[d]
    return out

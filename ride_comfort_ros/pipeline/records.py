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
What a run gives: the record of the estimator's outputs, its settings, its written outputs.

``simulate`` and ``replay`` both fill a ``ComfortRecord`` and write the estimator's outputs
through ``ComfortOutputs``; ``conclude`` turns the record into its summary and warnings.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ..bags.writer import BagWriter
from ..comfort.complete_method import n_va_of_blocks
from ..comfort.estimator import (BlockCollator, CC_STEP, ComfortMonitor, ComfortUpdate,
                                 ContinuousComfort, DataIncident, MOUNTING_WINDOW, RATE_WINDOW,
                                 SETTLE_TIME, StepResult)
from ..comfort.history import BlockHistory, running_state, seat_periods
from ..comfort.mounting import MountingSpec
from ..comfort.periods import message_stamp, PeriodStream, PeriodValues
from ..comfort.seat_comfort import seat_streams, SeatUpdate
from ..comfort.series import ContinuousSeries, UpdateSeries
from ..comfort.spectra import WelchSpectrum
from ..comfort.standstill import Judge, RUNNING_FACTOR, VibrationRule
from ..comfort.vibration_dose import crest_warning
from ..interface import provenance
from ..interface.diagnostics import point_status, seat_status
from ..interface.messages import (cc_message, comfort_message, diagnostics_message,
                                  located_message, methods_message, named_period_values,
                                  point_cc_message, point_message, point_methods_message,
                                  seat_message)
from ..interface.seats import ROLES, Seat
from ..interface.topics import (CC_TOPIC, COMFORT_TOPIC, DIAGNOSTICS_TOPIC, DIAGNOSTICS_TYPE,
                                JOINT_STATE_TYPE, METHODS_TOPIC, point_cc_topic,
                                point_comfort_topic, point_located_topic, point_methods_topic,
                                seat_comfort_topic)
from ..ride.located import RideTrack
from ..ride.running import (describe, rule_of, running_summary, SPEED_CLASS_KMH,
                            VIBRATION_RULE)
from ..ride.speed import MIN_SPEED_KMH

NS = 1_000_000_000
START_NS = 1_000 * NS        # simulated runs start at t = 1000 s (a valid ROS time, not 0)
OUTPUT_BATCH = 4096          # replay's outputs are written this many rows at a time
SUMMARY_KEYS = ('n_mv_en12299', 'n_mv_vertical_en12299', 'n_mv_gaussian', 'a_p95',
                'valid_blocks', 'sample_rate', 'mounting', 'n_vd', 'iso2631', 'sperling_wz')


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
    topics: dict[str, str] = field(default_factory=dict)        # point -> the topic it read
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
    # seat name -> role (floor, seat, backrest) -> its point (replay with seats)
    seat_points: dict[str, dict[str, str]] = field(default_factory=dict)
    # seat name -> its topics, N_VA, the four P95, valid_blocks and periods (``conclude``)
    seats: dict[str, dict] = field(default_factory=dict)
    # the ride: where and how fast (None: no speed or GNSS source read), the sources read
    # (kind -> topic, type), and the ``running`` object (``ride.running.running_summary``)
    track: RideTrack | None = None
    sources: dict[str, dict[str, str]] = field(default_factory=dict)
    running: dict = field(default_factory=dict)
    first_stamp: int | None = None           # ns: the first IMU stamp evaluated
    histories: dict[str, BlockHistory] = field(default_factory=dict)   # point -> its blocks

    def add(self, result: StepResult) -> None:
        self.updates.extend(result.updates)
        self.incidents += result.incidents
        self.continuous.extend(result.continuous)


class ComfortOutputs:
    """
    Writes the estimator's outputs to a bag, as the node publishes them.

    /comfort/n_mv and /cc, per point, /comfort/methods (a ``PeriodStream`` over the points'
    ``histories``, each period when the update of its end block is written) and each
    point's part of /comfort/methods and /cc (``/comfort/<point>/methods``, ``/cc``),
    /comfort/seat/<name>/n_va per seat of ``seats`` (seat -> role -> point, whose three
    points are in ``histories``: a ``SeatStream`` each, an update when its block is
    written) and /diagnostics (per block, with each point's latest period and each seat's
    latest N_VA).
    """

    def __init__(self, writer: BagWriter, points: Sequence[str], block_duration: float = 5.0,
                 *, histories: dict[str, BlockHistory],
                 seats: dict[str, dict[str, str]] | None = None,
                 track: RideTrack | None = None):
        self.writer = writer
        self.points = list(points)
        # with a speed or GNSS source: each update's place, /comfort/<point>/located
        self.track = track
        self.histories = histories
        if track is not None:
            for p in self.points:
                writer.add_topic(point_located_topic(p), JOINT_STATE_TYPE)
        writer.add_topic(COMFORT_TOPIC, JOINT_STATE_TYPE)
        writer.add_topic(CC_TOPIC, JOINT_STATE_TYPE)
        writer.add_topic(METHODS_TOPIC, JOINT_STATE_TYPE)
        writer.add_topic(DIAGNOSTICS_TOPIC, DIAGNOSTICS_TYPE)
        for p in self.points:
            for topic in (point_comfort_topic, point_methods_topic, point_cc_topic):
                writer.add_topic(topic(p), JOINT_STATE_TYPE)
        self.collator = BlockCollator(self.points, block_duration)
        self.cc_collator = BlockCollator(self.points, CC_STEP)
        self.periods = PeriodStream({p: histories[p] for p in self.points})
        self._latest: dict[str, ComfortUpdate] = {}
        self._period: dict[str, PeriodValues] = {}
        self._unshown: list[PeriodValues] = []         # closed, not yet in a status
        chosen = {p: histories[p] for p in self.points}
        self.seats = seat_streams(seats or {}, chosen)
        # point -> the seats it is a sensor of (a floor may carry several)
        self._seats_of = {p: [n for n in self.seats if p in (seats or {})[n].values()]
                          for p in self.points}
        self._seat_latest: dict[str, SeatUpdate] = {}
        for name in self.seats:
            writer.add_topic(seat_comfort_topic(name), JOINT_STATE_TYPE)

    def add(self, updates: Sequence[ComfortUpdate],
            continuous: Sequence[ContinuousComfort] = ()) -> None:
        places = self.track.at([u.stamp_ns for u in updates]) if self.track is not None \
            and updates else None
        for i, u in enumerate(updates):
            self.writer.write(point_comfort_topic(u.point), u.stamp_ns, point_message(u))
            if places is not None:
                self.writer.write(point_located_topic(u.point), u.stamp_ns, located_message(
                    u, {k: float(v[i]) for k, v in places.items()},
                    running_state(self.histories[u.point].rows, u.stamp_ns)))
            # the history may hold the whole run: a period closes with the update of its
            # end block (whatever the batch), and the statuses from that block on show it
            self._write_periods(self.periods.add(u.point, u.stamp_ns))
            for name in self._seats_of[u.point]:
                self._write_seat(self.seats[name].add(u.stamp_ns))
        self._write(self.collator.add(list(updates)))
        self._write_cc(self.cc_collator.add(list(continuous)))

    def flush(self) -> None:
        self._write_periods(self.periods.finish())
        for stream in self.seats.values():
            self._write_seat(stream.finish())
        self._write(self.collator.flush())
        self._write_cc(self.cc_collator.flush())

    def _write_cc(self, seconds: list) -> None:
        for stamp, latest in seconds:
            self.writer.write(CC_TOPIC, stamp, cc_message(stamp, latest))
            for value in latest:
                self.writer.write(point_cc_topic(value.point), stamp,
                                  point_cc_message(stamp, value))

    def _write_periods(self, messages: list[list[PeriodValues]]) -> None:
        for periods in messages:
            self.writer.write(METHODS_TOPIC, message_stamp(periods), methods_message(periods))
            for period in periods:
                self.writer.write(point_methods_topic(period.point), period.end_ns,
                                  point_methods_message(period))
            self._unshown += periods

    def _write_seat(self, updates: list[SeatUpdate]) -> None:
        for u in updates:
            self.writer.write(seat_comfort_topic(u.seat), u.stamp_ns, seat_message(u))
            self._seat_latest[u.seat] = u

    def _write(self, blocks: list[tuple[int, list[ComfortUpdate]]]) -> None:
        for stamp, block in blocks:
            self.writer.write(COMFORT_TOPIC, stamp, comfort_message(stamp, block))
            # a message holds only its stamp's updates; the status is each point's latest
            self._latest.update((u.point, u) for u in block)
            # and its latest period closed by this block (a batch may close later ones too)
            shown = [p for p in self._unshown if p.end_ns <= stamp]
            self._period.update((p.point, p) for p in shown)
            self._unshown = [p for p in self._unshown if p.end_ns > stamp]
            self.writer.write(DIAGNOSTICS_TOPIC, stamp, diagnostics_message(
                stamp, [point_status(p, self._latest.get(p), period=self._period_items(p))
                        for p in self.points]
                + [seat_status(n, self._seat_latest.get(n)) for n in self.seats]))

    def _period_items(self, point: str) -> tuple[tuple[str, float], ...]:
        period = self._period.get(point)
        return named_period_values(period) if period is not None else ()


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
    methods: bool = True                           # False: N_MV and Cc only (bench baseline)
    seats: tuple[Seat, ...] = ()                   # N_VA's seats (replay adds their points)
    running: str = 'auto'                          # which blocks count: auto, speed, all
    min_speed: float = MIN_SPEED_KMH / 3.6         # m/s: the running threshold
    speed_topic: str = 'auto'                      # the speed source: auto, none or a topic
    gnss_topic: str = 'auto'                       # the NavSatFix topic: auto, none or one
    speed_class: float = SPEED_CLASS_KMH           # km/h: width of the speed classes

    def monitor(self, points: Sequence[str], backrests: frozenset[str] = frozenset(),
                given: Sequence[str] | None = None, judge: Judge | None = None
                ) -> ComfortMonitor:
        """
        Return the estimators of ``points``; a seat's ``backrests`` weight x with W_c.

        Per-point mountings belong to the ``given`` points in order (default ``points``):
        a point left out of ``points`` (its topic not in the bag) takes its mounting with
        it rather than passing it on to the next, and a point not given (a seat's own)
        is auto. One mounting for all reaches every point.
        """
        given = list(points) if given is None else list(given)
        specs = dict.fromkeys(points, self.mountings[0]) if len(self.mountings) == 1 \
            else dict(zip(given, self.mountings))
        return ComfortMonitor(list(points), self.sample_rate, self.weighting,
                              self.block_duration, self.evaluation_blocks,
                              {p: specs[p] for p in points if p in specs},
                              self.spectrum_segment, self.units, self.methods,
                              frozenset(backrests), judge)


def closing(writer: BagWriter) -> list[str]:
    """Warn when the output bag could only be closed after a failed write."""
    if writer.ending == 'complete':
        return []
    return [f'bag {writer.path}: closed after a failed write ({writer.ending}); it holds the '
            f'{writer.count} messages written before']


def conclude(record: ComfortRecord, monitor: ComfortMonitor,
             estimator: EstimatorSettings) -> None:
    """Whole-record summary per point, and a warning for every null and short record."""
    record.summary = _summary(monitor)
    record.histories = monitor.histories()
    record.spectra = measured_spectra(monitor)
    # every point's periods from the record's first valid block: one grid for all points
    firsts = [f for est in monitor.estimators.values()
              if (f := est.first_valid_block_start()) is not None]
    record.periods = {p: est.periods(min(firsts)) for p, est in monitor.estimators.items()} \
        if firsts else {}
    notes = _seats(record, monitor, estimator, min(firsts) if firsts else None)
    for p, est in monitor.estimators.items():
        notes += est.notes
        crest = record.summary['iso2631'][p]['crest_factor']
        notes += [w for axis, factor in crest.items() if (w := crest_warning(p, axis, factor))]
        valid = record.summary['valid_blocks'][p]
        if est.refusal:
            record.reasons[p] = est.refusal         # said in its notes already
        else:
            notes += _explain(p, valid, est, estimator)
            if valid == 0:
                record.reasons[p] = _no_block_reason(est, estimator)
    record.warnings += notes + [str(i) for i in record.incidents]


def conclude_running(record: ComfortRecord, monitor: ComfortMonitor, judge: Judge | None,
                     estimator: EstimatorSettings) -> None:
    """
    Fill ``record.running`` (the JSON's ``running`` object) and warn of what it says.

    The vibration rule's exclusions are a warning that names the rule (a guess from the
    signal, to be checked); the speed rule's are said in the ``running`` lines. The GNSS
    fixes dropped are a warning.
    """
    first = next(iter(monitor.estimators.values()), None)
    block_ns = first.block_ns if first is not None else int(estimator.block_duration * NS)
    rule = rule_of(judge)
    record.running = {**running_summary(monitor.histories(), block_ns, rule, record.track,
                                        record.first_stamp, estimator.min_speed,
                                        estimator.speed_class),
                      'mode': estimator.running,
                      'sources': {k: {'topic': s['topic'], 'type': s['type']}
                                  for k, s in record.sources.items()}}
    track = record.track
    if track is not None and 'gnss' in record.sources:
        dropped = {k: v for k, v in track.screen.dropped.items() if v}
        record.running['gnss'] = {'accepted': track.screen.accepted, 'dropped': dropped}
        if dropped:
            record.warnings.append(
                f"gnss {record.sources['gnss']['topic']}: {sum(dropped.values())} fix(es) "
                f"dropped ({', '.join(f'{k} {v}' for k, v in dropped.items())}); "
                f'{track.screen.accepted} kept')
    vibration = judge if isinstance(judge, VibrationRule) else \
        getattr(judge, 'vibration', None)
    if rule == 'vibration' and vibration is not None:
        record.running['vibration'] = {'applies': dict(vibration.applies)}
        if vibration.applies and not any(vibration.applies.values()):
            record.warnings.append(
                'running: no speed source, and the vibration rule could not tell a stop '
                'from the ride on any point (the median second is not '
                f'{RUNNING_FACTOR:g}x the quietest: a record without a stop, or one that '
                'mostly stands); every block counted, stops too if there are any')
    if rule == 'vibration' and record.running['excluded']:
        record.warnings += [f'running: no speed source, so standstills were taken from the '
                            f'vibration ({VIBRATION_RULE}): {line}'
                            for line in describe(record.running)]
    if estimator.running == 'auto' and record.sources and rule == 'vibration':
        record.warnings.append('running: the speed source had no usable sample, so '
                               'standstills were taken from the vibration')


def _seats(record: ComfortRecord, monitor: ComfortMonitor, estimator: EstimatorSettings,
           origin: int | None) -> list[str]:
    """Fill ``record.seats``: each seat's N_VA over the blocks its three points share."""
    notes = []
    for seat in estimator.seats:
        points = record.seat_points.get(seat.name, {})
        topics = {role: seat.topic(role) for role in ROLES}
        missing = [r for r in ROLES if points.get(r) not in monitor.estimators]
        values = n_va_of_blocks(*[BlockHistory(1, 1).rows] * 3)    # no rows: null
        periods: list[dict] = []
        if not missing:
            floor, pan, back = (monitor.estimators[points[r]].history for r in ROLES)
            values = n_va_of_blocks(floor.rows, pan.rows, back.rows)
            if origin is not None:
                periods = seat_periods(floor.rows, pan.rows, back.rows, origin, floor.block_ns,
                                       floor.evaluation_blocks)
        record.seats[seat.name] = {**topics, 'points': dict(points), **values,
                                   'periods': periods}
        valid, period = values['valid_blocks'], estimator.evaluation_blocks
        if missing:
            notes.append(f'seat {seat.name}: no N_VA: its {missing[0]} topic '
                         f'{topics[missing[0]]} is not in the bag')
        elif valid == 0:
            notes.append(f'seat {seat.name}: no_valid_block: no {estimator.block_duration:g}-s '
                         'block valid on all three of its sensors, so N_VA is null')
        elif valid < period:
            notes.append(f'seat {seat.name}: short_record: {valid} blocks valid on all three '
                         f'sensors of the {period} an evaluation period needs; the value is '
                         'not an EN 12299 N_VA (5-min evaluation period)')
    return notes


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


def add_summary(writer: BagWriter, monitor: ComfortMonitor, **extra: dict) -> None:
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


def located_seconds(record, bag: str, key: str, vehicle, run) -> dict[str, list]:
    """
    Return the bag's Cc seconds with where they were (``located/``'s columns; {}: no GNSS).

    One per point and Cc second: its stamp, lat, lon, distance, speed, whether the
    vehicle ran over it (the running rule's verdict of its block), Cc and the point's
    rolling N_MV then.
    """
    track = record.track
    if track is None or not len(track.fixes):
        return {}
    cc = record.continuous
    stamps = cc.column('stamp_ns')
    at = track.at(stamps)
    points = [cc.names[i] for i in cc.column('point')]
    values = cc.column('cc')
    block_ns = int(record.histories[points[0]].block_ns) if points else 1
    running = np.zeros(len(stamps), bool)
    n_mv = np.full(len(stamps), np.nan)
    for point in set(points):
        mine = np.array([p == point for p in points])
        history = record.histories[point].rows
        ends = history['end_ns']
        # the block holding each second (its end is the next multiple of the block)
        block_end = -(-stamps[mine] // block_ns) * block_ns
        k = np.searchsorted(ends, block_end)
        found = (k < len(ends)) & (ends[np.clip(k, 0, len(ends) - 1)] == block_end) \
            if len(ends) else np.zeros(mine.sum(), bool)
        kk = np.clip(k, 0, max(len(ends) - 1, 0))
        running[mine] = found & (history['excluded'][kk] == 0) if len(ends) else False
        updates = record.updates
        u_stamps = updates.column('stamp_ns', point)
        u_n_mv = updates.column('n_mv_en12299', point)
        order = np.argsort(u_stamps, kind='stable')
        j = np.searchsorted(u_stamps[order], stamps[mine], 'right') - 1
        got = np.full(mine.sum(), np.nan)
        ok = j >= 0
        got[ok] = u_n_mv[order][j[ok]]
        n_mv[mine] = got
    return {'content_key': [key] * len(stamps), 'bag': [bag] * len(stamps),
            'vehicle': [vehicle] * len(stamps), 'run': [run] * len(stamps), 'point': points,
            'stamp_ns': stamps.tolist(), 'lat': _nulls(at['lat']), 'lon': _nulls(at['lon']),
            'distance_m': _nulls(at['distance_m']), 'speed_kmh': _nulls(at['speed_kmh']),
            'running': running.tolist(), 'cc_x': _nulls(values[:, 0]),
            'cc_y': _nulls(values[:, 1]), 'cc_z': _nulls(values[:, 2]), 'n_mv': _nulls(n_mv)}


def _nulls(values) -> list:
    return [float(v) if v == v else None for v in np.asarray(values, float).tolist()]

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
The vehicle's speed over time, and the speed rule: whether it ran over a block.

A block counts only while the vehicle runs: above ``min_speed`` over the whole block
(``MIN_SPEED_KMH`` by default). The speed is known at its samples (a speed topic, odometry,
or GNSS fixes differentiated); between them it is taken as linear, and where samples are
far apart the vehicle's physics bounds it: no train changes speed faster than
``SPEED_CHANGE`` m/s^2 (emergency braking of passenger trains is 1.2-1.5 m/s^2), so after a
sample of v it still runs at least v - a t for t seconds. The verdict of a block [s, e):

* ``STANDSTILL`` when the speed, linear between samples, is below ``min_speed`` anywhere in
  it (a sample in it is below, or the line between two is at s or e);
* ``RUNNING`` when the lowest speed physics allows from the samples (the lower envelope
  max(v_i - a |t - t_i|) of neighbouring samples) stays at or above ``min_speed``;
* ``NO_SPEED`` otherwise: the samples are too far apart (or missing) to tell; the block
  does not count (a GNSS outage longer than ~2 (v - v_min) / a: 50 s at 200 km/h).

A block is judged when the speed reaches its end, when ``SPEED_WAIT`` s of IMU data have
passed its end without that (a stalled source: the node's outputs do not wait for ever),
or at the end of the input. ``MIN_SPEED_KMH`` = 10 km/h: a standing vehicle's GNSS speed
is below ~3 km/h (``gnss``), and below 10 km/h a passenger train is entering or leaving a
platform or shunting, not running on the line that EN 12299 evaluates.
"""

from __future__ import annotations

import math

import numpy as np

from ..comfort.columns import GrowingTable
from ..comfort.standstill import NO_SPEED, RUNNING, STANDSTILL

NS = 1_000_000_000
MIN_SPEED_KMH = 10.0          # km/h: the default running threshold (see above)
SPEED_CHANGE = 2.0            # m/s^2: above any passenger train's braking or acceleration
SPEED_WAIT = 10.0             # s of IMU data past a block's end before it is judged anyway


class SpeedSeries:
    """
    Speed samples (stamp ns, m/s) in stamp order, with the distance (m) travelled to each.

    A sample not after the last, or not a speed (NaN, negative), is dropped and counted.
    The distance is the speed integrated (trapezoids) from the first sample, kept as a
    column as the samples come, so a query costs a search, not a pass over the ride.
    """

    def __init__(self) -> None:
        self._table = GrowingTable([('stamp_ns', 'i8'), ('speed', 'f8'), ('distance', 'f8')])
        self.dropped = 0          # not finite, negative, or not after the last sample

    def add(self, stamps_ns, speeds) -> None:
        t = np.asarray(stamps_ns, np.int64)
        v = np.asarray(speeds, float)
        good = np.isfinite(v) & (v >= 0)
        keep = np.zeros(len(t), bool)
        if good.any():
            tg = t[good]
            last = self.newest
            # each kept after every earlier one: after the running maximum before it (a
            # sample dropped for being early was below that maximum already)
            before = np.maximum.accumulate(np.concatenate(
                [[np.iinfo(np.int64).min if last is None else last], tg[:-1]]))
            keep[np.flatnonzero(good)] = tg > before
        self.dropped += int(len(t) - keep.sum())
        if keep.any():
            rows = np.empty(int(keep.sum()), dtype=self._table.rows.dtype)
            rows['stamp_ns'], rows['speed'] = t[keep], v[keep]
            old = self._table.rows
            t0, v0, d0 = (int(old['stamp_ns'][-1]), float(old['speed'][-1]),
                          float(old['distance'][-1])) if len(old) else \
                (int(rows['stamp_ns'][0]), float(rows['speed'][0]), 0.0)
            ts = np.concatenate([[t0], rows['stamp_ns']])
            vs = np.concatenate([[v0], rows['speed']])
            rows['distance'] = d0 + np.cumsum(np.diff(ts) / NS * (vs[1:] + vs[:-1]) / 2)
            self._table.append(rows)

    def forget_before(self, stamp_ns: int) -> None:
        """Drop the samples before ``stamp_ns`` but the last of them (a live node's memory)."""
        rows = self._table.rows
        k = max(int(np.searchsorted(rows['stamp_ns'], stamp_ns)) - 1, 0)
        if k:
            kept = rows[k:].copy()
            self._table = GrowingTable(self._table.rows.dtype)
            self._table.append(kept)

    @property
    def newest(self) -> int | None:
        rows = self._table.rows
        return int(rows['stamp_ns'][-1]) if len(rows) else None

    @property
    def stamps(self) -> np.ndarray:
        return self._table.rows['stamp_ns']

    @property
    def speeds(self) -> np.ndarray:
        return self._table.rows['speed']

    @property
    def distances(self) -> np.ndarray:
        return self._table.rows['distance']

    def __len__(self) -> int:
        return len(self._table)


def block_verdict(stamps_ns: np.ndarray, speeds: np.ndarray, start_ns: int, end_ns: int,
                  min_speed: float, change: float = SPEED_CHANGE) -> int:
    """Return RUNNING, STANDSTILL or NO_SPEED for [start_ns, end_ns) (see the docstring)."""
    t = np.asarray(stamps_ns, np.int64)
    v = np.asarray(speeds, float)
    if not len(t):
        return NO_SPEED
    i0 = int(np.searchsorted(t, start_ns, 'left'))
    i1 = int(np.searchsorted(t, end_ns, 'right'))
    inside = v[i0:i1]
    # only the samples in the block and one each side matter: a whole day's series is not
    # touched per block (a 2-h ride's 72 000 samples x 1 440 blocks x 3 points otherwise)
    lo, hi = max(i0 - 1, 0), min(i1 + 1, len(t))
    t, v = t[lo:hi], v[lo:hi]
    edges = [x for x in (start_ns, end_ns) if t[0] <= x <= t[-1]]
    linear = np.interp((np.array(edges) - t[0]) / NS, (t - t[0]) / NS, v) if edges \
        else np.array([])
    if (len(inside) and inside.min() < min_speed) or (len(linear) and linear.min() < min_speed):
        return STANDSTILL
    return RUNNING if lowest_speed(t, v, start_ns, end_ns, change) >= min_speed else NO_SPEED


def lowest_speed(t: np.ndarray, v: np.ndarray, start_ns: int, end_ns: int,
                 change: float = SPEED_CHANGE) -> float:
    """Return the lowest speed (m/s) physics allows in [start_ns, end_ns) from ``t``, ``v``."""
    lo = max(int(np.searchsorted(t, start_ns, 'left')) - 1, 0)
    hi = min(int(np.searchsorted(t, end_ns, 'right')) + 1, len(t))
    ts = (t[lo:hi] - start_ns) / NS            # s from the block's start
    vs = v[lo:hi]
    span = (end_ns - start_ns) / NS
    lowest = math.inf
    if ts[0] > 0:                   # before the first sample: only it bounds the speed
        lowest = min(lowest, vs[0] - change * ts[0])
    if ts[-1] < span:               # after the last
        lowest = min(lowest, vs[-1] - change * (span - ts[-1]))
    if len(ts) > 1:
        t0, t1, v0, v1 = ts[:-1], ts[1:], vs[:-1], vs[1:]
        a, b = np.maximum(t0, 0.0), np.minimum(t1, span)
        # max(v0 - c (t - t0), v1 - c (t1 - t)) is lowest where the two lines cross
        cross = np.clip((v0 - v1 + change * (t0 + t1)) / (2 * change), a, b)
        bound = np.maximum(v0 - change * (cross - t0), v1 - change * (t1 - cross))
        overlap = a <= b
        if overlap.any():
            lowest = min(lowest, float(bound[overlap].min()))
    return float(lowest)


class SpeedJudge:
    """
    The speed rule as a ``comfort.standstill`` judge over the ``speed`` of ``source``.

    ``source`` is anything with a ``speed`` (a ``SpeedSeries``), read at every verdict: a
    ride's track gives its measured speed, or the fixes' while none was measured.
    ``ended`` once the source can give no more (the bag is read): blocks after the last
    sample are judged by the envelope then, not waited for.
    """

    wants_levels = False

    def __init__(self, source, min_speed: float,
                 change: float = SPEED_CHANGE, wait: float = SPEED_WAIT):
        self.source = source
        self.min_speed = float(min_speed)
        self.change = float(change)
        self.wait_ns = int(round(wait * NS))
        self.ended = False
        self.data_ns: int | None = None         # the newest IMU stamp seen

    @property
    def series(self) -> SpeedSeries:
        """Return the speed the rule reads now."""
        return self.source.speed

    def end(self) -> None:
        """Say that the source gives no more samples (the recording is read)."""
        self.ended = True

    def seen(self, stamp_ns: int) -> None:
        """Take the newest IMU stamp (the clock of ``SPEED_WAIT``)."""
        if self.data_ns is None or stamp_ns > self.data_ns:
            self.data_ns = int(stamp_ns)

    def levels(self, point: str, end_ns: int, levels: np.ndarray) -> None:
        """Not used: the speed rule needs no vibration levels."""

    def verdict(self, start_ns: int, end_ns: int, final: bool) -> int | None:
        newest = self.series.newest
        covered = newest is not None and newest >= end_ns
        stalled = self.data_ns is not None and self.data_ns >= end_ns + self.wait_ns
        if not (covered or stalled or final or self.ended):
            return None
        return block_verdict(self.series.stamps, self.series.speeds, start_ns, end_ns,
                             self.min_speed, self.change)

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
Where the vehicle was and how fast it went, at any stamp: the ride's track.

``RideTrack`` takes a speed source (speed samples, m/s: ``measured``) and GNSS fixes
(screened by ``gnss.FixScreen``, and their fitted speed, ``gnss.FixSpeed``: ``fitted``).
Its ``speed`` is the measured one once it has a sample, else the fixes' (a vehicle with a
GNSS receiver only, live or recorded). ``at(stamps)`` gives per stamp:

* ``lat``, ``lon`` (deg): the accepted fixes, linear in time between two no more than
  ``MAX_FIX_GAP`` apart (a train on rails between them); NaN elsewhere;
* ``distance_m``: travelled since the first speed sample (0 before it), the speed
  integrated (trapezoids between samples, the end speeds held ``EDGE_HOLD`` s past the
  first and last: a 10-Hz speed's last sample falls up to 0.1 s before the data's last
  block ends); NaN further out. GNSS speed carries its noise at a stop (~1 m/s with 2-m
  fixes at 1 Hz), so a stop adds up to ~1 m per second;
* ``speed_kmh``: the speed, linear between samples (km/h at this user-facing edge only).

Every query is a search in the stamps (the distance is kept integrated as the samples
come), so a live node that asks at every block pays the same after a week as after a
minute; ``forget_before`` bounds its memory.
"""

from __future__ import annotations

import numpy as np

from .gnss import FixScreen, FixSpeed
from .speed import SpeedSeries
from ..comfort.columns import GrowingTable

NS = 1_000_000_000
MAX_FIX_GAP = 30.0            # s: fixes further apart leave the position unknown between
EDGE_HOLD = 1.0               # s: the first and last speed hold this long past the samples
FIX_COLUMNS = [('stamp_ns', 'i8'), ('lat', 'f8'), ('lon', 'f8')]


class RideTrack:
    """The speed and the positions of one ride (see the module docstring)."""

    def __init__(self) -> None:
        self.measured = SpeedSeries()           # a speed topic's (twist, odometry)
        self.fitted = SpeedSeries()             # the fixes' fitted speed
        self.screen = FixScreen()
        self._fix_speed = FixSpeed()
        self._fixes = GrowingTable(FIX_COLUMNS)

    @property
    def speed(self) -> SpeedSeries:
        """Return the speed in use: the measured one once it has a sample, else the fixes'."""
        return self.measured if len(self.measured) else self.fitted

    def add_speed(self, stamps_ns, speeds) -> None:
        """Take speed samples (m/s) of the speed source."""
        self.measured.add(stamps_ns, speeds)

    def add_fixes(self, stamps_ns, lat, lon, status) -> None:
        """Take raw NavSatFix fields; the accepted fixes are positions (and a speed)."""
        t, la, lo = self.screen.add(stamps_ns, lat, lon, status)
        if len(t):
            rows = np.empty(len(t), dtype=np.dtype(FIX_COLUMNS))
            rows['stamp_ns'], rows['lat'], rows['lon'] = t, la, lo
            self._fixes.append(rows)
            self.fitted.add(*self._fix_speed.add(t, la, lo))

    def finish(self) -> None:
        """End of the input: held fixes are jumps, the last fixes' speeds are fitted."""
        self.screen.finish()
        self.fitted.add(*self._fix_speed.finish())

    def forget_before(self, stamp_ns: int) -> None:
        """Drop what lies before ``stamp_ns`` (a live node keeps the last hour or so)."""
        self.measured.forget_before(stamp_ns)
        self.fitted.forget_before(stamp_ns)
        rows = self._fixes.rows
        k = max(int(np.searchsorted(rows['stamp_ns'], stamp_ns)) - 1, 0)
        if k:
            kept = rows[k:].copy()
            self._fixes = GrowingTable(FIX_COLUMNS)
            self._fixes.append(kept)

    @property
    def fixes(self) -> np.ndarray:
        return self._fixes.rows

    def at(self, stamps_ns) -> dict[str, np.ndarray]:
        """``lat``, ``lon``, ``distance_m`` and ``speed_kmh`` at ``stamps_ns`` (NaN: unknown)."""
        stamps = np.asarray(stamps_ns, np.int64)
        fixes = self.fixes
        lat, lon = position_at(fixes['stamp_ns'], fixes['lat'], fixes['lon'], stamps)
        series = self.speed
        return {'lat': lat, 'lon': lon, 'distance_m': distance_at(series, stamps),
                'speed_kmh': 3.6 * _linear(series.stamps, series.speeds, stamps,
                                           int(EDGE_HOLD * NS))}

    def place_near(self, stamps_ns, within_ns: int) -> dict[str, np.ndarray]:
        """``at``, with a stamp up to ``within_ns`` outside the fixes moved to the nearest."""
        stamps = np.asarray(stamps_ns, np.int64)
        t = self.fixes['stamp_ns']
        if len(t):
            near = ((stamps < t[0]) & (stamps >= t[0] - within_ns)) | \
                ((stamps > t[-1]) & (stamps <= t[-1] + within_ns))
            stamps = np.where(near, np.clip(stamps, t[0], t[-1]), stamps)
        return self.at(stamps)

    def mean_speed_kmh(self, starts_ns, ends_ns) -> np.ndarray:
        """Return the mean speed (km/h) over each [start, end): distance over time (NaN)."""
        starts, ends = np.asarray(starts_ns, np.int64), np.asarray(ends_ns, np.int64)
        series = self.speed
        travelled = distance_at(series, ends) - distance_at(series, starts)
        with np.errstate(invalid='ignore', divide='ignore'):
            return 3.6 * travelled / ((ends - starts) / NS)


def _linear(t: np.ndarray, v: np.ndarray, at: np.ndarray, hold_ns: int = 0) -> np.ndarray:
    """``v`` linear in time between samples, at ``at`` (held ``hold_ns`` past the ends)."""
    out = np.full(len(at), np.nan)
    if not len(t):
        return out
    inside = (at >= t[0] - hold_ns) & (at <= t[-1] + hold_ns)
    x = np.clip(at[inside], t[0], t[-1])
    if len(t) == 1:
        out[inside] = v[0]
        return out
    # a search per stamp, not np.interp over the whole series (a live day's is 864 000)
    k = np.clip(np.searchsorted(t, x, 'right') - 1, 0, len(t) - 2)
    span = (t[k + 1] - t[k]).astype(float)
    w = np.where(span > 0, (x - t[k]) / np.where(span > 0, span, 1.0), 0.0)
    out[inside] = v[k] + w * (v[k + 1] - v[k])
    return out


def position_at(t: np.ndarray, lat: np.ndarray, lon: np.ndarray, at: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Latitude and longitude (deg) at ``at``, linear between close fixes; NaN elsewhere."""
    out_lat, out_lon = _linear(t, lat, at), _linear(t, lon, at)
    if len(t) > 1:
        after = np.clip(np.searchsorted(t, at, 'left'), 1, len(t) - 1)
        gap = (t[after] - t[after - 1]) / NS
        exact = t[np.clip(np.searchsorted(t, at), 0, len(t) - 1)] == at
        far = (gap > MAX_FIX_GAP) & ~exact
        out_lat[far], out_lon[far] = np.nan, np.nan
    return out_lat, out_lon


def distance_at(series: SpeedSeries, at: np.ndarray) -> np.ndarray:
    """Distance (m) travelled from the first sample to ``at``; 0 before, NaN far outside."""
    out = np.full(len(at), np.nan)
    t, v, d = series.stamps, series.speeds, series.distances
    if not len(t):
        return out
    hold = int(EDGE_HOLD * NS)
    before = (at >= t[0] - hold) & (at < t[0])
    after = (at > t[-1]) & (at <= t[-1] + hold)
    inside = (at >= t[0]) & (at <= t[-1])
    out[before] = 0.0
    out[after] = d[-1] + v[-1] * (at[after] - t[-1]) / NS
    if len(t) == 1:
        out[inside] = 0.0
        return out
    x = at[inside]
    k = np.clip(np.searchsorted(t, x, 'right') - 1, 0, len(t) - 2)
    dt = (x - t[k]) / NS
    slope = (v[k + 1] - v[k]) / ((t[k + 1] - t[k]) / NS)
    out[inside] = d[k] + v[k] * dt + slope * dt * dt / 2
    return out

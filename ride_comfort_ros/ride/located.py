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

``RideTrack`` takes a speed source (speed samples, m/s) and GNSS fixes (screened by
``gnss.FixScreen``); when there is no speed source but fixes, the fixes' speed
(``gnss.FixSpeed``) is the speed. ``at(stamps)`` gives per stamp:

* ``lat``, ``lon`` (deg): the accepted fixes, linear in time between two no more than
  ``MAX_FIX_GAP`` apart (a train on rails between them); NaN elsewhere;
* ``distance_m``: travelled since the first speed sample (0 before it), the speed integrated
  (trapezoids between samples, the end speeds held ``EDGE_HOLD`` s past the first and last:
  a 10-Hz speed's last sample falls up to 0.1 s before the data's last block ends); NaN
  further out. GNSS speed carries its
  noise at a stop (~1 m/s with 2-m fixes at 1 Hz), so a stop adds up to ~1 m per second;
* ``speed_kmh``: the speed, linear between samples (km/h at this user-facing edge only).
"""

from __future__ import annotations

import numpy as np

from .gnss import FixScreen, FixSpeed
from .speed import SpeedSeries
from ..comfort.columns import GrowingTable

NS = 1_000_000_000
MAX_FIX_GAP = 30.0            # s: fixes further apart leave the position unknown between
EDGE_HOLD = 1.0               # s: the first and last speed hold this long past the samples


class RideTrack:
    """The speed and the positions of one ride (see the module docstring)."""

    def __init__(self, speed_from_gnss: bool):
        self.speed = SpeedSeries()
        self.speed_from_gnss = bool(speed_from_gnss)
        self.screen = FixScreen()
        self._fix_speed = FixSpeed()
        self._fixes = GrowingTable([('stamp_ns', 'i8'), ('lat', 'f8'), ('lon', 'f8')])

    def add_speed(self, stamps_ns, speeds) -> None:
        """Take speed samples (m/s) of the speed source."""
        if not self.speed_from_gnss:
            self.speed.add(stamps_ns, speeds)

    def add_fixes(self, stamps_ns, lat, lon, status) -> None:
        """Take raw NavSatFix fields; the accepted fixes are positions (and the speed)."""
        t, la, lo = self.screen.add(stamps_ns, lat, lon, status)
        self._take(t, la, lo)

    def _take(self, t: np.ndarray, la: np.ndarray, lo: np.ndarray) -> None:
        if len(t):
            self._fixes.append(list(zip(t.tolist(), la.tolist(), lo.tolist())))
            if self.speed_from_gnss:
                self.speed.add(*self._fix_speed.add(t, la, lo))

    def finish(self) -> None:
        """End of the input: held fixes are jumps, the last fixes' speeds are fitted."""
        self.screen.finish()
        if self.speed_from_gnss:
            self.speed.add(*self._fix_speed.finish())

    @property
    def fixes(self) -> np.ndarray:
        return self._fixes.rows

    def at(self, stamps_ns) -> dict[str, np.ndarray]:
        """``lat``, ``lon``, ``distance_m`` and ``speed_kmh`` at ``stamps_ns`` (NaN: unknown)."""
        stamps = np.asarray(stamps_ns, np.int64)
        fixes = self.fixes
        lat, lon = position_at(fixes['stamp_ns'], fixes['lat'], fixes['lon'], stamps)
        t, v = self.speed.stamps, self.speed.speeds
        return {'lat': lat, 'lon': lon, 'distance_m': distance_at(t, v, stamps),
                'speed_kmh': 3.6 * _linear(t, v, stamps, int(EDGE_HOLD * NS))}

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
        t, v = self.speed.stamps, self.speed.speeds
        starts, ends = np.asarray(starts_ns, np.int64), np.asarray(ends_ns, np.int64)
        travelled = distance_at(t, v, ends) - distance_at(t, v, starts)
        with np.errstate(invalid='ignore', divide='ignore'):
            return 3.6 * travelled / ((ends - starts) / NS)


def _linear(t: np.ndarray, v: np.ndarray, at: np.ndarray, hold_ns: int = 0) -> np.ndarray:
    """``v`` linear in time between samples, at ``at`` (held ``hold_ns`` past the ends)."""
    out = np.full(len(at), np.nan)
    if len(t):
        inside = (at >= t[0] - hold_ns) & (at <= t[-1] + hold_ns)
        out[inside] = np.interp((at[inside] - t[0]) / NS, (t - t[0]) / NS, v)
    return out


def position_at(t: np.ndarray, lat: np.ndarray, lon: np.ndarray, at: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Latitude and longitude (deg) at ``at``, linear between close fixes; NaN elsewhere."""
    out_lat, out_lon = _linear(t, lat, at), _linear(t, lon, at)
    if len(t) > 1:
        after = np.clip(np.searchsorted(t, at, 'left'), 1, len(t) - 1)
        gap = (t[after] - t[after - 1]) / NS
        exact = np.isin(at, t)
        far = (gap > MAX_FIX_GAP) & ~exact
        out_lat[far], out_lon[far] = np.nan, np.nan
    return out_lat, out_lon


def distance_at(t: np.ndarray, v: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Distance (m) travelled from the first sample to ``at``: speed integrated; NaN outside."""
    out = np.full(len(at), np.nan)
    if len(t) < 1:
        return out
    hold = int(EDGE_HOLD * NS)
    # the end speeds held: two more samples, EDGE_HOLD before the first and after the last
    t = np.concatenate([[t[0] - hold], t, [t[-1] + hold]])
    v = np.concatenate([[v[0]], v, [v[-1]]])
    s = (t - t[1]) / NS
    cumulative = np.concatenate([[0.0], np.cumsum(np.diff(s) * (v[1:] + v[:-1]) / 2)])
    cumulative -= cumulative[1]         # from the first real sample
    inside = (at >= t[0]) & (at <= t[-1])
    x = (at[inside] - t[1]) / NS
    k = np.clip(np.searchsorted(s, x, 'right') - 1, 0, len(s) - 2)
    dt = x - s[k]
    slope = (v[k + 1] - v[k]) / (s[k + 1] - s[k])
    out[inside] = np.maximum(cumulative[k] + v[k] * dt + slope * dt * dt / 2, 0.0)
    return out

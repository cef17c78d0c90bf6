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
GNSS fixes (sensor_msgs/NavSatFix) screened, and differentiated into a speed.

Screening, per fix in stamp order (``FixScreen``, the same however the fixes are chunked):
a fix that is not a position is dropped and counted by kind: ``no_fix`` (status.status < 0,
``STATUS_NO_FIX``), ``not_finite`` (a NaN or infinite latitude or longitude, or one outside
+-90 / +-180 deg), ``out_of_order`` (a stamp not after the last accepted fix's) and ``jump``
(a fix that would mean a speed above ``MAX_SPEED`` from the last accepted one: a 5-km jump
between two 1-Hz fixes is 18 000 km/h). A receiver that really moved during an outage is
not rejected for ever: ``RELOCK_FIXES`` fixes in a row that agree with one another (each
within ``MAX_SPEED`` of the one before) are accepted as the new track. The very first fix
is no track yet either: it waits for ``RELOCK_FIXES`` that agree (a cold start's first fix
5 km off would otherwise be the track, and every right one after it a jump).

Speed (``FixSpeed``): at each accepted fix, the horizontal velocity is the least-squares
slope of east and north over the fixes within +-``SPEED_WINDOW``/2 of it on its own track
(a window never spans a relock: two fixes further apart than ``MAX_SPEED`` allows), and
no fitted speed above ``MAX_SPEED`` is given (local east/north
metres around that fix, equirectangular: exact to 1e-6 over the few hundred metres of a
window), and the speed is its magnitude. With fixes of 2 m noise at 1 Hz, five fixes give
a slope noise of 2/sqrt(10) = 0.6 m/s per axis: a standing vehicle reads ~0.8 m/s (3 km/h),
well below the running threshold. A fix's speed is known once the fixes reach half a window
past it (or at the end of the input).
"""

from __future__ import annotations

from collections import Counter, deque
import math

import numpy as np

NS = 1_000_000_000
EARTH_RADIUS = 6_371_008.8      # m, the mean Earth radius (IUGG): great circles, east/north
MAX_SPEED = 150.0               # m/s (540 km/h): above any passenger train's running speed
RELOCK_FIXES = 3                # consistent fixes in a row that outvote the last accepted
SPEED_WINDOW = 5.0              # s: the fixes a speed is fitted over (centred)
DROPPED = ('no_fix', 'not_finite', 'out_of_order', 'jump')


def great_circle(lat1, lon1, lat2, lon2) -> np.ndarray:
    """Great-circle distance (m) between points in degrees (haversine; arrays broadcast)."""
    p1, p2 = np.radians(lat1), np.radians(lat2)
    dp, dl = p2 - p1, np.radians(np.asarray(lon2) - np.asarray(lon1))
    h = np.sin(dp / 2) ** 2 + np.cos(p1) * np.cos(p2) * np.sin(dl / 2) ** 2
    return 2 * EARTH_RADIUS * np.arcsin(np.sqrt(np.clip(h, 0.0, 1.0)))


def _great_circle(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """``great_circle`` of two points in plain floats (per fix: numpy on scalars is 5x slower)."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    h = math.sin((p2 - p1) / 2) ** 2 + \
        math.cos(p1) * math.cos(p2) * math.sin(math.radians(lon2 - lon1) / 2) ** 2
    return 2 * EARTH_RADIUS * math.asin(math.sqrt(min(max(h, 0.0), 1.0)))


class FixScreen:
    """Accepted fixes from raw ones: ``add`` returns the accepted (stamps, lat, lon)."""

    def __init__(self) -> None:
        self.dropped: Counter[str] = Counter()
        self.accepted = 0
        self._last: tuple[int, float, float] | None = None
        self._held: list[tuple[int, float, float]] = []     # jumps that may be a relock

    def _speed(self, a: tuple[int, float, float], b: tuple[int, float, float]) -> float:
        dt = (b[0] - a[0]) / NS
        return _great_circle(a[1], a[2], b[1], b[2]) / dt if dt > 0 else math.inf

    def add(self, stamps_ns, lat, lon, status) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        out: list[tuple[int, float, float]] = []
        for t, la, lo, st in zip(np.asarray(stamps_ns, np.int64).tolist(),
                                 np.asarray(lat, float).tolist(),
                                 np.asarray(lon, float).tolist(),
                                 np.asarray(status).tolist()):
            fix = (t, la, lo)
            if st < 0:
                self.dropped['no_fix'] += 1
            elif not (math.isfinite(la) and math.isfinite(lo) and abs(la) <= 90
                      and abs(lo) <= 180):
                self.dropped['not_finite'] += 1
            elif self._last is not None and t <= self._last[0]:
                self.dropped['out_of_order'] += 1
            elif self._last is not None and self._speed(self._last, fix) <= MAX_SPEED:
                self.dropped['jump'] += len(self._held)     # the held ones were jumps
                self._held = []
                self._take(fix, out)
            elif self._held and (t <= self._held[-1][0]
                                 or self._speed(self._held[-1], fix) > MAX_SPEED):
                self.dropped['jump'] += len(self._held)
                self._held = [fix]
            else:
                self._held.append(fix)
                if len(self._held) >= RELOCK_FIXES:     # a new track the old one can't reach
                    held, self._held = self._held, []
                    for h in held:
                        self._take(h, out)
        return (np.array([f[0] for f in out], np.int64), np.array([f[1] for f in out]),
                np.array([f[2] for f in out]))

    def _take(self, fix: tuple[int, float, float], out: list) -> None:
        self._last = fix
        self.accepted += 1
        out.append(fix)

    def finish(self) -> None:
        """End of the fixes: what is still held was a jump."""
        self.dropped['jump'] += len(self._held)
        self._held = []


class FixSpeed:
    """
    Speed at each accepted fix (see the module docstring): ``add`` fixes, get speeds.

    ``add`` and ``finish`` return (stamps ns, speed m/s) of the fixes whose window is now
    complete, in order; the same values however the fixes are chunked.
    """

    def __init__(self, window: float = SPEED_WINDOW):
        self.half_ns = int(round(window / 2 * NS))
        self._fixes: deque[tuple[int, float, float]] = deque()
        self._next = 0          # index in _fixes of the first fix without a speed yet

    def add(self, stamps_ns, lat, lon) -> tuple[np.ndarray, np.ndarray]:
        self._fixes.extend(zip(np.asarray(stamps_ns, np.int64).tolist(),
                               np.asarray(lat, float).tolist(),
                               np.asarray(lon, float).tolist()))
        return self._speeds(final=False)

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        return self._speeds(final=True)

    def _speeds(self, final: bool) -> tuple[np.ndarray, np.ndarray]:
        stamps: list[int] = []
        speeds: list[float] = []
        if self._fixes:
            t = np.array([f[0] for f in self._fixes], np.int64)
            lat = np.array([f[1] for f in self._fixes])
            lon = np.array([f[2] for f in self._fixes])
            # the tracks: a step no train can make (a relock) starts another
            dt = np.diff(t) / NS
            step = great_circle(lat[:-1], lon[:-1], lat[1:], lon[1:])
            track = np.concatenate([[0], np.cumsum(step > MAX_SPEED * np.maximum(dt, 1e-9))])
            while self._next < len(t) and (final or t[self._next] + self.half_ns <= t[-1]):
                i = self._next
                lo = int(np.searchsorted(t, t[i] - self.half_ns, 'left'))
                hi = int(np.searchsorted(t, t[i] + self.half_ns, 'right'))
                mine = track[lo:hi] == track[i]
                speed = _fitted_speed(t[lo:hi][mine], lat[lo:hi][mine], lon[lo:hi][mine],
                                      lat[i], lon[i])
                stamps.append(int(t[i]))
                speeds.append(speed if speed <= MAX_SPEED else math.nan)
                self._next += 1
            # the fixes no later window reaches are forgotten: memory stays a window's
            if self._next < len(t):
                keep = int(np.searchsorted(t, t[self._next] - self.half_ns, 'left'))
            else:
                keep = max(len(t) - 1, 0)
            for _ in range(keep):
                self._fixes.popleft()
            self._next -= keep
        return np.array(stamps, np.int64), np.array(speeds, float)


def _fitted_speed(t: np.ndarray, lat: np.ndarray, lon: np.ndarray, lat0: float,
                  lon0: float) -> float:
    """Magnitude of the least-squares velocity of the fixes (m/s); NaN with one fix."""
    if len(t) < 2:
        return math.nan
    east = EARTH_RADIUS * math.cos(math.radians(lat0)) * np.radians(lon - lon0)
    north = EARTH_RADIUS * np.radians(lat - lat0)
    s = (t - t[0]) / NS       # int ns first: a float of 1e18 ns keeps only ~100 ns
    s = s - s.mean()
    denominator = float(np.dot(s, s))
    if denominator <= 0:
        return math.nan
    return math.hypot(float(np.dot(s, east)) / denominator, float(np.dot(s, north)) / denominator)

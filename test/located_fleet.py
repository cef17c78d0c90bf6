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
Synthetic located seconds: runs over one 20-km line, as ``fleet`` writes them to located/.

The line runs east 8 km, bends left through 60° on a 3-km radius, and goes on straight to
20 km. Each run covers most of it, in either direction, from a start of its own, at
about 200 km/h, one GNSS fix a second with 2 m of noise, after 10 s standing (not running).

Cc is made as the estimator makes it: the rms over the last 5 s of a per-second mean
square, which is the track's (a fixed pattern along the line, lognormal with 15 % spread
per 100 m, times ``rough_factor`` over the rough section: a roughness x6 is a mean square
x6) times the vehicle's factor squared, times each second's own scatter (lognormal, 30 %).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from ride_comfort_ros.reports.comfort_map import LOCATED_NAMES, unproject

LAT0, LON0 = 50.1, 8.6              # the line's start
LENGTH = 20_000.0                   # m
ROUGH = (11_000.0, 11_300.0)        # m along the line: the rough section
STRAIGHT, RADIUS, TURN = 8_000.0, 3_000.0, math.radians(60)
LEVEL = 0.12                        # m/s², |Cc| of the line's ordinary track
NS = 1_000_000_000


def line_xy(s: np.ndarray) -> np.ndarray:
    """Return the line's local metres (east, north) at ``s`` metres from its start."""
    s = np.asarray(s, dtype=float)
    arc = RADIUS * TURN
    x = np.where(s <= STRAIGHT, s, 0.0)
    y = np.zeros_like(s)
    on_arc = (s > STRAIGHT) & (s <= STRAIGHT + arc)
    angle = (s[on_arc] - STRAIGHT) / RADIUS
    x[on_arc] = STRAIGHT + RADIUS * np.sin(angle)
    y[on_arc] = RADIUS * (1 - np.cos(angle))
    after = s > STRAIGHT + arc
    end = np.array([STRAIGHT + RADIUS * math.sin(TURN), RADIUS * (1 - math.cos(TURN))])
    x[after] = end[0] + (s[after] - STRAIGHT - arc) * math.cos(TURN)
    y[after] = end[1] + (s[after] - STRAIGHT - arc) * math.sin(TURN)
    return np.column_stack((x, y))


def line_latlon(s) -> tuple[np.ndarray, np.ndarray]:
    """Return the line's WGS84 latitude and longitude at ``s``."""
    return unproject(line_xy(np.atleast_1d(s)), LAT0, LON0)


def _track(rng: np.random.Generator, rough_factor: float, spread: float):
    """Return the track's mean-square factor along the line, every 100 m (every run's)."""
    pattern = np.exp(rng.normal(0.0, spread, int(LENGTH // 100) + 2))

    def factor(s: np.ndarray) -> np.ndarray:
        f = pattern[np.clip((s // 100).astype(int), 0, len(pattern) - 1)]
        if rough_factor != 1.0:
            f = np.where((s >= ROUGH[0]) & (s < ROUGH[1]), f * rough_factor, f)
        return f
    return factor


def fleet(runs: int = 10, vehicles: tuple[str, ...] = ('A', 'B'), rough_factor: float = 6.0,
          vehicle_factor: dict[str, float] | None = None, seed: int = 0,
          points: tuple[str, ...] = ('centre', 'rear'), gnss: bool = True,
          spread: float = 0.15, scatter: float = 0.3,
          vehicle_speed: dict[str, float] | None = None) -> pd.DataFrame:
    """
    Return the located seconds of ``runs`` runs, the vehicles taking turns; one DataFrame.

    ``spread``: the track's own variation along the line, ``scatter``: each second's (both
    lognormal sigmas of the mean square); ``gnss`` False: every position null;
    ``vehicle_speed``: a vehicle's speed in km/h (else 190-210, drawn per run).
    """
    rng = np.random.default_rng(seed)
    track = _track(rng, rough_factor, spread)
    factors = vehicle_factor or {}
    rows: dict[str, list] = {name: [] for name in LOCATED_NAMES}
    for i in range(runs):
        vehicle = vehicles[i % len(vehicles)]
        eastward = (i // len(vehicles)) % 2 == 0
        begin, finish = rng.uniform(0, 2500), LENGTH - rng.uniform(0, 2500)
        speed = rng.uniform(190, 210) / 3.6
        speed = (vehicle_speed or {}).get(vehicle, speed * 3.6) / 3.6
        moving = np.arange(0.0, (finish - begin) / speed)
        standing = 10
        t = np.arange(-standing, len(moving))
        travelled = np.clip(t, 0, None) * speed
        s = begin + travelled if eastward else finish - travelled
        xy = line_xy(s) + rng.normal(0.0, 2.0, (len(s), 2))
        lat, lon = unproject(xy, LAT0, LON0)
        running = t >= 0
        start_ns = 1_750_000_000 * NS + i * 3600 * NS
        level = LEVEL ** 2 * factors.get(vehicle, 1.0) ** 2 * math.exp(rng.normal(0, 0.05))
        for p, point in enumerate(points):
            mean_square = level * (1.0 + 0.1 * p) * track(s) * \
                np.exp(rng.normal(0.0, scatter, len(s)) - scatter ** 2 / 2)
            window = np.convolve(mean_square, np.ones(5) / 5)[:len(s)]
            cc = np.sqrt(window)
            cc[:4] = math.nan                       # the window fills first
            n_mv = 6 * 1.645 * np.sqrt(np.cumsum(mean_square) / np.arange(1, len(s) + 1))
            n_mv[:60] = math.nan
            rows['content_key'] += [f'key{i:02d}'] * len(s)
            rows['bag'] += [f'/archive/{vehicle}/run_{i:02d}'] * len(s)
            rows['vehicle'] += [vehicle] * len(s)
            rows['run'] += [f'run_{i:02d}'] * len(s)
            rows['point'] += [point] * len(s)
            rows['stamp_ns'] += list(start_ns + (t + standing + 1) * NS)
            rows['lat'] += list(lat if gnss else np.full(len(s), math.nan))
            rows['lon'] += list(lon if gnss else np.full(len(s), math.nan))
            rows['distance_m'] += list(travelled)
            rows['speed_kmh'] += list(np.where(running, speed * 3.6, 0.0))
            rows['running'] += list(running)
            rows['cc_x'] += list(0.3 * cc)
            rows['cc_y'] += list(0.4 * cc)
            rows['cc_z'] += list(math.sqrt(1 - 0.09 - 0.16) * cc)
            rows['n_mv'] += list(n_mv)
    frame = pd.DataFrame(rows)
    frame['stamp_ns'] = frame['stamp_ns'].astype('int64')
    return frame


def rough_centre() -> tuple[float, float]:
    """Return the rough section's middle, (lat, lon)."""
    lat, lon = line_latlon((ROUGH[0] + ROUGH[1]) / 2)
    return float(lat[0]), float(lon[0])

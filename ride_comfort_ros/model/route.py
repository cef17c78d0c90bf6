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
A route: a line on the earth, and a train running along it by a speed profile.

* ``Route``: a polyline of WGS84 positions (longitude, latitude in degrees, altitude in m),
  as a GeoJSON LineString has them (RFC 7946: a line between two positions is straight in
  longitude and latitude). Positions along it are *route coordinates*: metres along the
  line from its first position. Its length is integrated over pieces of at most
  ``DENSIFY_STEP`` m with the WGS84 radii of curvature, so a fix placed at ``r`` m lies
  ``r`` m along the line.
* ``SpeedProfile``: distance travelled and speed against time, piecewise constant
  acceleration (depart, cruise, brake, dwell at each stop, arrive at the terminus and stand).
* ``RouteMotion``: a profile run along a route from a start, in either direction.

No ROS, no config: the command line and the node build these from the parameters.
"""

from __future__ import annotations

from dataclasses import dataclass
import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..errors import ParameterError

WGS84_A = 6378137.0                    # m, semi-major axis
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)   # first eccentricity squared
DENSIFY_STEP = 50.0                    # m: longest piece of the line between two points
DEFAULT_ROUTE = 'default'


def radii(latitude_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Meridian and prime-vertical radii of curvature (m) of WGS84 at a latitude (deg)."""
    s2 = np.sin(np.radians(latitude_deg)) ** 2
    w = np.sqrt(1.0 - WGS84_E2 * s2)
    return WGS84_A * (1.0 - WGS84_E2) / w ** 3, WGS84_A / w


def _piece_lengths(lon: np.ndarray, lat: np.ndarray) -> np.ndarray:
    """Lengths (m) of the short pieces between consecutive positions (local tangent plane)."""
    mid = 0.5 * (lat[1:] + lat[:-1])
    meridian, prime = radii(mid)
    north = meridian * np.radians(np.diff(lat))
    east = prime * np.cos(np.radians(mid)) * np.radians(np.diff(lon))
    return np.hypot(east, north)


@dataclass(frozen=True)
class Route:
    """
    A polyline with its route coordinates; arrays (points,) after densifying.

    ``name``: ``default`` or the GeoJSON file it came from. ``distance`` (m) is the route
    coordinate of every point, 0 at the first.
    """

    name: str
    longitude: np.ndarray   # deg
    latitude: np.ndarray    # deg
    altitude: np.ndarray    # m
    distance: np.ndarray    # m

    @property
    def length(self) -> float:
        """Return the route's length in m."""
        return float(self.distance[-1])

    @classmethod
    def from_positions(cls, name: str, positions: Sequence[Sequence[float]],
                       where: str = 'route') -> 'Route':
        """
        Build a route from ``[lon, lat]`` or ``[lon, lat, alt]`` positions (deg, deg, m).

        Raises ParameterError (one line naming ``where``) unless there are two distinct
        positions or more, each finite, -180 <= lon <= 180, -90 <= lat <= 90, and no piece
        crosses the antimeridian (a jump of more than 180 degrees of longitude).
        """
        rows = []
        for i, p in enumerate(positions):
            if not isinstance(p, (list, tuple)) or len(p) not in (2, 3) or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) for v in p):
                raise ParameterError(f'{where}: position {i} is {json.dumps(p)}: expected '
                                     '[longitude, latitude] or [longitude, latitude, '
                                     'altitude] in degrees and m')
            lon, lat, alt = float(p[0]), float(p[1]), float(p[2]) if len(p) == 3 else 0.0
            if not all(map(math.isfinite, (lon, lat, alt))) or not (
                    -180.0 <= lon <= 180.0 and -90.0 <= lat <= 90.0):
                raise ParameterError(f'{where}: position {i} is {json.dumps(p)}: longitude '
                                     'must be within -180 to 180 and latitude within -90 to '
                                     '90 degrees, all finite (RFC 7946: longitude first)')
            rows.append((lon, lat, alt))
        vertices = np.array(rows, dtype=float).reshape(-1, 3)
        if len(vertices):        # consecutive repeats are one position
            keep = np.concatenate([[True], np.any(np.diff(vertices[:, :2], axis=0) != 0,
                                                  axis=1)])
            vertices = vertices[keep]
        if len(vertices) < 2:
            raise ParameterError(f'{where}: a route needs two different positions or more '
                                 f'(has {len(vertices)})')
        if np.any(np.abs(np.diff(vertices[:, 0])) > 180.0):
            raise ParameterError(f'{where}: a piece of the line crosses the antimeridian '
                                 '(longitude jumps by more than 180 degrees); split the route')
        coarse = _piece_lengths(vertices[:, 0], vertices[:, 1])
        pieces = np.maximum(1, np.ceil(coarse / DENSIFY_STEP).astype(int))
        fractions = [np.arange(n) / n for n in pieces]
        dense = np.concatenate([a + f[:, None] * (b - a) for a, b, f in
                                zip(vertices[:-1], vertices[1:], fractions)]
                               + [vertices[-1:]])
        distance = np.concatenate([[0.0], np.cumsum(_piece_lengths(dense[:, 0],
                                                                   dense[:, 1]))])
        return cls(name, dense[:, 0], dense[:, 1], dense[:, 2], distance)

    def locate(self, distance: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Latitude, longitude (deg) and altitude (m) at route coordinates (m), clipped."""
        r = np.clip(np.asarray(distance, dtype=float), 0.0, self.length)
        return (np.interp(r, self.distance, self.latitude),
                np.interp(r, self.distance, self.longitude),
                np.interp(r, self.distance, self.altitude))

    def coordinate_of(self, latitude: np.ndarray, longitude: np.ndarray) -> np.ndarray:
        """
        Route coordinate (m) of the point of the line nearest each position (deg), any shape.

        For a reader of fixes (tests, a map matcher): a brute-force projection onto every
        piece, in the local plane of the position; fine for thousands of fixes.
        """
        lat = np.asarray(latitude, dtype=float).ravel()
        lon = np.asarray(longitude, dtype=float).ravel()
        meridian, prime = radii(lat)
        out = np.empty(len(lat))
        for k in range(len(lat)):
            north = meridian[k] * np.radians(self.latitude - lat[k])
            east = prime[k] * np.cos(np.radians(lat[k])) * np.radians(self.longitude - lon[k])
            d_east, d_north = np.diff(east), np.diff(north)
            span = d_east ** 2 + d_north ** 2
            f = np.clip(-(east[:-1] * d_east + north[:-1] * d_north) / span, 0.0, 1.0)
            gap = (east[:-1] + f * d_east) ** 2 + (north[:-1] + f * d_north) ** 2
            i = int(np.argmin(gap))
            out[k] = self.distance[i] + f[i] * (self.distance[i + 1] - self.distance[i])
        return out.reshape(np.shape(latitude))


def _default_positions() -> list[list[float]]:
    """
    Return the package's default route: a fictitious 500-km line, one position per km.

    It starts at 10.0 E, 50.0 N and heads north-east (45 degrees), its heading swinging
    +-20 degrees over 40 km (curves of ~10 km radius at the most, fit for 250 km/h), its
    altitude 200 m + 100 m sin(2 pi r / 60 km). Each position is stepped from the one before
    with the WGS84 radii, so the route is the same on every machine.
    """
    lon, lat = 10.0, 50.0
    out = [[lon, lat, 200.0]]
    for k in range(500):
        heading = math.radians(45.0 + 20.0 * math.sin(2.0 * math.pi * (k + 0.5) / 40.0))
        meridian, prime = (float(v) for v in radii(np.array(lat)))
        lat += math.degrees(1000.0 * math.cos(heading) / meridian)
        lon += math.degrees(1000.0 * math.sin(heading) / (prime * math.cos(math.radians(lat))))
        out.append([round(lon, 9), round(lat, 9),
                    round(200.0 + 100.0 * math.sin(2.0 * math.pi * (k + 1) / 60.0), 3)])
    return out


def default_route() -> Route:
    """Return the package's default route (``_default_positions``), about 500 km long."""
    return Route.from_positions(DEFAULT_ROUTE, _default_positions(), 'default route')


def route_from_geojson(path: str | Path) -> Route:
    """
    Read a route from a GeoJSON file: a LineString, or a Feature or FeatureCollection of one.

    RFC 7946 positions: longitude, latitude in degrees WGS84, an optional altitude in m.
    Every problem is one ParameterError line naming the file.
    """
    where = f'--route {path}'
    try:
        document = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ParameterError(f'{where}: not found') from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f'{where}: cannot be read ({exc})') from None
    except ValueError as exc:
        raise ParameterError(f'{where}: not valid JSON ({exc})') from None
    geometry = _line_string(document, where)
    return Route.from_positions(str(path), geometry, where)


def _line_string(document: Any, where: str) -> list:
    kind = document.get('type') if isinstance(document, dict) else None
    if kind == 'FeatureCollection':
        features = document.get('features')
        lines = [f for f in features if isinstance(f, dict) and isinstance(
            f.get('geometry'), dict) and f['geometry'].get('type') == 'LineString'] \
            if isinstance(features, list) else []
        if len(lines) != 1:
            raise ParameterError(f'{where}: a FeatureCollection must hold exactly one '
                                 f'LineString feature (holds {len(lines)})')
        document, kind = lines[0], 'Feature'
    if kind == 'Feature':
        document = document.get('geometry')
        kind = document.get('type') if isinstance(document, dict) else None
    if kind != 'LineString':
        raise ParameterError(f'{where}: expected a GeoJSON LineString (or a Feature or '
                             f'FeatureCollection of one), found {kind or "no geometry type"}')
    coordinates = document.get('coordinates')
    if not isinstance(coordinates, list):
        raise ParameterError(f"{where}: the LineString's coordinates must be a list of "
                             'positions')
    return coordinates


class SpeedProfile:
    """
    Distance travelled (m) and speed (m/s) against time (s): a train from stop to stop.

    Standing at distance 0 until t = 0, then for each stop and finally the terminus: start
    at ``acceleration`` (m/s^2) up to ``cruise_speed`` (m/s), cruise, brake at
    ``deceleration`` (m/s^2) to stand exactly at the stop, dwell ``dwell`` s, go on; where
    a leg is too short for the cruise speed the train brakes from the speed it reached.
    At the terminus it stands for good. ``stops``: distances travelled (m), increasing,
    between 0 and ``terminus`` (exclusive). Acceleration is constant in each piece, so
    position and speed are exact closed forms of time, the same however time is sampled.
    """

    def __init__(self, cruise_speed: float, acceleration: float, deceleration: float,
                 stops: Sequence[float], dwell: float, terminus: float):
        if not (cruise_speed > 0 and acceleration > 0 and deceleration > 0 and dwell >= 0
                and terminus > 0):
            raise ValueError('speed profile: cruise speed, accelerations and terminus must '
                             'be positive, dwell non-negative')
        stops = [float(s) for s in stops]
        if any(not 0.0 < s < terminus for s in stops) or any(np.diff(stops) <= 0):
            raise ValueError('speed profile: stops must increase strictly within '
                             '(0, terminus)')
        self.cruise_speed, self.acceleration = float(cruise_speed), float(acceleration)
        self.deceleration, self.dwell = float(deceleration), float(dwell)
        self.stops, self.terminus = stops, float(terminus)
        # pieces: start time, distance and speed, and the acceleration from there
        starts, distances, speeds, rates = [0.0], [0.0], [0.0], [0.0]
        self.stands: list[tuple[float, float]] = []     # (arrival, departure) at each stop
        t, u = 0.0, 0.0
        for target in stops + [self.terminus]:
            leg = target - u
            v, a, d = self.cruise_speed, self.acceleration, self.deceleration
            if v * v / (2 * a) + v * v / (2 * d) > leg:
                v = math.sqrt(2.0 * leg * a * d / (a + d))   # the peak of a short leg
            cruise = (leg - v * v / (2 * a) - v * v / (2 * d)) / v
            for duration, rate, speed in ((v / a, a, 0.0), (max(cruise, 0.0), 0.0, v),
                                          (v / d, -d, v)):
                starts.append(t)
                distances.append(u)
                speeds.append(speed)
                rates.append(rate)
                u += speed * duration + 0.5 * rate * duration ** 2
                t += duration
            u = target                                       # exactly there, not 1e-12 off
            starts.append(t)
            distances.append(u)
            speeds.append(0.0)
            rates.append(0.0)
            self.stands.append((t, t + self.dwell if target < self.terminus else math.inf))
            t += self.dwell
        self._start = np.array(starts[1:])
        self._distance = np.array(distances[1:])
        self._speed = np.array(speeds[1:])
        self._rate = np.array(rates[1:])

    def state(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance travelled (m) and speed (m/s) at times ``t`` (s); standing before 0."""
        t = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self._start, t, side='right') - 1, 0, None)
        dt = np.maximum(t - self._start[i], 0.0)
        speed = np.maximum(self._speed[i] + self._rate[i] * dt, 0.0)
        distance = self._distance[i] + self._speed[i] * dt + 0.5 * self._rate[i] * dt * dt
        return distance, np.where(t < 0.0, 0.0, speed)


@dataclass(frozen=True)
class RouteMotion:
    """
    A speed profile run along a route: the carbody centre's route coordinate against time.

    ``start``: route coordinate (m) where the run departs; ``direction`` +1 along the route
    (increasing coordinates), -1 against it (the route reversed).
    """

    route: Route
    profile: SpeedProfile
    start: float
    direction: int

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Route coordinate (m) of the carbody centre and speed (m/s) at times ``t`` (s)."""
        travelled, speed = self.profile.state(t)
        return self.start + self.direction * travelled, speed


def plan(route: Route, cruise_speed: float, acceleration: float, deceleration: float,
         stops: Sequence[float], dwell: float, reverse: bool = False,
         start: float | None = None) -> RouteMotion:
    """
    Return the run along ``route``: stops given in route coordinates (m), served when ahead.

    ``start`` (m, route coordinate) defaults to the route's beginning in the direction of
    travel (its end when ``reverse``); the terminus is the route's other end. A stop behind
    the start, or at it, is not served. Raises ParameterError for a start or a stop off
    the route.
    """
    length = route.length
    direction = -1 if reverse else 1
    start = (length if reverse else 0.0) if start is None else float(start)
    if not 0.0 <= start <= length:
        raise ParameterError(f'route start {start:g} m: outside the route (0 to {length:.0f} m)')
    for s in stops:
        if not 0.0 <= s <= length:
            raise ParameterError(f'stop at {s:g} m: outside the route (0 to {length:.0f} m)')
    terminus = length - start if direction > 0 else start
    if terminus <= 0.0:
        raise ParameterError(f'route start {start:g} m: at the terminus, with nowhere to go '
                             f"({'against' if reverse else 'along'} the route)")
    ahead = sorted({direction * (s - start) for s in stops if 0.0 < direction * (s - start)
                    < terminus})
    profile = SpeedProfile(cruise_speed, acceleration, deceleration, ahead, dwell, terminus)
    return RouteMotion(route, profile, start, direction)

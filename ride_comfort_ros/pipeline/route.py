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
A run's route from its parameters (``config.parameters.ROUTE_PARAMETERS``).

For ``simulate``, ``run`` and the simulator node alike: the motion, the rough sections, the
GNSS receiver and what the bag's provenance says of them.
"""

from __future__ import annotations

from dataclasses import dataclass
import json
from typing import Any, Mapping

from ..config.parameters import ROUTE_PARAMETERS
from ..errors import ParameterError
from ..model.gnss import GnssReceiver
from ..model.route import (DEFAULT_ROUTE, default_route, plan, Route, route_from_geojson,
                           RouteMotion)
from ..model.track import ScaleMap, section_map, SECTION_RAMP

NAMES = tuple(s.name for s in ROUTE_PARAMETERS)


@dataclass(frozen=True)
class RouteSettings:
    """The route parameters, checked (SI units: m, s, m/s^2, Hz)."""

    route: str = ''                 # '' none, 'default', or a GeoJSON file
    route_reversed: bool = False
    route_start: float | None = None
    stops: tuple[float, ...] = ()
    dwell_time: float = 120.0
    acceleration: float = 0.5
    deceleration: float = 0.7
    rough_sections: tuple[tuple[float, float, float], ...] = ()
    gnss_rate: float = 5.0
    gnss_noise: float = 1.5
    gnss_correlation_time: float = 0.0

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> 'RouteSettings':
        """From checked parameter values (``route_start`` may be absent)."""
        return cls(**{**{n: values[n] for n in NAMES if n in values},
                      'stops': tuple(values['stops']),
                      'rough_sections': tuple(tuple(s) for s in values['rough_sections'])})

    @property
    def sections(self) -> ScaleMap | None:
        """Return the rough sections' amplitude factor (None: no section)."""
        return section_map(self.rough_sections)

    def load(self) -> Route | None:
        """Return the route (None: no route); a bad file is one ParameterError line."""
        if not self.route:
            for name in ('stops', 'route_start'):
                if getattr(self, name):
                    raise ParameterError(f"parameter '{name}': needs a route (route: default "
                                         'or a GeoJSON file)')
            return None
        return default_route() if self.route == DEFAULT_ROUTE else route_from_geojson(self.route)

    def motion(self, route: Route, cruise_speed: float) -> RouteMotion:
        """Return the run along ``route`` at ``cruise_speed`` (m/s)."""
        if not cruise_speed > 0:
            raise ParameterError('speed 0: a route needs a cruise speed above 0 km/h')
        return plan(route, cruise_speed, self.acceleration, self.deceleration, self.stops,
                    self.dwell_time, self.route_reversed, self.route_start)

    def receiver(self, motion: RouteMotion, sample_rate: float, seed: int) -> GnssReceiver:
        return GnssReceiver(motion, sample_rate, self.gnss_rate, self.gnss_noise,
                            self.gnss_correlation_time, seed)

    def provenance(self, motion: RouteMotion | None) -> dict[str, str]:
        """custom_data keys: ``route`` (JSON, with a route) and ``rough_sections`` (JSON)."""
        out = {}
        if motion is not None:
            out['route'] = json.dumps({
                'name': motion.route.name, 'length_m': round(motion.route.length, 3),
                'reversed': self.route_reversed, 'start_m': motion.start,
                'stops_m': list(self.stops),
                'served_stops_m': [motion.start + motion.direction * s
                                   for s in motion.profile.stops],
                'dwell_s': self.dwell_time, 'acceleration_m_s2': self.acceleration,
                'deceleration_m_s2': self.deceleration, 'gnss_rate_hz': self.gnss_rate,
                'gnss_noise_m': self.gnss_noise,
                'gnss_correlation_time_s': self.gnss_correlation_time}, sort_keys=True)
        if self.rough_sections:
            # on a route in route coordinates; without one, in m of track from where the
            # carbody centre is at the first sample
            along = 'route' if motion is not None else 'from_start'
            out['rough_sections'] = json.dumps(
                [{'start_m': a, 'end_m': b, 'factor': f, 'ramp_m': SECTION_RAMP,
                  'coordinates': along} for a, b, f in self.rough_sections], sort_keys=True)
        return out

    def parameters(self) -> dict[str, Any]:
        """Return the node's ROS parameters for these settings (lists as strings)."""
        from ..config.parameters import SPECS
        return {n: SPECS[n].text(getattr(self, n)) for n in NAMES
                if getattr(self, n) is not None}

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
What a command line says about the ride: vehicle, track, speed, duration and seed.

Each value is checked against its parameter's rule (``config.parameters.SPECS``) and named by
the option it came from, so a bad one is one ``ride-comfort: error:`` line.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..config.parameters import (Config, parse_assignments, replace_vehicle, SPECS,
                                 VEHICLE_NAMES, VehicleParameters)
from ..errors import ParameterError
from ..interface.topics import SPEED_TOPIC
from ..model.track import KMH, roughness_for

# what --set may vary in a prediction or a simulated run
RIDE_NAMES = VEHICLE_NAMES + ('track_roughness_A',)


def float_list(text: str, where: str) -> list[float]:
    values = []
    for item in text.split(','):
        try:
            values.append(float(item))
        except ValueError:
            raise ParameterError(f'{where} {text!r}: {item!r} is not a number') from None
    return values


def speeds(text: str) -> list[float]:
    """Speeds in km/h, each within the rule of the ``speed_kmh`` parameter."""
    return [SPECS['speed_kmh'].check(s, '--speed') for s in float_list(text, '--speed')]


def roughness(config: Config, track: str | None, point: dict[str, Any]) -> tuple[float, str]:
    """Track roughness A (rad*m) and its label: --set, then --track, then the config."""
    if 'track_roughness_A' in point:
        a = point['track_roughness_A']
    elif track is not None:
        return roughness_for(track), track
    elif 'track_roughness_A' in config.settings:
        a = config['track_roughness_A']
    else:
        return roughness_for(config['track_quality']), config['track_quality']
    return a, f'A={a:g} rad*m'


def vehicle_with(config: Config, point: dict[str, Any]) -> VehicleParameters:
    """Return the config's vehicle with a --set grid point's vehicle parameters applied."""
    changes = {k: v for k, v in point.items() if k in VEHICLE_NAMES}
    return replace_vehicle(config.vehicle, '--set', **changes) if changes else config.vehicle


def grid(assignments: dict[str, list[str]], allowed: Sequence[str]) -> list[dict[str, Any]]:
    """Cartesian product of the --set lists, each value checked against its rule."""
    for name in assignments:
        if name not in allowed:
            raise ParameterError(f'--set {name}: not a parameter this command varies')
    names = list(assignments)
    checked = [[SPECS[n].check(raw, f'--set {n}') for raw in assignments[n]] for n in names]
    return [dict(zip(names, combo)) for combo in itertools.product(*checked)] if names else []


def positive(value: float | None, name: str, default: float) -> float:
    value = default if value is None else value
    if not (np.isfinite(value) and value > 0):
        raise ParameterError(f'{name} {value:g}: must be a positive number')
    return float(value)


def _run_settings(config: Config, args: argparse.Namespace, allowed: Sequence[str]):
    """Vehicle with --set applied (single values only) and the run's roughness."""
    points = grid(parse_assignments(args.set), allowed)
    if len(points) > 1:
        raise ParameterError('--set: a simulation takes single values, not lists')
    point = points[0] if points else {}
    a, label = roughness(config, args.track, point)
    return vehicle_with(config, point), a, label


def one_run(config: Config, args: argparse.Namespace, what: str):
    """Vehicle, roughness, track label, speed (km/h), duration (s), seed of one run."""
    vehicle, a, label = _run_settings(config, args, RIDE_NAMES)
    speed = speeds(args.speed)
    if len(speed) != 1:
        raise ParameterError(f'--speed: a {what} takes one speed')
    duration = positive(args.duration, '--duration', 0.0)
    seed = SPECS['seed'].check(args.seed if args.seed is not None else config['seed'], '--seed')
    return vehicle, a, label, speed[0], duration, seed


def given_speed(args: argparse.Namespace) -> float | None:
    """Return --speed (km/h), checked, or None."""
    if args.speed is None:
        return None
    speed = speeds(args.speed)
    if len(speed) != 1:
        raise ParameterError(f'--speed: {args.command} takes one speed')
    return speed[0]


def has_speed(path: Path) -> bool:
    """Say whether a bag can tell its speed (a /vehicle/speed topic or provenance), cheaply."""
    from ..bags.reader import custom_data, open_bag
    bag = open_bag(path)
    return SPEED_TOPIC in bag.topics or 'speed_kmh' in custom_data(bag)


def run_speed(args: argparse.Namespace, record: Any, made: dict[str, Any]
              ) -> tuple[float | None, str, list[str]]:
    """
    Return the run's speed (km/h, None: unknown), where it came from, and warnings.

    ``--speed``, else the mean of the bag's /vehicle/speed (read along by ``replay``; said
    when it varies by more than 5 %), else the bag's provenance (``speed_kmh``).
    """
    from ..interface.messages import decode_speeds
    if (given := given_speed(args)) is not None:
        return given, '--speed', []
    if record.kept.get(SPEED_TOPIC):
        _, measured = decode_speeds(record.kept[SPEED_TOPIC])
        if len(measured):
            kmh = measured / KMH
            mean = round(float(np.mean(kmh)), 6)     # not 249.99999999999997 from m/s
            warnings = [] if np.ptp(kmh) <= 0.05 * mean else [
                f'{SPEED_TOPIC}: the speed varies from {kmh.min():.0f} to {kmh.max():.0f} km/h; '
                f'the model takes one speed, the mean {mean:.0f} km/h']
            return SPECS['speed_kmh'].check(mean, SPEED_TOPIC), SPEED_TOPIC, warnings
    if 'speed_kmh' in made:
        return SPECS['speed_kmh'].check(float(made['speed_kmh']),
                                        "bag's custom_data speed_kmh"), \
            "the bag's custom_data", []
    return None, '', []


# option -> the route parameter it sets (read by ``route_settings``)
ROUTE_OPTIONS = {'route': 'route', 'reverse': 'route_reversed', 'route_start': 'route_start',
                 'stops': 'stops', 'dwell': 'dwell_time', 'acceleration': 'acceleration',
                 'deceleration': 'deceleration', 'rough_section': 'rough_sections',
                 'gnss_rate': 'gnss_rate', 'gnss_noise': 'gnss_noise',
                 'gnss_correlation': 'gnss_correlation_time'}


def route_settings(config: Config, args: argparse.Namespace):
    """
    Return the run's route settings (``pipeline.route.RouteSettings``), options over config.

    Each value checked by its parameter's rule and named by its option; an option that only
    a route uses, given without one, is an error.
    """
    from ..pipeline.route import RouteSettings
    values = {n: config[n] for n in ROUTE_OPTIONS.values() if n in config.settings}
    given = {}
    for option, name in ROUTE_OPTIONS.items():
        value = getattr(args, option, None)
        if value is None:
            continue
        flag = '--' + option.replace('_', '-')
        if option == 'rough_section':
            value = ','.join(value)
        if option == 'route' and not value.strip():
            raise ParameterError(f"{flag}: give 'default' or a GeoJSON file")
        given[name] = flag
        values[name] = SPECS[name].check(value, flag)
    if not values.get('route'):
        for name, flag in given.items():
            if name not in ('route', 'rough_sections'):
                raise ParameterError(f'{flag}: needs --route (default or a GeoJSON file)')
    return RouteSettings.from_values(values)


def route_text(route: Any, motion: Any) -> str:
    """Return what a summary's first line adds for a route or rough sections ('': neither)."""
    text = ''
    if motion is not None:
        stops = len(motion.profile.stops)
        text = (f' cruise on route {motion.route.name} ({motion.route.length / 1000:.1f} km'
                + (', reversed' if motion.direction < 0 else '')
                + f', from {motion.start:.0f} m, {stops} stop{"s" * (stops != 1)})')
    if route.rough_sections:
        text += f', {len(route.rough_sections)} rough section' \
            + 's' * (len(route.rough_sections) != 1)
    return text

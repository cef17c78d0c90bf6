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
The estimator's inputs as a command line gives them (``options.estimator_inputs``).

The config's estimator section is the default of each, so a bag is evaluated from the shell
as the live node would evaluate it.
"""

from __future__ import annotations

import argparse
from typing import Sequence

from ..comfort.weighting import rate_assessment
from ..config.parameters import (check_mountings, check_point_topics, Config, ESTIMATOR_NODE,
                                 load_config, parse_seat_options, SPECS)
from ..errors import ParameterError, RateError
from ..interface.seats import seat_points


def point_of(topic: str) -> str:
    """Point name from a topic: /carbody/rear/imu -> rear, /phone/imu/data -> phone."""
    parts = [p for p in topic.split('/') if p]
    while len(parts) > 1 and parts[-1] in ('imu', 'data', 'data_raw', 'raw'):
        parts.pop()
    return parts[-1] if parts else topic


def settings(config: Config, args: argparse.Namespace, points: Sequence[str] = (),
             spectrum_segment: float | None = None):
    """
    Return the estimator's settings: its config section, then the command line's.

    ``args``: the estimator inputs (``--weighting``, ``--sample-rate``, ``--mounting``,
    ``--units``, ``--stamps``, ``--seat``: the seats given replace the config's;
    ``--running``, ``--min-speed`` km/h, ``--speed-topic``, ``--gnss-topic``).
    ``spectrum_segment`` (s): keep the measured spectra with Welch segments this long.
    """
    weighting, sample_rate, mounting, units, stamps, seat = (
        getattr(args, name, None) for name in ('weighting', 'sample_rate', 'mounting', 'units',
                                               'stamps', 'seat'))
    from ..pipeline.records import EstimatorSettings
    node = config.node(ESTIMATOR_NODE)
    rate = node['sample_rate'] if sample_rate is None else \
        SPECS['sample_rate'].check(sample_rate, '--sample-rate')
    weighting = weighting or node['weighting']
    if rate is not None:      # refused before the bag is read: the estimator's rate rule
        try:
            rate_assessment(weighting, rate)
        except RateError as exc:
            source = '--sample-rate' if sample_rate is not None else \
                f"config file {config.path} ({ESTIMATOR_NODE}): parameter 'sample_rate'"
            raise ParameterError(f'{source}: {exc}') from None
    texts = node['mounting'] if mounting is None else mounting.split(';')
    where = '--mounting' if mounting is not None else f'config file {config.path}'
    specs = check_mountings(texts, list(points) or node['point_names'], where)
    units = node['units'] if units is None else SPECS['units'].check(units, '--units')
    stamps = node['stamps'] if stamps is None else SPECS['stamps'].check(stamps, '--stamps')
    seats = config.seats if seat is None else parse_seat_options(seat)
    ride = {name: node[name] if getattr(args, option, None) is None else
            SPECS[name].check(getattr(args, option), '--' + option.replace('_', '-'))
            for name, option in (('running', 'running'), ('min_speed_kmh', 'min_speed'),
                                 ('speed_topic', 'speed_topic'), ('gnss_topic', 'gnss_topic'))}
    return EstimatorSettings(rate, weighting, node['block_duration'],
                             node['evaluation_blocks'], tuple(specs), spectrum_segment,
                             units, stamps, seats=seats, running=ride['running'],
                             min_speed=ride['min_speed_kmh'] / 3.6,
                             speed_topic=ride['speed_topic'], gnss_topic=ride['gnss_topic'],
                             speed_class=node['speed_class_kmh'])


def weighting_only(config: Config, weighting: str | None):
    """Return the estimator's settings from the config with only ``--weighting`` given."""
    return settings(config, argparse.Namespace(weighting=weighting))


def read(args: argparse.Namespace, spectrum_segment: float | None = None):
    """Return the config, the IMU topics, their point names and the estimator's settings."""
    config = load_config(args.config)
    topics, points = topics_and_points(args, config)
    estimator = settings(config, args, points, spectrum_segment)
    # the seats against the points, here, before any bag: in `fleet` a bad seat was one
    # error row per bag (each then skipped on a rerun), not one line and exit 2
    seat_points(topics, points, estimator.seats, '--seat' if getattr(args, 'seat', None)
                else f'config file {config.path}: seats')
    return config, topics, points, estimator


def topics_and_points(args: argparse.Namespace, config: Config) -> tuple[list, list]:
    """Return the IMU topics and their point names: --topics/--points, else the config's."""
    # an empty --topics or --points is a mistake, not "use the config's"
    topics = SPECS['imu_topics'].check(args.topics, '--topics') \
        if args.topics is not None else config['imu_topics']
    if args.points is not None:
        points = SPECS['point_names'].check(args.points, '--points')
    elif args.topics is not None:
        points = [point_of(t) for t in topics]
    else:
        points = config['point_names'][:len(topics)]
    if len(points) != len(topics):
        raise ParameterError(f'--points: {len(points)} names for {len(topics)} topics')
    given = args.topics is not None or args.points is not None
    check_point_topics(topics, points, '--topics/--points' if given
                       else f'config file {config.path}')
    return list(topics), list(points)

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
``ride-comfort run``, ``record`` and ``play``: the commands that are a ROS 2 graph.

They reach ROS only through ``nodes.live`` (rclpy from the ros extra; no ROS install needed),
imported when the command runs, so the others work without rclpy.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
import sys
from typing import Any, Sequence

import numpy as np

from . import estimator_inputs, options, ride_inputs
from .common import interrupted, print_summary, print_warnings, PROG
from ..config.launch_support import SIMULATION_IDENTIFY_PERIOD
from ..config.parameters import (Config, ESTIMATOR_NODE, load_config, SIMULATOR_NODE, SPECS,
                                 VehicleParameters)
from ..errors import ParameterError
from ..interface import provenance
from ..interface.topics import imu_topic
from ..model.prediction import predict
from ..model.track import KMH, TRACK_QUALITIES
from ..model.vehicle import POINT_NAMES, VehicleModel


def add_parsers(subparsers) -> None:
    p = subparsers.add_parser('run', help='simulator, estimator and recorder as ROS 2 nodes '
                              '(rclpy from the ros extra; no ROS install needed)')
    options.speed(p)
    options.duration(p)
    p.add_argument('--rate-factor', type=float, default=4.0, metavar='F',
                   help='simulated seconds per wall-clock second (default 4; 0: as fast as '
                   'it can)')
    options.seed(p)
    options.vehicle_and_track(p)
    options.route(p)
    options.out_bag(p)
    options.compression(p)
    options.force(p)
    options.config_and_weighting(p)
    p.set_defaults(func=run)

    p = subparsers.add_parser('record', help="record the package's topics from a running "
                              'ROS 2 graph (rclpy from the ros extra)')
    options.out_bag(p)
    p.add_argument('--topics', metavar='T1,T2,...', help='topics to record (default: every '
                   'topic of the package)')
    p.add_argument('--duration', type=float, metavar='S', help='wall seconds to record '
                   '(default: until Ctrl-C / SIGTERM)')
    options.compression(p)
    options.config(p, "ros__parameters YAML (point names; default: the package's)")
    options.force(p)
    p.set_defaults(func=record)

    p = subparsers.add_parser('play', help="publish a bag's topics at their recorded pace "
                              '(rclpy from the ros extra)')
    options.bag(p, 'rosbag2 directory or .mcap / .db3 file')
    p.add_argument('--rate', type=float, default=1.0, metavar='R',
                   help='playback speed, 1 = as recorded (default 1)')
    p.add_argument('--clock', action='store_true', help='publish /clock with the recorded '
                   'time (40 Hz of bag time), for nodes on use_sim_time')
    p.add_argument('--topics', metavar='T1,T2,...', help='topics to play (default: all)')
    p.add_argument('--delay', type=float, default=1.0, metavar='S',
                   help='wall seconds for discovery before the first message (default 1)')
    p.set_defaults(func=play)


def _live(command: str):
    """Return ``nodes.live``, or a one-line error when rclpy is not installed."""
    try:
        from ..nodes import live
    except ImportError as exc:
        raise ParameterError(f'{command}: rclpy is not importable ({exc}); install the ros '
                             "extra: pip install 'ride_comfort_ros[ros]'") from None
    return live


def _counts(counts: dict[str, int]) -> str:
    """Return 'topic n, ...' of the topics with messages."""
    return ', '.join(f'{t} {n}' for t, n in counts.items() if n)


def _simulator_parameters(vehicle: VehicleParameters, roughness: float, label: str,
                          run: dict[str, Any]) -> dict[str, Any]:
    """Return the simulator node's parameters: the vehicle and track as resolved, and ``run``."""
    # every value this command resolved (its --config, --set, --track), not only the
    # changes: the node would otherwise start from the package's own config file
    parameters = {**{k: v for k, v in dataclasses.asdict(vehicle).items() if v is not None},
                  **run}
    if label in TRACK_QUALITIES:     # the track as resolved: a level by name, else A
        parameters['track_quality'] = label
    else:
        parameters['track_roughness_A'] = roughness
    return parameters


def _estimator_parameters(estimator: Any, config: Config,
                          points: Sequence[str]) -> dict[str, Any]:
    """Return the estimator node's parameters for the simulated IMUs of ``points``."""
    return {'imu_topics': [imu_topic(p) for p in points], 'point_names': list(points),
            'sample_rate': 'auto' if estimator.sample_rate is None else estimator.sample_rate,
            'weighting': estimator.weighting, 'block_duration': estimator.block_duration,
            'evaluation_blocks': estimator.evaluation_blocks,
            'stale_timeout': config.node(ESTIMATOR_NODE)['stale_timeout'],
            # the simulated IMUs sit level in the carbody frame: no 120-s mounting estimate
            # (as ride_comfort.launch.py runs it)
            'mounting': ['0,0,0'], 'units': 'm/s2',
            # condition monitoring against the package's vehicle: the simulated car
            'identify_period': SIMULATION_IDENTIFY_PERIOD,
            # the simulator offers its streams reliable: take them so (lossless under load)
            **{f'qos_overrides.{imu_topic(p)}.subscription.reliability': 'reliable'
               for p in points}}


def run(args: argparse.Namespace) -> int:
    """Run the two nodes and a recorder as a ROS 2 graph here (the pip wheels suffice)."""
    from ..pipeline.replay import replay
    config = load_config(args.config)
    vehicle, roughness, label, speed, duration, seed = ride_inputs.one_run(config, args, 'run')
    factor = SPECS['rate_factor'].check(args.rate_factor, '--rate-factor')
    estimator = estimator_inputs.weighting_only(config, args.weighting)
    sample_rate = config.node(SIMULATOR_NODE)['sample_rate']
    route = ride_inputs.route_settings(config, args)
    loaded = route.load()         # a bad route is refused before any node starts
    motion = route.motion(loaded, speed * KMH) if loaded is not None else None
    live = _live('run')
    points = list(POINT_NAMES)
    simulator = _simulator_parameters(vehicle, roughness, label, {
        'speed_kmh': speed, 'duration': duration, 'rate_factor': factor, 'seed': seed,
        'weighting': estimator.weighting, 'sample_rate': sample_rate,
        **route.parameters()})
    if route.route and loaded is not None and route.route != 'default':
        simulator['route'] = str(Path(route.route).resolve())   # the node's own directory
    made = provenance.simulated_run(args.command_line, vehicle, speed, seed, label,
                                    roughness, estimator.weighting, sample_rate, duration,
                                    config['vehicle_id'], route.provenance(motion))
    made['kind'] = 'live run'
    result = live.run(Path(args.out), points, simulator,
                      _estimator_parameters(estimator, config, points), made, args.force,
                      args.compression)
    print(f'{args.out}: recorded in {result.wall_seconds:.1f} s wall: {_counts(result.counts)}',
          file=sys.stderr)
    if result.interrupted:
        return interrupted(result, f'after {result.wall_seconds:.1f} s; bag {args.out} '
                           'closed with what was recorded')
    # the summary is the recorded bag's, evaluated as `replay BAG` evaluates it
    record = replay(Path(args.out), config.node(ESTIMATOR_NODE)['imu_topics'],
                    config.node(ESTIMATOR_NODE)['point_names'], estimator)
    record.summary['predicted'] = dict(zip(
        POINT_NAMES, map(float, predict(VehicleModel(vehicle), speed * KMH, roughness,
                                        estimator.weighting).n_mv[0, 0])))
    print_summary(f'{args.out}: {duration:g} s at {speed:g} km/h'
                  + ride_inputs.route_text(route, motion) + f', track {label}, seed '
                  f'{seed}, rate factor {factor:g}, weighting {estimator.weighting}',
                  record.summary, record.points)
    print_warnings(record.warnings, sys.stderr)
    return 0


def record(args: argparse.Namespace) -> int:
    """Record the package's topics (or --topics) from a running ROS 2 graph."""
    from ..config.launch_support import estimator_topics
    from ..interface.topics import package_topics
    live = _live('record')
    config = load_config(args.config)
    estimator = config.node(ESTIMATOR_NODE)
    # the package's topics, and the estimator's with this config (its seats' too)
    known = {**package_topics(estimator['point_names']),
             **estimator_topics(estimator['imu_topics'], estimator['point_names'],
                                config.seats, where=f'config file {config.path}')}
    if args.topics is not None:
        wanted = SPECS['imu_topics'].check(args.topics, '--topics')
        unknown = [t for t in wanted if t not in known]
        if unknown:
            raise ParameterError(f'--topics: {unknown[0]} is not a topic of this package (its '
                                 'type must be known before it is published): '
                                 + ', '.join(known))
        known = {t: known[t] for t in wanted}
    duration = args.duration or 0.0
    if duration < 0 or not np.isfinite(duration):
        raise ParameterError(f'--duration {duration:g}: must be a non-negative number of s')
    result = live.record(Path(args.out), known, duration,
                         provenance.base(args.command_line, 'recording', config['vehicle_id']),
                         args.force,
                         args.compression)
    print(f'{args.out}: {result.wall_seconds:.1f} s recorded: '
          f"{_counts(result.counts) or 'no message'}")
    return interrupted(result, f'after {result.wall_seconds:.1f} s; bag {args.out} closed '
                       'with what was recorded')


def play(args: argparse.Namespace) -> int:
    """Publish a bag's topics at their recorded pace, for the live estimator."""
    live = _live('play')
    rate = args.rate
    if not (np.isfinite(rate) and rate > 0):
        raise ParameterError(f'--rate {rate:g}: must be a positive number (1 = as recorded)')
    if not (np.isfinite(args.delay) and args.delay >= 0):
        raise ParameterError(f'--delay {args.delay:g}: must be a non-negative number of s')
    topics = SPECS['imu_topics'].check(args.topics, '--topics') \
        if args.topics is not None else None
    result = live.play(Path(args.bag), topics, rate, args.clock, args.delay)
    print(f'{args.bag}: played in {result.wall_seconds:.1f} s: '
          f"{_counts(result.counts) or 'no message'}")
    if result.unacknowledged:
        print(f'{PROG}: warning: a reader of ' + ', '.join(result.unacknowledged)
              + f' had not acknowledged every message {live.ACK_TIMEOUT:g} s after the end',
              file=sys.stderr)
    return interrupted(result, f'after {result.wall_seconds:.1f} s of playing {args.bag}')

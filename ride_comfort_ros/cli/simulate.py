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


"""``ride-comfort simulate``: track -> vehicle -> IMU -> estimator, recorded to an MCAP bag."""

from __future__ import annotations

import argparse
import sys

from . import estimator_inputs, options, ride_inputs
from .common import interrupted, print_running, print_summary, print_warnings
from ..config.parameters import load_config, SIMULATOR_NODE
from ..errors import ParameterError
from ..interface import provenance
from ..model.track import KMH


def add_parser(subparsers) -> None:
    p = subparsers.add_parser('simulate', help='simulate a run and record it to a rosbag2 '
                              'MCAP bag')
    options.speed(p)
    options.duration(p)
    options.seed(p)
    options.vehicle_and_track(p)
    p.add_argument('--sample-rate', type=float, metavar='HZ',
                   help='simulated IMU sample rate in Hz (default from config: 500)')
    options.route(p)
    options.out_bag(p)
    options.compression(p, ': ~6.5 MB per simulated minute, none: ~38 MB')
    options.force(p)
    options.config_and_weighting(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Track -> vehicle -> IMU -> estimator, recorded to a rosbag2 MCAP bag."""
    from ..pipeline.simulate import simulate
    config = load_config(args.config)
    vehicle, roughness, label, speed, duration, seed = ride_inputs.one_run(config, args,
                                                                           'simulation')
    sample_rate = ride_inputs.positive(args.sample_rate, '--sample-rate',
                                       config.node(SIMULATOR_NODE)['sample_rate'])
    if round(duration * sample_rate) < 1:
        raise ParameterError(f'--duration {duration:g}: shorter than one sample period at '
                             f'{sample_rate:g} Hz ({1 / sample_rate:g} s); the bag would hold '
                             'no IMU message')
    estimator = estimator_inputs.weighting_only(config, args.weighting)
    weighting = estimator.weighting
    route = ride_inputs.route_settings(config, args)
    loaded = route.load()
    motion = route.motion(loaded, speed * KMH) if loaded is not None else None
    made = provenance.simulated_run(args.command_line, vehicle, speed, seed, label,
                                    roughness, weighting, sample_rate, duration,
                                    config['vehicle_id'], route.provenance(motion))
    record = simulate(vehicle, speed * KMH, duration, roughness, seed, sample_rate,
                      args.out, estimator, compression=args.compression, force=args.force,
                      custom_data=made, route=route)
    print_summary(f'{args.out}: {record.duration:g} s at {speed:g} km/h'
                  + ride_inputs.route_text(route, motion) + f', track {label}, '
                  f'seed {seed}, {sample_rate:g} Hz, weighting {weighting}',
                  record.summary, record.points)
    if motion is not None or record.running.get('excluded'):   # a constant run: all ran
        print_running(record.running)
    print_warnings(record.warnings, sys.stderr)
    return interrupted(record, f'after {record.duration:g} of {duration:g} s simulated; bag '
                       f'{args.out} closed with its {record.messages_written} messages')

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
What the comfort methods cost ``replay``: every method against N_MV and Cc only.

A simulated run (3 IMU topics at 500 Hz) written as rosbag2 MCAP by ``simulate`` is
replayed with ``EstimatorSettings(methods=True)`` (the default: N_MV, N_VD, ISO 2631-1,
Sperling) and ``EstimatorSettings(methods=False)`` (N_MV and Cc only: the replay before the
methods), interleaved so that a change in the shared machine's load hits both alike; the
best of ``--repeats`` of each is kept (the least disturbed run), and beside it the median of
the ratios of each pair run one after the other (another job's load on the shared machine
stretches whichever run it overlaps; two neighbours in time share most of it). Issue 22's
bound: ratio <= 1.3.

Run: python bench/bench_methods.py [--minutes M] [--repeats N]   (default 4 min, 7 pairs)
      python bench/bench_methods.py --profile   (also: where the methods' time goes)
"""

import argparse
import cProfile
from pathlib import Path
import pstats
import tempfile
import time

import numpy as np
from ride_comfort_ros.config.parameters import load_config
from ride_comfort_ros.model.track import KMH, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import POINT_NAMES
from ride_comfort_ros.pipeline.records import EstimatorSettings
from ride_comfort_ros.pipeline.replay import replay
from ride_comfort_ros.pipeline.simulate import simulate

TOPICS = [f'/carbody/{p}/imu' for p in POINT_NAMES]
BOUND = 1.3          # issue 22: replay with every method at most 1.3 x the time without


def seconds(path: Path, methods: bool) -> tuple[float, int]:
    """Wall seconds of one replay of ``path``, and the IMU messages it read."""
    t = time.perf_counter()
    record = replay(path, TOPICS, list(POINT_NAMES), EstimatorSettings(methods=methods))
    return time.perf_counter() - t, sum(record.counts.values())


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--minutes', type=float, default=4.0)
    parser.add_argument('--repeats', type=int, default=7)
    parser.add_argument('--profile', action='store_true',
                        help='profile one replay of each and print the top functions')
    args = parser.parse_args()
    vehicle = load_config().vehicle
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'plain'
        simulate(vehicle, 250.0 * KMH, args.minutes * 60, ROUGHNESS_A['low'], 0, 500.0, bag,
                 progress=lambda done, total: None)
        for methods in (True, False):    # the weighting designs are cached per process
            seconds(bag, methods)
        times: dict[bool, list[float]] = {True: [], False: []}
        n = 0
        for k in range(args.repeats):
            # alternate which goes first, so that neither always follows the other's cache
            for methods in ((False, True) if k % 2 == 0 else (True, False)):
                t, n = seconds(bag, methods)
                times[methods].append(t)
        best = {m: min(t) for m, t in times.items()}
        pairs = float(np.median(np.divide(times[True], times[False])))
        print(f'{n:,} IMU messages ({args.minutes:g} min, 3 x 500 Hz), best of '
              f'{args.repeats}, interleaved')
        print(f'{"replay":34s} {"s":>7s} {"msg/s":>10s}')
        for methods, label in ((False, 'N_MV and Cc only (methods=False)'),
                               (True, 'every method (methods=True)')):
            print(f'{label:34s} {best[methods]:7.2f} {n / best[methods]:10,.0f}')
        for what, ratio in (('best of each', best[True] / best[False]),
                            ('median of the pairs', pairs)):
            print(f'ratio every method / N_MV only, {what}: {ratio:.3f} (bound {BOUND:g}: '
                  f'{"within" if ratio <= BOUND else "ABOVE"})')
        if args.profile:
            for methods in (False, True):
                profile = cProfile.Profile()
                profile.runcall(replay, bag, TOPICS, list(POINT_NAMES),
                                EstimatorSettings(methods=methods))
                print(f'\n--- methods={methods}: top 15 by own time')
                pstats.Stats(profile).sort_stats('tottime').print_stats(15)


if __name__ == '__main__':
    main()

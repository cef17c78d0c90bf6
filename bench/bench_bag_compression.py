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
Bag size and simulate rate per MCAP chunk compression, beside 'none' from the same run.

``simulate`` (track, vehicle, 3 IMUs at 500 Hz, estimator, bag) for M simulated minutes
with each compression; then ``replay`` of each bag. Prints MB per simulated minute, the
simulation's multiple of real time (wall time of ``simulate`` alone, imports excluded) and
the replay rate. The default (``bag.DEFAULT_COMPRESSION``) is the smallest whose simulate
stays at or above 50x real time.

Run: python bench/bench_bag_compression.py [--minutes M]   (default 2)
"""

import argparse
from pathlib import Path
import tempfile
import time

from ride_comfort_ros.bags.mcap_writer import COMPRESSIONS
from ride_comfort_ros.config.parameters import load_config
from ride_comfort_ros.interface.topics import imu_topic
from ride_comfort_ros.model.track import KMH, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import POINT_NAMES
from ride_comfort_ros.pipeline.replay import replay
from ride_comfort_ros.pipeline.simulate import simulate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--minutes', type=float, default=2.0)
    args = parser.parse_args()
    duration = 60.0 * args.minutes
    vehicle = load_config().vehicle
    topics = [imu_topic(p) for p in POINT_NAMES]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for compression in COMPRESSIONS:
            bag = Path(tmp) / compression
            start = time.perf_counter()
            simulate(vehicle, 250 * KMH, duration, ROUGHNESS_A['low'], 0, 500.0, bag,
                     compression=compression, progress=lambda *a: None)
            wall = time.perf_counter() - start
            size = sum(f.stat().st_size for f in bag.iterdir()) / 1e6
            start = time.perf_counter()
            record = replay(bag, topics, list(POINT_NAMES))
            read = time.perf_counter() - start
            rows.append((compression, size / args.minutes, duration / wall,
                         sum(record.counts.values()) / read))
    base = rows[0]
    print(f'{args.minutes:g} simulated minutes at 250 km/h, 500 Hz; baseline: none')
    print(f"{'compression':12s} {'MB/min':>8s} {'x none':>7s} {'simulate x real time':>21s} "
          f"{'x none':>7s} {'replay IMU msg/s':>17s} {'x none':>7s}")
    for name, mb, rate, msgs in rows:
        print(f'{name:12s} {mb:8.2f} {mb / base[1]:7.3f} {rate:21.0f} {rate / base[2]:7.2f} '
              f'{msgs:17.0f} {msgs / base[3]:7.2f}')


if __name__ == '__main__':
    main()

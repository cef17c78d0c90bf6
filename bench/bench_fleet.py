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
``ride-comfort fleet`` throughput per engine and worker count, beside a serial baseline.

N simulated bags of M minutes (3 IMUs at 500 Hz, seeds 1..N; kept in --bags for the next
run). Baseline: ``fleet.bag_rows`` on every bag in a plain loop in this process (no engine,
no Parquet). Then ``run_fleet`` into a fresh RESULTS: local with 1 and 2 workers, dask
(LocalCluster on 127.0.0.1) with 2, the 2-worker runs best of two. Prints wall time, IMU
messages/s, speed-up over the 1-worker pool, Dask's overhead over the 2-worker pool (with
and without the LocalCluster's start-up, timed on its own), the largest worker RSS, and
what the fleet day of the issue (100 trains x 12 h x 3 x 500 Hz = 6.5e9 messages) needs
in cores at the 2-worker rate per core. Every run's rows are checked equal to the first's.

Run: python bench/bench_fleet.py [--bags DIR] [--count N] [--minutes M]  (default 20 x 10)
"""

import argparse
import os
from pathlib import Path
import resource
import shutil
import tempfile
import time

from ride_comfort_ros.bags.writer import package_version
from ride_comfort_ros.config.parameters import load_config
from ride_comfort_ros.fleet.engines import open_engine, run_fleet
from ride_comfort_ros.fleet.results import read_results, ResultsStore
from ride_comfort_ros.fleet.rows import bag_rows, find_bags, FleetSettings
from ride_comfort_ros.interface.topics import imu_topic
from ride_comfort_ros.model.track import KMH, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import POINT_NAMES
from ride_comfort_ros.pipeline.simulate import simulate

DAY_MESSAGES = 100 * 12 * 3600 * 3 * 500      # the fleet day: 6.48e9
IMU_BYTES = 332                              # one serialised carbody Imu message


def _make_bags(directory: Path, count: int, minutes: float) -> list[str]:
    vehicle = load_config().vehicle
    directory.mkdir(parents=True, exist_ok=True)
    for seed in range(1, count + 1):
        bag = directory / f'run_{seed:03d}'
        if not (bag / 'metadata.yaml').is_file():
            shutil.rmtree(bag, ignore_errors=True)
            simulate(vehicle, 250 * KMH, 60.0 * minutes, ROUGHNESS_A['low'], seed, 500.0, bag,
                     progress=lambda *a: None)
    return find_bags([directory])[:count]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--bags', type=Path, default=Path(tempfile.gettempdir())
                        / 'ride_comfort_bench_fleet')
    parser.add_argument('--count', type=int, default=20)
    parser.add_argument('--minutes', type=float, default=10.0)
    args = parser.parse_args()
    start = time.perf_counter()
    bags = _make_bags(args.bags, args.count, args.minutes)
    print(f'{len(bags)} bags of {args.minutes:g} min in {args.bags} '
          f'({time.perf_counter() - start:.0f} s to make or find)')
    settings = FleetSettings(tuple(imu_topic(p) for p in POINT_NAMES), tuple(POINT_NAMES),
                             package_version=package_version())
    start = time.perf_counter()
    serial = [r for bag in bags for r in bag_rows(bag, settings)]
    serial_wall = time.perf_counter() - start
    messages = sum(r['messages'] for r in serial if r['kind'] == 'bag')
    rows = {}
    print(f'{"run":<26}{"wall s":>8}{"IMU msg/s":>12}{"per core":>11}')
    print(f'{"baseline: serial loop":<26}{serial_wall:8.1f}{messages / serial_wall:12,.0f}'
          f'{messages / serial_wall:11,.0f}')
    with tempfile.TemporaryDirectory() as tmp:
        for engine, workers in (('local', 1), ('local', 2), ('dask', 2)):
            walls = []
            for attempt in range(1 if workers == 1 else 2):    # best of 2 for the pair
                out = Path(tmp) / f'{engine}_{workers}_{attempt}'
                summary = run_fleet(bags, settings, ResultsStore(out), engine, workers)
                assert not summary.failed, summary.failed
                walls.append(summary.wall_seconds)
            rows[engine, workers] = (min(walls), read_results(out).to_pylist())
            wall = min(walls)
            print(f'{engine + " x " + str(workers):<26}{wall:8.1f}{messages / wall:12,.0f}'
                  f'{messages / wall / workers:11,.0f}')
        start = time.perf_counter()         # the LocalCluster's fixed cost, on its own
        open_engine('dask', 2).close()
        startup = time.perf_counter() - start
    first = rows['local', 1][1]
    assert all(r == first for _, r in rows.values()), 'rows differ between runs'
    one, two, dask = (rows[k][0] for k in (('local', 1), ('local', 2), ('dask', 2)))
    per_core = messages / two / 2
    print(f'speed-up of 2 workers over 1 (local): {one / two:.2f}x '
          f'(cores here: {os.cpu_count()})')
    print(f"Dask's overhead over the 2-worker pool: {100 * (dask / two - 1):+.1f} % "
          f'({100 * ((dask - startup) / two - 1):+.1f} % without the {startup:.1f} s it '
          'takes to start and stop the LocalCluster)')
    print(f'rows identical across the three runs: {len(first)} rows')
    # the largest resident set of any worker process this script started (the pools' and
    # the LocalCluster's): what one worker needs, against the size of one bag
    worker_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    bag_mb = sum(f.stat().st_size for f in Path(bags[0]).iterdir()) / 1e6
    print(f'largest worker RSS: {worker_mb:.0f} MB; one bag: {bag_mb:.0f} MB on disk, '
          f'{messages / len(bags) * IMU_BYTES / 1e6:.0f} MB of IMU messages')
    print(f'fleet day of {DAY_MESSAGES:.2e} IMU messages at {per_core:,.0f} msg/s per core: '
          f'{DAY_MESSAGES / per_core / 3600:.1f} core-hours; {DAY_MESSAGES / per_core / 86400:.1f}'
          f' cores to keep up (24 h), {DAY_MESSAGES / per_core / (8 * 3600):.1f} cores to do '
          'it overnight (8 h)')


if __name__ == '__main__':
    main()

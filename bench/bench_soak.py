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
Soak: memory stays flat over long runs (resident set size at 10 %, 50 %, 100 %).

1. ``simulate`` (the command's pipeline: track, vehicle, 3 IMUs at 500 Hz, estimator,
   zstd bag) for H hours of simulated time (default 2).
2. The estimator as ``replay`` runs it (``ComfortMonitor``, three points, auto rate and
   mounting, and the ``ComfortRecord`` that keeps the rolling series for the CSVs and the
   figure) over D simulated hours (default 24) of seeded noise on gravity, in 10-s chunks.
3. The estimator as the node runs it: the monitor alone, nothing kept, D hours again.

Baseline, from the same run: the process's RSS once everything is imported and the
first chunk has run. Each phase prints RSS at 10 %, 50 % and 100 % of its run and the
growth from 10 % to 100 %, per simulated hour.

Run: python bench/bench_soak.py [--sim-hours H] [--estimator-hours D]
"""

import argparse
from pathlib import Path
import tempfile
import time

import numpy as np
from ride_comfort_ros.comfort.estimator import ComfortMonitor, NS
from ride_comfort_ros.config.parameters import load_config
from ride_comfort_ros.model.track import KMH, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import POINT_NAMES
from ride_comfort_ros.pipeline.records import ComfortRecord
from ride_comfort_ros.pipeline.simulate import simulate

MARKS = (0.1, 0.5, 1.0)
FS = 500.0


def rss_mb() -> float:
    """Resident set size of this process now (MB), from /proc (not the peak)."""
    for line in Path('/proc/self/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError('no VmRSS in /proc/self/status')


class Marks:
    """RSS at the first progress report at or past each mark."""

    def __init__(self) -> None:
        self.at: dict[float, float] = {}

    def __call__(self, done: float, total: float) -> None:
        for mark in MARKS:
            if mark not in self.at and done >= mark * total - 1e-9:
                self.at[mark] = rss_mb()


def soak_simulate(hours: float, out: Path) -> tuple[Marks, float]:
    config = load_config()
    marks = Marks()
    start = time.perf_counter()
    simulate(config.vehicle, 250 * KMH, hours * 3600.0, ROUGHNESS_A['low'], 0, FS, out,
             progress=marks)
    return marks, time.perf_counter() - start


def soak_estimator(hours: float, keep: bool) -> tuple[Marks, float, float]:
    monitor = ComfortMonitor(list(POINT_NAMES))
    record = ComfortRecord(list(POINT_NAMES)) if keep else None
    rng = np.random.default_rng(0)
    chunk = int(10 * FS)
    total = int(hours * 3600 * FS)
    marks = Marks()
    baseline = None
    start = time.perf_counter()
    for done in range(0, total, chunk):
        t = 1000 * NS + (done + np.arange(chunk)) * int(NS / FS)
        for point in POINT_NAMES:
            force = rng.normal(0.0, 0.3, (chunk, 3))
            force[:, 2] += 9.80665
            result = monitor.step(point, t, force)
            if record is not None:
                record.add(result)
        if baseline is None:
            baseline = rss_mb()
        marks(done + chunk, total)
    monitor.finish()
    return marks, time.perf_counter() - start, baseline


def report(name: str, marks: Marks, hours: float, wall: float, baseline: float) -> None:
    at = [marks.at[m] for m in MARKS]
    growth = (at[2] - at[0]) / (0.9 * hours)
    print(f'{name}: {hours:g} simulated h in {wall:.0f} s wall; RSS MB baseline '
          f'{baseline:.1f}, at 10 % {at[0]:.1f}, 50 % {at[1]:.1f}, 100 % {at[2]:.1f}; '
          f'growth 10->100 % {growth:+.2f} MB per simulated hour')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--sim-hours', type=float, default=2.0)
    parser.add_argument('--estimator-hours', type=float, default=24.0)
    args = parser.parse_args()
    baseline = rss_mb()
    with tempfile.TemporaryDirectory() as tmp:
        marks, wall = soak_simulate(args.sim_hours, Path(tmp) / 'soak')
        size = sum(f.stat().st_size for f in (Path(tmp) / 'soak').iterdir()) / 1e6
        report('simulate', marks, args.sim_hours, wall, baseline)
        print(f'  bag {size:.0f} MB, {args.sim_hours * 3600 / wall:.0f}x real time')
    for name, keep in (('estimator + record (replay)', True), ('estimator alone (node)', False)):
        marks, wall, baseline = soak_estimator(args.estimator_hours, keep)
        report(name, marks, args.estimator_hours, wall, baseline)
        print(f'  {args.estimator_hours * 3600 * FS * 3 / wall / 1e6:.2f} M samples/s')


if __name__ == '__main__':
    main()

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
Measure what the running rule costs (issue 28), replay and fleet.

Replay with its speed and GNSS topics against replay without them, and the fleet's
throughput against an earlier checkout.

1. ``replay`` of one simulated route bag (3 IMUs at 500 Hz, /vehicle/speed at 10 Hz,
   /vehicle/gnss/fix at 5 Hz; M minutes), the rule on (``running auto``: both topics read,
   decoded, differentiated, every block judged) against off (``running all``, speed and
   GNSS topics ``none``), interleaved, R rounds, best and median of each. Target: <= 1.10.
2. With ``--base DIR`` (a checkout of an earlier commit, e.g. ``git worktree add /tmp/base
   20dded7``): ``fleet.bag_rows`` over N constant-speed bags in a plain loop (one core), in
   a subprocess of this checkout and of DIR, interleaved; messages per second of each, in
   the steady state a fleet worker is in (the first bag evaluated once untimed: one-off
   costs such as rosbags' generating the TwistStamped classes, 0.15 s, would otherwise
   weigh on 3 bags what they weigh on thousands). Target: within 10 %.

Run: python bench/bench_running.py [--minutes 10] [--rounds 3] [--base DIR] [--bags N]
"""

import argparse
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

CLI = [sys.executable, '-m', 'ride_comfort_ros.cli']
HERE = Path(__file__).resolve().parents[1]
ROWS = """
import sys, time
from ride_comfort_ros.fleet.rows import bag_rows, FleetSettings
from ride_comfort_ros.interface.topics import imu_topic
from ride_comfort_ros.model.vehicle import POINT_NAMES
bags = sys.argv[1:]
settings = FleetSettings(tuple(imu_topic(p) for p in POINT_NAMES), tuple(POINT_NAMES))
bag_rows(bags[0], settings)     # warm-up: one-off costs (type store, designs) not timed
start = time.perf_counter()
messages = 0
for bag in bags:
    rows = bag_rows(bag, settings)
    messages += sum(r['messages'] or 0 for r in rows if r['kind'] == 'bag')
print(messages / (time.perf_counter() - start))
"""


def timed(command: list[str], env: dict | None = None) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, env=env)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--minutes', type=float, default=10.0)
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--base', type=Path, help='a checkout of an earlier commit')
    parser.add_argument('--bags', type=int, default=3)
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix='bench_running_'))
    route = work / 'route'
    subprocess.run(CLI + ['simulate', '--speed', '200', '--duration', f'{60 * args.minutes:g}',
                          '--route', 'default', '--stops', '12000', '--dwell', '120',
                          '--out', str(route)], check=True, capture_output=True)
    on = CLI + ['replay', str(route), '--json']
    off = on + ['--running', 'all', '--speed-topic', 'none', '--gnss-topic', 'none']
    times: dict[str, list[float]] = {'on': [], 'off': []}
    for _ in range(args.rounds):
        times['off'].append(timed(off))
        times['on'].append(timed(on))
    print(f'replay of a {args.minutes:g}-min route bag (3 IMUs at 500 Hz, speed 10 Hz, '
          f'GNSS 5 Hz), {args.rounds} rounds interleaved:')
    for name in ('off', 'on'):
        print(f'  running {name:3s}: best {min(times[name]):6.2f} s, median '
              f'{statistics.median(times[name]):6.2f} s')
    print(f'  ratio on/off: best {min(times["on"]) / min(times["off"]):.3f}, median '
          f'{statistics.median(times["on"]) / statistics.median(times["off"]):.3f} '
          '(target <= 1.10)')
    if args.base is not None:
        bags = []
        for seed in range(1, args.bags + 1):
            bag = work / f'run_{seed}'
            subprocess.run(CLI + ['simulate', '--speed', '250', '--duration',
                                  f'{60 * args.minutes:g}', '--seed', str(seed), '--out',
                                  str(bag)], check=True, capture_output=True)
            bags.append(str(bag))
        rates: dict[str, list[float]] = {'this': [], 'base': []}
        for _ in range(args.rounds):
            for name, tree in (('base', args.base), ('this', HERE)):
                env = {**os.environ, 'PYTHONPATH': str(tree)}
                out = subprocess.run([sys.executable, '-c', ROWS, *bags], check=True,
                                     capture_output=True, text=True, env=env, cwd=work)
                rates[name].append(float(out.stdout.strip().splitlines()[-1]))
        print(f'fleet.bag_rows over {args.bags} constant-speed bags of {args.minutes:g} min, '
              f'one core, {args.rounds} rounds interleaved (IMU messages/s):')
        for name in ('base', 'this'):
            print(f'  {name:4s}: best {max(rates[name]):,.0f}, median '
                  f'{statistics.median(rates[name]):,.0f}')
        print(f'  this/base: best {max(rates["this"]) / max(rates["base"]):.3f}, median '
              f'{statistics.median(rates["this"]) / statistics.median(rates["base"]):.3f} '
              '(target >= 0.90)')
    return 0


if __name__ == '__main__':
    sys.exit(main())

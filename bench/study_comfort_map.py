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
The comfort map's targets (issue 28) on simulated runs: a track fault and a vehicle fault.

A 20-km line with a bend (a GeoJSON LineString), the same track (seed 0) under every run:
10 runs from two vehicles, both directions, each departing from its own end at its own
cruise speed (190-210 km/h), GNSS at 5 Hz with 1.5 m of noise. Two fleets:

* ``track``: a 300-m rough section (roughness x6) at 11.0-11.3 km, both vehicles healthy;
  the target: the map's worst cell within 200 m of it, called a track fault, no vehicle
  fault;
* ``vehicle``: no rough section, vehicle B's secondary vertical damping 30 % weaker; the
  target: B called a vehicle fault, no track fault.

Each fleet is ``simulate`` x 10, ``fleet`` over the bags, ``fleet-report``; the script
prints the calls and the numbers behind them.

    python bench/study_comfort_map.py [--runs 10] [--keep DIR]
"""

import argparse
import json
import math
from pathlib import Path
import subprocess
import sys
import tempfile
import time

CLI = [sys.executable, '-m', 'ride_comfort_ros.cli']
LINE_M = 20_000.0
SECTION = (11_000.0, 11_300.0)
DAMPING = 34_300.0           # N*s/m, the package car's secondary vertical damping


def line_geojson(path: Path) -> Path:
    """Write a 20-km line: 10 km north-east, a 60-degree bend, 10 km east-north-east."""
    lat0, lon0, radius = 48.0, 11.0, 6_371_008.8
    points, east, north = [], 0.0, 0.0
    for k in range(0, 201):
        d = k * 100.0
        heading = math.radians(45.0 if d <= 10_000 else 75.0)
        if k:
            east += 100.0 * math.sin(heading)
            north += 100.0 * math.cos(heading)
        points.append([lon0 + math.degrees(east / (radius * math.cos(math.radians(lat0)))),
                       lat0 + math.degrees(north / radius)])
    path.write_text(json.dumps({'type': 'LineString', 'coordinates': points}))
    return path


def simulate(out: Path, route: Path, reverse: bool, speed: float, extra: list[str]) -> float:
    # long enough to run the whole line from standing: 20 km at cruise, the start, the stop
    duration = LINE_M / (speed / 3.6) + 2 * (speed / 3.6) / 0.5 + 30
    start = time.monotonic()
    subprocess.run(CLI + ['simulate', '--speed', f'{speed:g}', '--duration', f'{duration:.0f}',
                          '--route', str(route), '--out', str(out), '--seed', '0',
                          *(['--reverse'] if reverse else []), *extra],
                   check=True, capture_output=True)
    return time.monotonic() - start


def fleet(name: str, work: Path, route: Path, runs: int, extra_a: list[str],
          extra_b: list[str]) -> dict:
    bags = work / name / 'bags'
    bags.mkdir(parents=True)
    spent = 0.0
    for k in range(runs):
        vehicle = 'A' if k % 2 == 0 else 'B'
        reverse = (k // 2) % 2 == 1
        speed = 190.0 + 20.0 * k / max(runs - 1, 1)
        spent += simulate(bags / f'{vehicle}_{k:02d}', route, reverse, speed,
                          extra_a if vehicle == 'A' else extra_b)
    vehicles = work / name / 'vehicles.yaml'
    vehicles.write_text("'*/A_*': A\n'*/B_*': B\n")
    results, report = work / name / 'results', work / name / 'report'
    start = time.monotonic()
    subprocess.run(CLI + ['fleet', str(bags), '--out', str(results), '--vehicles',
                          str(vehicles)], check=True, capture_output=True)
    evaluated = time.monotonic() - start
    subprocess.run(CLI + ['fleet-report', str(results), '--out', str(report)], check=True,
                   capture_output=True)
    page = (report / 'report.md').read_text()
    features = json.loads((report / 'comfort_map.geojson').read_text())['features']
    return {'simulated_s': spent, 'fleet_s': evaluated, 'page': page, 'features': features}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', type=int, default=10)
    parser.add_argument('--keep', type=Path, help='keep the bags and reports here')
    args = parser.parse_args()
    work = args.keep or Path(tempfile.mkdtemp(prefix='comfort_map_'))
    work.mkdir(parents=True, exist_ok=True)
    route = line_geojson(work / 'line.geojson')
    rough = ['--rough-section', f'{SECTION[0]:g}:{SECTION[1]:g}:6']
    weak = ['--set', f'secondary_vertical_damping={0.7 * DAMPING:g}']
    for name, a, b in (('track', rough, rough), ('vehicle', [], weak)):
        got = fleet(name, work, route, args.runs, a, b)
        cells = sorted(got['features'], key=lambda f: -(f['properties'].get('cc_median') or 0))
        worst = cells[0]['properties'] if cells else {}
        print(f'== {name} fleet: {args.runs} runs simulated in {got["simulated_s"]:.0f} s, '
              f'evaluated in {got["fleet_s"]:.0f} s')
        print(f'   worst cell: {json.dumps(worst)}')
        section = [line for line in got['page'].splitlines()
                   if 'fault' in line.lower() or 'vehicle' in line.lower()][:12]
        print('\n'.join('   ' + line for line in section))
    print(f'(bags and reports in {work})')
    return 0


if __name__ == '__main__':
    sys.exit(main())

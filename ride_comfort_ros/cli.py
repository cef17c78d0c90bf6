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
The ``ride-comfort`` command line (no ROS needed). Its forms are a contract for scripts.

Every expected failure (bad parameter, bad file, bad bag) ends with one line on stderr,
``ride-comfort: error: ...``, and exit code 2; nothing computed or recorded is discarded.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from typing import Any, Sequence

import numpy as np

from .errors import ParameterError, RideComfortError
from .parameters import SPECS, VEHICLE_NAMES, Config, load_config, parse_assignments
from .spectral import predict
from .track import KMH, roughness_for
from .vehicle import POINT_NAMES, VehicleModel

PROG = 'ride-comfort'
EXIT_USAGE = 2


def _float_list(text: str, where: str) -> list[float]:
    values = []
    for item in text.split(','):
        try:
            values.append(float(item))
        except ValueError:
            raise ParameterError(f'{where} {text!r}: {item!r} is not a number') from None
    return values


def _speeds(text: str) -> list[float]:
    speeds = _float_list(text, '--speed')
    for s in speeds:
        if not (np.isfinite(s) and s > 0.0):
            raise ParameterError(f'--speed {text!r}: speed {s:g} km/h must be positive')
    return speeds


def _roughness(config: Config, track: str | None, point: dict[str, Any]) -> tuple[float, str]:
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


def _grid(assignments: dict[str, list[str]], allowed: Sequence[str]) -> list[dict[str, Any]]:
    """Cartesian product of the --set lists, each value checked against its rule."""
    for name in assignments:
        if name not in allowed:
            raise ParameterError(f"--set {name}: not a parameter this command varies")
    names = list(assignments)
    checked = [[SPECS[n].check(raw, f'--set {n}') for raw in assignments[n]] for n in names]
    return [dict(zip(names, combo)) for combo in itertools.product(*checked)] if names else []


def cmd_predict(args: argparse.Namespace) -> int:
    """Spectral N_MV (paper eq. 47) over the grid of speeds and --set values."""
    config = load_config(args.config)
    speeds = _speeds(args.speed)
    grid = _grid(parse_assignments(args.set), VEHICLE_NAMES + ('track_roughness_A',))
    weighting = args.weighting or config['weighting']
    groups: dict[tuple[float, str], list[tuple[dict, VehicleModel]]] = {}
    for point in grid or [{}]:
        changes = {k: v for k, v in point.items() if k in VEHICLE_NAMES}
        vehicle = config.vehicle.replace('--set', **changes) if changes else config.vehicle
        key = _roughness(config, args.track, point)
        groups.setdefault(key, []).append((point, VehicleModel(vehicle)))
    rows = []
    for (roughness, track_label), entries in groups.items():
        result = predict([m for _, m in entries], np.asarray(speeds) * KMH, roughness,
                         weighting)
        for i, (point, _) in enumerate(entries):
            for j, speed in enumerate(speeds):
                rows.append({
                    'speed_kmh': speed, **point, 'track': track_label,
                    'weighting': weighting, 'convention': 'gaussian_eq47',
                    'n_mv': dict(zip(POINT_NAMES, map(float, result.n_mv[i, j]))),
                    'a_rms_weighted': dict(zip(POINT_NAMES,
                                               map(float, result.a_rms_weighted[i, j]))),
                })
    if args.json:
        for row in rows:
            print(json.dumps(row))
    else:
        _print_table(rows, list(grid[0]) if grid else [])
    return 0


def _print_table(rows: list[dict], varied: list[str]) -> None:
    from .comfort import comfort_class
    header = ['speed km/h'] + varied + [f'N_MV {p}' for p in POINT_NAMES] + \
        [f'a_w {p} m/s2' for p in POINT_NAMES]
    lines = []
    for row in rows:
        lines.append([f"{row['speed_kmh']:g}"] + [f'{row[n]:g}' for n in varied]
                     + [f"{row['n_mv'][p]:.3f} ({comfort_class(row['n_mv'][p])})"
                        for p in POINT_NAMES]
                     + [f"{row['a_rms_weighted'][p]:.4f}" for p in POINT_NAMES])
    widths = [max(len(h), *(len(r[i]) for r in lines)) for i, h in enumerate(header)]
    first = rows[0]
    print(f"# N_MV = 6 Phi^-1(0.95) a_rms^Wab (paper eq. 47), weighting {first['weighting']}, "
          f"track {first['track']}")
    print('  '.join(h.rjust(w) for h, w in zip(header, widths)))
    for r in lines:
        print('  '.join(c.rjust(w) for c, w in zip(r, widths)))


def cmd_figures(args: argparse.Namespace) -> int:
    """The paper's Figures 2-7 (PNG) and Tables 3-6 (Markdown and CSV)."""
    from .figures import write_all
    config = load_config(args.config)
    for path in write_all(config, args.out, weighting=args.weighting or config['weighting']):
        print(path)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG, description='Railway ride comfort (EN 12299 N_MV) of a flexible-carbody '
        'passenger car: spectral prediction, simulation and bag replay.')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument('--config', metavar='FILE', help='ros__parameters YAML (default: the '
                       "package's config/ride_comfort.yaml)")
        p.add_argument('--weighting', choices=('en12299', 'iso2631'),
                       help='W_b constant set (default from the config: en12299)')

    p = sub.add_parser('predict', help='spectral N_MV (paper eq. 47) over a grid')
    p.add_argument('--speed', required=True, metavar='KMH',
                   help='speed in km/h, or a comma-separated list')
    p.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                   help='override a vehicle parameter (or track_roughness_A); VALUE may be '
                   'a comma-separated list; repeatable')
    p.add_argument('--track', choices=('low', 'high'), help='ORE B176 track quality level')
    p.add_argument('--json', action='store_true', help='one JSON object per grid point')
    common(p)
    p.set_defaults(func=cmd_predict)

    p = sub.add_parser('figures', help="regenerate the paper's Figures 2-7 and Tables 3-6")
    p.add_argument('--out', required=True, metavar='DIR', help='output directory')
    common(p)
    p.set_defaults(func=cmd_figures)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except RideComfortError as exc:
        print(f'{PROG}: error: {exc}', file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f'{PROG}: interrupted', file=sys.stderr)
        return 130
    except BrokenPipeError:   # e.g. `ride-comfort predict ... | head`
        return 0


if __name__ == '__main__':
    sys.exit(main())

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


"""``ride-comfort predict``: the spectral N_MV (paper eq. 47) over a grid of speeds and --set."""

from __future__ import annotations

import argparse

import numpy as np

from . import options, ride_inputs
from .common import to_json
from ..config.parameters import load_config, parse_assignments
from ..model.prediction import predict
from ..model.track import KMH
from ..model.vehicle import POINT_NAMES, VehicleModel


def add_parser(subparsers) -> None:
    p = subparsers.add_parser('predict', help='spectral N_MV (paper eq. 47) over a grid')
    options.speed(p, 'speed in km/h, or a comma-separated list')
    options.vehicle_and_track(p, lists=True)
    options.json_output(p, 'one JSON object per grid point')
    options.config_and_weighting(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Spectral N_MV (paper eq. 47) over the grid of speeds and --set values."""
    config = load_config(args.config)
    speeds = ride_inputs.speeds(args.speed)
    grid = ride_inputs.grid(parse_assignments(args.set), ride_inputs.RIDE_NAMES)
    weighting = args.weighting or config['weighting']
    # one prediction per track: the models of a roughness are solved together
    groups: dict[tuple[float, str], list[tuple[dict, VehicleModel]]] = {}
    for point in grid or [{}]:
        key = ride_inputs.roughness(config, args.track, point)
        groups.setdefault(key, []).append(
            (point, VehicleModel(ride_inputs.vehicle_with(config, point))))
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
            print(to_json(row))
    else:
        _print_table(rows, list(grid[0]) if grid else [])
    return 0


def _print_table(rows: list[dict], varied: list[str]) -> None:
    from ..comfort.indices import comfort_class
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

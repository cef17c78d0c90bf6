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


"""``ride-comfort fleet`` and ``fleet-report``: many bags into Parquet, and its report."""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml

from . import estimator_inputs, options
from .common import interrupted, print_warnings, write_recomputable
from ..errors import ParameterError
from ..outputs import StagedOutput


def add_parsers(subparsers) -> None:
    p = subparsers.add_parser('fleet', help='evaluate many bags into a Parquet table '
                              '(resumable)')
    p.add_argument('paths', nargs='+', metavar='PATH', help='bags, bag directories, or '
                   'folders searched for bags')
    p.add_argument('--out', required=True, metavar='RESULTS', help='results directory of '
                   'Parquet parts; created, or added to: bags already in it are skipped')
    p.add_argument('--engine', choices=('local', 'dask'), default='local',
                   help='local: a process pool (default); dask: a Dask cluster')
    p.add_argument('--address', metavar='ADDR', help='scheduler of an existing Dask cluster, '
                   'e.g. tcp://HOST:8786 (default: a local cluster on 127.0.0.1)')
    p.add_argument('--workers', type=int, metavar='N', help='worker processes (default: '
                   'one per core)')
    p.add_argument('--vehicles', metavar='FILE', help='YAML mapping of bag-path glob '
                   'patterns to vehicle ids (where the bag names none)')
    options.evaluation(p, force_option=False)
    p.set_defaults(func=run)

    p = subparsers.add_parser('fleet-report', help="a fleet's N_MV per point and vehicle, "
                              'worst periods: PNG and Markdown')
    p.add_argument('results', metavar='RESULTS', help='the results directory of fleet')
    p.add_argument('--cell-size', type=float, default=200.0, metavar='M',
                   help="the comfort map's cells along the line, in metres (default 200; "
                   'with located seconds in RESULTS)')
    options.out_directory(p, required=True)
    options.force(p)
    p.set_defaults(func=run_report)


def run(args: argparse.Namespace) -> int:
    """Evaluate every bag under the paths into a Parquet results directory."""
    from ..bags.writer import package_version
    from ..fleet.engines import check_engine, run_fleet
    from ..fleet.results import pyarrow, ResultsStore
    from ..fleet.rows import find_bags, FleetSettings
    pyarrow()
    _, topics, points, estimator = estimator_inputs.read(args)
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f'--workers {args.workers}: must be at least 1')
    check_engine(args.engine, args.address)      # before the bags are searched
    store = ResultsStore(args.out)
    bags = find_bags(args.paths)
    if not bags:
        raise ParameterError('fleet: no bag under ' + ', '.join(args.paths))
    settings = FleetSettings(tuple(topics), tuple(points), estimator,
                             _vehicle_patterns(args.vehicles), package_version())
    summary = run_fleet(bags, settings, store, args.engine, args.workers, args.address)
    rate = summary.messages / max(summary.wall_seconds, 1e-9)
    print(f"{args.out}: {summary.bags} bag{'s' if summary.bags != 1 else ''}: "
          f'{summary.evaluated} evaluated '
          f'({len(summary.failed)} failed), {summary.skipped} already there; '
          f'{summary.rows} rows written in {summary.wall_seconds:.1f} s '
          f'({rate:,.0f} IMU messages/s)')
    for name in summary.removed:
        print(f'warning: removed {name}, an unfinished part of an earlier run')
    print_warnings(summary.failed)
    return interrupted(summary, f'after {summary.evaluated} of the bags; what finished is '
                       f'in {args.out}: the same command goes on from there')


def run_report(args: argparse.Namespace) -> int:
    """Write a fleet's N_MV distributions and worst periods as PNG and Markdown."""
    from ..fleet.report import write_report
    from ..fleet.results import pyarrow, ResultsStore
    from ..reports.comfort_map import MapSettings
    pyarrow()
    if not (args.cell_size > 0 and args.cell_size < float('inf')):
        raise ParameterError(f'--cell-size {args.cell_size:g}: must be a positive number of '
                             'metres')
    if not ResultsStore(args.results, 'RESULTS').parts():
        raise ParameterError(f'RESULTS {args.results}: no fleet results there')
    stage = StagedOutput(args.out, args.force, '--out')
    settings = MapSettings(cell_m=args.cell_size)
    for path in write_recomputable(stage, lambda d: write_report(args.results, d, settings)):
        print(path)
    return 0


def _vehicle_patterns(path: str | None) -> tuple[tuple[str, str], ...]:
    """``--vehicles FILE``: a YAML mapping of bag-path glob patterns to vehicle ids."""
    if path is None:
        return ()
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ParameterError(f'--vehicles {path}: {str(exc).splitlines()[0]}') from None
    if not isinstance(data, dict) or not data:
        raise ParameterError(f'--vehicles {path}: must be a mapping of bag-path patterns to '
                             "vehicle ids, e.g. '*/train_017/*': '017'")
    for pattern, vehicle in data.items():
        if not isinstance(pattern, str) or not isinstance(vehicle, (str, int)) or \
                isinstance(vehicle, bool):
            raise ParameterError(f'--vehicles {path}: {pattern!r}: a pattern must map to a '
                                 'vehicle id (a string)')
    return tuple((pattern, str(vehicle)) for pattern, vehicle in data.items())

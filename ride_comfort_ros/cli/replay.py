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


"""``ride-comfort replay``: evaluate a recorded bag (simulated or measured) with the estimator."""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import Any

from . import estimator_inputs, options
from .common import (outcome, print_methods, print_running, print_seats, print_summary,
                     print_warnings, to_json)
from .. import interrupts
from ..interface import provenance
from ..outputs import StagedOutput


def add_parser(subparsers) -> None:
    p = subparsers.add_parser('replay', help='evaluate a recorded bag (rosbag2 MCAP or sqlite3, '
                              'ROS 1)')
    options.bag(p)
    options.json_output(p)
    options.out_directory(p, required=False,
                          contents='CSV, PNG and an MCAP of the comfort topics')
    options.evaluation(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Evaluate a recorded bag (simulated or measured) with the estimator."""
    from ..pipeline.replay import replay
    _, topics, points, estimator = estimator_inputs.read(args)
    stage = StagedOutput(args.out, args.force, '--out') if args.out is not None else None
    try:
        if stage is not None:
            stage.partial.mkdir()
        # replay() itself stops reading at an interrupt and returns what it evaluated;
        # anything raised here means nothing was evaluated, so there is no output
        record = replay(Path(args.bag), topics, points, estimator,
                        stage.partial / 'comfort_bag' if stage else None,
                        custom_data=provenance.evaluation(args.command_line, args.bag,
                                                          estimator.weighting))
    except BaseException:
        if stage is not None:
            stage.discard()
        raise
    if stage is not None:
        from ..reports.figures import write_rolling
        with interrupts.held():     # what was evaluated is written whole, then a signal counts
            written = write_rolling(record, stage.partial)
            out = stage.commit()
        record.interrupted = record.interrupted or interrupts.take()
        for path in [out / 'comfort_bag'] + [out / p.relative_to(stage.partial)
                                             for p in written]:
            print(path, file=sys.stderr if args.json else sys.stdout)
    if args.json:
        print(to_json(_contract(record, estimator.weighting)))
    else:
        _print_record(args.bag, record)
    return outcome(record, f'after {record.duration:g} s of {args.bag}; the values '
                   'cover what was read')


def _contract(record: Any, weighting: str) -> dict[str, Any]:
    """Return the JSON object of ``replay --json`` (a contract for scripts: keys stay)."""
    summary = record.summary
    # with seats only (no seat: no key at all): N_VA per seat, and how each was reached
    seats = {'n_va': {name: s['n_va'] for name, s in record.seats.items()},
             'seats': record.seats} if record.seats else {}
    return {'n_mv_en12299': summary['n_mv_en12299'],
            'n_mv_vertical_en12299': summary['n_mv_vertical_en12299'],
            'n_mv_gaussian': summary['n_mv_gaussian'],
            'a_p95': summary['a_p95'],
            'sample_rate': summary['sample_rate'],
            'mounting': summary['mounting'],
            'valid_blocks': summary['valid_blocks'],
            'n_vd': summary['n_vd'], 'iso2631': summary['iso2631'],
            'sperling_wz': summary['sperling_wz'],
            'messages': record.counts, 'weighting': weighting,
            'formats': record.formats,
            'provenance': provenance.parse(record.provenance) or None,
            'truncated': record.truncated, 'warnings': record.warnings,
            'reasons': {p: record.reasons.get(p) for p in record.points},
            'running': record.running, **seats}


def _print_record(bag: str, record: Any) -> None:
    """Print the values per point, the bag's maker, rates and mountings, and the warnings."""
    summary = record.summary
    counts = ', '.join(f'{t} {n} msgs' for t, n in record.counts.items())
    print_summary(f'{bag}: {counts}', summary, record.points, record.reasons)
    print_methods(summary, record.points)
    print_seats(record.seats)
    print_running(record.running)
    made = provenance.describe(record.provenance)
    if made:
        print(f'  made by {made}')
    for p in record.points:
        m = summary['mounting'][p]
        rate = summary['sample_rate'][p]
        print(f'  {p}: {rate:g} Hz' if rate == rate else f'  {p}: no rate', end='')
        print(f", mounting roll {m['roll_deg']:.2f} pitch {m['pitch_deg']:.2f} yaw "
              f"{m['yaw_deg']:.2f} deg ({m['source']})" if m else ', no mounting')
    print_warnings(record.warnings)

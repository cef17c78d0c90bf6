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


"""``ride-comfort report``: one self-contained HTML page of a bag, with the model beside it."""

from __future__ import annotations

import argparse
from pathlib import Path
import shlex
import sys
from typing import Any

from . import estimator_inputs, options, ride_inputs
from .common import outcome, print_warnings, write_directory
from ..config.parameters import Config, replace_vehicle
from ..interface import provenance
from ..interface.topics import SPEED_TOPIC
from ..model.track import roughness_for
from ..outputs import StagedOutput


def add_parser(subparsers) -> None:
    p = subparsers.add_parser('report', help='one self-contained HTML page of a bag: comfort '
                              'per point, over time, spectra against the model, warnings, '
                              'metadata')
    options.bag(p)
    options.out_directory(p, required=True, contents='report.html')
    options.bag_speed(p, ' for the model spectrum')
    options.evaluation(p)
    p.set_defaults(func=run)


def _prediction(args: argparse.Namespace, config: Config, record: Any, made: dict[str, Any],
                weighting: str):
    """Return the report's model spectrum, or None and why; and warnings on the speed."""
    from ..reports.page import Prediction, prediction_psd
    speed, source, warnings = ride_inputs.run_speed(args, record, made)
    if speed is None:
        return None, (f'the bag has no {SPEED_TOPIC} and does not say its speed; give it '
                      'with --speed KMH'), []
    # the bag's own vehicle and track, unless a --config says which to compare with
    vehicle, what = config.vehicle, f'config {config.path}'
    if isinstance(made.get('vehicle'), dict) and args.config is None:
        vehicle = replace_vehicle(config.vehicle, "bag's custom_data vehicle", **made['vehicle'])
        what = "the bag's custom_data"
    if 'track_roughness_A' in made and args.config is None:
        roughness = float(made['track_roughness_A'])
        track = str(made.get('track', f'A={roughness:g} rad*m'))
    else:
        roughness, track = roughness_for(config['track_quality']), config['track_quality']
    frequency, psd = prediction_psd(vehicle, speed, roughness, weighting)
    return Prediction(speed, source, roughness, track, what, frequency, psd), '', warnings


def _located(record: Any, bag: str) -> Any:
    """
    Return the run's located seconds (``reports.comfort_map.LOCATED_COLUMNS``), or None.

    The same columns ``fleet`` writes to RESULTS/located/ (``pipeline.records.
    located_seconds``); None without GNSS positions, and the page has no map.
    """
    from ..pipeline.records import located_seconds
    return located_seconds(record, bag, '', None, None) or None


def run(args: argparse.Namespace) -> int:
    """One self-contained HTML page: comfort per point, over time, spectra, warnings, run."""
    from ..bags.writer import package_version
    from ..comfort.spectra import SEGMENT
    from ..pipeline.replay import replay
    from ..reports.map_outputs import located_present
    from ..reports.page import map_section, render
    config, topics, points, estimator = estimator_inputs.read(args, SEGMENT)
    stage = StagedOutput(args.out, args.force, '--out')
    record = replay(Path(args.bag), topics, points, estimator, keep=[SPEED_TOPIC])
    made = provenance.parse(record.provenance)
    prediction, why, speed_warnings = _prediction(args, config, record, made,
                                                  estimator.weighting)
    record.warnings += speed_warnings
    metadata: dict[str, Any] = {
        'bag': args.bag, 'storage': ', '.join(record.formats),
        'messages': record.counts, 'seconds read': f'{record.duration:.1f}',
        'truncated (recovered to its last whole chunk)': str(record.truncated).lower(),
        'evaluated by': f'ride_comfort_ros {package_version()}: {shlex.join(args.command_line)}',
        'weighting': estimator.weighting}
    metadata.update({f'bag: {k}': v for k, v in made.items() if k != 'summary'})
    located = _located(record, args.bag)

    def write(directory: Path) -> list[Path]:
        sections: list[str] = []
        written: list[Path] = []
        if located_present(located):
            section, written = map_section(located, directory)
            sections.append(section)
        page = render(record, args.bag, prediction, metadata, why, sections)
        (directory / 'report.html').write_text(page, encoding='utf-8')
        return [directory / 'report.html'] + written
    for path in write_directory(stage, write):
        print(path)
    print_warnings(record.warnings, sys.stderr)
    return outcome(record, f'after {record.duration:g} s of {args.bag}; the report '
                   'covers what was read')

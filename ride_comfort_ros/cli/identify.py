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


"""``ride-comfort identify``: the vehicle and track identified from the vehicle's own ride."""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import Any

from . import estimator_inputs, options, ride_inputs
from .common import interrupted, no_value, print_warnings, to_json, write_directory
from ..config.parameters import load_config
from ..errors import IdentificationError, ParameterError
from ..interface import provenance
from ..interface.topics import SPEED_TOPIC
from ..model.track import KMH, roughness_for
from ..outputs import StagedOutput


def add_parser(subparsers) -> None:
    p = subparsers.add_parser('identify', help='identify the vehicle from its own ride: '
                              'bending frequency and damping, suspension damping, track '
                              'roughness')
    options.bag(p)
    options.bag_speed(p)
    options.json_output(p)
    options.out_directory(p, required=False, contents='measured against fitted spectra per '
                          'point (PNG) and the fit (CSV)')
    p.add_argument('--baseline', metavar='CONFIG', help='ros__parameters YAML of the nominal '
                   "vehicle and track for the verdicts (default: the package's config)")
    options.evaluation(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Bending frequency and damping, suspension damping and track roughness from a ride."""
    from ..condition.identification import contract, fit_spectra, NAMES, nominal_values, SEGMENT
    from ..pipeline.records import no_value as missing
    from ..pipeline.replay import replay
    config = load_config(args.config)
    baseline = load_config(args.baseline)
    topics, points = estimator_inputs.topics_and_points(args, config)
    estimator = estimator_inputs.settings(config, args, points, SEGMENT)
    stage = StagedOutput(args.out, args.force, '--out') if args.out is not None else None
    if ride_inputs.given_speed(args) is None and \
            not ride_inputs.has_speed(Path(args.bag)):    # before reading it
        raise ParameterError(f'{args.bag}: no {SPEED_TOPIC} and no speed in its metadata: give '
                             'the speed with --speed KMH')
    record = replay(Path(args.bag), topics, points, estimator, keep=[SPEED_TOPIC])
    speed, _, warnings = ride_inputs.run_speed(args, record, provenance.parse(record.provenance))
    if (reason := missing(record)) and not record.interrupted:   # no point to fit from
        return no_value(reason)
    assert speed is not None, 'checked before the bag was read'
    start_roughness = roughness_for(config['track_quality'])
    try:
        result = fit_spectra(record.spectra, config.vehicle, speed * KMH, start_roughness)
    except IdentificationError as exc:
        raise IdentificationError(f'{args.bag}: {exc}') from None
    nominal = dict(zip(NAMES, nominal_values(baseline.vehicle,
                                             roughness_for(baseline['track_quality']))))
    answer = contract(result.estimates, nominal, speed, record.duration,
                      record.warnings + warnings + result.warnings, result.segments,
                      list(record.spectra), result.track_shape, result.adequacy)
    if stage is not None:
        from ..reports.figures import write_identification
        for path in write_directory(stage, lambda d: write_identification(d, result, answer)):
            print(path, file=sys.stderr if args.json else sys.stdout)
    if args.json:
        print(to_json(answer))
    else:
        _print_identification(args.bag, answer)
    status = interrupted(record, f'after {record.duration:g} s of {args.bag}; the fit covers '
                         'what was read')
    if status == 0 and all(answer[n]['value'] is None for n in NAMES):
        # no value is not success (issue 18): status 3, one line, the object printed first
        return no_value(answer[NAMES[0]]['reason'])
    return status


def _print_identification(bag: str, answer: dict[str, Any]) -> None:
    from ..condition.identification import NAMES, UNITS
    print(f"{bag}: {answer['duration_s']:.0f} s at {answer['speed_kmh']:g} km/h, "
          f"{answer['segments']} Welch segments, points {', '.join(answer['points'])}")
    print(f"  {'parameter':<24}{'value':>11}  {'95 % interval':<23}{'baseline':>11}"
          f"{'change':>9}  verdict")
    for n in NAMES:
        item, base = answer[n], answer['baseline'][n]
        if item['value'] is None:
            print(f"  {n:<24}{'–':>11}  {'':<23}{base:>11.4g}{'':>9}  "
                  f"{answer['verdicts'][n]}: {item['reason']}")
            continue
        lo, hi = item['ci95']
        print(f"  {n:<24}{item['value']:>11.4g}  {f'{lo:.4g} to {hi:.4g}':<23}{base:>11.4g}"
              f"{answer['change'][n]:>+9.1%}  {answer['verdicts'][n]}   [{UNITS[n]}]")
    for n, item in answer['track_shape'].items():          # the track's corners: no verdict
        if item['value'] is None:
            print(f"  {'track ' + n:<24}{'–':>11}  {item['reason']}")
        else:
            lo, hi = item['ci95']
            print(f"  {'track ' + n:<24}{item['value']:>11.4g}  "
                  f"{f'{lo:.4g} to {hi:.4g}':<23}   [{UNITS[n]}]")
    fitted = answer['fit']
    what = {True: 'adequate', False: 'NOT adequate', None: 'none'}[fitted['adequate']]
    print(f"  model fit: {what}: {fitted['reason']}")
    print_warnings(answer['warnings'])

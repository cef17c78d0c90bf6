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
What every command shares once it has run: exit statuses, JSON, summaries, staged outputs.

The exit statuses and the ``ride-comfort: ...`` lines on stderr are a contract for scripts:
0 done, 2 a usage or input error (``EXIT_USAGE``), 3 the run went through without any value
(``EXIT_NO_VALUE``), 128 + N cut short by signal N.
"""

from __future__ import annotations

from pathlib import Path
import sys
from typing import Any, Callable, Sequence

from .. import interrupts, outputs
from ..outputs import StagedOutput

PROG = 'ride-comfort'
EXIT_USAGE = 2
EXIT_NO_VALUE = 3            # the run went through, but no point has any value

to_json = outputs.strict_json


def interrupted(record: Any, what: str) -> int:
    """0, or the one line and exit status (128 + signal) of a run a signal cut short."""
    if not record.interrupted:
        return 0
    print(f'{PROG}: interrupted by {interrupts.name(record.interrupted)} {what}',
          file=sys.stderr)
    return 128 + record.interrupted


def no_value(reason: str) -> int:
    """Say on stderr why there is no value; return its exit status."""
    print(f'{PROG}: no value: {reason}', file=sys.stderr)
    return EXIT_NO_VALUE


def outcome(record: Any, what: str) -> int:
    """Exit status: a signal's (it says why values are missing), else 3 without any value."""
    if record.interrupted:
        return interrupted(record, what)
    from ..pipeline.records import no_value as missing
    reason = missing(record)
    return no_value(reason) if reason else 0


def print_summary(title: str, summary: dict, points: Sequence[str],
                  reasons: dict[str, str] | None = None) -> None:
    """Print the per-point values, a row per method; a point without value shows '–', why."""
    from ..comfort.indices import comfort_class
    print(title)
    for key, label in (('n_mv_en12299', 'EN 12299 standard, 3 axes'),
                       ('n_mv_vertical_en12299', 'EN 12299 vertical, 6 a_ZP95'),
                       ('n_mv_gaussian', 'eq. 47 vertical (6 x 1.645 x rms)'),
                       ('n_vd', 'EN 12299 N_VD, standing'),
                       ('predicted', 'spectral prediction, eq. 47')):
        if key in summary:
            cells = [f'{p} {v:.3f} ({comfort_class(v)})' if (v := summary[key][p]) == v
                     else f'{p} –' for p in points if p in summary[key]]
            print(f'  {label:34s} ' + '   '.join(cells))
    for p, why in (reasons or {}).items():
        print(f"  {'no value':34s} {p}: {why}")


def print_methods(summary: dict, points: Sequence[str]) -> None:
    """Print ISO 2631-1's VDV, MTVV and crest factor and Sperling's Wz, a line per point."""
    from ..comfort.sperling import scale_description

    def axes(values: dict, digits: int) -> str:
        return ' '.join(f'{values[a]:.{digits}f}' if values[a] == values[a] else '–'
                        for a in 'xyz')
    for p in points:
        iso, wz = summary.get('iso2631', {}).get(p), summary.get('sperling_wz', {}).get(p)
        if iso is None or wz is None or iso['vdv']['z'] != iso['vdv']['z']:
            continue
        worst = max(wz.values())
        print(f"  {p} ISO 2631-1 x y z: VDV {axes(iso['vdv'], 3)} m/s^1.75, MTVV "
              f"{axes(iso['mtvv'], 3)} m/s^2, crest factor {axes(iso['crest_factor'], 1)}")
        print(f'  {p} Sperling Wz x y z: {axes(wz, 2)} ({scale_description(worst)})')


def print_seats(seats: dict[str, dict]) -> None:
    """Print each seat's EN 12299 N_VA with its class and the blocks it is over, a line each."""
    from ..comfort.indices import comfort_class
    for name, s in seats.items():
        value = s['n_va']
        text = f'{value:.3f} ({comfort_class(value)})' if value == value else '–'
        print(f"  {'EN 12299 N_VA, seated':34s} seat {name} {text} over {s['valid_blocks']} "
              'blocks valid on floor, seat pan and backrest')


def print_warnings(warnings: Sequence[str], file=None) -> None:
    """Print each warning of a run on a line of its own (stdout unless ``file``)."""
    for w in warnings:
        print(f'warning: {w}', file=file)


Write = Callable[[Path], list[Path]]


def write_directory(stage: StagedOutput, write: Write) -> list[Path]:
    """
    Create ``stage`` as a directory by ``write(partial) -> files``; return them as committed.

    Anything raised on the way discards the partial output (nothing in it is a record).
    """
    try:
        stage.partial.mkdir()
        written = write(stage.partial)
        out = stage.commit()
    except BaseException:
        stage.discard()
        raise
    return [out / path.relative_to(stage.partial) for path in written]


def write_recomputable(stage: StagedOutput, write: Write) -> list[Path]:
    """
    Create ``stage`` as a directory by ``write(partial) -> files``; return them as committed.

    The files are recomputed in seconds, so a half set is not kept; a failed commit (the
    output appeared meanwhile) keeps the partial directory, as its error says.
    """
    try:
        stage.partial.mkdir()
        written = write(stage.partial)
    except BaseException:
        stage.discard()
        raise
    out = stage.commit()
    return [out / path.relative_to(stage.partial) for path in written]


def print_running(running: dict) -> None:
    """Say which blocks counted: the rule, its source, what it excluded, N_MV per speed class."""
    if not running:
        return
    from ..ride.running import describe
    source = ', '.join(f"{kind} {s['topic']} ({s['type'].rsplit('/', 1)[-1]})"
                       for kind, s in running.get('sources', {}).items())
    rule = {'speed': f"speed above {running['min_speed_kmh']:g} km/h",
            'vibration': 'standstills from the vibration (no speed source)',
            'all': 'every block (--running all)'}[running['rule']]
    print(f"  running: {rule}{'; ' + source if source else ''}: "
          f"{running['running_seconds']:g} s running, {running['excluded_seconds']:g} s "
          'excluded')
    for line in describe(running):
        print(f'    {line}')
    for c in running.get('speed_classes', []):
        values = '   '.join(f'{p} {v:.3f}' if v is not None else f'{p} -'
                            for p, v in c['n_mv_en12299'].items())
        print(f"    {c['from_kmh']:g}-{c['to_kmh']:g} km/h  N_MV {values}  "
              f"({max(c['valid_blocks'].values())} blocks)")

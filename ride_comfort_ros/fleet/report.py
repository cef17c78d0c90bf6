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
``ride-comfort fleet-report``: a fleet's RESULTS as PNG figures and one Markdown page.

The distributions are over whole evaluation periods (``valid_blocks`` equal to
``evaluation_blocks``): a short period (the end of a record, or one cut by excluded
blocks) is counted, but its N_MV is over fewer blocks than EN 12299's 5 min and is left
out of the figures and the worst-periods table.

With located seconds (``RESULTS/located/``) the page adds the comfort map
(``reports.comfort_map``): ``comfort_map.geojson``, ``comfort_map.png``, the calls of track
and vehicle faults and the worst cells.
"""

from __future__ import annotations

import csv
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .located import located_parts, read_located
from .results import read_results
from .rows import BAG, PERIOD
from ..comfort.indices import comfort_class
from ..reports import map_outputs
from ..reports.comfort_map import comfort_map, MapSettings
from ..reports.figures import comfort_bands, pyplot, save

NS = 1_000_000_000
WORST = 20                  # rows of the worst-periods table
NO_VEHICLE = '(none)'       # the label of rows without a vehicle id


def _utc(stamp_ns: int) -> str:
    return datetime.fromtimestamp(stamp_ns / NS, timezone.utc).strftime('%Y-%m-%d %H:%M:%S')


def _whole(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in rows if r['kind'] == PERIOD and r['n_mv_en12299'] is not None
            and r['valid_blocks'] == r['evaluation_blocks']]


def _stats(values: Sequence[float]) -> list[str]:
    v = np.asarray(values, dtype=float)
    return [str(len(v))] + [f'{x:.3f}' for x in (np.median(v), np.percentile(v, 95), v.max())]


def _groups(rows, key) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {}
    for r in rows:
        out.setdefault(key(r), []).append(r['n_mv_en12299'])
    return dict(sorted(out.items()))


def _boxes(groups: dict[str, list[float]], title: str, xlabel: str, path: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(groups) + 3), 4.6),
                           constrained_layout=True)
    names = list(groups)
    ax.boxplot([groups[n] for n in names], whis=(5, 95), showfliers=True)
    ax.set_xticks(range(1, len(names) + 1), names, rotation=30 if len(names) > 6 else 0)
    top = max(max(v) for v in groups.values())
    ax.set_ylim(0.0, max(1.2 * top, 1.0))
    comfort_bands(ax, labels=True)
    ax.set_title(title + ' (box: quartiles; whiskers: 5th-95th percentile)', fontsize=10)
    ax.set_xlabel(xlabel)
    ax.set_ylabel('N_MV, EN 12299 standard method (5-min periods)')
    ax.grid(True, axis='y', alpha=0.3)
    return save(fig, path)


# (column, label with unit, statistic) of the other methods' table, per point
METHODS_TABLE = (('n_vd', 'median N_VD', np.median),
                 ('iso_a_w_rms_z', 'median a_w rms z [m/s²]', np.median),
                 ('vdv_z', 'median VDV z [m/s^1.75]', np.median),
                 ('mtvv_z', 'max MTVV z [m/s²]', np.max),
                 ('crest_factor_z', 'max crest factor z', np.max),
                 ('wz_z', 'median Sperling Wz z', np.median))


def _methods_lines(whole: Sequence[dict[str, Any]]) -> list[str]:
    """Return the other methods per point over the whole periods that have them."""
    # results written before the columns existed read them as null: those rows are left out
    having = [r for r in whole if r['n_vd'] is not None]
    if not having:
        return ['No whole period has the other methods (N_VD, ISO 2631-1, Sperling): the '
                'results were written before they were added.']
    by_point: dict[str, list[dict[str, Any]]] = {}
    for r in having:
        by_point.setdefault(r['point'], []).append(r)
    table = []
    for point, rows in sorted(by_point.items()):
        cells = [point, str(len(rows))]
        for column, _, statistic in METHODS_TABLE:
            values = [r[column] for r in rows if r[column] is not None]
            cells.append(f'{float(statistic(values)):.3f}' if values else '–')
        table.append(cells)
    return _table(['point', 'whole periods with them'] + [label for _, label, _ in
                                                          METHODS_TABLE], table)


def _seat_lines(periods: Sequence[dict[str, Any]]) -> list[str]:
    """Return N_VA per seat over its whole periods (all three sensors valid throughout)."""
    seats = [r for r in periods if r['seat'] is not None]
    if not seats:
        return []
    whole: dict[str, list[float]] = {}
    for r in seats:
        values = whole.setdefault(r['seat'], [])
        if r['n_va'] is not None and r['seat_valid_blocks'] == r['evaluation_blocks']:
            values.append(r['n_va'])
    lines = ['', '## Per seat', '', 'EN 12299 N_VA (seated: floor, seat pan and backrest) '
             'over the periods whose every block is valid on all three of its sensors.', '']
    return lines + _table(['seat', 'whole periods', 'median N_VA', 'P95 N_VA', 'max N_VA'],
                          [[k] + _stats(v) if v else [k, '0', '–', '–', '–']
                           for k, v in sorted(whole.items())])


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    def cells(values):
        return '| ' + ' | '.join(str(v).replace('|', '\\|') for v in values) + ' |'
    return [cells(header), '|' + '---|' * len(header)] + [cells(r) for r in rows]


def _map_lines(results: str | Path, out: Path, settings: MapSettings,
               written: list[Path]) -> list[str]:
    """Return the comfort map's section; add its GeoJSON and PNG to ``written`` (if any)."""
    if not located_parts(results):
        return map_outputs.markdown_lines(None)
    cmap = comfort_map(read_located(results), settings)
    written += map_outputs.write_map(cmap, out)
    return map_outputs.markdown_lines(cmap)


def write_report(results: str | Path, out: Path,
                 map_settings: MapSettings = MapSettings()) -> list[Path]:
    """
    Write the figures, ``worst_periods.csv`` and ``report.md`` into ``out``.

    With located seconds in ``results``, also the comfort map (``map_settings``):
    ``comfort_map.geojson``, ``comfort_map.png``, and its section of ``report.md``.
    """
    rows = read_results(results).to_pylist()
    periods = [r for r in rows if r['kind'] == PERIOD]
    whole = _whole(rows)
    bags = {r['bag'] for r in rows}
    failed = [r for r in rows if r['kind'] == BAG and r['error']]
    written: list[Path] = []
    lines = [f'# Fleet ride comfort: {results}', '',
             f'{len(bags)} bags ({len(failed)} could not be evaluated), {len(periods)} '
             f'evaluation periods, {len(whole)} of them whole (the figures and tables use '
             f'those; {len(periods) - len(whole)} short ones are left out).', '']
    header = ['', 'whole periods', 'median N_MV', 'P95 N_MV', 'max N_MV']
    if whole:
        by_point = _groups(whole, lambda r: r['point'])
        by_vehicle = _groups(whole, lambda r: r['vehicle'] or NO_VEHICLE)
        written.append(_boxes(by_point, 'N_MV per carbody point', 'point',
                              out / 'n_mv_by_point.png'))
        written.append(_boxes(by_vehicle, 'N_MV per vehicle (every point)', 'vehicle',
                              out / 'n_mv_by_vehicle.png'))
        lines += ['## Per point', '', '![N_MV per point](n_mv_by_point.png)', '']
        lines += _table(['point'] + header[1:], [[k] + _stats(v) for k, v in by_point.items()])
        lines += ['', '## Per vehicle', '', '![N_MV per vehicle](n_mv_by_vehicle.png)', '']
        lines += _table(['vehicle'] + header[1:],
                        [[k] + _stats(v) for k, v in by_vehicle.items()])
        worst = sorted(whole, key=lambda r: (-r['n_mv_en12299'], r['bag'], r['point'],
                                             r['period_start']))[:WORST]
        columns = ['N_MV', 'class', 'vehicle', 'point', 'start (UTC)', 'bag', 'warnings']
        table = [[f"{r['n_mv_en12299']:.3f}", comfort_class(r['n_mv_en12299']),
                  r['vehicle'] or NO_VEHICLE, r['point'], _utc(r['period_start']), r['bag'],
                  str(r['warning_count'])] for r in worst]
        lines += ['', f'## The {len(worst)} worst periods', ''] + _table(columns, table)
        with (out / 'worst_periods.csv').open('w', newline='') as f:
            writer = csv.writer(f)
            writer.writerow(['n_mv_en12299', 'class', 'vehicle', 'point', 'period_start_ns',
                             'period_end_ns', 'bag', 'content_key', 'warning_count'])
            for r in worst:
                writer.writerow([repr(r['n_mv_en12299']), comfort_class(r['n_mv_en12299']),
                                 r['vehicle'] or '', r['point'], r['period_start'],
                                 r['period_end'], r['bag'], r['content_key'],
                                 r['warning_count']])
        written.append(out / 'worst_periods.csv')
        lines += ['', '## Other methods per point', '',
                  'EN 12299 N_VD (standing), ISO 2631-1 (ISO 2631-4 W_b z) and Sperling Wz '
                  '(B_z) over the same whole periods; columns of the results '
                  '(docs/fleet.md).', '']
        lines += _methods_lines(whole)
    else:
        lines += ['No whole evaluation period: nothing to plot.']
    lines += _seat_lines(periods)
    lines += _map_lines(results, out, map_settings, written)
    if failed:
        lines += ['', '## Bags that could not be evaluated', '']
        lines += _table(['bag', 'error'], [[r['bag'], r['error']] for r in failed])
    (out / 'report.md').write_text('\n'.join(lines) + '\n')
    written.append(out / 'report.md')
    return written

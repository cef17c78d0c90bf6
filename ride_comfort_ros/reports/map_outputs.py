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
The comfort map's outputs: ``comfort_map.geojson``, ``comfort_map.png`` and its tables.

The PNG is drawn from the map's own line in a local equirectangular projection (metres
east and north), with a scale bar and a north arrow: no tile server, no network. The
tables are Markdown lines (``fleet-report``) or HTML (``report``'s page, ``page``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .comfort_map import cell_coordinates, ComfortMap, geojson, project, REPEATABLE, TRACK
from .figures import pyplot

GEOJSON, PNG = 'comfort_map.geojson', 'comfort_map.png'
WORST_CELLS = 20            # rows of the worst-cells table
STATISTIC = 'median |Cc| per cell [m/s²]'


def write_geojson(cmap: ComfortMap, path: Path) -> Path:
    """Write the map's RFC 7946 FeatureCollection (UTF-8, no NaN: JSON has none)."""
    path.write_text(json.dumps(geojson(cmap), allow_nan=False, ensure_ascii=False),
                    encoding='utf-8')
    return path


def _scale_length(width_m: float) -> float:
    """Return a round length (1, 2 or 5 x 10^k m) near a fifth of ``width_m``."""
    target = max(width_m / 5, 1.0)
    power = 10 ** math.floor(math.log10(target))
    return max(m * power for m in (1, 2, 5) if m * power <= target)


def _distance(metres: float) -> str:
    return f'{metres / 1000:g} km' if metres >= 1000 else f'{metres:g} m'


def map_figure(cmap: ComfortMap):
    """Draw the line coloured by each cell's median |Cc|; track faults; scale and north."""
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.0, 6.4), constrained_layout=True)
    line = project(cmap.reference_lat, cmap.reference_lon, cmap.lat0, cmap.lon0)
    ax.plot(line[:, 0], line[:, 1], color='0.8', lw=1.0, zorder=1, label='no value')
    segments = []
    for c in cmap.cells:
        lon, lat = np.asarray(cell_coordinates(cmap, c)).T
        segments.append(project(lat, lon, cmap.lat0, cmap.lon0))
    values = np.array([c.cc_median for c in cmap.cells])
    norm = Normalize(vmin=float(np.nanmin(values)), vmax=float(np.nanmax(values)))
    for fault, colour, label in ((TRACK, 'red', 'track fault'),
                                 (REPEATABLE, 'orange', 'poor in most runs (one vehicle)')):
        marked = [s for s, c in zip(segments, cmap.cells) if c.fault == fault]
        if marked:
            ax.add_collection(LineCollection(marked, colors=colour, linewidths=11, alpha=0.45,
                                             zorder=2, label=label, capstyle='butt'))
    lines = LineCollection(segments, cmap='viridis', norm=norm, linewidths=4, zorder=3,
                           capstyle='butt')
    lines.set_array(values)
    ax.add_collection(lines)
    fig.colorbar(lines, ax=ax, label=STATISTIC, shrink=0.8)
    for cells in cmap.sections(TRACK) + cmap.sections(REPEATABLE):
        middle = segments[cmap.cells.index(cells[len(cells) // 2])]
        x, y = middle[len(middle) // 2]
        ax.annotate(f'{cells[0].start_m / 1000:.1f}–{cells[-1].end_m / 1000:.1f} km',
                    (x, y), xytext=(8, 8), textcoords='offset points', fontsize=8,
                    color='darkred', zorder=4)
    for end, s in ((line[0], 0.0), (line[-1], cmap.length_m)):
        ax.plot(*end, 'k.', zorder=4)
        ax.annotate(f'{s / 1000:.1f} km', end, xytext=(4, -12), textcoords='offset points',
                    fontsize=8)
    ax.set_aspect('equal')
    lo, hi = line.min(axis=0), line.max(axis=0)
    pad = 0.08 * max(hi - lo) + 50.0
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - 2 * pad, hi[1] + pad)
    # the scale bar, bottom left, in the projection's metres (true at the map's middle)
    length = _scale_length(hi[0] - lo[0] + 2 * pad)
    x0, y0 = lo[0] - pad * 0.6, lo[1] - 1.5 * pad
    ax.plot([x0, x0 + length], [y0, y0], color='k', lw=3, solid_capstyle='butt', zorder=4)
    ax.text(x0 + length / 2, y0 + 0.15 * pad, _distance(length), ha='center', va='bottom',
            fontsize=9)
    # north, bottom right: the projection's y axis is north
    ax.annotate('N', xy=(0.95, 0.2), xytext=(0.95, 0.07), xycoords='axes fraction',
                ha='center', va='center', fontsize=11, fontweight='bold',
                arrowprops={'arrowstyle': '-|>', 'color': 'k', 'lw': 1.5})
    ax.set_xticks([])
    ax.set_yticks([])
    ax.legend(loc='upper left', fontsize=8)
    runs = sum(1 for r in cmap.runs if r.cells)
    ax.set_title(f'Comfort by place: {runs} run{"s" if runs != 1 else ""}, cells of '
                 f'{cmap.settings.cell_m:g} m along {cmap.length_m / 1000:.1f} km '
                 f'(WGS84 about {cmap.lat0:.4f}°, {cmap.lon0:.4f}°)', fontsize=10)
    return fig


def write_map(cmap: ComfortMap, out: Path) -> list[Path]:
    """Write ``comfort_map.geojson`` and ``comfort_map.png`` into ``out`` (none: no map)."""
    if cmap.reason:
        return []
    from .figures import save
    return [write_geojson(cmap, out / GEOJSON), save(map_figure(cmap), out / PNG)]


def _f(x: float, digits: int = 3) -> str:
    return f'{x:.{digits}f}' if math.isfinite(x) else '–'


CELL_HEADER = ('rank', 'cell', 'from–to [km]', 'runs', 'vehicles', 'median |Cc| [m/s²]',
               'P95 |Cc|', 'max |Cc|', 'worst vehicle (its median)', 'poor runs',
               'median speed [km/h]', 'median N_MV (context)', 'fault')


def cell_rows(cmap: ComfortMap, limit: int = WORST_CELLS) -> list[list[str]]:
    """Return the worst cells first, as table rows (``CELL_HEADER``)."""
    rows = []
    for rank, c in enumerate(cmap.worst_first()[:limit], 1):
        worst = f'{c.worst_vehicle} ({_f(c.by_vehicle[c.worst_vehicle])})' \
            if c.worst_vehicle else '–'
        rows.append([str(rank), str(c.index), f'{c.start_m / 1000:.1f}–{c.end_m / 1000:.1f}',
                     str(c.runs), str(c.vehicles), _f(c.cc_median), _f(c.cc_p95),
                     _f(c.cc_max), worst, f'{c.poor_runs} of {c.eligible_runs}',
                     _f(c.speed_kmh_median, 0), _f(c.n_mv_median, 2), c.fault or ''])
    return rows


VEHICLE_HEADER = ('vehicle', 'runs', 'shared cells', 'median ratio to the others',
                  'cells where above the others', 'its median speed [km/h]',
                  "the others' [km/h]", 'call')


def vehicle_rows(cmap: ComfortMap) -> list[list[str]]:
    """One row per compared vehicle (``VEHICLE_HEADER``)."""
    return [[v.vehicle, str(v.runs), str(v.shared_cells), _f(v.median_ratio, 2),
             f'{v.worse_share:.0%}' if math.isfinite(v.worse_share) else '–',
             _f(v.speed_kmh, 0), _f(v.others_speed_kmh, 0), v.why] for v in cmap.vehicles]


def findings(cmap: ComfortMap) -> list[str]:
    """Return the calls in words, each with its numbers (track sections, then vehicles)."""
    s = cmap.settings
    out = []
    for cells in cmap.sections(TRACK):
        worst = max(cells, key=lambda c: c.cc_median)
        out.append(f'Track fault at {cells[0].start_m / 1000:.1f}–{cells[-1].end_m / 1000:.1f}'
                   f' km (cell{"s" if len(cells) > 1 else ""} '
                   f'{", ".join(str(c.index) for c in cells)}): poor (above '
                   f"{s.poor_ratio:g} x the run's own median) in {worst.poor_runs} of "
                   f'{worst.eligible_runs} runs of {worst.poor_vehicles} vehicles in cell '
                   f'{worst.index}; median |Cc| {worst.cc_median:.3f} m/s².')
    for cells in cmap.sections(REPEATABLE):
        worst = max(cells, key=lambda c: c.cc_median)
        out.append(f'Poor in most runs of one vehicle at {cells[0].start_m / 1000:.1f}–'
                   f'{cells[-1].end_m / 1000:.1f} km ({worst.poor_runs} of '
                   f'{worst.eligible_runs} runs in cell {worst.index}): the track or this '
                   "vehicle there; another vehicle's runs would tell.")
    for v in cmap.vehicles:
        if v.fault:
            out.append(f'Vehicle fault: {v.vehicle} is {v.median_ratio:.2f} x the other '
                       f'vehicles over {v.shared_cells} shared cells (median of the per-cell '
                       f'ratios; threshold {s.vehicle_ratio:g}) and above them in '
                       f'{v.worse_share:.0%} of those cells ({v.runs} runs).')
    if not out and not cmap.reason and sum(r.eligible for r in cmap.runs) >= s.track_min_runs:
        out.append('No track fault and no vehicle fault.')
    return out


def _markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    def cells(values):
        return '| ' + ' | '.join(str(v).replace('|', '\\|') for v in values) + ' |'
    return [cells(header), '|' + '---|' * len(header)] + [cells(r) for r in rows]


def method_text(cmap: ComfortMap) -> str:
    """Return what the map shows, in one paragraph."""
    s = cmap.settings
    return (f'|Cc| = √(Cc_x² + Cc_y² + Cc_z²), EN 12299 continuous comfort (the weighted '
            f'rms of the 5 s before each second), placed at the middle of its window, on '
            f"cells of {s.cell_m:g} m along a reference line made of the runs' own "
            f"positions; a run's value in a cell is the rms over its running seconds there "
            f"(every point of the car), the map's the median across runs. A cell is poor in "
            f"a run above {s.poor_ratio:g} x that run's median over the line; a track fault "
            f'is poor in at least {s.track_share:.0%} of at least {s.track_min_runs} runs, '
            f'of at least {s.track_min_vehicles} vehicles; a vehicle fault is at least '
            f'{s.vehicle_ratio:g} x the others cell by cell (median), above them in at least '
            f'{s.vehicle_share:.0%} of the shared cells. N_MV is over the last 5 minutes '
            "(kilometres before the cell): its median is context, not the cell's own. "
            'Rules and reasons: docs/fleet.md, "Comfort map".')


def summary_lines(cmap: ComfortMap) -> list[str]:
    """Return the line and the runs on it, in words."""
    mapped = [r for r in cmap.runs if r.cells]
    vehicles = sorted({r.vehicle for r in mapped})
    return [f'Reference line {cmap.length_m / 1000:.2f} km (from run '
            f'{_label(cmap, cmap.reference_run)} and extended by the others), '
            f'{len(cmap.cells)} cells with values; {len(mapped)} run(s) on the map of '
            f'{len(vehicles)} vehicle(s) ({", ".join(vehicles)}).'] + cmap.notes


def _label(cmap: ComfortMap, key: str) -> str:
    return next((r.label for r in cmap.runs if r.key == key), key)


def markdown_lines(cmap: ComfortMap | None, heading: str = '##') -> list[str]:
    """Return the fleet report's section: picture, calls, worst cells, vehicles."""
    lines = ['', f'{heading} Comfort by place', '']
    if cmap is None:
        return lines + ['No located seconds in the results (written before positions were '
                        'kept, or no bag had them): no comfort map.']
    if cmap.reason:
        return lines + [cmap.reason[0].upper() + cmap.reason[1:] + '.'] + \
            [f'* {n}' for n in cmap.notes]
    lines += [method_text(cmap), '', f'![comfort map]({PNG})', '',
              f'All cells with their statistics: `{GEOJSON}` (RFC 7946; QGIS, kepler.gl, '
              'geopandas).', '']
    lines += [f'* {x}' for x in summary_lines(cmap)]
    lines += ['', f'{heading}# Track or vehicle', ''] + [f'* {x}' for x in findings(cmap)]
    if cmap.vehicles:
        lines += [''] + _markdown_table(VEHICLE_HEADER, vehicle_rows(cmap))
    shown = min(WORST_CELLS, len(cmap.cells))
    lines += ['', f'{heading}# The {shown} worst cells', '']
    lines += _markdown_table(CELL_HEADER, cell_rows(cmap))
    return lines


def html_parts(cmap: ComfortMap, png_uri: str | None, table) -> list[str]:
    """Return the page's section (``table``: the page's HTML table maker)."""
    import html
    parts = ['<h2>Comfort by place</h2>']
    if cmap.reason:
        return parts + [f'<p class="warn">{html.escape(cmap.reason)}.</p>']
    parts.append(f'<p class="note">{html.escape(method_text(cmap))}</p>')
    if png_uri:
        parts.append(f'<img alt="comfort map" src="{png_uri}">')
    parts.append('<ul>' + ''.join(f'<li>{html.escape(x)}</li>' for x in summary_lines(cmap)
                                  + findings(cmap)) + '</ul>')
    parts.append(f'<p class="note">Every cell: {GEOJSON} beside this page (RFC 7946 '
                 'GeoJSON).</p>')
    parts.append(table(CELL_HEADER, cell_rows(cmap), 'cells'))
    return parts


def located_present(located: Any) -> bool:
    """Tell whether ``located`` has rows (None, or an empty one: no map section)."""
    return located is not None and len(located) > 0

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
``ride-comfort report``: one self-contained HTML page for a run or a measured bag.

The page holds its images as base64 ``data:`` URIs and its style inline; it names no other
file and no address, so it opens offline in any browser and can be mailed as it is.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass
import html
import io
import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from . import map_outputs
from .comfort_map import comfort_map, MapSettings
from .figures import POINT_TITLES, pyplot, rolling_figure
from ..comfort.indices import comfort_class
from ..comfort.spectra import band_rms
from ..comfort.sperling import scale_description
from ..comfort.vibration_dose import crest_warning
from ..comfort.weighting import AXES
from ..model.vehicle import POINT_NAMES

# the band over which measured and modelled vertical rms are compared: the model's
# comfort band (docs/model.md: W_b matters from 0.4 to 80 Hz; the carbody modes lie below 20)
RMS_BAND = (0.5, 40.0)       # Hz
PLOT_BAND = (0.3, 60.0)      # Hz, clipped to the Nyquist frequency


@dataclass(frozen=True)
class Prediction:
    """The model's vertical acceleration PSD per point for the run's speed and track."""

    speed_kmh: float
    source: str                      # where the speed came from ('--speed', 'the bag')
    roughness: float                 # rad*m
    track: str                       # its label
    vehicle: str                     # where the vehicle came from
    frequency: np.ndarray            # Hz
    psd: dict[str, np.ndarray]       # point -> (m/s^2)^2/Hz, one-sided


def _png(fig) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format='png', dpi=110)
    pyplot().close(fig)
    return 'data:image/png;base64,' + base64.b64encode(buffer.getvalue()).decode('ascii')


def spectra_figure(record, prediction: Prediction | None):
    """Measured carbody-frame PSDs per point (z bold, x and y faint), the model's z beside."""
    plt = pyplot()
    points = [p for p in record.points if p in record.spectra and record.spectra[p].segments]
    fig, axes = plt.subplots(1, len(points), figsize=(5.2 * len(points), 4.4), sharey=True,
                             constrained_layout=True, squeeze=False)
    for ax, point in zip(axes[0], points):
        spectrum = record.spectra[point]
        f, psd = spectrum.frequency, spectrum.psd()
        band = (f >= PLOT_BAND[0]) & (f <= min(PLOT_BAND[1], spectrum.rate / 2))
        for i, axis in enumerate('xy'):
            ax.loglog(f[band], psd[band, i], lw=0.7, alpha=0.5, label=f'measured {axis}')
        ax.loglog(f[band], psd[band, 2], lw=1.4, color='C0', label='measured z (vertical)')
        if prediction is not None and point in prediction.psd:
            inside = (prediction.frequency >= f[band][0]) & \
                (prediction.frequency <= f[band][-1])
            ax.loglog(prediction.frequency[inside], prediction.psd[point][inside], lw=1.6,
                      color='C3', ls='--', label='model, vertical')
        peak = np.nanmax(psd[band])
        ax.set_ylim(peak * 1e-6, peak * 5)      # six decades: the notches would take ten
        ax.set_title(f'{POINT_TITLES.get(point, point)}: {spectrum.segments} segments of '
                     f'{spectrum.nperseg / spectrum.rate:g} s')
        ax.set_xlabel('frequency [Hz]')
        ax.grid(True, which='both', alpha=0.3)
        # upper right: above ~20 Hz the spectra have fallen by decades (the lower left
        # holds the measured curves at low frequency)
        ax.legend(fontsize=8, loc='upper right')
    axes[0, 0].set_ylabel('acceleration PSD [(m/s²)²/Hz]')
    return fig


def _value(x: Any, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return '–'
    if isinstance(x, float):
        return f'{x:.{digits}f}'
    return str(x)


def _table(header: Sequence[str] | None, rows: Sequence[Sequence[Any]], klass: str = '') -> str:
    """Return an HTML table; ``header`` None: none (a key-value table)."""
    head = '' if header is None else '<thead><tr>' + ''.join(
        f'<th>{html.escape(str(h))}</th>' for h in header) + '</tr></thead>'
    body = ''.join('<tr>' + ''.join(f'<td>{html.escape(_value(c))}</td>' for c in row)
                   + '</tr>' for row in rows)
    return f'<table class="{klass}">{head}<tbody>{body}</tbody></table>'


def point_rows(record, prediction: Prediction | None) -> list[list[Any]]:
    """One row per point: the three N_MV, their classes, blocks, rate, vertical rms."""
    s = record.summary
    rows = []
    for p in record.points:
        en, vert, ga = (float(s[k][p])
                        for k in ('n_mv_en12299', 'n_mv_vertical_en12299', 'n_mv_gaussian'))
        spectrum = record.spectra.get(p)
        measured = float(band_rms(spectrum.frequency, spectrum.psd(), *RMS_BAND)[2]) \
            if spectrum is not None and spectrum.segments else None
        model = float(band_rms(prediction.frequency, prediction.psd[p], *RMS_BAND)) \
            if prediction is not None and p in prediction.psd else None
        rows.append([p, en, comfort_class(en), vert, ga, comfort_class(ga),
                     s['valid_blocks'][p], s['sample_rate'][p], measured, model])
    return rows


POINT_HEADER = ('point', 'N_MV EN 12299 (3 axes)', 'class', 'N_MV vertical (6·a_ZP95)',
                'N_MV eq. (47)', 'class eq. (47)', 'valid 5-s blocks', 'sample rate [Hz]',
                f'a_z rms {RMS_BAND[0]:g}–{RMS_BAND[1]:g} Hz measured [m/s²]',
                'a_z rms model [m/s²]')

# every method's row of the methods table: (method, quantity, unit, where it is in the
# summary: key, then the per-axis key or None); the summary's layout is replay --json's
METHOD_ROWS = (
    ('EN 12299', 'N_MV standard (3 axes)', '–', ('n_mv_en12299', None)),
    ('EN 12299', 'N_MV vertical (6·a_ZP95)', '–', ('n_mv_vertical_en12299', None)),
    ('paper', 'N_MV eq. (47)', '–', ('n_mv_gaussian', None)),
    ('EN 12299', 'N_VD (standing)', '–', ('n_vd', None)),
    ('ISO 2631-1', 'a_w rms', 'm/s²', ('iso2631', 'a_w_rms')),
    ('ISO 2631-1', 'VDV', 'm/s^1.75', ('iso2631', 'vdv')),
    ('ISO 2631-1', 'MTVV (largest 1-s rms)', 'm/s²', ('iso2631', 'mtvv')),
    ('ISO 2631-1', 'crest factor', '–', ('iso2631', 'crest_factor')),
    ('Sperling', 'Wz', '–', ('sperling_wz', None)),
)
METHODS_HEADER = ('method', 'quantity', 'axis', 'unit')
SIGNIFICANT = 4              # digits of the methods table (its values span 1e-3 to 10)


def _significant(x: float) -> str:
    # '#': trailing zeros kept, so that a column's digits line up (1.400, not 1.4)
    return '–' if not math.isfinite(x) else f'{x:#.{SIGNIFICANT}g}'


def method_rows(summary: dict, points: Sequence[str]) -> list[list[str]]:
    """Return a row per method, quantity and axis, a column per point (Wz: with its words)."""
    rows = []
    for method, quantity, unit, (key, inner) in METHOD_ROWS:
        per_point = {p: summary[key][p] for p in points}
        if inner is not None:
            per_point = {p: v[inner] for p, v in per_point.items()}
        axes = AXES if isinstance(next(iter(per_point.values()), None), dict) else ('',)
        for axis in axes:
            cells = []
            for p in points:
                value = float(per_point[p][axis] if axis else per_point[p])
                cell = _significant(value)
                if key == 'sperling_wz' and math.isfinite(value):
                    cell += f' ({scale_description(value)})'
                cells.append(cell)
            rows.append([method, quantity, axis or '–', unit] + cells)
    return rows


SEAT_HEADER = ('seat', 'N_VA (class)', 'a_ZP95 floor', 'a_YA95 seat pan', 'a_ZA95 seat pan',
               'a_XD95 backrest (W_c)', 'valid blocks')


def seat_rows(seats: dict[str, dict]) -> list[list[str]]:
    """Return a row per seat: N_VA with its class, the four P95 (m/s^2), the blocks it used."""
    rows = []
    for name, seat in seats.items():
        n_va = float(seat['n_va'])
        rows.append([name, _significant(n_va) + (f' ({comfort_class(n_va)})'
                                                 if math.isfinite(n_va) else '')]
                    + [_significant(float(seat[k])) for k in
                       ('a_zp95_floor', 'a_ya95', 'a_za95', 'a_xd95')]
                    + [str(seat['valid_blocks'])])
    return rows


def crest_warnings(summary: dict, points: Sequence[str]) -> list[str]:
    """ISO 2631-1's warning for every point and axis with a crest factor above 9."""
    return [w for p in points for axis, factor in summary['iso2631'][p]['crest_factor'].items()
            if (w := crest_warning(p, axis, factor))]


def _methods_section(record) -> list[str]:
    points = list(record.points)
    parts = ['<h2>Every method per point</h2>',
             '<table class="methods"><thead><tr>' + ''.join(
                 f'<th>{html.escape(h)}</th>' for h in list(METHODS_HEADER) + points)
             + '</tr></thead><tbody>' + ''.join(
                 '<tr>' + ''.join(f'<td>{html.escape(c)}</td>' for c in row) + '</tr>'
                 for row in method_rows(record.summary, points)) + '</tbody></table>']
    parts.append('<p class="note">All over the same valid 5-s blocks. N_VD: EN 12299 '
                 'complete method, standing (W_d x, y; W_b z). ISO 2631-1: W_d x, y and ISO '
                 "2631-4's W_b z, whichever set N_MV uses. Sperling's Wz: B_y x, y; B_z z, "
                 "with Sperling's words for the value. – : no value (no valid block, or a "
                 'crest factor of a zero rms). Sources and formulas: docs/methods.md.</p>')
    if record.seats:
        parts.append('<h2>Seated passengers: N_VA per seat</h2>'
                     + _table(SEAT_HEADER, seat_rows(record.seats), 'seats')
                     + '<p class="note">EN 12299 complete method, seated: 4 a_ZP95 (floor, '
                     'W_b) + 2 sqrt(a_YA95^2 + a_ZA95^2) (seat pan, W_d y, W_b z) + 4 a_XD95 '
                     '(backrest, W_c), in m/s^2, over the 5-s blocks valid on all three '
                     'sensors.</p>')
    warned = crest_warnings(record.summary, points)
    if warned:
        parts.append('<ul>' + ''.join(f'<li class="warn">{html.escape(w)}</li>'
                                      for w in warned) + '</ul>')
    else:
        parts.append('<p class="note">No crest factor above 9: ISO 2631-1\'s basic (rms) '
                     'method holds on every point and axis.</p>')
    parts.append('<p class="note">No curve-transition or discrete events: P_CT and P_DE '
                 '(EN 12299) are not computed (docs/methods.md).</p>')
    return parts


STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1200px; color: #222; }
h1 { font-size: 1.4em; } h2 { font-size: 1.15em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }
th { background: #eee; } td:first-child, th:first-child { text-align: left; }
table.meta td { text-align: left; } img { max-width: 100%; }
.warn { color: #8a4b00; } .note { color: #555; font-size: 0.9em; }
"""


def map_section(located: Any, out_dir: Path,
                settings: MapSettings = MapSettings()) -> tuple[str, list[Path]]:
    """
    Return the comfort map of one run: its HTML section and the files written in ``out_dir``.

    ``located``: the run's located seconds (``comfort_map.LOCATED_COLUMNS``, a pandas
    DataFrame or a mapping of columns). The map's PNG is in the page as a data URI (the
    page stays self-contained); ``comfort_map.geojson`` and ``comfort_map.png`` are written
    beside it. One run: the map of that run, no track- or vehicle-fault call. No position
    (no GNSS): a section that says so, and no file.
    """
    cmap = comfort_map(located, settings)
    written = map_outputs.write_map(cmap, out_dir)
    uri = None
    if not cmap.reason:
        png = out_dir / map_outputs.PNG
        uri = 'data:image/png;base64,' + base64.b64encode(png.read_bytes()).decode('ascii')
    return '\n'.join(map_outputs.html_parts(cmap, uri, _table)), written


def running_section(running: dict) -> list[str]:
    """Which blocks counted (the running rule), what it excluded, N_MV per speed class."""
    if not running:
        return []
    rule = {'speed': f"the speed rule: above {running['min_speed_kmh']:g} km/h over the "
                     'whole block',
            'vibration': 'the vibration rule (no speed source): standstills taken from the '
                         'signal',
            'all': 'every block (--running all)'}[running['rule']]
    sources = ', '.join(f"{kind} {s['topic']} ({s['type']})"
                        for kind, s in running.get('sources', {}).items()) or 'none'
    parts = ['<h2>Running: which blocks counted</h2>',
             f'<p>{html.escape(rule)}. Sources: {html.escape(sources)}. '
             f"{running['running_seconds']:g} s running, {running['excluded_seconds']:g} s "
             'excluded.</p>']
    rows = [[name, f"{e['seconds']:g}",
             ', '.join(f"{i['start_s']:.0f}–{i['end_s']:.0f} s" for i in e['intervals'])]
            for name, e in running['excluded'].items()]
    if rows:
        parts.append(_table(('excluded', 'seconds', 'intervals (from the first sample)'),
                            rows, 'running'))
    classes = running.get('speed_classes', [])
    if classes:
        points = list(classes[0]['n_mv_en12299'])
        parts.append('<h3>N_MV by speed class</h3>' + _table(
            ['speed [km/h]'] + [f'N_MV {p}' for p in points] + ['blocks'],
            [[f"{c['from_kmh']:g}–{c['to_kmh']:g}"]
             + [_value(c['n_mv_en12299'][p]) for p in points]
             + [max(c['valid_blocks'].values())] for c in classes], 'speeds'))
        parts.append('<p class="note">EN 12299 standard method over the valid blocks whose '
                     'mean speed lies in each class (short classes are no 5-min N_MV).</p>')
    parts.append('<p class="note">EN 12299 evaluates a running vehicle: a block at a stop '
                 'counts in no method (docs/running.md).</p>')
    return parts


def render(record, bag: str, prediction: Prediction | None, metadata: dict[str, Any],
           no_prediction: str = '', sections: Sequence[str] = ()) -> str:
    """Return the page as one string (``sections``: HTML added before the warnings)."""
    parts = [f'<h1>Ride comfort of {html.escape(bag)}</h1>']
    if record.interrupted:
        parts.append('<p class="warn">The evaluation was interrupted; the values cover the '
                     f'{record.duration:.0f} s read.</p>')
    parts.append('<h2>Comfort per point</h2>')
    parts.append(_table(POINT_HEADER, point_rows(record, prediction), 'points'))
    parts.append('<p class="note">EN 12299 standard method: N_MV = 6·√(a_XP95² + a_YP95² + '
                 "a_ZP95²) over the record's 5-s blocks; eq. (47) of the paper: 6 × 1.645 "
                 '× the W_b-weighted vertical rms (Gaussian). Classes: Table 1 (below 1 very '
                 'good, 1–2 good, 2–4 acceptable, 4–5 poor, above 5 very poor).</p>')
    parts += _methods_section(record)
    parts += running_section(getattr(record, 'running', {}))
    parts.append('<h2>N_MV and Cc against time</h2>')
    if len(record.updates):
        parts.append(f'<img alt="N_MV and Cc against time" src="{_png(rolling_figure(record))}">')
    else:
        parts.append('<p class="warn">No block was evaluated.</p>')
    parts.append('<h2>Acceleration spectra</h2>')
    # a point read for less than one whole segment has a spectrum of none (all NaN)
    if any(spectrum.segments for spectrum in record.spectra.values()):
        parts.append(f'<img alt="acceleration PSDs" '
                     f'src="{_png(spectra_figure(record, prediction))}">')
    else:
        parts.append('<p class="warn">No spectrum: no point had a whole 10-s segment of '
                     'data.</p>')
    if prediction is not None:
        parts.append(f'<p class="note">Model: the vehicle of {html.escape(prediction.vehicle)}'
                     f' at {prediction.speed_kmh:g} km/h (speed from '
                     f'{html.escape(prediction.source)}), track {html.escape(prediction.track)}'
                     f' (A = {prediction.roughness:.4g} rad·m). Measured: Welch, Hann window, '
                     'half overlap, in the carbody frame after the mounting correction.</p>')
    else:
        parts.append(f'<p class="note">No model spectrum: {html.escape(no_prediction)}</p>')
    parts += list(sections)
    parts.append(f'<h2>Warnings ({len(record.warnings)})</h2>')
    if record.warnings:
        parts.append('<ul>' + ''.join(f'<li class="warn">{html.escape(w)}</li>'
                                      for w in record.warnings) + '</ul>')
    else:
        parts.append('<p>None.</p>')
    parts.append('<h2>The run</h2>')
    parts.append(_table(None, [[k, v if isinstance(v, str) else json.dumps(v, sort_keys=True)]
                               for k, v in metadata.items()], 'meta'))
    body = '\n'.join(parts)
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<title>Ride comfort: {html.escape(bag)}</title><style>{STYLE}</style></head>'
            f'<body>\n{body}\n</body></html>\n')


def prediction_psd(vehicle, speed_kmh: float, roughness: float,
                   weighting: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Return the model's unweighted vertical acceleration PSD per point (POINT_NAMES)."""
    from ..model.prediction import predict
    from ..model.track import KMH
    from ..model.vehicle import VehicleModel
    result = predict(VehicleModel(vehicle), speed_kmh * KMH, roughness, weighting,
                     keep_psd=True)
    assert result.acceleration_psd is not None, 'predicted with keep_psd'
    psd = result.acceleration_psd[0, 0]
    return result.frequency, {p: psd[:, i] for i, p in enumerate(POINT_NAMES)}

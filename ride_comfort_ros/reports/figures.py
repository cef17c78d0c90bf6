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

"""The paper's Figures 2-7 (PNG) and Tables 3-6 (Markdown + CSV), ours beside the paper's."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from ..comfort.history import excluded_at
from ..comfort.indices import COMFORT_CLASSES
from ..comfort.standstill import EXCLUSIONS
from ..config.parameters import Config
from ..errors import ParameterError
from ..model import paper, study
from ..model.prediction import predict
from ..model.track import KMH, roughness_for
from ..model.vehicle import (POINT_NAMES, primary_damping_ratio, secondary_damping_ratio,
                             VehicleModel)

POINT_TITLES = {'centre': 'carbody centre', 'front': 'above the front bogie',
                'rear': 'above the rear bogie'}
PSD_SPEEDS_KMH = (100.0, 150.0, 200.0, 250.0, 300.0)
FIG4_SPEEDS_KMH = tuple(float(v) for v in range(150, 301, 5))
FIG567_BENDING = (6.0, 8.0, 10.0, 12.0, 14.0)
TRACTION_MN = tuple(np.round(np.concatenate([[0.1], np.arange(0.5, 10.01, 0.5)]), 2))
SECONDARY_RATIOS = tuple(np.linspace(0.02, 0.5, 40))
PRIMARY_RATIOS = tuple(np.linspace(0.05, 0.5, 40))


def pyplot():
    """Return matplotlib's pyplot on the file-only Agg backend."""
    import matplotlib
    matplotlib.use('Agg')   # files only; no display is needed or wanted
    import matplotlib.pyplot as plt
    return plt


def _panels(title: str):
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), sharey=True, constrained_layout=True)
    fig.suptitle(title)
    for ax, point in zip(axes, POINT_NAMES):
        ax.set_title(POINT_TITLES[point])
        ax.grid(True, which='both', alpha=0.3)
    return fig, axes


def comfort_bands(ax, labels: bool = False) -> None:
    """
    Shade Table 1's comfort classes; with ``labels``, name each at the right edge.

    Call after the y limits are set: a label sits in the middle of its band's visible part.
    """
    lower = 0.0
    colours = ('#d9f0d3', '#f0f7d0', '#fff3cc', '#fde0c5', '#f9c9c9')
    bottom, top = ax.get_ylim()
    for (upper, name), colour in zip(COMFORT_CLASSES, colours):
        ax.axhspan(lower, min(upper, 1e3), color=colour, alpha=0.6, lw=0, zorder=0)
        seen = (max(lower, bottom), min(upper, top))
        if labels and seen[1] - seen[0] > 0.04 * (top - bottom):
            # axes-fraction x, data y: the label stays at the right edge of the plot
            ax.text(0.995, sum(seen) / 2, name, transform=ax.get_yaxis_transform(),
                    ha='right', va='center', fontsize=7, color='#555555', zorder=1)
        lower = upper
    if labels:
        ax.set_ylim(bottom, top)        # the spans reach 1e3; keep the view that was set


def save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=130)
    pyplot().close(fig)
    return path


def _label(config: Config, weighting: str) -> str:
    return (f"track {config['track_quality']}, {weighting} weighting, "
            'N_MV of eq. (47)')


def figure_psd(config: Config, out: Path, weighting: str, weighted: bool) -> Path:
    """Fig. 2 (acceleration PSD) or Fig. 3 (W_ab-weighted PSD) at the three points."""
    roughness = roughness_for(config['track_quality'])
    result = predict(VehicleModel(config.vehicle), np.asarray(PSD_SPEEDS_KMH) * KMH,
                     roughness, weighting, keep_psd=True)
    psd = result.weighted_psd if weighted else result.acceleration_psd
    assert psd is not None, 'predicted with keep_psd'
    number = 3 if weighted else 2
    what = f'W_ab-weighted ({weighting}) acceleration' if weighted else 'Acceleration'
    fig, axes = _panels(f'Fig. {number}. {what} power spectral density, track '
                        f"{config['track_quality']}")
    band = result.frequency <= 20.0
    for j, speed_kmh in enumerate(PSD_SPEEDS_KMH):
        for ax, p in zip(axes, range(len(POINT_NAMES))):
            ax.semilogy(result.frequency[band], psd[0, j, band, p], lw=1.0,
                        label=f'{speed_kmh:g} km/h')
    for ax in axes:
        ax.set_xlabel('frequency [Hz]')
        ax.set_xlim(0, 20)
        ax.set_ylim(1e-7, None)
    axes[0].set_ylabel(('weighted ' if weighted else '') + 'PSD [(m/s²)²/Hz]')
    axes[0].legend()
    name = 'fig3_weighted_acceleration_psd.png' if weighted else 'fig2_acceleration_psd.png'
    return save(fig, out / name)


def figure_sweep(out: Path, name: str, title: str, x: Sequence[float], n_mv: np.ndarray,
                 bending: Sequence[float], xlabel: str,
                 paper_points: dict[str, list[tuple[float, float]]] | None = None) -> Path:
    """N_MV against a swept value, one line per bending frequency, paper values as marks."""
    fig, axes = _panels(title)
    for p, (ax, point) in enumerate(zip(axes, POINT_NAMES)):
        for b, fb in enumerate(bending):
            ax.plot(x, n_mv[b, :, p], lw=1.4, label=f'{fb:g} Hz')
        if paper_points:
            px, py = zip(*paper_points[point])
            ax.plot(px, py, 'kx', ms=7, mew=1.5, label='paper')
        ax.set_xlabel(xlabel)
        ax.set_xlim(min(x), max(x))
    axes[0].set_ylim(0.0, max(3.0, float(np.nanmax(n_mv)) * 1.05))
    for ax in axes:                 # after the limits: each class named where it shows
        comfort_bands(ax, labels=True)
    axes[0].set_ylabel('comfort index N_MV')
    # outside the data (beside the last panel): inside, it covered the paper's marks
    axes[-1].legend(title='bending frequency', fontsize=8, loc='upper left',
                    bbox_to_anchor=(1.02, 1.0))
    return save(fig, out / name)


def _write_table(out: Path, stem: str, title: str, header: list[str],
                 rows: list[list]) -> list[Path]:
    md = out / f'{stem}.md'
    text = [f'# {title}', '', '| ' + ' | '.join(header) + ' |',
            '|' + '---|' * len(header)]
    text += ['| ' + ' | '.join(_fmt(c) for c in row) + ' |' for row in rows]
    md.write_text('\n'.join(text) + '\n')
    path_csv = out / f'{stem}.csv'
    with path_csv.open('w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows([[_fmt(c) for c in row] for row in rows])
    return [md, path_csv]


def _beside_paper(label: str, keys: list[str], ours: np.ndarray, theirs) -> tuple[list, list]:
    """Build header and rows: per swept value, ours and the paper's N_MV at each point."""
    header = [label] + [f'{p} {w}' for p in POINT_NAMES for w in ('ours', 'paper')]
    rows = [[key] + [x for i in range(len(POINT_NAMES)) for x in (ours[j, i], _p(theirs[i][j]))]
            for j, key in enumerate(keys)]
    return header, rows


def _p(value: float) -> str:
    """Format a paper value as the paper prints it (two decimals)."""
    return f'{value:.2f}'


def _fmt(value) -> str:
    if isinstance(value, float):
        return '' if math.isnan(value) else f'{value:.3f}'
    return str(value)


def write_all(config: Config, out: str | Path, weighting: str = 'en12299') -> list[Path]:
    """Write every figure and table into ``out``; returns the paths written."""
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(f'--out {out}: cannot create directory ({exc.strerror})') from None
    base = config.vehicle
    roughness = roughness_for(config['track_quality'])
    speed_kmh = paper.STUDY_SPEED_KMH
    speed = speed_kmh * KMH
    label = _label(config, weighting)
    written = [figure_psd(config, out, weighting, weighted=False),
               figure_psd(config, out, weighting, weighted=True)]

    fig4 = study.speed_sweep(base, study.BENDING_FREQUENCIES, np.asarray(FIG4_SPEEDS_KMH) * KMH,
                             roughness,
                             weighting)
    quotes = {p: [(paper.FIG4_SPEED_KMH, paper.FIG4_QUOTES[fb][i]) for fb in paper.FIG4_QUOTES]
              for i, p in enumerate(POINT_NAMES)}
    written.append(figure_sweep(out, 'fig4_speed.png', f'Fig. 4. N_MV against speed ({label})',
                                FIG4_SPEEDS_KMH, fig4, study.BENDING_FREQUENCIES,
                                'speed [km/h]', quotes))

    k_xc = np.asarray(TRACTION_MN) * 1e6
    fig5 = study.traction_sweep(base, FIG567_BENDING, 2.0 * k_xc, speed, roughness, weighting)
    t4 = {p: [(k / 1e6, paper.TABLE4[i][j]) for j, k in enumerate(paper.TABLE4_KXC)]
          for i, p in enumerate(POINT_NAMES)}
    written.append(figure_sweep(out, 'fig5_traction_stiffness.png',
                                f'Fig. 5. N_MV against traction stiffness k_xc at '
                                f'{speed_kmh:g} km/h ({label})', TRACTION_MN, fig5, FIG567_BENDING,
                                'k_xc = traction_stiffness / 2 [MN/m]', t4))

    fig6 = study.secondary_damping_sweep(base, FIG567_BENDING, SECONDARY_RATIOS, speed,
                                         roughness, weighting)
    t5 = {p: [paper.TABLE5[fb][i] for fb in paper.TABLE5] for i, p in enumerate(POINT_NAMES)}
    written.append(figure_sweep(out, 'fig6_secondary_damping.png',
                                f'Fig. 6. N_MV against secondary damping ratio at '
                                f'{speed_kmh:g} km/h ({label}); x = Table 5 optima',
                                SECONDARY_RATIOS, fig6, FIG567_BENDING,
                                'secondary damping ratio ζ_zc', t5))

    fig7 = study.primary_damping_sweep(base, study.BENDING_FREQUENCIES, PRIMARY_RATIOS, speed,
                                       roughness, weighting)
    t6 = {p: list(zip(paper.TABLE6_ZETA, paper.TABLE6[i])) for i, p in enumerate(POINT_NAMES)}
    written.append(figure_sweep(out, 'fig7_primary_damping.png',
                                f'Fig. 7. N_MV against primary damping ratio at '
                                f'{speed_kmh:g} km/h ({label}); x = Table 6 (8 Hz)',
                                PRIMARY_RATIOS, fig7, study.BENDING_FREQUENCIES,
                                'primary damping ratio ζ_zb', t6))

    written += _tables(config, out, roughness, weighting)
    return written


def _tables(config: Config, out: Path, roughness: float, weighting: str) -> list[Path]:
    base = config.vehicle
    speed_kmh = paper.STUDY_SPEED_KMH
    speed = speed_kmh * KMH
    written = []
    modes = VehicleModel(base).natural_modes()
    rows = []
    for name, value in paper.TABLE3.items():
        coupled = [f for f, mode, _ in modes if mode == name]
        rows.append([name, _p(value), ', '.join(f'{f:.3f}' for f in coupled)])
    written += _write_table(out, 'table3_natural_frequencies',
                            "Table 3. Natural frequencies [Hz]: the paper's approximate values "
                            'and the coupled undamped eigenfrequencies of the 7-DOF model',
                            ['vibration mode', 'paper', 'coupled 7-DOF (ours)'], rows)

    t4 = study.traction_sweep(base, [8.0], 2.0 * np.asarray(paper.TABLE4_KXC), speed,
                              roughness, weighting)[0]
    written += _write_table(out, 'table4_traction_stiffness',
                            f'Table 4. N_MV against k_xc (traction_stiffness = 2 k_xc), 8 Hz '
                            f'bending, {speed_kmh:g} km/h, {weighting}; the paper prints its '
                            'columns as 1 to 10 MN/m, they are k_xc = 0.1, 1, ..., 9 MN/m '
                            '(docs/model.md, row 3 of the conventions)',
                            *_beside_paper('k_xc [MN/m]', [f'{k / 1e6:g}' for k in
                                                           paper.TABLE4_KXC], t4, paper.TABLE4))

    rows = []
    for fb, expected in paper.TABLE5.items():
        best = study.optimal_secondary_damping(base, fb, speed, roughness, weighting)
        rows.append([f'{fb:g} Hz'] + [
            x for i in range(3)
            for x in (best[i, 0], _p(expected[i][0]), best[i, 1], _p(expected[i][1]))])
    header = ['bending'] + [f'{p} {q} {w}' for p in POINT_NAMES
                            for q in ('zeta_zc', 'N_MV min') for w in ('ours', 'paper')]
    written += _write_table(out, 'table5_optimal_secondary_damping',
                            f'Table 5. Secondary damping ratio minimising N_MV, '
                            f'{speed_kmh:g} km/h, {weighting} (ours: bounded Brent search)',
                            header, rows)

    t6 = study.primary_damping_sweep(base, [8.0], paper.TABLE6_ZETA, speed, roughness,
                                     weighting)[0]
    written += _write_table(out, 'table6_primary_damping',
                            f'Table 6. N_MV against primary damping ratio, 8 Hz bending, '
                            f'{speed_kmh:g} km/h, {weighting}. Table 2: zeta_zc = '
                            f'{secondary_damping_ratio(base):.3f}, zeta_zb = '
                            f'{primary_damping_ratio(base):.3f}',
                            *_beside_paper('zeta_zb', [f'{z:g}' for z in paper.TABLE6_ZETA],
                                           t6, paper.TABLE6))
    return written


def write_rolling(record, out: Path) -> list[Path]:
    """
    Write the rolling series of a replay: two CSVs and a PNG.

    ``comfort_series.csv`` per block (with the Cc at each block end), ``comfort_cc.csv``
    every second, and a PNG per point of N_MV (labelled Table 1 bands) and Cc.
    """
    out = Path(out)
    updates, continuous = record.updates, record.continuous
    path_csv = out / 'comfort_series.csv'
    with path_csv.open('w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(['stamp_s', 'point', 'block_rms_weighted', 'n_mv_en12299',
                         'n_mv_vertical_en12299', 'n_mv_gaussian', 'a_p95_x', 'a_p95_y',
                         'a_p95_z', 'warming_up', 'valid_blocks', 'class_en12299',
                         'cc_x', 'cc_y', 'cc_z', 'excluded', *PLACE_COLUMNS])
        cc_at = {p: iter(continuous.at(p, updates.column('stamp_ns', p)))
                 for p in updates.names}
        why = {p: iter(exclusions(record, p, updates.column('stamp_ns', p)))
               for p in updates.names}
        place = _places(record, updates.column('stamp_ns'))
        for i, u in enumerate(updates):
            cc = next(cc_at[u.point])
            writer.writerow([f'{u.stamp_ns / 1e9:.3f}', u.point, f'{u.block_rms:.6f}',
                             f'{u.n_mv_en12299:.4f}', f'{u.n_mv_vertical_en12299:.4f}',
                             f'{u.n_mv_gaussian:.4f}', *(f'{a:.6f}' for a in u.a_p95),
                             int(u.warming_up), u.valid_blocks, u.class_en12299,
                             *(f'{c:.6f}' for c in cc), next(why[u.point]), *place[i]])
    path_cc = out / 'comfort_cc.csv'
    with path_cc.open('w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(['stamp_s', 'point', 'cc_x', 'cc_y', 'cc_z', 'excluded',
                         *PLACE_COLUMNS])
        place = _places(record, continuous.column('stamp_ns'))
        # a second is marked as its block is: the block ending at or after it
        block_ns = next(iter(getattr(record, 'histories', {}).values()), None)
        width = block_ns.block_ns if block_ns is not None else 1
        why = {p: iter(exclusions(record, p, -(-continuous.column('stamp_ns', p) // width)
                                  * width)) for p in continuous.names}
        for i, c in enumerate(continuous):
            writer.writerow([f'{c.stamp_ns / 1e9:.3f}', c.point, *(f'{v:.6f}' for v in c.cc),
                             next(why[c.point]), *place[i]])
    return [path_csv, path_cc, save(rolling_figure(record), out / 'comfort_series.png')]


PLACE_COLUMNS = ('lat', 'lon', 'distance_m', 'speed_kmh')


def _places(record, stamps_ns) -> list[tuple[str, str, str, str]]:
    """lat, lon (deg, 7 decimals: 1 cm), distance (m) and speed (km/h) as CSV text; '' unknown."""
    track = getattr(record, 'track', None)
    n = len(stamps_ns)
    if track is None:
        return [('', '', '', '')] * n
    at = track.at(stamps_ns)
    columns = [[f'{v:.{d}f}' if v == v else '' for v in at[k]]
               for k, d in (('lat', 7), ('lon', 7), ('distance_m', 1), ('speed_kmh', 2))]
    return list(zip(*columns))


def exclusions(record, point: str, stamps_ns) -> list[str]:
    """Why each block of ``point`` at ``stamps_ns`` did not count for a standstill ('': it did)."""
    history = (getattr(record, 'histories', None) or {}).get(point)
    if history is None:
        return [''] * len(stamps_ns)
    return [EXCLUSIONS.get(int(c), '') for c in excluded_at(history.rows, stamps_ns)]


def rolling_figure(record):
    """N_MV three ways (with the labelled Table 1 bands) and Cc against time, per point."""
    updates, continuous = record.updates, record.continuous
    plt = pyplot()
    n = len(record.points)
    fig, axes = plt.subplots(2 * n, 1, figsize=(12, 4.6 * n), sharex=True,
                             constrained_layout=True, squeeze=False,
                             gridspec_kw={'height_ratios': [3, 2] * n})
    stamps = np.concatenate([updates.column('stamp_ns'), continuous.column('stamp_ns')])
    t0 = int(stamps.min()) if len(stamps) else 0
    for k, point in enumerate(record.points):
        ax, ax_cc = axes[2 * k, 0], axes[2 * k + 1, 0]
        t = (updates.column('stamp_ns', point) - t0) / 1e9
        en = updates.column('n_mv_en12299', point)
        vert = updates.column('n_mv_vertical_en12299', point)
        ga = updates.column('n_mv_gaussian', point)
        warm = updates.column('warming_up', point)
        ax.plot(t, en, lw=2.2, color='C0', label='EN 12299 standard method, 3 axes')
        ax.plot(t, vert, lw=1.2, ls=':', color='C1', label='EN 12299 vertical part, 6 a_ZP95')
        ax.plot(t, ga, lw=1.0, ls='--', color='C2',
                label='eq. (47), vertical (6 × 1.645 × rms)')
        if warm.any():
            ax.axvspan(0, t[warm].max() if len(t) else 0, color='grey', alpha=0.15,
                       label='warming up (< 5 min)')
        ax.set_title(POINT_TITLES.get(point, point))
        ax.set_ylabel('N_MV')
        finite = np.concatenate([x[np.isfinite(x)] for x in (en, vert, ga)] + [[1.0]])
        ax.set_ylim(0, max(2.5, finite.max() * 1.15))
        comfort_bands(ax, labels=True)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc='upper left', bbox_to_anchor=(1.01, 1.0))
        tc = (continuous.column('stamp_ns', point) - t0) / 1e9
        values = continuous.column('cc', point).reshape(-1, 3)
        for i, axis in enumerate('xyz'):
            ax_cc.plot(tc, values[:, i], lw=0.8, label=f'Cc_{axis}')
        ax_cc.set_ylabel('Cc [m/s²]')
        ax_cc.grid(True, alpha=0.3)
        ax_cc.legend(fontsize=8, loc='upper left', bbox_to_anchor=(1.01, 1.0),
                     title='5-s rms, every 1 s', title_fontsize=8)
    axes[-1, 0].set_xlabel('time since the first sample evaluated [s]')
    return fig


def write_identification(out: Path, result, answer: dict) -> list[Path]:
    """
    Write ``identify --out``: the fit table (CSV) and, per point, measured against fitted.

    ``identify_fit.csv``: parameter, unit, value, 95 % interval, baseline, change, verdict,
    reason. ``identify_<point>.png``: the measured vertical PSD (Welch), the fit's expected
    Welch PSD, and the given vehicle's (the start), over the fitted band.
    """
    from ..condition.identification import NAMES, UNITS
    out = Path(out)
    table = out / 'identify_fit.csv'
    with table.open('w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(['parameter', 'unit', 'value', 'ci95_low', 'ci95_high', 'baseline',
                         'change', 'verdict', 'reason'])
        for n in NAMES:
            item = answer[n]
            lo, hi = item.get('ci95') or ('', '')
            change = answer['change'][n]
            writer.writerow([n, UNITS[n], '' if item['value'] is None else f"{item['value']:.6g}",
                             lo if lo == '' else f'{lo:.6g}', hi if hi == '' else f'{hi:.6g}',
                             f"{answer['baseline'][n]:.6g}",
                             '' if change is None else f'{change:.4f}', answer['verdicts'][n],
                             item.get('reason', '')])
    written = [table]
    plt = pyplot()
    for k, point in enumerate(answer['points']):
        fig, ax = plt.subplots(figsize=(8, 4.6), constrained_layout=True)
        f = result.frequency
        ax.semilogy(f, result.measured[:, k], lw=0.9, color='C0', label='measured (Welch)')
        ax.semilogy(f, result.fitted[:, k], lw=1.6, color='C3', label='fitted model')
        ax.semilogy(f, result.start[:, k], lw=1.0, ls='--', color='grey',
                    label='given vehicle (the start)')
        ax.set_xlabel('frequency [Hz]')
        ax.set_ylabel('vertical acceleration PSD [(m/s²)²/Hz]')
        ax.set_title(f"{POINT_TITLES.get(point, point)}: {answer['duration_s']:.0f} s at "
                     f"{answer['speed_kmh']:g} km/h, {result.segments} segments")
        ax.grid(True, which='both', alpha=0.3)
        ax.legend(fontsize=8)
        written.append(save(fig, out / f'identify_{point}.png'))
    return written

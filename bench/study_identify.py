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
``ride-comfort identify`` on simulated rides: accuracy, calibration, detection, length.

Every run simulates track -> vehicle -> IMU at 500 Hz and feeds the IMU specific force
through the estimator's intake with spectra on (rate from the stamps, mounting from the
first 120 s, the resampler), as ``identify`` does with a bag (``test_identify.py`` checks
that a bag gives the same numbers), then fits. The start is always the package's vehicle
on its low track, not the truth.

* **calibration**: N 20-min runs, seeds 1..N, speed 200-300 km/h, tracks alternating
  low/high, f_b x 0.85-1.25, zeta_mc 0.01-0.04, zeta_zc and zeta_zb x 0.6-1.3 (drawn
  from the seed). Per parameter: the largest and the median |error|, and how often the
  truth is inside the 95 % interval.
* **detection**: N 10-min runs of the nominal vehicle and N with 30 % less secondary
  damping (zeta_zc x 0.7), 250 km/h, low track: how often each is called 'degraded'.
* **length**: N runs at 250 km/h, low track, of 5, 10, 20 and 40 min (the first minutes of
  one 40-min ride): median |error| and median 95 % half-width per parameter.
* **speed**: N/2 10-min runs at 40, 80, 160, 250 and 300 km/h: how often each parameter
  is identified, and the median half-width.
* **sensor noise**: N/2 10-min runs at 80 and 250 km/h with white noise of 0.05 and
  0.2 m/s^2 rms on every IMU axis (a phone's accelerometer is ~0.05).

Run: python bench/study_identify.py [--seeds N] [--workers W] [--plot PNG]
(default 24 seeds, 2 workers; about 10 min on this machine).
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import math
import sys
import time

import numpy as np
from ride_comfort_ros.identification import (fit_spectra, NAMES, nominal_values,
                                             vehicle_with, verdict)
from ride_comfort_ros.parameters import load_config
from ride_comfort_ros.pipeline import ride_spectra
from ride_comfort_ros.track import KMH, ROUGHNESS_A

RATE = 500.0
SHORT = {'bending_frequency': 'f_b', 'bending_damping_ratio': 'zeta_mc',
         'secondary_damping_ratio': 'zeta_zc', 'primary_damping_ratio': 'zeta_zb',
         'track_roughness_A': 'A'}
LENGTHS = (5, 10, 20, 40)
SPEEDS = (40, 80, 160, 250, 300)
NOISY_SPEEDS = (80, 250)
NOISE = (0.05, 0.2)          # m/s^2 rms at 500 Hz: ~300 and ~1 300 ug/sqrt(Hz) (phones)


def ride(truth_values, speed_kmh, roughness, seed, minutes_list, noise=0.0):
    """Identify from the first m minutes of one simulated ride, for each m in the list."""
    base = load_config().vehicle
    spectra = ride_spectra(vehicle_with(base, truth_values), speed_kmh * KMH, roughness, seed,
                           [60.0 * m for m in minutes_list], RATE, noise=noise)
    out = {}
    for m in minutes_list:
        result = fit_spectra(spectra[60.0 * m], base, speed_kmh * KMH, ROUGHNESS_A['low'])
        out[m] = {n: (e.value, e.ci95) for n, e in result.estimates.items()}
    return out


def _draw(seed):
    rng = np.random.default_rng(seed)
    base = nominal_values(load_config().vehicle, 1.0)
    truth = np.array([base[0] * rng.uniform(0.85, 1.25), rng.uniform(0.01, 0.04),
                      base[2] * rng.uniform(0.6, 1.3), base[3] * rng.uniform(0.6, 1.3), 0.0])
    track = ('low', 'high')[seed % 2]
    truth[4] = ROUGHNESS_A[track]
    return truth, float(rng.uniform(200, 300)), track


def calibration_case(seed):
    truth, speed, track = _draw(seed)
    return truth, speed, track, ride(truth, speed, truth[4], seed, [20])[20]


def nominal_truth(zeta_scale=1.0):
    values = nominal_values(load_config().vehicle, ROUGHNESS_A['low'])
    values[2] *= zeta_scale
    return values


def detection_case(args):
    seed, scale = args
    result = ride(nominal_truth(scale), 250.0, ROUGHNESS_A['low'], 1000 + seed, [10])[10]
    return scale, result


def length_case(seed):
    return ride(nominal_truth(), 250.0, ROUGHNESS_A['low'], 2000 + seed, LENGTHS)


def speed_case(args):
    seed, speed = args
    return speed, ride(nominal_truth(), speed, ROUGHNESS_A['low'], 3000 + seed, [10])[10]


def noise_case(args):
    seed, speed, noise = args
    result = ride(nominal_truth(), speed, ROUGHNESS_A['low'], 4000 + seed, [10], noise)[10]
    return speed, noise, result


def _errors(results, truths):
    """Per parameter: |relative error| and relative half-widths (NaN where no value)."""
    err = {n: [] for n in NAMES}
    half = {n: [] for n in NAMES}
    for result, truth in zip(results, truths):
        for j, n in enumerate(NAMES):
            value, ci = result[n]
            err[n].append(abs(value / truth[j] - 1) if value is not None else math.nan)
            half[n].append((ci[1] - ci[0]) / 2 / value if value is not None else math.nan)
    return err, half


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seeds', type=int, default=24)
    ap.add_argument('--workers', type=int, default=2)
    ap.add_argument('--plot', default='docs/identify_length.png')
    args = ap.parse_args()
    sys.stdout.reconfigure(line_buffering=True)      # each table as soon as it is made
    t0 = time.time()
    pool = ProcessPoolExecutor(args.workers)
    base = nominal_truth()
    calibration = list(pool.map(calibration_case, range(1, args.seeds + 1)))
    print(f'{args.seeds} seeds on {args.workers} workers\n')

    print('Calibration: 20-min rides, 200-300 km/h, low/high track, parameters changed\n')
    print('| parameter | identified | median abs error | largest abs error | '
          'truth inside 95 % interval |')
    print('|---|---|---|---|---|')
    for j, n in enumerate(NAMES):
        values = [r[n] for _, _, _, r in calibration]
        errors = [abs(v / t[j] - 1) for (v, _), (t, _, _, _) in zip(values, calibration)
                  if v is not None]
        inside = [ci[0] <= t[j] <= ci[1] for (v, ci), (t, _, _, _) in zip(values, calibration)
                  if v is not None]
        print(f'| {SHORT[n]} | {len(errors)}/{len(values)} | {np.median(errors):.2%} | '
              f'{max(errors):.2%} | {sum(inside)}/{len(inside)} ({np.mean(inside):.0%}) |')

    cases = [(s, k) for s in range(args.seeds) for k in (1.0, 0.7)]
    detection = list(pool.map(detection_case, cases))
    print('\nDetection: 10-min rides at 250 km/h, low track (zeta_zc rule: 95 % interval '
          'below 85 % of the baseline)\n')
    print('| vehicle | degraded | ok | inconclusive |')
    print('|---|---|---|---|')
    for scale, label in ((1.0, 'nominal'), (0.7, 'secondary damping -30 %')):
        calls = [verdict_of(r, base) for k, r in detection if k == scale]
        print(f'| {label} | {calls.count("degraded")}/{len(calls)} | {calls.count("ok")} | '
              f'{calls.count("inconclusive")} |')

    lengths = list(pool.map(length_case, range(args.seeds)))
    print('\nRecord length: 250 km/h, low track, nominal vehicle (median over seeds)\n')
    header = ' | '.join(f'{SHORT[n]} err / ±95 %' for n in NAMES)
    print(f'| minutes | {header} |')
    print('|---' * (len(NAMES) + 1) + '|')
    table = {}
    for m in LENGTHS:
        err, half = _errors([r[m] for r in lengths], [base] * len(lengths))
        table[m] = {n: (np.nanmedian(err[n]), np.nanmedian(half[n])) for n in NAMES}
        cells = ' | '.join(f'{e:.1%} / {h:.1%}' for e, h in table[m].values())
        print(f'| {m} | {cells} |')

    speeds = list(pool.map(speed_case, [(s, v) for s in range(args.seeds // 2)
                                        for v in SPEEDS]))
    noisy = list(pool.map(noise_case, [(s, v, n) for s in range(args.seeds // 2)
                                       for v in NOISY_SPEEDS for n in NOISE]))
    pool.shutdown()
    print('\nSpeed: 10-min rides, low track, nominal vehicle: identified / median ±95 %\n')
    print(f"| km/h | {' | '.join(SHORT[n] for n in NAMES)} |")
    print('|---' * (len(NAMES) + 1) + '|')
    for v in SPEEDS:
        rs = [r for s, r in speeds if s == v]
        err, half = _errors(rs, [base] * len(rs))
        cells = ' | '.join(f'{sum(np.isfinite(half[n]))}/{len(rs)}, {np.nanmedian(half[n]):.1%}'
                           if np.isfinite(half[n]).any() else f'0/{len(rs)}' for n in NAMES)
        print(f'| {v} | {cells} |')

    print('\nSensor noise: 10-min rides, low track, nominal vehicle, white noise on every '
          'IMU axis: identified / median |error| / median ±95 %\n')
    print(f"| km/h | noise m/s² rms | {' | '.join(SHORT[n] for n in NAMES)} |")
    print('|---' * (len(NAMES) + 2) + '|')
    for v in NOISY_SPEEDS:
        for level in NOISE:
            rs = [r for s, n, r in noisy if s == v and n == level]
            err, half = _errors(rs, [base] * len(rs))
            cells = ' | '.join(
                f'{sum(np.isfinite(half[n]))}/{len(rs)}, {np.nanmedian(err[n]):.1%}, '
                f'{np.nanmedian(half[n]):.1%}' if np.isfinite(half[n]).any() else f'0/{len(rs)}'
                for n in NAMES)
            print(f'| {v} | {level:g} | {cells} |')

    from ride_comfort_ros.figures import pyplot, save
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for n in NAMES:
        axes[0].loglog(LENGTHS, [table[m][n][0] for m in LENGTHS], 'o-', label=SHORT[n])
        axes[1].loglog(LENGTHS, [table[m][n][1] for m in LENGTHS], 'o-', label=SHORT[n])
    for ax, title in zip(axes, ('median |error|', 'median 95 % half-width')):
        ax.set_xticks(LENGTHS, [str(m) for m in LENGTHS])
        ax.xaxis.set_minor_formatter(plt.NullFormatter())
        ax.set_xlabel('record length [min]')
        ax.set_title(f'{title}, 250 km/h, {args.seeds} seeds')
        ax.grid(True, which='both', alpha=0.3)
        ax.yaxis.set_major_formatter(plt.FuncFormatter(lambda y, _: f'{y:.1%}'))
    axes[0].legend()
    save(fig, args.plot)
    print(f'\nplot: {args.plot}; {time.time() - t0:.0f} s in all')


def verdict_of(result, base) -> str:
    from ride_comfort_ros.identification import Estimate
    value, ci = result['secondary_damping_ratio']
    return verdict(Estimate('secondary_damping_ratio', value, ci), base[2])


if __name__ == '__main__':
    main()

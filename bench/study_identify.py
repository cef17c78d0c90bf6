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
* **off-ORE tracks**: N 10-min runs of the nominal vehicle and N with zeta_zc x 0.7 at
  250 km/h on tracks of the low track's A whose corner Omega_c is 0.4 to 3 x ORE B176's
  (seed k of N: 0.4 x 7.5^(k/(N-1)), seeds 5000+k): verdicts with the corners fitted (the
  package) and with them held at ORE's (as before issue 18), same spectra.
* **not a vehicle**: N/4 seeds of each record the model does not describe, fed as spectra
  to the fit: a 2-Hz sine (0.5 m/s^2) on the three points, on one point, white noise
  (0.3 m/s^2 rms), a bogie-frame IMU (a Gaussian record of the bogie-1 frame's predicted
  vertical acceleration, 250 km/h, low track), 10 min each, and 2 h of the sine plus the
  noise: how often anything is 'degraded', how often the adequacy test rejects.
* **adequacy on the model**: how often the adequacy test rejects a fit of a simulated ride
  (every ride above: the model's own vehicle and track shape, changed parameters, noise).

Run: python bench/study_identify.py [--seeds N] [--workers W] [--plot PNG]
(default 24 seeds, 2 workers; 21 min on this 2-core machine beside other work).
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import math
import sys
import time

import numpy as np
from ride_comfort_ros.comfort.spectra import vertical_spectra
from ride_comfort_ros.condition.identification import (contract, fit, fit_spectra, NAMES,
                                                       nominal_values, SEGMENT, vehicle_with,
                                                       verdict)
from ride_comfort_ros.config.parameters import load_config
from ride_comfort_ros.model.prediction import predict
from ride_comfort_ros.model.track import KMH, OMEGA_C, OMEGA_R, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import POINT_NAMES, VehicleModel, Z_B1
from ride_comfort_ros.pipeline.simulate import ride_spectra

RATE = 500.0
SHORT = {'bending_frequency': 'f_b', 'bending_damping_ratio': 'zeta_mc',
         'secondary_damping_ratio': 'zeta_zc', 'primary_damping_ratio': 'zeta_zb',
         'track_roughness_A': 'A'}
LENGTHS = (5, 10, 20, 40)
SPEEDS = (40, 80, 160, 250, 300)
NOISY_SPEEDS = (80, 250)
NOISE = (0.05, 0.2)          # m/s^2 rms at 500 Hz: ~300 and ~1 300 ug/sqrt(Hz) (phones)
OMEGA_C_SCALES = (0.4, 3.0)  # the off-ORE tracks' corner, x ORE B176's
SIGNALS = ('sine, 3 points', 'sine, 1 point', 'white noise', 'bogie frame',
           'sine + noise, 2 h')


def ride(truth_values, speed_kmh, roughness, seed, minutes_list, noise=0.0):
    """Identify from the first m minutes of one simulated ride, for each m in the list."""
    base = load_config().vehicle
    spectra = ride_spectra(vehicle_with(base, truth_values), speed_kmh * KMH, roughness, seed,
                           [60.0 * m for m in minutes_list], RATE, noise=noise)
    out = {}
    for m in minutes_list:
        result = fit_spectra(spectra[60.0 * m], base, speed_kmh * KMH, ROUGHNESS_A['low'])
        out[m] = {n: (e.value, e.ci95) for n, e in result.estimates.items()}
        out[m]['adequate'] = result.adequacy.adequate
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


def off_ore_case(args):
    """Verdicts on an off-ORE track, the corners fitted and held: (scale, zeta, both)."""
    seed, count, zeta_scale = args
    scale = OMEGA_C_SCALES[0] * (OMEGA_C_SCALES[1] / OMEGA_C_SCALES[0]) ** (seed / max(
        count - 1, 1))
    base = load_config().vehicle
    truth = nominal_truth(zeta_scale)
    spectra = ride_spectra(vehicle_with(base, truth), 250 * KMH, truth[4], 5000 + seed,
                           [600.0], RATE, track_shape=(scale * OMEGA_C, OMEGA_R))[600.0]
    psd = np.stack([spectra[p].psd()[:, 2] for p in POINT_NAMES], axis=1)
    s = spectra['centre']
    out = {}
    for label, free in (('fitted', True), ('held', False)):
        result = fit(base, 250 * KMH, ROUGHNESS_A['low'], psd, s.segments, s.rate, s.nperseg,
                     free_shape=free)
        out[label] = _answer(result, base)
        out[label]['f_b error'] = (result.estimates['bending_frequency'].value or math.nan) \
            / truth[0] - 1
    return scale, zeta_scale, out


def _answer(result, base):
    """Return the contract's object, with under 'rule' the verdicts without the adequacy test."""
    nominal = dict(zip(NAMES, nominal_values(base, ROUGHNESS_A['low'])))
    answer = contract(result.estimates, nominal, 250.0, 600.0, [], result.segments, [],
                      result.track_shape, result.adequacy)
    answer['rule'] = {n: verdict(result.estimates[n], nominal[n]) for n in NAMES}
    return answer


def _welch(signals):
    """Point -> WelchSpectrum of a vertical record, as the estimator keeps them."""
    return vertical_spectra(signals, RATE, SEGMENT)


def _bogie_record(n, rng):
    """Draw a Gaussian record of the bogie-1 frame's vertical acceleration, 250 km/h, low track."""
    model = VehicleModel(load_config().vehicle)
    model.point_displacement = np.tile(np.eye(model.mass.shape[0])[Z_B1], (3, 1))
    f = np.fft.rfftfreq(n, 1.0 / RATE)
    psd = predict(model, 250 * KMH, ROUGHNESS_A['low'], frequency=f,
                  keep_psd=True).acceleration_psd[0, 0][:, 0]
    z = (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f))) \
        * np.sqrt(psd * RATE * n / 4.0)
    z[0] = 0.0
    return np.fft.irfft(z, n)


def signal_case(args):
    """Fit a record that is no vehicle's: (kind, degraded names, adequate, error)."""
    kind, seed = args
    rng = np.random.default_rng(6000 + seed)
    n = int((7200 if kind.endswith('2 h') else 600) * RATE)
    t = np.arange(n) / RATE
    sine = 0.5 * np.sin(2 * np.pi * 2.0 * t)
    signals = {'sine, 3 points': lambda: {p: sine for p in POINT_NAMES},
               'sine, 1 point': lambda: {'centre': sine},
               'white noise': lambda: {p: rng.normal(0.0, 0.3, n) for p in POINT_NAMES},
               'bogie frame': lambda: {p: _bogie_record(n, rng) for p in POINT_NAMES},
               'sine + noise, 2 h': lambda: {p: sine + rng.normal(0.0, 0.3, n)
                                             for p in POINT_NAMES}}[kind]()
    base = load_config().vehicle
    try:
        result = fit_spectra(_welch(signals), base, 250 * KMH, ROUGHNESS_A['low'])
    except Exception as exc:      # counted, not hidden: the study is to find these
        return kind, [], None, f'{type(exc).__name__}: {exc}'
    answer = _answer(result, base)
    return kind, [n for n in NAMES if answer['verdicts'][n] == 'degraded'], \
        answer['fit']['adequate'], ''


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
    off_ore = list(pool.map(off_ore_case, [(s, args.seeds, k) for s in range(args.seeds)
                                           for k in (1.0, 0.7)]))
    signals = list(pool.map(signal_case, [(kind, s) for kind in SIGNALS
                                          for s in range(max(args.seeds // 4, 1))]))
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

    _print_off_ore(off_ore, args.seeds)
    _print_signals(signals)
    rides = [r for *_, r in calibration] + [r for _, r in detection] + \
        [r[m] for r in lengths for m in LENGTHS] + [r for _, r in speeds] + \
        [r for *_, r in noisy]
    rejected = sum(not r['adequate'] for r in rides)
    held = [o for _, k, o in off_ore if k == 1.0]
    print('\nAdequacy test on simulated rides of the model (every ride above: calibration, '
          'detection, length, speed, noise)\n')
    print('| rides | rejected by the adequacy test |')
    print('|---|---|')
    print(f'| {len(rides)} | {rejected} ({rejected / len(rides):.1%}) |')
    fitted_off = sum(o['fitted']['fit']['adequate'] is False for o in held)
    print(f'| off-ORE tracks, nominal vehicle, corners fitted: {len(held)} | {fitted_off} |')
    print(f"| off-ORE tracks, corners held at ORE's: {len(held)} | "
          f"{sum(o['held']['fit']['adequate'] is False for o in held)} |")

    from ride_comfort_ros.reports.figures import pyplot, save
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


def _print_off_ore(off_ore, seeds):
    print(f'\nOff-ORE tracks: 10-min rides at 250 km/h, A of the low track, Omega_c '
          f'{OMEGA_C_SCALES[0]:g}-{OMEGA_C_SCALES[1]:g} x ORE B176 ({seeds} tracks); '
          "verdicts with the corners fitted and held at ORE's\n")
    print('| vehicle | corners | a vehicle parameter degraded | A degraded | '
          'zeta_zc degraded | adequacy rejected | largest f_b error |')
    print('|---|---|---|---|---|---|---|')
    # 'held, rule only': as before issue 18 (ORE's corners, no adequacy test)
    for k, label in ((1.0, 'nominal'), (0.7, 'secondary damping -30 %')):
        for corners, key in (('fitted', 'verdicts'), ('held', 'verdicts'),
                             ('held, rule only', 'rule')):
            runs = [o[corners.split(',')[0]] for _, z, o in off_ore if z == k]
            vehicle = sum(any(r[key][n] == 'degraded' for n in NAMES[:4]) for r in runs)
            rough = sum(r[key]['track_roughness_A'] == 'degraded' for r in runs)
            zeta = sum(r[key]['secondary_damping_ratio'] == 'degraded' for r in runs)
            bad = sum(r['fit']['adequate'] is False for r in runs)
            worst = max(abs(r['f_b error']) for r in runs)
            print(f'| {label} | {corners} | {vehicle}/{len(runs)} | {rough}/{len(runs)} | '
                  f'{zeta}/{len(runs)} | {bad}/{len(runs)} | {worst:.2%} |')


def _print_signals(signals):
    print('\nNot a vehicle: records the model does not describe (fitted as spectra)\n')
    print('| record | runs | anything degraded | adequacy rejected | errors |')
    print('|---|---|---|---|---|')
    for kind in SIGNALS:
        runs = [r for r in signals if r[0] == kind]
        errors = [r[3] for r in runs if r[3]]
        print(f'| {kind} | {len(runs)} | {sum(bool(r[1]) for r in runs)} | '
              f'{sum(r[2] is False for r in runs)} | {len(errors)}'
              + (f' ({errors[0]})' if errors else '') + ' |')


def verdict_of(result, base) -> str:
    from ride_comfort_ros.condition.identification import Estimate
    value, ci = result['secondary_damping_ratio']
    return verdict(Estimate('secondary_damping_ratio', value, ci), base[2])


if __name__ == '__main__':
    main()

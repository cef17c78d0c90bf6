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
Spectral prediction speed: the modal method against a per-frequency linalg.solve loop.

Workloads (issue 2): the Fig. 4 grid (16 speeds x 9 bending frequencies) and a 40-value
secondary-damping sweep (Fig. 6, 8 Hz, 250 km/h). The baseline is the straightforward
method, `spectral.reference_predict` (one 7x7 complex solve per frequency), on the same
frequency grid, timed on a sample of grid points in the same run. Targets: Fig. 4 grid well
under 1 s; >= 100x faster per point. Run: python bench/bench_spectral.py
"""

import time

import numpy as np
from ride_comfort_ros.config.parameters import load_config
from ride_comfort_ros.model import study
from ride_comfort_ros.model.prediction import frequency_grid, gaussian_n_mv, reference_predict
from ride_comfort_ros.model.track import KMH, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import VehicleModel, with_secondary_damping_ratio

SPEEDS = np.arange(150.0, 301.0, 10.0)                # 16 speeds, km/h
RATIOS = np.linspace(0.02, 0.5, 40)
BASELINE_SAMPLE = 4                                   # loop points timed (it is slow)


def best_of(fn, repeats=2):
    """Return the shortest of ``repeats`` wall times of ``fn()`` (s), and its result."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t)
    return min(times), result


def main():
    vehicle = load_config().vehicle
    a = ROUGHNESS_A['low']
    n_freq = len(frequency_grid())
    print(f'frequency grid: {n_freq} points, 0-100 Hz')

    t_grid, fig4 = best_of(lambda: study.speed_sweep(vehicle, study.BENDING_FREQUENCIES,
                                                     SPEEDS * KMH, a), 5)
    points = fig4.shape[0] * fig4.shape[1]
    t_sweep, fig6 = best_of(lambda: study.secondary_damping_sweep(vehicle, [8.0], RATIOS,
                                                                  250.0 * KMH, a), 5)

    rng = np.random.default_rng(0)
    sample = [(rng.integers(fig4.shape[0]), rng.integers(fig4.shape[1]))
              for _ in range(BASELINE_SAMPLE)]
    t_loop, worst = 0.0, 0.0
    for b, s in sample:
        model = VehicleModel(vehicle.replace(bending_frequency=study.BENDING_FREQUENCIES[b]))
        dt, ref = best_of(lambda: reference_predict(model, SPEEDS[s] * KMH, a), 1)
        t_loop += dt
        worst = max(worst, float(np.max(np.abs(gaussian_n_mv(ref) - fig4[b, s]))))
    loop_per_point = t_loop / BASELINE_SAMPLE
    model = VehicleModel(with_secondary_damping_ratio(
        vehicle.replace(bending_frequency=8.0), RATIOS[7]))
    worst = max(worst, float(np.max(np.abs(
        gaussian_n_mv(reference_predict(model, 250 * KMH, a)) - fig6[0, 7]))))

    print(f'Fig. 4 grid ({points} points): {t_grid * 1e3:.1f} ms total, '
          f'{t_grid / points * 1e3:.3f} ms/point')
    print(f'damping sweep (40 points): {t_sweep * 1e3:.1f} ms total, '
          f'{t_sweep / 40 * 1e3:.3f} ms/point')
    print(f'baseline linalg.solve loop: {loop_per_point * 1e3:.1f} ms/point '
          f'(mean of {BASELINE_SAMPLE} sampled grid points)')
    print(f'speed-up per point: Fig. 4 grid {loop_per_point / (t_grid / points):.0f}x, '
          f'damping sweep {loop_per_point / (t_sweep / 40):.0f}x (target >= 100x)')
    print(f'agreement with the baseline: max |dN_MV| = {worst:.2e}')
    print(f"Fig. 4 grid under 1 s: {'yes' if t_grid < 1.0 else 'NO'}")


if __name__ == '__main__':
    main()

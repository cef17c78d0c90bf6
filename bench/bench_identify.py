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
``ride-comfort identify`` on a 20-min three-point bag, and the likelihood's cost.

The bag (250 km/h, seed 1, 3 IMUs at 500 Hz) is simulated once into --bag. Timed, best of
two: the whole command (``identify BAG --json``, in this process), its intake (the replay
with spectra) and its fit. Then one likelihood evaluation (the model's PSD at the points
on the 4801-frequency grid, 0-60 Hz, and its expected Welch estimate) by the package's
modal method against the baseline: the same PSD by one 7x7 complex ``numpy.linalg.solve``
per frequency (the straightforward method of eq. 29), in the same run; and the same
evaluation when only the track moved (A or a corner: the vehicle's response is kept).

Run: python bench/bench_identify.py [--bag DIR]
"""

import argparse
import contextlib
import io
import math
from pathlib import Path
import tempfile

import numpy as np
from ride_comfort_ros.cli.main import main as cli
from ride_comfort_ros.condition.identification import (_Likelihood, fit_spectra, nominal_values,
                                                       SEGMENT)
from ride_comfort_ros.config.parameters import load_config
from ride_comfort_ros.interface.topics import imu_topic
from ride_comfort_ros.model.track import KMH, OMEGA_C, OMEGA_R, ROUGHNESS_A, temporal_psd
from ride_comfort_ros.model.vehicle import POINT_NAMES, VehicleModel
from ride_comfort_ros.pipeline.records import EstimatorSettings
from ride_comfort_ros.pipeline.replay import replay

from bench_spectral import best_of  # noqa: I100 - the script beside this one, in bench/


def solve_loop_psd(model: VehicleModel, speed: float, roughness: float,
                   frequency: np.ndarray) -> np.ndarray:
    """Return the baseline: acceleration PSD at the points by a linear solve per frequency."""
    out = np.zeros((len(frequency), model.point_displacement.shape[0]))
    for i, f in enumerate(frequency):
        w = 2.0 * math.pi * f
        dynamic = -w * w * model.mass + 1j * w * model.damping + model.stiffness
        eta = np.exp(1j * w * model.axle_positions / speed)
        p = np.linalg.solve(dynamic, (model.track_stiffness + 1j * w * model.track_damping) @ eta)
        out[i] = 2.0 * temporal_psd(w, speed, roughness) * w ** 4 * \
            np.abs(model.point_displacement @ p) ** 2
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--bag', default=str(Path(tempfile.gettempdir()) / 'ride_comfort_bench_'
                                         'identify'))
    args = ap.parse_args()
    bag = Path(args.bag)
    if not (bag / 'metadata.yaml').is_file():
        with contextlib.redirect_stdout(io.StringIO()):
            assert cli(['simulate', '--speed', '250', '--duration', '1200', '--seed', '1',
                        '--out', str(bag), '--force']) == 0
    config = load_config()
    speed = 250 * KMH

    def whole():
        with contextlib.redirect_stdout(io.StringIO()):
            assert cli(['identify', str(bag), '--json']) == 0
    t_whole, _ = best_of(whole)
    topics = [imu_topic(p) for p in POINT_NAMES]
    t_intake, record = best_of(lambda: replay(bag, topics, list(POINT_NAMES),
                                              EstimatorSettings(spectrum_segment=SEGMENT)))
    t_fit, result = best_of(lambda: fit_spectra(record.spectra, config.vehicle, speed,
                                                ROUGHNESS_A['low']))
    messages = sum(record.counts.values())
    print(f'20-min bag, {messages} IMU messages, {result.segments} segments of {SEGMENT:g} s')
    print(f'  identify BAG --json     {t_whole:6.2f} s   (target <= 10 s)')
    print(f'    intake (replay)       {t_intake:6.2f} s   {messages / t_intake / 1e3:.0f} k msg/s')
    print(f'    fit                   {t_fit:6.2f} s   {result.iterations} iterations, '
          f'{result.evaluations} likelihood evaluations')

    spectra = record.spectra
    s = spectra['centre']
    psd = np.stack([spectra[p].psd()[:, 2] for p in POINT_NAMES], axis=1)
    likelihood = _Likelihood(config.vehicle, speed, psd, s.rate, s.nperseg, (0.5, 20.0),
                             range(3))
    theta = np.log(np.r_[nominal_values(config.vehicle, ROUGHNESS_A['low']), OMEGA_C, OMEGA_R])

    def evaluation():
        likelihood._responses.clear()      # a new vehicle: the model, not the cache
        return likelihood.vehicle(theta)
    t_modal, _ = best_of(evaluation, 20)
    t_track, _ = best_of(lambda: likelihood.vehicle(theta), 20)   # A or a corner moved
    grid = likelihood.expected.fine[likelihood._reach]
    model = VehicleModel(config.vehicle)
    t_solve, baseline = best_of(lambda: solve_loop_psd(model, speed, ROUGHNESS_A['low'], grid),
                                3)
    from ride_comfort_ros.model.prediction import predict
    ours = predict(model, speed, ROUGHNESS_A['low'], frequency=grid,
                   keep_psd=True).acceleration_psd[0, 0]
    worst = float(np.max(np.abs(ours - baseline) / np.maximum(baseline, 1e-30 + baseline.max()
                                                              * 1e-12)))
    print(f'one likelihood evaluation ({len(grid)} frequencies, 3 points):')
    print(f'  modal method (package)  {t_modal * 1e3:7.1f} ms')
    print(f'  solve loop (baseline)   {t_solve * 1e3:7.1f} ms   {t_solve / t_modal:.0f}x slower;'
          f' largest relative difference {worst:.1e}')
    print(f"  the fit's {result.evaluations} evaluations: {result.evaluations * t_modal:.2f} s "
          f'modal, {result.evaluations * t_solve:.1f} s by the solve loop')
    print(f'  the track moved (A, Omega_c, Omega_r; the response kept) {t_track * 1e3:.1f} ms')


if __name__ == '__main__':
    main()

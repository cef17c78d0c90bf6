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

"""One model, two methods: the time-domain run agrees with the spectral prediction."""

import numpy as np
import pytest
from ride_comfort_ros.comfort.estimator import ComfortMonitor
from ride_comfort_ros.model.imu import imu_samples
from ride_comfort_ros.model.prediction import predict, trapezoid_weights
from ride_comfort_ros.model.simulation import TrackVehicleSimulation
from ride_comfort_ros.model.state_space import MINIMUM_SAMPLE_RATE
from ride_comfort_ros.model.track import KMH, LONGEST_WAVELENGTH, MAX_SPEED_KMH, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import POINT_NAMES, VehicleModel

SEEDS = (0, 1, 2)


def run(vehicle, seed, minutes=20, speed_kmh=250.0, fs=500.0):
    sim = TrackVehicleSimulation(vehicle, speed_kmh * KMH, ROUGHNESS_A['low'], seed, fs,
                                 start_ns=10 ** 12)
    # the estimator as a measured bag meets it: rate from the stamps, auto mounting, 3 axes
    monitor = ComfortMonitor(list(POINT_NAMES))
    for _ in range(int(minutes * 60)):
        chunk = sim.step(int(fs))
        for i, point in enumerate(POINT_NAMES):
            monitor.step(point, chunk.stamps_ns,
                         imu_samples(chunk.carbody, i).linear_acceleration)
    monitor.finish()
    return {k: np.array([monitor.estimators[p].record_summary()[k] for p in POINT_NAMES])
            for k in ('n_mv_gaussian', 'n_mv_en12299', 'n_mv_vertical_en12299')}


@pytest.fixture(scope='module')
def runs(vehicle):
    return [run(vehicle, seed) for seed in SEEDS]


def test_20_minutes_at_250_kmh_match_predict(vehicle, runs):
    # Per 20-min run the weighted rms scatters by ~1 % between seeds (measured: 0.985-1.009
    # of the prediction); the mean of 3 seeds has ~0.6 %. The discretisation biases are
    # < 0.5 % (FOH input 0.13 % below 10 Hz, digital W_ab 0.33 %). 3 %: the bound,
    # about 5 standard errors.
    predicted = predict(VehicleModel(vehicle), 250 * KMH, ROUGHNESS_A['low']).n_mv[0, 0]
    simulated = np.mean([r['n_mv_gaussian'] for r in runs], axis=0)
    np.testing.assert_allclose(simulated, predicted, rtol=0.03)
    for r in runs:   # every single seed too, at 3 standard errors of one run
        np.testing.assert_allclose(r['n_mv_gaussian'], predicted, rtol=0.03)


def test_en12299_is_markedly_smaller_than_gaussian(runs):
    # docs/model.md: for stationary random data the 95th percentile of 5-s block rms
    # values is far below 1.645 x the rms (measured ~0.75); bounds 0.6-0.9 leave room for
    # seed scatter
    for r in runs:
        ratio = r['n_mv_vertical_en12299'] / r['n_mv_gaussian']
        assert np.all((ratio > 0.6) & (ratio < 0.9))


def test_three_axes_add_little_on_the_simulated_car(runs):
    # the simulated sensor sees the vertical motion plus (g + a_z) sin(phi) on x from the
    # carbody's pitch and bending rotation, and nothing on y: the standard method's value is
    # at least its vertical part and, the rotation being small, within 1 % of it
    for r in runs:
        assert np.all(r['n_mv_en12299'] >= r['n_mv_vertical_en12299'])
        np.testing.assert_allclose(r['n_mv_en12299'], r['n_mv_vertical_en12299'], rtol=0.01)


def test_at_the_speed_limit_the_lowest_rate_still_matches_predict(vehicle):
    # MAX_SPEED_KMH is set by the track spectrum, not by the simulation: at 500 km/h and the
    # lowest accepted rate (100 Hz) the track input reaches its highest frequencies, and the
    # time-domain run still follows the prediction. Measured (10 min, seed 0): 0.977 / 0.972
    # / 0.978 of it (the first-order-hold bias at 100 Hz is ~1-2 %, 10-min seed scatter
    # ~1.5 %); 5 % is that bias plus two standard errors.
    r = run(vehicle, 0, minutes=10, speed_kmh=MAX_SPEED_KMH, fs=MINIMUM_SAMPLE_RATE)
    predicted = predict(VehicleModel(vehicle), MAX_SPEED_KMH * KMH,
                        ROUGHNESS_A['low']).n_mv[0, 0]
    np.testing.assert_allclose(r['n_mv_gaussian'], predicted, rtol=0.05)


def _long_wave_share(vehicle, speed_kmh, bending_frequency):
    """Share of the weighted carbody variance per point from waves > LONGEST_WAVELENGTH."""
    speed = speed_kmh * KMH
    result = predict(VehicleModel(vehicle.replace(bending_frequency=bending_frequency)),
                     speed, ROUGHNESS_A['low'], keep_psd=True)
    psd = result.weighted_psd[0, 0] * trapezoid_weights(result.frequency)[:, None]
    longer = result.frequency < speed / LONGEST_WAVELENGTH
    return psd[longer].sum(axis=0) / psd.sum(axis=0)


def test_speed_limit_keeps_the_comfort_band_on_described_track(vehicle):
    # track.MAX_SPEED_KMH's reason, pinned: at 500 km/h, for bending 6-14 Hz, waves longer
    # than the 150 m the spectrum describes carry <= 2.4 % of the weighted variance at every
    # point (measured max 2.34 %, centre at 12 Hz); at 600 km/h they carry up to 13.3 %, so
    # the limit is where the share starts to grow, not an arbitrary round number.
    at_limit = [_long_wave_share(vehicle, MAX_SPEED_KMH, f) for f in (6, 8, 10, 12, 14)]
    assert np.max(at_limit) < 0.025
    beyond = [_long_wave_share(vehicle, 600.0, f) for f in (6, 8, 10, 12, 14)]
    assert np.max(beyond) > 0.07

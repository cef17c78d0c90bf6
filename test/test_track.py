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

"""Synthetic track irregularity: eq. (35) with docs/model.md's variance convention."""

import numpy as np
import pytest
from ride_comfort_ros.model.track import (AxleTrackInput, KMH, ROUGHNESS_A, spatial_psd,
                                          TrackProfile, variance)
from scipy import signal

AXLES = np.array([10.78, 8.22, -8.22, -10.78])   # Table 2 geometry, m ahead of centre
A_LOW = ROUGHNESS_A['low']


def axle_input(seed, speed_kmh, fs=500.0, roughness=A_LOW):
    profile = TrackProfile(1.0, seed, start=-12.0)
    return AxleTrackInput(profile, AXLES, fs, speed_kmh * KMH, roughness)


def test_variance_matches_eq35_convention():
    # sigma^2 = (1/pi) int_0^inf S dOmega. The variance sits in wavelengths ~ 2 pi/Omega_r
    # = 305 m, so one 200 km record has a relative standard error ~ sqrt(2/(Omega_r L))
    # = 2.2 %; the mean of 12 seeds ~ 0.6 %. Tolerance 2.5 % (4 standard errors).
    x = np.arange(0.0, 200e3, 2.0)
    values = [TrackProfile(A_LOW, seed).sample(x)[0].var() for seed in range(12)]
    assert np.mean(values) == pytest.approx(variance(A_LOW), rel=0.025)


@pytest.mark.parametrize('speed_kmh', [200.0, 300.0])
def test_welch_psd_matches_eq35_in_comfort_band(speed_kmh):
    # Welch over 1200 s with 16.4 s segments (50 % overlap, ~290 segments, ~150 of them
    # independent): ~8 % per bin; the narrowest band (0.5-1 Hz) averages 8 bins, ~3 %.
    # Tolerance 12 %: 4 standard errors of that band.
    fs = 500.0
    track = axle_input(3, speed_kmh, fs)
    eta = np.concatenate([track.step(10000)[0][:, 0] for _ in range(60)])
    f, pxx = signal.welch(eta, fs=fs, nperseg=8192)
    v = speed_kmh * KMH
    theory = 2.0 * spatial_psd(2 * np.pi * f / v, A_LOW) / v    # one-sided per Hz
    edges = [0.5, 1, 2, 4, 8, 16, 30]
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (f >= lo) & (f < hi)
        assert band.sum() >= 8
        ratio = pxx[band].mean() / theory[band].mean()
        assert ratio == pytest.approx(1.0, abs=0.12), f'{lo}-{hi} Hz'


def test_axles_see_delayed_copies():
    # at 72 km/h and 500 Hz the axle spacings are whole numbers of samples (64, 475, 539)
    fs, v = 500.0, 20.0
    track = axle_input(1, v / KMH, fs)
    eta, eta_dot = track.step(20000)
    for j, spacing in enumerate(AXLES[0] - AXLES):
        d = int(round(spacing * fs / v))
        np.testing.assert_allclose(eta[d:, j], eta[:len(eta) - d, 0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(eta_dot[d:, j], eta_dot[:len(eta) - d, 0], atol=1e-13)


def test_chunking_does_not_change_samples():
    whole = axle_input(7, 250.0).step(30000)
    parts = axle_input(7, 250.0)
    pieces = [parts.step(n) for n in (1, 2, 997, 4096, 13, 24891)]
    assert np.array_equal(np.vstack([p[0] for p in pieces]), whole[0])
    assert np.array_equal(np.vstack([p[1] for p in pieces]), whole[1])


def test_same_seed_same_track_other_seed_other_track():
    a = axle_input(5, 250.0).step(1000)[0]
    assert np.array_equal(a, axle_input(5, 250.0).step(1000)[0])
    assert not np.allclose(a, axle_input(6, 250.0).step(1000)[0])


def test_derivative_is_consistent():
    # the frequency-domain model feeds i w eta for eta': the transfer from eta to eta_dot,
    # estimated by Welch over 600 s, is i 2 pi f within 3 % over 0.5-30 Hz: eta_dot is
    # exactly d/dt of the (interpolated) profile, and the 3 % covers the Hann window's
    # leakage on the steep spectrum in the lowest bins (elsewhere it is < 1 %)
    fs = 500.0
    track = axle_input(2, 250.0, fs)
    eta, eta_dot = (np.concatenate(x)[:, 0] for x in zip(*[track.step(5000)
                                                           for _ in range(60)]))
    f, p_xx = signal.welch(eta, fs=fs, nperseg=4096)
    _, p_xy = signal.csd(eta, eta_dot, fs=fs, nperseg=4096)
    band = (f >= 0.5) & (f <= 30.0)
    np.testing.assert_allclose(p_xy[band] / p_xx[band], 2j * np.pi * f[band], rtol=0.03)


def test_speed_change_keeps_profile_continuous():
    track = axle_input(4, 200.0)
    before = track.step(2000)[0]
    track.set_speed(300.0 * KMH)
    after = track.step(2000)[0]
    steps = np.abs(np.diff(np.vstack([before, after]), axis=0))
    jump = steps[len(before) - 1]
    # the step across the change is an ordinary step at the new speed, not a jump
    assert np.all(jump < 5 * np.median(steps[len(before):], axis=0))
    # positions integrate speed: 2000 samples at 200 km/h, then 2000 at 300 km/h
    assert track.position == pytest.approx(-0.0 + 2000 * 200 * KMH / 500
                                           + 2000 * 300 * KMH / 500, rel=1e-12)


def test_roughness_change_ramps_without_jump():
    track = axle_input(4, 250.0, roughness=ROUGHNESS_A['high'])
    before = track.step(1000)[0]
    track.set_roughness(ROUGHNESS_A['low'])
    after = np.vstack([track.step(1000)[0] for _ in range(30)])
    steps = np.abs(np.diff(np.vstack([before, after]), axis=0))
    assert steps.max() < 10 * np.median(steps)
    late = after[-15000:]                      # > 20 m ramp behind every axle
    ratio = late.std() / before.std()
    assert 1.0 < ratio < 3.0                   # sqrt(1.08e-6 / 4.032e-7) = 1.64 in expectation


def test_starts_stationary():
    # the first sample across 400 seeds has the stationary variance (std error 7 %)
    first = [TrackProfile(1.0, seed).sample(np.array([0.0]))[0][0] for seed in range(400)]
    assert np.var(first) == pytest.approx(variance(1.0), rel=0.25)

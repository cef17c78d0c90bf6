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

"""The streaming Welch average against scipy's Welch estimate of the whole stream."""

import numpy as np
import pytest
from ride_comfort_ros.comfort.estimator import PointEstimator
from ride_comfort_ros.comfort.mounting import MountingSpec
from ride_comfort_ros.comfort.spectra import band_rms, WelchSpectrum
from scipy import signal

RATE = 500.0
NS = 1_000_000_000
# the same segments summed in another order: a few ulps of the largest bin, not more
RTOL = 1e-12


def _scipy(x: np.ndarray, nperseg: int) -> np.ndarray:
    return signal.welch(x, fs=RATE, nperseg=nperseg, noverlap=nperseg // 2, axis=0)[1]


def _fed(x: np.ndarray, sizes) -> WelchSpectrum:
    spectrum = WelchSpectrum(RATE, x.shape[1], segment=2.0)
    i = 0
    for n in sizes:
        spectrum.add(x[i:i + n])
        i += n
    spectrum.add(x[i:])
    return spectrum


@pytest.mark.parametrize('sizes', [[], [1] * 3000, [7, 999, 1000, 1001, 4096, 3]])
def test_any_chunking_gives_scipys_welch_of_the_whole_stream(sizes):
    x = np.random.default_rng(1).normal(size=(60_000 + 123, 3)) + [0.0, 0.0, 9.81]
    spectrum = _fed(x, sizes)
    expected = _scipy(x, spectrum.nperseg)
    assert spectrum.segments == (len(x) - 1000) // 500 + 1
    np.testing.assert_allclose(spectrum.psd(), expected, rtol=RTOL, atol=0)
    np.testing.assert_array_equal(spectrum.frequency,
                                  signal.welch(x[:, 0], fs=RATE, nperseg=1000)[0])


def test_a_restart_drops_the_unfinished_segment():
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(5_250, 2)), 3.0 * rng.normal(size=(8_100, 2))
    spectrum = WelchSpectrum(RATE, 2, segment=2.0)
    spectrum.add(a)
    spectrum.restart()
    spectrum.add(b)
    # the mean over both pieces' segments, none of which spans the cut
    m_a, m_b = (len(a) - 1000) // 500 + 1, (len(b) - 1000) // 500 + 1
    expected = (m_a * _scipy(a, 1000) + m_b * _scipy(b, 1000)) / (m_a + m_b)
    assert spectrum.segments == m_a + m_b
    np.testing.assert_allclose(spectrum.psd(), expected, rtol=RTOL, atol=0)


def test_no_whole_segment_is_nan():
    spectrum = WelchSpectrum(RATE, 1, segment=2.0)
    spectrum.add(np.zeros((999, 1)))
    assert spectrum.segments == 0 and np.isnan(spectrum.psd()).all()


def test_the_estimator_taps_the_carbody_frame_signal_the_same_at_any_chunking():
    """A 7-Hz vertical sine of 0.1 m/s^2 on a tilted sensor: its rms, after the mounting."""
    t = np.arange(int(200 * RATE)) / RATE
    z = 9.80665 + 0.1 * np.sin(2 * np.pi * 7.0 * t)
    pitch = np.radians(3.0)       # nose-up sensor: part of z shows on the sensor's x
    force = np.stack([z * np.sin(pitch), np.zeros_like(z), z * np.cos(pitch)], axis=1)
    stamps = (1000 * NS + np.round(t * NS)).astype(np.int64)
    results = []
    for chunk in (1000, 7919):
        est = PointEstimator('centre', RATE, mounting=MountingSpec(auto=True),
                             spectrum_segment=10.0)
        for i in range(0, len(t), chunk):
            est.step(stamps[i:i + chunk], force[i:i + chunk])
        est.finish()
        (spectrum,) = est.spectra.values()
        results.append(spectrum.psd())
        rms = band_rms(spectrum.frequency, spectrum.psd(), 6.0, 8.0)
        # a sine's rms is amplitude/sqrt(2); the Hann window's leakage stays within
        # +-2 bins (0.2 Hz), and the mounting found from gravity puts it back on z
        assert rms[2] == pytest.approx(0.1 / np.sqrt(2), rel=2e-3)
        assert rms[0] < 1e-6 * rms[2]
    np.testing.assert_array_equal(results[0], results[1])

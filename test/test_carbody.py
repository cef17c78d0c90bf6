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

"""Samples into the carbody frame, weighted: segments, settling, the rotation, the spectra."""

import numpy as np
import pytest
from ride_comfort_ros.comfort.carbody import CarbodyStream, SETTLE_TIME


NS = 1_000_000_000
FS = 100.0
# sensor x -> carbody y, y -> z, z -> x: a rotation that is not its own transpose
CYCLE = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def stream(rotation=CYCLE, spectrum_segment=None):
    s = CarbodyStream(spectrum_segment)
    s.design('en12299', FS)
    s.rotation = rotation
    return s


def sine_on_x(seconds, start_s=0.0, fs=FS):
    """Return a 1 Hz, 1 m/s^2 sine on sensor x (where W_d and W_ab pass most of it)."""
    t = start_s + np.arange(int(seconds * fs)) / fs
    force = np.zeros((len(t), 3))
    force[:, 0] = np.sin(2 * np.pi * t)
    return np.round(t * NS).astype(np.int64), force


def test_a_segment_gives_every_sample_and_settles_for_its_first_seconds():
    stamps, force = sine_on_x(10.0)
    s = stream()
    g1, _, settling1, _ = s.step(stamps, force, FS)
    g2, _, settling2, _ = s.end_segment()
    # samples on the grid pass through; the resampler holds the last two until the end
    assert np.array_equal(np.concatenate([g1, g2]), stamps)
    settling = np.concatenate([settling1, settling2])
    assert settling.sum() == int(SETTLE_TIME * FS)          # 3 s at 100 Hz: 300 samples
    assert settling[:300].all()
    # a new segment (after a gap) settles again from its own first sample
    later, force = sine_on_x(4.0, start_s=20.0)
    _, _, settling, _ = s.step(later, force, FS)
    assert settling.sum() == 300 and settling[:300].all()


def test_the_rotation_takes_sensor_x_to_carbody_y():
    stamps, force = sine_on_x(10.0)
    _, squares, _, _ = stream().step(stamps, force, FS)
    # all of it on carbody y, exactly none on x and z (they are 0 * a sine)
    assert squares[:, 0].max() == 0.0 and squares[:, 2].max() == 0.0
    # W_d at 1 Hz passes about 0.95 of it (the curve peaks near 1.0 between 0.5 and 2 Hz);
    # a mean square after settling well above 0.3 tells it is the 0.5 of a unit sine
    assert squares[500:, 1].mean() == pytest.approx(0.5 * 0.95 ** 2, rel=0.15)


def test_one_spectrum_per_rate_restarted_with_each_segment():
    s = stream(spectrum_segment=2.0)
    stamps, force = sine_on_x(6.0)
    s.step(stamps, force, FS)
    s.end_segment()
    s.design('en12299', 200.0)
    stamps, force = sine_on_x(6.0, start_s=10.0, fs=200.0)
    s.step(stamps, force, 200.0)
    assert sorted(s.spectra) == [100.0, 200.0]
    assert s.spectrum is s.spectra[200.0]

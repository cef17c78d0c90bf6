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

"""Sample rate from stamps and the streaming cubic resampler (``sampling.py``)."""

import numpy as np
import pytest
from ride_comfort_ros.comfort.sampling import (lagrange_weights, measure_rate, round_rate,
                                               UniformResampler)
from scipy.interpolate import BarycentricInterpolator

NS = 10 ** 9
T0 = 1_700_000_000 * NS


def jittered(n, fs, seed=0):
    steps = (0.6 + 0.8 * np.random.default_rng(seed).random(n)) * NS / fs
    return T0 + np.cumsum(steps).astype(np.int64)


def resample(t, x, chunk):
    r = UniformResampler(432.0 if chunk else 500.0, x.shape[1])
    pieces = [r.step(t[i:i + chunk], x[i:i + chunk]) for i in range(0, len(t), chunk)]
    pieces.append(r.finish())
    return np.concatenate([p[0] for p in pieces]), np.concatenate([p[1] for p in pieces])


def test_weights_equal_scipy_lagrange():
    rng = np.random.default_rng(1)
    nodes = T0 + np.sort(rng.integers(0, 10 ** 7, size=(50, 4)), axis=1)
    at = nodes[:, 1] + (nodes[:, 2] - nodes[:, 1]) // 3
    values = rng.normal(size=(50, 4))
    ours = np.einsum('mk,mk->m', lagrange_weights(nodes, at), values)
    for i in range(50):       # scipy on the same nodes, relative to the first (float safe)
        ref = BarycentricInterpolator((nodes[i] - nodes[i, 0]).astype(float), values[i])
        assert ours[i] == pytest.approx(float(ref(float(at[i] - nodes[i, 0]))), rel=1e-9,
                                        abs=1e-12)


def test_samples_on_the_grid_pass_bit_for_bit():
    t = T0 + np.round(np.arange(5000) * NS / 500.0).astype(np.int64)
    x = np.random.default_rng(2).normal(size=(5000, 3))
    r = UniformResampler(500.0, 3)
    a, b = r.step(t, x)
    c, d = r.finish()
    np.testing.assert_array_equal(np.concatenate([a, c]), t)
    np.testing.assert_array_equal(np.concatenate([b, d]), x)


@pytest.mark.parametrize('chunk', [1, 3, 1000])
def test_chunking_never_changes_a_sample(chunk):
    t = jittered(6000, 432.0)
    x = np.random.default_rng(3).normal(size=(6000, 2))
    whole = resample(t, x, 6000)
    parts = resample(t, x, chunk)
    np.testing.assert_array_equal(parts[0], whole[0])
    np.testing.assert_array_equal(parts[1], whole[1])
    # the grid: first stamp + round(k / rate), up to the last stamp
    k = np.arange(len(whole[0]))
    np.testing.assert_array_equal(whole[0], t[0] + np.round(k * NS / 432.0).astype(np.int64))
    assert whole[0][-1] <= t[-1] < whole[0][-1] + NS / 432.0 * 1.5


@pytest.mark.parametrize('fs,bound', [(432.0, 0.0015), (200.0, 0.025)])
def test_resampling_error_at_30_hz(fs, bound):
    # a 30 Hz sine on 0.6-1.4 jittered stamps: the rms of the error over the rms
    # (docs/measured-data.md: 0.09 % at 432 Hz, 1.8 % at 200 Hz; bounds ~1.5x those)
    t = jittered(int(fs * 30), fs, seed=4)
    x = np.sin(2 * np.pi * 30.0 * (t - t[0]) / NS + 0.3)[:, None]
    r = UniformResampler(fs, 1)
    g, v = (np.concatenate(p) for p in zip(r.step(t, x), r.finish()))
    truth = np.sin(2 * np.pi * 30.0 * (g - t[0]) / NS + 0.3)
    assert np.sqrt(np.mean((v[:, 0] - truth) ** 2) / 0.5) < bound


def test_rate_is_robust_to_jitter_gaps_and_lost_samples():
    t = jittered(40000, 432.0, seed=5)
    t = np.concatenate([t[:10000], t[10000:] + 30 * NS])          # a 30-s gap
    t = np.delete(t, np.arange(20000, 21000, 7))                   # single samples lost
    # 39 000 intervals uniform in 0.6-1.4: the mean within 0.1 % (3 sigma 0.2 %/sqrt(n)...)
    assert measure_rate(t) == pytest.approx(432.0, rel=0.002)
    regular = T0 + np.arange(5000) * 2_000_000
    assert measure_rate(np.delete(regular, [100, 2000, 4000])) == 500.0
    assert np.isnan(measure_rate(regular[:2]))


def test_rate_rounding_to_four_digits():
    rates = [round_rate(r) for r in (431.73, 500.02, 99.996, 1234.5)]
    assert rates == [431.7, 500.0, 100.0, 1234.0]

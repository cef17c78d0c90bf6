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

"""W_a W_b: the analogue formulas of eq. (45)-(46) and the ISO 8041-1 Annex B values."""

import math

import numpy as np
import pytest
from ride_comfort_ros.comfort.weighting import (_bilinear, digital_sos, rate_assessment,
                                                sections_response, wb_sections,
                                                weighting_magnitude, weighting_sections,
                                                WeightingFilter)
from ride_comfort_ros.errors import ParameterError, RateError
from scipy import signal


def eq45_46(f):
    """Evaluate the paper's eq. (45) and (46) typed in directly, Q_3 = 0.8 (docs/model.md)."""
    s = 2j * math.pi * np.asarray(f)
    tp = 2 * math.pi
    f1, f2, q1 = 0.4, 100.0, 0.71
    f3, f4, f5, f6, q2, q3, q4, k = 16.0, 16.0, 2.5, 4.0, 0.63, 0.8, 0.8, 0.4
    h_a = s ** 2 * (tp * f2) ** 2 / ((s ** 2 + tp * f1 / q1 * s + (tp * f1) ** 2)
                                     * (s ** 2 + tp * f2 / q1 * s + (tp * f2) ** 2))
    h_b = ((s + tp * f3) * (s ** 2 + tp * f5 / q3 * s + (tp * f5) ** 2) * tp * k * f4 ** 2
           * f6 ** 2) / ((s ** 2 + tp * f4 / q2 * s + (tp * f4) ** 2)
                         * (s ** 2 + tp * f6 / q4 * s + (tp * f6) ** 2) * f3 * f5 ** 2)
    return h_a * h_b


def test_en12299_sections_equal_eq45_46():
    f = np.geomspace(0.05, 400.0, 500)
    np.testing.assert_allclose(weighting_magnitude(f, 'en12299'), np.abs(eq45_46(f)),
                               rtol=1e-12)


# ISO 8041-1 Annex B magnitudes of W_b (the formula gives 4 digits)
ISO_8041_WB = [(1.0, 0.3853), (3.981, 0.8850), (6.310, 1.054), (10.0, 0.9745),
               (15.85, 0.8144), (100.0, 0.1154)]


@pytest.mark.parametrize('frequency,magnitude', ISO_8041_WB)
def test_iso_wb_against_iso8041_annex_b(frequency, magnitude):
    # W_b with band limiting, as an ISO 8041 meter applies it; 4 printed digits -> 6e-4 rel
    w = weighting_magnitude(np.array([frequency]), 'iso2631')[0]
    assert w == pytest.approx(magnitude, rel=6e-4)


def test_en_differs_from_iso_as_documented():
    # docs/model.md: the EN set differs from the ISO set by -7.5 % at 4 Hz and +13 % at 16 Hz
    ratio = np.abs(sections_response(wb_sections('en12299'), [4.0, 16.0])
                   / sections_response(wb_sections('iso2631'), [4.0, 16.0]))
    assert ratio[0] - 1 == pytest.approx(-0.075, abs=0.005)
    assert ratio[1] - 1 == pytest.approx(0.13, abs=0.005)


def test_unknown_weighting_is_a_parameter_error():
    with pytest.raises(ParameterError, match='weighting'):
        weighting_magnitude(np.array([1.0]), 'iso9999')


# --- the digital filter (issue 3) -------------------------------------------------------

def digital_error(name, fs, axis='z'):
    f = np.linspace(0.5, 30.0, 2000)
    _, h = signal.sosfreqz(digital_sos(name, fs, axis), worN=f, fs=fs)
    return float(np.max(np.abs(np.abs(h) / weighting_magnitude(f, name, axis) - 1)))


# the figures of docs/measured-data.md (largest of W_d, W_ab over 0.5-30 Hz): 0.7 % at 100 Hz,
# 0.45 % at 200 Hz, 0.14 % at 432 Hz, 0.11 % at 500 Hz, 0.03 % at 1000 Hz; each bound ~1.3x
# its figure
@pytest.mark.parametrize('fs,bound', [(100.0, 0.009), (200.0, 0.006), (432.0, 0.002),
                                      (500.0, 0.0015), (1000.0, 0.0005)])
@pytest.mark.parametrize('name', ['en12299', 'iso2631'])
@pytest.mark.parametrize('axis', ['x', 'z'])
def test_digital_follows_the_analogue(name, fs, bound, axis):
    assert digital_error(name, fs, axis) < bound


def test_refinement_keeps_the_out_of_band_gain_down():
    # from 30 to 80 Hz the refined filter may fall below the analogue but not rise more
    # than 6 % above it (measured: +5 % at worst, 100-200 Hz)
    for fs in (100.0, 200.0, 500.0):
        for axis in 'xz':
            f = np.linspace(30.0, min(80.0, 0.45 * fs), 300)
            _, h = signal.sosfreqz(digital_sos('en12299', fs, axis), worN=f, fs=fs)
            assert np.max(np.abs(h) / weighting_magnitude(f, 'en12299', axis)) < 1.06


def test_vectorised_bilinear_equals_scipy():
    for b, a in weighting_sections('en12299', 'z') + weighting_sections('iso2631', 'x'):
        prewarps = np.array([2.0, 60.0, 500.0])
        rows = _bilinear(b, a, 432.0, prewarps)
        for row, w in zip(rows, prewarps):
            k = w / np.tan(w / (2 * 432.0))
            bz, az = signal.bilinear(b, a, fs=k / 2)
            np.testing.assert_allclose(row, np.concatenate([bz, az]) / az[0], rtol=0,
                                       atol=1e-12)


def test_wd_is_the_iso_2631_transition():
    # W_d: |H_t| = |1 + s/w3| / |1 + s/(Q4 w4) + (s/w4)^2| with f3 = f4 = 2 Hz, Q4 = 0.63,
    # times the band limiting; at 2 Hz |H_t| = |1 + j| / |j / 0.63| = 0.63 sqrt(2)
    f = np.array([2.0])
    band = np.abs(sections_response(weighting_sections('en12299', 'x')[:2], f))[0]
    assert weighting_magnitude(f, 'en12299', 'x')[0] / band == pytest.approx(
        0.63 * np.sqrt(2), rel=1e-12)


def test_rates_refused_warned_or_accepted():
    # <= 60 Hz cannot represent 30 Hz: refused; 61-65 Hz within ISO 8041 but > 2 %: warned
    with pytest.raises(RateError, match='60 Hz'):
        rate_assessment('en12299', 60.0)
    worst, warning = rate_assessment('en12299', 62.0)
    assert 0.02 < worst < 0.11 and 'within ISO 8041' in warning
    assert rate_assessment('en12299', 200.0)[1] == ''


def test_gravity_gives_no_transient():
    # a real accelerometer at rest reads +9.80665 m/s^2 from its first sample on; what is
    # left is rounding of the steady state (6e-12 with scipy 1.11), where a cold start
    # would ring with the full 9.8 m/s^2 step through the high pass
    out = WeightingFilter('en12299', 500.0).step(np.full(2500, 9.80665))
    assert np.max(np.abs(out)) < 1e-9


def test_streaming_equals_one_pass():
    x = 9.80665 + np.random.default_rng(3).normal(size=7000)
    whole = WeightingFilter('en12299', 500.0).step(x)
    f = WeightingFilter('en12299', 500.0)
    parts = np.concatenate([f.step(x[a:b]) for a, b in [(0, 1), (1, 999), (999, 7000)]])
    np.testing.assert_allclose(parts, whole, rtol=0, atol=1e-13)


def test_filter_is_causal():
    # an impulse at sample 1000 leaves samples before it untouched (filtfilt would not)
    x = np.zeros(3000)
    x[1000] = 1.0
    y = WeightingFilter('en12299', 500.0).step(x)
    assert np.all(y[:1000] == 0.0) and np.abs(y[1000:]).max() > 0.0

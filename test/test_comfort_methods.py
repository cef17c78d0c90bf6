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
The methods beside N_MV, and the W_c and Sperling weightings they need.

EN 12299's N_VD and N_VA, ISO 2631-1's VDV, MTVV and crest factor, Sperling's Wz.

Analytic cases: a sine (and two summed sines) of amplitude A at f through the estimator;
every 5-s block then holds whole periods, so P50 = P95 = the block rms A |W(f)| / sqrt(2),
and the ISO and Sperling values follow from the closed-form weighted signal.
"""

import json
import math

import numpy as np
import pytest
from ride_comfort_ros.comfort.complete_method import n_va, n_vd
from ride_comfort_ros.comfort.estimator import ComfortMonitor, PointEstimator
from ride_comfort_ros.comfort.mounting import MountingSpec
from ride_comfort_ros.comfort.sperling import ride_index, scale_description, sine_ride_index
from ride_comfort_ros.comfort.vibration_dose import CREST_LIMIT, RunningMeanSquare
from ride_comfort_ros.comfort.weighting import (band_limiting, digital_deviation,
                                                ISO8041_TOLERANCE, METHOD_EVALUATIONS,
                                                REFINE_EVALUATIONS, sections_response,
                                                weighting_magnitude)
from ride_comfort_ros.pipeline.records import ComfortRecord, conclude, EstimatorSettings

FS = 200.0
G = 9.80665
T0 = 1_700_000_000 * 10 ** 9
NS = 10 ** 9
LEVEL = MountingSpec(auto=False)
BLOCKS = 12                      # 60 s of valid blocks: enough for the percentiles


def run(force, fs=FS, chunk=997, weighting='en12299', backrest=False):
    """Feed (n, 3) specific force at ``fs`` to one point; return its record summary."""
    t = T0 + np.round(np.arange(len(force)) * NS / fs).astype(np.int64)
    est = PointEstimator('p', fs, weighting, evaluation_blocks=BLOCKS, mounting=LEVEL,
                         backrest=backrest)
    for i in range(0, len(t), chunk):
        est.step(t[i:i + chunk], force[i:i + chunk])
    est.finish()
    return est.record_summary()


def sines(components, seconds=70.0, fs=FS):
    """Gravity on z plus sines: ``components`` = [(axis, amplitude m/s^2, frequency Hz)]."""
    t = np.arange(int(seconds * fs)) / fs
    f = np.zeros((len(t), 3))
    f[:, 2] = G
    for axis, a, frequency in components:
        f[:, 'xyz'.index(axis)] += a * np.sin(2 * np.pi * frequency * t)
    return f


def gain(frequency, axis, weighting='en12299'):
    return float(weighting_magnitude(np.array([frequency]), weighting, axis)[0])


# -- the weightings ----------------------------------------------------------------------
def test_wc_is_the_transition_at_8_hz_with_the_band_limiting():
    # ISO 2631-1 Table 3, W_c: f3 = f4 = 8 Hz, Q4 = 0.63, K = 1, no upward step; written
    # out here by hand: H_t(jw) = (1 + jw/w3) / (1 + jw/(Q4 w4) - w^2/w4^2)
    f = np.array([0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 31.5, 63.0])
    w, w8 = 2 * np.pi * f, 2 * np.pi * 8.0
    h_t = (1 + 1j * w / w8) / (1 + 1j * w / (0.63 * w8) - (w / w8) ** 2)
    for name, q in (('en12299', 0.71), ('iso2631', 1 / math.sqrt(2))):
        band = sections_response(band_limiting(q), f)
        np.testing.assert_allclose(weighting_magnitude(f, name, 'wc'), np.abs(band * h_t),
                                   rtol=1e-12)
    # at its corner the transition gives sqrt(2) Q4 = 0.891 (the 8 Hz point of the table,
    # 0.5 % under it from the band limiting's tail)
    assert gain(8.0, 'wc') == pytest.approx(math.sqrt(2) * 0.63, rel=0.01)


def test_sperling_b_is_the_published_curve():
    # B_z(f) = 0.588 sqrt((1.911 f^2 + (0.25 f^2)^2) / ((1 - 0.277 f^2)^2 + (1.563 f -
    # 0.0368 f^3)^2)), B_y = 1.25 B_z; the analogue sections equal it to rounding
    f = np.geomspace(0.2, 80.0, 50)
    b_z = 0.588 * np.sqrt((1.911 * f ** 2 + (0.25 * f ** 2) ** 2)
                          / ((1 - 0.277 * f ** 2) ** 2 + (1.563 * f - 0.0368 * f ** 3) ** 2))
    np.testing.assert_allclose(weighting_magnitude(f, 'en12299', 'sperling_z'), b_z, rtol=1e-12)
    np.testing.assert_allclose(weighting_magnitude(f, 'iso2631', 'sperling_y'), 1.25 * b_z,
                               rtol=1e-12)


@pytest.mark.parametrize('lateral', [False, True])
def test_sperling_b_reproduces_sperlings_sine_formula(lateral):
    # Sperling's own 0.896 (A^3 F(f) / f)^(1/10) and (A B(f))^0.3 are two published forms
    # of one index: they agree to 2.5 % from 1 to 10 Hz (measured: vertical -2.5..+0.8 %,
    # lateral -2.4..+1.6 %; B is a smooth fit of F's corners at 5.4 and 5.9 Hz)
    a = 0.8
    for f in (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0):
        b = gain(f, 'sperling_y' if lateral else 'sperling_z')
        assert ride_index((a * b) ** 2 / 2) == pytest.approx(
            sine_ride_index(a, f, lateral), rel=0.025)


@pytest.mark.parametrize('fs', [61.0, 100.0, 200.0, 500.0, 2000.0])
@pytest.mark.parametrize('name,curve,evaluations', [
    ('en12299', 'wc', REFINE_EVALUATIONS), ('iso2631', 'wc', REFINE_EVALUATIONS),
    ('iso2631', 'x', METHOD_EVALUATIONS), ('iso2631', 'z', METHOD_EVALUATIONS),
    ('en12299', 'sperling_x', METHOD_EVALUATIONS), ('en12299', 'sperling_z', METHOD_EVALUATIONS)])
def test_method_weightings_stay_in_iso8041_wherever_n_mv_runs(fs, name, curve, evaluations):
    # rate_assessment checks N_MV's curves only (it accepts every rate above 60 Hz): the
    # methods' own digital curves, as the methods design them (W_c as a backrest point's
    # own weighting; the second ISO set and Sperling's B with the shorter refinement),
    # must hold ISO 8041's tolerance at those rates as well (measured at 61 Hz: W_c
    # -2.1/+4.4 %, Sperling -2.6/+5.6 %, ISO W_d 3.5 %), and 1 % from 100 Hz on
    # (measured: ISO W_d 0.69 % at 100 Hz, 0.46 % at 200 Hz)
    lo, hi = digital_deviation(name, fs, curve, evaluations)
    assert ISO8041_TOLERANCE[0] < lo and hi < ISO8041_TOLERANCE[1]
    if fs >= 100.0:
        assert 0.99 < lo and hi < 1.01


# -- the estimator, analytic cases ------------------------------------------------------
@pytest.mark.parametrize('axis,frequency', [('x', 1.0), ('y', 2.0), ('z', 4.0), ('z', 10.0)])
def test_a_sine_gives_every_method_in_closed_form(axis, frequency):
    a = 0.4
    s = run(sines([(axis, a, frequency)]))
    blocks = s['valid_blocks']
    assert blocks >= BLOCKS - 1            # 70 s: 3 s settling, then whole blocks
    k = 'xyz'.index(axis)
    # N_VD: P50 = P95 = A |W| / sqrt(2) on the axis (W_d on x, y; W_b on z), 0 elsewhere;
    # 0.5 % covers the digital weighting at 200 Hz (<= 0.45 %)
    rms = a * gain(frequency, axis) / math.sqrt(2)
    p50 = np.zeros(3)
    p50[k] = rms
    assert s['n_vd'] == pytest.approx(n_vd(p50, p50), rel=0.005)
    assert s['n_vd'] == pytest.approx(
        {'x': 12 * rms, 'y': 6 * rms + 5 * rms, 'z': 3 * rms}[axis], rel=0.005)
    iso = s['iso2631']
    # ISO 2631: a_w = A |W_iso| sin(...): rms A|W|/sqrt(2); VDV = A |W| (3 T / 8)^(1/4) over
    # the valid time T (mean of sin^4 is 3/8); a 1-s window holds whole periods, so MTVV is
    # the rms; crest factor sqrt(2). 0.5 % again for the digital weighting.
    a_w = a * gain(frequency, axis, 'iso2631')
    valid_time = blocks * 5.0
    assert iso['a_w_rms'][axis] == pytest.approx(a_w / math.sqrt(2), rel=0.005)
    assert iso['vdv'][axis] == pytest.approx(a_w * (3 * valid_time / 8) ** 0.25, rel=0.005)
    assert iso['mtvv'][axis] == pytest.approx(a_w / math.sqrt(2), rel=0.005)
    assert iso['crest_factor'][axis] == pytest.approx(math.sqrt(2), rel=0.005)
    # Sperling: Wz = (100 A B(f))^0.3 on the axis (B_y on x and y); 0.3 * 0.5 % in Wz
    b = gain(frequency, 'sperling_z' if axis == 'z' else 'sperling_y')
    assert s['sperling_wz'][axis] == pytest.approx((100 * a * b) ** 0.3, rel=0.002)
    for other in 'xyz':         # nothing on the other axes
        if other != axis:
            assert iso['vdv'][other] < 1e-6 * iso['vdv'][axis]
            assert s['sperling_wz'][other] < 0.1 * s['sperling_wz'][axis]


def test_summed_sines_add_as_the_closed_forms_say():
    # two sines on z, 2 and 5 Hz (5 s and 1 s hold whole periods of both, and 5 != 3 x 2,
    # so no fourth-order product has a mean): rms^2 = (b1^2 + b2^2) / 2, mean of a_w^4 =
    # 3/8 (b1^4 + b2^4) + 3/2 b1^2 b2^2, MTVV = the rms; N_VD = 3 a_ZP50 of the summed rms
    a1, a2 = 0.3, 0.2
    s = run(sines([('z', a1, 2.0), ('z', a2, 5.0)]))
    T = s['valid_blocks'] * 5.0
    en = [a1 * gain(2.0, 'z'), a2 * gain(5.0, 'z')]
    assert s['n_vd'] == pytest.approx(3 * math.sqrt((en[0] ** 2 + en[1] ** 2) / 2), rel=0.005)
    b1, b2 = a1 * gain(2.0, 'z', 'iso2631'), a2 * gain(5.0, 'z', 'iso2631')
    iso = s['iso2631']
    fourth = 3 / 8 * (b1 ** 4 + b2 ** 4) + 1.5 * b1 ** 2 * b2 ** 2
    assert iso['vdv']['z'] == pytest.approx((fourth * T) ** 0.25, rel=0.005)
    assert iso['mtvv']['z'] == pytest.approx(math.sqrt((b1 ** 2 + b2 ** 2) / 2), rel=0.005)
    s1, s2 = a1 * gain(2.0, 'sperling_z'), a2 * gain(5.0, 'sperling_z')
    assert s['sperling_wz']['z'] == pytest.approx(
        (2e4 * (s1 ** 2 + s2 ** 2) / 2) ** 0.15, rel=0.002)


def test_n_vd_takes_p50_and_p95_of_the_blocks():
    # lateral level steps between blocks: P50 and P95 differ, and N_VD takes each where the
    # formula says: 3 sqrt(4 a_YP50^2) + 5 a_YP95 (the percentiles of the block rms values)
    fs, f = FS, 2.0
    levels = np.array([0.1, 0.2, 0.4, 0.8] * 4)       # 16 blocks of 5 s, one level each
    t = np.arange(int((3 + 5 * len(levels)) * fs)) / fs
    amplitude = np.r_[np.full(int(3 * fs), levels[0]), np.repeat(levels, int(5 * fs))]
    force = np.zeros((len(t), 3))
    force[:, 2] = G
    force[:, 1] = amplitude * np.sin(2 * np.pi * f * t)
    s = run(force)
    est_rms = s['a_p95']['y']
    rms = levels * gain(f, 'y') / math.sqrt(2)
    assert s['valid_blocks'] >= 14
    # blocks straddling a step are part one level and part the next; the test reads the
    # estimator's own block values instead of guessing them
    est = PointEstimator('p', fs, 'en12299', evaluation_blocks=BLOCKS, mounting=LEVEL)
    stamps = T0 + np.round(np.arange(len(t)) * NS / fs).astype(np.int64)
    est.step(stamps, force)
    est.finish()
    y = est.history.rows['rms'][est.history.rows['valid']][:, 1]
    assert s['n_vd'] == pytest.approx(
        3 * 2 * np.percentile(y, 50) + 5 * np.percentile(y, 95), rel=1e-12)
    assert est_rms == pytest.approx(np.percentile(y, 95), rel=1e-12)
    assert np.percentile(y, 50) < 0.7 * np.percentile(y, 95)     # they do differ
    assert rms.min() * 0.99 < y.min() and y.max() < rms.max() * 1.01


def test_n_va_is_the_formula():
    # 4 a_ZP95 (floor) + 2 sqrt(a_YA95^2 + a_ZA95^2) (seat pan) + 4 a_XD95 (backrest)
    assert n_va(0.1, 0.3, 0.4, 0.05) == pytest.approx(0.4 + 2 * 0.5 + 0.2, rel=1e-15)


def test_a_backrest_point_weights_x_with_wc():
    # the backrest's a_XD is W_c weighted: 6 Hz on x reads |W_c(6)|, not |W_d(6)| (2.2x less)
    a, f = 0.4, 6.0
    s = run(sines([('x', a, f)]), backrest=True)
    assert s['a_p95']['x'] == pytest.approx(a * gain(f, 'wc') / math.sqrt(2), rel=0.005)
    assert gain(f, 'wc') > 2 * gain(f, 'x')
    floor = run(sines([('x', a, f)]))
    assert floor['a_p95']['x'] == pytest.approx(a * gain(f, 'x') / math.sqrt(2), rel=0.005)


def test_crest_factor_above_nine_is_warned_and_a_sine_is_not():
    # a 10 ms shock of 5 m/s^2 every 5 s on a 0.05 m/s^2 sine: the crest factor is far
    # above 9, and ISO 2631-1's rule is said; the sine alone has sqrt(2) and no warning
    fs = FS
    force = sines([('z', 0.05, 3.0)], seconds=70.0)
    shocks = sines([('z', 0.05, 3.0)], seconds=70.0)
    shocks[int(4.2 * fs)::int(5 * fs), 2] += 5.0
    for f, warned in ((force, False), (shocks, True)):
        t = T0 + np.round(np.arange(len(f)) * NS / fs).astype(np.int64)
        monitor = ComfortMonitor(['p'], fs, evaluation_blocks=BLOCKS, mountings={'p': LEVEL})
        record = ComfortRecord(['p'])
        record.add(monitor.step('p', t, f))
        record.add(monitor.finish())
        conclude(record, monitor, EstimatorSettings(sample_rate=fs, evaluation_blocks=BLOCKS))
        crest = record.summary['iso2631']['p']['crest_factor']['z']
        text = ' | '.join(record.warnings)
        assert ('crest factor' in text) == warned
        if warned:
            assert crest > 2 * CREST_LIMIT and 'p: crest factor' in text and 'VDV and MTVV' in text
        else:
            assert crest == pytest.approx(math.sqrt(2), rel=0.01)


def test_running_mean_square_is_the_sliding_mean_whatever_the_chunks():
    rng = np.random.default_rng(3)
    x = rng.random((3000, 3))
    settling = np.zeros(3000, bool)
    settling[:50] = True
    n = 100
    outs = []
    for chunk in (1, 7, 1000, 3000):
        r = RunningMeanSquare(n)
        outs.append(np.concatenate([r.step(x[i:i + chunk], settling[i:i + chunk])
                                    for i in range(0, 3000, chunk)]))
    for other in outs[1:]:
        assert np.array_equal(outs[0], other)        # bit for bit
    brute = np.zeros_like(x)
    for i in range(50 + n - 1, 3000):
        brute[i] = x[i - n + 1:i + 1].mean(axis=0)
    np.testing.assert_allclose(outs[0], brute, rtol=1e-12, atol=0)


def test_chunking_changes_no_method_value():
    rng = np.random.default_rng(7)
    f = sines([('z', 0.3, 2.0)], seconds=70.0) + 0.2 * rng.standard_normal((int(70 * FS), 3))
    assert json.dumps(run(f, chunk=7)) == json.dumps(run(f, chunk=1000))


def test_sperling_scale_words():
    # a value reads as the highest level of Sperling's scale it reaches
    assert scale_description(0.0) == scale_description(0.99) == 'below just noticeable'
    assert scale_description(1.0) == 'just noticeable'
    assert scale_description(2.4) == 'clearly noticeable'
    assert scale_description(2.5) == 'more pronounced but not unpleasant'
    assert scale_description(4.7) == 'extremely unpleasant, harmful on prolonged exposure'
    assert scale_description(math.nan) == ''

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
The rolling comfort estimator, three axes.

EN 12299 blocks, eq. (47), Cc, warm-up, rate from the stamps, resampling, mounting, data
problems.
"""

import math

import numpy as np
import pytest
from ride_comfort_ros.comfort.estimator import (a_p95, ComfortMonitor, n_mv_en12299,
                                                n_mv_vertical_en12299, PointEstimator)
from ride_comfort_ros.comfort.mounting import MountingSpec
from ride_comfort_ros.comfort.weighting import weighting_magnitude
from ride_comfort_ros.errors import RateError
from scipy.spatial.transform import Rotation

FS = 500.0
G = 9.80665
T0 = 1_700_000_000 * 10 ** 9          # an epoch-like start stamp, ns
NS = 10 ** 9
LEVEL = MountingSpec(auto=False)       # a sensor known to sit level: no 120-s wait


def stamps(n, start=T0, fs=FS):
    return start + np.round(np.arange(n) * 1e9 / fs).astype(np.int64)


def jittered(n, fs, seed=0, start=T0):
    """Android-style stamps: each interval uniformly 0.6-1.4 of nominal."""
    steps = (0.6 + 0.8 * np.random.default_rng(seed).random(n)) * 1e9 / fs
    return start + np.cumsum(steps).astype(np.int64)


SINGLES = 1500      # samples each side of an event fed one at a time (``feed(near=...)``)


def _edges(n, chunk, near):
    """Chunk starts: ``chunk`` apart, but one sample at a time within SINGLES of ``near``."""
    if not near:
        return list(range(0, n, chunk))
    single = np.zeros(n, bool)
    for k in near:
        single[max(0, k - SINGLES):k + SINGLES] = True
    edges, i = [], 0
    while i < n:
        edges.append(i)
        i += 1 if single[i] else min(499, max(1, int(np.argmax(single[i:])) or n - i))
    return edges


def feed(estimator, t, x, chunk=10, near=()):
    """
    Feed ``t``, ``x`` in chunks of ``chunk`` samples; return updates, incidents, Cc.

    ``near`` (sample indices, with chunk 1): one sample at a time only around these (the
    events a test is about), chunks of up to 499 elsewhere: a one-sample chunk at every
    event, at a fraction of the cost of a whole record fed sample by sample.
    """
    updates, incidents, continuous = [], [], []
    edges = _edges(len(t), chunk, near if chunk == 1 else ())
    for i, j in zip(edges, edges[1:] + [len(t)]):
        r = estimator.step(t[i:j], x[i:j])
        updates += r.updates
        incidents += r.incidents
        continuous += r.continuous
    r = estimator.finish()
    return updates + r.updates, incidents + r.incidents, continuous + r.continuous


def force(t, axis, a, frequency):
    """Return gravity on z plus a sine on ``axis`` as specific force, shape (n, 3)."""
    f = np.zeros((len(t), 3))
    f[:, 2] = G
    f[:, 'xyz'.index(axis)] += a * np.sin(2 * np.pi * frequency * (t - t[0]) / 1e9)
    return f


@pytest.mark.parametrize('fs,irregular', [(200.0, False), (432.0, True), (1000.0, False)])
@pytest.mark.parametrize('axis', ['x', 'y', 'z'])
@pytest.mark.parametrize('weighting', ['en12299', 'iso2631'])
def test_sine_through_each_axis_gives_the_weighted_rms(fs, irregular, axis, weighting):
    # every 5-s block of a sine has rms a/sqrt(2) |W(f)| on its axis and 0 on the others, so
    # N_MV = 6 a/sqrt(2) |W(f)| (W_d on x, y; W_ab on z). 1 % (the bound) covers the
    # digital filters (<= 0.45 % at 200 Hz), the cubic resampling of the 0.6-1.4 jittered
    # 432 Hz stamps (<= 0.1 % at 25 Hz) and a block holding a non-integer number of periods.
    a = 0.3
    n = int(fs * 45)       # 10 s rate window, 3 s settling, then 5 full blocks and more
    t = jittered(n, fs) if irregular else stamps(n, fs=fs)
    for frequency in (1.0, 4.0, 25.0):
        est = PointEstimator('centre', None, weighting, evaluation_blocks=5, mounting=LEVEL)
        updates, incidents, _ = feed(est, t, force(t, axis, a, frequency), chunk=997)
        expected = 6 * a / math.sqrt(2) * weighting_magnitude(np.array([frequency]),
                                                              weighting, axis)[0]
        last = updates[-1]
        assert not incidents and not last.warming_up
        assert est.rate == pytest.approx(fs, rel=0.01)       # measured, not given
        assert last.n_mv_en12299 == pytest.approx(expected, rel=0.01)
        p95 = dict(zip('xyz', last.a_p95))
        assert p95[axis] == pytest.approx(expected / 6, rel=0.01)
        assert all(p95[other] < 1e-6 * p95[axis] for other in 'xyz' if other != axis)


def test_vertical_sine_keeps_the_papers_conventions():
    # z alone: the three-axis value is its vertical part, and eq. (47) is 1.645 times it
    a, frequency = 0.3, 6.3
    t = stamps(int(FS * 400))
    est = PointEstimator('centre', FS)
    updates, incidents, _ = feed(est, t, G + a * np.sin(2 * np.pi * frequency * (t - T0) / 1e9),
                                 chunk=500)
    expected = 6 * a / math.sqrt(2) * weighting_magnitude(np.array([frequency]))[0]
    last = updates[-1]
    assert not incidents and not last.warming_up
    assert last.n_mv_vertical_en12299 == pytest.approx(expected, rel=0.005)
    assert last.n_mv_en12299 == pytest.approx(last.n_mv_vertical_en12299, rel=1e-9)
    assert last.n_mv_gaussian == pytest.approx(1.6448536 * expected, rel=0.005)


def test_standard_method_combines_the_axes():
    # EN 12299: N_MV = 6 sqrt(a_XP95^2 + a_YP95^2 + a_ZP95^2), each P95 over its own axis
    rms = np.array([[0.1, 0.2, 0.3], [0.2, 0.1, 0.5], [0.3, 0.4, 0.1]])
    p95 = a_p95(rms)
    np.testing.assert_allclose(p95, np.percentile(rms, 95, axis=0), rtol=1e-12)
    assert n_mv_en12299(p95) == pytest.approx(6 * math.sqrt(np.sum(p95 ** 2)), rel=1e-12)
    assert n_mv_vertical_en12299(np.arange(1, 101) / 100) == pytest.approx(6 * 0.9505,
                                                                           rel=1e-12)


def test_tilted_sensor_gives_the_untilted_result():
    # a sensor mounted with roll 15 deg, pitch -10 deg sees the carbody force rotated; auto
    # mounting (median force over the first 120 s) must undo it: the same N_MV within 1 %
    # (the median of a noisy record is off gravity by ~1e-3 rad, a 1e-6 cross-talk)
    rng = np.random.default_rng(3)
    t = stamps(int(FS * 260))
    carbody = np.zeros((len(t), 3))
    carbody[:, 2] = G
    carbody += rng.normal(size=carbody.shape) * np.array([0.05, 0.15, 0.3])
    rotation = Rotation.from_euler('ZYX', [0.0, -10.0, 15.0], degrees=True).as_matrix()
    sensor = carbody @ rotation            # rows: f_s = R^T f_c
    level, _, _ = feed(PointEstimator('c', FS, evaluation_blocks=20, mounting=LEVEL),
                       t, carbody, chunk=1000)
    est = PointEstimator('c', FS, evaluation_blocks=20)
    tilted, _, _ = feed(est, t, sensor, chunk=1000)
    assert est.mounting.roll_deg == pytest.approx(15.0, abs=0.2)
    assert est.mounting.pitch_deg == pytest.approx(-10.0, abs=0.2)
    assert est.mounting.source == 'auto'
    assert tilted[-1].n_mv_en12299 == pytest.approx(level[-1].n_mv_en12299, rel=0.01)
    assert tilted[-1].n_mv_vertical_en12299 == pytest.approx(level[-1].n_mv_vertical_en12299,
                                                             rel=0.01)
    # without the correction the vertical part reads low by cos(15) cos(10) ~ 5 %
    blind = PointEstimator('c', FS, evaluation_blocks=20, mounting=LEVEL)
    uncorrected, _, _ = feed(blind, t, sensor, chunk=1000)
    assert uncorrected[-1].n_mv_vertical_en12299 < 0.97 * level[-1].n_mv_vertical_en12299


def test_given_mounting_is_used_as_given():
    est = PointEstimator('c', FS, mounting=MountingSpec(False, 15.0, -10.0, 90.0))
    assert est.mounting.as_dict() == {'roll_deg': 15.0, 'pitch_deg': -10.0, 'yaw_deg': 90.0,
                                      'source': 'given'}


def test_blocks_warm_up_and_cadence():
    t = stamps(int(FS * 320))
    x = G + 0.2 * np.sin(2 * np.pi * 5 * (t - T0) / 1e9)
    updates, _, _ = feed(PointEstimator('front', FS, mounting=LEVEL), t, x, chunk=500)
    ends = np.array([u.stamp_ns for u in updates])
    assert np.all(np.diff(ends) == 5 * 10 ** 9) and np.all(ends % (5 * 10 ** 9) == 0)
    # the first block is excluded (filter settling), then one valid block per 5 s
    assert math.isnan(updates[0].block_rms)
    valid = [u.valid_blocks for u in updates]
    assert valid[1:] == sorted(valid[1:]) and max(valid) == 60
    assert all(u.warming_up for u in updates if u.valid_blocks < 60)
    assert not updates[-1].warming_up


def test_continuous_comfort_every_second():
    # Cc_z of a 4 Hz sine is a/sqrt(2) |W_ab(4 Hz)| once 5 s of settled data exist, and one
    # value comes every whole second of stamps
    a = 0.3
    t = stamps(int(FS * 30))
    _, _, cc = feed(PointEstimator('c', FS, mounting=LEVEL), t, force(t, 'z', a, 4.0),
                    chunk=333)
    ends = np.array([c.stamp_ns for c in cc])
    assert np.all(np.diff(ends) == NS) and np.all(ends % NS == 0)
    values = np.array([c.cc for c in cc])
    valid = np.isfinite(values[:, 2])
    assert not valid[:7].any()            # 3 s settling, then a full 5-s window at 8 s
    assert valid[7:].all()
    expected = a / math.sqrt(2) * weighting_magnitude(np.array([4.0]))[0]
    np.testing.assert_allclose(values[valid, 2], expected, rtol=0.01)
    assert np.all(values[valid, :2] < 1e-9)


def test_chunking_does_not_change_results():
    rng = np.random.default_rng(0)
    t = jittered(int(FS * 150), FS)
    x = np.array([0.0, 0.0, G]) + rng.normal(size=(len(t), 3))
    a = feed(PointEstimator('centre'), t, x, chunk=7)
    b = feed(PointEstimator('centre'), t, x, chunk=5000)
    assert [u.stamp_ns for u in a[0]] == [u.stamp_ns for u in b[0]]
    # bitwise: every bin is summed at once, whatever pieces it came in
    np.testing.assert_array_equal([u.n_mv_en12299 for u in a[0]], [u.n_mv_en12299 for u in b[0]])
    np.testing.assert_array_equal([c.cc for c in a[2]], [c.cc for c in b[2]])
    assert np.isfinite([u.n_mv_en12299 for u in a[0]]).sum() >= 20


def test_rate_is_measured_and_reported():
    t = jittered(int(432 * 40), 432.0, seed=4)
    est = PointEstimator('centre', mounting=LEVEL)
    feed(est, t, np.full(len(t), G), chunk=100)
    # 17 000 intervals uniform in 0.6-1.4 of nominal: the mean is within ~0.3 % (3 sigma)
    assert est.rate == pytest.approx(432.0, rel=0.003)
    assert est.record_summary()['sample_rate'] == est.rate


def test_rate_change_starts_a_new_design_once():
    # 60 s at 500 Hz, then 60 s at 250 Hz: one rate_change, both rates used, valid blocks
    # on both sides of the change
    first = stamps(500 * 60)
    second = first[-1] + 4_000_000 + stamps(250 * 60, start=0, fs=250.0)
    t = np.concatenate([first, second])
    x = np.array([0.0, 0.0, G]) + np.random.default_rng(5).normal(size=(len(t), 3)) * 0.1
    est = PointEstimator('rear', mounting=LEVEL)
    updates, incidents, _ = feed(est, t, x, chunk=250)
    assert [i.kind for i in incidents] == ['rate_change']
    assert '250 Hz measured' in incidents[0].detail
    assert est.rates == [500.0, 250.0]
    change = incidents[0].stamp_ns
    valid = [u.stamp_ns for u in updates if not math.isnan(u.block_rms)]
    assert any(s < change for s in valid) and sum(s > change + 15 * NS for s in valid) >= 5


def test_rate_below_the_comfort_band_is_refused():
    t = stamps(50 * 30, fs=50.0)
    est = PointEstimator('centre', mounting=LEVEL)
    with pytest.raises(RateError, match='50 Hz'):
        feed(est, t, np.full(len(t), G))
    with pytest.raises(RateError, match='50 Hz'):
        PointEstimator('centre', 50.0)


def test_rate_near_the_limit_is_warned():
    est = PointEstimator('centre', 62.0, mounting=LEVEL)
    assert len(est.notes) == 1 and 'deviates up to 4.1 %' in est.notes[0]
    assert not PointEstimator('centre', 200.0, mounting=LEVEL).notes


def noisy(seconds=120, seed=0):
    t = stamps(int(FS * seconds))
    return t, G + np.random.default_rng(seed).normal(size=len(t)) * 0.1


def estimator(point='centre'):
    return PointEstimator(point, FS, mounting=LEVEL)


def test_gap_is_reported_once_and_excluded():
    t, x = noisy()
    keep = (t < T0 + 60 * 10 ** 9) | (t >= T0 + 61 * 10 ** 9)      # 1 s missing at 60 s
    updates, incidents, _ = feed(estimator('rear'), t[keep], x[keep])
    assert [i.kind for i in incidents] == ['gap']
    assert incidents[0].point == 'rear'
    assert incidents[0].stamp_ns == T0 + 60 * 10 ** 9 - 2_000_000
    assert 'rear: gap at t = ' in str(incidents[0])
    # blocks 55-60, 60-65 (gap, filter restart, settling) are excluded
    excluded = [u.stamp_ns for u in updates if math.isnan(u.block_rms)]
    assert T0 // 10 ** 9 + 60 in {e // 10 ** 9 for e in excluded}
    clean, _, _ = feed(estimator('rear'), t, x)
    assert updates[-1].valid_blocks < clean[-1].valid_blocks


def test_non_finite_samples():
    t, x = noisy()
    x[30000:30010] = np.nan
    x[30020] = np.inf
    updates, incidents, _ = feed(estimator(), t, x, chunk=50)
    # two runs of bad samples, two incidents; the holes they leave are not also 'gap's
    assert [i.kind for i in incidents] == ['non_finite', 'non_finite']
    assert [i.stamp_ns for i in incidents] == [t[30000], t[30020]]
    assert '10 NaN/inf' in incidents[0].detail
    assert all(math.isfinite(u.n_mv_en12299) for u in updates[2:])


@pytest.mark.parametrize('kind', ['duplicate', 'out_of_order'])
def test_bad_stamps_dropped(kind):
    t, x = noisy()
    if kind == 'duplicate':
        t = np.insert(t, 20000, t[19999])
    else:
        t = np.insert(t, 20000, t[19000])
    x = np.insert(x, 20000, G)
    updates, incidents, _ = feed(estimator('front'), t, x)
    assert [i.kind for i in incidents] == [kind]
    assert updates[-1].valid_blocks == len([u for u in updates if not math.isnan(u.block_rms)])


def test_wrong_given_sample_rate():
    t = stamps(int(400 * 60), fs=400.0)                   # 400 Hz data, 500 Hz given
    x = G + np.random.default_rng(1).normal(size=len(t)) * 0.1
    updates, incidents, _ = feed(estimator(), t, x)
    assert [i.kind for i in incidents] == ['rate_mismatch']
    assert '400.0 Hz measured' in incidents[0].detail
    assert all(math.isnan(u.block_rms) for u in updates)


def test_wrong_rate_is_fine_when_measured():
    # the same 400 Hz data with the rate left to the stamps: no incident, valid blocks
    t = stamps(int(400 * 60), fs=400.0)
    x = G + np.random.default_rng(1).normal(size=len(t)) * 0.1
    est = PointEstimator('centre', mounting=LEVEL)
    updates, incidents, _ = feed(est, t, x)
    assert not incidents and est.rate == 400.0
    assert updates[-1].valid_blocks >= 8


def test_one_point_problems_leave_others_alone():
    monitor = ComfortMonitor(['centre', 'front', 'rear'], FS,
                             mountings={p: LEVEL for p in ('centre', 'front', 'rear')})
    t, x = noisy()
    bad = x.copy()
    bad[10000:12000] = np.nan
    results = {}
    for point, data in (('centre', x), ('front', bad), ('rear', x)):
        results[point] = monitor.step(point, t, data)
    assert results['front'].incidents and not results['centre'].incidents
    assert not results['rear'].incidents
    assert results['centre'].updates[-1].n_mv_en12299 == \
        results['rear'].updates[-1].n_mv_en12299


@pytest.mark.parametrize('chunk', [1, 500, 100000])
def test_incidents_do_not_depend_on_chunking(chunk):
    # two gaps and two NaN runs in one record are four incidents whatever the chunk size
    t, x = noisy(60)
    x[5000:5010] = np.nan
    x[20000:20010] = np.nan
    first = (t >= T0 + 30 * NS) & (t < T0 + 31 * NS)
    second = (t >= T0 + 45 * NS) & (t < T0 + 46 * NS)
    keep = ~(first | second)
    _, incidents, _ = feed(estimator(), t[keep], x[keep], chunk=chunk)
    assert sorted(i.kind for i in incidents) == ['gap', 'gap', 'non_finite', 'non_finite']


def test_low_rate_is_a_rate_mismatch_not_gaps():
    # 200 Hz against 500 Hz given: every step is 2.5 periods, which is a wrong rate
    t = stamps(200 * 60, fs=200.0)
    x = G + np.random.default_rng(2).normal(size=len(t)) * 0.1
    updates, incidents, _ = feed(estimator(), t, x, chunk=50)
    assert [i.kind for i in incidents] == ['rate_mismatch']
    assert '200.0 Hz from the stamps' in incidents[0].detail
    assert all(math.isnan(u.block_rms) for u in updates)


# --- streaming corner cases found in review: each once broke the estimator ----------------

def two_rates(first_s, first_fs, second_s, second_fs, seed=6):
    a = stamps(int(first_s * first_fs), fs=first_fs)
    b = a[-1] + stamps(int(second_s * second_fs), start=round(NS / second_fs), fs=second_fs)
    t = np.concatenate([a, b])
    x = np.array([0.0, 0.0, G]) + np.random.default_rng(seed).normal(size=(len(t), 3)) * 0.1
    return t, x


@pytest.mark.parametrize('chunk', [7, 100, 10 ** 6])
def test_rate_change_inside_a_block_is_one_change(chunk):
    # 100 Hz for 152.5 s then 200 Hz: the change falls mid-block (it once recursed forever)
    t, x = two_rates(152.5, 100.0, 100.0, 200.0)
    est = PointEstimator('p', mounting=LEVEL)
    updates, incidents, _ = feed(est, t, x, chunk=chunk)
    assert [i.kind for i in incidents] == ['rate_change'] and est.rates == [100.0, 200.0]
    assert sum(math.isfinite(u.block_rms) for u in updates) >= 40


@pytest.mark.parametrize('chunk', [333, 10 ** 6])
def test_a_rate_change_found_at_the_end_loses_no_sample(chunk):
    # 100 Hz for 50 s then 200 Hz for 8 s, auto mounting: everything waits for the 120-s
    # window; at the end the release finds the change and the 200 Hz part is run too
    t, x = two_rates(50.0, 100.0, 8.0, 200.0)
    est = PointEstimator('p')
    _, _, cc = feed(est, t, x, chunk=chunk)
    assert est.rates[-1] == 200.0
    assert cc[-1].stamp_ns >= (t[-1] // NS) * NS       # Cc up to the last whole second


@pytest.mark.parametrize('chunk', [1, 1000, 10 ** 6])
def test_a_stray_sample_before_a_silence_is_dropped_not_fatal(chunk):
    # one sample, 130 s of nothing, then 100 s at 100 Hz: the stray sample cannot give a
    # rate; it is dropped with a gap incident and the record is evaluated (mounting window
    # 20 s to keep the test short)
    t = np.concatenate([[T0], stamps(10000, start=T0 + 130 * NS, fs=100.0)])
    x = np.array([0.0, 0.0, G]) + np.random.default_rng(8).normal(size=(len(t), 3)) * 0.1
    est = PointEstimator('p', mounting_window=20.0)
    updates, incidents, _ = feed(est, t, x, chunk=chunk)
    assert est.rate == 100.0 and [i.kind for i in incidents] == ['gap']
    assert sum(math.isfinite(u.block_rms) for u in updates) >= 18


def test_one_sample_chunks_give_the_same_bits_with_a_mounting():
    # a rotation as a BLAS product would use another kernel for 1-row chunks
    rng = np.random.default_rng(9)
    t = stamps(100 * 40, fs=100.0)
    x = np.array([0.5, -0.8, G]) + rng.normal(size=(len(t), 3)) * 0.2
    a = feed(PointEstimator('c', 100.0, mounting_window=20.0), t, x, chunk=1)
    b = feed(PointEstimator('c', 100.0, mounting_window=20.0), t, x, chunk=len(t))
    assert b[0][-1].valid_blocks >= 5
    np.testing.assert_array_equal([u.n_mv_en12299 for u in a[0]], [u.n_mv_en12299 for u in b[0]])
    np.testing.assert_array_equal([c.cc for c in a[2]], [c.cc for c in b[2]])


@pytest.mark.parametrize('chunk', [100, 1000, 20000])
def test_holes_of_dropped_samples_waiting_for_a_measurement_are_not_gaps(chunk):
    t, x = noisy(60)
    x[15000:15005] = np.nan                   # at 30 s, inside the 120-s mounting window
    _, incidents, _ = feed(PointEstimator('c', FS), t, x, chunk=chunk)
    assert [i.kind for i in incidents] == ['non_finite']


@pytest.mark.parametrize('chunk', [4, 1000, 75000])
def test_a_slowing_stream_is_one_rate_change_whatever_the_chunking(chunk):
    # 400 Hz, then 150 Hz (every step 2.7 periods of 400 Hz): a new rate, not a gap
    t, x = two_rates(60.0, 400.0, 40.0, 150.0)
    est = PointEstimator('p', mounting=LEVEL)
    updates, incidents, _ = feed(est, t, x, chunk=chunk)
    assert [i.kind for i in incidents] == ['rate_change'] and est.rates == [400.0, 150.0]
    # 11 valid blocks before (the first settles), 6 of the 8 after (the block of the change
    # and the 3-s settling go): the same count for every chunking
    assert sum(math.isfinite(u.block_rms) for u in updates) == 11 + 6


# -- clocks: time jumps, far-future stamps, runs across chunks -------------------------------

def _summary(updates, incidents):
    return [(i.kind, i.stamp_ns, i.detail) for i in incidents], \
        [(u.stamp_ns, u.n_mv_en12299) for u in updates]


@pytest.mark.parametrize('auto', [False, True])
def test_a_bag_replayed_again_is_one_time_jump_and_evaluation_carries_on(auto):
    # 60 s, then the same 60 s again (a bag played twice into a running node)
    t, x = noisy(60)
    t2, x2 = np.concatenate([t, t]), np.concatenate([x, x])
    results = []
    for chunk in (1, 500, 100000):      # every chunking: the same incidents and updates
        est = PointEstimator('centre', None if auto else FS, mounting=LEVEL)
        updates, incidents, _ = feed(est, t2, x2, chunk=chunk, near=(len(t),))
        results.append(_summary(updates, incidents))
    assert results[0] == results[1] == results[2]
    incidents, updates = results[0]
    assert [k for k, _, _ in incidents] == ['time_jump']
    assert incidents[0][1] == t[20]             # confirmed by 20 samples: they are dropped
    assert '20 sample(s) before the new timeline' in incidents[0][2]
    # the second pass is evaluated: 12 blocks, the first and last pass's settling aside
    second = [u for u in updates[len(updates) // 2:] if math.isfinite(u[1])]
    assert len([u for u in updates if u[0] < t[-1]]) >= 20 and second


def test_one_stamp_far_in_the_future_does_not_silence_the_point():
    t, x = noisy(60)
    k = len(t) // 2
    t = np.insert(t, k, t[k] + 10 ** 6 * NS)    # one sample 11.6 days ahead
    x = np.insert(x, k, G)
    results = [_summary(*feed(estimator(), t, x, chunk=c, near=(k,))[:2])
               for c in (1, 7, 100000)]
    assert results[0] == results[1] == results[2]
    incidents, updates = results[0]
    assert [k for k, _, _ in incidents] == ['time_jump']    # no gap, no out_of_order
    assert updates[-1][0] == (t[-1] // (5 * NS) + 1) * 5 * NS   # still publishing at the end
    assert all(u[0] < T0 + 61 * NS for u in updates)        # nothing stamped in the future


def test_a_run_of_bad_stamps_across_chunks_is_counted_whole():
    # 37 duplicates of one stamp (not a timeline: no jump) and 25 NaNs, cut by any chunking
    t, x = noisy(30)
    t = np.concatenate([t[:5000], np.full(37, t[4999]), t[5000:]])
    x = np.concatenate([x[:5000], np.full(37, G), x[5000:]])
    x[8000:8025] = np.nan
    for chunk in (1, 10, 16, 500, 100000):
        _, incidents, _ = feed(estimator(), t, x, chunk=chunk, near=(5000, 8000))
        assert [(i.kind, i.detail.split(' ')[0]) for i in incidents] == \
            [('duplicate', '37'), ('non_finite', '25')], chunk


def _update(point, stamp):
    from ride_comfort_ros.comfort.estimator import ComfortUpdate
    nan = float('nan')
    return ComfortUpdate(point, stamp, nan, nan, nan, True, 0)


def test_a_point_ahead_then_stopped_does_not_hold_the_others_back():
    from ride_comfort_ros.comfort.estimator import BlockCollator
    c = BlockCollator(['centre', 'front', 'rear'], 5.0)
    b = 1000 * NS
    released = c.add([_update('front', b + 3600 * NS), _update('front', b + 3605 * NS)])
    assert [s for s, _ in released] == [b + 3600 * NS, b + 3605 * NS]  # others never seen
    # front (an hour ahead) now stops; centre and rear go on: every block is published
    for k in range(4):
        out = c.add([_update('centre', b + 5 * k * NS), _update('rear', b + 5 * k * NS)])
        assert [s for s, _ in out] == [b + 5 * k * NS]
        # front's hour-ahead value is not carried under the others' stamps (issue 19)
        assert [u.point for u in out[0][1]] == ['centre', 'rear']


def test_a_point_a_little_behind_is_waited_for_and_a_silent_one_is_not():
    from ride_comfort_ros.comfort.estimator import BlockCollator
    c = BlockCollator(['centre', 'front', 'rear'], 5.0)
    b = 1000 * NS
    assert c.add([_update(p, b) for p in ('centre', 'front', 'rear')])[0][0] == b
    assert c.add([_update('centre', b + 5 * NS), _update('front', b + 5 * NS)]) == []
    out = c.add([_update('rear', b + 5 * NS)])              # rear lagged: the block waited
    assert [(s, len(u)) for s, u in out] == [(b + 5 * NS, 3)]
    # rear goes silent: one block later it is more than a block behind and not waited for
    assert c.add([_update('centre', b + 10 * NS), _update('front', b + 10 * NS)]) == []
    out = c.add([_update('centre', b + 15 * NS), _update('front', b + 15 * NS)])
    assert [s for s, _ in out] == [b + 10 * NS, b + 15 * NS]


def test_a_nan_sample_stamped_far_ahead_is_only_a_nan_whatever_the_chunking():
    # its stamp is not data: it must not make the samples after it late (it used to, for
    # the rest of its own chunk only, so the answer depended on the chunk size)
    t, x = noisy(30)
    t, x = t.copy(), x.copy()
    t[7000], x[7000] = t[7000] + 10 ** 6 * NS, np.nan
    for chunk in (1, 500, 100000):
        _, incidents, _ = feed(estimator(), t, x, chunk=chunk, near=(7000,))
        assert [(i.kind, i.detail) for i in incidents] == \
            [('non_finite', '1 NaN/inf sample(s) dropped')], chunk

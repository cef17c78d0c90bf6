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

"""The rolling comfort estimator: EN 12299 blocks, eq. (47), warm-up, data problems."""

import math

import numpy as np
import pytest
from ride_comfort_ros.estimator import ComfortMonitor, n_mv_en12299, PointEstimator
from ride_comfort_ros.weighting import weighting_magnitude

FS = 500.0
G = 9.80665
T0 = 1_700_000_000 * 10 ** 9          # an epoch-like start stamp, ns
NS = 10 ** 9


def stamps(n, start=T0, fs=FS):
    return start + np.round(np.arange(n) * 1e9 / fs).astype(np.int64)


def feed(estimator, t, x, chunk=10):
    updates, incidents = [], []
    for i in range(0, len(t), chunk):
        u, n = estimator.step(t[i:i + chunk], x[i:i + chunk])
        updates += u
        incidents += n
    return updates, incidents


@pytest.mark.parametrize('frequency', [0.8, 2.0, 4.0, 6.3, 10.0, 20.0])
@pytest.mark.parametrize('weighting', ['en12299', 'iso2631'])
def test_sinusoid_gives_6_a_over_root2_w(frequency, weighting):
    # every 5-s block of a sinusoid has rms a/sqrt(2) |W_ab(f)|, so the 95th percentile
    # too: N_MV = 6 a/sqrt(2) |W_ab(f)|; eq. (47) gives 1.645 times that. 1 % covers the
    # digital filter (<= 0.33 %) and a block holding a non-integer number of periods.
    a = 0.3
    t = stamps(int(FS * 400))
    x = G + a * np.sin(2 * np.pi * frequency * (t - T0) / 1e9)
    updates, incidents = feed(PointEstimator('centre', FS, weighting), t, x, chunk=500)
    expected = 6 * a / math.sqrt(2) * weighting_magnitude(np.array([frequency]), weighting)[0]
    last = updates[-1]
    assert not incidents and not last.warming_up
    assert last.n_mv_en12299 == pytest.approx(expected, rel=0.01)
    assert last.n_mv_gaussian == pytest.approx(1.6448536 * expected, rel=0.01)


def test_blocks_warm_up_and_cadence():
    t = stamps(int(FS * 320))
    x = G + 0.2 * np.sin(2 * np.pi * 5 * (t - T0) / 1e9)
    updates, _ = feed(PointEstimator('front', FS), t, x, chunk=500)
    ends = np.array([u.stamp_ns for u in updates])
    assert np.all(np.diff(ends) == 5 * 10 ** 9) and np.all(ends % (5 * 10 ** 9) == 0)
    # the first block is excluded (filter settling), then one valid block per 5 s
    assert math.isnan(updates[0].block_rms)
    valid = [u.valid_blocks for u in updates]
    assert valid[1:] == sorted(valid[1:]) and max(valid) == 60
    assert all(u.warming_up for u in updates if u.valid_blocks < 60)
    assert not updates[-1].warming_up


def test_en12299_percentile_of_blocks():
    assert n_mv_en12299(np.arange(1, 101) / 100) == pytest.approx(6 * 0.9505, rel=1e-12)


def test_chunking_does_not_change_results():
    rng = np.random.default_rng(0)
    t = stamps(int(FS * 120))
    x = G + rng.normal(size=len(t))
    a, _ = feed(PointEstimator('centre', FS), t, x, chunk=7)
    b, _ = feed(PointEstimator('centre', FS), t, x, chunk=5000)
    assert [u.stamp_ns for u in a] == [u.stamp_ns for u in b]
    np.testing.assert_allclose([u.n_mv_en12299 for u in a], [u.n_mv_en12299 for u in b],
                               rtol=1e-12)


def noisy(seconds=120, seed=0):
    t = stamps(int(FS * seconds))
    return t, G + np.random.default_rng(seed).normal(size=len(t)) * 0.1


def test_gap_is_reported_once_and_excluded():
    t, x = noisy()
    keep = (t < T0 + 60 * 10 ** 9) | (t >= T0 + 61 * 10 ** 9)      # 1 s missing at 60 s
    updates, incidents = feed(PointEstimator('rear', FS), t[keep], x[keep])
    assert [i.kind for i in incidents] == ['gap']
    assert incidents[0].point == 'rear'
    assert incidents[0].stamp_ns == T0 + 60 * 10 ** 9 - 2_000_000
    assert 'rear: gap at t = ' in str(incidents[0])
    # blocks 55-60, 60-65 (gap, filter restart, settling) are excluded
    excluded = [u.stamp_ns for u in updates if math.isnan(u.block_rms)]
    assert T0 // 10 ** 9 + 60 in {e // 10 ** 9 for e in excluded}
    clean, _ = feed(PointEstimator('rear', FS), t, x)
    assert updates[-1].valid_blocks < clean[-1].valid_blocks


def test_non_finite_samples():
    t, x = noisy()
    x[30000:30010] = np.nan
    x[30020] = np.inf
    updates, incidents = feed(PointEstimator('centre', FS), t, x, chunk=50)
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
    updates, incidents = feed(PointEstimator('front', FS), t, x)
    assert [i.kind for i in incidents] == [kind]
    assert updates[-1].valid_blocks == len([u for u in updates if not math.isnan(u.block_rms)])


def test_wrong_sample_rate():
    t = stamps(int(400 * 60), fs=400.0)                   # 400 Hz data, 500 Hz configured
    x = G + np.random.default_rng(1).normal(size=len(t)) * 0.1
    updates, incidents = feed(PointEstimator('centre', FS), t, x)
    assert [i.kind for i in incidents] == ['rate_mismatch']
    assert '400.0 Hz measured' in incidents[0].detail
    assert all(math.isnan(u.block_rms) for u in updates)


def test_one_point_problems_leave_others_alone():
    monitor = ComfortMonitor(['centre', 'front', 'rear'], FS)
    t, x = noisy()
    bad = x.copy()
    bad[10000:12000] = np.nan
    results = {}
    for point, data in (('centre', x), ('front', bad), ('rear', x)):
        results[point] = monitor.step(point, t, data)
    assert results['front'][1] and not results['centre'][1] and not results['rear'][1]
    assert results['centre'][0][-1].n_mv_en12299 == results['rear'][0][-1].n_mv_en12299


@pytest.mark.parametrize('chunk', [1, 500, 100000])
def test_incidents_do_not_depend_on_chunking(chunk):
    # two gaps and two NaN runs in one record are four incidents whatever the chunk size
    t, x = noisy(60)
    x[5000:5010] = np.nan
    x[20000:20010] = np.nan
    first = (t >= T0 + 30 * NS) & (t < T0 + 31 * NS)
    second = (t >= T0 + 45 * NS) & (t < T0 + 46 * NS)
    keep = ~(first | second)
    _, incidents = feed(PointEstimator('centre', FS), t[keep], x[keep], chunk=chunk)
    assert sorted(i.kind for i in incidents) == ['gap', 'gap', 'non_finite', 'non_finite']


def test_low_rate_is_a_rate_mismatch_not_gaps():
    # 200 Hz against 500 Hz configured: every step is 2.5 periods, which is a wrong rate
    t = stamps(200 * 60, fs=200.0)
    x = G + np.random.default_rng(2).normal(size=len(t)) * 0.1
    updates, incidents = feed(PointEstimator('centre', FS), t, x, chunk=50)
    assert [i.kind for i in incidents] == ['rate_mismatch']
    assert '200.0 Hz from the stamps' in incidents[0].detail
    assert all(math.isnan(u.block_rms) for u in updates)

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


"""The run's series as columns give back exactly the objects put in, in the same orders."""

import math

import numpy as np
from ride_comfort_ros.comfort.estimator import ComfortUpdate, ContinuousComfort
from ride_comfort_ros.comfort.series import ContinuousSeries, UpdateSeries


def _updates(rng, n):
    points = ['rear', 'centre', 'front']
    out = []
    for i in range(n):
        nan = rng.random() < 0.2
        out.append(ComfortUpdate(
            point=points[rng.integers(3)], stamp_ns=int(rng.integers(0, 20)) * 5 * 10 ** 9,
            block_rms=math.nan if nan else float(rng.random()),
            n_mv_en12299=math.nan if nan else float(rng.random() * 4),
            n_mv_gaussian=float(rng.random() * 4), warming_up=bool(rng.random() < 0.5),
            valid_blocks=int(rng.integers(0, 61)),
            n_mv_vertical_en12299=float(rng.random() * 4),
            a_p95=tuple(float(x) for x in rng.random(3))))
    return out


def _same(a, b):
    # NaN != NaN: compare the reprs, which are exact for floats
    return repr(a) == repr(b)


def test_updates_round_trip_and_sort_like_sorted():
    rng = np.random.default_rng(3)
    given = _updates(rng, 500)
    series = UpdateSeries()
    for i in range(0, 500, 37):           # chunked as a run adds them
        series.extend(given[i:i + 37])
    assert len(series) == 500 and _same(list(series), given)
    assert _same(series[-1], given[-1]) and _same(series[7], given[7])
    assert _same(list(series.in_stamp_order()),
                 sorted(given, key=lambda u: (u.stamp_ns, u.point)))
    front = [u.n_mv_gaussian for u in given if u.point == 'front']
    assert series.column('n_mv_gaussian', 'front').tolist() == front
    assert len(series.column('stamp_ns', 'nowhere')) == 0


def test_continuous_round_trip_and_lookup_like_a_dict():
    rng = np.random.default_rng(4)
    given = [ContinuousComfort(point=['centre', 'rear'][rng.integers(2)],
                               stamp_ns=int(rng.integers(0, 50)) * 10 ** 9,
                               cc=tuple(float(x) for x in rng.random(3))) for _ in range(300)]
    series = ContinuousSeries()
    series.extend(given)
    assert _same(list(series), given)
    assert _same(list(series.in_stamp_order()),
                 sorted(given, key=lambda c: (c.stamp_ns, c.point)))
    as_dict = {(c.point, c.stamp_ns): c.cc for c in given}     # the last of equal keys wins
    stamps = np.arange(-1, 52) * 10 ** 9
    for point in ('centre', 'rear', 'front'):
        got = series.at(point, stamps)
        for stamp, row in zip(stamps, got):
            want = as_dict.get((point, int(stamp)), (math.nan,) * 3)
            assert _same(tuple(map(float, row)), tuple(want))

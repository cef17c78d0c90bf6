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

"""The measuring window: what it waits for, what it hands over, sparse windows, rate changes."""

import numpy as np
from ride_comfort_ros.comfort.rate_window import rate_change, RateWindow

NS = 1_000_000_000


def samples(start_s, seconds, fs=100.0):
    n = int(round(seconds * fs))
    stamps = np.round((start_s + np.arange(n) / fs) * NS).astype(np.int64)
    return stamps, np.full((n, 3), 9.81)


def test_the_window_waits_for_the_longest_measurement_still_to_make():
    # 10 s for a rate, 120 s for a mounting; the units with a given mounting take the rate's
    w = RateWindow(10.0, 120.0, auto_rate=True)
    assert w.need(None, False, False) == 120 * NS
    assert w.need(None, True, False) == 10 * NS
    assert w.need(None, True, True) == 10 * NS
    assert w.need(100.0, True, False) == 10 * NS
    assert w.need(100.0, True, True) == 0
    w.remeasure = True                          # a measured rate changed: measure again
    assert w.need(100.0, True, True) == 10 * NS
    given = RateWindow(10.0, 120.0, auto_rate=False)
    given.remeasure = True                      # a given rate is never measured
    assert given.need(100.0, True, True) == 0 and not given.wants_rate(100.0)


def test_held_samples_are_handed_over_whole_and_once():
    w = RateWindow(10.0, 120.0, auto_rate=True)
    first, second = samples(0.0, 6.0), samples(6.0, 6.0)
    w.add(*first)
    w.add(*second)
    assert w.span() == int(11.99 * NS) and w.measuring
    t, f = w.take()
    assert np.array_equal(t, np.concatenate([first[0], second[0]])) and f.shape == (1200, 3)
    assert not w.measuring and w.span() == 0 and w.take() is None


def test_a_sparse_window_loses_what_comes_before_its_longest_silence():
    # a stray sample at 0 s, 14 s of silence, then 100 Hz: the stray one is dropped
    w, incidents = RateWindow(10.0, 120.0, auto_rate=True), []
    later = samples(14.0, 3.0)
    t = np.concatenate([[0], later[0]])
    f = np.concatenate([[[9.81] * 3], later[1]])
    assert w.cut_sparse('p', t, f, False, incidents)
    assert [(i.kind, i.stamp_ns, i.detail) for i in incidents] == [
        ('gap', 0, '1 sample(s) before 14.000 s without data dropped: too few to measure a '
         'sample rate')]
    assert np.array_equal(w.take()[0], later[0])


def test_a_single_sample_waits_and_the_end_of_data_drops_all():
    w, incidents = RateWindow(10.0, 120.0, auto_rate=True), []
    assert not w.cut_sparse('p', np.array([5]), np.zeros((1, 3)), False, incidents)
    assert w.held is not None and w.span() == 0
    w.take()
    t, f = samples(0.0, 1.0)
    assert not w.cut_sparse('p', t, f, True, incidents)
    assert incidents == [] and not w.measuring


def test_a_rate_change_is_more_than_five_percent():
    assert rate_change('p', 7, 104.9, 100.0) is None
    assert rate_change('p', 7, 200.0, None) is None          # the first rate is no change
    change = rate_change('p', 7, 94.0, 100.0)
    assert (change.kind, change.stamp_ns, change.detail) == (
        'rate_change', 7, '94 Hz measured from the stamps, was 100 Hz; weightings designed anew')


def test_the_warm_up_says_what_is_waited_for_and_how_far():
    w = RateWindow(10.0, 120.0, auto_rate=True)
    assert w.waiting_for(None, False, False) == ''         # nothing held yet
    w.add(*samples(0.0, 30.0))
    assert w.waiting_for(None, False, False) == (
        'measuring the sample rate and mounting: 30 of 120 s of data')
    assert w.waiting_for(None, True, False) == (
        'measuring the sample rate and units: 30 of 10 s of data')
    assert w.waiting_for(None, True, True) == 'measuring the sample rate: 30 of 10 s of data'
    assert w.waiting_for(100.0, True, False) == 'measuring the units: 30 of 10 s of data'
    w.remeasure = True                          # a measured rate changed
    assert w.waiting_for(100.0, True, True) == 'measuring the sample rate: 30 of 10 s of data'

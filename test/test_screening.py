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

"""Screening, the first stage of intake: dropped samples, their incidents, their exclusions."""

import numpy as np
from ride_comfort_ros.comfort.jumps import JUMP_SAMPLES, JumpDetector
from ride_comfort_ros.comfort.screening import Screening

MS = 1_000_000


def screen(screening, stamps_ms, values, passed=None):
    """Screen one chunk (stamps in ms); return (mask, incidents, excluded stamps in ms)."""
    stamps = np.asarray(stamps_ms, np.int64) * MS
    finite = np.isfinite(np.asarray(values, float))
    running = screening.newest_before(stamps, finite)
    late = finite & (stamps <= running)
    incidents = []
    good, excluded = screening.screen(stamps, finite, running, late, passed, incidents)
    return good, incidents, [list(e // MS) for e in excluded]


def test_a_run_of_nan_is_one_incident_across_chunks():
    # two NaN at the end of one chunk, three at the start of the next: one run of five,
    # reported when the first finite sample ends it, at the first NaN's stamp
    s = Screening('p')
    nan = float('nan')
    _, first, _ = screen(s, [0, 10, 20, 30], [1.0, 1.0, nan, nan])
    good, second, excluded = screen(s, [40, 50, 60, 70], [nan, nan, nan, 1.0])
    assert first == []
    assert [(i.kind, i.stamp_ns, i.detail) for i in second] == [
        ('non_finite', 20 * MS, '5 NaN/inf sample(s) dropped')]
    assert good.tolist() == [False, False, False, True]
    assert excluded[0] == [40, 50, 60]


def test_duplicate_and_out_of_order_and_what_they_exclude():
    s = Screening('p')
    good, incidents, excluded = screen(s, [0, 10, 20, 20, 30, 25, 40], [1.0] * 7)
    assert good.tolist() == [True, True, True, False, True, False, True]
    assert [(i.kind, i.stamp_ns) for i in incidents] == [('duplicate', 20 * MS),
                                                         ('out_of_order', 25 * MS)]
    # a late sample belongs after the newest stamp: that block is the one left short
    assert excluded[1] == [20, 30]
    assert s.screened == 40 * MS


def test_holes_of_dropped_nan_are_explained_and_others_not():
    s = Screening('p')
    screen(s, [0, 10, 20, 30], [1.0, float('nan'), 1.0, 1.0])
    previous, stamps = np.array([0, 20]) * MS, np.array([20, 30]) * MS
    assert s.explained(previous, stamps).tolist() == [True, False]
    # once the chain has passed them, they explain nothing any more
    screen(s, [40], [1.0], passed=35 * MS)
    assert not s.explained(previous, stamps).any()


def test_an_open_run_is_reported_at_the_end():
    s = Screening('p')
    screen(s, [0, 10, 10, 10], [1.0] * 4)
    assert [(i.kind, i.detail) for i in s.finish()] == [
        ('duplicate', '2 sample(s) not after the previous stamp (0.010000 s) dropped')]
    assert s.finish() == []


def jumps_in(stamps_ms, chunk):
    """Run the detector over chunks; return the absolute indices where timelines start."""
    stamps = np.asarray(stamps_ms, np.int64) * MS
    detector, newest, found = JumpDetector(), np.iinfo(np.int64).min, []
    lo = 0
    while lo < len(stamps):
        part = stamps[lo:lo + chunk]
        running = np.maximum.accumulate(np.r_[newest, part])[:-1]
        late = part <= running
        k = detector.find(part, np.ones(len(part), bool), late)
        if k is None:
            newest = max(newest, int(part.max()))
            lo += len(part)
        else:
            found.append(lo + k)
            newest = np.iinfo(np.int64).min
            lo += k
    return found


def test_twenty_late_samples_in_a_row_start_a_new_timeline_however_chunked():
    # 100 samples at 10 ms, then the clock goes back 500 ms: the 20th late sample (index
    # 119) confirms the jump and the new timeline starts after it, at 120
    stamps = [10 * k for k in range(100)] + [490 + 10 * k for k in range(60)]
    assert JUMP_SAMPLES == 20
    assert jumps_in(stamps, 1000) == jumps_in(stamps, 7) == jumps_in(stamps, 1) == [120]


def test_stray_late_samples_between_on_time_ones_are_no_jump():
    # every other sample late by 500 ms: each run of late ones is one long
    stamps = [v for k in range(100) for v in (1000 + 10 * k, 500 + 10 * k)]
    assert jumps_in(stamps, 1000) == []


def test_late_samples_far_apart_are_no_jump():
    # 30 late samples, but 2 s apart (more than JUMP_STEP): not a sampled signal
    stamps = [100_000] + [2000 * k for k in range(30)]
    assert jumps_in(stamps, 1000) == []

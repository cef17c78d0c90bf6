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

"""Continuity of samples at a known rate: gaps, slowness, raw block counts."""

import numpy as np
from ride_comfort_ros.comfort.continuity import Continuity, SLOW_STEPS

MS = 1_000_000
NS = 1_000 * MS
FS = 100.0                       # Hz: a 10-ms period, gaps above 22 ms (2 periods + 10 %)
PERIOD = NS / FS
BLOCK = 5 * NS


def stamps_ms(*values):
    return np.asarray(values, np.int64) * MS


def check(c, stamps, incidents, unexplained=None):
    """Run one chunk's steps through the gap checks; return the steps."""
    s = c.steps(stamps, PERIOD)
    k = c.slowness(s, incidents)
    assert k is None, 'not slow'
    c.report_gaps(s, s.gap if unexplained is None else unexplained, incidents)
    c.last_stamp = int(stamps[-1])
    return s


def test_a_gap_is_a_step_over_two_periods_with_jitter_allowance():
    c = Continuity('p', BLOCK, 5.0, FS)
    s = c.steps(stamps_ms(0, 10, 32, 55, 65), PERIOD)
    # 22 ms is the threshold: 22 is not a gap, 23 is
    assert s.step.tolist() == [0, 10 * MS, 22 * MS, 23 * MS, 10 * MS]
    assert s.gap.tolist() == [False, False, False, True, False]
    assert s.previous.tolist() == stamps_ms(0, 0, 10, 32, 55).tolist()


def test_a_gap_is_reported_once_its_run_ends_in_the_next_chunk():
    c, incidents = Continuity('p', BLOCK, 5.0, FS), []
    check(c, stamps_ms(0, 10, 20, 100), incidents)       # 80 ms without samples
    assert incidents == [] and c.gap_run == 1            # it could still be slowness
    check(c, stamps_ms(110, 120), incidents)
    assert [(i.kind, i.stamp_ns, i.detail) for i in incidents] == [
        ('gap', 20 * MS, 'no samples for 0.080 s (until t = 0.100000 s)')]


def test_a_hole_explained_elsewhere_is_no_gap_incident():
    c, incidents = Continuity('p', BLOCK, 5.0, FS), []
    s = check(c, stamps_ms(0, 10, 60, 70), incidents, unexplained=np.zeros(4, bool))
    assert s.gap.tolist() == [False, False, True, False] and incidents == []


def test_slow_steps_in_a_row_are_a_rate_not_gaps_and_carry_over_chunks():
    # 40-ms steps (25 Hz): SLOW_STEPS of them in a row, split over two chunks; the 5th
    # step (index 1 of the second chunk) is where the stream is slower
    assert SLOW_STEPS == 5
    c, incidents = Continuity('p', BLOCK, 5.0, None), []
    check(c, stamps_ms(0, 40, 80, 120), incidents)
    assert c.gap_run == 3 and c.pending_gap is not None
    s = c.steps(stamps_ms(160, 200, 240), PERIOD)
    assert s.run.tolist() == [4, 5, 6]
    assert c.slowness(s, incidents) == 1
    assert c.pending_gap is None and incidents == []     # the first step was no gap


def test_slowness_at_a_given_rate_is_one_rate_mismatch_per_run():
    # 40-ms steps from 0 ms on, in chunks of 5 samples: the 5th step in a row is the
    # one from 160 to 200 ms; then normal steps, then a second run (its 5th from 960 ms)
    c, incidents = Continuity('p', BLOCK, 5.0, FS), []
    slow = [stamps_ms(*range(lo, lo + 200, 40)) for lo in range(0, 800, 200)]
    normal = stamps_ms(*range(770, 800, 10))
    again = stamps_ms(*range(840, 1100, 40))
    for stamps in [*slow, normal, again]:
        check(c, stamps, incidents)
    assert [(i.kind, i.stamp_ns, i.detail) for i in incidents] == [
        ('rate_mismatch', 160 * MS, '25.0 Hz from the stamps, 100 Hz given'),
        ('rate_mismatch', 960 * MS, '25.0 Hz from the stamps, 100 Hz given')]


def count(c, start_s, seconds, fs=FS):
    stamps = np.round((start_s + np.arange(int(round(seconds * fs))) / fs) * NS).astype(np.int64)
    for lo, hi in c.pieces(stamps, np.zeros(len(stamps), bool)):
        c.count_piece(stamps[lo:hi], PERIOD)
    return stamps


def test_pieces_cut_at_block_boundaries_and_gaps():
    c = Continuity('p', BLOCK, 5.0, FS)
    stamps = stamps_ms(4970, 4980, 4990, 5000, 5010, 5020, 5030, 5040)
    gap = np.zeros(len(stamps), bool)
    gap[6] = True
    assert c.pieces(stamps, gap) == [(0, 3), (3, 6), (6, 8)]


def test_a_full_block_with_the_nominal_count_is_kept():
    c, incidents = Continuity('p', BLOCK, 5.0, FS), []
    count(c, 0.0, 5.0)
    assert c.count == 500 and c.full and c.reaches_block_end(PERIOD)
    assert c.judge_block(FS, incidents) is None and incidents == []


def test_a_block_off_by_more_than_the_tolerance_is_a_mismatch_once_per_run():
    c, incidents = Continuity('p', BLOCK, 5.0, FS), []
    count(c, 0.0, 5.0, fs=97.5)       # 488 samples: 2.4 % short, beyond 2 %
    assert c.judge_block(FS, incidents) == 0
    count(c, 5.0, 5.0, fs=97.5)
    assert c.judge_block(FS, incidents) == BLOCK
    assert [(i.kind, i.stamp_ns, i.detail) for i in incidents] == [
        ('rate_mismatch', 0, '97.6 Hz measured over a block, 100 Hz given')]


def test_a_measured_rate_is_new_only_beyond_five_percent():
    c, incidents = Continuity('p', BLOCK, 5.0, None), []
    count(c, 0.0, 5.0, fs=97.5)       # 2.4 % short: jitter of a measured rate, kept
    assert c.judge_block(FS, incidents) is None
    count(c, 5.0, 5.0, fs=94.0)       # 6 % short: a new rate
    assert c.judge_block(FS, incidents) == BLOCK and incidents == []


def test_a_block_entered_mid_way_or_with_a_gap_is_not_judged():
    c, incidents = Continuity('p', BLOCK, 5.0, FS), []
    count(c, 2.5, 2.5)                # entered mid-way: 250 samples, not judged
    assert not c.full and c.judge_block(FS, incidents) is None
    count(c, 5.0, 4.0)                # 400 samples, but a gap in it
    c.gapped = True
    assert c.judge_block(FS, incidents) is None and incidents == []
    assert not c.reaches_block_end(PERIOD) and not c.gapped

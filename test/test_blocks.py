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

"""The 5-s blocks and the seconds of Cc: time bins, block rms and N_MV, Cc validity."""

import math

import numpy as np
import pytest
from ride_comfort_ros.comfort.bins import TimeBins
from ride_comfort_ros.comfort.blocks import BlockComfort
from ride_comfort_ros.comfort.continuous import ContinuousWindow

NS = 1_000_000_000
FS = 10.0                        # Hz: few samples, so counts can be stated exactly


def samples(start_s, seconds, value=1.0, fs=FS):
    """Return stamps from ``start_s`` at ``fs`` and constant squares ``value`` (n, 3)."""
    n = int(round(seconds * fs))
    stamps = np.round((start_s + np.arange(n) / fs) * NS).astype(np.int64)
    return stamps, np.full((n, 3), float(value)), np.zeros(n, bool)


def test_bins_are_aligned_to_multiples_of_their_width():
    # a stream starting at 0.35 s: its first bin is [0, 1 s), not [0.35, 1.35 s), so that
    # every point shares the boundaries; it holds the 7 samples 0.35 .. 0.95 s
    bins = TimeBins(NS)
    closed = bins.add(*samples(0.35, 2.5))
    assert [(b.index, b.count) for b in closed] == [(0, 7), (1, 10)]
    assert (bins.open.index, bins.open.count) == (2, 8)


def test_a_bin_excluded_before_it_opens_stays_excluded_and_only_it():
    bins = TimeBins(NS)
    bins.exclude(int(3.5 * NS))           # a data problem reported ahead of its samples
    closed = bins.add(*samples(0.0, 5.0))
    assert [b.excluded for b in closed] == [False, False, False, True]
    assert not bins.open.excluded


def test_sum_of_squares_is_the_same_bits_however_chunked():
    # squares spanning 16 orders of magnitude: a running sum per chunk rounds differently
    # from one sum over the bin, so only the latter is chunk-independent
    stamps, _, settling = samples(0.0, 0.9)
    squares = np.outer(10.0 ** np.arange(9) * np.r_[1, -1, 1, 1, -1, 1, 1, -1, 1] / 3, [1, 1, 1])
    squares[0] = 1e16
    whole, pieces = TimeBins(NS), TimeBins(NS)
    whole.add(stamps, squares, settling)
    for lo in range(0, 9, 2):
        pieces.add(stamps[lo:lo + 2], squares[lo:lo + 2], settling[lo:lo + 2])
    assert whole.open.sum_squares.tobytes() == pieces.open.sum_squares.tobytes()


def test_the_last_open_bin_counts_only_if_the_data_reach_its_end():
    # 0.9 s is the last sample of [0, 1 s) at 10 Hz: 0.1 s (one period) before its end,
    # within the 1.5 periods allowed; stopping at 0.8 s leaves 2 periods: dropped
    full, short = TimeBins(NS), TimeBins(NS)
    full.add(*samples(0.0, 1.0))
    short.add(*samples(0.0, 0.9))
    assert full.take_open(int(0.9 * NS), NS / FS).count == 10
    assert short.take_open(int(0.8 * NS), NS / FS) is None


def blocks_of(rms_z, evaluation_blocks=5, count=50):
    """Feed 5-s blocks with vertical rms ``rms_z`` (x, y at 0.5) at FS; return the updates."""
    comfort = BlockComfort('p', 5.0, evaluation_blocks)
    updates = []
    for k, a in enumerate(rms_z):
        # ``count`` samples spread over the 5 s, the nominal rate staying FS
        stamps, squares, settling = samples(5.0 * k, 5.0, 0.25, fs=count / 5.0)
        squares[:, 2] = a * a
        comfort.add(stamps, squares, settling, FS, updates)
    comfort.finish(int(stamps[-1]), FS, updates)
    return comfort, updates


def test_block_rms_and_n_mv_over_the_rolling_window():
    comfort, updates = blocks_of([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
    # rms of constant squares a^2 is a (to rounding: a sum of 50 equal terms and a sqrt)
    assert [u.block_rms for u in updates] == pytest.approx([1, 2, 3, 4, 5, 6, 7], rel=1e-14)
    last = updates[-1]
    # the window is the last 5 blocks, 3 .. 7; numpy's linear P95 at rank 0.95 * 4 = 3.8
    # lies between 6 and 7: 6.8, so 6 a_ZP95 = 40.8 (to rounding in the percentile)
    assert last.a_p95 == pytest.approx((0.5, 0.5, 6.8), rel=1e-12)
    assert last.n_mv_vertical_en12299 == pytest.approx(40.8, rel=1e-12)
    assert last.n_mv_en12299 == pytest.approx(6 * math.sqrt(0.5 + 6.8 ** 2), rel=1e-12)
    assert [u.valid_blocks for u in updates] == [1, 2, 3, 4, 5, 5, 5]
    assert [u.warming_up for u in updates] == [True] * 4 + [False] * 3
    assert len(comfort.history.rows) == 7


@pytest.mark.parametrize('count, valid', [(49, True), (51, True), (48, False), (52, False)])
def test_a_block_counts_only_with_its_samples_to_2_percent(count, valid):
    # 5 s at 10 Hz is 50 samples; 2 % of 50 is 1 sample: 49 and 51 pass, 48 and 52 do not
    _, updates = blocks_of([1.0], count=count)
    assert math.isnan(updates[0].block_rms) != valid
    assert updates[0].valid_blocks == int(valid)


def continuous_of(seconds, skip=()):
    """Whole seconds of squares (z = 4, x = y = 1) at FS, leaving out ``skip``; the Cc values."""
    window, out = ContinuousWindow('p'), []
    for k in range(seconds):
        if k in skip:
            continue
        stamps, squares, settling = samples(float(k), 1.0, 1.0)
        squares[:, 2] = 4.0
        window.add(stamps, squares, settling, FS, out)
    window.finish(int(stamps[-1]), FS, out)
    return out


def test_cc_is_the_rms_of_five_whole_seconds_every_second():
    out = continuous_of(8)
    assert [c.stamp_ns for c in out] == [k * NS for k in range(1, 9)]
    # the first four seconds have fewer than 5 s behind them: no value
    assert all(math.isnan(c.cc[2]) for c in out[:4])
    # rms of squares (1, 1, 4) is (1, 1, 2), to rounding
    assert [c.cc for c in out[4:]] == [pytest.approx((1.0, 1.0, 2.0), rel=1e-14)] * 4


def test_cc_needs_five_contiguous_seconds():
    # second 6 missing: the values at 8 .. 11 s reach over the hole and have none;
    # the one at 12 s has seconds 7 .. 11 behind it again
    out = continuous_of(12, skip=(6,))
    values = {c.stamp_ns // NS: c.cc[2] for c in out}
    assert math.isnan(values[8]) and math.isnan(values[11])
    assert values[12] == pytest.approx(2.0, rel=1e-14)
    assert values[6] == pytest.approx(2.0, rel=1e-14)

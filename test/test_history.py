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

"""The record of closed blocks: whole-record values, the first valid block, the periods."""

import math

import numpy as np
import pytest
from ride_comfort_ros.comfort.history import BlockHistory, comfort_of_blocks

NS = 1_000_000_000
BLOCK = 5 * NS


def history_of(rms_z, valid, evaluation_blocks=3):
    """Blocks ending at 5, 10, ... s with vertical rms ``rms_z`` (x = y = 0)."""
    history = BlockHistory(BLOCK, evaluation_blocks)
    for k, (a, ok) in enumerate(zip(rms_z, valid)):
        history.append((k + 1) * BLOCK, np.array([0.0, 0.0, a if ok else math.nan]), ok)
    return history


def test_comfort_of_blocks_values():
    # z rms 1 .. 21: P95 at rank 0.95 * 20 = 19 is exactly 20; eq. (47) is
    # 6 Phi^-1(0.95) rms(1 .. 21), the rms sqrt(sum k^2 / 21) = sqrt(3311 / 21)
    values = comfort_of_blocks(np.c_[np.zeros(21), np.zeros(21), np.arange(1.0, 22.0)])
    assert values['a_p95'] == {'x': 0.0, 'y': 0.0, 'z': pytest.approx(20.0, rel=1e-14)}
    assert values['n_mv_en12299'] == pytest.approx(120.0, rel=1e-14)
    assert values['n_mv_gaussian'] == pytest.approx(6 * 1.6448536269514722 * math.sqrt(3311 / 21),
                                                    rel=1e-12)
    assert values['valid_blocks'] == 21
    assert math.isnan(comfort_of_blocks(np.zeros((0, 3)))['n_mv_en12299'])


def test_summary_and_first_valid_block_leave_invalid_blocks_out():
    # block 1 (0-5 s) excluded: the first valid block starts at 5 s; its NaN must not
    # reach the percentile (it would make it NaN)
    history = history_of([9.0, 1.0, 2.0, 3.0], [False, True, True, True])
    assert history.first_valid_block_start() == BLOCK
    assert history.summary()['valid_blocks'] == 3
    assert history.summary()['n_mv_vertical_en12299'] == pytest.approx(6 * 2.9, rel=1e-12)
    assert BlockHistory(BLOCK, 3).first_valid_block_start() is None


def test_periods_are_evaluation_blocks_long_from_the_origin():
    # 3-block periods from 5 s: [5, 20) holds blocks 2-4, [20, 35) blocks 5-7, [35, ..)
    # block 8, cut short by the end of the record; block 1 is before the origin
    history = history_of([9.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], [True] * 8)
    periods = history.periods(BLOCK)
    assert [(p['period_start'], p['period_end']) for p in periods] == [
        (5 * NS, 20 * NS), (20 * NS, 35 * NS), (35 * NS, 40 * NS)]
    assert [p['valid_blocks'] for p in periods] == [3, 3, 1]
    # each period over its own blocks only: P95 of (1, 2, 3) at rank 1.9 is 2.9
    assert periods[0]['a_p95']['z'] == pytest.approx(2.9, rel=1e-12)
    assert periods[2]['a_p95']['z'] == 7.0
    assert history.periods(50 * NS) == []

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

"""The estimator node's drain schedule (pure: no ROS), on streams simulated here."""

import numpy as np
import pytest

from ride_comfort_ros.nodes.drain_schedule import (DrainSchedule, FIRST, LONGEST, MARGIN,
                                                   PAST_END, PAST_END_PERIODS, SHORTEST)

NS = 1_000_000_000
BLOCK_NS = 5 * NS
START = 1000 * NS


def test_the_first_drains_come_at_the_start_period_until_the_pace_is_known():
    schedule = DrainSchedule(BLOCK_NS)
    assert schedule.next_delay(0.0, None) == FIRST          # nothing yet
    assert schedule.next_delay(0.15, START) == FIRST        # the first stamp: no pace yet
    assert schedule.next_delay(0.30, START + int(0.15 * NS)) == FIRST   # 0.15 s: too short
    # over 0.3 s the pace is known (1): the block end is 4.7 s away, so the cap
    assert schedule.next_delay(0.45, START + int(0.3 * NS)) == LONGEST
    assert schedule.pace == pytest.approx(1.0)
    assert schedule.next_delay(0.95, None) == LONGEST       # silence, pace known


def test_the_drain_is_due_just_after_the_samples_past_the_block_end():
    schedule = DrainSchedule(BLOCK_NS)
    schedule.next_delay(0.0, START)
    schedule.next_delay(0.3, START + int(0.3 * NS))         # pace 1
    # 2.0 s of stamps to the end: the cap
    assert schedule.next_delay(3.0, START + 3 * NS) == LONGEST
    # 0.2 s to the end: 0.2 + PAST_END + MARGIN at pace 1 (exact arithmetic: 1e-12)
    assert schedule.next_delay(4.8, START + int(4.8 * NS)) == pytest.approx(
        0.2 + PAST_END + MARGIN, abs=1e-12)
    # past the end by less than PAST_END: the block may be open still, a short retry
    assert schedule.next_delay(5.005, START + int(5.005 * NS)) == pytest.approx(
        0.015 + MARGIN, abs=1e-12)
    # past it by more: the next block, 5 s away, so the cap
    assert schedule.next_delay(5.03, START + int(5.03 * NS)) == LONGEST


def test_a_slow_stream_waits_for_more_than_one_sample_past_the_end():
    schedule = DrainSchedule(BLOCK_NS)
    schedule.next_delay(0.0, START)
    schedule.next_delay(0.3, START + int(0.3 * NS))         # pace 1
    # 20 Hz: PAST_END_PERIODS (1.5) periods are 75 ms, more than PAST_END (20 ms)
    assert schedule.next_delay(4.8, START + int(4.8 * NS), 20.0) == pytest.approx(
        0.2 + PAST_END_PERIODS / 20.0 + MARGIN, abs=1e-12)
    # 500 Hz: 3 ms, so PAST_END
    assert schedule.next_delay(4.8, START + int(4.8 * NS), 500.0) == pytest.approx(
        0.2 + PAST_END + MARGIN, abs=1e-12)


def test_the_pace_follows_a_bag_played_fast_and_ignores_stamps_going_back():
    schedule = DrainSchedule(BLOCK_NS)
    schedule.next_delay(0.0, START)
    schedule.next_delay(0.3, START + int(4.8 * NS))          # 16 stamp s per wall s
    assert schedule.pace == pytest.approx(16.0)
    # a loop back to the start of the bag: the pace stays (16), the due time from it
    delay = schedule.next_delay(0.4, START + int(0.4 * NS))
    assert schedule.pace == pytest.approx(16.0)
    assert delay == pytest.approx((4.6 + PAST_END) / 16 + MARGIN, abs=1e-12)


def _simulate(pace: float, jitter: float, burst: float = 0.02, seconds: float = 120.0,
              seed: int = 3):
    """
    Drain a 500-Hz stream as the node does; return (latencies, drains per wall s).

    Sample k (stamp START + 2 ms k) is sent at wall 2 ms k / pace, in bursts every
    ``burst`` wall s (the simulator sends 10 samples every 20 ms), and arrives after a
    delivery delay drawn from [0, ``jitter``] s (in order: a message cannot overtake the
    one before). A block closes at the first drain that holds a sample at or past its end;
    its latency is that drain's time minus the arrival of the block's last sample.
    """
    rng = np.random.default_rng(seed)
    n = int(seconds * 500)
    stamps = START + np.arange(n, dtype=np.int64) * 2_000_000
    sent = np.ceil((stamps - START) / NS / pace / burst - 1e-9) * burst if burst else \
        (stamps - START) / NS / pace
    arrival = np.maximum.accumulate(sent + rng.uniform(0.0, jitter, n))
    schedule = DrainSchedule(BLOCK_NS)
    wall, drains, latencies = 0.0, 0, []
    closed_end = START        # blocks end on multiples of 5 s: START is one
    while wall < arrival[-1]:
        drains += 1
        k = int(np.searchsorted(arrival, wall, side='right'))     # samples in by now
        newest = int(stamps[k - 1]) if k else None
        while newest is not None and newest >= closed_end + BLOCK_NS:
            closed_end += BLOCK_NS
            last = int(np.searchsorted(stamps, closed_end)) - 1  # the block's last sample
            latencies.append(wall - arrival[last])
        wall += schedule.next_delay(wall, newest, 500.0)
    return np.array(latencies), drains / arrival[-1]


@pytest.mark.parametrize('pace, jitter, burst', [
    (1.0, 0.0, 0.0), (1.0, 0.0, 0.02), (1.0, 0.02, 0.02), (16.0, 0.005, 0.02)])
def test_blocks_are_drained_within_the_latency_target_at_a_third_of_the_drains(
        pace, jitter, burst):
    latencies, rate = _simulate(pace, jitter, burst)
    assert len(latencies) == 23         # 120 s of stamps: ends 1005 ... 1115 s close
    # the first end comes 0.31 s after the start at 16x, before the pace is measured (over
    # 0.3 s from the first stamp): drained on the start period
    assert latencies[0] <= FIRST + PAST_END / pace + jitter + burst + 1e-9
    # then the target is 0.2 s; due at PAST_END + MARGIN (30 ms) after the end at pace 1,
    # plus the delivery delay and the burst, plus one SHORTEST retry when they were long
    assert latencies[1:].max() <= PAST_END / pace + MARGIN + jitter + burst + SHORTEST + 1e-9
    # the fixed 0.15-s period drained 6.7 times a wall second; the cap alone allows 2,
    # one more per block end (0.2 a second at pace 1) and its retries
    assert rate <= 1 / LONGEST + 2 * pace / 5, rate

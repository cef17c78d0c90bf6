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

"""Evaluation after intake: segments into blocks and Cc seconds, exclusions, the end."""

import math

import numpy as np
from ride_comfort_ros.comfort.evaluation import Evaluation
from ride_comfort_ros.comfort.results import StepResult
from ride_comfort_ros.comfort.weighting import weighting_magnitude

NS = 1_000_000_000
FS = 100.0


def evaluation():
    e = Evaluation('p', 5.0, 60, None)
    e.stream.design('en12299', FS)
    e.stream.rotation = np.eye(3)
    return e


def vibration(start_s, seconds):
    """Return stamps and a 2-Hz, 1-m/s^2 vertical vibration over gravity at FS."""
    n = int(round(seconds * FS))
    t = start_s + np.arange(n) / FS
    f = np.zeros((n, 3))
    f[:, 2] = 9.81 + np.sin(2 * np.pi * 2.0 * t)
    return np.round(t * NS).astype(np.int64), f


def closed(out):
    """Return (block end in s, valid) of the blocks closed in ``out``."""
    return [(u.stamp_ns / NS, math.isfinite(u.block_rms)) for u in out.updates]


def run(e, start_s, seconds):
    out = StepResult([], [], [])
    e.run(*vibration(start_s, seconds), FS, out)
    return out


def test_blocks_and_seconds_close_as_samples_pass_their_end():
    e = evaluation()
    out = run(e, 0.0, 16.0)
    # blocks [0, 5), [5, 10) and [10, 15) closed (stamped at their ends); the first holds
    # the 3 settling seconds: not valid
    assert closed(out) == [(5.0, False), (10.0, True), (15.0, True)]
    # the block rms of a unit 2-Hz sine is |W_b(2 Hz)| / sqrt(2); 1 % for the digital filter
    expected = float(weighting_magnitude(np.array([2.0]))[0]) / math.sqrt(2.0)
    assert abs(out.updates[1].block_rms / expected - 1.0) < 0.01
    assert out.continuous and all(c.stamp_ns % NS == 0 for c in out.continuous)


def test_an_excluded_stamp_costs_its_block_and_the_end_counts_the_last_one():
    e = evaluation()
    run(e, 0.0, 10.0)
    e.exclude(int(7.5 * NS))          # a data problem inside [5, 10)
    out = run(e, 10.0, 5.0)
    assert closed(out) == [(10.0, False)]
    end = StepResult([], [], [])
    e.finish(int(14.99 * NS), FS, end)   # the data reach the end of [10, 15): it counts
    assert closed(end) == [(15.0, True)]


def test_a_restart_ends_the_segment_and_settles_again():
    # a gap after 14.99 s, the last sample of [10, 15): that block has all its samples and
    # no settling, so only the restart's exclusion takes it out
    e = evaluation()
    assert closed(run(e, 0.0, 15.0)) == [(5.0, False), (10.0, True)]
    out = StepResult([], [], [])
    e.restart(int(14.99 * NS), FS, out)
    out.extend(run(e, 15.05, 11.0))
    # the new segment settles from 15.05 s on: [15, 20) is not valid, [20, 25) is
    assert closed(out) == [(15.0, False), (20.0, False), (25.0, True)]

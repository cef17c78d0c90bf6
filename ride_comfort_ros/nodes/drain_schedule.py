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
When the estimator node next empties its IMU intake: just after the next block ends.

N_MV changes only when a block closes, and a block closes when the first sample past its
end is weighed. So rather than draining on a fixed short period (0.15 s, for a value within
0.2 s of its block's last sample), the node drains when the samples just past the next
block end are due, from the pace of the stamps (stamp seconds per wall second: 1 at real
time, R for a bag played at rate R), and at least every LONGEST s in between, for the
1-Hz continuous comfort and the freshness of the STALE check. At real time that is ~2
drains a second instead of 6.7: each costs a wake of rclpy's executor and three estimator
steps whatever its size (bench/bench_nodes.py).

Pure (no ROS): the node asks it after every drain and sets its timer to the answer.
"""

from __future__ import annotations

NS = 1_000_000_000
FIRST = 0.15        # s between drains until the pace of the stamps is measured
LONGEST = 0.5       # s, the longest wait
SHORTEST = 0.02     # s, the shortest (a block end just missed: a retry, not a busy loop)
MARGIN = 0.01       # s after the samples past the block end are due (delivery jitter)
PAST_END = 0.02     # s of stamps past a block end before it surely closed (>= 1 sample at
#                     50 Hz; the chain closes it at the first sample at or past the end) ...
PAST_END_PERIODS = 1.5  # ... and at least this many sample periods at the slowest rate
PACE_SPAN = 1.0     # s of wall time the pace is measured over: samples come in bursts (the
#                     simulator sends 10 every 20 ms), so the stamps reached between two
#                     drains 20 ms apart say little; over 1 s the burst is 2 % of it


class DrainSchedule:
    """
    Delay (wall s) until the next drain, from what each drain found.

    ``block_ns``: the estimator's block length; blocks are aligned to its multiples (by
    stamp), so every point's block ends at the same stamps.
    """

    def __init__(self, block_ns: int):
        self.block_ns = int(block_ns)
        self.pace: float | None = None      # stamp s per wall s, over the last PACE_SPAN
        self._anchor: tuple[float, int] | None = None   # (wall s, stamp ns) it counts from

    def next_delay(self, wall: float, newest_ns: int | None,
                   slowest_rate: float | None = None) -> float:
        """
        Return s from ``wall`` (monotonic s, now) to the next drain.

        ``newest_ns``: the newest stamp every point that delivered in this drain has
        reached (the slowest of them: the blocks wait for every point); None when no
        point delivered. ``slowest_rate``: Hz, the lowest sample rate of the points (None:
        none known yet).
        """
        if newest_ns is None:
            return LONGEST if self.pace is not None else FIRST
        if self._anchor is None or newest_ns < self._anchor[1]:
            self._anchor = (wall, int(newest_ns))   # the start, or a bag looped: keep the pace
        elif wall - self._anchor[0] >= (PACE_SPAN if self.pace else 2 * FIRST):
            # (the first estimate after two drains, 0.3 s: at 16x a block ends every 0.31 s)
            self.pace = (newest_ns - self._anchor[1]) / NS / (wall - self._anchor[0]) or None
            self._anchor = (wall, int(newest_ns))
        if self.pace is None:
            return FIRST
        past_end = PAST_END if not slowest_rate else \
            max(PAST_END, PAST_END_PERIODS / slowest_rate)
        past_end_ns = int(past_end * NS)
        # the next block end whose closing samples are not in yet
        end = ((newest_ns - past_end_ns) // self.block_ns + 1) * self.block_ns
        due = (end + past_end_ns - newest_ns) / NS / self.pace + MARGIN
        return min(max(due, SHORTEST), LONGEST)

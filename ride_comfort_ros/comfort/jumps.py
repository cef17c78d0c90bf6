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
A time jump: a new timeline in one point's stamps (a sim clock reset, a bag replayed again).

Late samples (not after the newest stamp) are usually strays, dropped one by one. But
``JUMP_SAMPLES`` of them in a row, each after the one before by at most ``JUMP_STEP``, follow
one another like a sampled signal: the clock went back (or the newest stamp was a stray far
ahead), and the samples after them start a new timeline. Counted across chunks, so where the
new timeline starts does not depend on the chunking.
"""

from __future__ import annotations

import numpy as np

from .results import DataIncident
from .sampling import NS

JUMP_SAMPLES = 20
JUMP_STEP = 1.0              # s


class JumpDetector:
    """``find(stamps, finite, late)``: where a new timeline starts in this chunk, or None."""

    def __init__(self):
        self._run = 0                      # consistent late samples in a row
        self._last: int | None = None      # the last of them

    def find(self, stamps: np.ndarray, finite: np.ndarray, late: np.ndarray) -> int | None:
        """Return the index of the first sample of a new timeline in this chunk, or None."""
        if self._run >= JUMP_SAMPLES:      # confirmed by the last chunk's last sample
            self._run, self._last = 0, None
            return 0
        on_time = np.cumsum(finite & ~late)     # an on-time sample ends a run of late ones
        run, last, seen = self._run, self._last, 0
        limit = int(JUMP_STEP * NS)
        for k in np.flatnonzero(late).tolist():     # few, except at a jump
            t = int(stamps[k])
            together = last is not None and on_time[k] == seen
            run = run + 1 if together and last is not None and 0 < t - last <= limit else 1
            last, seen = t, on_time[k]
            if run >= JUMP_SAMPLES:
                if k + 1 == len(stamps):
                    break           # the new timeline starts with the next chunk
                self._run, self._last = 0, None
                return k + 1
        if on_time[-1] != seen:     # on time after the last late sample: no run carries over
            run, last = 0, None
        self._run, self._last = run, last
        return None


def time_jump(point: str, jumped_from: int, stamp: int, dropped: int) -> DataIncident:
    """Return the incident of a new timeline at ``stamp`` (from ``jumped_from``; ns)."""
    return DataIncident(
        point, 'time_jump', stamp,
        f'stamps went from {jumped_from / NS:.6f} s to {stamp / NS:.6f} s; '
        f'{dropped} sample(s) before the new timeline was confirmed dropped, the open '
        'block too; evaluation carries on')

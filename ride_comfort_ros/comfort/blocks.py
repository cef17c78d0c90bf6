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
The 5-s blocks of one point: rms per block, then N_MV over the rolling evaluation window.

A block counts (is *valid*) when nothing excluded it and its sample count is within
``RATE_TOLERANCE`` of the nominal rate's: a block short of samples would weigh a part of 5 s
as if it were all of it. Per axis the 95th percentile (numpy's linear interpolation) of the
last ``evaluation_blocks`` valid block rms values gives ``N_MV = 6 sqrt(a_XP95^2 + a_YP95^2
+ a_ZP95^2)`` (EN 12299 standard method), ``6 a_ZP95`` (its vertical part) and the paper's
eq. (47) over the same window (vertical).

A closed block waits for the ``judge`` (``standstill``) to say whether the vehicle ran
over it: only then is it recorded and its update given, in block order. Without a judge
every block counts as soon as it closes (``--running all``).
"""

from __future__ import annotations

from collections import deque
import math

import numpy as np

from .bins import BinnedStage, TimeBin, TimeBins
from .history import BlockHistory
from .indices import a_p95, n_mv_en12299, n_mv_gaussian_of_blocks
from .method_signals import block_values
from .results import ComfortUpdate, triple
from .sampling import NS
from .standstill import Judge, RUNNING, second_levels

# given rate: a block whose sample count is off by 2 % is wrong (and is not whole)
RATE_TOLERANCE = 0.02


class BlockComfort(BinnedStage):
    """Blocks of ``block_duration`` s: ``add`` weighted squares, get a ``ComfortUpdate`` each."""

    def __init__(self, point: str, block_duration: float, evaluation_blocks: int,
                 judge: Judge | None = None):
        self.point = point
        self.duration = float(block_duration)
        self.evaluation_blocks = int(evaluation_blocks)
        self.bins = TimeBins(int(round(block_duration * NS)))
        self._window: deque[np.ndarray] = deque(maxlen=self.evaluation_blocks)
        self.history = BlockHistory(self.bins.width, self.evaluation_blocks)
        self.judge = judge
        # closed blocks waiting for the judge: (end, rms, data valid, methods, count)
        self._waiting: deque[tuple[int, np.ndarray, bool, np.ndarray, int]] = deque()

    def new_timeline(self) -> None:
        """Forget the open block (a time jump); the evaluation window and history stay."""
        self.bins = TimeBins(self.bins.width)

    def close(self, block: TimeBin, rate: float) -> None:
        """Judge a closed block's data and queue it for the judge's verdict."""
        end = (block.index + 1) * self.bins.width
        expected = self.duration * rate
        valid = bool(not block.excluded and block.count and
                     abs(block.count - expected) <= RATE_TOLERANCE * expected)
        rms = np.sqrt(block.sum_squares / block.count) if valid else np.full(3, math.nan)
        if valid and self.judge is not None and self.judge.wants_levels:
            self.judge.levels(self.point, end, second_levels(np.concatenate(block.squares)))
        self._waiting.append((end, rms, valid, block_values(block.extras), block.count))

    def add(self, stamps: np.ndarray, squares: np.ndarray, settling: np.ndarray,
            rate: float, out: list, extras: np.ndarray | None = None) -> None:
        """Accumulate weighted squares; append the updates of the blocks now judged."""
        for closed in self.bins.add(stamps, squares, settling, extras):
            self.close(closed, rate)
        self.release(out)

    def finish(self, last_stamp: int, rate: float, out: list) -> None:
        """End of data: close the open block if the data reach its end (judged later)."""
        closed = self.bins.take_open(last_stamp, NS / rate)
        if closed is not None:
            self.close(closed, rate)
        self.release(out)

    def release(self, out: list, final: bool = False) -> None:
        """Record the waiting blocks the judge has decided, in order; append their updates."""
        while self._waiting:
            end, valid = self._waiting[0][0], self._waiting[0][2]
            # a block its data excluded needs no verdict (it does not count either way)
            verdict = RUNNING if self.judge is None or not valid else \
                self.judge.verdict(end - self.bins.width, end, final)
            if verdict is None:
                return
            out.append(self._record(*self._waiting.popleft(), verdict))

    def _record(self, end: int, rms: np.ndarray, valid: bool, methods: np.ndarray,
                count: int, verdict: int) -> ComfortUpdate:
        """Record a judged block and return the rolling values after it."""
        excluded = verdict if valid else 0
        if excluded:
            valid, rms = False, np.full(3, math.nan)
        if valid:
            self._window.append(rms)
        self.history.append(end, rms, valid, methods, count, excluded)
        window = np.array(self._window).reshape(-1, 3)
        p95 = a_p95(window)
        return ComfortUpdate(
            point=self.point, stamp_ns=end, block_rms=float(rms[2]),
            n_mv_en12299=n_mv_en12299(p95) if len(window) else math.nan,
            n_mv_gaussian=n_mv_gaussian_of_blocks(window[:, 2]),
            warming_up=len(window) < self.evaluation_blocks, valid_blocks=len(window),
            n_mv_vertical_en12299=6.0 * float(p95[2]), a_p95=triple(p95))

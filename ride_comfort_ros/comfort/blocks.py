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

# given rate: a block whose sample count is off by 2 % is wrong (and is not whole)
RATE_TOLERANCE = 0.02


class BlockComfort(BinnedStage):
    """Blocks of ``block_duration`` s: ``add`` weighted squares, get a ``ComfortUpdate`` each."""

    def __init__(self, point: str, block_duration: float, evaluation_blocks: int):
        self.point = point
        self.duration = float(block_duration)
        self.evaluation_blocks = int(evaluation_blocks)
        self.bins = TimeBins(int(round(block_duration * NS)))
        self._window: deque[np.ndarray] = deque(maxlen=self.evaluation_blocks)
        self.history = BlockHistory(self.bins.width, self.evaluation_blocks)

    def new_timeline(self) -> None:
        """Forget the open block (a time jump); the evaluation window and history stay."""
        self.bins = TimeBins(self.bins.width)

    def close(self, block: TimeBin, rate: float) -> ComfortUpdate:
        """Judge a closed block, record it, and return the rolling values after it."""
        end = (block.index + 1) * self.bins.width
        expected = self.duration * rate
        valid = not block.excluded and block.count and \
            abs(block.count - expected) <= RATE_TOLERANCE * expected
        rms = np.sqrt(block.sum_squares / block.count) if valid else np.full(3, math.nan)
        if valid:
            self._window.append(rms)
        self.history.append(end, rms, bool(valid), block_values(block.extras), block.count)
        window = np.array(self._window).reshape(-1, 3)
        p95 = a_p95(window)
        return ComfortUpdate(
            point=self.point, stamp_ns=end, block_rms=float(rms[2]),
            n_mv_en12299=n_mv_en12299(p95) if len(window) else math.nan,
            n_mv_gaussian=n_mv_gaussian_of_blocks(window[:, 2]),
            warming_up=len(window) < self.evaluation_blocks, valid_blocks=len(window),
            n_mv_vertical_en12299=6.0 * float(p95[2]), a_p95=triple(p95))

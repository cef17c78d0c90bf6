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
Continuous comfort Cc_x, Cc_y, Cc_z (EN 12299): the weighted rms over the last 5 s, every second.

Kept as whole seconds, each summed on its own (``bins``): a Cc value is valid when its five
seconds follow one another with none excluded and each holds its second's samples (to
within one sample, or ``RATE_TOLERANCE`` at high rates).
"""

from __future__ import annotations

from collections import deque
import math

import numpy as np

from .bins import BinnedStage, TimeBin, TimeBins
from .blocks import RATE_TOLERANCE
from .results import ContinuousComfort, triple
from .sampling import NS

CC_WINDOW, CC_STEP = 5, 1    # s: continuous comfort, 5-s rms every second (EN 12299)


class ContinuousWindow(BinnedStage):
    """Seconds of weighted squares in, a ``ContinuousComfort`` per closed second out."""

    def __init__(self, point: str):
        self.point = point
        self.bins = TimeBins(CC_STEP * NS)
        self._seconds: deque[TimeBin] = deque(maxlen=CC_WINDOW // CC_STEP)

    def new_timeline(self) -> None:
        """Start afresh (a time jump): seconds before it are not contiguous with those after."""
        self.bins = TimeBins(self.bins.width)
        self._seconds.clear()

    def close(self, second: TimeBin, rate: float) -> ContinuousComfort:
        """Return Cc at the end of ``second``: over it and the seconds before it."""
        self._seconds.append(second)
        window = list(self._seconds)
        contiguous = len(window) == self._seconds.maxlen and \
            window[-1].index - window[0].index == len(window) - 1
        expected = CC_STEP * rate
        valid = contiguous and all(not s.excluded and abs(s.count - expected) <=
                                   max(1.0, RATE_TOLERANCE * expected) for s in window)
        cc = np.sqrt(np.sum([s.sum_squares for s in window], axis=0)
                     / sum(s.count for s in window)) if valid else np.full(3, math.nan)
        return ContinuousComfort(self.point, (second.index + 1) * CC_STEP * NS, triple(cc))

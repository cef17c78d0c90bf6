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
ISO 2631-1 beside the weighted rms: the vibration dose value, MTVV and the crest factor.

Of the ISO 2631 weighted acceleration a_w (W_d on x and y, ISO 2631-4's W_b on z: the
``iso2631`` set, whatever set N_MV uses), per axis:

* VDV = (integral of a_w^4 dt)^(1/4), in m/s^1.75: the fourth power weighs shocks more
  than the rms does, and it grows with the exposure (T^(1/4) for steady vibration);
* MTVV, the maximum transient vibration value: the largest 1-s running rms (linear
  integration, ``RUNNING_WINDOW``), in m/s^2;
* the crest factor: the largest |a_w| over the rms of a_w.

ISO 2631-1: above a crest factor of ``CREST_LIMIT`` (9) the rms alone
underestimates the effect of the vibration, and VDV and MTVV are the figures to use.
"""

from __future__ import annotations

import math

import numpy as np

RUNNING_WINDOW = 1.0      # s: ISO 2631-1's integration time for MTVV
CREST_LIMIT = 9.0         # ISO 2631-1: above it the basic (rms) method is not enough


def vdv(fourth_power_integral: float) -> float:
    """VDV (m/s^1.75) of the integral of a_w^4 over the exposure (m^4 s^-7); NaN if none."""
    return fourth_power_integral ** 0.25 if fourth_power_integral >= 0 else math.nan


def crest_factor(peak: float, rms: float) -> float:
    """Largest |a_w| over the rms of a_w; NaN without vibration."""
    return peak / rms if rms > 0 else math.nan


def crest_warning(where: str, axis: str, factor: float) -> str:
    """ISO 2631-1's rule as a warning ('' at or below the limit)."""
    if not factor > CREST_LIMIT:
        return ''
    return (f'{where}: crest factor {factor:.1f} on {axis} above {CREST_LIMIT:g} (ISO 2631-1'
            '6.2.1): the weighted rms underestimates this vibration; VDV and MTVV are the '
            'figures to use')


class RunningMeanSquare:
    """
    The 1-s running mean square of a_w^2, at every sample (ISO 2631-1 linear integration).

    ``step(squares, settling) -> (n, 3)``: the mean of the last ``length`` squares ending at
    each sample, 0 where fewer than ``length`` samples of the segment lie before it (or any
    of them is settling). The cumulative sum is carried from chunk to chunk in sample order
    (``np.cumsum`` adds one after the other), so the values do not depend on the chunking;
    its rounding after a day at 1 kHz stays below 1e-9 of a window's sum.
    """

    def __init__(self, length: int):
        self.length = max(int(length), 1)
        self.reset()

    def reset(self) -> None:
        """Start a new segment: no window is full."""
        self._cumulative = np.zeros((1, 3))       # the running sum ending at the last sample
        self._tail = np.zeros((1, 3))             # the last ``length`` cumulative sums (+ 0)

    def step(self, squares: np.ndarray, settling: np.ndarray) -> np.ndarray:
        out = np.zeros((len(squares), 3))
        if not len(squares):
            return out
        if settling.any():           # settling is the start of a segment: windows after it
            last = int(np.flatnonzero(settling)[-1]) + 1
            self.reset()
            out[last:] = self.step(squares[last:], settling[last:])
            return out
        cumulative = np.cumsum(np.concatenate([self._cumulative, squares]), axis=0)[1:]
        history = np.concatenate([self._tail, cumulative])    # history[k]: after k - 1 + off
        start = len(history) - len(cumulative) - self.length  # index of each window's base
        first = max(0, -start)
        if first < len(cumulative):
            out[first:] = (cumulative[first:] - history[start + first:start + len(cumulative)]
                           ) / self.length
        self._cumulative = cumulative[-1:]
        self._tail = history[-self.length:]
        return out

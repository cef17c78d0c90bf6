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
Sample rate from header stamps, and irregular stamps onto a uniform grid.

Real IMUs never run at exactly their configured rate, and phone stamps wander (each
interval 0.6-1.4 of nominal on Android). The digital weightings need uniform samples at
a known rate, so:

* ``measure_rate``: the nominal rate is the mean interval over the loss-free stretches of a
  window of stamps (a stretch's intervals telescope, so jitter only enters through its two
  end stamps), rounded to four significant digits so that one filter design serves a
  sensor whose rate wanders in the fifth.
* ``UniformResampler``: samples at their own stamps -> samples on the grid
  ``anchor + round(k * 1e9 / rate)`` ns, by 4-point (cubic) Lagrange interpolation over the
  two stamps either side of each grid time. The stencil depends only on the sample
  sequence, so chunking never changes an output sample; a grid time that equals a stamp
  returns that sample exactly (its weight is 1.0 and the others 0.0 in floating point), so
  data already on the grid pass unchanged. Written by hand because scipy's interpolators
  are global (a spline over a chunk changes with the chunk's end) or not streaming; the
  weights are checked against ``scipy.interpolate.lagrange`` in the tests.
"""

from __future__ import annotations

import math

import numpy as np

NS = 1_000_000_000
# measuring: an interval above 1.5 x the median is a lost sample or a gap, not jitter
# (phone intervals reach 1.4 of nominal; one lost sample of a steady clock makes 2)
GAP_FACTOR = 1.5


def round_rate(rate: float) -> float:
    """``rate`` to four significant digits (431.73 -> 431.7, 500.02 -> 500.0)."""
    if not (math.isfinite(rate) and rate > 0):
        return rate
    digits = 3 - int(math.floor(math.log10(rate)))
    return round(rate, digits)


def measure_rate(stamps_ns: np.ndarray) -> float:
    """
    Nominal sample rate (Hz) of increasing stamps, robust to jitter and gaps.

    Intervals longer than ``GAP_FACTOR`` times the median are gaps or lost samples and left
    out; the rate
    is the number of the other intervals over their total length. NaN with fewer than
    two intervals.
    """
    steps = np.diff(np.asarray(stamps_ns, dtype=np.int64))
    steps = steps[steps > 0]
    if len(steps) < 2:
        return math.nan
    kept = steps[steps <= GAP_FACTOR * np.median(steps)]
    return round_rate(NS * len(kept) / float(kept.sum()))


def lagrange_weights(nodes: np.ndarray, at: np.ndarray) -> np.ndarray:
    """
    Weights (m, 4) of 4-point Lagrange interpolation at ``at`` (m,) on ``nodes`` (m, 4).

    Differences are taken in int64 ns before conversion to float, so stamps of 1.7e18 ns
    lose no precision.
    """
    d = (nodes - at[:, None]).astype(float)            # node - t, seconds * 1e9
    w = np.ones(nodes.shape)
    for j in range(4):
        for m in range(4):
            if m != j:
                w[:, j] *= -d[:, m] / (d[:, j] - d[:, m])
    return w


class UniformResampler:
    """
    Streaming resampler onto ``anchor + round(k * 1e9 / rate)``: ``step(t, x) -> (t, x)``.

    ``x`` is (n, c); the anchor is the first sample's stamp. Outputs lag the input by two
    samples (the stencil needs them); ``finish`` emits the rest up to the last sample with
    a one-sided stencil. Stamps must increase. A segment of fewer than 4 samples gives
    nothing.
    """

    def __init__(self, rate: float, channels: int):
        self.rate = float(rate)
        self.anchor: int | None = None
        self._k = 0                                     # next grid index to emit
        self._t = np.zeros(0, np.int64)                 # input tail (the last 4 samples)
        self._x = np.zeros((0, channels))

    def grid(self, k: np.ndarray) -> np.ndarray:
        """Stamps (ns) of grid indices ``k``."""
        assert self.anchor is not None, 'the grid is anchored at the first sample'
        return self.anchor + np.round(k * (NS / self.rate)).astype(np.int64)

    def step(self, stamps_ns: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        if self.anchor is None and len(stamps):
            self.anchor = int(stamps[0])
        t = np.concatenate([self._t, stamps])
        x = np.concatenate([self._x, np.asarray(values, dtype=float)])
        out = self._emit(t, x, final=False)
        self._t, self._x = t[-4:], x[-4:]
        return out

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        """Emit the grid times up to the last sample; the resampler is then empty."""
        out = self._emit(self._t, self._x, final=True)
        self._t, self._x = self._t[:0], self._x[:0]
        return out

    def _emit(self, t: np.ndarray, x: np.ndarray, final: bool) -> tuple[np.ndarray, np.ndarray]:
        n = len(t)
        empty = np.zeros(0, np.int64), np.zeros((0, x.shape[1]))
        if n < 4 or self.anchor is None:
            return empty
        # non-final: grid times before t[n-2], whose interval i has samples i-1 .. i+2
        limit = int(t[-1]) if final else int(t[n - 2])
        k_end = int((limit - self.anchor) * self.rate / NS) + 2
        g = self.grid(np.arange(self._k, max(self._k, k_end)))
        g = g[g <= limit] if final else g[g < limit]
        if len(g) == 0:
            return empty
        self._k += len(g)
        i = np.searchsorted(t, g, side='right') - 1          # t[i] <= g < t[i+1]
        if np.array_equal(t[i], g):
            # every grid time is a sample's stamp (regular data): the interpolation would
            # return those samples bit for bit (weights 1 and 0), so take them directly
            return g, x[i]
        j = np.clip(i - 1, 0, n - 4)
        idx = j[:, None] + np.arange(4)[None, :]
        w = lagrange_weights(t[idx], g)
        return g, np.einsum('mk,mkc->mc', w, x[idx])

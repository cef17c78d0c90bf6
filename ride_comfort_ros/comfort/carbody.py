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
One point's samples into the carbody frame, weighted: what the blocks and Cc are summed from.

Per segment of gap-free samples at a known rate: onto a uniform grid (``sampling``), a
constant rotation into the carbody frame (``mounting``), the W_d / W_ab weightings
(designed by the caller for the rate), squared; beside them the columns of the other
methods (``method_signals``: ISO 2631 and Sperling weightings, per sample). A segment
starts the filters afresh, so its first ``SETTLE_TIME`` s are marked as settling and the
bins they fall in do not count. With a spectrum segment length, the Welch PSD of the
carbody-frame force is kept per rate.
"""

from __future__ import annotations

import numpy as np

from .method_signals import MethodSignals, WIDTH
from .sampling import NS, UniformResampler
from .spectra import WelchSpectrum
from .weighting import CarbodyWeighting

SETTLE_TIME = 3.0            # s after a (re)start excluded: 5 time constants of the 0.4 Hz HP
NOTHING = (np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0, bool),
           np.zeros((0, WIDTH)))
Weighted = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]


class CarbodyStream:
    """
    ``step(stamps, force, rate) -> (grid stamps, weighted squares, settling, methods)``.

    Per segment; ``methods`` is (n, ``method_signals.WIDTH``).
    """

    def __init__(self, spectrum_segment: float | None = None):
        self.filters: CarbodyWeighting | None = None     # set for each rate used
        self.methods: MethodSignals | None = None        # likewise
        self.rotation: np.ndarray | None = None          # sensor -> carbody, once known
        self._resampler: UniformResampler | None = None  # None between segments
        self._settle_until = 0
        self._spectrum_segment = spectrum_segment
        self.spectra: dict[float, WelchSpectrum] = {}    # per rate used
        self.spectrum: WelchSpectrum | None = None       # the one in use

    def design(self, weighting: str, rate: float, backrest: bool = False,
               methods: bool = True) -> None:
        """Design the weightings for ``rate``: N_MV's, and the methods' unless not ``methods``."""
        self.filters = CarbodyWeighting(weighting, rate, backrest)
        self.methods = MethodSignals(weighting, rate) if methods else None

    def step(self, stamps: np.ndarray, values: np.ndarray,
             rate: float) -> Weighted:
        """Run samples of the running segment (starting one at ``rate`` if none runs)."""
        if self._resampler is None:
            self._start(int(stamps[0]), rate)
        assert self._resampler is not None
        return self._weigh(*self._resampler.step(stamps, values))

    def end_segment(self) -> Weighted:
        """End the running segment (a gap, a restart, the end): what its resampler holds."""
        if self._resampler is None:
            return NOTHING
        resampler, self._resampler = self._resampler, None
        return self._weigh(*resampler.finish())

    def _start(self, stamp: int, rate: float) -> None:
        self._resampler = UniformResampler(rate, 3)
        assert self.filters is not None, 'designed with the rate'
        self.filters.reset()
        if self.methods is not None:
            self.methods.reset()
        if self._spectrum_segment is not None:
            if rate not in self.spectra:
                self.spectra[rate] = WelchSpectrum(rate, 3, self._spectrum_segment)
            self.spectrum = self.spectra[rate]
            self.spectrum.restart()       # a new resampler segment: not contiguous
        self._settle_until = stamp + int(SETTLE_TIME * NS)

    def _weigh(self, stamps: np.ndarray, values: np.ndarray) -> Weighted:
        if len(stamps) == 0:
            return NOTHING
        # R f row by row, element-wise: a BLAS product picks another kernel for one-row
        # chunks and would change the last bits with the chunking
        r = self.rotation
        assert r is not None and self.filters is not None, 'mounting and rate are known'
        carbody = values[:, 0:1] * r[:, 0] + values[:, 1:2] * r[:, 1] + values[:, 2:3] * r[:, 2]
        if self.spectrum is not None:
            self.spectrum.add(carbody)
        weighted = self.filters.step(carbody)
        settling = stamps < self._settle_until
        return (stamps, np.square(weighted), settling, None if self.methods is None
                else self.methods.step(carbody, weighted, settling))

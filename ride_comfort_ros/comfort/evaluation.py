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
Evaluation, the chain after intake: carbody force, weighted, into 5-s blocks and Cc seconds.

Samples of known rate and mounting run through the ``carbody`` stream (resampling,
rotation, weighting) in segments; its weighted squares are summed into the blocks
(``blocks``: block rms, N_MV) and the seconds of Cc (``continuous``). Intake ends a segment
at a gap or restart and excludes the bins a data problem touches.
"""

from __future__ import annotations

import numpy as np

from .blocks import BlockComfort
from .carbody import CarbodyStream
from .continuous import ContinuousWindow
from .results import StepResult
from .standstill import Judge


class Evaluation:
    """One point's carbody stream, blocks and Cc: ``run`` samples, ``end_segment``, ``finish``."""

    def __init__(self, point: str, block_duration: float, evaluation_blocks: int,
                 spectrum_segment: float | None, judge: Judge | None = None):
        self.blocks = BlockComfort(point, block_duration, evaluation_blocks, judge)
        self.cc = ContinuousWindow(point)
        # with ``spectrum_segment`` (s): the Welch PSD of the carbody-frame specific force on
        # the resampler's grid, per rate used (the report's measured spectra)
        self.stream = CarbodyStream(spectrum_segment)

    def new_timeline(self) -> None:
        """Start the blocks and seconds afresh (a jump in the stamps)."""
        self.blocks.new_timeline()
        self.cc.new_timeline()

    def run(self, stamps: np.ndarray, values: np.ndarray, rate: float,
            out: StepResult) -> None:
        """Run samples of the running segment (a new one at ``rate`` if none runs)."""
        self._weighted(*self.stream.step(stamps, values, rate), rate, out)

    def end_segment(self, rate: float | None, out: StepResult) -> None:
        """End the running segment: what its resampler holds goes into the bins."""
        self._weighted(*self.stream.end_segment(), rate, out)

    def restart(self, stamp: int, rate: float, out: StepResult) -> None:
        """End the running segment and exclude the bins at ``stamp`` (the segment's end)."""
        self.end_segment(rate, out)
        self.exclude(stamp)

    def exclude(self, stamp: int) -> None:
        """Exclude the block and the second holding ``stamp``."""
        self.blocks.bins.exclude(stamp)
        self.cc.bins.exclude(stamp)

    def exclude_stamps(self, stamps: np.ndarray) -> None:
        """Exclude every block and second holding one of ``stamps``."""
        if len(stamps):
            self.blocks.bins.exclude_stamps(stamps)
            self.cc.bins.exclude_stamps(stamps)

    def finish(self, last_stamp: int | None, rate: float | None, out: StepResult) -> None:
        """End of data: end the segment, close the last block and second if complete."""
        self.end_segment(rate, out)
        if last_stamp is not None and rate is not None:
            self.blocks.finish(last_stamp, rate, out.updates)
            self.cc.finish(last_stamp, rate, out.continuous)

    def _weighted(self, stamps: np.ndarray, squares: np.ndarray, settling: np.ndarray,
                  methods: np.ndarray | None, rate: float | None, out: StepResult) -> None:
        """Sum weighted squares into the blocks (with the methods' columns) and Cc's seconds."""
        if len(stamps):
            assert rate is not None, 'samples are weighted at a known rate'
            self.blocks.add(stamps, squares, settling, rate, out.updates, methods)
            self.cc.add(stamps, squares, settling, rate, out.continuous)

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
Continuity, the check on samples of known rate before the chain: gaps, slowness, block counts.

* A stamp step longer than ``GAP_PERIODS`` sample periods (with ``JITTER_ALLOWANCE``) is a
  gap; ``SLOW_STEPS`` of them in a row are a stream slower than the rate, not gaps. A run's
  ``gap`` incident waits until a normal step ends it, so that slowness never reports one.
* Each raw 5-s block (by stamp) counts its samples; a block entered at its start and
  without a gap is judged at its end: more than ``RATE_CHANGE`` off the nominal count is a
  new rate (measured rate), more than ``RATE_TOLERANCE`` a ``rate_mismatch`` (given rate).

One ``Continuity`` per timeline; everything is carried over chunks, decided per sample.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .blocks import RATE_TOLERANCE
from .rate_window import RATE_CHANGE
from .results import DataIncident
from .sampling import NS

GAP_PERIODS = 2.0            # a stamp step longer than this many sample periods is a gap
JITTER_ALLOWANCE = 1.1       # ... with 10 % allowance for stamp jitter
SLOW_STEPS = 5               # gap steps in a row: the stream is slower than the rate
# a block entered within this many periods of its start holds all its samples: judged
FULL_BLOCK_PERIODS = 1.5


class Steps(NamedTuple):
    """The stamp steps of one chunk: from which stamp, how long, gap or not, run length."""

    previous: np.ndarray         # the stamp before each (the last run one for the first)
    step: np.ndarray             # ns
    gap: np.ndarray              # the step is a gap
    run: np.ndarray              # consecutive gap steps ending here (0 at a normal step)


class Continuity:
    """Gap, slow-rate and block-count checks of one point's timeline (see the module)."""

    def __init__(self, point: str, block_ns: int, block_duration: float,
                 fixed_rate: float | None):
        self.point = point
        self.block_ns = block_ns
        self.block_duration = block_duration
        self.fixed_rate = fixed_rate               # None: the rate is measured
        self.last_stamp: int | None = None         # last sample run through the chain
        self.gap_run = 0                           # consecutive gap steps so far
        self.pending_gap: DataIncident | None = None   # reported when its run ends
        self.block: int | None = None              # raw block of the latest sample
        self.count = 0
        self.gapped = False                        # the raw block holds a gap
        self.full = False                          # the raw block was entered at its start
        self.active: dict[str, bool] = {}          # incident kind -> its run is still going

    def steps(self, stamps: np.ndarray, period_ns: float) -> Steps:
        """Return the steps of ``stamps`` (after the last run sample) at ``period_ns``."""
        previous = np.concatenate([[self.last_stamp if self.last_stamp is not None
                                    else stamps[0]], stamps[:-1]])
        step = stamps - previous
        gap = step > GAP_PERIODS * JITTER_ALLOWANCE * period_ns
        index = np.arange(len(gap))
        last_normal = np.maximum.accumulate(np.where(gap, -1 - self.gap_run, index))
        return Steps(previous, step, gap, np.where(gap, index - last_normal, 0))

    def slowness(self, s: Steps, incidents: list[DataIncident]) -> int | None:
        """
        Find where the stream turns slower than the rate; a measured rate restarts there.

        Return the index of the first step that completes SLOW_STEPS (measured rate), else
        None; a given rate reports it once per run as a ``rate_mismatch`` and carries on.
        """
        slow = s.run >= SLOW_STEPS
        if not slow.any():
            if not s.gap[-1]:
                self.active['slow_rate'] = False
            return None
        k = int(np.argmax(slow))
        self.pending_gap = None                    # not a gap: a rate
        if self.fixed_rate is None:
            return k
        if not self.active.get('slow_rate'):
            incidents.append(DataIncident(
                self.point, 'rate_mismatch', int(s.previous[k]),
                f'{NS / float(s.step[k]):.1f} Hz from the stamps, {self.fixed_rate:g} Hz given'))
        self.active['slow_rate'] = True
        return None

    def report_gaps(self, s: Steps, unexplained: np.ndarray,
                    incidents: list[DataIncident]) -> None:
        """
        Report one ``gap`` per run of gap steps, once the run is known not to be slowness.

        The incident of a run's first step waits until a normal step ends the run (or the
        data end); a run that reaches SLOW_STEPS is a rate instead and drops it. The run
        still open at the chunk's end carries on into the next.
        """
        after_gap = np.concatenate([[True], s.gap[:-1]])
        for k in np.flatnonzero(s.gap | after_gap):     # only where a run starts or ends
            if not s.gap[k] and self.pending_gap is not None:
                incidents.append(self.pending_gap)
                self.pending_gap = None
            if s.gap[k] and s.run[k] == 1 and unexplained[k] and \
                    not self.active.get('slow_rate'):
                self.pending_gap = DataIncident(
                    self.point, 'gap', int(s.previous[k]),
                    f'no samples for {s.step[k] / NS:.3f} s (until t = '
                    f'{(s.previous[k] + s.step[k]) / NS:.6f} s)')
            if s.run[k] >= SLOW_STEPS:
                self.pending_gap = None
        self.gap_run = int(s.run[-1])

    def pieces(self, stamps: np.ndarray, gap: np.ndarray) -> list[tuple[int, int]]:
        """Cut ``stamps`` at gaps and raw block boundaries (where the count is checked)."""
        block = stamps // self.block_ns
        before = np.concatenate([[self.block if self.block is not None else block[0]],
                                 block[:-1]])
        cuts = np.flatnonzero(gap | (block != before))
        bounds = sorted({0, *cuts.tolist(), len(stamps)})
        return list(zip(bounds[:-1], bounds[1:]))

    def leaves_block(self, stamp: int) -> bool:
        """Tell whether ``stamp`` is past the raw block being counted (which is then done)."""
        return self.block is not None and stamp // self.block_ns != self.block

    def count_piece(self, stamps: np.ndarray, period_ns: float) -> None:
        """Count a piece of one raw block (entering the block if it is new)."""
        block = int(stamps[0] // self.block_ns)
        if self.block is None or block != self.block:
            self.block, self.count = block, 0
            # a block entered mid-way (start, restart) has too few samples to judge
            self.full = stamps[0] - block * self.block_ns <= FULL_BLOCK_PERIODS * period_ns
        self.count += len(stamps)
        self.last_stamp = int(stamps[-1])

    def reaches_block_end(self, period_ns: float) -> bool:
        """Tell whether the last sample is the raw block's last (its count can be judged)."""
        return self.block is not None and self.last_stamp is not None and \
            (self.block + 1) * self.block_ns - self.last_stamp <= FULL_BLOCK_PERIODS * period_ns

    def judge_block(self, rate: float, incidents: list[DataIncident]) -> int | None:
        """
        Judge the finished raw block's count; return its start (ns) if it is to be excluded.

        Excluded: a block off the nominal count by RATE_CHANGE (measured rate: a new rate
        is due) or RATE_TOLERANCE (given rate: ``rate_mismatch``, once per run of them).
        Blocks with a gap or entered mid-way are not judged.
        """
        assert self.block is not None, 'judged only once a raw block was entered'
        expected = self.block_duration * rate
        judged = not (self.gapped or not self.full)
        self.gapped = False
        deviation = abs(self.count - expected) / expected
        start = self.block * self.block_ns
        if self.fixed_rate is None:
            return start if judged and deviation > RATE_CHANGE else None
        wrong = judged and deviation > RATE_TOLERANCE
        if wrong and not self.active.get('rate_mismatch'):
            incidents.append(DataIncident(
                self.point, 'rate_mismatch', start,
                f'{self.count / self.block_duration:.1f} Hz measured over a block, '
                f'{self.fixed_rate:g} Hz given'))
        if judged:
            self.active['rate_mismatch'] = wrong
        return start if wrong else None

    def finish(self, incidents: list[DataIncident]) -> None:
        """End of data: a gap still waiting for its run to end is reported."""
        if self.pending_gap is not None:
            incidents.append(self.pending_gap)
            self.pending_gap = None

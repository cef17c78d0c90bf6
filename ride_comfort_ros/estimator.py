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
Rolling comfort index from a stream of stamped vertical accelerations, one carbody point.

* W_ab weighting: causal SOS filter, gravity-initialised (``weighting.WeightingFilter``).
* Blocks of ``block_duration`` (5 s, EN 12299) by **header stamp**, aligned to multiples of
  the block length so that every point shares the same block boundaries.
* EN 12299 standard method: ``N_MV = 6 a_ZP95``, the 95th percentile (numpy's linear
  interpolation) of the rms of the last ``evaluation_blocks`` (60 = 5 min) valid blocks;
  updated every block, flagged ``warming_up`` until a full evaluation period exists.
* The paper's eq. (47): ``6 Phi^-1(0.95) a_rms`` over the same window.
* Data problems (non-finite samples, out-of-order or duplicate stamps, gaps longer than
  two sample periods, a sample rate other than the configured one) are reported once per
  incident with the point and stamp, and the blocks they touch are excluded.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
import math

import numpy as np

from .comfort import comfort_class
from .spectral import gaussian_n_mv
from .weighting import WeightingFilter

NS = 1_000_000_000
GAP_PERIODS = 2.0            # a stamp step longer than this many sample periods is a gap
JITTER_ALLOWANCE = 1.1       # ... with 10 % allowance for stamp jitter
RATE_TOLERANCE = 0.02        # a block whose sample count is off by more than 2 % is wrong-rate
SETTLE_TIME = 3.0            # s after a (re)start excluded: 5 time constants of the 0.4 Hz HP


@dataclass(frozen=True)
class DataIncident:
    """A data problem on one point, reported once, with the stamp where it starts."""

    point: str
    kind: str                 # non_finite | out_of_order | duplicate | gap | rate_mismatch
    stamp_ns: int
    detail: str

    def __str__(self) -> str:
        return f'{self.point}: {self.kind} at t = {self.stamp_ns / NS:.6f} s: {self.detail}'


@dataclass(frozen=True)
class ComfortUpdate:
    """The state of one point after a completed block."""

    point: str
    stamp_ns: int                 # end of the block just completed
    block_rms: float              # m/s^2, W_ab weighted; NaN for an excluded block
    n_mv_en12299: float           # NaN until a valid block exists
    n_mv_gaussian: float
    warming_up: bool              # fewer than evaluation_blocks valid blocks in the window
    valid_blocks: int             # valid blocks in the evaluation window

    @property
    def class_en12299(self) -> str:
        return comfort_class(self.n_mv_en12299)

    @property
    def class_gaussian(self) -> str:
        return comfort_class(self.n_mv_gaussian)


def n_mv_en12299(block_rms: np.ndarray) -> float:
    """EN 12299 standard method: 6 x the 95th percentile of 5-s block rms values."""
    return 6.0 * float(np.percentile(block_rms, 95.0)) if len(block_rms) else math.nan


def n_mv_gaussian_of_blocks(block_rms: np.ndarray) -> float:
    """Eq. (47) over equal blocks: the window rms is the rms of the block rms values."""
    return gaussian_n_mv(float(np.sqrt(np.mean(np.square(block_rms))))) if len(block_rms) \
        else math.nan


@dataclass
class _Block:
    index: int
    sum_squares: float = 0.0
    count: int = 0
    excluded: bool = False


class PointEstimator:
    """
    Streaming estimator for one point: ``step(stamps_ns, acceleration) -> (updates, incidents)``.

    ``acceleration`` is the vertical specific force in m/s^2 (gravity included or not: the
    filter removes any constant). Stamps are int nanoseconds (header stamps).
    """

    def __init__(self, point: str, sample_rate: float, weighting: str = 'en12299',
                 block_duration: float = 5.0, evaluation_blocks: int = 60):
        self.point = point
        self.sample_rate = float(sample_rate)
        self.block_ns = int(round(block_duration * NS))
        self.evaluation_blocks = int(evaluation_blocks)
        self.filter = WeightingFilter(weighting, sample_rate)
        self._period_ns = NS / self.sample_rate
        self._expected_count = block_duration * self.sample_rate
        self._last_stamp: int | None = None
        self._settle_until = 0
        self._block: _Block | None = None
        self._excluded: set[int] = set()      # indices of blocks excluded before they open
        self._dropped = np.zeros(0, np.int64)  # stamps of dropped non-finite samples (recent)
        self._window: deque[float] = deque(maxlen=self.evaluation_blocks)   # valid block rms
        self.history: list[float] = []        # every valid block rms (whole-record summary)
        self._incident: dict[str, bool] = {}  # kind -> currently active
        self.blocks_seen = 0

    # -- incidents --------------------------------------------------------------------
    def _report(self, incidents: list, kind: str, stamp: int, detail: str) -> None:
        if not self._incident.get(kind):
            incidents.append(DataIncident(self.point, kind, int(stamp), detail))
        self._incident[kind] = True

    def _clear(self, kind: str) -> None:
        self._incident[kind] = False

    # -- main entry -------------------------------------------------------------------
    def step(self, stamps_ns: np.ndarray, acceleration: np.ndarray
             ) -> tuple[list[ComfortUpdate], list[DataIncident]]:
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        values = np.asarray(acceleration, dtype=float)
        updates: list[ComfortUpdate] = []
        incidents: list[DataIncident] = []
        if stamps.size == 0:
            return updates, incidents
        keep = self._screen(stamps, values, incidents)
        stamps, values = stamps[keep], values[keep]
        if stamps.size == 0:
            return updates, incidents
        # gaps: split into runs of regular samples; the filter restarts after each gap
        previous = np.concatenate([[self._last_stamp if self._last_stamp is not None
                                    else stamps[0]], stamps[:-1]])
        step = stamps - previous
        gaps = np.flatnonzero(step > GAP_PERIODS * JITTER_ALLOWANCE * self._period_ns)
        bounds = [0, *gaps.tolist(), len(stamps)]
        for start, stop in zip(bounds[:-1], bounds[1:]):
            if start in gaps:
                # a hole left by dropped NaN samples is that incident, not a second one
                i = np.searchsorted(self._dropped, previous[start], side='right')
                if not (i < len(self._dropped) and self._dropped[i] < stamps[start]):
                    self._report(incidents, 'gap', int(previous[start]),
                                 f'no samples for {step[start] / NS:.3f} s '
                                 f'(until t = {stamps[start] / NS:.6f} s)')
                self._exclude_stamp(int(previous[start]))   # the block the gap leaves
                self.filter.reset()
                self._settle_until = int(stamps[start]) + int(SETTLE_TIME * NS)
            elif start == 0 and self._last_stamp is None:
                self._settle_until = int(stamps[0]) + int(SETTLE_TIME * NS)
            if stop > start:
                if start not in gaps:
                    self._clear('gap')
                self._accumulate(stamps[start:stop], self.filter.step(values[start:stop]),
                                 updates, incidents)
        self._last_stamp = int(stamps[-1])
        return updates, incidents

    def _screen(self, stamps: np.ndarray, values: np.ndarray, incidents: list) -> np.ndarray:
        """Mask of samples to use: finite values, stamps strictly after every earlier one."""
        finite = np.isfinite(values)
        if not finite.all():
            first = int(np.flatnonzero(~finite)[0])
            self._report(incidents, 'non_finite', int(stamps[first]),
                         f'{int((~finite).sum())} NaN/inf sample(s) dropped')
            self._exclude_stamp(int(stamps[first]))
        else:
            self._clear('non_finite')
        self._dropped = np.sort(np.concatenate([self._dropped[-1:], stamps[~finite]]))
        start = self._last_stamp if self._last_stamp is not None else np.iinfo(np.int64).min
        running = np.maximum.accumulate(np.concatenate([[start], stamps]))[:-1]
        late = stamps <= running
        if late.any():
            first = int(np.flatnonzero(late)[0])
            kind = 'duplicate' if stamps[first] == running[first] else 'out_of_order'
            self._report(incidents, kind, int(stamps[first]),
                         f'{int(late.sum())} sample(s) not after the previous stamp '
                         f'({running[first] / NS:.6f} s) dropped')
            self._exclude_stamp(int(running[first]))
        else:
            self._clear('duplicate')
            self._clear('out_of_order')
        return finite & ~late

    # -- blocks -----------------------------------------------------------------------
    def _exclude_stamp(self, stamp: int) -> None:
        """Exclude the block holding ``stamp`` (open now, or opening later)."""
        index = stamp // self.block_ns
        if self._block is not None and self._block.index == index:
            self._block.excluded = True
        else:
            self._excluded.add(index)

    def _accumulate(self, stamps: np.ndarray, weighted: np.ndarray, updates: list,
                    incidents: list) -> None:
        index = stamps // self.block_ns
        settling = stamps < self._settle_until
        cuts = np.flatnonzero(np.diff(index)) + 1
        for lo, hi in zip([0, *cuts.tolist()], [*cuts.tolist(), len(stamps)]):
            b = int(index[lo])
            if self._block is None or self._block.index != b:
                self._close(updates, incidents)
                self._block = _Block(b, excluded=b in self._excluded)
                self._excluded = {i for i in self._excluded if i > b}
            if settling[lo:hi].any():
                self._block.excluded = True
            self._block.sum_squares += float(np.dot(weighted[lo:hi], weighted[lo:hi]))
            self._block.count += hi - lo

    def _close(self, updates: list, incidents: list) -> None:
        block = self._block
        if block is None:
            return
        self._block = None
        self.blocks_seen += 1
        end = (block.index + 1) * self.block_ns
        valid = not block.excluded
        if valid and abs(block.count - self._expected_count) > \
                RATE_TOLERANCE * self._expected_count:
            valid = False
            rate = block.count * NS / self.block_ns
            self._report(incidents, 'rate_mismatch', block.index * self.block_ns,
                         f'{rate:.1f} Hz measured over a block, {self.sample_rate:g} Hz '
                         'configured')
        elif valid:
            self._clear('rate_mismatch')
        rms = math.sqrt(block.sum_squares / block.count) if valid and block.count else math.nan
        if valid:
            self._window.append(rms)
            self.history.append(rms)
        window = np.fromiter(self._window, float)
        updates.append(ComfortUpdate(
            point=self.point, stamp_ns=end, block_rms=rms,
            n_mv_en12299=n_mv_en12299(window), n_mv_gaussian=n_mv_gaussian_of_blocks(window),
            warming_up=len(window) < self.evaluation_blocks, valid_blocks=len(window)))

    def finish(self) -> list[ComfortUpdate]:
        """End of data: a block still open is incomplete and is not counted."""
        self._block = None
        return []

    def record_summary(self) -> dict[str, float]:
        """Whole-record values over every valid block (what ``replay --json`` reports)."""
        blocks = np.asarray(self.history)
        return {'n_mv_en12299': n_mv_en12299(blocks),
                'n_mv_gaussian': n_mv_gaussian_of_blocks(blocks),
                'valid_blocks': int(len(blocks))}


@dataclass
class ComfortMonitor:
    """Any number of points, each with its own estimator; one point's problems stay its own."""

    points: list[str]
    sample_rate: float
    weighting: str = 'en12299'
    block_duration: float = 5.0
    evaluation_blocks: int = 60
    estimators: dict[str, PointEstimator] = field(init=False)

    def __post_init__(self) -> None:
        self.estimators = {p: PointEstimator(p, self.sample_rate, self.weighting,
                                             self.block_duration, self.evaluation_blocks)
                           for p in self.points}

    def step(self, point: str, stamps_ns: np.ndarray, acceleration: np.ndarray
             ) -> tuple[list[ComfortUpdate], list[DataIncident]]:
        return self.estimators[point].step(stamps_ns, acceleration)


class BlockCollator:
    """
    Groups per-point updates by block, so one comfort message carries every point.

    A block is released when every point has reported it, or when a later block has
    started (a silent point must not hold the others back); a released message carries
    each point's latest update.
    """

    def __init__(self, points: list[str]):
        self.points = list(points)
        self._latest: dict[str, ComfortUpdate] = {}
        self._pending: dict[int, dict[str, ComfortUpdate]] = {}

    def add(self, updates: list[ComfortUpdate]) -> list[tuple[int, list[ComfortUpdate]]]:
        for u in updates:
            self._pending.setdefault(u.stamp_ns, {})[u.point] = u
        newest = max(self._pending, default=None)
        ready = [s for s in sorted(self._pending)
                 if len(self._pending[s]) == len(self.points) or s != newest]
        return [self._release(s) for s in ready]

    def flush(self) -> list[tuple[int, list[ComfortUpdate]]]:
        return [self._release(s) for s in sorted(self._pending)]

    def _release(self, stamp: int) -> tuple[int, list[ComfortUpdate]]:
        self._latest.update(self._pending.pop(stamp))
        return stamp, [self._latest[p] for p in self.points if p in self._latest]

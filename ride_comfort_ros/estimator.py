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
        self._active: dict[str, bool] = {}    # incident kind -> its run is still going

    # -- incidents --------------------------------------------------------------------
    def _run_starts(self, kind: str, mask: np.ndarray) -> np.ndarray:
        """
        Find where runs of True in ``mask`` start: one incident per run.

        A run that continues one from the previous chunk is the same incident, so the
        answer does not depend on how the data are chunked.
        """
        before = np.concatenate([[self._active.get(kind, False)], mask[:-1]])
        self._active[kind] = bool(mask[-1]) if len(mask) else self._active.get(kind, False)
        return np.flatnonzero(mask & ~before)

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
        if self._last_stamp is None:
            self._settle_until = int(stamps[0]) + int(SETTLE_TIME * NS)
        previous = np.concatenate([[self._last_stamp if self._last_stamp is not None
                                    else stamps[0]], stamps[:-1]])
        step = stamps - previous
        threshold = GAP_PERIODS * JITTER_ALLOWANCE * self._period_ns
        self._last_stamp = int(stamps[-1])
        if len(step) >= 5 and np.median(step) > threshold:
            # samples arrive too slowly everywhere: a wrong sample rate, not a row of gaps
            if not self._active.get('slow_rate'):
                rate = NS / float(np.median(step))
                incidents.append(DataIncident(
                    self.point, 'rate_mismatch', int(stamps[0]),
                    f'{rate:.1f} Hz from the stamps, {self.sample_rate:g} Hz configured'))
            self._active['slow_rate'] = True
            self._exclude_stamps(stamps)
            self._accumulate(stamps, self.filter.step(values), updates, incidents)
            return updates, incidents
        self._active['slow_rate'] = False
        gap = step > threshold
        # a hole left by dropped NaN samples is that incident, not a second one
        i = np.searchsorted(self._dropped, previous, side='right')
        explained = (i < len(self._dropped)) & \
            (self._dropped[np.minimum(i, len(self._dropped) - 1)] < stamps) \
            if len(self._dropped) else np.zeros(len(stamps), bool)
        for k in self._run_starts('gap', gap & ~explained):
            incidents.append(DataIncident(
                self.point, 'gap', int(previous[k]), f'no samples for {step[k] / NS:.3f} s '
                f'(until t = {stamps[k] / NS:.6f} s)'))
        gaps = np.flatnonzero(gap)
        bounds = [0, *gaps.tolist(), len(stamps)]
        for lo, hi in zip(bounds[:-1], bounds[1:]):
            if lo in gaps:   # the filter restarts after a gap; the blocks it touches go
                self._exclude_stamp(int(previous[lo]))
                self.filter.reset()
                self._settle_until = int(stamps[lo]) + int(SETTLE_TIME * NS)
            if hi > lo:
                self._accumulate(stamps[lo:hi], self.filter.step(values[lo:hi]), updates,
                                 incidents)
        return updates, incidents

    def _screen(self, stamps: np.ndarray, values: np.ndarray, incidents: list) -> np.ndarray:
        """Mask of samples to use: finite values, stamps strictly after every earlier one."""
        bad = ~np.isfinite(values)
        for start in self._run_starts('non_finite', bad):
            stop = start + int(np.argmin(bad[start:])) if not bad[start:].all() \
                else len(bad)
            incidents.append(DataIncident(self.point, 'non_finite', int(stamps[start]),
                                          f'{stop - start} NaN/inf sample(s) dropped'))
        self._exclude_stamps(stamps[bad])
        self._dropped = np.sort(np.concatenate([self._dropped[-1:], stamps[bad]]))
        start = self._last_stamp if self._last_stamp is not None else np.iinfo(np.int64).min
        running = np.maximum.accumulate(np.concatenate([[start], stamps]))[:-1]
        late = (stamps <= running) & ~bad
        for k in self._run_starts('late', late):
            kind = 'duplicate' if stamps[k] == running[k] else 'out_of_order'
            stop = k + int(np.argmin(late[k:])) if not late[k:].all() else len(late)
            incidents.append(DataIncident(
                self.point, kind, int(stamps[k]), f'{stop - k} sample(s) not after the '
                f'previous stamp ({running[k] / NS:.6f} s) dropped'))
        self._exclude_stamps(running[late])
        return ~bad & ~late

    # -- blocks -----------------------------------------------------------------------
    def _exclude_stamp(self, stamp: int) -> None:
        """Exclude the block holding ``stamp`` (open now, or opening later)."""
        index = stamp // self.block_ns
        if self._block is not None and self._block.index == index:
            self._block.excluded = True
        else:
            self._excluded.add(index)

    def _exclude_stamps(self, stamps: np.ndarray) -> None:
        for index in np.unique(stamps // self.block_ns):
            self._exclude_stamp(int(index) * self.block_ns)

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
        end = (block.index + 1) * self.block_ns
        valid = not block.excluded
        wrong_rate = valid and abs(block.count - self._expected_count) > \
            RATE_TOLERANCE * self._expected_count
        if wrong_rate:
            valid = False
            if not self._active.get('rate_mismatch'):
                rate = block.count * NS / self.block_ns
                incidents.append(DataIncident(
                    self.point, 'rate_mismatch', block.index * self.block_ns,
                    f'{rate:.1f} Hz measured over a block, {self.sample_rate:g} Hz configured'))
        if not block.excluded:
            self._active['rate_mismatch'] = wrong_rate
        rms = math.sqrt(block.sum_squares / block.count) if valid and block.count else math.nan
        if valid:
            self._window.append(rms)
            self.history.append(rms)
        window = np.fromiter(self._window, float)
        updates.append(ComfortUpdate(
            point=self.point, stamp_ns=end, block_rms=rms,
            n_mv_en12299=n_mv_en12299(window), n_mv_gaussian=n_mv_gaussian_of_blocks(window),
            warming_up=len(window) < self.evaluation_blocks, valid_blocks=len(window)))

    def finish(self) -> tuple[list[ComfortUpdate], list[DataIncident]]:
        """
        End of data: close the open block if its data reach its end, else drop it.

        A block closes when a sample of the next block arrives, so without this the last
        complete block of a record would never count.
        """
        updates: list[ComfortUpdate] = []
        incidents: list[DataIncident] = []
        block = self._block
        if block is not None and self._last_stamp is not None and \
                (block.index + 1) * self.block_ns - self._last_stamp <= 1.5 * self._period_ns:
            self._close(updates, incidents)
        self._block = None
        return updates, incidents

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

    def finish(self) -> tuple[list[ComfortUpdate], list[DataIncident]]:
        """End of data on every point (see ``PointEstimator.finish``)."""
        updates: list[ComfortUpdate] = []
        incidents: list[DataIncident] = []
        for estimator in self.estimators.values():
            u, i = estimator.finish()
            updates += u
            incidents += i
        return updates, incidents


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
        self._released = -1       # stamp of the newest released block

    def add(self, updates: list[ComfortUpdate]) -> list[tuple[int, list[ComfortUpdate]]]:
        for u in updates:
            if u.stamp_ns <= self._released:   # too late for its block: a later one shows it
                if u.stamp_ns >= self._latest.get(u.point, u).stamp_ns:
                    self._latest[u.point] = u
                continue
            self._pending.setdefault(u.stamp_ns, {})[u.point] = u
        newest = max(self._pending, default=None)
        ready = [s for s in sorted(self._pending)
                 if len(self._pending[s]) == len(self.points) or s != newest]
        return [self._release(s) for s in ready]

    def flush(self) -> list[tuple[int, list[ComfortUpdate]]]:
        return [self._release(s) for s in sorted(self._pending)]

    def _release(self, stamp: int) -> tuple[int, list[ComfortUpdate]]:
        self._latest.update(self._pending.pop(stamp))
        self._released = max(self._released, stamp)
        return stamp, [self._latest[p] for p in self.points if p in self._latest]

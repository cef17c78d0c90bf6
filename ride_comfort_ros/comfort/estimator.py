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
Rolling comfort of one carbody point from its stamped three-axis specific force.

Per point, in order:

* **Screening**: non-finite samples and stamps not after every earlier one are dropped and
  reported.
* **Sample rate**: given, or measured from the first ``RATE_WINDOW`` s of stamps
  (``sampling.measure_rate``); the weightings are designed for it (``rate_assessment``
  refuses rates where they leave ISO 8041's tolerance and warns above 2 %). In auto mode a
  5-s block whose sample count is more than 5 % off the nominal rate, or SLOW_STEPS gap
  steps in a row, starts a new measurement (``rate_change``, reported once).
* **Units and gravity** (``specific_force``): from the magnitude of the median specific
  force over the mounting window (``RATE_WINDOW`` with a given mounting): m/s^2 or g
  (scaled), or no value where it is neither, or where gravity is missing and the mounting
  was to come from it (``refusal``); the point then drops every sample.
* **Resampling** onto a uniform grid at the nominal rate (``sampling.UniformResampler``).
* **Mounting**: a constant rotation into the carbody frame, given or estimated from the
  median specific force of the first ``MOUNTING_WINDOW`` s (``mounting``), then frozen.
* **Weighting**: W_d on x and y, W_ab on z (``weighting.WeightingFilter``), causal.
* **Blocks** of ``block_duration`` (5 s) by stamp, aligned to multiples of the block length
  so that every point shares the same boundaries; per axis the 95th percentile (numpy's
  linear interpolation) of the last ``evaluation_blocks`` (60 = 5 min) valid block rms
  values: ``N_MV = 6 sqrt(a_XP95^2 + a_YP95^2 + a_ZP95^2)`` (EN 12299 standard method),
  ``6 a_ZP95`` (its vertical part) and the paper's eq. (47) over the same window (vertical).
* **Continuous comfort** Cc_x, Cc_y, Cc_z: rms over the last 5 s, every whole second.
* Stages, each a module of its own: intake is ``screening`` (NaN, late and duplicate
  samples), ``jumps`` (a new timeline), ``rate_window`` (samples held while the rate, units
  and mounting are measured), ``sensor_frame`` (units and mounting) and ``continuity``
  (gaps, slowness, block counts); then ``evaluation``: ``carbody`` (resampling, rotation,
  weighting, spectra), ``blocks`` (block rms, N_MV), ``continuous`` (Cc), ``history``
  (whole record, periods). ``PointEstimator`` composes them.
* Data problems (non-finite samples, out-of-order or duplicate stamps, gaps longer than
  two sample periods, a rate other than the given one, a rate change) are reported once
  per incident with the point and stamp, and the blocks they touch are excluded.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np

from .carbody import SETTLE_TIME
from .continuity import Continuity, GAP_PERIODS, JITTER_ALLOWANCE, SLOW_STEPS
from .continuous import CC_STEP
from .evaluation import Evaluation
from .history import comfort_of_blocks
from .indices import a_p95, n_mv_en12299, n_mv_gaussian_of_blocks, n_mv_vertical_en12299
from .jumps import JumpDetector, time_jump
from .mounting import Mounting, MountingSpec
from .rate_window import MOUNTING_WINDOW, RATE_CHANGE, rate_change, RATE_WINDOW, RateWindow
from .results import ComfortUpdate, ContinuousComfort, DataIncident, StepResult, triple
from .sampling import measure_rate, NS
from .screening import Screening
from .sensor_frame import SensorFrame
from .specific_force import ForceUnits
from .spectra import WelchSpectrum
from .standstill import Judge
from .weighting import rate_assessment

# the estimator's names, where its users import them from (one definition each, above)
__all__ = ['a_p95', 'BlockCollator', 'CC_STEP', 'comfort_of_blocks', 'ComfortMonitor',
           'ComfortUpdate', 'ContinuousComfort', 'DataIncident', 'GAP_PERIODS',
           'JITTER_ALLOWANCE', 'MOUNTING_WINDOW', 'n_mv_en12299', 'n_mv_gaussian_of_blocks',
           'n_mv_vertical_en12299', 'NS', 'PointEstimator', 'RATE_CHANGE', 'RATE_WINDOW',
           'SETTLE_TIME', 'SLOW_STEPS', 'StepResult', 'triple']


class PointEstimator:
    """
    Streaming estimator for one point: ``step(stamps_ns, force) -> StepResult``.

    ``force`` is the specific force in the sensor frame, (n, 3) in m/s^2 (gravity included
    or not: the weightings remove any constant); a 1-D array is taken as z alone. Stamps
    are int nanoseconds (header stamps). ``sample_rate`` None measures it from the stamps;
    ``mounting`` None is ``auto`` with yaw 0. ``units``: 'auto' (m/s^2 or g, read off the
    median |f|), 'm/s2' or 'g'. ``backrest``: the point is a seat's backrest sensor, its
    x weighted with W_c (N_VA's a_XD) instead of W_d. ``methods`` False leaves out the
    ISO 2631 and Sperling weightings (their values are NaN): the baseline of
    ``bench/bench_methods.py``. ``judge`` (``standstill``): says whether the vehicle ran
    over each block; a block waits for its verdict (``release``), and only a running one
    counts. None: every block counts when it closes.
    """

    def __init__(self, point: str, sample_rate: float | None = None,
                 weighting: str = 'en12299', block_duration: float = 5.0,
                 evaluation_blocks: int = 60, mounting: MountingSpec | None = None,
                 mounting_window: float = MOUNTING_WINDOW, rate_window: float = RATE_WINDOW,
                 spectrum_segment: float | None = None, units: str = 'auto',
                 backrest: bool = False, methods: bool = True, judge: Judge | None = None):
        self.point = point
        self.methods = bool(methods)         # False: N_MV and Cc only (the others NaN)
        self.backrest = bool(backrest)       # a seat's backrest sensor: W_c on x
        self.weighting = weighting
        self.fixed_rate = float(sample_rate) if sample_rate is not None else None
        self.block_duration = float(block_duration)
        self.evaluation_blocks = int(evaluation_blocks)
        self._eval = Evaluation(point, block_duration, evaluation_blocks, spectrum_segment,
                                judge)
        self.block_ns = self._eval.blocks.bins.width
        self.history = self._eval.blocks.history
        self.spectra = self._eval.stream.spectra
        self._frame = SensorFrame(mounting, units)
        self.mounting_spec, self.units = self._frame.spec, units
        self._eval.stream.rotation = self.mounting.matrix() if self.mounting else None
        self.refusal = ''                          # why this point has no value ('' : none)
        self.rate: float | None = None             # nominal rate in use (Hz)
        self.rates: list[float] = []               # every rate used, in order
        self.notes: list[str] = []                 # warnings that are not incidents
        self._window = RateWindow(rate_window, mounting_window, self.fixed_rate is None)
        self._screening = Screening(point)
        self._start_timeline()
        if self.fixed_rate is not None:
            self._set_rate(self.fixed_rate)
            if self._frame.known:
                self._window.held = None

    @property
    def mounting(self) -> Mounting | None:
        return self._frame.mounting

    @property
    def force_units(self) -> ForceUnits | None:
        return self._frame.force_units

    def _start_timeline(self) -> None:
        """Set everything that depends on where the stamps are (at the start, after a jump)."""
        self._screening.new_timeline()
        self._jumps = JumpDetector()
        self._continuity = Continuity(self.point, self.block_ns, self.block_duration,
                                      self.fixed_rate)
        self._eval.new_timeline()

    def _set_rate(self, rate: float) -> None:
        """Design the weightings for ``rate`` (RateError outside ISO 8041's tolerance)."""
        _, warning = rate_assessment(self.weighting, rate)
        if warning and f'{self.point}: {warning}' not in self.notes:
            self.notes.append(f'{self.point}: {warning}')
        self.rate = float(rate)
        if rate not in self.rates:
            self.rates.append(float(rate))
        self._eval.stream.design(self.weighting, rate, self.backrest, self.methods)

    @property
    def _known_rate(self) -> float:
        """Return the nominal rate (Hz), on the paths where it is known."""
        assert self.rate is not None, 'a rate is measured or given before samples run'
        return self.rate

    def warm_up(self) -> str:
        """Say what the point waits for before its first block (for diagnostics)."""
        return self._window.waiting_for(self.rate, self.mounting is not None,
                                        self.force_units is not None) or (
            f'filters settling ({SETTLE_TIME:g} s), then the first '
            f'{self.block_duration:g}-s block')

    # -- the measuring window ---------------------------------------------------------
    def _need(self) -> int:
        return self._window.need(self.rate, self.mounting is not None,
                                 self.force_units is not None)

    def _wait(self, stamps: np.ndarray, values: np.ndarray, out: StepResult) -> None:
        """Hold samples for a measurement; measure and run them once the window is full."""
        self._window.hold(stamps, values)
        if self._window.span() >= self._need():
            self._release(out)

    def _measure_again(self, stamps: np.ndarray, values: np.ndarray, out: StepResult) -> None:
        """Measure a new rate from ``stamps[0]`` on: block counts start afresh, then wait."""
        self._continuity.block = None
        self._window.remeasure = True
        self._wait(stamps, values, out)

    def _release(self, out: StepResult, final: bool = False) -> None:
        """Measure what is pending (rate, units, mounting) and run the held samples."""
        taken = self._window.take()
        if taken is None:
            return
        t, f = taken
        # measure on the window's samples only, so that chunking cannot change the result
        window = t < t[0] + self._need()
        if self._window.wants_rate(self.rate):
            rate = measure_rate(t[window])
            if not math.isfinite(rate):
                if self._window.cut_sparse(self.point, t, f, final, out.incidents) and \
                        self._window.span() >= self._need():
                    self._release(out)
                return
            change = rate_change(self.point, int(t[0]), rate, self.rate)
            if change is not None:
                out.incidents.append(change)
            if rate != self.rate:
                self._set_rate(rate)
            self._window.remeasure = False
        settled = self._frame.settle(f, window, self.notes, self.point)
        if settled is None:
            assert self.force_units is not None, 'a refusal comes from the units'
            self._refuse(self.force_units.refusal)
            return
        self._eval.stream.rotation = self.mounting.matrix() if self.mounting else None
        self._run(t, settled, out)

    # -- main entry -------------------------------------------------------------------
    def step(self, stamps_ns: np.ndarray, force: np.ndarray) -> StepResult:
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        values = np.asarray(force, dtype=float)
        if values.ndim == 1:
            values = np.stack([np.zeros_like(values), np.zeros_like(values), values], axis=1)
        out = StepResult([], [], [])
        if stamps.size == 0 or self.refusal:
            return out
        values = self._frame.scaled(values)
        finite = np.isfinite(values).all(axis=1)
        running = self._screening.newest_before(stamps, finite)
        late = finite & (stamps <= running)
        jump = self._jumps.find(stamps, finite, late)
        if jump is not None:        # the old timeline up to the jump, then the new one
            out.extend(self.step(stamps[:jump], values[:jump]))
            self._reanchor(int(stamps[jump]), out)
            out.extend(self.step(stamps[jump:], values[jump:]))
            return out
        keep, dropped = self._screening.screen(stamps, finite, running, late,
                                               self._continuity.last_stamp, out.incidents)
        for excluded in dropped:        # the blocks dropped samples leave short
            self._eval.exclude_stamps(excluded)
        stamps, values = stamps[keep], values[keep]
        if stamps.size == 0:
            return out
        if self._window.measuring:      # measuring: held until the window is full
            self._window.add(stamps, values)
            if self._window.span() >= self._need():
                self._release(out)
            return out
        self._run(stamps, values, out)
        return out

    def _refuse(self, reason: str) -> None:
        """Give this point no value from here on (its data break an assumption)."""
        self.refusal = reason
        self._window.held = None
        self.notes.append(f'{self.point}: no value: {reason}')

    def _reanchor(self, stamp: int, out: StepResult) -> None:
        """Start a new timeline at ``stamp``: time state afresh, rate/mounting/window kept."""
        dropped = self._screening.take_late_run()
        jumped_from = self._screening.screened
        assert jumped_from is not None, 'a jump is from an accepted sample'
        self._eval.end_segment(self.rate, out)
        if self._window.measuring:
            self._window.held = []      # measure on the new timeline
        # a pending gap (to a stray stamp ahead) was the jump itself: it goes with the rest
        self._start_timeline()
        out.incidents.append(time_jump(self.point, jumped_from, stamp, dropped))

    # -- the rate-known path ----------------------------------------------------------
    def _run(self, stamps: np.ndarray, values: np.ndarray, out: StepResult) -> None:
        """Run samples of known rate and mounting: gaps, raw block counts, then the chain."""
        c, period_ns = self._continuity, NS / self._known_rate
        s = c.steps(stamps, period_ns)
        k = c.slowness(s, out.incidents)
        if k is not None:           # slower samples: a new rate, measured anew from here
            if k:
                self._run(stamps[:k], values[:k], out)
            c.pending_gap, c.gap_run = None, 0      # the run's first step was slowness
            # (the slower samples before it made one-sample segments, which give nothing)
            self._eval.restart(int(stamps[k]) - 1, self._known_rate, out)
            self._measure_again(stamps[k:], values[k:], out)
            return
        # a hole left by dropped NaN samples is that incident, not a second one
        c.report_gaps(s, s.gap & ~self._screening.explained(s.previous, stamps), out.incidents)
        for lo, hi in c.pieces(stamps, s.gap):
            if s.gap[lo]:   # the chain restarts after a gap; the blocks it touches go
                self._eval.restart(int(s.previous[lo]), self._known_rate, out)
                c.gapped = True
            if c.leaves_block(int(stamps[lo])) and self._raw_block_done(out, int(stamps[lo])):
                self._measure_again(stamps[lo:], values[lo:], out)
                return
            c.count_piece(stamps[lo:hi], period_ns)
            self._eval.run(stamps[lo:hi], values[lo:hi], self._known_rate, out)

    def _raw_block_done(self, out: StepResult, next_stamp: int | None) -> bool:
        """
        Judge the finished raw block's count; True if a new rate must be measured.

        ``next_stamp`` None: the end of data (the block is judged, nothing restarts).
        """
        start = self._continuity.judge_block(self._known_rate, out.incidents)
        if start is None:
            return False
        self._eval.blocks.bins.exclude(start)       # the block only: its Cc seconds count
        if self.fixed_rate is not None or next_stamp is None:
            return False
        self._eval.restart(next_stamp - 1, self._known_rate, out)
        return True

    def finish(self) -> StepResult:
        """
        End of data: run what waits, flush the resampler, close the last block if complete.

        What waits for a measurement is measured with what there is; the open block (and
        second) counts if its data reach its end, else it is dropped.

        A block closes when a sample of the next block arrives, so without this the last
        complete block of a record would never count.
        """
        out = StepResult([], [], [])
        out.incidents.extend(self._screening.finish())   # runs of dropped samples still open
        while self._window.measuring:            # a release may find a rate change
            self._release(out, final=True)
        self._continuity.finish(out.incidents)
        if self.rate is not None and self._continuity.reaches_block_end(NS / self.rate):
            self._raw_block_done(out, None)      # the last block's count is judged too
        self._eval.finish(self._continuity.last_stamp, self.rate, out)
        return out

    def release(self, final: bool = False) -> StepResult:
        """Return the updates of the blocks the judge has decided since (all when ``final``)."""
        out = StepResult([], [], [])
        self._eval.blocks.release(out.updates, final)
        return out

    def take_spectrum(self) -> WelchSpectrum | None:
        """Return the spectrum measured since the last take, at the rate in use."""
        spectrum = self._eval.stream.spectrum
        return spectrum.take() if spectrum is not None else None

    def record_summary(self) -> dict:
        """Whole-record values over every valid block (what ``replay --json`` reports)."""
        return {**self.history.summary(),
                'sample_rate': self.rate if self.rate is not None else math.nan,
                'mounting': self.mounting.as_dict() if self.mounting else None}

    def first_valid_block_start(self) -> int | None:
        """Stamp (ns) where this point's first valid block began; None without one."""
        return self.history.first_valid_block_start()

    def periods(self, origin_ns: int) -> list[dict]:
        """Return the values of every evaluation period (``BlockHistory.periods``)."""
        return self.history.periods(origin_ns)


@dataclass
class ComfortMonitor:
    """Any number of points, each with its own estimator; one point's problems stay its own."""

    points: list[str]
    sample_rate: float | None = None              # None: measured per point from its stamps
    weighting: str = 'en12299'
    block_duration: float = 5.0
    evaluation_blocks: int = 60
    mountings: dict[str, MountingSpec] = field(default_factory=dict)   # absent: auto
    spectrum_segment: float | None = None         # s; None: no measured spectra
    units: str = 'auto'                           # of the samples: auto, m/s2 or g
    methods: bool = True                          # False: no ISO 2631 / Sperling values
    backrests: frozenset[str] = frozenset()       # seats' backrest points: W_c on x
    judge: Judge | None = None                    # whether the vehicle ran (None: always)
    estimators: dict[str, PointEstimator] = field(init=False)

    def __post_init__(self) -> None:
        self.estimators = {p: PointEstimator(p, self.sample_rate, self.weighting,
                                             self.block_duration, self.evaluation_blocks,
                                             self.mountings.get(p),
                                             spectrum_segment=self.spectrum_segment,
                                             units=self.units,
                                             backrest=p in self.backrests,
                                             methods=self.methods, judge=self.judge)
                           for p in self.points}

    def step(self, point: str, stamps_ns: np.ndarray, force: np.ndarray) -> StepResult:
        if self.judge is not None and len(stamps_ns):
            self.judge.seen(int(np.max(stamps_ns)))
        return self.estimators[point].step(stamps_ns, force)

    def histories(self) -> dict:
        """Point -> its ``BlockHistory`` (every closed block: what ``PeriodStream`` reads)."""
        return {p: est.history for p, est in self.estimators.items()}

    def release(self, final: bool = False) -> StepResult:
        """Return the updates of blocks the judge has decided since (after new speed data)."""
        out = StepResult([], [], [])
        for estimator in self.estimators.values():
            out.extend(estimator.release(final))
        return out

    def finish(self) -> StepResult:
        """
        End of data on every point (see ``PointEstimator.finish``), then every verdict.

        The judge decides the blocks still waiting once every point has closed its last
        (the vibration rule compares the points' whole records).
        """
        out = StepResult([], [], [])
        for estimator in self.estimators.values():
            out.extend(estimator.finish())
        out.extend(self.release(final=True))
        return out


class BlockCollator:
    """
    Groups per-point updates by block, so one comfort message carries every point.

    A released message carries, for its stamp, only the updates of that stamp: a value is
    never published under another block's stamp, and each (stamp, point) exactly once.

    Each point keeps its own watermark (its newest stamp). A block is released when every
    point has reported it, has moved past it, or is more than one ``step`` (s) behind it
    (silent or stalled), and at the latest when a point that reported it reports the next
    block: a point that stops, or whose clock runs ahead, cannot hold the others back, and
    one lagging by less than a block is waited for, for one block at most. An update that
    comes after its block was released goes out in a message of its own, with its own
    stamp (a later message, an earlier stamp); a second update of a (stamp, point) already
    released is dropped (the estimator closes each block once).
    """

    RELEASED_KEPT = 1024          # blocks remembered as released (85 min of 5-s blocks)

    def __init__(self, points: list[str], step: float = 5.0):
        self.points = list(points)
        self.step_ns = int(round(step * NS))
        self._pending: dict[int, dict[str, ComfortUpdate]] = {}
        self._newest: dict[str, int] = {}
        # stamp -> the points released under it; insertion-ordered, bounded
        self._released: dict[int, set[str]] = {}

    def add(self, updates: list) -> list[tuple[int, list]]:
        """Take updates; return the messages now complete: (stamp, that stamp's updates)."""
        late: dict[int, dict[str, ComfortUpdate]] = {}
        for u in updates:
            self._newest[u.point] = max(self._newest.get(u.point, u.stamp_ns), u.stamp_ns)
            released = self._released.get(u.stamp_ns)
            if released is None:
                self._pending.setdefault(u.stamp_ns, {})[u.point] = u
            elif u.point not in released:   # too late for its block: a message of its own
                late.setdefault(u.stamp_ns, {})[u.point] = u
        out = [self._release(s, late.pop(s)) for s in sorted(late)]
        out += [self._release(s, self._pending.pop(s)) for s in sorted(self._pending)
                if self._ready(s)]
        return sorted(out, key=lambda m: m[0])

    def _ready(self, stamp: int) -> bool:
        reported = self._pending[stamp]
        if max(self._newest[q] for q in reported) >= stamp + self.step_ns:
            return True         # a point that reported it is a block further: wait no more
        for p in self.points:
            newest = self._newest.get(p)
            if p in reported or newest is None:
                continue
            if stamp - self.step_ns <= newest < stamp:      # just behind: it will come
                return False
        return True

    def flush(self) -> list[tuple[int, list]]:
        """Release every block still waiting (end of data)."""
        return [self._release(s, self._pending.pop(s)) for s in sorted(self._pending)]

    def _release(self, stamp: int, block: dict[str, ComfortUpdate]) -> tuple[int, list]:
        self._released.setdefault(stamp, set()).update(block)
        if len(self._released) > self.RELEASED_KEPT:
            del self._released[next(iter(self._released))]
        return stamp, [block[p] for p in self.points if p in block]

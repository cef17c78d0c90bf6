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
Which clock stamps a sample: the message's header stamp, or when it was recorded.

The estimator takes its sample times from ``header.stamp``: the sensor's own clock, free of
transport delays. Some drivers leave it empty (all zero) or fill it with something that
does not advance; every sample is then a duplicate and nothing can be evaluated. The time
the message was recorded (a bag's log time; live, the receive time) is the fallback: it
carries the transport's jitter and bursts, which the resampler absorbs.

``auto`` decides per topic on its first ``DECIDE_MESSAGES`` messages (held until then, so
the choice, and every sample after it, is the same however the messages are chunked).

A recording clock lags the sample by a delay that varies: jitter, and bursts where a driver
or a bridge sends 20 ms or more of samples at once, all logged within a millisecond. Taken
as they are, such times are duplicates and a wrong rate. The sensor samples at a constant
period, so ``LogClock`` puts each run of messages on a line ``a + b k`` (message index k)
below every log time (no sample arrives before it is taken) and touching the earliest
arrivals: the lower envelope. Runs end at gaps (a silence far longer than the bursts).
"""

from __future__ import annotations

import numpy as np

STAMPS = ('auto', 'header', 'log')
DECIDE_MESSAGES = 200        # 0.4 s at 500 Hz, 2 s at 100 Hz
INCREASING = 0.5             # fewer steps forward than this: the stamps carry no time
GROUP = 1000                 # log times are put on a line this many messages at a time
SPAN = 50                    # messages whose period is the median (longer than a burst)
EDGE = 50                    # messages per piece whose earliest arrival is on the envelope
GAP_FACTOR = 3.0             # a step this many times the 99th percentile step is a gap


def regular_times(log: np.ndarray) -> np.ndarray:
    """
    Put log times (ns, one topic, in order) on lines: the samples' times at a constant rate.

    The period is the median over SPAN-message spans (bursts shorter than that average
    out); a step longer than GAP_FACTOR times the 99th percentile step and ten periods is
    a gap, and each run between gaps gets its own line (``_envelope``). Runs shorter than
    2 EDGE messages keep their log times.
    """
    log = np.asarray(log, dtype=np.int64)
    n = len(log)
    if n < 2 * EDGE:
        return log
    steps = np.diff(log)
    span = min(SPAN, n - 1)
    period = float(np.median(log[span:] - log[:-span])) / span
    limit = GAP_FACTOR * max(float(np.percentile(steps, 99)), 10.0 * period)
    bounds = [0, *(np.flatnonzero(steps > limit) + 1).tolist(), n]
    out = log.copy()
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        if hi - lo >= 2 * EDGE:
            out[lo:hi] = _envelope(log[lo:hi], period)
    return out


def _envelope(log: np.ndarray, period: float) -> np.ndarray:
    """
    Return the lower-envelope line of one gapless run of log times (see ``regular_times``).

    The earliest arrival in each EDGE-message piece (the least delay there), a straight
    line through those by least squares, lowered until no sample lies below it.
    """
    k = np.arange(len(log), dtype=float)
    lag = (log - log[0]) - period * k       # delay plus a constant, on the rough period
    pieces = len(log) // EDGE
    picks = np.array([p * EDGE + int(np.argmin(lag[p * EDGE:(p + 1) * EDGE]))
                      for p in range(pieces)])
    slope, _ = np.polyfit(k[picks], lag[picks], 1)
    line = (period + slope) * k
    return log[0] + np.round(line + np.min((log - log[0]) - line)).astype(np.int64)


NONE = (np.zeros(0, np.int64), np.zeros((0, 3)))     # no stamps, no samples


class _Held:
    """Messages held in order (stamp arrays and samples, a row each) until taken whole."""

    def __init__(self):
        self._parts: list[tuple[np.ndarray, ...]] = []
        self.count = 0

    def add(self, *columns: np.ndarray) -> None:
        self._parts.append(columns)
        self.count += len(columns[0])

    def take(self) -> tuple[np.ndarray, ...]:
        columns = tuple(np.concatenate(c) for c in zip(*self._parts))
        self._parts, self.count = [], 0
        return columns


class LogClock:
    """``regular_times`` streamed: GROUP messages at a time, the rest at ``finish``."""

    def __init__(self):
        self._held = _Held()

    def add(self, log: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self._held.add(np.asarray(log, np.int64), values)
        if self._held.count < GROUP:
            return NONE
        log, values = self._held.take()
        whole = len(log) // GROUP * GROUP
        self._held.add(log[whole:], values[whole:])
        times = [regular_times(log[g:g + GROUP]) for g in range(0, whole, GROUP)]
        return np.concatenate(times), values[:whole]

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        if not self._held.count:
            return NONE
        log, values = self._held.take()
        return regular_times(log), values


def header_problem(header: np.ndarray) -> str:
    """Return why header stamps (ns) cannot time the samples, or '' if they can."""
    header = np.asarray(header, dtype=np.int64)
    if len(header) < 2:
        return ''
    if (header == header[0]).all():
        return 'all zero' if header[0] == 0 else f'all equal ({header[0] / 1e9:.6f} s)'
    forward = float(np.mean(np.diff(header) > 0))
    if forward < INCREASING:
        return f'only {forward:.0%} of them after the one before'
    return ''


class StampChoice:
    """
    One topic's stamps: ``add(header, log, values) -> (stamps, values)``, then ``finish()``.

    ``mode`` 'header' or 'log' takes that clock; 'auto' holds the first DECIDE_MESSAGES
    messages, takes the header stamps if they are usable, else the log times (``note``
    says so, naming ``fallback``, e.g. "log time" or "receive time").
    """

    def __init__(self, mode: str, topic: str, fallback: str = 'log time'):
        if mode not in STAMPS:
            raise ValueError(f'stamps {mode!r}: expected one of {", ".join(STAMPS)}')
        self.topic = topic
        self.fallback = fallback
        self.use_log: bool | None = None if mode == 'auto' else mode == 'log'
        self.note = ''
        self._held = _Held()
        self._clock = LogClock()

    def add(self, header: np.ndarray, log: np.ndarray, values: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
        if self.use_log is not None:
            return self._clock.add(log, values) if self.use_log else (header, values)
        self._held.add(np.asarray(header, np.int64), np.asarray(log, np.int64), values)
        if self._held.count < DECIDE_MESSAGES:
            return NONE
        return self._release()

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        """Release what is held (a topic with fewer messages than the decision needs)."""
        parts = [self._release()] if self.use_log is None and self._held.count else []
        if self.use_log:
            parts.append(self._clock.finish())
        if not parts:
            return NONE
        return np.concatenate([t for t, _ in parts]), np.concatenate([v for _, v in parts])

    def _release(self) -> tuple[np.ndarray, np.ndarray]:
        header, log, values = self._held.take()
        problem = header_problem(header[:DECIDE_MESSAGES])
        self.use_log = bool(problem)
        if problem:
            self.note = (f'{self.topic}: header stamps {problem} in the first '
                         f'{min(len(header), DECIDE_MESSAGES)} messages: the samples are '
                         f'timed by their {self.fallback}, on a constant rate between gaps')
            return self._clock.add(log, values)
        return header, values

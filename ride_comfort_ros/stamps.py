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
"""

from __future__ import annotations

import numpy as np

STAMPS = ('auto', 'header', 'log')
DECIDE_MESSAGES = 200        # 0.4 s at 500 Hz, 2 s at 100 Hz
INCREASING = 0.5             # fewer steps forward than this: the stamps carry no time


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
        self._held: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._count = 0

    def add(self, header: np.ndarray, log: np.ndarray, values: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
        if self.use_log is not None:
            return (log if self.use_log else header), values
        self._held.append((np.asarray(header, np.int64), np.asarray(log, np.int64), values))
        self._count += len(header)
        if self._count < DECIDE_MESSAGES:
            return np.zeros(0, np.int64), values[:0]
        return self._release()

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        """Release what is held (a topic with fewer messages than the decision needs)."""
        if self.use_log is not None or not self._held:
            return np.zeros(0, np.int64), np.zeros((0, 3))
        return self._release()

    def _release(self) -> tuple[np.ndarray, np.ndarray]:
        header = np.concatenate([h for h, _, _ in self._held])
        log = np.concatenate([t for _, t, _ in self._held])
        values = np.concatenate([v for _, _, v in self._held])
        self._held = []
        problem = header_problem(header[:DECIDE_MESSAGES])
        self.use_log = bool(problem)
        if problem:
            self.note = (f'{self.topic}: header stamps {problem} in the first '
                         f'{min(len(header), DECIDE_MESSAGES)} messages: the samples are '
                         f'timed by their {self.fallback}')
        return (log if self.use_log else header), values

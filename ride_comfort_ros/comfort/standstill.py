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
Whether a block was measured while the vehicle ran: the verdicts and the vibration rule.

EN 12299 evaluates a *running* vehicle: a block at a station stop weighs the platform's
stillness as if it were the ride (a stop reads "very good" and pulls N_MV down). Each
closed block therefore waits for a verdict from a *judge* before it counts: ``RUNNING``, or
a reason it is excluded from every method (``STANDSTILL``, ``NO_SPEED``, ``QUIET``). A
judge is any object with ``verdict(start_ns, end_ns, final) -> int | None`` (None: not
known yet; ``final`` at the end of the input, when it must decide) and ``wants_levels``;
the speed judge lives above the science (``ride.running``), the vibration rule here.

The vibration rule (no speed source): a stop is told from the weighted signal alone.

* Per point, valid block and second, the weighted rms of each axis (``second_levels``),
  and the second's *level*: the magnitude of the three (sqrt(x^2 + y^2 + z^2)). One axis
  alone would not do: W_d passes a noise band of ~3.5 Hz, so an x second holds ~7 degrees
  of freedom and its rms wanders by a factor of 5 over a 40-s stop; the three together are
  dominated by W_b's ~20-Hz band on z and wander by ~1.5.
* The point's floor is its quietest second of the whole record, the sensor's noise at a
  stop, but no less than ``NOISE_FLOOR`` (a noiseless record, a simulation's, would
  otherwise put it at its last decaying microvibration). A second is *quiet* when its
  level is within ``QUIET_FACTOR`` of the floor: every axis has fallen to the noise.
* The rule applies only where the running level is far above the floor: the median second
  at least ``RUNNING_FACTOR`` times it. A record without a stop has a floor
  that is its own quietest running second, within a few times its median, so nothing is
  taken for a stop (silence beats a false alarm); a smooth track at low speed is still
  several times the sensor's noise, so it is not quiet.
* A block is a standstill (``QUIET``) when at least ``QUIET_SECONDS`` of its seconds are
  quiet ("most of a block") on at least half of the points that have it valid.

It needs the whole record (the floor and the median), so it decides at the end of the
input (offline); the speed rule decides as the speed arrives (offline and live alike).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

RUNNING, STANDSTILL, NO_SPEED, QUIET = 0, 1, 2, 3
# the names of the exclusions (the JSON's and the warnings'); RUNNING excludes nothing
EXCLUSIONS = {STANDSTILL: 'standstill', NO_SPEED: 'no_speed', QUIET: 'standstill_vibration'}
QUIET_FACTOR = 2.0        # a quiet second: within 2x the floor (noise wanders by ~1.5)
RUNNING_FACTOR = 5.0      # the rule applies when the median second is >= 5x the floor
QUIET_SECONDS = 3         # of a 5-s block's seconds: "most of a block"
SECONDS_PER_BLOCK = 5     # the levels a block is split into (1 s each for 5-s blocks)
# m/s^2: the floor's least value, the weighted noise of a good MEMS IMU (20 ug/sqrt(Hz)
# over W_b's ~20-Hz band is ~0.9e-3); a phone's is several times more
NOISE_FLOOR = 1e-3


class Judge(Protocol):
    """Decides whether the vehicle ran over a block (see the module docstring)."""

    wants_levels: bool

    def verdict(self, start_ns: int, end_ns: int, final: bool) -> int | None:
        """Return RUNNING or an exclusion for [start_ns, end_ns); None: not known yet."""
        ...

    def levels(self, point: str, end_ns: int, levels: np.ndarray) -> None:
        """Take a valid block's per-second weighted rms (SECONDS_PER_BLOCK, 3), m/s^2."""
        ...

    def seen(self, stamp_ns: int) -> None:
        """Take the newest sample stamp the estimator has been given (its data's clock)."""
        ...


def second_levels(squares: np.ndarray, parts: int = SECONDS_PER_BLOCK) -> np.ndarray:
    """
    Return the weighted rms per axis of ``parts`` equal parts of a block, (parts, 3) m/s^2.

    ``squares`` (n, 3) are the block's squared weighted samples on the resampler's uniform
    grid, so equal parts of the samples are equal parts of the time (the seconds).
    """
    pieces = np.array_split(np.asarray(squares, dtype=float).reshape(-1, 3), parts)
    return np.sqrt(np.array([p.mean(axis=0) if len(p) else np.full(3, math.nan)
                             for p in pieces]))


class VibrationRule:
    """
    The vibration rule over a whole record: ``levels`` per block, then ``quiet_ends``.

    ``verdict`` is None until ``final``; then QUIET for the blocks the rule finds, else
    RUNNING.
    """

    wants_levels = True

    def __init__(self) -> None:
        self._levels: dict[str, dict[int, np.ndarray]] = {}
        self._quiet: set[int] | None = None
        self.applies: dict[str, bool] = {}      # point -> the rule could see a stop there

    def seen(self, stamp_ns: int) -> None:
        """Not used: the rule decides at the end of the input."""

    def levels(self, point: str, end_ns: int, levels: np.ndarray) -> None:
        self._levels.setdefault(point, {})[int(end_ns)] = np.asarray(levels, dtype=float)
        self._quiet = None

    def quiet_ends(self) -> set[int]:
        """Return the end stamps (ns) of the blocks the rule takes for a standstill."""
        if self._quiet is not None:
            return self._quiet
        votes: dict[int, list[bool]] = {}
        for point, blocks in self._levels.items():
            ends = np.array(sorted(blocks), dtype=np.int64)
            if not len(ends):
                continue
            # (m, parts): each second's magnitude over the three axes
            levels = np.sqrt((np.stack([blocks[int(e)] for e in ends]) ** 2).sum(axis=2))
            seconds = levels[np.isfinite(levels)]
            floor = max(float(seconds.min()), NOISE_FLOOR)
            applies = bool(np.median(seconds) >= RUNNING_FACTOR * floor)
            self.applies[point] = applies
            quiet = (levels <= QUIET_FACTOR * floor).sum(axis=1) >= QUIET_SECONDS \
                if applies else np.zeros(len(ends), bool)
            for end, q in zip(ends.tolist(), quiet.tolist()):
                votes.setdefault(end, []).append(q)
        self._quiet = {end for end, v in votes.items() if 2 * sum(v) >= len(v) and any(v)}
        return self._quiet

    def verdict(self, start_ns: int, end_ns: int, final: bool) -> int | None:
        if not final:
            return None
        return QUIET if int(end_ns) in self.quiet_ends() else RUNNING


def intervals(starts_ns: np.ndarray, ends_ns: np.ndarray) -> list[tuple[int, int]]:
    """Join blocks that touch (each from its start to its end, ns) into intervals."""
    out: list[tuple[int, int]] = []
    for s, e in sorted(zip(np.asarray(starts_ns).tolist(), np.asarray(ends_ns).tolist())):
        if out and s <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], e))
        else:
            out.append((s, e))
    return out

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
The measuring window of intake: samples held until what is to be measured off them is known.

Three things may be measured from the start of a point's stream (or of a new rate): the
sample rate over ``RATE_WINDOW`` s of stamps, the mounting over ``MOUNTING_WINDOW`` s of
samples, and the units (over the mounting's window, or the rate's with a given mounting).
``RateWindow`` holds the samples until the longest of these is covered, then hands them
over; the measurements take only the window's samples, so that chunking cannot change them.
A window too sparse for a rate is cut after its longest silence and held again.
"""

from __future__ import annotations

import numpy as np

from .results import DataIncident
from .sampling import NS

RATE_WINDOW = 10.0           # s of stamps the nominal rate is measured over
MOUNTING_WINDOW = 120.0      # s of samples the auto mounting's median is taken over
# measured rate: a block off by 5 % is a new rate (phone stamps wander by ~1 % per block,
# so 2 % would flag jitter)
RATE_CHANGE = 0.05


class RateWindow:
    """Samples held for the measurements still to be made (``held`` None: none are)."""

    def __init__(self, rate_window: float, mounting_window: float, auto_rate: bool):
        self.rate_ns = int(rate_window * NS)
        self.mounting_ns = int(mounting_window * NS)
        self.auto_rate = auto_rate                 # the rate is measured, not given
        self.held: list[tuple[np.ndarray, np.ndarray]] | None = []
        self.remeasure = False                     # a rate change: measure again

    @property
    def measuring(self) -> bool:
        return self.held is not None

    def wants_rate(self, rate: float | None) -> bool:
        """Tell whether a rate is to be measured (none yet, or a measured one changed)."""
        return rate is None or self.auto_rate and self.remeasure

    def need(self, rate: float | None, mounting_known: bool, units_known: bool) -> int:
        """Return the ns of samples the measurements still to make take: rate, mounting, units."""
        need = self.rate_ns if self.wants_rate(rate) else 0
        if not mounting_known:
            need = max(need, self.mounting_ns)
        elif not units_known:               # the units from the rate window's samples
            need = max(need, self.rate_ns)
        return need

    def waiting_for(self, rate: float | None, mounting_known: bool, units_known: bool) -> str:
        """Say what the held samples wait for, and how far they are ('': nothing held)."""
        if not self.held:
            return ''
        what = ' and '.join(name for name, wanted in (
            ('sample rate', self.wants_rate(rate)), ('mounting', not mounting_known),
            ('units', mounting_known and not units_known)) if wanted)
        need = self.need(rate, mounting_known, units_known)
        return f'measuring the {what}: {self.span() / NS:.0f} of {need / NS:.0f} s of data'

    def hold(self, stamps: np.ndarray, values: np.ndarray) -> None:
        """Start holding afresh with these samples."""
        self.held = [(stamps, values)]

    def add(self, stamps: np.ndarray, values: np.ndarray) -> None:
        """Hold these samples too (only while measuring)."""
        assert self.held is not None, 'samples are held only while measuring'
        self.held.append((stamps, values))

    def span(self) -> int:
        """Return the ns from the first held stamp to the last (0 with nothing held)."""
        return int(self.held[-1][0][-1] - self.held[0][0][0]) if self.held else 0

    def take(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Hand over every held sample (None: nothing held) and stop holding."""
        chunks, self.held = self.held, None
        if not chunks:
            return None
        return (np.concatenate([c[0] for c in chunks]),
                np.concatenate([c[1] for c in chunks]))

    def cut_sparse(self, point: str, t: np.ndarray, f: np.ndarray, final: bool,
                   incidents: list[DataIncident]) -> bool:
        """
        Deal with taken samples too sparse for a rate (a stray sample, then a long silence).

        The samples up to the longest silence are dropped, reported as a ``gap``, and the
        rest is held anew: True, to be measured once it covers the need. A single sample
        waits for more; at the end of data everything is dropped.
        """
        if final:
            return False
        if len(t) == 1:
            self.hold(t, f)
            return False
        k = int(np.argmax(np.diff(t))) + 1      # after the longest silence
        incidents.append(DataIncident(
            point, 'gap', int(t[k - 1]),
            f'{k} sample(s) before {(t[k] - t[k - 1]) / NS:.3f} s without data '
            'dropped: too few to measure a sample rate'))
        self.hold(t[k:], f[k:])
        return True


def rate_change(point: str, stamp: int, rate: float, was: float | None) -> DataIncident | None:
    """Return the ``rate_change`` incident of a measured rate off the one in use, if it is."""
    if was is None or abs(rate / was - 1.0) <= RATE_CHANGE:
        return None
    return DataIncident(point, 'rate_change', stamp,
                        f'{rate:g} Hz measured from the stamps, was {was:g} Hz; '
                        'weightings designed anew')

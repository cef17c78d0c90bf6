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
Weighted samples summed in time bins: the 5-s blocks and the seconds of Cc share this.

A bin is keyed by ``stamp // width``, so bins are aligned to multiples of their width and
every point shares the same boundaries. A bin is *excluded* (a data problem touched it, or
the filters were settling) rather than cut short, so its count still tells whether it is
whole.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .sampling import NS


@dataclass
class TimeBin:
    """One bin: its index, the squared weighted samples it holds, and whether it is excluded."""

    index: int
    squares: list[np.ndarray] = field(default_factory=list)   # (n, 3) pieces
    extras: list[np.ndarray] = field(default_factory=list)    # the methods' (n, k) pieces
    count: int = 0
    excluded: bool = False

    _total: np.ndarray | None = None       # cached sum, valid for _counted pieces
    _counted: int = -1

    @property
    def sum_squares(self) -> np.ndarray:
        """Per-axis sum over the whole bin at once: the same bits however it was chunked."""
        if self._counted != len(self.squares):
            self._total = np.concatenate(self.squares).sum(axis=0) if self.squares \
                else np.zeros(3)
            self._counted = len(self.squares)
        assert self._total is not None
        return self._total


class TimeBins:
    """Per-axis sums of squares over time bins of ``width_ns`` (blocks, seconds)."""

    def __init__(self, width_ns: int):
        self.width = int(width_ns)
        self.open: TimeBin | None = None
        self._excluded: set[int] = set()      # indices excluded before they open

    def exclude(self, stamp: int) -> None:
        """Exclude the bin holding ``stamp`` (open now, or opening later)."""
        index = int(stamp) // self.width
        if self.open is not None and self.open.index == index:
            self.open.excluded = True
        elif self.open is None or index > self.open.index:
            self._excluded.add(index)

    def exclude_stamps(self, stamps: np.ndarray) -> None:
        """Exclude every bin holding one of ``stamps``."""
        for index in np.unique(np.asarray(stamps, dtype=np.int64) // self.width):
            self.exclude(int(index) * self.width)

    def add(self, stamps: np.ndarray, squares: np.ndarray, settling: np.ndarray,
            extras: np.ndarray | None = None) -> list[TimeBin]:
        """Accumulate squared weighted samples (n, 3) (and ``extras``); return bins closed."""
        closed = []
        index = stamps // self.width
        cuts = np.flatnonzero(np.diff(index)) + 1
        for lo, hi in zip([0, *cuts.tolist()], [*cuts.tolist(), len(stamps)]):
            b = int(index[lo])
            if self.open is None or self.open.index != b:
                if self.open is not None:
                    closed.append(self.open)
                self.open = TimeBin(b, excluded=b in self._excluded)
                self._excluded = {i for i in self._excluded if i > b}
            if settling[lo:hi].any():
                self.open.excluded = True
            self.open.squares.append(squares[lo:hi])
            if extras is not None:
                self.open.extras.append(extras[lo:hi])
            self.open.count += hi - lo
        return closed

    def take_open(self, last_stamp: int, period_ns: float) -> TimeBin | None:
        """
        End of data: the open bin if the data reach its end, else None (it is dropped).

        "Reach": the last sample is within 1.5 sample periods of the bin's end, i.e. no
        sample that belonged in it is missing.
        """
        bin_, self.open = self.open, None
        if bin_ is not None and (bin_.index + 1) * self.width - last_stamp <= 1.5 * period_ns:
            return bin_
        return None


class BinnedStage:
    """
    A stage over ``TimeBins``: every bin that closes is handed to ``close``, in time order.

    The 5-s blocks and the seconds of Cc differ only in what ``close`` makes of a bin.
    """

    bins: TimeBins

    def close(self, closed: TimeBin, rate: float) -> Any:
        """Return what a closed bin gives (a subclass says what)."""
        raise NotImplementedError

    def add(self, stamps: np.ndarray, squares: np.ndarray, settling: np.ndarray,
            rate: float, out: list, extras: np.ndarray | None = None) -> None:
        """Accumulate weighted squares; append what every bin this closes gives to ``out``."""
        for closed in self.bins.add(stamps, squares, settling, extras):
            out.append(self.close(closed, rate))

    def finish(self, last_stamp: int, rate: float, out: list) -> None:
        """End of data: close the open bin if the data reach its end."""
        closed = self.bins.take_open(last_stamp, NS / rate)
        if closed is not None:
            out.append(self.close(closed, rate))

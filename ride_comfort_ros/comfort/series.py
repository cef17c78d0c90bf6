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
The estimator's outputs over a whole run, as columns: what replay and simulate keep.

``UpdateSeries`` (one row per point and block) and ``ContinuousSeries`` (one per point and
second) behave as sequences of ``ComfortUpdate`` / ``ContinuousComfort`` in the order they
were added, built on demand, while memory holds numbers only (``columns.GrowingTable``):
24 h of three points is ~5 MB and ~10 MB instead of ~35 MB and ~90 MB of objects.
"""

from __future__ import annotations

from typing import Any, Iterable, Iterator

import numpy as np

from .columns import GrowingTable
from .results import ComfortUpdate, ContinuousComfort, triple

_UPDATE = [('point', 'i4'), ('stamp_ns', 'i8'), ('block_rms', 'f8'), ('n_mv_en12299', 'f8'),
           ('n_mv_gaussian', 'f8'), ('warming_up', '?'), ('valid_blocks', 'i8'),
           ('n_mv_vertical_en12299', 'f8'), ('a_p95', 'f8', (3,))]
_CONTINUOUS = [('point', 'i4'), ('stamp_ns', 'i8'), ('cc', 'f8', (3,))]


class _Series:
    """Rows of one dtype with the point kept as an index into ``names``."""

    _dtype: list = []

    def __init__(self) -> None:
        self._table = GrowingTable(self._dtype)
        self.names: list[str] = []
        self._index: dict[str, int] = {}

    def _make(self, row: Any) -> Any:
        """Return the row as the series' object (each series says which)."""
        raise NotImplementedError

    def __len__(self) -> int:
        return len(self._table)

    def _point(self, name: str) -> int:
        if name not in self._index:
            self._index[name] = len(self.names)
            self.names.append(name)
        return self._index[name]

    def __iter__(self) -> Iterator:
        rows = self._table.rows
        for i in range(len(rows)):
            yield self._make(rows[i])

    def __getitem__(self, i: int):
        return self._make(self._table.rows[range(len(self))[i]])

    def in_stamp_order(self) -> Iterator:
        """Iterate by (stamp, point name), equal keys in the order added (as sorted())."""
        rows = self._table.rows
        rank = np.argsort(np.argsort(np.array(self.names, dtype=object)))
        order = np.lexsort((rank[rows['point']] if len(self.names) else rows['point'],
                            rows['stamp_ns']))
        for i in order:
            yield self._make(rows[i])

    def column(self, name: str, point: str | None = None) -> np.ndarray:
        """One field as an array, of every row or of ``point``'s rows (in the order added)."""
        rows = self._table.rows
        if point is None:
            return rows[name]
        if point not in self._index:
            return rows[name][:0]
        return rows[name][rows['point'] == self._index[point]]


class UpdateSeries(_Series):
    """``ComfortUpdate`` rows (see the module docstring)."""

    _dtype = _UPDATE

    def extend(self, updates: Iterable[ComfortUpdate]) -> None:
        self._table.append([(self._point(u.point), u.stamp_ns, u.block_rms, u.n_mv_en12299,
                             u.n_mv_gaussian, u.warming_up, u.valid_blocks,
                             u.n_mv_vertical_en12299, u.a_p95) for u in updates])

    def _make(self, row) -> ComfortUpdate:
        return ComfortUpdate(
            point=self.names[row['point']], stamp_ns=int(row['stamp_ns']),
            block_rms=float(row['block_rms']), n_mv_en12299=float(row['n_mv_en12299']),
            n_mv_gaussian=float(row['n_mv_gaussian']), warming_up=bool(row['warming_up']),
            valid_blocks=int(row['valid_blocks']),
            n_mv_vertical_en12299=float(row['n_mv_vertical_en12299']),
            a_p95=triple(row['a_p95']))


class ContinuousSeries(_Series):
    """``ContinuousComfort`` rows (see the module docstring)."""

    _dtype = _CONTINUOUS

    def extend(self, values: Iterable[ContinuousComfort]) -> None:
        self._table.append([(self._point(c.point), c.stamp_ns, c.cc) for c in values])

    def _make(self, row) -> ContinuousComfort:
        return ContinuousComfort(point=self.names[row['point']], stamp_ns=int(row['stamp_ns']),
                                 cc=triple(row['cc']))

    def at(self, point: str, stamps_ns: np.ndarray) -> np.ndarray:
        """Cc (n, 3) of ``point`` at exactly ``stamps_ns``; NaN where there is none."""
        stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
        out = np.full((len(stamps_ns), 3), np.nan)
        have = self.column('stamp_ns', point)
        if not len(have) or not len(stamps_ns):
            return out
        order = np.argsort(have, kind='stable')
        # the last of equal stamps wins, as a dict built in order would keep it
        keys = have[order]
        last = np.searchsorted(keys, stamps_ns, side='right') - 1
        found = (last >= 0) & (keys[np.clip(last, 0, None)] == stamps_ns)
        out[found] = self.column('cc', point)[order[last[found]]]
        return out

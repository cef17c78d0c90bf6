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
Rows kept as numpy columns: what a long run accumulates, at its size in numbers.

A day of one point's 5-s blocks is 17 280 rows; as Python objects (a dataclass, its
floats, a tuple) each costs ~700 bytes, as a row of a structured array ~100. Growth is
amortised doubling, so appending stays O(1) per row.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np


class GrowingTable:
    """An append-only structured array; ``rows`` is a view of what was appended."""

    def __init__(self, dtype: Any, capacity: int = 256):
        self._data = np.empty(capacity, dtype=np.dtype(dtype))
        self._n = 0

    def __len__(self) -> int:
        return self._n

    @property
    def rows(self) -> np.ndarray:
        return self._data[:self._n]

    def append(self, rows: np.ndarray | Sequence[tuple]) -> None:
        """Append ``rows`` (a structured array of this dtype, or tuples in field order)."""
        rows = np.asarray(rows, dtype=self._data.dtype) if not (
            isinstance(rows, np.ndarray) and rows.dtype == self._data.dtype) else rows
        rows = rows.reshape(-1)
        need = self._n + len(rows)
        if need > len(self._data):
            grown = np.empty(max(need, 2 * len(self._data)), dtype=self._data.dtype)
            grown[:self._n] = self._data[:self._n]
            self._data = grown
        self._data[self._n:need] = rows
        self._n = need

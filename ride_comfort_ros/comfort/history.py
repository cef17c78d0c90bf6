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
Every closed block of one point, kept for the whole-record values and the evaluation periods.

An exact 95th percentile needs every value it is taken over, so each block's end, per-axis
rms (NaN when excluded), validity, sample count, the 15 numbers of the other methods
(``method_signals``) and why a block whose data were good does not count (``excluded``:
the vehicle stood, ``standstill``) are kept: 162 bytes per block, 2.8 MB per point and day.
A block is ``valid`` when its data are good and the vehicle ran over it.
"""

from __future__ import annotations

import math

import numpy as np

from .columns import GrowingTable
from .complete_method import n_va_of_blocks, n_vd_of_blocks
from .indices import a_p95, n_mv_en12299, n_mv_gaussian_of_blocks
from .method_signals import methods_of_blocks, WIDTH
from .standstill import NO_SPEED
from .weighting import AXES


def comfort_of_blocks(block_rms: np.ndarray) -> dict:
    """N_MV (three ways), a_P95 per axis (m/s^2), N_VD and the count of valid blocks (m, 3)."""
    blocks = np.asarray(block_rms, dtype=float).reshape(-1, 3)
    p95 = a_p95(blocks)
    return {'n_mv_en12299': n_mv_en12299(p95) if len(blocks) else math.nan,
            'n_mv_vertical_en12299': 6.0 * float(p95[2]),
            'n_mv_gaussian': n_mv_gaussian_of_blocks(blocks[:, 2]),
            'a_p95': dict(zip(AXES, map(float, p95))),
            'valid_blocks': int(len(blocks)),
            'n_vd': n_vd_of_blocks(blocks)}


def values_of_rows(rows: np.ndarray) -> dict:
    """Every method over the valid blocks among history ``rows``."""
    valid = rows[rows['valid']]
    return {**comfort_of_blocks(valid['rms']),
            **methods_of_blocks(valid['methods'], valid['count'])}


class BlockHistory:
    """Closed blocks of ``block_ns``, in order; periods of ``evaluation_blocks`` blocks."""

    def __init__(self, block_ns: int, evaluation_blocks: int):
        self.block_ns = int(block_ns)
        self.evaluation_blocks = int(evaluation_blocks)
        self._table = GrowingTable([('end_ns', 'i8'), ('rms', 'f8', (3,)), ('valid', '?'),
                                    ('methods', 'f8', (WIDTH,)), ('count', 'i8'),
                                    ('excluded', 'i1')])

    @property
    def rows(self) -> np.ndarray:
        """
        Return every block so far (``end_ns``, ``rms``, ``valid``, ``methods``, ...).

        Per block: ``end_ns``, ``rms`` (3,), ``valid``, ``methods``, ``count``, ``excluded``.

        ``excluded`` is 0, or the reason (``standstill.EXCLUSIONS``) a block with good data
        does not count; such a block is not ``valid`` and its ``rms`` is NaN.
        """
        return self._table.rows

    def append(self, end_ns: int, rms: np.ndarray, valid: bool,
               methods: np.ndarray | None = None, count: int = 0, excluded: int = 0) -> None:
        self._table.append([(end_ns, rms, valid,
                             np.full(WIDTH, math.nan) if methods is None else methods, count,
                             excluded)])

    def summary(self) -> dict:
        """Whole-record values over every valid block."""
        return values_of_rows(self.rows)

    def first_valid_block_start(self) -> int | None:
        """Stamp (ns) where the first valid block began; None without one."""
        ends = self.rows['end_ns'][self.rows['valid']]
        return int(ends[0]) - self.block_ns if len(ends) else None

    def periods(self, origin_ns: int) -> list[dict]:
        """
        Return the values of every evaluation period with a closed block in it.

        Periods are ``evaluation_blocks`` blocks long (5 min), one after the other from
        ``origin_ns`` (a block boundary: the record's first valid block, shared by every
        point; the filters' settling before it belongs to no period). Each period's values
        are over its own valid blocks only (the rolling value at its end may reach back
        into the period before).
        """
        rows = self.rows
        rows = rows[rows['end_ns'] - self.block_ns >= origin_ns]
        if not len(rows):
            return []
        period_ns = self.evaluation_blocks * self.block_ns
        index = period_index(rows['end_ns'], origin_ns, self.block_ns, self.evaluation_blocks)
        starts = np.flatnonzero(np.r_[True, index[1:] != index[:-1]])
        out = []
        for lo, hi in zip(starts, np.r_[starts[1:], len(rows)]):
            part = rows[lo:hi]
            begin = origin_ns + int(index[lo]) * period_ns
            # the end of its last closed block: start + 5 min unless the record ends first
            out.append({'period_start': begin, 'period_end': int(part['end_ns'][-1]),
                        **values_of_rows(part)})
        return out


def excluded_at(rows: np.ndarray, stamps_ns) -> np.ndarray:
    """Return the ``excluded`` code of the blocks ending at ``stamps_ns`` (0: none)."""
    stamps = np.asarray(stamps_ns, np.int64)
    out = np.zeros(len(stamps), np.int8)
    ends = rows['end_ns']
    if len(ends) and len(stamps):
        k = np.clip(np.searchsorted(ends, stamps), 0, len(ends) - 1)
        found = ends[k] == stamps
        out[found] = rows['excluded'][k[found]]
    return out


def running_state(rows: np.ndarray, stamp_ns: int) -> float:
    """
    Return whether the vehicle ran over the block ending at ``stamp_ns``: 1.0, 0.0 or NaN.

    1 when the block counted, 0 when it was excluded because the vehicle stood (or ran
    below the threshold), NaN when that is not known: its data excluded it before it was
    judged, its speed was unknown (``NO_SPEED``), or it is not among ``rows``.
    """
    ends = rows['end_ns']
    k = int(np.searchsorted(ends, stamp_ns))
    if k >= len(ends) or ends[k] != stamp_ns:
        return math.nan
    if rows['excluded'][k] == NO_SPEED:
        return math.nan
    if rows['excluded'][k]:
        return 0.0
    return 1.0 if rows['valid'][k] else math.nan


def period_index(end_ns: np.ndarray, origin_ns: int, block_ns: int,
                 evaluation_blocks: int) -> np.ndarray:
    """Return the evaluation period (0, 1, ...) of each block end from ``origin_ns`` on."""
    return (np.asarray(end_ns) - block_ns - origin_ns) // (evaluation_blocks * block_ns)


def seat_periods(floor_rows: np.ndarray, seat_rows: np.ndarray, backrest_rows: np.ndarray,
                 origin_ns: int, block_ns: int, evaluation_blocks: int) -> list[dict]:
    """
    Return a seat's N_VA per evaluation period, on the grid of ``BlockHistory.periods``.

    A period is listed when one of the three sensors closed a block in it; its values are
    over the blocks all three have valid in it (``n_va_of_blocks``).
    """
    parts = [r[r['end_ns'] - block_ns >= origin_ns]
             for r in (floor_rows, seat_rows, backrest_rows)]
    index = [period_index(r['end_ns'], origin_ns, block_ns, evaluation_blocks) for r in parts]
    out = []
    for k in np.unique(np.concatenate(index)).tolist():
        floor, seat, back = (r[i == k] for r, i in zip(parts, index))
        out.append({'period_start': origin_ns + k * evaluation_blocks * block_ns,
                    'period_end': int(max(r['end_ns'].max() for r in (floor, seat, back)
                                          if len(r))),
                    **n_va_of_blocks(floor, seat, back)})
    return out

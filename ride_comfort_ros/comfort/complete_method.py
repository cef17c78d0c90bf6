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
EN 12299's complete methods: N_VD for standing passengers, N_VA for seated ones.

Both take percentiles of the 5-s block rms values over the evaluation period, as N_MV's
P95 (``indices.a_p95``), W_d on x and y and W_b on z:

* ``N_VD = 3 sqrt(16 a_XP50^2 + 4 a_YP50^2 + a_ZP50^2) + 5 a_YP95`` (floor);
* ``N_VA = 4 a_ZP95 (floor) + 2 sqrt(a_YA95^2 + a_ZA95^2) (seat pan) + 4 a_XD95 (backrest,
  W_c)``: three sensors of one seat (``seats`` in the config).
"""

from __future__ import annotations

import math

import numpy as np

from .indices import percentile


def n_vd(p50: np.ndarray, p95: np.ndarray) -> float:
    """Standing passengers: 3 sqrt(16 a_XP50^2 + 4 a_YP50^2 + a_ZP50^2) + 5 a_YP95."""
    x, y, z = (float(v) for v in p50)
    return 3.0 * math.sqrt(16.0 * x * x + 4.0 * y * y + z * z) + 5.0 * float(p95[1])


def n_vd_of_blocks(block_rms: np.ndarray) -> float:
    """N_VD over valid block rms values (m, 3); NaN without blocks."""
    return n_vd(percentile(block_rms, 50.0), percentile(block_rms, 95.0))


def n_va(floor_z95: float, seat_y95: float, seat_z95: float, backrest_x95: float) -> float:
    """Seated passengers: 4 a_ZP95 + 2 sqrt(a_YA95^2 + a_ZA95^2) + 4 a_XD95 (m/s^2 each)."""
    return 4.0 * floor_z95 + 2.0 * math.hypot(seat_y95, seat_z95) + 4.0 * backrest_x95


def seat_blocks(floor_rows: np.ndarray, seat_rows: np.ndarray,
                backrest_rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the block ends (ns) valid on all three sensors and their rms (m, 4), m/s^2.

    Rows are ``BlockHistory.rows`` (``end_ns``, ``rms`` (3,), ``valid``); the columns are
    floor z, seat pan y, seat pan z and backrest x, in N_VA's order.
    """
    floor, seat, back = (r[r['valid']] for r in (floor_rows, seat_rows, backrest_rows))
    # ends need not be sorted (a time jump starts a new timeline): intersect1d sorts them
    ends, i_floor, i_seat = np.intersect1d(floor['end_ns'], seat['end_ns'],
                                           return_indices=True)
    ends, i_both, i_back = np.intersect1d(ends, back['end_ns'], return_indices=True)
    floor, seat, back = floor['rms'][i_floor[i_both]], seat['rms'][i_seat[i_both]], \
        back['rms'][i_back]
    return ends, np.column_stack([floor[:, 2], seat[:, 1], seat[:, 2], back[:, 0]])


def n_va_of_blocks(floor_rows: np.ndarray, seat_rows: np.ndarray,
                   backrest_rows: np.ndarray) -> dict:
    """
    N_VA of one seat over the blocks valid on all three sensors (``seat_blocks``).

    Return ``n_va``, the four P95 (m/s^2: ``a_zp95_floor``, ``a_ya95``, ``a_za95``,
    ``a_xd95``) and ``valid_blocks``; NaN without a common valid block.
    """
    _, rms = seat_blocks(floor_rows, seat_rows, backrest_rows)
    return n_va_of_rms(rms)


def n_va_of_rms(rms: np.ndarray) -> dict:
    """
    N_VA over the rms rows (m, 4) of ``seat_blocks`` (floor z, pan y, pan z, backrest x).

    The values of ``n_va_of_blocks``; the rolling window of ``seat_comfort`` uses it too.
    """
    rms = np.asarray(rms, dtype=float).reshape(-1, 4)
    z_floor, y_seat, z_seat, x_back = (float(v) for v in percentile(rms, 95.0, width=4))
    return {'n_va': n_va(z_floor, y_seat, z_seat, x_back), 'a_zp95_floor': z_floor,
            'a_ya95': y_seat, 'a_za95': z_seat, 'a_xd95': x_back, 'valid_blocks': len(rms)}

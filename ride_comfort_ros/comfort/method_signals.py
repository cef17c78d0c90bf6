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
The signals of the methods beside N_MV, per sample, and what each 5-s block keeps of them.

Beside the weighting of N_MV, the carbody-frame force of a segment is weighted twice more:
ISO 2631's set (``iso2631``: W_d, ISO 2631-4 W_b; the N_MV signal itself when that is the
set in use) for VDV, MTVV and the crest factor (``vibration_dose``), and Sperling's B for
Wz (``sperling``). A block keeps, per axis: the sum of a_w^2, the integral of a_w^4, the sum
of a_B^2, the largest |a_w| and the largest 1-s running mean square of a_w^2 (``COLUMNS``:
the one layout of these 15 numbers). Sums and maxima over blocks give each method over an
evaluation period or the record, from its valid blocks only, as N_MV.
"""

from __future__ import annotations

import math

import numpy as np

from .sperling import ride_index
from .vibration_dose import crest_factor, RUNNING_WINDOW, RunningMeanSquare, vdv
from .weighting import AXES, CarbodyWeighting, METHOD_EVALUATIONS, WeightingFilter

COLUMNS = ('iso_square_sum', 'iso_fourth_integral', 'sperling_square_sum', 'iso_peak',
           'iso_running_max')          # each three wide: x, y, z
WIDTH = 3 * len(COLUMNS)
SUMMED, MAXED = slice(0, 9), slice(9, 15)


class SperlingWeighting:
    """Sperling's B on the three axes: B_y on x and y (one ``sosfilt`` call), B_z on z."""

    def __init__(self, sample_rate: float):
        self.xy = WeightingFilter('en12299', sample_rate, 'sperling_x', METHOD_EVALUATIONS)
        self.z = WeightingFilter('en12299', sample_rate, 'sperling_z', METHOD_EVALUATIONS)

    def reset(self) -> None:
        self.xy.reset()
        self.z.reset()

    def step(self, f: np.ndarray) -> np.ndarray:
        y = np.empty((len(f), 3))
        if len(f):
            y[:, :2] = self.xy.step(f[:, :2])
            y[:, 2] = self.z.step(f[:, 2])
        return y


class MethodSignals:
    """``step(carbody, weighted, settling) -> (n, WIDTH)``: the methods' columns per sample."""

    def __init__(self, weighting: str, sample_rate: float):
        # with the ISO set in use, N_MV's weighted signal is already a_w
        self.iso = None if weighting == 'iso2631' else CarbodyWeighting(
            'iso2631', sample_rate, evaluations=METHOD_EVALUATIONS)
        self.sperling = SperlingWeighting(sample_rate)
        self.running = RunningMeanSquare(round(RUNNING_WINDOW * sample_rate))
        self.period = 1.0 / float(sample_rate)

    def reset(self) -> None:
        """Start a new segment: the filters and the running window afresh."""
        if self.iso is not None:
            self.iso.reset()
        self.sperling.reset()
        self.running.reset()

    def step(self, carbody: np.ndarray, weighted: np.ndarray,
             settling: np.ndarray) -> np.ndarray:
        a_w = weighted if self.iso is None else self.iso.step(carbody)
        squares = np.square(a_w)
        out = np.empty((len(carbody), WIDTH))
        out[:, 0:3] = squares
        out[:, 3:6] = np.square(squares) * self.period
        out[:, 6:9] = np.square(self.sperling.step(carbody))
        out[:, 9:12] = np.abs(a_w)
        out[:, 12:15] = self.running.step(squares, settling)
        return out


def block_values(pieces: list[np.ndarray]) -> np.ndarray:
    """One block's 15 numbers from its pieces (n, WIDTH): sums and maxima, in one pass each."""
    if not pieces:
        return np.full(WIDTH, math.nan)
    rows = np.concatenate(pieces)
    out = np.empty(WIDTH)
    out[SUMMED] = rows[:, SUMMED].sum(axis=0)
    out[MAXED] = rows[:, MAXED].max(axis=0) if len(rows) else 0.0
    return out


def methods_of_blocks(values: np.ndarray, counts: np.ndarray) -> dict:
    """
    ISO 2631 and Sperling values over blocks (m, WIDTH) of ``counts`` samples each.

    ``iso2631``: per axis a_w_rms (m/s^2), vdv (m/s^1.75), mtvv (m/s^2), crest_factor;
    ``sperling_wz``: per axis Wz. NaN without blocks.
    """
    values = np.asarray(values, dtype=float).reshape(-1, WIDTH)
    n = int(np.sum(counts))
    if not len(values) or n == 0:
        nan = dict.fromkeys(AXES, math.nan)
        return {'iso2631': {'a_w_rms': nan, 'vdv': dict(nan), 'mtvv': dict(nan),
                            'crest_factor': dict(nan)},
                'sperling_wz': dict(nan)}
    sums = values[:, SUMMED].sum(axis=0)
    maxima = values[:, MAXED].max(axis=0)
    rms = np.sqrt(sums[0:3] / n)

    def per_axis(numbers) -> dict:
        return dict(zip(AXES, (float(v) for v in numbers)))
    return {'iso2631': {'a_w_rms': per_axis(rms),
                        'vdv': per_axis(vdv(float(s)) for s in sums[3:6]),
                        'mtvv': per_axis(np.sqrt(maxima[3:6])),
                        'crest_factor': per_axis(crest_factor(float(p), float(r))
                                                 for p, r in zip(maxima[0:3], rms))},
            'sperling_wz': per_axis(ride_index(float(s) / n) for s in sums[6:9])}

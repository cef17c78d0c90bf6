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

"""The comfort scale of the paper's Table 1 (EN 12299 / UIC 513); N_MV of block rms values."""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

GAUSSIAN_95 = NormalDist().inv_cdf(0.95)   # Phi^-1(0.95) of eq. (47), 1.6448536...

# (upper bound, class name): N < 1 very good, 1-2 good, 2-4 acceptable, 4-5 poor, >= 5 very poor
COMFORT_CLASSES = ((1.0, 'very good'), (2.0, 'good'), (4.0, 'acceptable'), (5.0, 'poor'),
                   (math.inf, 'very poor'))
CLASS_NAMES = tuple(name for _, name in COMFORT_CLASSES)


def comfort_class(n_mv: float) -> str:
    """Table 1 class of a comfort index value ('' for NaN: no value yet)."""
    if not math.isfinite(n_mv):
        return '' if math.isnan(n_mv) else 'very poor'
    for upper, name in COMFORT_CLASSES:
        if n_mv < upper:
            return name
    return CLASS_NAMES[-1]


def gaussian_n_mv(a_rms_weighted):
    """Comfort index of eq. (47): 6 Phi^-1(0.95) a_rms^Wab (the paper's convention)."""
    return 6.0 * GAUSSIAN_95 * a_rms_weighted


def percentile(block_rms: np.ndarray, q: float, width: int = 3) -> np.ndarray:
    """Per-column ``q``-th percentile of block rms rows (m, width) -> (width,); NaN if none."""
    block_rms = np.asarray(block_rms, dtype=float).reshape(-1, width)
    return np.percentile(block_rms, q, axis=0) if len(block_rms) else np.full(width, math.nan)


def a_p95(block_rms: np.ndarray) -> np.ndarray:
    """Per-axis 95th percentile of block rms values (m, 3) -> (3,); NaN without blocks."""
    return percentile(block_rms, 95.0)


def n_mv_en12299(p95: np.ndarray) -> float:
    """EN 12299 standard method: 6 sqrt(a_XP95^2 + a_YP95^2 + a_ZP95^2)."""
    return 6.0 * float(np.sqrt(np.sum(np.square(p95))))


def n_mv_vertical_en12299(block_rms_z: np.ndarray) -> float:
    """Return the vertical part: 6 x the 95th percentile of vertical 5-s block rms values."""
    return 6.0 * float(np.percentile(block_rms_z, 95.0)) if len(block_rms_z) else math.nan


def n_mv_gaussian_of_blocks(block_rms: np.ndarray) -> float:
    """Eq. (47) over equal blocks: the window rms is the rms of the block rms values."""
    return gaussian_n_mv(float(np.sqrt(np.mean(np.square(block_rms))))) if len(block_rms) \
        else math.nan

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

"""The comfort scale of the paper's Table 1 (EN 12299 / UIC 513)."""

from __future__ import annotations

import math
from statistics import NormalDist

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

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
Sperling's ride index Wz (Sperling and Betzhold, 1956), from the B-weighted acceleration.

For one sinusoid of amplitude A (cm/s^2) at f (Hz) Sperling's index is
``Wz = 0.896 (A^3 F(f) / f)^(1/10)`` with a frequency correction F; the weighting B(f)
(``weighting.sperling_sections``: B_z vertical, B_y = 1.25 B_z lateral) folds F and the
1/f into one curve, so that ``Wz = (A B(f))^0.3``. For a random signal A is taken as
sqrt(2) times the rms of the B-weighted acceleration (the amplitude of a sine of that rms):
``Wz = (2 * 10^4 mean(a_B^2))^0.15`` with a_B in m/s^2. A tool that uses the rms itself
reads 10 % lower (2^-0.15). docs/methods.md gives the sources and the scale.
"""

from __future__ import annotations

import math

CM = 100.0                 # cm per m: Sperling's formula takes cm/s^2

# Sperling's scale for passenger comfort: each level and its words, a value reading as the
# highest level it reaches (2.4 has reached "clearly noticeable", not yet 2.5's words)
WZ_SCALE = ((0.0, 'below just noticeable'), (1.0, 'just noticeable'),
            (2.0, 'clearly noticeable'), (2.5, 'more pronounced but not unpleasant'),
            (3.0, 'strong, irregular, but still tolerable'), (3.25, 'very irregular'),
            (3.5, 'extremely irregular, unpleasant'),
            (4.0, 'extremely unpleasant, harmful on prolonged exposure'))


def ride_index(mean_square: float) -> float:
    """Wz of the mean square of B-weighted acceleration ((m/s^2)^2); NaN without one."""
    if not mean_square >= 0:
        return math.nan
    return (2.0 * CM * CM * mean_square) ** 0.15


def sine_ride_index(amplitude: float, frequency: float, lateral: bool = False) -> float:
    """
    Sperling's own formula for one sinusoid: 0.896 (A^3 F(f) / f)^(1/10), A in m/s^2.

    F: vertical 0.325 f^2 below 5.9 Hz, 400 / f^2 to 20 Hz, 1 above; lateral 0.8 f^2
    below 5.4 Hz, 650 / f^2 to 26 Hz, 1 above. The check that B(f) is Sperling's curve.
    """
    f = float(frequency)
    if lateral:
        correction = 0.8 * f * f if f < 5.4 else 650.0 / (f * f) if f < 26.0 else 1.0
    else:
        correction = 0.325 * f * f if f < 5.9 else 400.0 / (f * f) if f < 20.0 else 1.0
    return 0.896 * ((amplitude * CM) ** 3 * correction / f) ** 0.1


def scale_description(wz: float) -> str:
    """Sperling's words for a Wz value ('' for NaN)."""
    if math.isnan(wz):
        return ''
    return [words for level, words in WZ_SCALE if wz >= level][-1]

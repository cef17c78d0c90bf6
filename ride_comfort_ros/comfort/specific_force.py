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
What an IMU's "acceleration" is: its unit, and whether gravity is in it.

The estimator expects specific force in m/s^2 with gravity in it (what an accelerometer
measures: 9.81 m/s^2 up at rest). Two other kinds are common in measured data and would
give plausible wrong values:

* **g** (several phone apps and IMU drivers): every value 9.81 times too small.
* **gravity removed** ("linear acceleration", Android's sensor, some drivers): the weighted
  values are right, but the mounting cannot come from gravity; estimated all the same, it
  turns a sensor bias into the vertical and moves the vibration onto another axis.

Both show in one number, the magnitude of the per-axis median specific force over the
mounting window (the statistic the auto mounting takes its direction from): gravity
dominates it however the train moves (curves and braking last seconds, not minutes), and
the vibration, centred on zero, drops out of a median.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

G0 = 9.80665                 # m/s^2, standard gravity: one g
UNITS = ('auto', 'm/s2', 'g')
SCALE = {'m/s2': 1.0, 'g': G0}
TOLERANCE = 0.05             # |median f| within 5 % of one g (in either unit) is that unit
NO_GRAVITY = 1.0             # m/s^2: below this the signal holds no gravity


@dataclass(frozen=True)
class ForceUnits:
    """How to read one point's samples: the scale to m/s^2, and whether to evaluate."""

    scale: float                 # m/s^2 per unit of the samples
    gravity: bool                # gravity is in the signal (the mounting can come from it)
    median: float                # |median specific force| in the samples' own unit
    note: str = ''               # a warning to report (units detected, no gravity)
    refusal: str = ''            # why the point gets no value ('' : it is evaluated)


def median_magnitude(force: np.ndarray) -> float:
    """Magnitude of the per-axis median of ``force`` (n, 3): gravity, in the samples' unit."""
    return float(np.linalg.norm(np.median(np.asarray(force, dtype=float), axis=0)))


def assess_units(median: float, units: str, auto_mounting: bool) -> ForceUnits:
    """
    Decide the unit and the gravity of a point from its ``median`` |specific force|.

    ``units`` 'auto' reads the unit off the median (9.81 m/s^2 or 1 g, each within 5 %);
    'm/s2' or 'g' is the user's word and is followed whatever the median (it is only
    checked for gravity). Without gravity an ``auto_mounting`` point gets no value: the
    direction of up cannot be seen.
    """
    if units not in UNITS:
        raise ValueError(f'units {units!r}: expected one of {", ".join(UNITS)}')
    note = ''
    if units == 'auto':
        if abs(median / G0 - 1.0) <= TOLERANCE:
            units = 'm/s2'
        elif abs(median - 1.0) <= TOLERANCE:
            units = 'g'
            note = f'units: g detected: median |f| {median:.2f}; scaled by {G0} to m/s^2'
        elif median >= NO_GRAVITY:
            return ForceUnits(1.0, True, median, refusal=(
                f'median |f| {median:.3g} is neither {G0:.2f} m/s^2 nor 1 g (within '
                f'{TOLERANCE:.0%}): a broken or mis-scaled sensor? give --units m/s2 or g'))
        else:
            units = 'm/s2'      # too small for g either: a signal without gravity
    scale = SCALE[units]
    if median * scale >= NO_GRAVITY:
        return ForceUnits(scale, True, median, note)
    if auto_mounting:
        return ForceUnits(scale, False, median, refusal=(
            'no gravity in the signal (linear acceleration?): give --mounting ROLL,PITCH,YAW '
            f'(median |f| {median * scale:.3g} m/s^2)'))
    return ForceUnits(scale, False, median, note=(
        f'no gravity in the signal (linear acceleration?): median |f| '
        f'{median * scale:.3g} m/s^2; evaluated with the given mounting'))


def given_units(units: str) -> ForceUnits | None:
    """Return the units when nothing needs measuring ('m/s2' or 'g', a given mounting)."""
    return None if units == 'auto' else ForceUnits(SCALE[units], True, math.nan)

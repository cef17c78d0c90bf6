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
The sensor frame, the last stage of intake: what a point's numbers are as carbody force.

Two things turn a sensor's samples into carbody specific force in m/s^2: their unit (and
whether gravity is in them, ``specific_force``) and the sensor's mounting, a constant
rotation (``mounting``). Each is given or read once off the measuring window's samples, the
units first (the mounting is estimated from scaled samples), then frozen. Samples held for
the window are unscaled; every later sample is scaled as it comes in.
"""

from __future__ import annotations

import numpy as np

from .mounting import estimate_mounting, Mounting, MountingSpec
from .specific_force import assess_units, ForceUnits, given_units, median_magnitude


class SensorFrame:
    """Units and mounting of one point: given, or read off its first window of samples."""

    def __init__(self, spec: MountingSpec | None, units: str):
        self.spec = spec if spec is not None else MountingSpec()     # None: auto, yaw 0
        self.mounting: Mounting | None = None if self.spec.auto else self.spec.given()
        self.units = units                         # 'auto', 'm/s2' or 'g'
        # known at once only when nothing is to be read off the data; else read with the
        # mounting (or over the rate window), and with it the refusal, if any
        self.force_units: ForceUnits | None = given_units(units) if self.mounting else None

    @property
    def known(self) -> bool:
        """Tell whether nothing is left to read off the data."""
        return self.mounting is not None and self.force_units is not None

    def scaled(self, values: np.ndarray) -> np.ndarray:
        """Return ``values`` in m/s^2 once the units are known (unscaled before)."""
        if self.force_units is not None and self.force_units.scale != 1.0:
            return values * self.force_units.scale
        return values

    def settle(self, force: np.ndarray, window: np.ndarray, notes: list[str],
               point: str) -> np.ndarray | None:
        """
        Read what is unknown off ``force[window]``; return ``force`` in m/s^2.

        None: the units refuse the point (``force_units.refusal`` says why). A warning of
        the units (g detected, no gravity) goes to ``notes``.
        """
        if self.force_units is None:    # only the first window's samples are unscaled
            self.force_units = assess_units(median_magnitude(force[window]), self.units,
                                            self.mounting is None)
            if self.force_units.note:
                notes.append(f'{point}: {self.force_units.note}')
            if self.force_units.refusal:
                return None
            if self.force_units.scale != 1.0:
                force = force * self.force_units.scale
        if self.mounting is None:
            self.mounting = estimate_mounting(force[window], self.spec.yaw_deg)
        return force

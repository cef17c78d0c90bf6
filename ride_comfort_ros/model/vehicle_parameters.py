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
The vehicle's parameters as the science modules take them (names of the public contract).

Plain data: the rules a user-given value must follow (units, ranges, geometry) are the
configuration contract's (``parameters``), which builds these; the model, the spectral
prediction and the simulator only read them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ..errors import ParameterError


@dataclass(frozen=True)
class VehicleParameters:
    """The vehicle of the paper's Table 2, in the public parameter names (SI units)."""

    carbody_mass: float
    carbody_pitch_inertia: float
    carbody_length: float
    bogie_pivot_distance: float
    bending_damping_ratio: float
    bogie_mass: float
    bogie_pitch_inertia: float
    bogie_wheelbase: float
    traction_height_carbody: float
    traction_height_bogie: float
    traction_stiffness: float
    traction_damping: float
    secondary_vertical_stiffness: float
    secondary_vertical_damping: float
    secondary_pitch_stiffness: float
    secondary_pitch_damping: float
    primary_vertical_stiffness: float
    primary_vertical_damping: float
    bending_frequency: float | None = None
    EI: float | None = None
    modal_mass: float | None = None

    def replace(self, **changes: Any) -> 'VehicleParameters':
        """
        Return a copy with ``changes`` applied (sweeps; users go through the contract).

        Setting ``EI`` drops ``bending_frequency`` and vice versa: the two are alternative
        specifications of one stiffness, so an override of one replaces the other.
        """
        if 'EI' in changes and 'bending_frequency' in changes:
            raise ParameterError("parameters 'EI' and 'bending_frequency' both set: give one "
                                 'only')
        values = dataclasses.asdict(self)
        if 'EI' in changes:
            values['bending_frequency'] = None
        if 'bending_frequency' in changes:
            values['EI'] = None
        values.update(changes)
        return VehicleParameters(**values)

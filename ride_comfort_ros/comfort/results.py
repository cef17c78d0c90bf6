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

"""What the estimator gives, per point: comfort updates, Cc values and data incidents."""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import NamedTuple

from .indices import comfort_class
from .sampling import NS


@dataclass(frozen=True)
class DataIncident:
    """A data problem on one point, reported once, with the stamp where it starts."""

    point: str
    kind: str    # non_finite | out_of_order | duplicate | gap | rate_mismatch | rate_change |
    #              time_jump
    stamp_ns: int
    detail: str

    def __str__(self) -> str:
        return f'{self.point}: {self.kind} at t = {self.stamp_ns / NS:.6f} s: {self.detail}'


@dataclass(frozen=True)
class ComfortUpdate:
    """The state of one point after a completed block."""

    point: str
    stamp_ns: int                 # end of the block just completed
    block_rms: float              # m/s^2, vertical W_ab weighted; NaN for an excluded block
    n_mv_en12299: float           # standard method, three axes; NaN until a valid block
    n_mv_gaussian: float          # eq. (47), vertical
    warming_up: bool              # fewer than evaluation_blocks valid blocks in the window
    valid_blocks: int             # valid blocks in the evaluation window
    n_mv_vertical_en12299: float = math.nan     # 6 a_ZP95
    a_p95: tuple[float, float, float] = (math.nan, math.nan, math.nan)   # m/s^2, x y z

    @property
    def class_en12299(self) -> str:
        return comfort_class(self.n_mv_en12299)

    @property
    def class_gaussian(self) -> str:
        return comfort_class(self.n_mv_gaussian)


@dataclass(frozen=True)
class ContinuousComfort:
    """Cc_x, Cc_y, Cc_z (m/s^2): weighted rms of the 5 s before ``stamp_ns``; NaN if invalid."""

    point: str
    stamp_ns: int
    cc: tuple[float, float, float]


class StepResult(NamedTuple):
    """What one ``step`` produced."""

    updates: list[ComfortUpdate]
    incidents: list[DataIncident]
    continuous: list[ContinuousComfort]

    def extend(self, other: 'StepResult') -> None:
        self.updates.extend(other.updates)
        self.incidents.extend(other.incidents)
        self.continuous.extend(other.continuous)


def triple(values) -> tuple[float, float, float]:
    """Return three per-axis values (x, y, z) as floats."""
    x, y, z = values
    return float(x), float(y), float(z)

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
How an IMU sits on the carbody: a constant sensor-to-carbody rotation per point.

Angles are those of the sensor frame relative to the carbody frame (x forward, y left,
z up), applied yaw about z, then pitch about the new y, then roll about the new x
(intrinsic Z-Y-X, degrees); a carbody vector is ``f_c = R f_s`` with
``R = Rz(yaw) Ry(pitch) Rx(roll)``.

``auto`` estimates roll and pitch from the **median** specific-force direction of the
record's first minutes: at rest and on average over a run it is gravity, straight up in the
carbody frame. A median of each axis, not a running average, so that curves (lateral
specific force for tens of seconds) and braking do not turn the frame: the rotation is
frozen once estimated, and the carbody's own motion stays in the result. Yaw cannot be
seen from gravity; it is given (default 0).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ..errors import ParameterError

AUTO = 'auto'


@dataclass(frozen=True)
class Mounting:
    """A resolved mounting: angles in degrees, and where they came from."""

    roll_deg: float
    pitch_deg: float
    yaw_deg: float
    source: str                       # 'auto' (estimated) or 'given'

    def matrix(self) -> np.ndarray:
        """R (3, 3) with ``f_carbody = R @ f_sensor``."""
        from scipy.spatial.transform import Rotation
        return Rotation.from_euler('ZYX', [self.yaw_deg, self.pitch_deg, self.roll_deg],
                                   degrees=True).as_matrix()

    def as_dict(self) -> dict:
        return {'roll_deg': self.roll_deg, 'pitch_deg': self.pitch_deg,
                'yaw_deg': self.yaw_deg, 'source': self.source}


@dataclass(frozen=True)
class MountingSpec:
    """What the user asked for: estimate roll and pitch (``auto``) or the given angles."""

    auto: bool = True
    roll_deg: float = 0.0
    pitch_deg: float = 0.0
    yaw_deg: float = 0.0

    def given(self) -> Mounting:
        return Mounting(self.roll_deg, self.pitch_deg, self.yaw_deg, 'given')


def parse_mounting(text: str, where: str) -> MountingSpec:
    """
    ``auto``, ``auto yaw=Y`` or ``ROLL,PITCH,YAW`` (degrees) -> MountingSpec.

    Raises a one-line ParameterError naming ``where`` for anything else.
    """
    words = str(text).strip().split()
    if words and words[0] == AUTO:
        yaw = 0.0
        for word in words[1:]:
            name, _, value = word.partition('=')
            if name != 'yaw' or not value:
                raise ParameterError(f'{where}: mounting {text!r}: after auto only yaw=DEG')
            yaw = _angle(value, text, where)
        return MountingSpec(True, yaw_deg=yaw)
    parts = str(text).replace(' ', '').split(',')
    if len(parts) != 3:
        raise ParameterError(f"{where}: mounting {text!r}: expected 'auto', 'auto yaw=DEG' "
                             "or 'ROLL,PITCH,YAW' in degrees")
    roll, pitch, yaw = (_angle(p, text, where) for p in parts)
    if abs(pitch) >= 90.0:
        raise ParameterError(f'{where}: mounting {text!r}: pitch must be within +-90 deg')
    return MountingSpec(False, roll, pitch, yaw)


def _angle(value: str, text: str, where: str) -> float:
    try:
        angle = float(value)
    except ValueError:
        raise ParameterError(f'{where}: mounting {text!r}: {value!r} is not an angle in '
                             'degrees') from None
    if not math.isfinite(angle) or abs(angle) > 360.0:
        raise ParameterError(f'{where}: mounting {text!r}: {value!r} deg out of range')
    return angle


def estimate_mounting(force: np.ndarray, yaw_deg: float = 0.0) -> Mounting:
    """
    Roll and pitch that turn the median specific force ``force`` (n, 3) straight up.

    The sensor sees carbody gravity ``(0, 0, g)`` as ``R^T (0, 0, g)`` =
    ``g (-sin p, cos p sin r, cos p cos r)``, hence ``r = atan2(f_y, f_z)`` and
    ``p = atan2(-f_x, hypot(f_y, f_z))``; yaw about the vertical leaves gravity alone.
    """
    f = np.median(np.asarray(force, dtype=float), axis=0)
    roll = math.degrees(math.atan2(f[1], f[2]))
    pitch = math.degrees(math.atan2(-f[0], math.hypot(f[1], f[2])))
    return Mounting(roll, pitch, float(yaw_deg), AUTO)

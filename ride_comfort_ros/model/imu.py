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
A carbody accelerometer/gyro as sensor_msgs/Imu sees it (REP 145), without ROS.

The sensor frame is the carbody at the point: x forward, y left, z up. Specific force is
what an accelerometer measures: ``f = a - g_vec``, so ``+9.80665`` on z at rest. A local
nose-up rotation ``phi`` tilts the frame, putting ``(g + a_z) sin(phi)`` on x; nose-up is a
negative rotation about y (y points left), so the gyro's y rate is ``-phi'``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .state_space import CarbodyOutputs
from ..comfort.specific_force import G0 as GRAVITY

# sensor_msgs/Imu: element 0 of a covariance = -1 means "not provided"; all zeros means
# "unknown". The simulated sensor is noiseless, so its covariance is unknown-zero.
NOT_PROVIDED = np.array([-1.0] + [0.0] * 8)
UNKNOWN = np.zeros(9)


@dataclass(frozen=True)
class ImuSamples:
    """IMU readings of one point over a chunk; arrays (n, 3) in the sensor frame."""

    linear_acceleration: np.ndarray   # m/s^2, specific force
    angular_velocity: np.ndarray      # rad/s


def imu_samples(outputs: CarbodyOutputs, point: int) -> ImuSamples:
    """Read the IMU of carbody point ``point`` (index into POINT_NAMES)."""
    a_z = outputs.acceleration[:, point]
    phi = outputs.rotation[:, point]
    n = len(a_z)
    force = np.zeros((n, 3))
    force[:, 0] = (GRAVITY + a_z) * np.sin(phi)
    force[:, 2] = (GRAVITY + a_z) * np.cos(phi)
    rate = np.zeros((n, 3))
    rate[:, 1] = -outputs.rotation_rate[:, point]
    return ImuSamples(linear_acceleration=force, angular_velocity=rate)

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

"""Library results to ROS messages (meanings in ``topics.py``); no science here."""

from __future__ import annotations

from typing import Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import Imu, JointState

from ..diagnostics import PointStatus
from ..estimator import ComfortUpdate, ContinuousComfort
from ..imu import ImuSamples, NOT_PROVIDED, UNKNOWN
from ..messages import comfort_values
from ..topics import AXLE_NAMES, CC_FIELDS, COMFORT_FIELDS

NS = 1_000_000_000


def stamp(nanoseconds: int) -> Time:
    return Time(sec=int(nanoseconds // NS), nanosec=int(nanoseconds % NS))


def imu_messages(stamps_ns: Sequence[int], samples: ImuSamples, frame: str) -> list[Imu]:
    """One sensor_msgs/Imu per sample, REP 145 conventions (see ``imu.py``)."""
    out = []
    for i, t in enumerate(stamps_ns):
        msg = Imu()
        msg.header.stamp = stamp(t)
        msg.header.frame_id = frame
        msg.orientation_covariance = NOT_PROVIDED
        msg.angular_velocity_covariance = UNKNOWN
        msg.linear_acceleration_covariance = UNKNOWN
        w, f = samples.angular_velocity[i], samples.linear_acceleration[i]
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = \
            float(w[0]), float(w[1]), float(w[2])
        msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = \
            float(f[0]), float(f[1]), float(f[2])
        out.append(msg)
    return out


def track_messages(stamps_ns: Sequence[int], eta, eta_dot) -> list[JointState]:
    out = []
    for i, t in enumerate(stamps_ns):
        msg = JointState()
        msg.header.stamp = stamp(t)
        msg.name = list(AXLE_NAMES)
        msg.position = [float(x) for x in eta[i]]
        msg.velocity = [float(x) for x in eta_dot[i]]
        out.append(msg)
    return out


def comfort_message(stamp_ns: int, updates: Sequence[ComfortUpdate]) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp(stamp_ns)
    for u in updates:
        msg.name.extend(f'{u.point}/{f}' for f in COMFORT_FIELDS)
        msg.position.extend(float(x) for x in comfort_values(u))
    return msg


def cc_message(stamp_ns: int, values: Sequence[ContinuousComfort]) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp(stamp_ns)
    for c in values:
        msg.name.extend(f'{c.point}/{f}' for f in CC_FIELDS)
        msg.position.extend(float(x) for x in c.cc)
    return msg


def predicted_message(stamp_ns: int, points: Sequence[str], n_mv: Sequence[float]
                      ) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp(stamp_ns)
    msg.name = [f'{p}/n_mv_gaussian' for p in points]
    msg.position = [float(x) for x in n_mv]
    return msg


def diagnostics_message(stamp_ns: int, statuses: Sequence[PointStatus]) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = stamp(stamp_ns)
    for s in statuses:
        msg.status.append(DiagnosticStatus(
            level=bytes([s.level]), name=s.name, message=s.message,
            hardware_id=s.hardware_id,
            values=[KeyValue(key=k, value=v) for k, v in s.values]))
    return msg

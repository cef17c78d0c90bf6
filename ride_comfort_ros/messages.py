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
The package's messages as CDR bytes, without ROS (rosbags types; see ``topics`` for meaning).

Used by the offline ``simulate`` / ``replay`` commands to write bags that carry exactly what
the nodes publish.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from .bag import typestore
from .cdr import FixedLayoutCodec
from .diagnostics import PointStatus
from .estimator import ComfortUpdate
from .imu import ImuSamples, NOT_PROVIDED, UNKNOWN
from .topics import AXLE_NAMES, COMFORT_FIELDS, frame_id, IMU_TYPE, JOINT_STATE_TYPE

NS = 1_000_000_000
IMU_FIELDS = {'header.stamp.sec': ('i4', 1), 'header.stamp.nanosec': ('u4', 1),
              'angular_velocity.x': ('f8', 1), 'angular_velocity.y': ('f8', 1),
              'angular_velocity.z': ('f8', 1), 'linear_acceleration.x': ('f8', 1),
              'linear_acceleration.y': ('f8', 1), 'linear_acceleration.z': ('f8', 1)}
STAMP_FIELDS = ('header.stamp.sec', 'header.stamp.nanosec')


def _types():
    t = typestore().types
    return (t['std_msgs/msg/Header'], t['builtin_interfaces/msg/Time'],
            t['geometry_msgs/msg/Quaternion'], t['geometry_msgs/msg/Vector3'])


def header(stamp_ns: int, frame: str = '') -> Any:
    header_type, time_type, _, _ = _types()
    return header_type(stamp=time_type(sec=int(stamp_ns // NS), nanosec=int(stamp_ns % NS)),
                       frame_id=frame)


def imu_template(frame: str) -> Any:
    """Build an Imu with the package's conventions: no orientation, unknown covariances."""
    _, _, quaternion, vector = _types()
    imu = typestore().types[IMU_TYPE]
    zero = vector(x=0.0, y=0.0, z=0.0)
    return imu(header=header(0, frame), orientation=quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
               orientation_covariance=NOT_PROVIDED.copy(), angular_velocity=zero,
               angular_velocity_covariance=UNKNOWN.copy(), linear_acceleration=zero,
               linear_acceleration_covariance=UNKNOWN.copy())


def imu_codec(frame: str) -> FixedLayoutCodec:
    """Batch codec of the Imu messages of one frame id."""
    return FixedLayoutCodec(typestore(), IMU_TYPE, imu_template(frame), IMU_FIELDS)


def split_stamps(stamps_ns: np.ndarray) -> dict[str, np.ndarray]:
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    return {'header.stamp.sec': stamps // NS, 'header.stamp.nanosec': stamps % NS}


def joined_stamps(columns: dict[str, np.ndarray]) -> np.ndarray:
    return columns['header.stamp.sec'].astype(np.int64) * NS \
        + columns['header.stamp.nanosec'].astype(np.int64)


class ImuEncoder:
    """Imu rows for one carbody point."""

    def __init__(self, point: str):
        self.codec = imu_codec(frame_id(point))

    def encode(self, stamps_ns: np.ndarray, samples: ImuSamples) -> np.ndarray:
        columns = split_stamps(stamps_ns)
        for i, axis in enumerate('xyz'):
            columns[f'linear_acceleration.{axis}'] = samples.linear_acceleration[:, i]
            columns[f'angular_velocity.{axis}'] = samples.angular_velocity[:, i]
        return self.codec.encode(columns)


class TrackEncoder:
    """sensor_msgs/JointState rows for /track/irregularity (axles 1..4)."""

    def __init__(self):
        joint_state = typestore().types[JOINT_STATE_TYPE]
        template = joint_state(header=header(0), name=list(AXLE_NAMES),
                               position=np.zeros(4), velocity=np.zeros(4),
                               effort=np.zeros(0))
        self.codec = FixedLayoutCodec(typestore(), JOINT_STATE_TYPE, template, {
            'header.stamp.sec': ('i4', 1), 'header.stamp.nanosec': ('u4', 1),
            'position': ('f8', 4), 'velocity': ('f8', 4)})

    def encode(self, stamps_ns: np.ndarray, eta: np.ndarray, eta_dot: np.ndarray) -> np.ndarray:
        return self.codec.encode({**split_stamps(stamps_ns), 'position': eta,
                                  'velocity': eta_dot})


def comfort_message(stamp_ns: int, updates: Sequence[ComfortUpdate]) -> Any:
    """/comfort/n_mv: JointState, names <point>/<field>, values in position."""
    joint_state = typestore().types[JOINT_STATE_TYPE]
    names, values = [], []
    for u in updates:
        for name, value in zip(COMFORT_FIELDS, comfort_values(u)):
            names.append(f'{u.point}/{name}')
            values.append(value)
    return joint_state(header=header(stamp_ns), name=names, position=np.array(values),
                       velocity=np.zeros(0), effort=np.zeros(0))


def comfort_values(update: ComfortUpdate) -> tuple[float, float, float, float]:
    """Values in the order of topics.COMFORT_FIELDS."""
    return (update.n_mv_en12299, update.n_mv_gaussian, 1.0 if update.warming_up else 0.0,
            update.block_rms)


def predicted_message(stamp_ns: int, points: Sequence[str], n_mv: Sequence[float]) -> Any:
    joint_state = typestore().types[JOINT_STATE_TYPE]
    return joint_state(header=header(stamp_ns),
                       name=[f'{p}/n_mv_gaussian' for p in points],
                       position=np.asarray(n_mv, dtype=float), velocity=np.zeros(0),
                       effort=np.zeros(0))


def float64_message(value: float) -> Any:
    return typestore().types['std_msgs/msg/Float64'](data=float(value))


def diagnostics_message(stamp_ns: int, statuses: Sequence[PointStatus]) -> Any:
    t = typestore().types
    status, key_value = t['diagnostic_msgs/msg/DiagnosticStatus'], \
        t['diagnostic_msgs/msg/KeyValue']
    return t['diagnostic_msgs/msg/DiagnosticArray'](header=header(stamp_ns), status=[
        status(level=int(s.level), name=s.name, message=s.message,
               hardware_id=s.hardware_id,
               values=[key_value(key=k, value=v) for k, v in s.values])
        for s in statuses])

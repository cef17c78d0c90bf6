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

"""Imu bags of measured-data kinds, written by rosbags (an independent writer)."""

import numpy as np
from rosbags.rosbag2 import Writer
from rosbags.typesys import get_typestore, Stores

NS = 1_000_000_000
G = 9.80665
START_NS = 1_700_000_000 * NS
STORE = get_typestore(Stores.ROS2_JAZZY)


def uniform_stamps(seconds: float, fs: float) -> np.ndarray:
    """Header stamps (ns) of ``seconds`` at ``fs`` Hz from START_NS."""
    return START_NS + np.round(np.arange(int(seconds * fs)) * NS / fs).astype(np.int64)


def vertical_sine(stamps: np.ndarray, amplitude: float = 0.5, frequency: float = 2.0,
                  gravity: float = G) -> np.ndarray:
    """Specific force (n, 3) of a level sensor: gravity plus a vertical sine (m/s^2)."""
    t = (stamps - stamps[0]) / NS
    force = np.zeros((len(stamps), 3))
    force[:, 2] = gravity + amplitude * np.sin(2 * np.pi * frequency * t)
    return force


def imu_payload(stamp: int, force) -> bytes:
    """One CDR sensor_msgs/msg/Imu with header stamp ``stamp`` (ns) and ``force`` (x, y, z)."""
    types = STORE.types
    vec = types['geometry_msgs/msg/Vector3']
    x, y, z = force
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=stamp // NS, nanosec=stamp % NS),
        frame_id='imu')
    msg = types['sensor_msgs/msg/Imu'](
        header=header,
        orientation=types['geometry_msgs/msg/Quaternion'](x=0, y=0, z=0, w=1),
        orientation_covariance=np.array([-1.0] + [0.0] * 8),
        angular_velocity=vec(x=0.0, y=0.0, z=0.0),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=vec(x=x, y=y, z=z),
        linear_acceleration_covariance=np.zeros(9))
    return bytes(STORE.serialize_cdr(msg, 'sensor_msgs/msg/Imu'))


def write_imu_bag(path, stamps, force, log=None, topic='/imu'):
    """Write a rosbag2 MCAP bag of one Imu topic: header stamps ``stamps``, log ``log``."""
    log = stamps if log is None else log
    with Writer(path, version=9) as writer:
        conn = writer.add_connection(topic, 'sensor_msgs/msg/Imu', typestore=STORE)
        for stamp, logged, f in zip(np.asarray(stamps).tolist(), np.asarray(log).tolist(),
                                    force.tolist()):
            writer.write(conn, logged, imu_payload(stamp, f))
    return path


def write_imu_topics(path, streams):
    """Write a rosbag2 MCAP bag of Imu topics: ``streams`` = {topic: (stamps, force)}."""
    with Writer(path, version=9) as writer:
        for topic, (stamps, force) in streams.items():
            conn = writer.add_connection(topic, 'sensor_msgs/msg/Imu', typestore=STORE)
            for stamp, f in zip(np.asarray(stamps).tolist(), force.tolist()):
                writer.write(conn, stamp, imu_payload(stamp, f))
    return path

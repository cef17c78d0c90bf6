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
One codec for wire and bag: the package's bytes equal rclpy's ``serialize_message``.

The nodes publish ``messages.py``'s bytes (publish_raw) and decode raw subscriptions with
the bag reader's ``ImuDecoder``; this pins every message type they exchange, byte for byte,
against rclpy's own serialisation of the same content, and the decoder against rclpy's.
Byte for byte except CDR alignment padding: Fast CDR leaves it uninitialised (the 4 bytes
after an Imu's frame id were c01c1f2b in one run, 40f1a642 in the next), ours are zeros;
rclpy must also read our bytes back to an equal message. No DDS is started.
"""

import numpy as np
import pytest

from ros_required import import_or_skip  # noqa: I100

import_or_skip('rclpy', 'rclpy not importable: no ROS 2 install here')

from builtin_interfaces.msg import Time  # noqa: E402, I100
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402, I100
from ride_comfort_ros.comfort.estimator import ComfortUpdate, ContinuousComfort  # noqa: E402
from ride_comfort_ros.interface import messages  # noqa: E402, I100
from ride_comfort_ros.interface.diagnostics import point_status  # noqa: E402
from ride_comfort_ros.interface.topics import AXLE_NAMES, frame_id  # noqa: E402
from ride_comfort_ros.model.imu import ImuSamples, NOT_PROVIDED, UNKNOWN  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402, I100
from sensor_msgs.msg import Imu, JointState  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

NS = 1_000_000_000
STAMPS = np.array([0, 1, NS - 1, 1000 * NS + 2_000_000, 2 ** 31 * NS - 1], dtype=np.int64)


def same_bytes(ours: bytes, theirs: bytes, msg_type) -> None:
    """Assert equal bytes but padding, and that rclpy reads ours as it wrote theirs."""
    # rclpy's JointState bytes also carry 4 or 8 trailing bytes past the last field (not
    # initialised either: 507f0000f04e7982 once); ours end at the last field, as rosbags'
    # serialiser ends them, and every reader stops at the last field
    extra = len(theirs) - len(ours)
    assert 0 <= extra <= 8, (len(ours), extra)
    head = np.frombuffer(theirs[:len(ours)], np.uint8)
    for i in np.flatnonzero(np.frombuffer(ours, np.uint8) != head):
        # padding: zeros (ours) up to the next 4- or 8-aligned offset of the CDR body
        end = next(j for j in range(i + 1, i + 9) if (j - 4) % 4 == 0)
        assert not any(ours[i:end]) and end - i <= 7, f'byte {i} differs, not padding'
    assert deserialize_message(ours, msg_type) == deserialize_message(theirs, msg_type)


def _time(ns: int) -> Time:
    return Time(sec=int(ns // NS), nanosec=int(ns % NS))


def _rclpy_imu(t, w, f, frame):
    msg = Imu()
    msg.header.stamp = _time(t)
    msg.header.frame_id = frame
    msg.orientation.w = 1.0
    msg.orientation_covariance = [float(x) for x in NOT_PROVIDED]
    msg.angular_velocity_covariance = [float(x) for x in UNKNOWN]
    msg.linear_acceleration_covariance = [float(x) for x in UNKNOWN]
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = map(float, w)
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = \
        map(float, f)
    return msg


@pytest.mark.parametrize('point', ['centre', 'front', 'rear', 'a_much_longer_point_name'])
def test_imu_rows_are_rclpy_bytes_and_decode_back(point):
    rng = np.random.default_rng(1)
    samples = ImuSamples(linear_acceleration=rng.normal(9.8, 1.0, (len(STAMPS), 3)),
                         angular_velocity=rng.normal(0, 0.01, (len(STAMPS), 3)))
    rows = messages.ImuEncoder(point).encode(STAMPS, samples)
    theirs = [serialize_message(_rclpy_imu(t, w, f, frame_id(point))) for t, w, f in
              zip(STAMPS, samples.angular_velocity, samples.linear_acceleration)]
    for row, their in zip(rows, theirs):
        same_bytes(row.tobytes(), their, Imu)
    stamps, force, problems = messages.ImuDecoder('/x').decode(theirs)
    assert not problems and stamps.tolist() == STAMPS.tolist()
    assert np.array_equal(force, samples.linear_acceleration)


def test_track_rows_are_rclpy_bytes():
    rng = np.random.default_rng(2)
    eta, rate = rng.normal(0, 1e-3, (len(STAMPS), 4)), rng.normal(0, 1e-2, (len(STAMPS), 4))
    rows = messages.TrackEncoder().encode(STAMPS, eta, rate)
    for row, t, e, r in zip(rows, STAMPS, eta, rate):
        msg = JointState()
        msg.header.stamp = _time(t)
        msg.name = list(AXLE_NAMES)
        msg.position, msg.velocity = [float(x) for x in e], [float(x) for x in r]
        same_bytes(row.tobytes(), serialize_message(msg), JointState)


def _update(point, n_mv):
    return ComfortUpdate(point=point, stamp_ns=1005 * NS, block_rms=0.21, n_mv_en12299=n_mv,
                         n_mv_gaussian=1.9, warming_up=True, valid_blocks=3,
                         n_mv_vertical_en12299=1.4, a_p95=(0.01, 0.0, 0.23))


def test_comfort_point_cc_predicted_float64_clock_are_rclpy_bytes():
    updates = [_update('centre', 1.5), _update('rear', 2.25)]
    ours = messages.cdr(messages.comfort_message(1005 * NS, updates))
    msg = JointState()
    msg.header.stamp = _time(1005 * NS)
    fields = ('n_mv_en12299', 'n_mv_gaussian', 'warming_up', 'block_rms',
              'n_mv_vertical_en12299')
    msg.name = [f'{u.point}/{f}' for u in updates for f in fields]
    msg.position = [float(x) for u in updates for x in messages.comfort_values(u)]
    same_bytes(ours, serialize_message(msg), JointState)

    cc = [ContinuousComfort('front', 1006 * NS, (0.01, 0.02, 0.2))]
    msg = JointState()
    msg.header.stamp = _time(1006 * NS)
    msg.name, msg.position = ['front/cc_x', 'front/cc_y', 'front/cc_z'], [0.01, 0.02, 0.2]
    same_bytes(messages.cdr(messages.cc_message(1006 * NS, cc)), serialize_message(msg),
               JointState)

    msg = JointState()
    msg.header.stamp = _time(7)
    msg.name, msg.position = ['centre/n_mv_gaussian', 'front/n_mv_gaussian'], [1.9, 1.8]
    same_bytes(messages.cdr(messages.predicted_message(7, ['centre', 'front'], [1.9, 1.8])),
               serialize_message(msg), JointState)
    same_bytes(messages.cdr(messages.float64_message(2.5)), serialize_message(Float64(data=2.5)),
               Float64)
    # /comfort/<point>/n_mv: one point, its fields in their fixed order, valid blocks last
    msg = JointState()
    msg.header.stamp = _time(1005 * NS)
    msg.name = list(fields) + ['valid_blocks']
    msg.position = [float(x) for x in messages.comfort_values(updates[1])] + [3.0]
    same_bytes(messages.cdr(messages.point_message(updates[1])), serialize_message(msg),
               JointState)
    same_bytes(messages.cdr(messages.clock_message(1_500_000_001)),
               serialize_message(Clock(clock=Time(sec=1, nanosec=500_000_001))), Clock)


def test_diagnostics_are_rclpy_bytes():
    statuses = [point_status('centre', _update('centre', 1.5), extra=(('sample_rate', '500'),)),
                point_status('rear', None, received=False)]
    msg = DiagnosticArray()
    msg.header.stamp = _time(1010 * NS)
    for s in statuses:
        msg.status.append(DiagnosticStatus(
            level=bytes([s.level]), name=s.name, message=s.message, hardware_id=s.hardware_id,
            values=[KeyValue(key=k, value=v) for k, v in s.values]))
    same_bytes(messages.cdr(messages.diagnostics_message(1010 * NS, statuses)),
               serialize_message(msg), DiagnosticArray)


def test_speed_and_condition_are_rclpy_bytes():
    from geometry_msgs.msg import TwistStamped
    from std_msgs.msg import String
    msg = TwistStamped()
    msg.header.stamp = _time(1000 * NS + 100_000_000)
    msg.header.frame_id = 'carbody'
    msg.twist.linear.x = 69.44
    ours = messages.cdr(messages.speed_message(1000 * NS + 100_000_000, 69.44))
    same_bytes(ours, serialize_message(msg), TwistStamped)
    stamps, speeds = messages.decode_speeds([serialize_message(msg)])
    assert stamps.tolist() == [1000 * NS + 100_000_000] and speeds.tolist() == [69.44]
    text = '{"bending_frequency": {"value": 8.0, "ci95": [7.9, 8.1]}}'
    same_bytes(messages.cdr(messages.string_message(text)), serialize_message(String(data=text)),
               String)


def test_gnss_fixes_are_rclpy_bytes_and_every_speed_source_decodes_as_rclpy_made_it():
    # issue 28: the simulator's NavSatFix is rclpy's bytes; the running rule's decoder reads
    # rclpy-made TwistStamped, TwistWithCovarianceStamped, Odometry and NavSatFix (the
    # speed as the magnitude of the linear velocity, m/s)
    from geometry_msgs.msg import TwistStamped, TwistWithCovarianceStamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import NavSatFix
    fix = NavSatFix()
    fix.header.stamp = _time(1000 * NS + 200_000_000)
    fix.header.frame_id = 'gnss'
    fix.status.status, fix.status.service = 0, 1
    fix.latitude, fix.longitude, fix.altitude = 50.0123456789, 10.0098765432, 231.5
    fix.position_covariance = [2.25, 0.0, 0.0, 0.0, 2.25, 0.0, 0.0, 0.0, 9.0]
    fix.position_covariance_type = 2
    ours = messages.cdr(messages.gnss_message(1000 * NS + 200_000_000, 50.0123456789,
                                              10.0098765432, 231.5, (2.25, 2.25, 9.0)))
    same_bytes(ours, serialize_message(fix), NavSatFix)
    fix.status.status = -1
    stamps, columns, good, problems = messages.MotionDecoder(
        '/fix', 'sensor_msgs/msg/NavSatFix').decode([serialize_message(fix)])
    assert good.tolist() == [True] and not problems
    assert stamps.tolist() == [1000 * NS + 200_000_000]
    assert (columns['status.status'].tolist(), columns['latitude'].tolist(),
            columns['longitude'].tolist()) == ([-1.0], [50.0123456789], [10.0098765432])
    twist = TwistStamped()
    twist.header.stamp, twist.header.frame_id = _time(1000 * NS), 'gps'
    twist.twist.linear.x, twist.twist.linear.y = 3.0, 4.0        # nmea's east and north
    covariance = TwistWithCovarianceStamped()
    covariance.header.stamp = _time(1000 * NS)
    covariance.twist.twist.linear.x = 5.0
    odometry = Odometry()
    odometry.header.stamp, odometry.header.frame_id = _time(1000 * NS), 'odom'
    odometry.child_frame_id = 'base_link'
    odometry.twist.twist.linear.x, odometry.twist.twist.linear.z = 4.0, 3.0
    for msg, typename in ((twist, 'geometry_msgs/msg/TwistStamped'),
                          (covariance, 'geometry_msgs/msg/TwistWithCovarianceStamped'),
                          (odometry, 'nav_msgs/msg/Odometry')):
        stamps, columns, good, _ = messages.MotionDecoder('/v', typename).decode(
            [serialize_message(msg)] * 3)
        assert stamps.tolist() == [1000 * NS] * 3 and columns['speed'].tolist() == [5.0] * 3

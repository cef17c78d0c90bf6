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

The one codec of the project: the offline ``simulate`` / ``replay`` commands write these
bytes into bags, the nodes publish the same bytes (no rclpy message objects are built) and
the estimator node batch-decodes what its raw subscriptions receive with ``ImuDecoder``,
the bag reader's decoder.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from .diagnostics import PointStatus
from .topics import (AXLE_NAMES, CC_FIELDS, COMFORT_FIELDS, frame_id, GNSS_FRAME, IMU_TYPE,
                     ISO2631_FIELDS, JOINT_STATE_TYPE, LOCATED_FIELDS, METHOD_FIELDS,
                     NAVSAT_TYPE, ODOMETRY_TYPE, POINT_FIELDS, SEAT_FIELDS, SPEED_FRAME,
                     SPEED_STEP, SPEED_TYPE, STRING_TYPE, TWIST_COVARIANCE_TYPE)
from ..bags.cdr import FixedLayoutCodec, LITTLE_ENDIAN_CDR
from ..bags.writer import typestore
from ..comfort.estimator import ComfortUpdate, ContinuousComfort
from ..comfort.periods import message_stamp, PeriodValues
from ..comfort.seat_comfort import SeatUpdate
from ..errors import StampError
from ..model.imu import ImuSamples, NOT_PROVIDED, UNKNOWN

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


STAMP_RANGE_NS = (np.iinfo(np.int32).min * NS, (np.iinfo(np.int32).max + 1) * NS - 1)


def split_stamps(stamps_ns: np.ndarray) -> dict[str, np.ndarray]:
    """builtin_interfaces/Time fields of ns stamps; refuses what int32 seconds cannot hold."""
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    if len(stamps) and (stamps.min() < STAMP_RANGE_NS[0] or stamps.max() > STAMP_RANGE_NS[1]):
        bad = stamps[(stamps < STAMP_RANGE_NS[0]) | (stamps > STAMP_RANGE_NS[1])][0]
        raise StampError(f'stamp {bad / NS:.9g} s: outside the int32 seconds of a ROS '
                         'header stamp (1901-12-13 to 2038-01-19 UTC)')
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


def named_values(stamp_ns: int, names: Sequence[str], values: Sequence[float]) -> Any:
    """Return the JointState every comfort topic uses: ``names``, ``values`` in position."""
    return typestore().types[JOINT_STATE_TYPE](
        header=header(stamp_ns), name=list(names), position=np.array(values, dtype=float),
        velocity=np.zeros(0), effort=np.zeros(0))


def comfort_message(stamp_ns: int, updates: Sequence[ComfortUpdate]) -> Any:
    """/comfort/n_mv: JointState, names <point>/<field>, values in position."""
    names, values = [], []
    for u in updates:
        for name, value in zip(COMFORT_FIELDS, comfort_values(u)):
            names.append(f'{u.point}/{name}')
            values.append(value)
    return named_values(stamp_ns, names, values)


def point_message(update: ComfortUpdate) -> Any:
    """/comfort/<point>/n_mv: JointState stamped with the block end, names POINT_FIELDS."""
    values = comfort_values(update) + (float(update.valid_blocks),)
    return named_values(update.stamp_ns, POINT_FIELDS, values)


def located_message(update: ComfortUpdate, place: dict[str, float], running: float) -> Any:
    """
    /comfort/<point>/located: an update's N_MV with its block's place (LOCATED_FIELDS).

    ``running``: 1 the block counted, 0 the vehicle stood, NaN not judged (its data
    excluded it) (``comfort.history.running_state``).
    """
    return named_values(update.stamp_ns, LOCATED_FIELDS,
                        (update.n_mv_en12299, place['lat'], place['lon'], place['distance_m'],
                         place['speed_kmh'], running))


def seat_values(update: SeatUpdate) -> tuple[float, ...]:
    """One seat's rolling N_VA, in the order of topics.SEAT_FIELDS."""
    values = (update.n_va, update.a_zp95_floor, update.a_ya95, update.a_za95, update.a_xd95,
              update.valid_blocks, 1.0 if update.warming_up else 0.0)
    assert len(values) == len(SEAT_FIELDS), 'one value per field'
    return tuple(map(float, values))


def seat_message(update: SeatUpdate) -> Any:
    """/comfort/seat/<name>/n_va: JointState stamped with the block end, names SEAT_FIELDS."""
    return named_values(update.stamp_ns, SEAT_FIELDS, seat_values(update))


def comfort_values(update: ComfortUpdate) -> tuple[float, ...]:
    """Values in the order of topics.COMFORT_FIELDS."""
    return (update.n_mv_en12299, update.n_mv_gaussian, 1.0 if update.warming_up else 0.0,
            update.block_rms, update.n_mv_vertical_en12299)


def cc_message(stamp_ns: int, values: Sequence[ContinuousComfort]) -> Any:
    """/comfort/cc: JointState, names <point>/cc_x|cc_y|cc_z, m/s^2 in position."""
    return named_values(stamp_ns, [f'{c.point}/{name}' for c in values for name in CC_FIELDS],
                        [x for c in values for x in c.cc])


def period_values(period: PeriodValues) -> tuple[float, ...]:
    """One point's values over a closed period, in the order of topics.METHOD_FIELDS."""
    v = period.values
    values = ((v['n_vd'],) + tuple(v['iso2631'][key][axis] for key in ISO2631_FIELDS
                                   for axis in 'xyz')
              + tuple(v['sperling_wz'][axis] for axis in 'xyz')
              + (v['n_mv_en12299'], v['valid_blocks'],
                 (period.end_ns - period.start_ns) / NS))
    assert len(values) == len(METHOD_FIELDS), 'one value per field'
    return tuple(map(float, values))


def named_period_values(period: PeriodValues) -> tuple[tuple[str, float], ...]:
    """(field, value) of ``period_values``, and ``end_stamp`` (s): what a status shows."""
    return tuple(zip(METHOD_FIELDS, period_values(period))) + (('end_stamp',
                                                                period.end_ns / NS),)


def methods_message(periods: Sequence[PeriodValues]) -> Any:
    """/comfort/methods: JointState stamped with the period's end, names <point>/<field>."""
    names = [f'{p.point}/{name}' for p in periods for name in METHOD_FIELDS]
    values = [x for p in periods for x in period_values(p)]
    return named_values(message_stamp(list(periods)), names, values)


def point_methods_message(period: PeriodValues) -> Any:
    """/comfort/<point>/methods: one point's part of ``methods_message`` (names METHOD_FIELDS)."""
    return named_values(period.end_ns, METHOD_FIELDS, period_values(period))


def point_cc_message(stamp_ns: int, value: ContinuousComfort) -> Any:
    """/comfort/<point>/cc: one point's part of ``cc_message``, names CC_FIELDS."""
    return named_values(stamp_ns, CC_FIELDS, value.cc)


def predicted_message(stamp_ns: int, points: Sequence[str], n_mv: Sequence[float]) -> Any:
    return named_values(stamp_ns, [f'{p}/n_mv_gaussian' for p in points], n_mv)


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


def clock_message(stamp_ns: int) -> Any:
    """/clock: rosgraph_msgs/Clock at ``stamp_ns``."""
    t = typestore().types
    return t['rosgraph_msgs/msg/Clock'](clock=header(stamp_ns).stamp)


def speed_message(stamp_ns: int, speed: float) -> Any:
    """/vehicle/speed: geometry_msgs/TwistStamped, ``speed`` (m/s) forward in the carbody."""
    t = typestore().types
    vector = t['geometry_msgs/msg/Vector3']
    twist = t['geometry_msgs/msg/Twist'](linear=vector(x=float(speed), y=0.0, z=0.0),
                                         angular=vector(x=0.0, y=0.0, z=0.0))
    return t[SPEED_TYPE](header=header(stamp_ns, SPEED_FRAME), twist=twist)


def gnss_message(stamp_ns: int, latitude: float, longitude: float, altitude: float,
                 covariance: Sequence[float]) -> Any:
    """
    /vehicle/gnss/fix: sensor_msgs/NavSatFix, a fix (deg WGS84, m) with its ENU variances.

    ``covariance``: the east, north and up variances (m^2) on the diagonal, type
    DIAGONAL_KNOWN; status STATUS_FIX, service SERVICE_GPS.
    """
    t = typestore().types
    status = t['sensor_msgs/msg/NavSatStatus'](status=0, service=1)
    east, north, up = (float(c) for c in covariance)
    return t[NAVSAT_TYPE](header=header(stamp_ns, GNSS_FRAME), status=status,
                          latitude=float(latitude), longitude=float(longitude),
                          altitude=float(altitude),
                          position_covariance=np.diag([east, north, up]).ravel(),
                          position_covariance_type=2)


def speed_stamps(stamps_ns: np.ndarray, start_ns: int) -> list[int]:
    """Return the stamps among ``stamps_ns`` on the /vehicle/speed grid (every 0.1 s)."""
    step = int(round(SPEED_STEP * NS))
    stamps = np.asarray(stamps_ns, np.int64)
    return [int(s) for s in stamps[(stamps - start_ns) % step == 0]]


def string_message(text: str) -> Any:
    """std_msgs/String (the condition's JSON)."""
    return typestore().types[STRING_TYPE](data=str(text))


def decode_speeds(payloads: Sequence[bytes]) -> tuple[np.ndarray, np.ndarray]:
    """/vehicle/speed messages -> (stamps ns, twist.linear.x m/s)."""
    store = typestore()
    stamps, speeds = [], []
    for raw in payloads:
        m = store.deserialize_cdr(bytes(raw), SPEED_TYPE)
        stamps.append(m.header.stamp.sec * NS + m.header.stamp.nanosec)
        speeds.append(m.twist.linear.x)
    return np.array(stamps, np.int64), np.array(speeds, float)


def prepare_codecs(typenames: Sequence[str]) -> None:
    """
    Build the type store and the codecs of ``typenames`` now, not at their first message.

    A node calls it at start-up: the first use takes ~0.3 s (the store, then code generated
    per type), a stall in its first drain otherwise.
    """
    store = typestore()
    for name in typenames:
        store.get_msgdef(name)


def cdr(message: Any) -> bytes:
    """
    Serialise a message as the wire and the bags carry it (CDR with its 4-byte header).

    The same bytes that ``rclpy.serialization.serialize_message`` makes (tested per type),
    so a node publishes them as they are (``Publisher.publish(bytes)``: publish_raw).
    """
    return bytes(typestore().serialize_cdr(message, message.__msgtype__))


ACCELERATION_FIELDS = ('linear_acceleration.x', 'linear_acceleration.y',
                       'linear_acceleration.z')


def _same_length_rows(raw: list[bytes]):
    """(length, indices, rows (m, length) uint8) for each message length in ``raw``."""
    lengths = np.fromiter(map(len, raw), dtype=np.int64, count=len(raw))
    for length in np.unique(lengths):
        idx = np.flatnonzero(lengths == length)
        joined = b''.join(raw) if len(idx) == len(raw) else b''.join(raw[i] for i in idx)
        yield int(length), idx, np.frombuffer(joined, np.uint8).reshape(len(idx), -1)


class ImuDecoder:
    """
    Header stamps and specific force (n, 3) from raw Imu messages of one topic.

    Little-endian CDR goes through the batch codec, one layout per message length (the
    frame id fixes it); anything else (big-endian CDR, ROS 1) through rosbags, one message
    at a time. Messages that cannot be decoded are counted and reported.
    """

    def __init__(self, topic: str):
        self.topic = topic
        self._codecs: dict[int, FixedLayoutCodec | None] = {}

    def decode(self, raw: list[bytes], encoding: str = 'cdr'
               ) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """Header stamps (ns), specific force (n, 3) and problems of the decodable messages."""
        stamps, values, good, problems = self.decode_rows(raw, encoding)
        return stamps[good], values[good], problems

    def decode_rows(self, raw: list[bytes], encoding: str = 'cdr'
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
        """Like ``decode``, one row per message, with the mask of the decodable ones."""
        problems: list[str] = []
        stamps = np.empty(len(raw), dtype=np.int64)
        values = np.empty((len(raw), 3))
        if encoding == 'ros1':
            self._batch_ros1(raw, stamps, values)
        else:
            self._batch(raw, stamps, values, problems)
        good = stamps >= 0
        if not good.all():
            problems.append(f'{self.topic}: {int((~good).sum())} message(s) undecodable or '
                            'stamped before 1970; skipped')
        return stamps, values, good, problems

    def _batch(self, raw: list[bytes], stamps: np.ndarray, values: np.ndarray,
               problems: list[str]) -> None:
        for length, idx, rows in _same_length_rows(raw):
            codec = self._codec(length, raw[idx[0]], problems)
            batch = np.all(rows[:, :4] == np.frombuffer(LITTLE_ENDIAN_CDR, np.uint8), axis=1) \
                if codec is not None else np.zeros(len(idx), bool)
            if batch.any():
                good = rows[batch] if not batch.all() else rows
                stamps[idx[batch]] = joined_stamps(codec.decode(good, list(STAMP_FIELDS)))
                # x, y, z are consecutive float64 in the layout: one (n, 3) view
                x = codec.offsets['linear_acceleration.x']
                values[idx[batch]] = np.ascontiguousarray(good[:, x:x + 24]).view('<f8')
            for i in idx[~batch]:
                stamps[i], values[i] = self._one(raw[i], 'cdr')

    def _batch_ros1(self, raw: list[bytes], stamps: np.ndarray, values: np.ndarray) -> None:
        """
        Decode ROS 1 Imu messages in batches of one layout.

        ROS 1 Imu, packed little-endian: seq, secs, nsecs (uint32), frame_id (uint32 length
        + bytes), then 4 + 9 + 3 + 9 float64 before linear_acceleration. A frame id of L
        bytes makes every message 312 + L long, so same-length messages share one layout;
        rosbags deserialises one message per call (24 000 msg/s here), far too slow for
        archives. Checked against rosbags' ``deserialize_ros1`` in the tests.
        """
        for length, idx, rows in _same_length_rows(raw):
            frame = rows[:, 12:16].copy().view('<u4')[:, 0] if length >= 16 else None
            fits = frame is not None and np.all(frame == length - 312)
            if not fits:
                for i in idx:
                    stamps[i], values[i] = self._one(raw[i], 'ros1')
                continue
            time = rows[:, 4:12].copy().view('<u4')
            stamps[idx] = time[:, 0].astype(np.int64) * NS + time[:, 1].astype(np.int64)
            x = int(length) - 312 + 216
            values[idx] = rows[:, x:x + 24].copy().view('<f8')

    @staticmethod
    def _one(data: bytes, encoding: str) -> tuple[int, tuple[float, float, float]]:
        try:
            if encoding == 'ros1':
                message = typestore('ROS1_NOETIC').deserialize_ros1(bytes(data), IMU_TYPE)
            else:
                message = typestore().deserialize_cdr(bytes(data), IMU_TYPE)
        except Exception:   # noqa: BLE001 - counted and reported by the caller
            return -1, (math.nan, math.nan, math.nan)
        stamp, a = message.header.stamp, message.linear_acceleration
        return stamp.sec * NS + stamp.nanosec, (a.x, a.y, a.z)

    def _codec(self, length: int, example: bytes, problems: list[str]):
        if length not in self._codecs:
            try:
                message = typestore().deserialize_cdr(bytes(example), IMU_TYPE)
                codec = imu_codec(message.header.frame_id)
                x, y, z = (codec.offsets[f] for f in ACCELERATION_FIELDS)
                if (y, z) != (x + 8, x + 16):      # CDR aligns Vector3: never seen otherwise
                    raise ValueError('linear_acceleration fields not consecutive')
                self._codecs[length] = codec if codec.size == length else None
            except Exception as exc:   # noqa: BLE001 - any undecodable message is reported
                problems.append(f'{self.topic}: message of {length} bytes is not a valid '
                                f'sensor_msgs/msg/Imu ({type(exc).__name__}); skipped')
                self._codecs[length] = None
        return self._codecs[length]


# the speed and position topics a recording may carry: the numeric fields read of each
_VELOCITY = ('twist.linear.x', 'twist.linear.y', 'twist.linear.z')
_NESTED_VELOCITY = tuple(f'twist.{f}' for f in _VELOCITY)
MOTION_FIELDS = {SPEED_TYPE: _VELOCITY, TWIST_COVARIANCE_TYPE: _NESTED_VELOCITY,
                 ODOMETRY_TYPE: _NESTED_VELOCITY,
                 NAVSAT_TYPE: ('status.status', 'latitude', 'longitude')}
_CODES = {'status.status': 'i1'}


class MotionDecoder:
    """
    Header stamps and the numeric fields of speed or GNSS messages of one topic, in batches.

    As ``ImuDecoder``: one ``FixedLayoutCodec`` per message length, its layout taken from
    the first message of that length as rosbags decodes it (the frame ids fix the length);
    big-endian CDR and ROS 1 go through rosbags one message at a time. ``decode`` returns
    (stamps ns, {field: values}, mask of the decodable messages, problems); a twist's or
    odometry's ``speed`` is the magnitude of its linear velocity (m/s), whatever its frame.
    """

    def __init__(self, topic: str, typename: str):
        self.topic, self.typename = topic, typename
        self.fields = MOTION_FIELDS[typename]
        self._codecs: dict[int, FixedLayoutCodec | None] = {}

    def decode(self, raw: list[bytes], encoding: str = 'cdr'
               ) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray, list[str]]:
        n = len(raw)
        stamps = np.full(n, -1, dtype=np.int64)
        columns = {f: np.full(n, np.nan) for f in self.fields}
        problems: list[str] = []
        if encoding == 'ros1':
            for i, data in enumerate(raw):
                self._one(data, 'ros1', i, stamps, columns)
        else:
            for length, idx, rows in _same_length_rows(raw):
                codec = self._codec(length, raw[idx[0]])
                batch = np.all(rows[:, :4] == np.frombuffer(LITTLE_ENDIAN_CDR, np.uint8),
                               axis=1) if codec is not None else np.zeros(len(idx), bool)
                if codec is not None and batch.any():
                    got = codec.decode(rows[batch], [*STAMP_FIELDS, *self.fields])
                    stamps[idx[batch]] = joined_stamps(got)
                    for f in self.fields:
                        columns[f][idx[batch]] = got[f]
                for i in idx[~batch]:
                    self._one(raw[i], 'cdr', int(i), stamps, columns)
        good = stamps >= 0
        if not good.all():
            problems.append(f'{self.topic}: {int((~good).sum())} message(s) undecodable as '
                            f'{self.typename} or stamped before 1970; skipped')
        if self.typename != NAVSAT_TYPE:
            columns = {'speed': np.sqrt(sum(columns[f] ** 2 for f in self.fields))}
        return stamps, columns, good, problems

    def _one(self, data: bytes, encoding: str, i: int, stamps: np.ndarray,
             columns: dict[str, np.ndarray]) -> None:
        try:
            if encoding == 'ros1':
                message = typestore('ROS1_NOETIC').deserialize_ros1(bytes(data), self.typename)
            else:
                message = typestore().deserialize_cdr(bytes(data), self.typename)
        except Exception:   # noqa: BLE001 - counted and reported by the caller
            return
        stamps[i] = message.header.stamp.sec * NS + message.header.stamp.nanosec
        for f in self.fields:
            value: Any = message
            for part in f.split('.'):
                value = getattr(value, part)
            columns[f][i] = float(value)

    def _codec(self, length: int, example: bytes) -> FixedLayoutCodec | None:
        if length not in self._codecs:
            try:
                message = typestore().deserialize_cdr(bytes(example), self.typename)
                spec = {f: (_CODES.get(f, 'f8'), 1) for f in self.fields}
                codec = FixedLayoutCodec(typestore(), self.typename, message,
                                         {**dict.fromkeys(STAMP_FIELDS[:1], ('i4', 1)),
                                          STAMP_FIELDS[1]: ('u4', 1), **spec})
                self._codecs[length] = codec if codec.size == length else None
            except Exception:   # noqa: BLE001 - then one message at a time, reported there
                self._codecs[length] = None
        return self._codecs[length]

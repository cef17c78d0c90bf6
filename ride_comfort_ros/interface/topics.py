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
Topic names, message types and frame ids: the package's ROS interface, in one place.

The offline command line writes bags with exactly these, and the nodes publish them. The
names below are those of a node in the root namespace: the nodes use them relative
(``node_topic``), so that in a namespace (``/veh1``, ``PushRosNamespace``, ``-r __ns:=``)
every topic moves with the node (``/veh1/comfort/n_mv``); ``/diagnostics`` and ``/clock``
stay global, as ROS requires. A topic a user names (``imu_topics``) is taken as ROS takes
it: absolute as given, relative in the node's namespace; in a bag, relative means under
the root (``resolve``).

* ``/carbody/<point>/imu`` (sensor_msgs/msg/Imu), frame ``carbody_<point>``: REP 145
  specific force (z up, +9.80665 m/s^2 at rest), pitch rate on y; no orientation.
* ``/track/irregularity`` (sensor_msgs/msg/JointState): ``name`` = axle_1..axle_4 (axle 1
  leads), ``position`` = vertical irregularity under the axle (m, up positive),
  ``velocity`` = its time derivative (m/s); ``effort`` empty.
* ``/comfort/n_mv`` (sensor_msgs/msg/JointState), stamped with the end of the latest block:
  for every point, ``name`` entries ``<point>/n_mv_en12299``, ``<point>/n_mv_gaussian``,
  ``<point>/warming_up`` (1 while the 5-min window is incomplete, else 0) and
  ``<point>/block_rms`` (W_ab-weighted vertical rms of the last 5-s block, m/s^2; NaN if
  excluded), ``<point>/n_mv_vertical_en12299`` (6 a_ZP95, the vertical part), values in
  ``position``. ``n_mv_en12299`` is the standard method over three axes.
* ``/comfort/cc`` (sensor_msgs/msg/JointState), every second of data: continuous comfort,
  names ``<point>/cc_x``, ``<point>/cc_y``, ``<point>/cc_z`` (5-s weighted rms, m/s^2; NaN
  while not valid), values in ``position``.
* ``/comfort/<point>/n_mv`` (sensor_msgs/msg/JointState), stamped with the block end: one
  point's update, ``name`` = ``POINT_FIELDS`` in that fixed order (``n_mv_en12299`` first,
  so ``position[0]``; ``warming_up`` 1/0 and ``valid_blocks``, the count of valid blocks in
  its window, tell a warming-up value from a whole 5-min N_MV).
* ``/comfort/methods`` (sensor_msgs/msg/JointState), once per closed evaluation period
  (``comfort.periods``), stamped with the end of its last block: for every point that
  closed it, ``name`` entries ``<point>/<field>`` for ``METHOD_FIELDS``, values in
  ``position``: N_VD, ISO 2631-1 a_w rms (m/s^2), VDV (m/s^1.75), MTVV (m/s^2) and crest
  factor per axis, Sperling's Wz per axis, N_MV over the period, its valid blocks and its
  duration (s, from the period start to the end of the point's last block in it).
* ``/comfort/<point>/methods`` and ``/comfort/<point>/cc`` (sensor_msgs/msg/JointState):
  one point's part of ``/comfort/methods`` and ``/comfort/cc``, the same values (the
  methods stamped with the end of that point's last block in the period), ``name`` =
  ``METHOD_FIELDS`` and ``CC_FIELDS`` in that fixed order. A reader that takes
  values by index (Foxglove's plots) reads these: in the shared messages a point that
  lags or has stopped is missing, and every index after it would name another point.
* ``/comfort/<point>/located`` (sensor_msgs/msg/JointState), stamped with the block end,
  beside ``/comfort/<point>/n_mv`` where the estimator reads a speed or GNSS source: ``name``
  = ``LOCATED_FIELDS`` in that fixed order: the rolling N_MV, the block end's latitude and
  longitude (deg WGS84; NaN without a fix), distance travelled (m) and speed (km/h), and
  ``running`` (1 when the block counted, 0 when the vehicle stood, NaN when its data
  excluded it first: docs/running.md).
* ``/comfort/seat/<name>/n_va`` (sensor_msgs/msg/JointState), per seat (``seats``), stamped
  with the end of each block closed on its three sensors: ``name`` = ``SEAT_FIELDS`` in that
  fixed order (``n_va`` first, so ``position[0]``): EN 12299 N_VA over the last
  ``evaluation_blocks`` blocks valid on floor, seat pan and backrest (NaN before the
  first), its four P95 (m/s^2: floor z, seat pan y and z, backrest x with W_c), the count
  of those blocks and ``warming_up`` (1 while fewer than ``evaluation_blocks``, else 0).
* ``/comfort/predicted_n_mv`` (sensor_msgs/msg/JointState, transient local): the spectral
  model's eq. (47) value, names ``<point>/n_mv_gaussian``.
* ``/diagnostics`` (diagnostic_msgs/msg/DiagnosticArray): one status per point, and
  ``ride_comfort: condition`` when the estimator identifies the vehicle.
* ``/vehicle/speed`` (geometry_msgs/msg/TwistStamped), frame ``carbody``, 10 Hz of data:
  the running speed in ``twist.linear.x`` (m/s, forward positive), the rest zero.
  ``identify`` and the estimator read it (any publisher of this type and meaning will do).
  On a route it follows the speed profile (0 at a standstill).
* ``/vehicle/gnss/fix`` (sensor_msgs/msg/NavSatFix), frame ``gnss``, on a route only, at
  ``gnss_rate`` Hz of data: the antenna (carbody centre) position with the receiver's
  noise, latitude and longitude in degrees WGS84, altitude in m; ``status.status`` 0
  (STATUS_FIX), ``status.service`` 1 (GPS), ``position_covariance`` the diagonal east,
  north, up of the noise (m^2), ``position_covariance_type`` 2 (DIAGONAL_KNOWN).
* ``/vehicle/condition`` (std_msgs/msg/String, transient local): the estimator's latest
  identification as one JSON object, the ``identify --json`` contract.
"""

from __future__ import annotations


IMU_TYPE = 'sensor_msgs/msg/Imu'
JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
FLOAT64_TYPE = 'std_msgs/msg/Float64'
DIAGNOSTICS_TYPE = 'diagnostic_msgs/msg/DiagnosticArray'
CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'
SPEED_TYPE = 'geometry_msgs/msg/TwistStamped'
TWIST_COVARIANCE_TYPE = 'geometry_msgs/msg/TwistWithCovarianceStamped'
ODOMETRY_TYPE = 'nav_msgs/msg/Odometry'
NAVSAT_TYPE = 'sensor_msgs/msg/NavSatFix'
# what the vehicle's speed is read from, in order of preference (issue 28): a twist, then
# odometry; positions (and a speed where there is no other) from NavSatFix
SPEED_TYPES = (SPEED_TYPE, TWIST_COVARIANCE_TYPE, ODOMETRY_TYPE)
STRING_TYPE = 'std_msgs/msg/String'

TRACK_TOPIC = '/track/irregularity'
COMFORT_TOPIC = '/comfort/n_mv'
CC_TOPIC = '/comfort/cc'
METHODS_TOPIC = '/comfort/methods'
PREDICTED_TOPIC = '/comfort/predicted_n_mv'
DIAGNOSTICS_TOPIC = '/diagnostics'
CLOCK_TOPIC = '/clock'
SPEED_TOPIC = '/vehicle/speed'
CONDITION_TOPIC = '/vehicle/condition'
SPEED_FRAME = 'carbody'
SPEED_STEP = 0.1             # s of data between /vehicle/speed messages
GNSS_TOPIC = '/vehicle/gnss/fix'
GNSS_FRAME = 'gnss'
AXLE_NAMES = ('axle_1', 'axle_2', 'axle_3', 'axle_4')
COMFORT_FIELDS = ('n_mv_en12299', 'n_mv_gaussian', 'warming_up', 'block_rms',
                  'n_mv_vertical_en12299')
CC_FIELDS = ('cc_x', 'cc_y', 'cc_z')
# /comfort/methods: per point and closed evaluation period, in this order (names
# <point>/<field>; messages.period_values gives the values in it)
ISO2631_FIELDS = ('a_w_rms', 'vdv', 'mtvv', 'crest_factor')
METHOD_FIELDS = (('n_vd',) + tuple(f'{key}_{axis}' for key in ISO2631_FIELDS for axis in 'xyz')
                 + tuple(f'sperling_wz_{axis}' for axis in 'xyz')
                 + ('n_mv_en12299', 'valid_blocks', 'period_duration'))
# /comfort/<point>/n_mv: one point's values, in this fixed order (the viewers index them)
POINT_FIELDS = COMFORT_FIELDS + ('valid_blocks',)
# /comfort/seat/<name>/n_va: one seat's rolling N_VA, in this fixed order (``SeatUpdate``)
# a block's place beside its comfort (/comfort/<point>/located): N_MV, where (deg WGS84,
# m travelled), how fast (km/h), and 1 when the block counted, 0 when the vehicle stood,
# NaN when it was not judged (its data excluded it first)
LOCATED_FIELDS = ('n_mv_en12299', 'lat', 'lon', 'distance_m', 'speed_kmh', 'running')
SEAT_FIELDS = ('n_va', 'a_zp95_floor', 'a_ya95', 'a_za95', 'a_xd95', 'valid_blocks',
               'warming_up')


# global by ROS convention: the diagnostic aggregator and the sim-time clock read these
GLOBAL_TOPICS = (DIAGNOSTICS_TOPIC, CLOCK_TOPIC)


def node_topic(topic: str) -> str:
    """Return the name a node gives a package topic: relative, except the global ones."""
    return topic if topic in GLOBAL_TOPICS else topic.lstrip('/')


def resolve(topic: str, namespace: str = '/') -> str:
    """Return the absolute name of ``topic`` in ``namespace`` (a relative name moves with it)."""
    if topic.startswith('/'):
        return topic
    return '/' + '/'.join(part for part in (namespace.strip('/'), topic) if part)


def imu_topic(point: str) -> str:
    """IMU topic of a carbody point."""
    return f'/carbody/{point}/imu'


def frame_id(point: str) -> str:
    """Frame id of a carbody point's IMU."""
    return f'carbody_{point}'


def point_comfort_topic(point: str) -> str:
    """Stamped topic of one point's comfort values (``POINT_FIELDS``)."""
    return f'/comfort/{point}/n_mv'


def point_methods_topic(point: str) -> str:
    """Topic of one point's values per closed evaluation period (``METHOD_FIELDS``)."""
    return f'/comfort/{point}/methods'


def point_cc_topic(point: str) -> str:
    """Topic of one point's continuous comfort every second (``CC_FIELDS``)."""
    return f'/comfort/{point}/cc'


def point_located_topic(point: str) -> str:
    """Stamped topic of one point's N_MV with the block's place (``LOCATED_FIELDS``)."""
    return f'/comfort/{point}/located'


def seat_comfort_topic(seat: str) -> str:
    """Stamped topic of one seat's rolling N_VA (``SEAT_FIELDS``)."""
    return f'/comfort/seat/{seat}/n_va'


# how a topic is offered, all reliable: SENSOR (the 500 Hz streams, keep last STREAM_DEPTH),
# RELIABLE, LATCHED (transient local too: published once, handed to late subscribers)
SENSOR, RELIABLE, LATCHED = 'sensor', 'reliable', 'latched'
# messages a stream's writer keeps for resending, and a drained reader holds. A reliable
# writer resends a dropped sample when the reader's NACK answers its heartbeat (Fast DDS:
# every 3 s), so its history must outlast that at the fastest pace: 60 000 is 7.5 s of a
# 500 Hz stream at rate_factor 16. Measured (run at 8x beside 2 busy loops on 2 cores):
# with 10 000 (2.5 s) 1-13 % of each stream was lost in 3 of 4 runs, with 60 000 none in 4.
# The writer's memory did not change (150 MB RSS either way): acknowledged samples go.
STREAM_DEPTH = 60_000


def package_topics(points, seats=()) -> dict[str, tuple[str, str]]:
    """Every topic the two nodes publish for ``points`` and ``seats`` (names): topic -> kind."""
    topics = {imu_topic(p): (IMU_TYPE, SENSOR) for p in points}
    topics.update({TRACK_TOPIC: (JOINT_STATE_TYPE, SENSOR),
                   COMFORT_TOPIC: (JOINT_STATE_TYPE, RELIABLE),
                   CC_TOPIC: (JOINT_STATE_TYPE, RELIABLE),
                   METHODS_TOPIC: (JOINT_STATE_TYPE, RELIABLE),
                   PREDICTED_TOPIC: (JOINT_STATE_TYPE, LATCHED),
                   DIAGNOSTICS_TOPIC: (DIAGNOSTICS_TYPE, RELIABLE),
                   CLOCK_TOPIC: (CLOCK_TYPE, RELIABLE),
                   SPEED_TOPIC: (SPEED_TYPE, RELIABLE),
                   GNSS_TOPIC: (NAVSAT_TYPE, RELIABLE),
                   CONDITION_TOPIC: (STRING_TYPE, LATCHED)})
    for topic in (point_comfort_topic, point_methods_topic, point_cc_topic,
                  point_located_topic):
        topics.update({topic(p): (JOINT_STATE_TYPE, RELIABLE) for p in points})
    topics.update({seat_comfort_topic(s): (JOINT_STATE_TYPE, RELIABLE) for s in seats})
    return topics

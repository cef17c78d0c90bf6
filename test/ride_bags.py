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
Recordings of a ride with station stops, written by rosbags (an independent writer).

A schedule is a list of (seconds, speed km/h[, level factor]) segments; a segment of
speed 0 is a stop.
Every boundary lies on the 5-s block grid (START_NS is a multiple of 5 s). While running,
the IMU reads gravity plus band-limited noise (0.5-15 Hz, per-axis rms ``level`` x (0.3,
0.5, 1)) and the sensor's noise; at a stop, gravity and the sensor's noise only. The speed
(TwistStamped, 10 Hz) steps between segments between two of its samples, and the NavSatFix
(1 Hz) follows a straight line north-east with ``fix_noise`` m of white noise.
"""

from imu_bags import G, imu_payload, NS, START_NS, STORE
import numpy as np
from rosbags.rosbag2 import Writer
from scipy import signal

SENSOR_NOISE = 0.004          # m/s^2 rms per axis: a MEMS IMU's noise (~0.4 mg)
ORIGIN = (48.0, 11.0)         # deg: where the line starts
EARTH_RADIUS = 6_371_008.8


def schedule_speed(schedule, t: np.ndarray) -> np.ndarray:
    """Return the speed (m/s) at times ``t`` (s from the start): constant per segment."""
    ends = np.cumsum([seg[0] for seg in schedule])
    speeds = np.array([seg[1] for seg in schedule]) / 3.6
    return speeds[np.clip(np.searchsorted(ends, t, 'right'), 0, len(speeds) - 1)]


def ride_force(schedule, fs: float, level: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Stamps (ns) and specific force (n, 3) of the schedule (see the module docstring)."""
    seconds = sum(seg[0] for seg in schedule)
    n = int(round(seconds * fs))
    stamps = START_NS + np.round(np.arange(n) * NS / fs).astype(np.int64)
    t = np.arange(n) / fs
    rng = np.random.default_rng(seed)
    sos = signal.butter(4, [0.5, 15.0], 'bandpass', fs=fs, output='sos')
    ride = signal.sosfilt(sos, rng.standard_normal((n, 3)), axis=0)
    ride *= level * np.array([0.3, 0.5, 1.0]) / ride.std(axis=0)
    # a segment's optional third element scales its level (a smooth stretch at low speed)
    ends = np.cumsum([seg[0] for seg in schedule])
    scale = np.array([seg[2] if len(seg) > 2 else 1.0 for seg in schedule])
    running = schedule_speed(schedule, t) > 0
    gain = scale[np.clip(np.searchsorted(ends, t, 'right'), 0, len(scale) - 1)] * running
    force = SENSOR_NOISE * rng.standard_normal((n, 3)) + ride * gain[:, None]
    force[:, 2] += G
    return stamps, force


def twist_payload(stamp: int, speed: float, frame: str = 'base_link') -> bytes:
    types = STORE.types
    vec = types['geometry_msgs/msg/Vector3']
    msg = types['geometry_msgs/msg/TwistStamped'](
        header=_header(stamp, frame),
        twist=types['geometry_msgs/msg/Twist'](linear=vec(x=speed, y=0.0, z=0.0),
                                               angular=vec(x=0.0, y=0.0, z=0.0)))
    return bytes(STORE.serialize_cdr(msg, 'geometry_msgs/msg/TwistStamped'))


def fix_payload(stamp: int, lat: float, lon: float, status: int = 0) -> bytes:
    types = STORE.types
    msg = types['sensor_msgs/msg/NavSatFix'](
        header=_header(stamp, 'gnss'),
        status=types['sensor_msgs/msg/NavSatStatus'](status=status, service=1),
        latitude=lat, longitude=lon, altitude=500.0, position_covariance=np.eye(3).ravel() * 4,
        position_covariance_type=2)
    return bytes(STORE.serialize_cdr(msg, 'sensor_msgs/msg/NavSatFix'))


def _header(stamp: int, frame: str):
    types = STORE.types
    return types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=stamp // NS, nanosec=stamp % NS),
        frame_id=frame)


def line_position(distance_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lat, lon (deg) of points ``distance_m`` along the line north-east from ORIGIN."""
    east = north = np.asarray(distance_m) / np.sqrt(2)
    lat = ORIGIN[0] + np.degrees(north / EARTH_RADIUS)
    lon = ORIGIN[1] + np.degrees(east / (EARTH_RADIUS * np.cos(np.radians(ORIGIN[0]))))
    return lat, lon


def distance_of(schedule, t: np.ndarray) -> np.ndarray:
    """Return the distance (m) travelled at ``t`` (s), exactly (piecewise constant speed)."""
    fine = np.arange(0, t.max() + 0.01, 0.01)
    travelled = np.concatenate([[0.0], np.cumsum(schedule_speed(schedule, fine[:-1]) * 0.01)])
    return np.interp(t, fine, travelled)


def write_ride(path, schedule, fs=200.0, level=0.3, seed=0, speed=True, gnss=False,
               fix_noise=2.0, fixes=None, imu_topic='/imu', cut=None):
    """
    Write the ride: an Imu topic, and ``speed`` (/speed, TwistStamped) and ``gnss`` (/fix).

    ``fixes``: (stamp ns, lat, lon, status) rows to write instead of the line's. ``cut``
    (start s, end s): the samples in it left out and the later ones moved back by its
    length (the same samples without a stop; its speed and fixes are then not written).
    Messages are written in log-time order, all topics interleaved, as a recorder does.
    ``imu_topic`` None: no Imu topic at all.
    """
    stamps, force = ride_force(schedule, fs, level, seed)
    if cut is not None:
        t = (stamps - START_NS) / NS
        keep = (t < cut[0]) | (t >= cut[1])
        stamps, force = stamps[keep], force[keep]
        stamps = np.where(stamps >= START_NS + cut[1] * NS,
                          stamps - int((cut[1] - cut[0]) * NS), stamps)
        schedule = [(sum(seg[0] for seg in schedule) - (cut[1] - cut[0]), schedule[0][1])]
    seconds = (stamps[-1] - START_NS) / NS
    rows = [(int(s), 0, imu_payload(int(s), f)) for s, f in zip(stamps.tolist(), force.tolist())
            ] if imu_topic is not None else []
    if speed:
        t = np.arange(0.05, seconds, 0.1)
        v = schedule_speed(schedule, t)
        at = [START_NS + int(round(x * NS)) for x in t]
        rows += [(a, 1, twist_payload(a, float(s))) for a, s in zip(at, v)]
    if gnss:
        if fixes is None:
            t = np.arange(0.5, seconds, 1.0)
            lat, lon = line_position(distance_of(schedule, t) + fix_noise
                                     * np.random.default_rng(seed + 1).standard_normal(len(t)))
            fixes = [(START_NS + int(round(x * NS)), la, lo, 0) for x, la, lo in zip(t, lat, lon)]
        rows += [(s, 2, fix_payload(s, la, lo, st)) for s, la, lo, st in fixes]
    rows.sort(key=lambda r: (r[0], r[1]))
    with Writer(path, version=9) as writer:
        conns = [writer.add_connection(imu_topic, 'sensor_msgs/msg/Imu', typestore=STORE)
                 if imu_topic is not None else None]
        if speed:
            conns.append(writer.add_connection('/speed', 'geometry_msgs/msg/TwistStamped',
                                               typestore=STORE))
        else:
            conns.append(None)
        if gnss:
            conns.append(writer.add_connection('/fix', 'sensor_msgs/msg/NavSatFix',
                                               typestore=STORE))
        for stamp, which, payload in rows:
            writer.write(conns[which], stamp, payload)
    return path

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
Time-domain throughput, each figure beside a baseline measured in the same run (issue 3).

1. Simulation core (track + vehicle) real-time factor at 500 Hz; baseline: the same discrete
   system run by ``scipy.signal.dlsim``. Target >= 1000x.
2. ``simulate`` end to end with the bag written (target >= 50x), and the serialisation rate
   of the batch CDR codec against ``rosbags`` ``serialize_cdr`` per message.
3. Replay throughput in IMU messages per second against merely reading the same bag
   (this package's chunk reader without decoding, and ``rosbags``' Reader). Targets:
   >= 200 000 msg/s and >= half the read-only rate.
4. Memory (RSS) over a long run: flat.

Run: python bench/bench_time_domain.py [--minutes M]   (default 10 simulated minutes)
"""

import argparse
from pathlib import Path
import tempfile
import time

import numpy as np
from ride_comfort_ros.bags.reader import iter_batches, open_bag
from ride_comfort_ros.bags.writer import typestore
from ride_comfort_ros.comfort.estimator import ComfortMonitor
from ride_comfort_ros.config.parameters import load_config
from ride_comfort_ros.interface.messages import imu_template, ImuEncoder
from ride_comfort_ros.model.imu import imu_samples
from ride_comfort_ros.model.simulation import TrackVehicleSimulation
from ride_comfort_ros.model.track import KMH, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import POINT_NAMES
from ride_comfort_ros.pipeline.records import EstimatorSettings
from ride_comfort_ros.pipeline.replay import replay
from ride_comfort_ros.pipeline.simulate import simulate
from rosbags.rosbag2 import Reader
from scipy import signal

FS = 500.0
A = ROUGHNESS_A['low']


def rss_mb():
    for line in Path('/proc/self/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024
    return float('nan')


def core(vehicle, seconds):
    sim = TrackVehicleSimulation(vehicle, 250.0 * KMH, A, 0, FS)
    t = time.perf_counter()
    for _ in range(int(seconds)):
        sim.step(int(FS))
    ours = seconds / (time.perf_counter() - t)
    ad, bd, cd, dd = sim.vehicle.discrete
    eta, eta_dot = sim.track.step(int(FS * 60))
    u = np.hstack([eta, eta_dot])
    t = time.perf_counter()
    signal.dlsim((ad, bd, cd, dd, 1 / FS), u)
    baseline = 60.0 / (time.perf_counter() - t)
    return ours, baseline


def serialisation(n=20000):
    rng = np.random.default_rng(0)
    from ride_comfort_ros.model.imu import ImuSamples
    samples = ImuSamples(rng.normal(size=(n, 3)), rng.normal(size=(n, 3)))
    stamps = np.arange(n, dtype=np.int64) * 2_000_000
    encoder = ImuEncoder('centre')
    t = time.perf_counter()
    encoder.encode(stamps, samples)
    batch = n / (time.perf_counter() - t)
    store = typestore()
    vector = store.types['geometry_msgs/msg/Vector3']
    t = time.perf_counter()
    for i in range(n):
        msg = imu_template('carbody_centre')
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamps[i] // 10 ** 9), 0
        msg.linear_acceleration = vector(*samples.linear_acceleration[i])
        msg.angular_velocity = vector(*samples.angular_velocity[i])
        store.serialize_cdr(msg, 'sensor_msgs/msg/Imu')
    return batch, n / (time.perf_counter() - t)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--minutes', type=float, default=10.0)
    args = parser.parse_args()
    vehicle = load_config().vehicle
    seconds = args.minutes * 60

    ours, baseline = core(vehicle, seconds)
    print(f'1. simulation core at 500 Hz: {ours:,.0f}x real time '
          f'(dlsim baseline {baseline:,.0f}x; target >= 1000x)')

    batch, per_message = serialisation()
    print(f'2. Imu serialisation: batch codec {batch:,.0f} msg/s, rosbags serialize_cdr '
          f'{per_message:,.0f} msg/s ({batch / per_message:.0f}x)')
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'run'
        rss = []
        t = time.perf_counter()
        simulate(vehicle, 250.0 * KMH, seconds, A, 0, FS, bag,
                 progress=lambda done, total: rss.append(rss_mb()))
        elapsed = time.perf_counter() - t
        messages = int(seconds * FS * 4)
        print(f'   simulate end to end, bag written: {seconds / elapsed:,.0f}x real time '
              f'({messages / elapsed:,.0f} msg/s written; target >= 50x)')
        n = len(rss)
        print(f'4. RSS during simulate: {rss[n // 10]:.0f} MB at 10 %, {rss[n // 2]:.0f} MB '
              f'at 50 %, {rss[-1]:.0f} MB at 100 % of {args.minutes:g} min')

        topics = [f'/carbody/{p}/imu' for p in POINT_NAMES]
        t = time.perf_counter()
        imu = sum(len(p) for topic, p, _, _ in iter_batches(open_bag(bag), topics))
        read_only = imu / (time.perf_counter() - t)
        t = time.perf_counter()
        with Reader(bag) as reader:
            conns = [c for c in reader.connections if c.topic in topics]
            count = sum(1 for _ in reader.messages(connections=conns))
        rosbags_rate = count / (time.perf_counter() - t)
        t = time.perf_counter()
        replay(bag, topics, list(POINT_NAMES), EstimatorSettings())
        replay_rate = imu / (time.perf_counter() - t)
        print(f'3. replay: {replay_rate:,.0f} IMU msg/s; read only: {read_only:,.0f} msg/s '
              f'(chunk reader), {rosbags_rate:,.0f} msg/s (rosbags Reader); replay / read '
              f'only = {replay_rate / read_only:.2f} (targets >= 200,000 and >= 0.5)')

    monitor = ComfortMonitor(list(POINT_NAMES), FS)
    sim = TrackVehicleSimulation(vehicle, 250.0 * KMH, A, 1, FS)
    marks = {}
    hours = 2
    for s in range(int(hours * 3600)):
        c = sim.step(int(FS))
        for i, p in enumerate(POINT_NAMES):
            monitor.step(p, c.stamps_ns, imu_samples(c.carbody, i).linear_acceleration)
        if s in (600, 3600, hours * 3600 - 1):
            marks[s] = rss_mb()
    print('4. RSS, simulation + estimator without bag: ' + ', '.join(
        f'{v:.0f} MB at {k / 60:.0f} min' for k, v in marks.items()))


if __name__ == '__main__':
    main()

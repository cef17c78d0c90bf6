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
Replay throughput per bag format, each beside the plain-MCAP rate of the same run.

A simulated run (3 IMU topics at 500 Hz) is written as rosbag2 MCAP by ``simulate`` and
copied, message by message with rosbags, into: rosbag2 sqlite3, MCAP and sqlite3 with
message compression, MCAP with file compression, and ROS 1. Each is replayed with
``sample_rate: auto`` and auto mounting (the defaults). Baselines in the same run: plain
MCAP, and merely reading the plain MCAP (chunk reader, no decoding).

Run: python bench/bench_replay_formats.py [--minutes M]   (default 4 simulated minutes)
"""

import argparse
from pathlib import Path
import tempfile
import time

from ride_comfort_ros.bags.reader import iter_batches, open_bag
from ride_comfort_ros.config.parameters import load_config
from ride_comfort_ros.model.track import KMH, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import POINT_NAMES
from ride_comfort_ros.pipeline.records import EstimatorSettings
from ride_comfort_ros.pipeline.replay import replay
from ride_comfort_ros.pipeline.simulate import simulate
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import Reader
from rosbags.rosbag2 import Writer as Writer2
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import get_typestore, Stores

TOPICS = [f'/carbody/{p}/imu' for p in POINT_NAMES]
STORE2, STORE1 = get_typestore(Stores.ROS2_JAZZY), get_typestore(Stores.ROS1_NOETIC)


def copy(source: Path, target: Path, storage=StoragePlugin.MCAP, mode=None) -> Path:
    with Reader(source) as reader:
        conns = [c for c in reader.connections if c.topic in TOPICS]
        if storage == 'ros1':
            with Writer1(target) as writer:
                out = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=STORE1)
                       for c in conns}
                for c, t, data in reader.messages(connections=conns):
                    writer.write(out[c.id], t, STORE2.cdr_to_ros1(data, c.msgtype))
            return target
        writer = Writer2(target, version=9, storage_plugin=storage)
        if mode is not None:
            writer.set_compression(mode, CompressionFormat.ZSTD)
        with writer:
            out = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=STORE2)
                   for c in conns}
            for c, t, data in reader.messages(connections=conns):
                writer.write(out[c.id], t, data)
    return target


def rate(path: Path) -> tuple[float, int]:
    t = time.perf_counter()
    record = replay(path, TOPICS, list(POINT_NAMES), EstimatorSettings())
    n = sum(record.counts.values())
    return n / (time.perf_counter() - t), n


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('--minutes', type=float, default=4.0)
    args = parser.parse_args()
    vehicle = load_config().vehicle
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        plain = tmp / 'plain'
        simulate(vehicle, 250.0 * KMH, args.minutes * 60, ROUGHNESS_A['low'], 0, 500.0, plain,
                 progress=lambda done, total: None)
        replay(plain, TOPICS, list(POINT_NAMES), EstimatorSettings())   # designs cached
        t = time.perf_counter()
        n = sum(len(p) for _, p, _, _ in iter_batches(open_bag(plain), TOPICS))
        read_only = n / (time.perf_counter() - t)
        base, _ = rate(plain)
        print(f'{n:,} IMU messages ({args.minutes:g} min, 3 x 500 Hz)')
        print(f'{"format":34s} {"replay msg/s":>13s} {"vs plain MCAP":>14s}')
        print(f'{"MCAP, read only (no decoding)":34s} {read_only:13,.0f} '
              f'{read_only / base:13.2f}x')
        print(f'{"MCAP (rosbag2, simulate)":34s} {base:13,.0f} {1.0:13.2f}x')
        cases = [('MCAP, message compression zstd', StoragePlugin.MCAP, CompressionMode.MESSAGE),
                 ('MCAP, file compression zstd', StoragePlugin.MCAP, CompressionMode.FILE),
                 ('sqlite3 (.db3)', StoragePlugin.SQLITE3, None),
                 ('sqlite3, message compression zstd', StoragePlugin.SQLITE3,
                  CompressionMode.MESSAGE),
                 ('ROS 1 (.bag)', 'ros1', None)]
        for label, storage, mode in cases:
            target = tmp / label.replace(' ', '_').replace(',', '').replace('(', '').replace(
                ')', '')
            if storage == 'ros1':
                target = target.with_suffix('.bag')
            path = copy(plain, target, storage, mode)
            r, count = rate(path)
            assert count == n, (label, count, n)
            print(f'{label:34s} {r:13,.0f} {r / base:13.2f}x')


if __name__ == '__main__':
    main()

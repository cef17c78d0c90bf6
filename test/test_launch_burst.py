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
launch_testing of a default-depth subscriber after the warm-up burst (issue 20, 5).

ride_comfort.launch.py in ``/veh1`` with a user's file (``/**/comfort_estimator``:
``units: m/s2``, the mounting left ``auto``), so the estimator holds its blocks for the
120-s mounting window and then releases them all. Simulated data at 4x (publish_clock),
no recorder. A reader with KEEP_LAST 10 (rclpy's usual depth) gets every
block of every point: per point, from the window's first block (0 valid blocks) the stamps
go up 5 s at a time with none missing, the held ones (24) a burst of over 20 in 2 s, and
/veh1/comfort/n_mv carries the same blocks. The simulator runs on until the test ends (a
launch that ends first cuts launch_testing's active tests short).

Needs launch_testing and the package in an ament index (a colcon build); skipped with the
reason otherwise. DDS stays on loopback, on a domain of its own.
"""

import os
import tempfile
import time
import unittest

import pytest
import yaml

from launch_required import launch_share  # noqa: I100

SHARE = launch_share()

import launch_testing.actions  # noqa: E402, I100
import launch_testing.asserts  # noqa: E402, I100
import rclpy  # noqa: E402, I100
from sensor_msgs.msg import JointState  # noqa: E402, I100

import launch  # noqa: E402, I100
import launch.launch_description_sources  # noqa: E402, I100

POINTS = ('centre', 'front', 'rear')
BLOCK = 5.0             # s, the package's block_duration
WANTED = 28             # blocks (140 s of data): the 120-s mounting window, then 20 s more
DEPTH = 10              # KEEP_LAST depth of the reader, as `ros2 topic echo` and most nodes


def _config():
    path = os.path.join(tempfile.mkdtemp(prefix='ride_comfort_burst_'), 'user.yaml')
    with open(path, 'w') as f:
        yaml.safe_dump({'/**/comfort_estimator': {'ros__parameters': {'units': 'm/s2'}}}, f)
    return path


@pytest.mark.launch_test
def generate_test_description():
    source = launch.launch_description_sources.PythonLaunchDescriptionSource(
        os.path.join(SHARE, 'launch', 'ride_comfort.launch.py'))
    include = launch.actions.IncludeLaunchDescription(source, launch_arguments={
        'namespace': 'veh1', 'config': _config(), 'record': 'false', 'publish_clock': 'true',
        'rate_factor': '4.0', 'duration': '0.0'}.items())
    return launch.LaunchDescription([include, launch_testing.actions.ReadyToTest()])


def _stamp(message):
    return message.header.stamp.sec + 1e-9 * message.header.stamp.nanosec


class TestBurst(unittest.TestCase):

    def test_every_block_reaches_a_default_depth_reader(self):
        rclpy.init()
        node = rclpy.create_node('launch_probe_burst')
        points = {p: [] for p in POINTS}
        comfort = []
        arrived = []        # wall time of each centre message

        def centre(message):
            points['centre'].append(message)
            arrived.append(time.monotonic())
        for p, received in points.items():
            node.create_subscription(JointState, f'/veh1/comfort/{p}/n_mv',
                                     centre if p == 'centre' else received.append, DEPTH)
        node.create_subscription(JointState, '/veh1/comfort/n_mv', comfort.append, DEPTH)

        start = time.monotonic()
        try:      # the simulator runs on (a launch that ends cuts the test short)
            while time.monotonic() < start + 90.0 and not all(
                    len(r) >= WANTED for r in [*points.values(), comfort]):
                rclpy.spin_once(node, timeout_sec=0.1)
            end = time.monotonic() + 1.0
            while time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.1)
        finally:
            node.destroy_node()
            rclpy.shutdown()
        print(f'burst: {WANTED} blocks after {time.monotonic() - start:.1f} s')
        for p, received in [*points.items(), ('all', comfort)]:
            stamps = [_stamp(m) for m in received]
            self.assertGreaterEqual(len(stamps), WANTED, (p, stamps))
            self.assertEqual({round(b - a, 6) for a, b in zip(stamps, stamps[1:])}, {BLOCK},
                             (p, stamps))
        self.assertEqual([_stamp(m) for m in comfort], [_stamp(m) for m in points['centre']])
        # the head of the window is there (its first blocks excluded while the weighting
        # filter settles: 0 valid blocks), and it came as a burst, far more than DEPTH
        # messages within 2 s: what the reader is to keep up with
        valid = [dict(zip(m.name, m.position))['valid_blocks'] for m in points['centre']]
        self.assertEqual(valid[0], 0.0, valid)
        self.assertGreater(sum(t < arrived[0] + 2.0 for t in arrived), 2 * DEPTH,
                           [round(t - arrived[0], 2) for t in arrived])


@launch_testing.post_shutdown_test()
class TestAfterShutdown(unittest.TestCase):

    def test_exit_codes(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)

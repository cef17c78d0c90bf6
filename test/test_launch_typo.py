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
launch_testing of a misspelt parameter given to the launched nodes (issue 20, 2).

Both nodes as launch_ros starts them (``--params-file``), in ``/veh1``, from a user's file
keyed by full name: ``imu_topic`` for the estimator (its parameter is ``imu_topics``),
``speed_kph`` for the simulator. Each ends at start-up with exit 2 and one FATAL line naming
the parameter. (ride_comfort.launch.py refuses the same file before it starts anything:
test/test_launch_refusal.py.)

Needs launch_testing and the package in an ament index (a colcon build); skipped with the
reason otherwise. DDS stays on loopback, on a domain of its own.
"""

import os
import tempfile
import unittest

import pytest
import yaml

from launch_required import launch_share  # noqa: I100

launch_share()

import launch_ros.actions  # noqa: E402, I100
import launch_testing.actions  # noqa: E402, I100
import launch_testing.asserts  # noqa: E402, I100

import launch  # noqa: E402, I100
import launch.actions  # noqa: E402, I100

TYPOS = {'comfort_estimator': ('imu_topic', ['carbody/centre/imu']),
         'track_vehicle_sim': ('speed_kph', 160.0)}


def _config():
    path = os.path.join(tempfile.mkdtemp(prefix='ride_comfort_typo_'), 'user.yaml')
    with open(path, 'w') as f:
        yaml.safe_dump({f'/veh1/{node}': {'ros__parameters': {name: value}}
                        for node, (name, value) in TYPOS.items()}, f)
    return path


@pytest.mark.launch_test
def generate_test_description():
    config = _config()
    nodes = {node: launch_ros.actions.Node(
        package='ride_comfort_ros', executable=node, name=node, namespace='veh1',
        output='screen', parameters=[config]) for node in TYPOS}
    # the nodes end at once: a launch left with nothing to do would end before the test
    # starts ("Launch stopped before the active tests finished"); the timer holds it, and
    # goes when the test ends the launch
    hold = launch.actions.TimerAction(period=120.0, actions=[launch.actions.LogInfo(
        msg='typo test: held too long')])
    return launch.LaunchDescription([*nodes.values(), hold,
                                     launch_testing.actions.ReadyToTest()]), {'nodes': nodes}


class TestTypo(unittest.TestCase):

    def test_each_node_ends(self, proc_info, nodes):
        for action in nodes.values():
            proc_info.assertWaitForShutdown(process=action, timeout=60)


@launch_testing.post_shutdown_test()
class TestAfterShutdown(unittest.TestCase):

    def test_exit_code_2(self, proc_info, nodes):
        for action in nodes.values():
            launch_testing.asserts.assertExitCodes(proc_info, [2], process=action)

    def test_one_fatal_line_naming_the_parameter(self, proc_output, nodes):
        for node, action in nodes.items():
            text = ''.join(e.text.decode(errors='replace') for e in proc_output[action])
            fatal = [line for line in text.splitlines() if 'FATAL' in line]
            self.assertEqual(len(fatal), 1, text)
            self.assertIn(f"unknown parameter '{TYPOS[node][0]}'", fatal[0])
            # the node's whole name: two vehicles' FATAL lines are told apart
            self.assertIn(f'node /veh1/{node}:', fatal[0])
            self.assertNotIn('Traceback', text)

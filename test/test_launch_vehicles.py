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
launch_testing of two vehicles from launch/ride_comfort.launch.py (issue 20, 1, 2 and 4).

Two includes, namespace:=veh1 (vehicle_id ICE-1) and namespace:=veh2 (ICE-2), real time,
no recorder. Each has a parameters file of the user's: veh1's keyed by the full node name
``/veh1/comfort_estimator``, veh2's by the wildcard ``/**/comfort_estimator``; both set
``block_duration: 1.0`` (package 5 s), so a point's comfort message every second of data
shows the file applied. Checked: each namespace's comfort with values, nothing on the root
namespace's ``/comfort/n_mv``, the diagnostics named ``vehN/ride_comfort: <point>`` with
hardware_id ``ride_comfort/ICE-N/<point>``; then SIGTERM to both estimators and to veh2's
simulator ends each with exit 0 and no traceback (veh1's simulator stops on the launch's
SIGINT, with exit 0 too).

Needs launch_testing and the package in an ament index (a colcon build); skipped with the
reason otherwise. DDS stays on loopback, on a domain of its own.
"""

import math
import os
import signal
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
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from sensor_msgs.msg import JointState  # noqa: E402, I100

import launch  # noqa: E402, I100
import launch.launch_description_sources  # noqa: E402, I100

POINTS = ('centre', 'front', 'rear')
VEHICLES = {'veh1': 'ICE-1', 'veh2': 'ICE-2'}
# a user's file: level IMUs in m/s^2 (the simulator's; a user's config gets no level mounting
# from the launch, and auto would wait 120 s), 1-s blocks
USER = {'block_duration': 1.0, 'mounting': ['0,0,0'], 'units': 'm/s2'}
KEYS = {'veh1': '/veh1/comfort_estimator', 'veh2': '/**/comfort_estimator'}


def _config(namespace):
    path = os.path.join(tempfile.mkdtemp(prefix='ride_comfort_vehicles_'), 'user.yaml')
    with open(path, 'w') as f:
        yaml.safe_dump({KEYS[namespace]: {'ros__parameters': USER}}, f)
    return path


@pytest.mark.launch_test
def generate_test_description():
    source = launch.launch_description_sources.PythonLaunchDescriptionSource(
        os.path.join(SHARE, 'launch', 'ride_comfort.launch.py'))
    speeds = {'veh1': '250.0', 'veh2': '160.0'}      # two different rides
    includes = [launch.actions.IncludeLaunchDescription(source, launch_arguments={
        'namespace': ns, 'vehicle_id': vid, 'config': _config(ns), 'record': 'false',
        'publish_clock': 'false', 'duration': '0.0', 'speed_kmh': speeds[ns]}.items())
        for ns, vid in VEHICLES.items()]
    return launch.LaunchDescription([*includes, launch_testing.actions.ReadyToTest()])


def _values(message):
    return dict(zip(message.name, message.position))


class TestTwoVehicles(unittest.TestCase):

    def test_1_each_vehicle_in_its_namespace(self, proc_output):
        rclpy.init()
        node = rclpy.create_node('launch_probe_vehicles')
        comfort = {ns: [] for ns in ('veh1', 'veh2', '')}
        centre = {ns: [] for ns in VEHICLES}
        diagnostics = []
        for ns, received in comfort.items():
            node.create_subscription(JointState, f'{"/" + ns if ns else ""}/comfort/n_mv',
                                     received.append, 50)
        for ns, received in centre.items():
            node.create_subscription(JointState, f'/{ns}/comfort/centre/n_mv',
                                     received.append, 50)
        node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 50)

        def valid(ns):   # the first blocks are excluded while the weighting filter settles
            return any(math.isfinite(_values(m).get('centre/n_mv_en12299', math.nan))
                       for m in comfort[ns])

        def statuses():
            return {(s.name, s.hardware_id) for m in diagnostics for s in m.status}
        wanted = {(f'{ns}/ride_comfort: {p}', f'ride_comfort/{vid}/{p}')
                  for ns, vid in VEHICLES.items() for p in POINTS}

        def done():
            return all(valid(ns) and len(centre[ns]) >= 4 for ns in VEHICLES) \
                and wanted <= statuses()
        start = time.monotonic()
        try:
            while time.monotonic() < start + 60.0 and not done():
                rclpy.spin_once(node, timeout_sec=0.1)
            rclpy.spin_once(node, timeout_sec=1.0)      # anything late on the root topic
        finally:
            node.destroy_node()
            rclpy.shutdown()
        print(f'two vehicles: comfort with values after {time.monotonic() - start:.1f} s')
        for ns in VEHICLES:
            self.assertTrue(valid(ns), f'/{ns}/comfort/n_mv: {len(comfort[ns])} messages, '
                            'none with a value')
            last = _values(comfort[ns][-1])
            for p in POINTS:
                self.assertTrue(0.3 < last[f'{p}/n_mv_en12299'] < 5.0, (ns, last))
            # the user's file applied (block_duration 1.0, the package's 5.0): a point's
            # update for every second of data, stamped with its block end
            stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in centre[ns]]
            steps = [b - a for a, b in zip(stamps, stamps[1:])]
            self.assertTrue(steps and all(abs(s - 1.0) < 1e-6 for s in steps), (ns, steps))
        self.assertNotEqual(_values(comfort['veh1'][-1])['centre/n_mv_en12299'],
                            _values(comfort['veh2'][-1])['centre/n_mv_en12299'])
        self.assertEqual(comfort[''], [], 'the root namespace /comfort/n_mv got messages')
        ours = {s for s in statuses() if 'ride_comfort' in s[0]}
        self.assertTrue(wanted <= ours, sorted(ours))
        self.assertFalse({s for s in ours if not s[0].startswith(('veh1/', 'veh2/'))},
                         sorted(ours))

    def test_2_sigterm_to_each_node_is_a_normal_stop(self, proc_info, proc_output):
        # one at a time, each waited for: a simulator's exit ends the launch, which then
        # sends SIGINT to what still runs. So the estimators, then veh2's simulator get
        # SIGTERM; veh1's simulator (the same program as veh2's) gets the launch's SIGINT
        nodes = {}
        for action in proc_info.processes():
            cmd = ' '.join(proc_info[action].cmd)
            kind = 'simulator' if 'track_vehicle_sim' in cmd else 'estimator'
            nodes[kind, 'veh1' if '__ns:=/veh1' in cmd else 'veh2'] = action
        self.assertEqual(len(nodes), 4, sorted(nodes))
        for key in (('estimator', 'veh1'), ('estimator', 'veh2')):
            action = nodes[key]
            os.kill(proc_info[action].pid, signal.SIGTERM)
            proc_info.assertWaitForShutdown(process=action, timeout=30)
            proc_output.assertWaitFor('SIGTERM: stopping', process=action, timeout=5)
            # what was computed is published and logged
            proc_output.assertWaitFor('input ended: N_MV centre', process=action, timeout=5)
        # veh2's simulator exiting ends the launch, and with it this test: what it and veh1's
        # simulator printed is checked after the shutdown (waiting here raced the launch's
        # end: "Processes under test stopped before tests completed", 2 runs in 5)
        os.kill(proc_info[nodes['simulator', 'veh2']].pid, signal.SIGTERM)


@launch_testing.post_shutdown_test()
class TestAfterShutdown(unittest.TestCase):

    def test_exit_codes(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)

    def test_the_simulators_stopped_on_sigterm_and_the_launchs_sigint(
            self, proc_info, proc_output):
        for action in proc_info.processes():
            cmd = ' '.join(proc_info[action].cmd)
            if 'track_vehicle_sim' in cmd:
                expected = 'SIGTERM: stopping' if '__ns:=/veh2' in cmd else 'SIGINT: stopping'
                text = ''.join(o.text.decode(errors='replace') for o in proc_output
                               if o.action is action)      # the log is on stderr
                self.assertIn(expected, text, cmd)

    def test_no_traceback(self, proc_output):
        for output in proc_output:
            self.assertNotIn('Traceback', output.text.decode(errors='replace'))

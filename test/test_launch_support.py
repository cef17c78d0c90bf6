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

"""What ride_comfort.launch.py takes from a config (issue 20, 3): pure, no launch needed."""

import shutil

from ride_comfort_ros.config.launch_support import (is_package_config, played_topics,
                                                    recorded_topics, simulator_hold,
                                                    vehicle_custom_data)
from ride_comfort_ros.config.parameters import default_config_path


def test_a_users_config_keeps_its_mounting_and_has_its_topics_recorded(tmp_path):
    # the launch replaced a user's mounting (auto yaw=90) with the simulator's 0,0,0 and
    # recorded a fixed list (not /imu/data, not /comfort/cab/n_mv)
    user = tmp_path / 'user.yaml'
    user.write_text('comfort_estimator:\n  ros__parameters:\n    imu_topics: [/imu/data]\n'
                    "    point_names: [cab]\n    mounting: ['auto yaw=90']\n")
    assert is_package_config(str(default_config_path()))
    assert not is_package_config(str(user))
    copy = tmp_path / 'copy.yaml'             # the same values, but the user's file
    shutil.copy(default_config_path(), copy)
    assert not is_package_config(str(copy))
    topics = recorded_topics(str(user))
    assert {'/imu/data', '/comfort/cab/n_mv', '/comfort/n_mv', '/carbody/centre/imu',
            '/comfort/methods', '/diagnostics', '/clock'} <= set(topics)
    assert len(topics) == len(set(topics))
    package = recorded_topics(str(default_config_path()))
    # the former fixed list, /comfort/methods (issue 22), each point's methods and Cc, the
    # GNSS fixes and each point's located N_MV (issue 28)
    assert len(package) == 25 and {'/comfort/rear/n_mv', '/comfort/methods',
                                   '/comfort/rear/methods', '/comfort/rear/cc',
                                   '/vehicle/gnss/fix', '/comfort/rear/located'} <= set(package)


def test_in_a_namespace_the_recorder_records_the_namespaced_topics_and_the_global_ones():
    # issue 20, 1: under namespace:=veh1 every topic moves with the nodes except
    # /diagnostics and /clock; an absolute imu topic of a user stays where it is
    topics = recorded_topics(str(default_config_path()), '/veh1')
    assert len(topics) == 25
    assert {'/veh1/carbody/centre/imu', '/veh1/comfort/n_mv', '/veh1/comfort/rear/n_mv',
            '/veh1/comfort/methods',
            '/veh1/track/irregularity', '/veh1/vehicle/speed', '/diagnostics',
            '/clock'} <= set(topics)
    assert not [t for t in topics if t.startswith('/comfort') or t.startswith('/carbody')]


def test_a_users_absolute_imu_topic_stays_put_in_a_namespace(tmp_path):
    user = tmp_path / 'user.yaml'
    user.write_text('/**/comfort_estimator:\n  ros__parameters:\n'
                    '    imu_topics: [/imu/data, cab/imu]\n    point_names: [cab, seat]\n')
    topics = recorded_topics(str(user), '/veh2')
    assert '/imu/data' in topics and '/veh2/cab/imu' in topics and '/veh2/comfort/seat/n_mv' \
        in topics


def test_a_replay_in_a_namespace_plays_the_root_topics_remapped_under_it():
    played, remaps = played_topics(['carbody/centre/imu', '/imu/data'], '/veh1')
    assert played == ['/carbody/centre/imu', '/imu/data']
    assert remaps == ['/carbody/centre/imu:=/veh1/carbody/centre/imu']
    assert played_topics(['carbody/centre/imu'], '/') == (['/carbody/centre/imu'], [])


def test_the_vehicle_id_goes_into_the_recorders_custom_data(tmp_path):
    user = tmp_path / 'user.yaml'
    user.write_text("/**:\n  ros__parameters:\n    vehicle_id: 'ICE 4711'\n")
    assert vehicle_custom_data(str(user), '/veh1') == ['vehicle_id=ICE 4711']
    assert vehicle_custom_data(str(default_config_path())) == []
    # the launch argument vehicle_id:= wins over the config's
    assert vehicle_custom_data(str(user), '/veh1', 'ICE-2') == ['vehicle_id=ICE-2']


def test_a_configs_seats_are_recorded_their_sensors_and_their_n_va(tmp_path):
    # issue 22: the seat's pan and backrest Imu topics (relative: in the namespace), their
    # points' /comfort/<point>/n_mv, methods and cc and the seat's /comfort/seat/A/n_va;
    # its floor is the centre point, already recorded; no /carbody/A/seat/imu (nobody
    # publishes it)
    user = tmp_path / 'user.yaml'
    user.write_text('/**/comfort_estimator:\n  ros__parameters:\n    seats:\n      A:\n'
                    '        floor: carbody/centre/imu\n        seat: seat_a/pan\n'
                    '        backrest: /cab/back\n')
    topics = recorded_topics(str(user), '/veh1')
    seat = {'/veh1/seat_a/pan', '/cab/back', '/veh1/comfort/seat/A/n_va'} | {
        f'/veh1/comfort/A/{point}/{kind}' for point in ('seat', 'backrest')
        for kind in ('n_mv', 'methods', 'cc', 'located')}
    assert set(topics) - set(recorded_topics(str(default_config_path()), '/veh1')) == seat


def test_in_a_namespace_the_package_values_are_the_nodes_defaults():
    # the node declares the package file's values (its root view) in any namespace; read in
    # /veh1 the package's comfort_estimator: section matched nothing, so replay.launch.py
    # namespace:=veh1 with the package config found no imu_topics to play
    from ride_comfort_ros.config.launch_support import config_parameter
    from ride_comfort_ros.config.parameters import ESTIMATOR_NODE, load_config
    assert config_parameter(str(default_config_path()), ESTIMATOR_NODE, 'imu_topics',
                            '/veh1') == load_config().node(ESTIMATOR_NODE)['imu_topics']


class _Output:
    """What launch hands an OnProcessIO callback: the chunk of output as bytes."""

    def __init__(self, text: str):
        self.text = text.encode()


def test_the_player_starts_once_at_the_estimators_start_line():
    from ride_comfort_ros.config.launch_support import ESTIMATOR_READY, start_when_ready
    player = object()
    ready = start_when_ready([player])
    assert ready(_Output('[INFO] [veh1.comfort_estimator]: seat s: N_VA of floor x\n')) is None
    line = f'[INFO] [veh1.comfort_estimator]: {ESTIMATOR_READY}carbody/centre/imu, ...\n'
    assert ready(_Output(line)) == [player]
    assert ready(_Output(line)) is None             # once: one player per launch


def test_the_start_line_is_found_across_two_chunks_of_output():
    from ride_comfort_ros.config.launch_support import ESTIMATOR_READY, start_when_ready
    ready = start_when_ready(['player'])
    line = f'[INFO] [comfort_estimator]: {ESTIMATOR_READY}carbody/centre/imu\n'
    cut = line.index(ESTIMATOR_READY) + 3           # inside the marker
    assert ready(_Output(line[:cut])) is None
    assert ready(_Output(line[cut:])) == ['player']


def test_the_simulator_waits_for_the_recorder_unless_the_config_says_otherwise(tmp_path):
    # ride_comfort.launch.py started the simulator beside the recorder: the run's first
    # seconds went out before it had subscribed. Now the first sample waits for the
    # estimator and the recorder (2 readers a topic), or the estimator alone; a config's
    # own wait_for_subscribers (0 included) is kept, in a namespace too
    package = str(default_config_path())
    assert simulator_hold(package, record=True) == {'wait_for_subscribers': 2}
    assert simulator_hold(package, '/veh1', record=False) == {'wait_for_subscribers': 1}
    user = tmp_path / 'user.yaml'
    user.write_text("'/**/track_vehicle_sim':\n  ros__parameters:\n    wait_for_subscribers: 0\n")
    assert simulator_hold(str(user), '/veh1', record=True) == {}

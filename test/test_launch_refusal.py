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
ride_comfort.launch.py refuses a bad request before it starts anything (issue 20, 2 and 3).

A user's file with a misspelt parameter (``imu_topic``, under ``/veh1/comfort_estimator``)
and an existing ``bag:=`` each end the launch with its one-line reason and no process
started (no recorder, so no rosbag2 needed). Run through ``launch.LaunchService``.

Needs launch, launch_ros and the package in an ament index (a colcon build); skipped with
the reason otherwise.
"""

import os

import yaml

from launch_required import launch_share  # noqa: I100

SHARE = launch_share()

import launch  # noqa: E402, I100
import launch.actions  # noqa: E402, I100
import launch.event_handlers  # noqa: E402, I100
import launch.launch_description_sources  # noqa: E402, I100
import launch.logging  # noqa: E402, I100


def _launch(**arguments):
    """Run ride_comfort.launch.py with ``arguments``; return its code and what started."""
    source = launch.launch_description_sources.PythonLaunchDescriptionSource(
        os.path.join(SHARE, 'launch', 'ride_comfort.launch.py'))
    started = []
    launch.logging.reset()      # its handlers to this test's captured stdout
    service = launch.LaunchService()
    service.include_launch_description(launch.LaunchDescription([
        launch.actions.RegisterEventHandler(launch.event_handlers.OnProcessStart(
            on_start=lambda event, _context: started.append(event.process_name))),
        launch.actions.IncludeLaunchDescription(source, launch_arguments={
            'namespace': 'veh1', 'record': 'false', 'duration': '2.0',
            **arguments}.items())]))
    try:
        return service.run(), started
    finally:    # not to leave launch logging to a stream pytest closes after this test
        launch.logging.reset()


def test_a_misspelt_parameter_is_refused_before_anything_starts(tmp_path, capfd):
    config = tmp_path / 'user.yaml'
    config.write_text(yaml.safe_dump({'/veh1/comfort_estimator': {
        'ros__parameters': {'imu_topic': ['carbody/centre/imu']}}}))
    code, started = _launch(config=str(config))
    assert code != 0 and started == []
    logged = capfd.readouterr().out       # launch's log
    assert f"config file {config}: unknown parameter 'imu_topic'" in logged


def test_an_existing_bag_is_refused_before_anything_starts(tmp_path, capfd):
    bag = tmp_path / 'bag'
    bag.mkdir()
    code, started = _launch(record='true', bag=str(bag))
    assert code != 0 and started == []
    assert f'bag:={bag} already exists' in capfd.readouterr().out

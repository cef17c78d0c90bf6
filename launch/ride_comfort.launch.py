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
Simulator, estimator and (by default) an MCAP recording of all the package's topics.

    ros2 launch ride_comfort_ros ride_comfort.launch.py speed_kmh:=250 duration:=600 \
        bag:=/tmp/run_250

Arguments: speed_kmh, track_quality (low|high), duration (s, 0 = unbounded), config
(parameter file, default the package's), record (true|false), bag (output directory,
default rosbag2_<date>-<time>),
publish_clock (true: the simulator is the clock source and everything runs with
use_sim_time) and rate_factor (simulated seconds per wall second with publish_clock).
When a finite duration ends, the whole launch shuts down and the bag is closed.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, EmitEvent, ExecuteProcess,
                            OpaqueFunction, RegisterEventHandler)
from launch.conditions import IfCondition
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

POINTS = ('centre', 'front', 'rear')
TOPICS = [f'/carbody/{p}/imu' for p in POINTS] + [
    '/track/irregularity', '/comfort/n_mv', '/comfort/predicted_n_mv', '/diagnostics',
    '/clock'] + [f'/comfort/{p}/n_mv' for p in POINTS]


def _recorder(context):
    """ros2 bag record of every package topic, on sim time when the simulator is the clock."""
    qos = os.path.join(get_package_share_directory('ride_comfort_ros'), 'config',
                       'record_qos.yaml')
    cmd = ['ros2', 'bag', 'record', '-s', 'mcap', '--qos-profile-overrides-path', qos]
    bag = LaunchConfiguration('bag').perform(context)
    if bag:
        cmd += ['-o', bag]
    if LaunchConfiguration('publish_clock').perform(context).lower() in ('true', '1'):
        cmd += ['--use-sim-time']
    return [ExecuteProcess(cmd=cmd + TOPICS, output='screen')]


def generate_launch_description():
    config = os.path.join(get_package_share_directory('ride_comfort_ros'), 'config',
                          'ride_comfort.yaml')
    arg = LaunchConfiguration
    sim_time = ParameterValue(arg('publish_clock'), value_type=bool)
    simulator = Node(
        package='ride_comfort_ros', executable='track_vehicle_sim', name='track_vehicle_sim',
        namespace='',
        output='screen', emulate_tty=True,
        parameters=[arg('config'), {
            'speed_kmh': ParameterValue(arg('speed_kmh'), value_type=float),
            'track_quality': arg('track_quality'),
            'duration': ParameterValue(arg('duration'), value_type=float),
            'publish_clock': sim_time,
            'rate_factor': ParameterValue(arg('rate_factor'), value_type=float)}])
    estimator = Node(
        package='ride_comfort_ros', executable='comfort_estimator', name='comfort_estimator',
        namespace='',
        output='screen', emulate_tty=True,
        parameters=[arg('config'), {'use_sim_time': sim_time}])
    recorder = OpaqueFunction(function=_recorder, condition=IfCondition(arg('record')))
    return LaunchDescription([
        DeclareLaunchArgument('speed_kmh', default_value='250.0', description='km/h'),
        DeclareLaunchArgument('track_quality', default_value='low',
                              description='ORE B176 track quality: low or high'),
        DeclareLaunchArgument('duration', default_value='0.0',
                              description='simulated seconds, 0 = unbounded'),
        DeclareLaunchArgument('config', default_value=config, description='parameter file'),
        DeclareLaunchArgument('record', default_value='true',
                              description='record all topics with ros2 bag record -s mcap'),
        DeclareLaunchArgument('bag', default_value='',
                              description='output bag directory (must not exist); default '
                              'rosbag2_<date>-<time>'),
        DeclareLaunchArgument('publish_clock', default_value='false',
                              description='simulator publishes /clock; others use sim time'),
        DeclareLaunchArgument('rate_factor', default_value='10.0',
                              description='simulated seconds per wall second with '
                              'publish_clock (0 = as fast as possible)'),
        recorder,
        estimator,
        simulator,
        RegisterEventHandler(OnProcessExit(target_action=simulator,
                                           on_exit=[EmitEvent(event=Shutdown(
                                               reason='simulation finished'))])),
    ])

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

"""Loopback-only DDS for every test that starts rclpy or launches nodes: one definition."""

import os

CYCLONEDDS_LOOPBACK = (
    '<CycloneDDS><Domain><General><Interfaces><NetworkInterface name="lo"/></Interfaces>'
    '<AllowMulticast>false</AllowMulticast></General><Discovery>'
    '<ParticipantIndex>auto</ParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers>'
    '</Discovery></Domain></CycloneDDS>')


def _has_package(name: str) -> bool:
    try:
        from ament_index_python.packages import get_package_prefix
        get_package_prefix(name)
        return True
    except Exception:  # noqa: BLE001 - no ament index or no such package: not available
        return False


def use_loopback_dds() -> None:
    """
    Keep DDS on this machine, for either RMW; Cyclone DDS where installed, else Fast DDS.

    Cyclone: interface lo, no multicast, peer 127.0.0.1. Fast DDS (the pip wheels' RMW):
    shared-memory transport only. Both: discovery range LOCALHOST, and a domain of the run's
    own (from its process id) so that parallel runs do not meet.
    """
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['CYCLONEDDS_URI'] = CYCLONEDDS_LOOPBACK
    os.environ['FASTDDS_BUILTIN_TRANSPORTS'] = 'SHM'
    os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
    if 'RMW_IMPLEMENTATION' not in os.environ:
        os.environ['RMW_IMPLEMENTATION'] = 'rmw_cyclonedds_cpp' \
            if _has_package('rmw_cyclonedds_cpp') else 'rmw_fastrtps_cpp'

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
What goes on the wire and into a bag: topic names, message layouts, statuses.

What lives here: the topics, their types and QoS (``topics``), the encoding of the science's
results as ROS messages and the decoding of IMU messages (``messages``), the diagnostic
statuses (``diagnostics``) and a run's provenance (``provenance``).

It may import the shared base, the science (``comfort``, ``model``, ``condition``) and
``bags``; never config, the CLI or ROS.
"""

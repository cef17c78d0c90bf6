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
The ride: how fast and where the vehicle went, and whether it ran over each block.

``gnss`` screens NavSatFix positions and differentiates them into a speed; ``speed`` keeps
a speed series and judges each block running or standing (the ``comfort.standstill``
judge protocol); ``located`` gives the position, distance travelled and speed at any stamp.

It may import the shared base and ``comfort`` (the judge's verdicts), nothing above: no
vehicle model, no bag, no ROS.
"""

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
The vehicle and the track: the paper's model, simulated and predicted.

What lives here: the vehicle's parameters (``vehicle_parameters``), the carbody's bending mode
(``mode_shape``), the modal model (``vehicle``), its state space (``state_space``), the track
irregularity (``track``), the time-domain simulation (``simulation``) and the simulated IMU
(``imu``), the frequency-domain prediction of comfort (``prediction``), and the paper's own
tables and parameter studies (``paper``, ``study``).

It may import the shared base and ``comfort`` (the prediction weights as EN 12299 does);
never bags, the config contract, the CLI or ROS.
"""

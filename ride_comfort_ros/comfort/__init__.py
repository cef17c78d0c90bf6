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
EN 12299 comfort: the weightings, the indices and the streaming estimator.

What lives here: the frequency weightings (``weighting``), the comfort indices and classes
(``indices``), the per-point streaming estimator (``estimator``) and the stages it chains:
intake (``screening``, ``jumps``, ``sampling``, ``stamps``, ``specific_force``,
``mounting``), the carbody-frame weighted stream (``carbody``, with ``spectra``), the 5-s
blocks and Cc (``bins``, ``blocks``, ``continuous``) and the record of blocks
(``history``), a seat's rolling N_VA (``seat_comfort``); what it gives (``results``),
and the series of its updates (``series``, ``columns``).

It may import the shared base (``errors``, ``interrupts``, ``outputs``) and nothing else of
the package: the standard knows no vehicle model, no bag and no ROS.
"""

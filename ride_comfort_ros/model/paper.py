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
The numbers the paper prints (Dumitriu), as published: the reference for tests and figures.

These are the paper's values, not this package's results; the package computes its own and
sets them beside these. Points are (centre, front, rear). Conditions (README, The model): low-level
track, EN 12299 weighting, eq. (47) convention, 250 km/h unless stated.
"""

from __future__ import annotations

POINTS = ('centre', 'front', 'rear')

# Section 7 text on Fig. 4: 200 km/h, bending frequency (Hz) -> N_MV at the three points
FIG4_QUOTES = {6.0: (2.1, 1.82, 1.78), 12.0: (0.6, 1.39, 1.44)}
FIG4_SPEED_KMH = 200.0

# Table 3: approximate (uncoupled) natural frequencies, Hz
TABLE3 = {'carbody bounce': 1.17, 'carbody pitch': 1.46, 'carbody bending': 8.00,
          'bogie bounce': 6.61, 'bogie pitch': 9.63}

# Table 4, 8 Hz bending: columns are k_xc = 0.1, 1, ..., 9 MN/m (docs/model.md, conventions
# row 3: labels shifted by one; traction_stiffness = 2 k_xc)
TABLE4_KXC = (0.1e6, 1e6, 2e6, 3e6, 4e6, 5e6, 6e6, 7e6, 8e6, 9e6)
TABLE4 = ((1.75, 1.82, 1.92, 2.04, 2.17, 2.32, 2.48, 2.64, 2.80, 2.97),
          (1.71, 1.77, 1.83, 1.89, 1.97, 2.04, 2.13, 2.21, 2.30, 2.38),
          (1.94, 1.97, 2.00, 2.04, 2.08, 2.14, 2.19, 2.26, 2.32, 2.40))

# Table 5: bending frequency -> ((zeta_zc, N_MV min) at centre, front, rear)
TABLE5 = {6.0: ((0.11, 1.53), (0.17, 1.72), (0.20, 2.08)),
          8.0: ((0.06, 1.78), (0.15, 1.80), (0.22, 1.87)),
          10.0: ((0.13, 0.98), (0.19, 1.51), (0.26, 1.69)),
          12.0: ((0.13, 0.97), (0.19, 1.53), (0.26, 1.70)),
          14.0: ((0.15, 0.84), (0.19, 1.52), (0.25, 1.69))}

# Table 6, 8 Hz bending: primary damping ratio zeta_zb -> N_MV
TABLE6_ZETA = (0.1, 0.2, 0.3, 0.4, 0.5)
TABLE6 = ((2.22, 1.95, 1.80, 1.71, 1.67),
          (1.98, 1.84, 1.75, 1.70, 1.66),
          (2.13, 2.01, 1.93, 1.87, 1.83))

STUDY_SPEED_KMH = 250.0   # Fig. 5-7 and Tables 4-6

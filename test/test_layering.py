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

"""Dependencies point one way: the science modules import nothing from the contract or above."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / 'ride_comfort_ros'
SCIENCE = ('columns', 'comfort', 'condition', 'estimator', 'identification', 'imu',
           'mode_shape', 'mounting', 'sampling',
           'series', 'simulation', 'spectra', 'spectral', 'state_space', 'track', 'vehicle',
           'vehicle_parameters', 'weighting')
ABOVE = {'parameters', 'cli', 'pipeline', 'figures', 'nodes', 'bag', 'bag_reader',
         'mcap_chunks', 'messages', 'launch_support', 'diagnostics', 'fleet', 'fleet_engines',
         'fleet_results', 'report'}


@pytest.mark.parametrize('module', SCIENCE)
def test_science_module_imports_nothing_above_it(module):
    tree = ast.parse((PACKAGE / f'{module}.py').read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level >= 1 and node.module:
            imported.add(node.module.split('.')[0])
        if isinstance(node, ast.Import):
            imported.update(a.name.split('.')[0] for a in node.names)
    assert not imported & (ABOVE | {'rclpy', 'ride_comfort_ros'}), imported & ABOVE

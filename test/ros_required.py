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
Import a ROS module or skip the test module, unless the run must have ROS.

``RIDE_COMFORT_REQUIRE_ROS=1`` (set by ``.ci/run``'s ROS suite, where the pip wheels are
installed) turns the skip into a failure: there the node tests and the ament linters must
run, not quietly skip.
"""

import importlib
import os

import pytest

REQUIRED = os.environ.get('RIDE_COMFORT_REQUIRE_ROS') == '1'


def import_or_skip(module: str, reason: str):
    """Return the module; skip (or, where ROS is required, fail) when it cannot be imported."""
    if REQUIRED:
        return importlib.import_module(module)
    return pytest.importorskip(module, reason=reason)

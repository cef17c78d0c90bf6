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
What the launch files need to know about the package: its files and a config's values.

Used by ``launch/*.launch.py``; kept here so both launch files share one lookup.
"""

from __future__ import annotations

import os
from typing import Any

import yaml

from .parameters import default_config_path, PACKAGE_NAME


def package_file(*path: str) -> str:
    """Return the installed path of a file of this package (ament index share directory)."""
    from ament_index_python.packages import get_package_share_directory
    return os.path.join(get_package_share_directory(PACKAGE_NAME), *path)


def config_parameter(config: str, node: str, name: str) -> Any:
    """Look a parameter up as ``node`` sees it: its section, ``/**``, then the package config."""
    for path in (config, str(default_config_path())):
        with open(path) as handle:
            document = yaml.safe_load(handle) or {}
        for section in (node, '/' + node, '/**'):
            params = (document.get(section) or {}).get('ros__parameters') or {}
            if name in params:
                return params[name]
    return None

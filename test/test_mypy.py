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

"""The package type-checks clean (mypy, settings in pyproject.toml), as a linter."""

from pathlib import Path

import pytest
from ros_required import import_or_skip

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.linter
def test_mypy(monkeypatch):
    api = import_or_skip('mypy.api', 'mypy is in the lint extra; absent here')
    monkeypatch.chdir(ROOT)             # pyproject.toml's [tool.mypy] names the files
    out, err, status = api.run(['--config-file', str(ROOT / 'pyproject.toml')])
    assert status == 0, out + err

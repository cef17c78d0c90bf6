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

"""Which point gets which of the given settings when some of its topics are not in the bag."""

import json

from imu_bags import uniform_stamps, vertical_sine, write_imu_topics
import pytest
from ride_comfort_ros.cli.main import main


def test_a_missing_topic_takes_its_mounting_with_it(tmp_path, capsys):
    # three topics given with three mountings, the first not in the bag: the other two keep
    # their own (before, every mounting after the missing topic moved one point up, so /a
    # got /missing's and /b got /a's: a wrong rotation on a real value, without a word)
    t = uniform_stamps(20.0, 100.0)
    path = write_imu_topics(tmp_path / 'bag', {'/a': (t, vertical_sine(t)),
                                               '/b': (t, vertical_sine(t))})
    code = main(['replay', str(path), '--topics', '/missing,/a,/b', '--json',
                 '--mounting', '0,0,0;10,0,0;0,0,20'])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out['mounting']['a']['roll_deg'] == pytest.approx(10.0, abs=1e-9)
    assert out['mounting']['a']['yaw_deg'] == pytest.approx(0.0, abs=1e-9)
    assert out['mounting']['b']['yaw_deg'] == pytest.approx(20.0, abs=1e-9)
    assert out['mounting']['b']['roll_deg'] == pytest.approx(0.0, abs=1e-9)
    assert '/missing: not in the bag; point skipped' in ' | '.join(out['warnings'])

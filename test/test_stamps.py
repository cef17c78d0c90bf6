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

"""Header stamps that carry no time (issue 18, item 2): the log time takes over, said once."""

import json

from imu_bags import NS, uniform_stamps, write_imu_bag
import numpy as np
import pytest
from ride_comfort_ros.stamps import DECIDE_MESSAGES, header_problem, StampChoice

FS = 200.0
SECONDS = 70        # auto rate, level mounting given: 60 s of blocks after the rate window


@pytest.mark.parametrize('header,problem', [
    (np.arange(50) * 5_000_000, ''),
    (np.zeros(50, np.int64), 'all zero'),
    (np.full(50, 7 * NS), 'all equal (7.000000 s)'),
    # a driver that stamps every fourth message: 12 of the 49 steps go forward
    (np.repeat(np.arange(13), 4)[:50] * 20_000_000, 'only 24% of them after the one before'),
    (np.r_[np.arange(40), np.arange(10)] * 5_000_000, ''),     # one jump back: usable
])
def test_stamps_that_do_not_advance_are_told(header, problem):
    assert header_problem(header) == problem


def test_the_choice_is_the_same_however_the_messages_come():
    rng = np.random.default_rng(2)
    log = 1000 * NS + np.cumsum(rng.integers(4_000_000, 6_000_000, 1000))
    header = np.zeros(1000, np.int64)
    values = rng.normal(size=(1000, 3))
    results = []
    for chunk in (1, 7, DECIDE_MESSAGES - 1, 1000):
        choice = StampChoice('auto', '/imu')
        parts = [choice.add(header[k:k + chunk], log[k:k + chunk], values[k:k + chunk])
                 for k in range(0, 1000, chunk)] + [choice.finish()]
        stamps = np.concatenate([p[0] for p in parts])
        results.append((stamps, np.concatenate([p[1] for p in parts])))
        assert choice.note.startswith('/imu: header stamps all zero in the first 200 '
                                      'messages: the samples are timed by their log time')
    for stamps, got in results:
        np.testing.assert_array_equal(stamps, log)       # every sample, once, log-timed
        np.testing.assert_array_equal(got, values)
    # fewer messages than the decision needs: released, and decided, at the end
    choice = StampChoice('auto', '/imu')
    assert len(choice.add(header[:5], log[:5], values[:5])[0]) == 0
    np.testing.assert_array_equal(choice.finish()[0], log[:5])


def _values(cli, bag, *extra):
    code, out, err = cli(['replay', bag, '--json', '--topics', '/imu', '--mounting', '0,0,0',
                          *extra])
    return code, json.loads(out), err


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    """Three bags of one 1-3 Hz random vertical signal: good, zero and frozen header stamps."""
    root = tmp_path_factory.mktemp('stamps')
    stamps = uniform_stamps(SECONDS, FS)
    rng = np.random.default_rng(5)
    t = (stamps - stamps[0]) / NS
    force = np.zeros((len(t), 3))
    force[:, 2] = 9.81 + sum(a * np.sin(2 * np.pi * f * t + p) for a, f, p in zip(
        rng.uniform(0.1, 0.3, 5), rng.uniform(1.0, 3.0, 5), rng.uniform(0, 6.3, 5)))
    # logged as a recorder receives a driver that sends each sample: 0.2-3 ms late (a
    # driver sending in bursts gives log times in bursts: see docs, not timed here)
    log = np.maximum.accumulate(stamps + rng.integers(200_000, 3_000_000, len(t)))
    return {'good': write_imu_bag(root / 'good', stamps, force, log),
            'zero': write_imu_bag(root / 'zero', np.zeros_like(stamps), force, log),
            'frozen': write_imu_bag(root / 'frozen', np.full_like(stamps, stamps[0]),
                                    force, log)}


@pytest.mark.parametrize('kind', ['zero', 'frozen'])
def test_header_stamps_without_time_fall_back_to_the_log_time(cli, bags, kind):
    code, good, _ = _values(cli, bags['good'])
    assert code == 0 and good['valid_blocks']['imu'] >= 10
    assert not any('log time' in w for w in good['warnings'])
    code, out, _ = _values(cli, bags[kind])
    assert code == 0
    notes = [w for w in out['warnings'] if 'log time' in w]
    assert len(notes) == 1 and notes[0].startswith('/imu: header stamps all'), out['warnings']
    assert not any('duplicate' in w for w in out['warnings'])
    assert out['valid_blocks'] == good['valid_blocks']
    for key in ('n_mv_en12299', 'n_mv_vertical_en12299', 'n_mv_gaussian'):
        # 2 % (the bound): the log time's 0.2-3 ms of jitter through the resampler
        assert out[key]['imu'] == pytest.approx(good[key]['imu'], rel=0.02), key


def test_stamps_header_is_followed_and_log_forced(cli, bags):
    code, out, err = _values(cli, bags['zero'], '--stamps', 'header')
    assert code == 3 and out['n_mv_en12299']['imu'] is None
    assert any('duplicate' in w for w in out['warnings'])
    assert err.startswith('ride-comfort: no value: imu: ')
    code, good, _ = _values(cli, bags['good'])
    code, logged, _ = _values(cli, bags['good'], '--stamps', 'log')
    assert code == 0 and not any('log time' in w for w in logged['warnings'])  # as asked
    assert logged['n_mv_en12299']['imu'] == pytest.approx(good['n_mv_en12299']['imu'],
                                                          rel=0.02)


def test_a_bad_stamps_or_units_option_is_one_line(cli, bags):
    for option, value in (('--stamps', 'gps'), ('--units', 'mg')):
        code, _, err = cli(['replay', bags['good'], '--topics', '/imu', option, value])
        assert code == 2 and len(err.strip().splitlines()) == 1, err
        assert f"= '{value}': must be one of" in err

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
from ride_comfort_ros.comfort.stamps import (DECIDE_MESSAGES, GROUP, header_problem, regular_times,
                                             StampChoice)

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


def _received(stamps, rng, burst=20_000_000):
    """Log times of a driver that sends in ``burst``-ns bursts: each at its burst's end."""
    return np.maximum.accumulate(stamps - stamps % burst + burst
                                 + rng.integers(200_000, 3_000_000, len(stamps)))


def test_log_times_in_bursts_are_put_back_on_the_sample_clock():
    rng = np.random.default_rng(4)
    true = 1000 * NS + np.arange(3000) * 5_000_000         # 200 Hz
    true[1500:] += 2 * NS                                  # a 2-s silence: a gap
    log = _received(true, rng)
    assert (np.diff(log) <= 1_000_000).mean() > 0.6       # as logged: 1 ms for 5 ms steps
    for lo in range(0, 3000, GROUP):
        got = regular_times(log[lo:lo + GROUP])
        lag = got - true[lo:lo + GROUP]
        # every sample within 1 ms of its time after one constant shift: the least lag,
        # at most a burst and the jitter (a shift of all samples changes no value)
        assert np.ptp(lag) < 1_000_000, np.ptp(lag)
        assert 0 <= lag.min() <= 23_000_000
        steps = np.diff(got)[np.diff(true[lo:lo + GROUP]) == 5_000_000]
        assert np.abs(steps - 5_000_000).max() <= 2_000       # the period, not the bursts
    gapped = regular_times(log[1000:2000])
    assert np.diff(gapped).max() > 1.9 * NS                # the silence stays a gap


def test_the_choice_is_the_same_however_the_messages_come():
    rng = np.random.default_rng(2)
    true = 1000 * NS + np.arange(2500) * 5_000_000
    log = _received(true, rng)
    header = np.zeros(2500, np.int64)
    values = rng.normal(size=(2500, 3))
    results = []
    for chunk in (1, 7, DECIDE_MESSAGES - 1, GROUP + 1, 2500):
        choice = StampChoice('auto', '/imu')
        parts = [choice.add(header[k:k + chunk], log[k:k + chunk], values[k:k + chunk])
                 for k in range(0, 2500, chunk)] + [choice.finish()]
        stamps = np.concatenate([p[0] for p in parts])
        results.append((stamps, np.concatenate([p[1] for p in parts])))
        assert choice.note.startswith('/imu: header stamps all zero in the first 200 '
                                      'messages: the samples are timed by their log time')
    for stamps, got in results:
        np.testing.assert_array_equal(stamps, results[0][0])    # the same bits, any chunks
        np.testing.assert_array_equal(got, values)              # every sample, once
        assert np.ptp(stamps - true) < 1_000_000               # on the sample clock
    # fewer messages than the decision needs: released, and decided, at the end
    choice = StampChoice('auto', '/imu')
    assert len(choice.add(header[:5], log[:5], values[:5])[0]) == 0
    np.testing.assert_array_equal(choice.finish()[0], log[:5])    # too few for a line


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
    # logged as a recorder receives a driver that sends in 20-ms bursts, 0.2-3 ms late
    log = _received(stamps, rng)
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
        # 2 % (the bound): the sample clock from the log times, within 1 ms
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

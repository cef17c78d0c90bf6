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

"""What /diagnostics says before, during and after the warm-up (ROS-free)."""

import numpy as np
from ride_comfort_ros.comfort.estimator import ComfortMonitor, NS
from ride_comfort_ros.comfort.mounting import parse_mounting
from ride_comfort_ros.comfort.seat_comfort import SeatUpdate
from ride_comfort_ros.interface.diagnostics import OK, point_status, seat_status, STALE, WARN

G = 9.80665


def _feed(monitor, seconds, start=1000 * NS, fs=500):
    t = start + np.arange(int(seconds * fs)) * (NS // fs)
    z = G + 0.4 * np.sin(2 * np.pi * 4.0 * (t - start) / NS)
    force = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
    return monitor.step('centre', t, force)


def test_no_data_is_stale_and_says_so():
    status = point_status('centre', None, received=False)
    assert status.level == STALE and status.message == 'no data yet'
    assert dict(status.values)['comfort_class_en12299'] == 'no data'


def test_data_without_a_block_is_warming_up_with_what_it_measures():
    # auto rate and mounting: the first 120 s are buffered to measure the mounting; after
    # 35 s of data the status says so (OK, not STALE, and no empty class)
    monitor = ComfortMonitor(['centre'])
    result = _feed(monitor, 35.0)
    assert not result.updates
    status = point_status('centre', None, warm_up=monitor.estimators['centre'].warm_up())
    assert status.level == OK
    assert status.message == ('warming up: measuring the sample rate and mounting: '
                              '35 of 120 s of data')
    values = dict(status.values)
    assert values['comfort_class_en12299'] == 'warming up' and values['warming_up'] == 'true'


def test_first_blocks_warming_up_then_a_class():
    level = parse_mounting('0,0,0', 'test')
    monitor = ComfortMonitor(['centre'], 500.0, block_duration=1.0, evaluation_blocks=5,
                             mountings={'centre': level})
    est = monitor.estimators['centre']
    assert est.warm_up() == 'filters settling (3 s), then the first 1-s block'
    updates = _feed(monitor, 12.0).updates
    first = updates[0]          # the settling block: excluded, nothing valid yet
    status = point_status('centre', first)
    assert np.isnan(first.n_mv_en12299) and status.level == OK
    assert status.message == 'warming up: no valid block yet'
    assert dict(status.values)['comfort_class_en12299'] == 'warming up'
    # the same with an incident behind it: WARN, and the incident named
    status = point_status('centre', first, problem='gap at 1001.000 s')
    assert status.level == WARN and status.message.endswith('; gap at 1001.000 s')
    valid = next(u for u in updates if u.valid_blocks >= 1)
    status = point_status('centre', valid)
    assert status.message.startswith('N_MV ') and ', warming up (' in status.message
    assert dict(status.values)['comfort_class_en12299'] in ('very good', 'good')
    done = point_status('centre', updates[-1])
    assert 'warming up' not in done.message and dict(done.values)['warming_up'] == 'false'


def test_stopped_data_is_stale():
    status = point_status('centre', None, stale=True)
    assert status.level == STALE and status.message == 'data stopped'


def test_the_level_is_health_not_the_comfort_class():
    # issue 20 (5): a poor ride was a diagnostic ERROR, which a health monitor reads as a
    # hardware fault. Now a valid value is OK whatever its class (the class is a value); an
    # incident behind it is WARN
    from ride_comfort_ros.comfort.estimator import ComfortUpdate
    for n_mv, cls in ((1.2, 'good'), (3.0, 'acceptable'), (4.5, 'poor'), (6.0, 'very poor')):
        u = ComfortUpdate('centre', 1005 * NS, 0.3, n_mv, n_mv, False, 60)
        status = point_status('centre', u)
        assert status.level == OK and dict(status.values)['comfort_class_en12299'] == cls
        assert f'({cls})' in status.message
        assert point_status('centre', u, problem='gap at 1001.000 s').level == WARN


def test_a_status_shows_the_latest_period_after_the_rolling_values():
    # the key-values of /comfort/methods' layout, prefixed period_, between the rolling
    # values and the rate/mounting extras: a count whole, the stamp to the ms, the rest to
    # 4 places (what a monitor's rule compares)
    from ride_comfort_ros.comfort.estimator import ComfortUpdate
    from ride_comfort_ros.comfort.periods import PeriodValues
    from ride_comfort_ros.interface.messages import named_period_values
    from ride_comfort_ros.interface.topics import METHOD_FIELDS
    values = {'n_vd': 1.23456, 'n_mv_en12299': 1.5, 'valid_blocks': 60,
              'iso2631': {k: {'x': 0.01, 'y': 0.02, 'z': 0.123456}
                          for k in ('a_w_rms', 'vdv', 'mtvv', 'crest_factor')},
              'sperling_wz': {'x': 1.0, 'y': 1.5, 'z': 2.25}}
    period = PeriodValues('centre', 1003 * NS, 1303 * NS, values)
    u = ComfortUpdate('centre', 1305 * NS, 0.3, 1.2, 1.2, False, 60)
    status = point_status('centre', u, extra=(('sample_rate', '500'),),
                          period=named_period_values(period))
    keys = [k for k, _ in status.values]
    shown = dict(status.values)
    assert keys[keys.index('block_end_stamp') + 1:] == \
        [f if f == 'period_duration' else f'period_{f}' for f in METHOD_FIELDS] + \
        ['period_end_stamp', 'sample_rate']
    assert [shown[k] for k in ('period_n_vd', 'period_vdv_z', 'period_sperling_wz_y',
                               'period_valid_blocks', 'period_duration',
                               'period_end_stamp')] == \
        ['1.2346', '0.1235', '1.5000', '60', '300.0000', '1303.000']


def test_a_seats_status_has_its_n_va_and_goes_stale_with_a_sensor():
    # 2.314 is EN 12299's 2 <= N < 4 class; a sensor whose data stopped holds the seat's
    # value, so the status is STALE and names it, the latest value still shown
    update = SeatUpdate('A', 1035 * NS, 2.314, 0.1, 0.05, 0.2, 0.3, 7, True)
    status = seat_status('A', update)
    values = dict(status.values)
    assert (status.level, status.name, status.hardware_id) == \
        (OK, 'ride_comfort: seat A', 'ride_comfort/seat/A')
    assert status.message == 'N_VA 2.31 (acceptable), warming up (7 blocks)'
    assert (values['n_va'], values['a_xd95'], values['valid_blocks'],
            values['block_end_stamp']) == ('2.3140', '0.30000', '7', '1035.000')
    stale = seat_status('A', update, 'backrest /b: data stopped')
    assert stale.level == STALE and stale.message.endswith('; backrest /b: data stopped')
    assert dict(stale.values)['n_va'] == '2.3140'
    first = seat_status('A', None, 'seat /s: no data yet')
    assert (first.level, first.message) == (STALE, 'seat /s: no data yet')
    assert seat_status('A', None).level == OK

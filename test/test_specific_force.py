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
Units and gravity (issue 18, item 1): g detected and scaled, else no value with the reason.

No gravity (under an auto mounting) or a mis-scaled sensor gives no value and says why,
never a plausible wrong number.
"""

import json
import math

from imu_bags import G, uniform_stamps, vertical_sine, write_imu_bag
import numpy as np
import pytest
from ride_comfort_ros.comfort.estimator import PointEstimator
from ride_comfort_ros.comfort.mounting import MountingSpec
from ride_comfort_ros.comfort.specific_force import assess_units, median_magnitude
from ride_comfort_ros.comfort.weighting import weighting_magnitude

FS = 100.0
SECONDS = 130               # the 120-s mounting window and two blocks after it
# a 2 Hz, 0.5 m/s^2 vertical sine: every 5-s block rms 0.5/sqrt(2) |W_ab(2 Hz)|
EXPECTED = 6 * 0.5 / math.sqrt(2) * weighting_magnitude(np.array([2.0]))[0]


@pytest.mark.parametrize('median,units,auto,scale,evaluated,text', [
    (9.81, 'auto', True, 1.0, True, ''),
    (9.80665 * 1.049, 'auto', True, 1.0, True, ''),            # inside the 5 % band
    (1.00, 'auto', True, G, True, 'units: g detected: median |f| 1.00'),
    (0.951, 'auto', True, G, True, 'units: g detected: median |f| 0.95'),
    (0.05, 'auto', True, 1.0, False, 'no gravity in the signal (linear acceleration?): '
     'give --mounting ROLL,PITCH,YAW'),
    (0.05, 'auto', False, 1.0, True, 'evaluated with the given mounting'),
    (3.24, 'auto', True, 1.0, False, 'median |f| 3.24 is neither 9.81 m/s^2 nor 1 g'),
    (9.80665 * 1.06, 'auto', True, 1.0, False, 'is neither'),  # just outside the band
    (1.06, 'auto', True, 1.0, False, 'is neither'),
    (3.24, 'm/s2', True, 1.0, True, ''),                       # the user's word is followed
    (9.81, 'g', True, G, True, ''),
    (0.05, 'm/s2', True, 1.0, False, 'no gravity in the signal'),
])
def test_the_median_force_decides_unit_and_gravity(median, units, auto, scale, evaluated,
                                                   text):
    found = assess_units(median, units, auto)
    assert found.scale == scale
    assert (found.refusal == '') == evaluated, found
    assert text in (found.note + found.refusal)
    assert bool(text) == bool(found.note or found.refusal)     # nothing said without cause


def test_the_median_is_gravity_not_the_vibration():
    # a sensor tilted 30 deg with 2 m/s^2 of vibration on every axis: the median's
    # magnitude is g within 1 % (the vibration is centred on zero)
    rng = np.random.default_rng(3)
    up = G * np.array([0.0, math.sin(math.radians(30)), math.cos(math.radians(30))])
    force = up + rng.normal(0, 2.0, (12000, 3))
    assert median_magnitude(force) == pytest.approx(G, rel=0.01)


def _replay(cli, bag, *extra):
    code, out, err = cli(['replay', bag, '--json', '--topics', '/imu', *extra])
    return code, json.loads(out), err


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp('units')
    stamps = uniform_stamps(SECONDS, FS)
    force = vertical_sine(stamps)
    linear = vertical_sine(stamps, gravity=0.0)
    linear[:, 1] += 0.05          # the lateral bias that tilted the auto mounting 90 deg
    return {'m/s2': write_imu_bag(root / 'ms2', stamps, force),
            'g': write_imu_bag(root / 'g', stamps, force / G),
            'linear': write_imu_bag(root / 'linear', stamps, linear),
            'scaled': write_imu_bag(root / 'scaled', stamps, force * 0.33)}


def test_a_bag_in_g_is_detected_scaled_and_warned(cli, bags):
    code, good, _ = _replay(cli, bags['m/s2'])
    assert code == 0 and not any('units' in w for w in good['warnings'])
    # 1 %: the digital W_ab at 100 Hz against the analogue (0.7 %) and the blocks' phase
    assert good['n_mv_vertical_en12299']['imu'] == pytest.approx(EXPECTED, rel=0.01)
    code, out, _ = _replay(cli, bags['g'])
    assert code == 0
    assert any('imu: units: g detected: median |f| 1.00' in w for w in out['warnings'])
    # the same samples times 9.80665 / 9.80665: equal to the last bits' rounding
    for key in ('n_mv_en12299', 'n_mv_vertical_en12299', 'n_mv_gaussian'):
        assert out[key]['imu'] == pytest.approx(good[key]['imu'], rel=1e-9)
    # the user's word wins: --units m/s2 on the g bag reads ten times low, without a note
    code, forced, _ = _replay(cli, bags['g'], '--units', 'm/s2')
    assert forced['n_mv_vertical_en12299']['imu'] == pytest.approx(EXPECTED / G, rel=0.01)
    assert not any('units' in w for w in forced['warnings'])


def test_no_gravity_with_auto_mounting_is_no_value_and_exit_3(cli, bags):
    code, out, err = _replay(cli, bags['linear'])
    assert code == 3
    reason = out['reasons']['imu']
    assert reason.startswith('no gravity in the signal (linear acceleration?): give '
                             '--mounting ROLL,PITCH,YAW'), reason
    assert out['n_mv_en12299']['imu'] is None and out['valid_blocks']['imu'] == 0
    assert err.strip() == f'ride-comfort: no value: imu: {reason}'
    # with the mounting given it is evaluated as given: the right vertical value
    code, given, _ = _replay(cli, bags['linear'], '--mounting', '0,0,0')
    assert code == 0 and given['reasons']['imu'] is None
    assert given['n_mv_vertical_en12299']['imu'] == pytest.approx(EXPECTED, rel=0.01)
    assert any('no gravity in the signal' in w for w in given['warnings'])


def test_a_mis_scaled_sensor_is_no_value_unless_units_are_given(cli, bags):
    code, out, _ = _replay(cli, bags['scaled'])
    assert code == 3
    assert 'median |f| 3.24 is neither' in out['reasons']['imu']
    code, out, _ = _replay(cli, bags['scaled'], '--units', 'm/s2')
    assert code == 0
    assert out['n_mv_vertical_en12299']['imu'] == pytest.approx(0.33 * EXPECTED, rel=0.01)


def test_the_text_table_shows_a_dash_and_the_reason(cli, bags):
    code, out, err = cli(['replay', bags['linear'], '--topics', '/imu'])
    assert code == 3 and 'nan' not in out
    rows = out.splitlines()
    assert any(r.split()[-2:] == ['imu', '–'] for r in rows if 'EN 12299 standard' in r)
    assert any(r.lstrip().startswith('no value') and 'no gravity in the signal' in r
               for r in rows)
    # the labels are one width: every value column starts at the same place
    starts = {r.index(' imu ') for r in rows if r.startswith('  EN') or r.startswith('  eq')}
    assert len(starts) == 1, rows


def test_units_in_g_are_chunk_independent_bit_for_bit():
    stamps = uniform_stamps(SECONDS, FS)
    force = vertical_sine(stamps) / G

    def run(chunk):
        est = PointEstimator('p', mounting=MountingSpec())
        out = []
        for k in range(0, len(stamps), chunk):
            out += est.step(stamps[k:k + chunk], force[k:k + chunk]).updates
        out += est.finish().updates
        return np.array([(u.stamp_ns, u.block_rms, u.n_mv_en12299) for u in out])
    whole = run(len(stamps))
    assert len(whole) >= 2 and np.isfinite(whole[-2:]).all()
    assert whole[-1, 2] == pytest.approx(EXPECTED, rel=0.01)      # scaled: not 1/9.8 of it
    for chunk in (1, 37, 4096):     # the scale is decided on the window, not on a chunk
        np.testing.assert_array_equal(run(chunk), whole)


def test_report_without_any_value_writes_its_page_and_exits_3(cli, bags, tmp_path):
    code, out, err = cli(['report', bags['linear'], '--topics', '/imu', '--out',
                          tmp_path / 'r'])
    assert code == 3 and err.strip().splitlines()[-1].startswith(
        'ride-comfort: no value: imu: no gravity in the signal')
    page = (tmp_path / 'r' / 'report.html').read_text()
    assert 'no gravity in the signal (linear acceleration?)' in page     # it says why


def test_identify_without_any_value_exits_3_with_the_reason(cli, bags):
    code, out, err = cli(['identify', bags['linear'], '--topics', '/imu', '--points',
                          'centre', '--speed', '250'])
    assert code == 3 and out == ''
    assert err.strip() == ('ride-comfort: no value: centre: no gravity in the signal (linear '
                           'acceleration?): give --mounting ROLL,PITCH,YAW (median |f| '
                           '0.05 m/s^2)')

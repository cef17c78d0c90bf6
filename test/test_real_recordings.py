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

"""Real smartphone recordings (PyRidy's test files, see test/data/README.md) as bags, replayed."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from ride_comfort_ros.cli.main import main
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import StoragePlugin
from rosbags.typesys import get_typestore, Stores

DATA = Path(__file__).parent / 'data' / 'pyridy_phone_acc.npz'
NS = 10 ** 9
STORE = get_typestore(Stores.ROS2_JAZZY)
TOPIC = '/phone/imu'


def phone_bag(sample: str, path: Path) -> tuple[Path, np.ndarray, np.ndarray]:
    """One recording as a rosbag2 sqlite3 bag (Humble's default storage), stamps as recorded."""
    data = np.load(DATA)
    t, acc = data[f'{sample}_time_ns'], data[f'{sample}_acc'].astype(float)
    T = STORE.types
    vec = T['geometry_msgs/msg/Vector3']
    with Writer(path, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        conn = writer.add_connection(TOPIC, 'sensor_msgs/msg/Imu', typestore=STORE)
        for stamp, (x, y, z) in zip(t.tolist(), acc.tolist()):
            msg = T['sensor_msgs/msg/Imu'](
                header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
                    sec=stamp // NS, nanosec=stamp % NS), frame_id='phone'),
                orientation=T['geometry_msgs/msg/Quaternion'](x=0, y=0, z=0, w=1),
                orientation_covariance=np.array([-1.0] + [0.0] * 8),
                angular_velocity=vec(x=0.0, y=0.0, z=0.0),
                angular_velocity_covariance=np.array([-1.0] + [0.0] * 8),
                linear_acceleration=vec(x=x, y=y, z=z),
                linear_acceleration_covariance=np.zeros(9))
            writer.write(conn, stamp, STORE.serialize_cdr(msg, 'sensor_msgs/msg/Imu'))
    return path, t, acc


def replay(path, capsys):
    code = main(['replay', str(path), '--topics', TOPIC, '--json'])
    out = json.loads(capsys.readouterr().out)
    # 0 with a value; 3 (issue 18) when the point has none, the JSON printed all the same
    assert code == (3 if out['valid_blocks']['phone'] == 0 else 0)
    return out


@pytest.mark.parametrize('sample', ['sample1', 'sample3', 'sample4'])
def test_phone_recording_replays_without_sample_rate(sample, tmp_path, capsys):
    path, t, acc = phone_bag(sample, tmp_path / sample)
    out = replay(path, capsys)
    assert out['formats'] == ['sqlite3'] and out['messages'] == {TOPIC: len(t)}
    # the phone's rate, from its stamps: the mean interval over the first 120 s (the
    # mounting window) without the gap, to the four digits reported (0.05 Hz); its median
    # interval of 2.316 ms (431.7 Hz) agrees within 0.1 %
    first = t[t < t[0] + 120 * NS]
    steps = np.diff(first)
    steps = steps[steps < 1.5 * np.median(steps)]
    assert out['sample_rate']['phone'] == pytest.approx(NS / steps.mean(), abs=0.051)
    assert out['sample_rate']['phone'] == pytest.approx(NS / np.median(steps), rel=1e-3)
    # the mounting is that of the median force: for a phone on its side, tens of degrees
    f = np.median(acc[t < t[0] + 120 * NS], axis=0)
    mounting = out['mounting']['phone']
    assert mounting['source'] == 'auto'
    assert mounting['roll_deg'] == pytest.approx(math.degrees(math.atan2(f[1], f[2])),
                                                 abs=1e-6)
    warnings = ' | '.join(out['warnings'])
    blocks = out['valid_blocks']['phone']
    # every floor method beside N_MV: N_VD, ISO 2631-1 and Sperling, per axis
    methods = [out['n_vd']['phone']] + [out['iso2631']['phone'][k][a] for k in
                                        ('a_w_rms', 'vdv', 'mtvv') for a in 'xyz'] + \
        [out['sperling_wz']['phone'][a] for a in 'xyz']
    if blocks == 0:        # 8.3 s: rate window, settling and one 5-s block do not fit
        assert out['n_mv_en12299']['phone'] is None and 'phone: no_valid_block' in warnings
        assert methods == [None] * len(methods)
    else:                  # a value, with the word that it is not a 5-min EN 12299 N_MV
        assert 0.0 < out['n_mv_en12299']['phone'] < 5.0
        assert f'phone: short_record: {blocks} valid' in warnings
        # a phone on a train moves on every axis: every value positive and plausible
        # (below the 5 m/s^2 no ride reaches, Wz below Sperling's top of the scale, 5)
        assert all(0.0 < v < 5.0 for v in methods), methods
        assert all(out['iso2631']['phone']['crest_factor'][a] > 1.0 for a in 'xyz')
    assert 'n_va' not in out          # no seat configured: no key at all
    if sample == 'sample3':   # two stretches 4 310 s apart: one gap, both stretches used
        assert warnings.count('phone: gap at') == 1 and blocks >= 2


def test_tilt_correction_matters_on_a_tilted_phone(tmp_path, capsys):
    # sample4's phone lies tilted ~53 deg; taking its z axis as vertical would weight a mix
    # of carbody axes with W_b. With the auto mounting the three-axis value stays the same
    # whatever the mounting, and the vertical part changes.
    path, _, _ = phone_bag('sample4', tmp_path / 'tilted')
    auto = replay(path, capsys)
    assert main(['replay', str(path), '--topics', TOPIC, '--json', '--mounting',
                 '0,0,0']) == 0
    level = json.loads(capsys.readouterr().out)
    assert level['mounting']['phone']['source'] == 'given'
    assert abs(auto['mounting']['phone']['roll_deg']) > 30
    assert auto['n_mv_vertical_en12299']['phone'] != pytest.approx(
        level['n_mv_vertical_en12299']['phone'], rel=0.02)

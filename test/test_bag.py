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

"""Bags: batch CDR equals rosbags' own bytes; simulate writes what replay reads."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from ride_comfort_ros.bags.writer import typestore
from ride_comfort_ros.cli.main import main
from ride_comfort_ros.comfort.specific_force import G0 as GRAVITY
from ride_comfort_ros.interface.messages import imu_template, ImuEncoder, TrackEncoder
from ride_comfort_ros.model.imu import ImuSamples
from rosbags.rosbag2 import Reader
import yaml

NS = 10 ** 9
TOPICS = {'/carbody/centre/imu': 'sensor_msgs/msg/Imu',
          '/carbody/front/imu': 'sensor_msgs/msg/Imu',
          '/carbody/rear/imu': 'sensor_msgs/msg/Imu',
          '/track/irregularity': 'sensor_msgs/msg/JointState',
          '/comfort/n_mv': 'sensor_msgs/msg/JointState',
          '/comfort/cc': 'sensor_msgs/msg/JointState',
          '/comfort/methods': 'sensor_msgs/msg/JointState',
          '/comfort/predicted_n_mv': 'sensor_msgs/msg/JointState',
          '/comfort/centre/n_mv': 'sensor_msgs/msg/JointState',
          # each point's N_MV with its block's place and whether the vehicle ran (issue 28)
          '/comfort/centre/located': 'sensor_msgs/msg/JointState',
          '/comfort/front/located': 'sensor_msgs/msg/JointState',
          '/comfort/rear/located': 'sensor_msgs/msg/JointState',
          '/comfort/front/n_mv': 'sensor_msgs/msg/JointState',
          '/comfort/rear/n_mv': 'sensor_msgs/msg/JointState',
          '/comfort/centre/methods': 'sensor_msgs/msg/JointState',
          '/comfort/centre/cc': 'sensor_msgs/msg/JointState',
          '/comfort/front/methods': 'sensor_msgs/msg/JointState',
          '/comfort/front/cc': 'sensor_msgs/msg/JointState',
          '/comfort/rear/methods': 'sensor_msgs/msg/JointState',
          '/comfort/rear/cc': 'sensor_msgs/msg/JointState',
          '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
          '/vehicle/speed': 'geometry_msgs/msg/TwistStamped'}


def test_imu_rows_are_rosbags_bytes():
    rng = np.random.default_rng(0)
    stamps = np.array([0, 1, 1_700_000_000_999_999_999, 2 ** 40])
    samples = ImuSamples(rng.normal(size=(4, 3)), rng.normal(size=(4, 3)))
    rows = ImuEncoder('front').encode(stamps, samples)
    Vector3 = typestore().types['geometry_msgs/msg/Vector3']
    for i, stamp in enumerate(stamps):
        msg = imu_template('carbody_front')
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamp // NS), int(stamp % NS)
        msg.linear_acceleration = Vector3(*samples.linear_acceleration[i])
        msg.angular_velocity = Vector3(*samples.angular_velocity[i])
        assert rows[i].tobytes() == bytes(typestore().serialize_cdr(msg, 'sensor_msgs/msg/Imu'))


def test_track_rows_are_rosbags_bytes():
    eta, rate = np.arange(8.0).reshape(2, 4) * 1e-3, np.arange(8.0).reshape(2, 4)
    rows = TrackEncoder().encode(np.array([5, 6 * NS]), eta, rate)
    msg = typestore().deserialize_cdr(rows[1].tobytes(), 'sensor_msgs/msg/JointState')
    assert msg.name == ['axle_1', 'axle_2', 'axle_3', 'axle_4'] and msg.header.stamp.sec == 6
    np.testing.assert_array_equal(msg.position, eta[1])
    np.testing.assert_array_equal(msg.velocity, rate[1])
    assert len(msg.effort) == 0


@pytest.fixture(scope='module')
def simulated(tmp_path_factory):
    bag = tmp_path_factory.mktemp('sim') / 'run'
    assert main(['simulate', '--speed', '250', '--duration', '70', '--seed', '4',
                 '--out', str(bag)]) == 0
    return bag


def test_bag_layout_and_metadata(simulated):
    meta = yaml.safe_load((simulated / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'][0].endswith('.mcap')
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert {name: t['topic_metadata']['type'] for name, t in topics.items()} == TOPICS
    assert all(t['topic_metadata']['serialization_format'] == 'cdr' for t in topics.values())
    assert topics['/carbody/centre/imu']['message_count'] == 70 * 500
    assert topics['/track/irregularity']['message_count'] == 70 * 500
    qos = topics['/comfort/predicted_n_mv']['topic_metadata']['offered_qos_profiles']
    assert 'transient_local' in str(qos)
    # offered as the simulator node offers it: reliable (resent when dropped under load)
    offered = topics['/carbody/rear/imu']['topic_metadata']['offered_qos_profiles']
    assert [q['reliability'] for q in offered] == ['reliable']


def test_imu_messages_follow_rep145(simulated):
    with Reader(simulated) as reader:
        conns = [c for c in reader.connections if c.topic == '/carbody/centre/imu']
        msgs = [(t, typestore().deserialize_cdr(d, c.msgtype))
                for c, t, d in reader.messages(connections=conns)]
    stamps = np.array([m.header.stamp.sec * NS + m.header.stamp.nanosec for _, m in msgs])
    assert np.all(np.diff(stamps) == 2_000_000)                # sample-exact, 500 Hz
    assert all(t == s for (t, _), s in zip(msgs, stamps))      # bag time = header stamp
    z = np.array([m.linear_acceleration.z for _, m in msgs])
    assert abs(z.mean() - GRAVITY) < 0.01 and 0.05 < z.std() < 1.0   # specific force, z up
    m = msgs[0][1]
    assert m.header.frame_id == 'carbody_centre'
    assert m.orientation_covariance[0] == -1.0                  # orientation not provided
    assert np.all(m.linear_acceleration_covariance == 0.0)      # provided, covariance unknown


def test_comfort_topics(simulated):
    with Reader(simulated) as reader:
        conns = [c for c in reader.connections if c.topic in ('/comfort/n_mv',
                                                              '/comfort/centre/n_mv',
                                                              '/diagnostics')]
        msgs = [(c.topic, typestore().deserialize_cdr(d, c.msgtype))
                for c, _, d in reader.messages(connections=conns)]
    comfort = [m for t, m in msgs if t == '/comfort/n_mv']
    assert len(comfort) == 14        # 14 blocks in 70 s, the last closed at the end of data
    stamps = [m.header.stamp.sec for m in comfort]
    assert stamps == sorted(set(stamps))            # one message per block, in order
    last = comfort[-1]
    values = dict(zip(last.name, last.position))
    assert set(values) == {f'{p}/{f}' for p in ('centre', 'front', 'rear')
                           for f in ('n_mv_en12299', 'n_mv_gaussian', 'warming_up',
                                     'block_rms', 'n_mv_vertical_en12299')}
    assert values['centre/warming_up'] == 1.0 and 0.5 < values['centre/n_mv_en12299'] < 4
    # the per-point topic: the same values, stamped, with the valid blocks (issue 20, 5: a
    # Float64 could not tell a 14-block warming-up value from a whole 5-min N_MV)
    centre = [m for t, m in msgs if t == '/comfort/centre/n_mv']
    assert [m.header.stamp.sec for m in centre] == stamps
    own = dict(zip(centre[-1].name, centre[-1].position))
    assert list(centre[-1].name) == ['n_mv_en12299', 'n_mv_gaussian', 'warming_up',
                                     'block_rms', 'n_mv_vertical_en12299', 'valid_blocks']
    assert {k: own[k] for k in own if k != 'valid_blocks'} == \
        {k.split('/')[1]: v for k, v in values.items() if k.startswith('centre/')}
    diag = [m for t, m in msgs if t == '/diagnostics'][-1]
    # as many valid blocks as the diagnostics count (13 of the 14: the first is in the
    # settling time), still warming up (60 make a window)
    status = {v.key: v.value for v in diag.status[0].values}
    assert own['valid_blocks'] == int(status['valid_blocks']) == 13 and own['warming_up'] == 1
    assert [s.hardware_id for s in diag.status] == ['ride_comfort/centre',
                                                    'ride_comfort/front', 'ride_comfort/rear']
    assert all(s.level in (0, 1, 2) for s in diag.status)


def test_replay_reproduces_simulated_estimate(simulated, capsys):
    assert main(['replay', str(simulated), '--json']) == 0
    capsys.readouterr()
    assert main(['replay', str(next(simulated.glob('*.mcap'))), '--json']) == 0
    single = json.loads(capsys.readouterr().out)
    assert single['messages'] == dict.fromkeys(list(TOPICS)[:3], 35000)
    # 70 s is short of a 5-min evaluation period, and says so for every point; nothing else
    assert single['warnings'] == [
        f'{p}: short_record: 13 valid 5-s blocks of the 60 an evaluation period needs; the '
        'values are not an EN 12299 N_MV (5-min evaluation period)'
        for p in ('centre', 'front', 'rear')]
    assert single['truncated'] is False and single['formats'] == ['mcap']
    assert single['sample_rate'] == {'centre': 500.0, 'front': 500.0, 'rear': 500.0}
    assert {m['source'] for m in single['mounting'].values()} == {'auto'}
    # the simulated IMU sits level: the median force is gravity to within 0.01 deg
    assert all(abs(m['roll_deg']) < 0.01 and abs(m['pitch_deg']) < 0.01
               for m in single['mounting'].values())
    assert all(math.isfinite(v) for v in single['n_mv_en12299'].values())
    # the three-axis value holds the vertical one and a small longitudinal part (pitch)
    for p in ('centre', 'front', 'rear'):
        assert single['n_mv_vertical_en12299'][p] <= single['n_mv_en12299'][p] \
            < 1.01 * single['n_mv_vertical_en12299'][p]
        assert single['a_p95'][p]['y'] < 1e-9 < single['a_p95'][p]['x']
    with Reader(simulated) as reader:
        conns = [c for c in reader.connections if c.topic == '/comfort/n_mv']
        last = [typestore().deserialize_cdr(d, c.msgtype)
                for c, _, d in reader.messages(connections=conns)][-1]
    recorded = dict(zip(last.name, last.position))
    # same estimator on the same samples; the bag's last block is the replay's last block
    assert single['n_mv_gaussian']['front'] == pytest.approx(
        recorded['front/n_mv_gaussian'], rel=1e-12)


def test_replay_out_dir(simulated, tmp_path, capsys):
    tmp_path = tmp_path / 'out'
    assert main(['replay', str(simulated), '--out', str(tmp_path)]) == 0
    lines = (tmp_path / 'comfort_series.csv').read_text().splitlines()
    assert lines[0].startswith('stamp_s,point,') and len(lines) == 1 + 3 * 14
    # each block's Cc, why it did not count (a standstill), and where and how fast it was
    assert lines[0].endswith(',cc_x,cc_y,cc_z,excluded,lat,lon,distance_m,speed_kmh')
    cc = (tmp_path / 'comfort_cc.csv').read_text().splitlines()
    assert cc[0] == 'stamp_s,point,cc_x,cc_y,cc_z,excluded,lat,lon,distance_m,speed_kmh' and \
        len(cc) == 1 + 3 * 70
    assert (tmp_path / 'comfort_series.png').stat().st_size > 20_000
    with Reader(tmp_path / 'comfort_bag') as reader:
        assert {c.topic for c in reader.connections} >= {'/comfort/n_mv', '/diagnostics'}
        conns = [c for c in reader.connections if c.topic == '/comfort/n_mv']
        messages = [typestore().deserialize_cdr(d, c.msgtype)
                    for c, _, d in reader.messages(connections=conns)]
    # replay reads each topic in its own batches; still one message per block, in order,
    # and each carries that block's values for every point
    stamps = [m.header.stamp.sec for m in messages]
    assert stamps == sorted(set(stamps)) and len(stamps) == 14
    series = {(row.split(',')[0], row.split(',')[1]): row.split(',')[3] for row in lines[1:]}
    last = dict(zip(messages[-1].name, messages[-1].position))
    key = f'{messages[-1].header.stamp.sec:.3f}'
    assert float(series[(key, 'rear')]) == pytest.approx(last['rear/n_mv_en12299'], abs=1e-4)


def test_truncated_bag_gives_warned_partial_result(simulated, tmp_path, capsys):
    source = next(simulated.glob('*.mcap'))
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(source.read_bytes()[:source.stat().st_size // 2])
    assert main(['replay', str(cut), '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['truncated'] is True
    assert any('truncated' in w and 'cut.mcap' in w for w in out['warnings'])
    assert 10000 < out['messages']['/carbody/centre/imu'] < 35000


@pytest.mark.parametrize('argv,message', [
    (['replay', '/nonexistent/bag'], 'no such file or directory'),
    (['replay', '{bag}', '--topics', '/a/imu'], 'none of the IMU topics /a/imu'),
    (['replay', '{bag}', '--topics', '/track/irregularity'], 'not sensor_msgs/msg/Imu'),
    (['simulate', '--speed', '250', '--duration', '1', '--out', '{bag}'], 'exists already'),
    (['simulate', '--speed', '250', '--duration', '-1', '--out', '{tmp}/x'], 'positive'),
    (['simulate', '--speed', '250', '--duration', '0.001', '--out', '{tmp}/y'],
     'shorter than one sample period'),
    (['simulate', '--speed', '250', '--duration', '1', '--out', ''], '--out: empty path'),
    (['replay', '{bag}', '--out', ''], '--out: empty path'),
    (['replay', '{bag}', '--topics', ''], "--topics: parameter 'imu_topics' = []: must be a "
     'non-empty list'),
    (['replay', '{bag}', '--points', ''], "--points: parameter 'point_names' = []: must be a "
     'non-empty list'),
    (['simulate', '--speed', '250', '--duration', '1', '--out', '{tmp}/no/y'],
     'directory {tmp}/no does not exist'),
    (['replay', '{bag}', '--out', '{tmp}'], 'exists already; not overwriting (--force'),
    (['simulate', '--speed', '250'], 'required: --duration, --out (see ride-comfort '
     'simulate --help)'),
    (['simulate', '--speed', '250', '--duration', '1', '--sample-rate', '50', '--out',
      '{tmp}/y'], 'too low for the vehicle model'),
    # the estimator's rule differs (ISO 8041 tolerance of its digital weightings: > 60 Hz)
    # and is told as one line naming the option, before the bag is read
    (['replay', '{bag}', '--sample-rate', '50'], '--sample-rate: sample rate 50 Hz: cannot '
     'represent the comfort band up to 30 Hz'),
    (['simulate', '--speed', '501', '--duration', '1', '--out', '{tmp}/y'],
     "'speed_kmh' = 501: outside 0 to 500 km/h"),
    (['simulate', '--speed', '250', '--duration', '1', '--set', 'carbody_mass=1e300',
      '--out', '{tmp}/y'], "'carbody_mass' = 1e+300: outside"),
])
def test_bad_input_exits_2_without_traceback(cli, simulated, tmp_path, argv, message):
    argv = [a.format(bag=simulated, tmp=tmp_path) for a in argv]
    code, _, err = cli(argv)
    assert code == 2, err
    assert message.format(tmp=tmp_path) in err and 'Traceback' not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / 'y').exists()


def test_a_bad_input_in_a_shell_is_one_line(tmp_path):
    """The cases above run in-process; one runs as a user's shell does (the console entry)."""
    done = subprocess.run([sys.executable, '-m', 'ride_comfort_ros.cli', 'replay',
                           str(tmp_path / 'nothing')], capture_output=True, text=True)
    assert done.returncode == 2 and done.stdout == ''
    (line,) = done.stderr.splitlines()
    assert line.startswith('ride-comfort: error: ') and 'nothing' in line


def test_json_has_null_not_nan_when_no_block_is_valid(tmp_path, capsys):
    # 6 s: the first block is excluded (filter settling), the second is incomplete
    bag = tmp_path / 'short'
    assert main(['simulate', '--speed', '250', '--duration', '6', '--out', str(bag)]) == 0
    capsys.readouterr()
    assert main(['replay', str(bag), '--json']) == 3       # no point has a value (issue 18)

    def refuse(constant):
        raise AssertionError(f'{constant} is not JSON')
    printed = capsys.readouterr()
    out = json.loads(printed.out, parse_constant=refuse)
    assert printed.err.startswith('ride-comfort: no value: centre: every block was excluded')
    assert out['n_mv_en12299'] == {'centre': None, 'front': None, 'rear': None}
    assert out['valid_blocks'] == {'centre': 0, 'front': 0, 'rear': 0}
    # every null is explained, point by point
    assert [w.split(':')[:2] for w in out['warnings']] == [
        [p, ' no_valid_block'] for p in ('centre', 'front', 'rear')]


def test_a_stamp_beyond_int32_seconds_is_refused_not_wrapped():
    from ride_comfort_ros.errors import StampError
    encoder = ImuEncoder('front')
    samples = ImuSamples(np.zeros((2, 3)), np.zeros((2, 3)))
    last = (2 ** 31) * NS - 1                        # 2038-01-19 03:14:07.999999999 UTC
    rows = encoder.encode(np.array([0, last]), samples)
    msg = typestore().deserialize_cdr(rows[1].tobytes(), 'sensor_msgs/msg/Imu')
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (2 ** 31 - 1, NS - 1)
    with pytest.raises(StampError, match='outside the int32 seconds'):
        encoder.encode(np.array([0, last + 1]), samples)
    with pytest.raises(StampError):
        TrackEncoder().encode(np.array([-(2 ** 31) * NS - 1]), np.zeros((1, 4)),
                              np.zeros((1, 4)))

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
Every bag a user has, each replayed with nothing but its path.

One record written by independent writers in every storage and compression (rosbags'
rosbag2 and rosbag1 writers, the mcap library's writer), split bags and damaged files.
"""

import json
import math
import shutil

from mcap.reader import make_reader
import numpy as np
import pytest
from ride_comfort_ros.cli.main import main
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import Writer as Writer2
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import get_typestore, Stores

NS = 10 ** 9
G = 9.80665
FS = 400.0
SECONDS = 40
TOPICS = ('/train/front/imu', '/train/rear/imu')
STORE2 = get_typestore(Stores.ROS2_JAZZY)
STORE1 = get_typestore(Stores.ROS1_NOETIC)


def imu_messages(store, seed, start_s=1_700_000_000):
    """Make a phone-like record: 0.6-1.4 jittered stamps, tilted, noisy three-axis force."""
    rng = np.random.default_rng(seed)
    n = int(FS * SECONDS)
    t = start_s * NS + np.cumsum((0.6 + 0.8 * rng.random(n)) * NS / FS).astype(np.int64)
    f = np.array([0.3, -0.5, G]) + rng.normal(size=(n, 3)) * np.array([0.1, 0.2, 0.3])
    T = store.types
    out = []
    for stamp, (x, y, z) in zip(t.tolist(), f.tolist()):
        header = T['std_msgs/msg/Header'](
            stamp=T['builtin_interfaces/msg/Time'](sec=stamp // NS, nanosec=stamp % NS),
            frame_id='phone', **({'seq': 0} if store is STORE1 else {}))
        vec = T['geometry_msgs/msg/Vector3']
        out.append((stamp, T['sensor_msgs/msg/Imu'](
            header=header, orientation=T['geometry_msgs/msg/Quaternion'](x=0, y=0, z=0, w=1),
            orientation_covariance=np.array([-1.0] + [0.0] * 8),
            angular_velocity=vec(x=0.0, y=0.0, z=0.0), angular_velocity_covariance=np.zeros(9),
            linear_acceleration=vec(x=x, y=y, z=z), linear_acceleration_covariance=np.zeros(9))))
    return out


@pytest.fixture(scope='module')
def records():
    return {name: {topic: imu_messages(store, seed) for seed, topic in enumerate(TOPICS)}
            for name, store in (('ros2', STORE2), ('ros1', STORE1))}


def write_rosbag2(path, records, storage=StoragePlugin.MCAP, mode=None):
    writer = Writer2(path, version=9, storage_plugin=storage)
    if mode is not None:
        writer.set_compression(mode, CompressionFormat.ZSTD)
    with writer:
        for topic in TOPICS:
            conn = writer.add_connection(topic, 'sensor_msgs/msg/Imu', typestore=STORE2)
            for stamp, msg in records['ros2'][topic]:
                writer.write(conn, stamp, STORE2.serialize_cdr(msg, 'sensor_msgs/msg/Imu'))
    return path


def write_mcap(path, records, compression, topics=TOPICS, window=None):
    """Write a rosbag2-style MCAP file with the mcap library (chunk compression lz4/zstd)."""
    from mcap.writer import CompressionType, Writer
    msgdef, _ = STORE2.generate_msgdef('sensor_msgs/msg/Imu', ros_version=2)
    with open(path, 'wb') as handle:
        writer = Writer(handle, compression=getattr(CompressionType, compression),
                        chunk_size=64 * 1024)
        writer.start(profile='ros2', library='test')
        schema = writer.register_schema('sensor_msgs/msg/Imu', 'ros2msg', msgdef.encode())
        for topic in topics:
            channel = writer.register_channel(topic, 'cdr', schema)
            for stamp, msg in records['ros2'][topic]:
                if window is None or window[0] <= stamp < window[1]:
                    data = bytes(STORE2.serialize_cdr(msg, 'sensor_msgs/msg/Imu'))
                    writer.add_message(channel, stamp, data, stamp)
        writer.finish()
    return path


def write_ros1(path, records):
    with Writer1(path) as writer:
        for topic in TOPICS:
            conn = writer.add_connection(topic, 'sensor_msgs/msg/Imu', typestore=STORE1)
            for stamp, msg in records['ros1'][topic]:
                writer.write(conn, stamp, STORE1.serialize_ros1(msg, 'sensor_msgs/msg/Imu'))
    return path


def replay(path, capsys, *extra):
    assert main(['replay', str(path), '--json', '--topics', ','.join(TOPICS), *extra]) == 0
    return json.loads(capsys.readouterr().out)


VALUES = ('n_mv_en12299', 'n_mv_vertical_en12299', 'n_mv_gaussian', 'a_p95', 'sample_rate',
          'mounting', 'valid_blocks', 'messages')


@pytest.fixture(scope='module')
def reference(records, tmp_path_factory):
    path = write_rosbag2(tmp_path_factory.mktemp('ref') / 'plain', records)
    return path


def test_plain_mcap_replays_without_rate_or_points(reference, capsys):
    out = replay(reference, capsys)
    assert out['formats'] == ['mcap'] and out['truncated'] is False
    # points named from the topics, rate measured (the 0.6-1.4 jitter averages to 400 Hz
    # within 0.3 %), the tilt of the constant force (0.3, -0.5, g) found
    assert set(out['n_mv_en12299']) == {'front', 'rear'}
    assert all(r == pytest.approx(FS, rel=0.003) for r in out['sample_rate'].values())
    roll, pitch = math.degrees(math.atan2(-0.5, G)), math.degrees(math.atan2(-0.3, math.hypot(
        0.5, G)))
    for m in out['mounting'].values():
        assert m['source'] == 'auto' and m['yaw_deg'] == 0.0
        assert m['roll_deg'] == pytest.approx(roll, abs=0.1)       # median of noisy force
        assert m['pitch_deg'] == pytest.approx(pitch, abs=0.1)
    assert out['messages'] == {t: int(FS * SECONDS) for t in TOPICS}
    assert all(v > 0 for v in out['n_mv_en12299'].values())
    # 40 s: short of a 5-min period; said for each point
    assert sum('short_record' in w for w in out['warnings']) == 2


@pytest.mark.parametrize('kind', ['sqlite3', 'sqlite3-message', 'mcap-message', 'mcap-file',
                                  'sqlite3-file', 'mcap-lz4', 'mcap-zstd', 'ros1'])
def test_every_storage_and_compression_gives_identical_results(kind, records, reference,
                                                               tmp_path, capsys):
    # the same messages in another storage or compression are the same samples: results
    # equal to the last bit
    if kind.startswith('mcap-lz4') or kind == 'mcap-zstd':
        path = write_mcap(tmp_path / 'phone.mcap', records, kind.split('-')[1].upper())
    elif kind == 'ros1':
        path = write_ros1(tmp_path / 'phone.bag', records)
    else:
        storage, _, mode = kind.partition('-')
        path = write_rosbag2(tmp_path / 'bag', records,
                             StoragePlugin[storage.upper()],
                             CompressionMode[mode.upper()] if mode else None)
    expected = replay(reference, capsys)
    got = replay(path, capsys)
    assert {k: got[k] for k in VALUES} == {k: expected[k] for k in VALUES}
    assert got['truncated'] is False


def test_single_db3_and_zstd_files_replay(records, tmp_path, capsys):
    bag = write_rosbag2(tmp_path / 'bag', records, StoragePlugin.SQLITE3)
    expected = replay(bag, capsys)
    single = next(bag.glob('*.db3'))
    got = replay(single, capsys)
    assert {k: got[k] for k in VALUES} == {k: expected[k] for k in VALUES}
    zipped = write_rosbag2(tmp_path / 'zipped', records, StoragePlugin.MCAP, CompressionMode.FILE)
    got = replay(next(zipped.glob('*.zstd')), capsys)
    assert {k: got[k] for k in VALUES} == {k: expected[k] for k in VALUES}


def split(records, directory, names):
    """Cut the record into len(names) consecutive files, named as given (no metadata)."""
    directory.mkdir()
    stamps = [s for t in TOPICS for s, _ in records['ros2'][t]]
    first, last = min(stamps), max(stamps) + 1          # ints: float ns would round 256 ns
    edges = [first + (last - first) * k // len(names) for k in range(len(names) + 1)]
    for name, lo, hi in zip(names, edges[:-1], edges[1:]):
        write_mcap(directory / name, records, 'ZSTD', window=(lo, hi))
    return directory


def test_split_bag_without_metadata_is_read_in_recording_order(records, reference, tmp_path,
                                                               capsys):
    # run_10 follows run_2 (name order would put it first); zz_first.mcap holds the start
    expected = replay(reference, capsys)
    bag = split(records, tmp_path / 'split', ['zz_first.mcap', 'run_2.mcap', 'run_10.mcap'])
    got = replay(bag, capsys)
    assert {k: got[k] for k in VALUES} == {k: expected[k] for k in VALUES}
    assert not any('out_of_order' in w for w in got['warnings'])
    assert any('zz_first.mcap, run_2.mcap, run_10.mcap in the order of their first message'
               in w for w in got['warnings'])


def test_damaged_file_in_the_middle_is_skipped_and_later_files_read(records, tmp_path, capsys):
    bag = split(records, tmp_path / 'split', ['a.mcap', 'b.mcap', 'c.mcap'])
    whole = replay(bag, capsys)
    middle = bag / 'b.mcap'
    data = bytearray(middle.read_bytes())
    data[len(data) // 3:len(data) // 3 + 64] = b'\xff' * 64       # corrupt a chunk
    middle.write_bytes(bytes(data))
    got = replay(bag, capsys)
    assert got['truncated'] is True
    assert any('b.mcap: truncated or corrupt' in w and 'later files are still read' in w
               for w in got['warnings'])
    # the messages of c.mcap are all there: more than two thirds of the record is kept
    n = int(FS * SECONDS)
    assert all(2 * n / 3 < got['messages'][t] < whole['messages'][t] for t in TOPICS)
    assert all(v > 0 for v in got['n_mv_en12299'].values())


def test_bag_with_metadata_missing_a_file_is_refused(records, tmp_path):
    bag = write_rosbag2(tmp_path / 'bag', records)
    shutil.move(str(next(bag.glob('*.mcap'))), str(tmp_path / 'elsewhere.mcap'))
    assert main(['replay', str(bag)]) == 2


@pytest.mark.parametrize('encoding', ['cdr', 'ros1'])
def test_batch_decoders_equal_rosbags(encoding):
    # the hand-written batch layouts (CDR and ROS 1) against rosbags' own deserialisers,
    # message by message, for frame ids of several lengths (each its own layout)
    from ride_comfort_ros.interface.messages import ImuDecoder
    store = STORE1 if encoding == 'ros1' else STORE2
    rng = np.random.default_rng(7)
    raw, expected = [], []
    messages = imu_messages(store, 0, start_s=0)[:60]
    for k, (_, msg) in enumerate(messages):
        stamp = int(rng.integers(0, 2 ** 31 - 1)) * NS + int(rng.integers(0, NS))
        msg.header.stamp.sec, msg.header.stamp.nanosec = stamp // NS, stamp % NS
        msg.header.frame_id = 'f' * (k % 4)
        msg.orientation_covariance[:] = rng.normal(size=9)
        raw.append(bytes(store.serialize_ros1(msg, 'sensor_msgs/msg/Imu') if encoding == 'ros1'
                         else store.serialize_cdr(msg, 'sensor_msgs/msg/Imu')))
        back = store.deserialize_ros1(raw[-1], 'sensor_msgs/msg/Imu') if encoding == 'ros1' \
            else store.deserialize_cdr(raw[-1], 'sensor_msgs/msg/Imu')
        a = back.linear_acceleration
        expected.append((back.header.stamp.sec * NS + back.header.stamp.nanosec, a.x, a.y, a.z))
    stamps, values, problems = ImuDecoder('/t').decode(raw, encoding)
    assert problems == []
    np.testing.assert_array_equal(stamps, [e[0] for e in expected])
    np.testing.assert_array_equal(values, [e[1:] for e in expected])


def low_rate_bag(path, fs):
    """Write a rosbag2 MCAP bag of one level IMU at ``fs`` Hz, 30 s."""
    records = {'ros2': {TOPICS[0]: []}}
    for k, (_, msg) in enumerate(imu_messages(STORE2, 9)[:int(30 * fs)]):
        stamp = 1_700_000_000 * NS + round(k * NS / fs)
        msg.header.stamp.sec, msg.header.stamp.nanosec = stamp // NS, stamp % NS
        records['ros2'][TOPICS[0]].append((stamp, msg))
    writer = Writer2(path, version=9, storage_plugin=StoragePlugin.MCAP)
    with writer:
        conn = writer.add_connection(TOPICS[0], 'sensor_msgs/msg/Imu', typestore=STORE2)
        for stamp, msg in records['ros2'][TOPICS[0]]:
            writer.write(conn, stamp, STORE2.serialize_cdr(msg, 'sensor_msgs/msg/Imu'))
    return path


@pytest.mark.parametrize('argv,message', [
    ([], 'sample rate 50 Hz: cannot represent the comfort band up to 30 Hz'),
    (['--sample-rate', '50'], 'sample rate 50 Hz: cannot represent'),
    (['--sample-rate', 'fast'], "parameter 'sample_rate' = 'fast': must be a number"),
    (['--mounting', '1,2'], "mounting '1,2': expected 'auto'"),
    (['--mounting', 'auto;auto'], "'mounting' has 2 entries for 1 points"),
])
def test_refused_rate_and_bad_mounting_are_one_line_errors(cli, argv, message, tmp_path):
    bag = low_rate_bag(tmp_path / 'slow', 50.0)
    code, _, err = cli(['replay', bag, '--topics', TOPICS[0], *argv])
    assert code == 2, err
    assert message in err and 'Traceback' not in err
    assert len(err.strip().splitlines()) == 1


def test_rate_near_the_limit_is_replayed_with_a_warning(tmp_path, capsys):
    bag = low_rate_bag(tmp_path / 'phone', 62.0)
    out = replay(bag, capsys, '--mounting', '0,0,0')
    assert out['sample_rate'] == {'front': 62.0}
    assert any('deviates up to 4.1 %' in w and 'within ISO 8041' in w for w in out['warnings'])


@pytest.mark.parametrize('argv,message', [
    (['--topics', f'{TOPICS[0]},{TOPICS[0]}'], f"'imu_topics' lists '{TOPICS[0]}' twice"),
    (['--topics', ','.join(TOPICS), '--points', 'a,a'], "'point_names' lists 'a' twice"),
])
def test_duplicate_topics_or_points_are_refused(argv, message, reference, capsys):
    # two entries for one sensor (or one name for two) would interleave their samples
    assert main(['replay', str(reference), *argv]) == 2
    assert message in capsys.readouterr().err


def test_damaged_ros1_file_keeps_what_came_before_the_damage(records, tmp_path, capsys):
    # rosbags reads a damaged ROS 1 bag up to the damage; every message it delivered before
    # the error is evaluated (a batch still being filled once was dropped)
    path = write_ros1(tmp_path / 'phone.bag', records)
    data = bytearray(path.read_bytes())
    data[2 * len(data) // 3:2 * len(data) // 3 + 200] = b'\x00' * 200
    path.write_bytes(bytes(data))
    from rosbags.rosbag1 import Reader as Reader1
    delivered = 0
    try:
        with Reader1(path) as reader:
            for _ in reader.messages():
                delivered += 1
    except Exception:   # noqa: BLE001 - the damage; what came before is the reference
        pass
    out = replay(path, capsys)
    assert out['truncated'] is True
    assert sum(out['messages'].values()) == delivered > 0


def test_message_compressed_file_without_metadata(records, tmp_path, capsys):
    # a .db3 of a message-compressed bag, on its own: the zstd frames are recognised
    bag = write_rosbag2(tmp_path / 'bag', records, StoragePlugin.SQLITE3, CompressionMode.MESSAGE)
    got = replay(next(bag.glob('*.db3')), capsys)
    expected = replay(bag, capsys)
    assert {k: got[k] for k in VALUES} == {k: expected[k] for k in VALUES}
    assert got['formats'] == ['sqlite3+message-zstd']


def test_a_flipped_bit_inside_a_chunk_fails_its_crc(tmp_path, capsys):
    """Damage that leaves every record parsable (one payload bit) is found by the CRC."""
    bag = tmp_path / 'sim'
    assert main(['simulate', '--speed', '250', '--duration', '20', '--compression', 'none',
                 '--out', str(bag)]) == 0
    imu = [f'/carbody/{p}/imu' for p in ('centre', 'front', 'rear')]

    def evaluate():
        capsys.readouterr()
        assert main(['replay', str(bag), '--json']) == 0
        return json.loads(capsys.readouterr().out)
    whole = evaluate()
    (mcap_file,) = bag.glob('*.mcap')
    data = bytearray(mcap_file.read_bytes())
    with mcap_file.open('rb') as f:
        messages = [m for _, _, m in make_reader(f).iter_messages(topics=imu[:1])]
    target = messages[len(messages) // 2].data      # a message of a middle chunk
    at = data.find(target) + len(target) - 80       # its z specific force (before 9 x f8)
    data[at] ^= 0x01
    mcap_file.write_bytes(bytes(data))
    got = evaluate()
    assert got['truncated'] is True
    (warning,) = [w for w in got['warnings'] if 'fails its CRC' in w]
    assert warning.startswith(f'bag file {mcap_file.name}: truncated or corrupt after log '
                              'time ')
    # the chunks before the damaged one are kept, the rest of this one-file bag is not
    assert all(0 < got['messages'][t] < whole['messages'][t] for t in imu)

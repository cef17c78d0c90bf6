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
The MCAP writer against the mcap library, byte for byte; and what a failed write keeps.

Every file written here is read back with three independent readers (mcap's indexed and
streaming readers, rosbags) and their counts and stamps compared with what was written.
"""

import collections
import io
import zlib

from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
import numpy as np
import pytest
from ride_comfort_ros import interrupts
from ride_comfort_ros.bags.mcap_writer import McapWriter
from ride_comfort_ros.bags.writer import BagWriter
from ride_comfort_ros.errors import BagError, OutputError
from ride_comfort_ros.interface.messages import float64_message
from ride_comfort_ros.interface.topics import FLOAT64_TYPE
from rosbags.rosbag2 import Reader
import yaml

LIBRARY = 'test-writer'
TOPICS = ('/a', '/b', '/c')


def _messages(seed: int = 0, n: int = 600):
    """(channel, log time, payload) with payload sizes 1-300 B, times not all increasing."""
    rng = np.random.default_rng(seed)
    times = 1_000_000_000 + np.cumsum(rng.integers(0, 2_000_000, n))
    times[n // 2] -= 5_000_000          # one step back: chunk start/end must be min/max
    return [(int(rng.integers(1, 4)), int(t), rng.bytes(int(rng.integers(1, 300))))
            for t in times]


def _library_bytes(messages, compression: str, chunk_size: int) -> bytes:
    out = io.BytesIO()
    kind = {'none': CompressionType.NONE, 'zstd': CompressionType.ZSTD,
            'lz4': CompressionType.LZ4}[compression]
    w = Writer(out, chunk_size=chunk_size, compression=kind)
    w.start('ros2', LIBRARY)
    schema = w.register_schema('pkg/msg/T', 'ros2msg', b'float64 x')
    for topic in TOPICS:
        w.register_channel(topic, 'cdr', schema, {'offered_qos_profiles': ''})
    for channel, t, data in messages:
        w.add_message(channel, t, data, t)
    w.flush()         # ours closes the chunk before a metadata record; so must the library
    w.add_metadata('rosbag2', {'ROS_DISTRO': 'jazzy'})
    w.finish()
    return out.getvalue()


def _our_bytes(messages, compression: str, chunk_size: int) -> bytes:
    out = io.BytesIO()
    w = McapWriter(out, 'ros2', LIBRARY, compression, chunk_size, flush_interval=1e9)
    schema = w.add_schema('pkg/msg/T', 'ros2msg', b'float64 x')
    for topic in TOPICS:
        w.add_channel(topic, 'cdr', schema, {'offered_qos_profiles': ''})
    for channel, t, data in messages:
        w.add_message(channel, t, data)
    w.add_metadata('rosbag2', {'ROS_DISTRO': 'jazzy'})
    assert w.close() == 'complete'
    return out.getvalue()


@pytest.mark.parametrize('compression', ['none', 'zstd', 'lz4'])
def test_file_is_the_mcap_librarys_byte_for_byte(compression):
    # 4 kB chunks: about 30 chunks, each closed at the message that crosses the size
    messages = _messages()
    ours = _our_bytes(messages, compression, 4096)
    assert ours == _library_bytes(messages, compression, 4096)
    assert ours != _our_bytes(messages[:-1], compression, 4096)   # the comparison can fail


def _read_all(data: bytes, indexed_reader: bool = True):
    """Messages per topic from the streaming reader, checked against the indexed reader."""
    streamed = collections.defaultdict(list)
    channels, crcs = {}, []

    def records(**kw):
        try:
            yield from StreamReader(io.BytesIO(data), **kw).records
        except EndOfFile:       # no footer (a cut file): the records end at a record edge
            assert not indexed_reader
    for record in records(emit_chunks=True):
        if isinstance(record, Chunk):
            crcs.append(record.uncompressed_crc)
    for record in records():
        if isinstance(record, Channel):
            channels[record.id] = record.topic
        elif isinstance(record, Message):
            streamed[channels[record.channel_id]].append((record.log_time, record.data))
    summary = None
    if indexed_reader:
        indexed = collections.defaultdict(list)
        reader = make_reader(io.BytesIO(data))
        for _, channel, message in reader.iter_messages(log_time_order=False):
            indexed[channel.topic].append((message.log_time, message.data))
        assert dict(streamed) == dict(indexed)
        summary = reader.get_summary()
    return dict(streamed), summary, crcs


def test_rows_in_batches_are_the_same_messages_with_crcs():
    rng = np.random.default_rng(1)
    rows = rng.integers(0, 256, (5000, 77), dtype=np.uint8)
    times = 10 ** 12 + 2_000_000 * np.arange(5000, dtype=np.int64)
    out = io.BytesIO()
    w = McapWriter(out, 'ros2', LIBRARY, 'zstd', chunk_size=50_000, flush_interval=1e9)
    s = w.add_schema('pkg/msg/T', 'ros2msg', b'')
    a, b = (w.add_channel(t, 'cdr', s, {}) for t in TOPICS[:2])
    for start in range(0, 5000, 1234):          # batches cross chunk boundaries
        w.add_rows(a, times[start:start + 1234], rows[start:start + 1234])
        w.add_rows(b, times[start:start + 1234][::-1], rows[start:start + 1234][::-1])
    w.close()
    messages, summary, crcs = _read_all(out.getvalue())
    assert [t for t, _ in messages['/a']] == times.tolist()
    assert [d for _, d in messages['/a']] == [r.tobytes() for r in rows]
    assert sorted(messages['/b']) == sorted(messages['/a'])
    assert summary.statistics.message_count == 10000
    # a chunk closes at the row that crosses 50 000 B: at most one 108-B record over
    assert all(i.uncompressed_size <= 50_000 + 108 for i in summary.chunk_indexes)
    assert len(crcs) == len(summary.chunk_indexes) > 20 and all(crcs)


@pytest.mark.parametrize('batch', [1, 7, 383, 5000])
def test_batch_size_never_changes_a_byte(batch):
    # a batch is packed in pieces that close each chunk where one-at-a-time writes would
    rows = np.random.default_rng(2).integers(0, 256, (5000, 77), dtype=np.uint8)
    times = 10 ** 12 + 2_000_000 * np.arange(5000, dtype=np.int64)

    def write(step):
        out = io.BytesIO()
        w = McapWriter(out, 'ros2', LIBRARY, 'none', chunk_size=30_000, flush_interval=1e9)
        c = w.add_channel('/a', 'cdr', w.add_schema('T', 'ros2msg', b''), {})
        for start in range(0, 5000, step):
            w.add_rows(c, times[start:start + step], rows[start:start + step])
        w.close()
        return out.getvalue()
    assert write(batch) == _our_bytes_one_channel(rows, times)


def _our_bytes_one_channel(rows, times):
    out = io.BytesIO()
    w = McapWriter(out, 'ros2', LIBRARY, 'none', chunk_size=30_000, flush_interval=1e9)
    c = w.add_channel('/a', 'cdr', w.add_schema('T', 'ros2msg', b''), {})
    for t, row in zip(times.tolist(), rows):
        w.add_message(c, t, row.tobytes())
    w.close()
    return out.getvalue()


def test_chunk_crc_is_that_of_its_records():
    out = io.BytesIO()
    w = McapWriter(out, 'ros2', LIBRARY, 'none', flush_interval=1e9)
    c = w.add_channel('/a', 'cdr', w.add_schema('T', 'ros2msg', b''), {})
    w.add_message(c, 5, b'payload')
    w.close()
    chunk = next(r for r in StreamReader(io.BytesIO(out.getvalue()), emit_chunks=True).records
                 if isinstance(r, Chunk))
    assert chunk.uncompressed_crc == zlib.crc32(chunk.data) != 0


def test_a_chunk_reaches_the_file_within_the_flush_interval(monkeypatch):
    clock = [100.0]
    monkeypatch.setattr('ride_comfort_ros.bags.mcap_writer.time.monotonic', lambda: clock[0])
    out = io.BytesIO()
    w = McapWriter(out, 'ros2', LIBRARY, 'none', flush_interval=1.0)
    c = w.add_channel('/a', 'cdr', w.add_schema('T', 'ros2msg', b''), {})
    w.add_message(c, 1, b'x' * 10)
    size = len(out.getvalue())
    clock[0] += 0.99
    w.add_message(c, 2, b'x' * 10)
    assert len(out.getvalue()) == size              # 1 kB chunk not full, 0.99 s: held
    clock[0] += 0.02
    w.add_message(c, 3, b'x' * 10)                  # 1.01 s since the last write: out
    assert len(out.getvalue()) > size + 3 * 41
    assert w.message_count == 3


def test_a_paused_stream_reaches_the_file_without_another_write(monkeypatch, tmp_path):
    """The recorder asks between writes: what waits in a chunk is on disk within 1 s."""
    clock = [100.0]
    monkeypatch.setattr('ride_comfort_ros.bags.mcap_writer.time.monotonic', lambda: clock[0])
    writer = BagWriter(tmp_path / 'bag', compression='none')
    writer.add_topic('/a', FLOAT64_TYPE)
    for k in range(5):
        writer.write('/a', 10 ** 12 + k, float64_message(float(k)))
    (mcap_file,) = (tmp_path / 'bag.partial').glob('*.mcap')
    on_disk = mcap_file.stat().st_size
    clock[0] += 0.5
    writer.flush_if_due()
    assert mcap_file.stat().st_size == on_disk          # 0.5 s: still held
    clock[0] += 0.51
    writer.flush_if_due()                               # 1.01 s: out, with no new message
    messages = []
    try:
        for record in StreamReader(mcap_file.open('rb')).records:
            messages += [record.log_time] if isinstance(record, Message) else []
    except EndOfFile:          # an open bag has no footer yet
        pass
    assert messages == [10 ** 12 + k for k in range(5)]
    writer.close()


class _FullDisk(io.BytesIO):
    """
    A file that refuses a write taking it past ``limit`` bytes (ENOSPC).

    What fits is written first; ``stays_full``: every later write fails too.
    """

    def __init__(self, limit: int, stays_full: bool = False):
        super().__init__()
        self.limit, self.stays_full, self.full = limit, stays_full, False

    def write(self, data) -> int:
        if self.tell() + len(data) > self.limit or (self.full and self.stays_full):
            self.full = True
            super().write(bytes(data)[:max(0, self.limit - self.tell())])
            raise OSError(28, 'No space left on device')
        return super().write(data)


@pytest.mark.parametrize('limit,stays_full,endings', [
    (10 ** 7, False, ('complete',)),        # room for all: the reference
    (100_000, False, ('complete', 'no summary')),   # a failed chunk frees its room
    (100_000, True, ('cut',)),              # not even a footer fits: the chunks remain
])
def test_full_disk_keeps_every_whole_chunk_and_counts_agree(limit, stays_full, endings):
    rows = np.full((3000, 100), 7, np.uint8)            # 131-B records, 393 kB in all
    times = 10 ** 12 + np.arange(3000, dtype=np.int64) * 10 ** 6
    out = _FullDisk(limit, stays_full)
    w = McapWriter(out, 'ros2', LIBRARY, 'none', chunk_size=20_000, flush_interval=1e9)
    c = w.add_channel('/a', 'cdr', w.add_schema('T', 'ros2msg', b''), {})
    try:
        for start in range(0, 3000, 100):
            w.add_rows(c, times[start:start + 100], rows[start:start + 100])
    except OSError as exc:
        assert exc.errno == 28 and limit < 393_000
    ending = w.close()
    kept = w.message_count
    assert ending in endings
    messages, summary, _ = _read_all(out.getvalue(), indexed_reader=ending != 'cut')
    got = messages.get('/a', [])
    assert len(got) == kept                                     # counts agree with records
    assert [t for t, _ in got] == times[:kept].tolist()         # a prefix, no hole
    if limit > 393_000:
        assert kept == 3000 and summary.statistics.message_count == 3000
    else:
        # 20-kB chunks: all whole chunks that fit in 100 kB are kept, the one cut is not
        assert 100_000 - 2 * 20_131 < kept * 131 <= 100_000
        if ending == 'complete':
            assert summary.statistics.message_count == kept


def test_bag_writer_bag_is_read_by_rosbags_with_counts(tmp_path):
    with BagWriter(tmp_path / 'b', compression='zstd', custom_data={'seed': '3'}) as w:
        w.add_topic('/x', 'std_msgs/msg/Float64')
        for i in range(100):
            w.write('/x', 10 ** 9 + i, float64_message(float(i)))
        assert (tmp_path / 'b.partial').is_dir() and not (tmp_path / 'b').exists()
    assert not (tmp_path / 'b.partial').exists()
    with Reader(tmp_path / 'b') as reader:
        assert [c.msgcount for c in reader.connections] == [100]
        assert [t for _, t, _ in reader.messages()] == [10 ** 9 + i for i in range(100)]
    info = yaml.safe_load((tmp_path / 'b' / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']
    assert info['ros_distro'] == 'jazzy' and info['custom_data'] == {'seed': '3'}
    assert info['message_count'] == 100 and info['duration']['nanoseconds'] == 99
    with (tmp_path / 'b' / 'b.mcap').open('rb') as f:
        records = list(make_reader(f).iter_metadata())
    # rosbag2 and ride_comfort (custom_data) at open; ride_comfort and rosbag2 at the close
    assert [m.name for m in records] == ['rosbag2', 'ride_comfort', 'ride_comfort', 'rosbag2']
    # Jazzy's reader warns for a rosbag2 record without serialized_metadata and takes the
    # bag for version 8 until the next one (rosbag2_storage_mcap/src/mcap_storage.cpp,
    # read_metadata): every record has it, the first one written at open, as rosbag2 does
    opened = yaml.safe_load(records[0].metadata['serialized_metadata'])
    assert set(records[0].metadata) == {'serialized_metadata'}
    assert opened['version'] == 9 and opened['message_count'] == 0
    assert opened['ros_distro'] == 'jazzy'
    # the copy inside the MCAP counts the last chunk too: it is metadata.yaml's
    inside = yaml.safe_load(records[3].metadata['serialized_metadata'])
    assert inside == info


def test_bag_writer_refuses_to_overwrite_and_force_replaces(tmp_path):
    (tmp_path / 'b').mkdir()
    (tmp_path / 'b' / 'keep').write_text('mine')
    with pytest.raises(OutputError, match='exists already'):
        BagWriter(tmp_path / 'b')
    assert (tmp_path / 'b' / 'keep').read_text() == 'mine'
    with pytest.raises(OutputError, match='does not exist'):
        BagWriter(tmp_path / 'no' / 'b')
    with BagWriter(tmp_path / 'b', force=True) as w:
        w.add_topic('/x', 'std_msgs/msg/Float64')
        assert (tmp_path / 'b' / 'keep').exists()        # replaced only when complete
    assert not (tmp_path / 'b' / 'keep').exists() and (tmp_path / 'b' / 'b.mcap').exists()


def test_undeclared_topic_is_an_error(tmp_path):
    with BagWriter(tmp_path / 'b') as w:
        with pytest.raises(BagError, match='/y was not declared'):
            w.write_rows('/y', np.array([1]), np.zeros((1, 4), np.uint8))


def test_signal_inside_a_write_waits_for_its_end():
    import signal
    assert interrupts.install()
    try:
        with pytest.raises(interrupts.Interrupted) as caught:
            with interrupts.uninterrupted():
                signal.raise_signal(signal.SIGTERM)
                reached = True          # the handler did not raise inside the section
        assert reached and caught.value.signum == signal.SIGTERM
        assert interrupts.exit_status(caught.value) == 143
    finally:
        interrupts.uninstall()


def test_the_metadata_inside_the_mcap_counts_the_last_chunk(tmp_path):
    # no custom_data: nothing else closes the last chunk before rosbag2's record is made
    from ride_comfort_ros.interface.messages import float64_message
    with BagWriter(tmp_path / 'b') as w:
        w.add_topic('/x', 'std_msgs/msg/Float64')
        for i in range(10):
            w.write('/x', 10 ** 9 + i, float64_message(float(i)))
    with (tmp_path / 'b' / 'b.mcap').open('rb') as f:
        record = [m for m in make_reader(f).iter_metadata() if m.name == 'rosbag2'][-1]
    inside = yaml.safe_load(record.metadata['serialized_metadata'])
    assert inside['message_count'] == 10 and inside == yaml.safe_load(
        (tmp_path / 'b' / 'metadata.yaml').read_text())['rosbag2_bagfile_information']


def test_a_signal_during_an_import_is_held_not_swallowed():
    # an exception raised in importlib's lock callback is printed and dropped by Python;
    # so a signal whose frame is inside an import waits for check() instead
    import signal
    import sys
    space = {}
    exec(compile('import sys\nframe = sys._getframe()', '<frozen importlib._bootstrap>',
                 'exec'), space)
    interrupts._handler(signal.SIGINT, space['frame'])          # held, not raised
    with pytest.raises(interrupts.Interrupted) as caught:
        interrupts.check()
    assert caught.value.signum == signal.SIGINT
    interrupts.check()                                          # raised once only
    with pytest.raises(interrupts.Interrupted):                 # elsewhere: at once
        interrupts._handler(signal.SIGTERM, sys._getframe())

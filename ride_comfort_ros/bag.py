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
rosbag2 bags in MCAP storage: writing with rosbags, reading with the mcap library.

* Writing: ``rosbags.rosbag2.Writer(version=9, storage_plugin=MCAP)``, cdr encoding; such
  bags are accepted by Jazzy's ``ros2 bag info`` / ``ros2 bag play``. The writer is a context
  manager that closes the bag on any exit, so an error or Ctrl-C never loses what was
  already written.
* Reading: the mcap library's sequential ``StreamReader``, which needs no summary or
  footer, so a recording cut short (recorder killed, disk full) is read up to the last whole
  record and reported as truncated instead of being refused. A rosbag2 directory (with or
  without its metadata.yaml) or a single .mcap file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
import struct
from typing import Any, Iterator, Sequence

import numpy as np
import yaml

from .errors import BagError

_TYPESTORE = None


def typestore() -> Any:
    """Return the rosbags type store of ROS 2 Jazzy (built once)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import get_typestore, Stores
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def _qos(reliable: bool, transient_local: bool = False, depth: int = 10) -> Any:
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                    QosTime)
    zero = QosTime(0, 0)
    return Qos(QosHistory.KEEP_LAST, depth,
               QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


class BagWriter:
    """A new rosbag2 bag (MCAP, cdr) at ``path``; use as a context manager."""

    def __init__(self, path: str | Path):
        from rosbags.rosbag2 import StoragePlugin, Writer
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f'bag {self.path}: exists already; not overwriting')
        if not self.path.parent.is_dir():
            raise BagError(f'bag {self.path}: directory {self.path.parent} does not exist')
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self.count = 0

    def add_topic(self, topic: str, msgtype: str, reliable: bool = True,
                  transient_local: bool = False) -> None:
        """Declare a topic with the QoS its publisher offers (replayed by ``ros2 bag play``)."""
        if topic not in self._connections:
            self._connections[topic] = self._writer.add_connection(
                topic, msgtype, typestore=typestore(),
                offered_qos_profiles=[_qos(reliable, transient_local)])

    def write_rows(self, topic: str, stamps_ns: np.ndarray, rows: np.ndarray) -> None:
        """Write pre-serialised messages: ``rows`` (n, size) uint8, one per stamp."""
        connection = self._connections[topic]
        write = self._writer.write
        data = memoryview(np.ascontiguousarray(rows)).cast('B')
        size = rows.shape[1]
        for i, stamp in enumerate(stamps_ns.tolist()):
            write(connection, stamp, data[i * size:(i + 1) * size])
        self.count += len(stamps_ns)

    def write(self, topic: str, stamp_ns: int, message: Any) -> None:
        """Serialise and write one rosbags message."""
        connection = self._connections[topic]
        self._writer.write(connection, int(stamp_ns),
                           typestore().serialize_cdr(message, connection.msgtype))
        self.count += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class BagMessages:
    """What a bag holds, read sequentially; ``warnings`` says what went wrong on the way."""

    path: Path
    files: list[Path]
    topics: dict[str, str] = field(default_factory=dict)      # topic -> msgtype
    warnings: list[str] = field(default_factory=list)
    truncated: bool = False
    summaries: dict[Path, Any] = field(default_factory=dict)  # file -> MCAP summary or None


def bag_files(path: str | Path) -> tuple[Path, list[Path], list[str]]:
    """Find the .mcap files of a bag directory or a single .mcap path, plus warnings."""
    path = Path(path)
    warnings: list[str] = []
    if not path.exists():
        raise BagError(f'bag {path}: no such file or directory')
    if path.is_file():
        if path.suffix != '.mcap':
            raise BagError(f'bag {path}: not an .mcap file or a rosbag2 directory')
        return path, [path], warnings
    meta = path / 'metadata.yaml'
    if meta.is_file():
        try:
            info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
            storage = info.get('storage_identifier', 'mcap')
            if storage != 'mcap':
                raise BagError(f"bag {path}: storage '{storage}' is not supported "
                               '(only mcap)')
            files = [path / name for name in info.get('relative_file_paths', [])]
        except (yaml.YAMLError, KeyError, TypeError, AttributeError):
            raise BagError(f'bag {path}: metadata.yaml is not rosbag2 metadata') from None
        missing = [f.name for f in files if not f.is_file()]
        if missing:
            raise BagError(f'bag {path}: file {missing[0]} listed in metadata.yaml is missing')
    else:
        files = sorted(path.glob('*.mcap'))
        if not files:
            raise BagError(f'bag {path}: no metadata.yaml and no .mcap file')
        warnings.append(f'bag {path}: no metadata.yaml (recording not closed?); reading '
                        + ', '.join(f.name for f in files))
    return path, files, warnings


_MESSAGE_HEADER = struct.Struct('<BQHIQ')   # opcode, length, channel, sequence, log time
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE = 0x03, 0x04, 0x05


def iter_batches(bag: BagMessages, topics: Sequence[str] | None = None
                 ) -> Iterator[tuple[str, list[bytes], list[int]]]:
    """
    (topic, cdr payloads, log times) per MCAP chunk, in file order.

    The mcap library reads the file record by record (no summary needed) and decompresses
    each chunk; the message records inside a chunk are then split here with one
    ``struct.unpack_from`` each, because building a Python record object per message
    (what the library's own iteration does) takes several times longer and replay must run
    at hundreds of thousands of messages per second. A truncated or corrupt tail ends the
    iteration with ``bag.truncated`` set and a warning naming the file and the last good
    log time; ``bag.topics`` fills in as channels are met.
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Chunk, Message, Schema
    from mcap.stream_reader import get_chunk_data_stream, StreamReader
    wanted = set(topics) if topics is not None else None
    for file in bag.files:
        channels: dict[int, str] = {}
        schemas: dict[int, str] = {}
        last: int | None = None

        def add_channel(channel: Channel) -> None:
            channels[channel.id] = channel.topic
            bag.topics.setdefault(channel.topic, schemas.get(channel.schema_id, ''))

        try:
            with file.open('rb') as handle:
                indexed = _indexed_chunks(handle, file, channels, schemas, bag)
                records = indexed if indexed is not None else StreamReader(
                    handle, emit_chunks=True, record_size_limit=1 << 31).records
                for record in records:
                    if isinstance(record, Chunk):
                        stream, size = get_chunk_data_stream(record)
                        data = stream.read(size)
                        groups = _split_chunk(data, channels, schemas, add_channel, wanted)
                        for topic, payloads, times in groups:
                            last = times[-1]
                            yield topic, payloads, times
                    elif isinstance(record, Message):
                        topic = channels.get(record.channel_id)
                        if topic is not None and (wanted is None or topic in wanted):
                            last = record.log_time
                            yield topic, [record.data], [record.log_time]
                    elif isinstance(record, Channel):
                        add_channel(record)
                    elif isinstance(record, Schema):
                        schemas[record.id] = record.name
        except (McapError, EOFError, ValueError, OSError, struct.error) as exc:
            bag.truncated = True
            at = f'after log time {last / 1e9:.6f} s' if last is not None else \
                'before any message'
            bag.warnings.append(f'bag file {file.name}: truncated or corrupt {at} '
                                f'({type(exc).__name__}); kept the messages before it')
            return


def _indexed_chunks(handle, file: Path, channels: dict[int, str], schemas: dict[int, str],
                    bag: BagMessages):
    """
    Chunks of a complete (summarised) file, read straight from the chunk index.

    Skips the per-chunk message indexes, which the sequential reader would parse record by
    record; None when the file has no usable summary (then it is read sequentially).
    """
    from io import BytesIO

    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk
    summary = bag.summaries[file] if file in bag.summaries else _read_summary(handle)
    handle.seek(0)
    if summary is None or not summary.chunk_indexes:
        return None     # rosbag2 puts every message in a chunk; other layouts stream
    for schema in summary.schemas.values():
        schemas[schema.id] = schema.name
    for channel in summary.channels.values():
        channels[channel.id] = channel.topic
        bag.topics.setdefault(channel.topic, schemas.get(channel.schema_id, ''))

    def chunks():
        for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            handle.seek(index.chunk_start_offset + 9)       # opcode (1) + length (8)
            body = handle.read(index.chunk_length - 9)
            if len(body) != index.chunk_length - 9:
                raise EOFError('chunk cut short')
            yield Chunk.read(ReadDataStream(BytesIO(body)))
    return chunks()


def _split_chunk(data: bytes, channels: dict[int, str], schemas: dict[int, str],
                 add_channel, wanted: set[str] | None):
    from io import BytesIO

    from mcap.data_stream import ReadDataStream
    from mcap.records import Channel, Schema
    by_channel: dict[int, tuple[list[bytes], list[int]]] = {}
    view = memoryview(data)
    end = len(data)
    pos = 0
    unpack = _MESSAGE_HEADER.unpack_from
    while pos < end:
        if data[pos] == _OP_MESSAGE:
            _, length, channel, _, log_time = unpack(data, pos)
            group = by_channel.get(channel)
            if group is None:
                group = by_channel[channel] = ([], [])
            group[0].append(view[pos + 31:pos + 9 + length])
            group[1].append(log_time)
        else:
            op, length = data[pos], int.from_bytes(data[pos + 1:pos + 9], 'little')
            body = ReadDataStream(BytesIO(data[pos + 9:pos + 9 + length]))
            if op == _OP_CHANNEL:
                add_channel(Channel.read(body))
            elif op == _OP_SCHEMA:
                schema = Schema.read(body)
                schemas[schema.id] = schema.name
        pos += 9 + length
    if pos != end:
        raise ValueError('chunk records overrun the chunk')
    for channel, (payloads, times) in by_channel.items():
        topic = channels.get(channel)
        if topic is not None and (wanted is None or topic in wanted):
            yield topic, payloads, times


def open_bag(path: str | Path) -> BagMessages:
    """Locate the files of a bag and read its topic list (from the MCAP summary if any)."""
    root, files, warnings = bag_files(path)
    bag = BagMessages(root, files, warnings=warnings)
    for file in files:
        _summary_topics(file, bag)
    return bag


def _read_summary(handle) -> Any:
    """Return the MCAP summary of an open file, or None (absent: a truncated recording)."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    try:
        return make_reader(handle).get_summary()
    except (McapError, EOFError, ValueError, OSError, AssertionError, struct.error):
        return None


def _summary_topics(file: Path, bag: BagMessages) -> None:
    try:
        with file.open('rb') as handle:
            summary = _read_summary(handle)
    except OSError:
        summary = None
    bag.summaries[file] = summary
    if summary is None:
        return   # truncated: topics are learnt while reading
    for channel in summary.channels.values():
        schema = summary.schemas.get(channel.schema_id)
        bag.topics.setdefault(channel.topic, schema.name if schema else '')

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
The fast path for MCAP: message payloads per chunk, without a Python object per message.

The mcap library reads the file and decompresses each chunk (none, lz4, zstd); the message
records inside a chunk are then split here with one ``struct.unpack_from`` each, because
building a record object per message (the library's own iteration) takes several times
longer and replay must run at hundreds of thousands of messages per second. A complete
file is read straight from its chunk index; one cut short (no summary) with the library's
sequential ``StreamReader``, which needs no footer. Every chunk with a CRC is checked
against it. Corruption raises (McapError, EOFError, ValueError, struct.error); the caller
reports it and keeps what came before.
"""

from __future__ import annotations

from io import BytesIO
from pathlib import Path
import struct
from typing import Any, BinaryIO
import zlib

_MESSAGE_HEADER = struct.Struct('<BQHIQ')   # opcode, length, channel, sequence, log time
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE = 0x03, 0x04, 0x05


class ChunkCrcError(ValueError):
    """A chunk whose records do not match the CRC written with them: damaged on disk."""


def read_summary(handle: BinaryIO) -> Any:
    """Return the MCAP summary of an open file, or None (absent: a truncated recording)."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    try:
        return make_reader(handle).get_summary()
    except (McapError, EOFError, ValueError, OSError, AssertionError, struct.error):
        return None


def iter_mcap(handle: BinaryIO, file: Path, bag: Any, wanted: set[str] | None,
              seekable: bool = True):
    """(topic, payloads, log times, 'cdr') per chunk; ``bag.topics`` fills as channels come."""
    from mcap.records import Channel, Chunk, Message, Schema
    from mcap.stream_reader import get_chunk_data_stream, StreamReader
    channels: dict[int, str] = {}
    schemas: dict[int, str] = {}

    def add_channel(channel: Channel) -> None:
        channels[channel.id] = channel.topic
        bag.topics.setdefault(channel.topic, schemas.get(channel.schema_id, ''))

    indexed = _indexed_chunks(handle, file, channels, schemas, bag) if seekable else None
    records = indexed if indexed is not None else StreamReader(
        handle, emit_chunks=True, record_size_limit=1 << 31).records
    for record in records:
        if isinstance(record, Chunk):
            stream, size = get_chunk_data_stream(record)
            data = stream.read(size)
            # a CRC of 0 means "not written"; any other must match, or the chunk is damaged
            if record.uncompressed_crc and zlib.crc32(data) != record.uncompressed_crc:
                raise ChunkCrcError(f'chunk at log time '
                                    f'{record.message_start_time / 1e9:.6f} s fails its CRC')
            for topic, payloads, times in _split_chunk(data, channels, schemas, add_channel,
                                                       wanted):
                yield topic, payloads, times, 'cdr'
        elif isinstance(record, Message):
            topic = channels.get(record.channel_id)
            if topic is not None and (wanted is None or topic in wanted):
                yield topic, [record.data], [record.log_time], 'cdr'
        elif isinstance(record, Channel):
            add_channel(record)
        elif isinstance(record, Schema):
            schemas[record.id] = record.name


def _indexed_chunks(handle: BinaryIO, file: Path, channels: dict[int, str],
                    schemas: dict[int, str], bag: Any):
    """
    Chunks of a complete (summarised) file, read straight from the chunk index.

    Skips the per-chunk message indexes, which the sequential reader would parse record by
    record; None when the file has no usable summary (then it is read sequentially).
    """
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk
    summary = bag.summaries[file] if file in bag.summaries else read_summary(handle)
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
    from mcap.data_stream import ReadDataStream
    from mcap.records import Channel, Schema
    # payloads are views into the chunk (no copy): bytes-like, not bytes
    by_channel: dict[int, tuple[list[memoryview], list[int]] | None] = {}
    view = memoryview(data)
    end = len(data)
    pos = 0
    unpack = _MESSAGE_HEADER.unpack_from
    while pos < end:
        if data[pos] == _OP_MESSAGE:
            _, length, channel, _, log_time = unpack(data, pos)
            try:
                group = by_channel[channel]
            except KeyError:      # first message of a channel here: wanted or skipped
                topic = channels.get(channel)
                group = by_channel[channel] = ([], []) if topic is not None and (
                    wanted is None or topic in wanted) else None
            if group is not None:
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
    for channel, group in by_channel.items():
        if group is not None:
            yield channels[channel], group[0], group[1]

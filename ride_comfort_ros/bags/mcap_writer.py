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
An MCAP file written so that what is on disk is always a readable prefix.

The records are the mcap library's (``mcap.records``); what is done here and not in the
library's ``Writer``:

- **Chunks are transactions.** A chunk, its message indexes and the counts they add are
  committed together after one write; if that write fails (disk full, file size limit) the
  file is cut back to the last committed chunk, so the summary written at close counts
  exactly the messages in the file. The library counts a message when it is added, so a
  failed write would leave its statistics one chunk ahead of its records.
- **Chunks close at least every ``flush_interval`` seconds** of wall time (and at
  ``chunk_size`` bytes), and each goes to the operating system at once: a kill -9 loses
  at most that much, and a reader without the footer (``mcap``'s ``StreamReader``) gets
  the rest.
- **Messages of one size are packed by numpy**, a batch at a time: the library builds a
  Python record per message, several times slower than the simulator writes (it must run
  at 50x real time or more). ``test_bag_writer`` checks the file byte for byte against the
  library's ``Writer`` given the same messages.

Every chunk carries the CRC-32 of its uncompressed records (readers check it).
"""

from __future__ import annotations

import struct
import time
from typing import BinaryIO, Sequence
import zlib

import numpy as np

COMPRESSIONS = ('none', 'lz4', 'zstd')
MAGIC = b'\x89MCAP0\r\n'
_MESSAGE_OPCODE = 0x05
_MESSAGE_HEADER = 31      # opcode 1, length 8, channel 2, sequence 4, log and publish time 8+8


def _header_dtype(size: int) -> np.dtype:
    """One Message record with a payload of ``size`` bytes, as a packed numpy record."""
    return np.dtype([('opcode', 'u1'), ('length', '<u8'), ('channel', '<u2'),
                     ('sequence', '<u4'), ('log_time', '<u8'), ('publish_time', '<u8'),
                     ('data', 'u1', (size,))])


def _compressor(compression: str):
    if compression == 'zstd':
        import zstandard
        return 'zstd', zstandard.compress      # as the mcap library: zstd level 3
    if compression == 'lz4':
        import lz4.frame
        return 'lz4', lz4.frame.compress
    if compression == 'none':
        return '', None
    raise ValueError(f'compression {compression!r}: one of {", ".join(COMPRESSIONS)}')


class McapWriter:
    """A chunked, indexed MCAP file on ``stream`` (binary, seekable, truncatable)."""

    def __init__(self, stream: BinaryIO, profile: str, library: str,
                 compression: str = 'none', chunk_size: int = 1 << 20,
                 flush_interval: float = 1.0):
        from mcap.data_stream import RecordBuilder
        from mcap.records import Header
        self._stream = stream
        self._compression, self._compress = _compressor(compression)
        self.chunk_size = chunk_size
        self.flush_interval = flush_interval
        self._schemas: list = []
        self._channels: list = []
        # every chunk's index, kept serialised for the summary: ~190 bytes each where the
        # record object and its offsets dict took ~600 (a 2-h simulate writes ~4000 chunks)
        self._chunk_indexes: list[bytes] = []
        self._metadata_indexes: list = []
        self.counts: dict[int, int] = {}           # committed messages per channel
        self.start_time: int | None = None
        self.end_time = 0
        self.failed: OSError | None = None      # the write that failed; nothing after it
        self._reset_chunk()
        builder = RecordBuilder()
        Header(profile=profile, library=library).write(builder)
        self._commit(MAGIC + builder.end())
        self._last_flush = time.monotonic()

    # --- what goes in -------------------------------------------------------------------
    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        from mcap.records import Schema
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._schemas.append(schema)
        self._add_record(schema)
        return schema.id

    def add_channel(self, topic: str, message_encoding: str, schema_id: int,
                    metadata: dict[str, str]) -> int:
        from mcap.records import Channel
        channel = Channel(id=len(self._channels) + 1, topic=topic,
                          message_encoding=message_encoding, schema_id=schema_id,
                          metadata=metadata)
        self._channels.append(channel)
        self._add_record(channel)
        return channel.id

    def add_rows(self, channel: int, log_times: np.ndarray, rows: np.ndarray) -> None:
        """Messages of one size: ``rows`` (n, size) uint8, one per log time (ns)."""
        n, size = rows.shape
        start = 0
        while start < n:
            # fill the chunk up to chunk_size, as the library would message by message
            room = max(1, -(-(self.chunk_size - self._pending_size + 1) // (_MESSAGE_HEADER
                                                                            + size)))
            stop = min(n, start + room)
            self._pack(channel, log_times[start:stop], rows[start:stop])
            start = stop
            if self._pending_size > self.chunk_size:
                self.flush()
        self.flush_if_due()

    def add_message(self, channel: int, log_time: int, data: bytes) -> None:
        self.add_rows(channel, np.array([log_time], np.int64),
                      np.frombuffer(data, np.uint8)[np.newaxis, :])

    def add_metadata(self, name: str, metadata: dict[str, str]) -> None:
        """Write a Metadata record into the data section, after the chunks so far."""
        from mcap.data_stream import RecordBuilder
        from mcap.records import Metadata, MetadataIndex
        self.flush()
        builder = RecordBuilder()
        Metadata(name=name, metadata=metadata).write(builder)
        data = builder.end()
        offset = self._stream.tell()
        self._commit(data)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(data), name=name))

    # --- chunks ---------------------------------------------------------------------------
    def _reset_chunk(self) -> None:
        self._pending: list[bytes] = []
        self._pending_size = 0
        self._pending_index: dict[int, list[np.ndarray]] = {}   # channel -> [times, offsets]
        self._pending_counts: dict[int, int] = {}
        self._pending_messages = 0

    def _add_record(self, record) -> None:
        from mcap.data_stream import RecordBuilder
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        self._pending.append(data)
        self._pending_size += len(data)

    def _pack(self, channel: int, log_times: np.ndarray, rows: np.ndarray) -> None:
        n, size = rows.shape
        packed = np.zeros(n, _header_dtype(size))
        packed['opcode'] = _MESSAGE_OPCODE
        packed['length'] = _MESSAGE_HEADER - 9 + size
        packed['channel'] = channel
        packed['log_time'] = log_times
        packed['publish_time'] = log_times
        packed['data'] = rows
        offsets = self._pending_size + (_MESSAGE_HEADER + size) * np.arange(n, dtype=np.int64)
        index = self._pending_index.setdefault(channel, [])
        index.append(np.stack([np.asarray(log_times, np.int64), offsets]))
        self._pending.append(packed.tobytes())
        self._pending_size += packed.nbytes
        self._pending_counts[channel] = self._pending_counts.get(channel, 0) + n
        self._pending_messages += n

    def flush_if_due(self) -> None:
        """Write the chunk in progress once ``flush_interval`` s passed since the last one."""
        if self._pending_messages and \
                time.monotonic() - self._last_flush >= self.flush_interval:
            self.flush()

    def flush(self) -> None:
        """Write the chunk in progress (if it holds a message) and hand it to the OS."""
        from mcap.data_stream import RecordBuilder
        from mcap.records import Chunk, ChunkIndex, MessageIndex
        self._last_flush = time.monotonic()
        if not self._pending_messages:
            return
        data = b''.join(self._pending)
        indexes = {c: np.concatenate(parts, axis=1) for c, parts in self._pending_index.items()}
        times = np.concatenate([i[0] for i in indexes.values()])
        start, end = int(times.min()), int(times.max())
        compressed = self._compress(data) if self._compress else data
        chunk = Chunk(compression=self._compression, data=compressed, message_start_time=start,
                      message_end_time=end, uncompressed_crc=zlib.crc32(data),
                      uncompressed_size=len(data))
        builder = RecordBuilder()
        chunk.write(builder)
        chunk_length = builder.count
        chunk_offset = self._stream.tell()
        offsets = {}
        for channel, index in indexes.items():
            offsets[channel] = chunk_offset + builder.count
            MessageIndex(channel_id=channel, records=list(zip(index[0].tolist(),
                                                              index[1].tolist()))).write(builder)
        record = builder.end()
        self._commit(record)
        index_builder = RecordBuilder()
        ChunkIndex(
            message_start_time=start, message_end_time=end, chunk_start_offset=chunk_offset,
            chunk_length=chunk_length, message_index_offsets=offsets,
            message_index_length=len(record) - chunk_length, compression=self._compression,
            compressed_size=len(compressed), uncompressed_size=len(data)).write(index_builder)
        self._chunk_indexes.append(index_builder.end())
        for channel, n in self._pending_counts.items():
            self.counts[channel] = self.counts.get(channel, 0) + n
        self.start_time = start if self.start_time is None else min(self.start_time, start)
        self.end_time = max(self.end_time, end)
        self._reset_chunk()

    def _commit(self, data: bytes) -> None:
        """Write ``data`` whole or not at all: on failure cut the file back and raise."""
        if self.failed is not None:
            raise self.failed
        offset = self._stream.tell()
        try:
            self._stream.write(data)
            self._stream.flush()
        except OSError as exc:
            self.failed = exc
            self._cut(offset)
            raise

    def _cut(self, offset: int) -> None:
        try:
            self._stream.seek(offset)
            self._stream.truncate(offset)
        except (OSError, ValueError):
            pass

    @property
    def message_count(self) -> int:
        """Messages in committed chunks."""
        return sum(self.counts.values())

    @property
    def pending_messages(self) -> int:
        """Messages in the chunk not yet written."""
        return self._pending_messages

    # --- the end --------------------------------------------------------------------------
    def close(self) -> str:
        """
        Write the summary and footer; return how the file ended.

        'complete': summary and footer (also after a failed write: the failed chunk is cut
        away, which usually frees room for the summary). 'no summary': only DataEnd and a
        footer fit (indexed readers fall back to scanning). 'cut': not even that; the file
        is the committed chunks only, as after a kill (streaming readers read it).
        """
        if self.failed is None:
            try:
                self.flush()
            except OSError:
                pass
        self._reset_chunk()         # a chunk that could not be written is not counted
        for with_summary, ending in ((True, 'complete'), (False, 'no summary')):
            self.failed, offset = None, self._stream.tell()
            try:
                self._finish(with_summary)
                return ending
            except OSError:
                self._cut(offset)
        return 'cut'

    def _summary(self, start: int) -> tuple[bytes, int]:
        """Return the summary section to write at ``start``, and where its offsets begin."""
        from mcap.data_stream import RecordBuilder
        from mcap.opcode import Opcode
        from mcap.records import Statistics, SummaryOffset
        stats = Statistics(
            attachment_count=0, channel_count=len(self._channels),
            channel_message_counts=dict(self.counts), chunk_count=len(self._chunk_indexes),
            message_count=self.message_count, message_end_time=self.end_time,
            message_start_time=self.start_time or 0,
            metadata_count=len(self._metadata_indexes), schema_count=len(self._schemas))
        builder = RecordBuilder()
        offsets = []
        groups: Sequence = ((Opcode.SCHEMA, self._schemas), (Opcode.CHANNEL, self._channels),
                            (Opcode.STATISTICS, [stats]),
                            (Opcode.CHUNK_INDEX, self._chunk_indexes),
                            (Opcode.ATTACHMENT_INDEX, []),
                            (Opcode.METADATA_INDEX, self._metadata_indexes))
        for opcode, records in groups:
            group_start = builder.count
            for record in records:
                if isinstance(record, bytes):      # a chunk index, serialised already
                    builder.write(record)
                else:
                    record.write(builder)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=start + group_start,
                                         group_length=builder.count - group_start))
        offsets_start = start + builder.count
        for offset in offsets:
            offset.write(builder)
        return builder.end(), offsets_start

    def _finish(self, with_summary: bool) -> None:
        """Write DataEnd, the summary (or none), the footer with its CRC, the magic."""
        from mcap.data_stream import RecordBuilder
        from mcap.opcode import Opcode
        from mcap.records import DataEnd, Footer
        builder = RecordBuilder()
        DataEnd(data_section_crc=0).write(builder)
        summary, summary_start, offsets_start = b'', 0, 0
        if with_summary:
            summary_start = self._stream.tell() + builder.count
            summary, offsets_start = self._summary(summary_start)
        crc = zlib.crc32(struct.pack('<BQQQ', Opcode.FOOTER, 20, summary_start, offsets_start),
                         zlib.crc32(summary))
        builder.write(summary)
        Footer(summary_start=summary_start, summary_offset_start=offsets_start,
               summary_crc=crc).write(builder)
        self._commit(builder.end() + MAGIC)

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
Writing rosbag2 bags in MCAP storage (reading is ``bag_reader``).

The bag is a directory with one MCAP file (profile ``ros2``, ``cdr`` messages, ``ros2msg``
schemas from the rosbags type store, each channel's offered QoS) and ``metadata.yaml``
(rosbag2 version 9, as Jazzy's ``ros2 bag info`` / ``ros2 bag play`` read it). The MCAP is
written by ``mcap_writer`` (chunks committed whole, flushed at least every second, CRCs);
the directory follows ``outputs``: built as ``NAME.partial`` and renamed when closed.

Every write and the close run with SIGINT/SIGTERM held (``interrupts``), so an interrupt
at any instant leaves whole records; ``with BagWriter(...)`` closes the bag on any exit.
A failed write (disk full) cuts the file back to its last whole chunk and closes it
without a summary; nothing already in the file is lost.
"""

from __future__ import annotations

from importlib import metadata as _metadata
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .mcap_writer import COMPRESSIONS, McapWriter
from .. import interrupts
from ..errors import BagError
from ..outputs import StagedOutput

ROS_DISTRO = 'jazzy'
PROVENANCE_RECORD = 'ride_comfort'   # MCAP metadata record: the bag's custom_data
# zstd by measurement (bench/bench_bag_compression.py): a sixth of the size of 'none' for a
# simulation still over 80x real time; lz4 is between the two
DEFAULT_COMPRESSION = 'zstd'
_TYPESTORES: dict[str, Any] = {}


def package_version() -> str:
    """Return the installed version of this package ('unknown' from a bare source tree)."""
    try:
        return _metadata.version('ride_comfort_ros')
    except _metadata.PackageNotFoundError:
        return 'unknown'


def typestore(store: str = 'ROS2_JAZZY') -> Any:
    """Return the rosbags type store of ROS 2 Jazzy, or of ``ROS1_NOETIC`` (built once)."""
    if store not in _TYPESTORES:
        from rosbags.typesys import get_typestore, Stores
        _TYPESTORES[store] = get_typestore(Stores[store])
    return _TYPESTORES[store]


def _qos(reliable: bool, transient_local: bool = False, depth: int = 10) -> Any:
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                    QosTime)
    zero = QosTime(0, 0)
    return Qos(QosHistory.KEEP_LAST, depth,
               QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


def _yaml(value: Any) -> str:
    import yaml
    return yaml.safe_dump(value, default_flow_style=False, sort_keys=False)


class BagWriter:
    """
    A new rosbag2 bag (MCAP, cdr) at ``path``; use as a context manager.

    ``compression``: MCAP chunk compression, one of ``COMPRESSIONS``. ``custom_data``:
    strings stored in ``metadata.yaml`` and in an MCAP metadata record ``ride_comfort``
    (how the bag was made), written at open and again at close: entries added to
    ``custom_data`` while recording (a run's summary) are in the second and in the yaml.
    ``force`` replaces an existing ``path``.
    """

    def __init__(self, path: str | Path, compression: str = DEFAULT_COMPRESSION,
                 custom_data: dict[str, str] | None = None, force: bool = False,
                 what: str = 'bag', flush_interval: float = 1.0):
        if compression not in COMPRESSIONS:
            raise BagError(f'compression {compression!r}: one of {", ".join(COMPRESSIONS)}')
        typestore()     # built first (~0.3 s once): the bag appears when it is written to
        self._stage = StagedOutput(path, force, what)
        self.path = self._stage.path
        self.custom_data = dict(custom_data or {})
        self.ending = ''        # how close() ended the MCAP: 'complete' unless a write failed
        self._topics: dict[str, tuple[int, str, Any, str]] = {}    # channel, type, qos, hash
        self._schemas: dict[str, int] = {}
        self._file = None
        self._file_name = f'{self.path.name}.mcap'
        try:
            with interrupts.uninterrupted():
                self._stage.partial.mkdir()
                self._file = open(self._stage.partial / self._file_name, 'xb')
                self._mcap = McapWriter(self._file, 'ros2',
                                        f'ride_comfort_ros {package_version()}', compression,
                                        flush_interval=flush_interval)
                # what Jazzy's rosbag2 writes at open (SequentialWriter::open ->
                # MCAPStorage::update_metadata): the metadata so far, serialised. A record
                # without serialized_metadata (Humble's {ROS_DISTRO}) makes Jazzy's reader
                # warn and take the bag for version 8 until the next record.
                self._mcap.add_metadata('rosbag2', self._serialized_metadata())
                if self.custom_data:     # how the bag is made, there even after a kill -9
                    self._mcap.add_metadata(PROVENANCE_RECORD, dict(self.custom_data))
        except BaseException:       # interrupted or failed before a message: no bag
            if self._file is not None:
                self._file.close()
                self._file = None
            self._stage.discard()
            raise

    @property
    def count(self) -> int:
        """Messages in the bag: in whole chunks on disk, or waiting for the next chunk."""
        return self._mcap.message_count + self._mcap.pending_messages

    def add_topic(self, topic: str, msgtype: str, reliable: bool = True,
                  transient_local: bool = False, offered: Sequence[Any] = ()) -> None:
        """
        Declare a topic with the QoS its publishers offer (replayed by ``ros2 bag play``).

        ``offered``: rosbags ``Qos`` of each publisher as discovered (a recorder); else the
        one profile of ``reliable`` and ``transient_local`` (a writer that is the publisher).
        """
        if topic in self._topics:
            return
        from rosbags.rosbag2.metadata import dump_qos_v9
        qos = list(offered) or [_qos(reliable, transient_local)]
        with interrupts.uninterrupted():
            if msgtype not in self._schemas:
                msgdef, _ = typestore().generate_msgdef(msgtype, ros_version=2)
                self._schemas[msgtype] = self._mcap.add_schema(msgtype, 'ros2msg',
                                                               msgdef.encode())
            type_hash = typestore().hash_rihs01(msgtype)
            channel = self._mcap.add_channel(topic, 'cdr', self._schemas[msgtype], {
                'offered_qos_profiles': _yaml(dump_qos_v9(qos)).strip(),
                'topic_type_hash': type_hash})
            self._topics[topic] = (channel, msgtype, qos, type_hash)

    def _channel(self, topic: str) -> int:
        try:
            return self._topics[topic][0]
        except KeyError:
            raise BagError(f'bag {self.path}: topic {topic} was not declared') from None

    def write_serialized(self, topic: str, log_times: np.ndarray, payloads: list[bytes]) -> None:
        """Write messages serialised elsewhere (as received), one per log time (ns)."""
        if not payloads:
            return
        lengths = {len(p) for p in payloads}
        if len(lengths) == 1:       # the usual case (one frame id): one call for the batch
            rows = np.frombuffer(b''.join(payloads), np.uint8).reshape(len(payloads), -1)
            self.write_rows(topic, log_times, rows)
            return
        channel = self._channel(topic)
        with interrupts.uninterrupted():
            for t, data in zip(np.asarray(log_times, np.int64).tolist(), payloads):
                self._guard(lambda: self._mcap.add_message(channel, t, bytes(data)))

    def write_rows(self, topic: str, stamps_ns: np.ndarray, rows: np.ndarray) -> None:
        """Write pre-serialised messages: ``rows`` (n, size) uint8, one per stamp."""
        if len(stamps_ns) == 0:
            return
        channel = self._channel(topic)
        with interrupts.uninterrupted():
            self._guard(lambda: self._mcap.add_rows(channel, np.asarray(stamps_ns, np.int64),
                                                    np.ascontiguousarray(rows, np.uint8)))

    def write(self, topic: str, stamp_ns: int, message: Any) -> None:
        """Serialise and write one rosbags message."""
        channel = self._channel(topic)
        data = typestore().serialize_cdr(message, self._topics[topic][1])
        with interrupts.uninterrupted():
            self._guard(lambda: self._mcap.add_message(channel, int(stamp_ns), bytes(data)))

    def flush_if_due(self) -> None:
        """Hand the chunk in progress to the file once it is due, even with nothing new."""
        with interrupts.uninterrupted():
            self._guard(self._mcap.flush_if_due)

    def _guard(self, write) -> None:
        try:
            write()
        except OSError as exc:
            raise BagError(f'bag {self.path}: cannot write ({exc.strerror or exc}); the '
                           f'{self._mcap.message_count} messages already written are kept') \
                from None

    def close(self) -> Path:
        """
        Finish the MCAP and metadata.yaml, and put the bag under its name.

        ``ending`` then says how: 'complete', or after a failed write 'no summary' / 'cut'
        (see ``McapWriter.close``), with ', no metadata.yaml' when that could not be written.
        """
        if self._file is None:
            return self.path
        with interrupts.uninterrupted():
            try:
                self._mcap.flush()      # the counts below must include the last chunk
                if self.custom_data:     # again, with what was added while recording
                    self._mcap.add_metadata(PROVENANCE_RECORD, dict(self.custom_data))
            except OSError:
                pass                    # close() ends the file at the last whole chunk
            metadata = self._metadata()
            try:
                self._mcap.add_metadata('rosbag2', self._serialized_metadata(metadata))
            except OSError:
                pass
            self.ending = self._mcap.close()
            self._file.close()
            self._file = None
            try:
                tmp = self._stage.partial / 'metadata.yaml.tmp'
                tmp.write_text(_yaml(metadata), 'utf8')
                tmp.replace(self._stage.partial / 'metadata.yaml')
            except OSError:
                self.ending += ', no metadata.yaml'
            return self._stage.commit()

    def _serialized_metadata(self, metadata: dict | None = None) -> dict[str, str]:
        """Return the MCAP ``rosbag2`` record: metadata.yaml's content, unwrapped, as rosbag2."""
        metadata = self._metadata() if metadata is None else metadata
        return {'serialized_metadata': _yaml(metadata['rosbag2_bagfile_information']).strip()}

    def _metadata(self) -> dict:
        """rosbag2's metadata.yaml (version 9) for what the MCAP file holds."""
        from rosbags.rosbag2.metadata import dump_qos_v9
        m = self._mcap
        count = m.message_count
        start = m.start_time or 0
        duration = m.end_time - start if count else 0
        files = [{'path': self._file_name, 'starting_time': {'nanoseconds_since_epoch': start},
                  'duration': {'nanoseconds': duration}, 'message_count': count}]
        return {'rosbag2_bagfile_information': {
            'version': 9,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': count,
            'topics_with_message_count': [
                {'topic_metadata': {'name': topic, 'type': msgtype,
                                    'serialization_format': 'cdr',
                                    'offered_qos_profiles': dump_qos_v9(qos),
                                    'type_description_hash': type_hash},
                 'message_count': m.counts.get(channel, 0)}
                for topic, (channel, msgtype, qos, type_hash) in self._topics.items()],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [self._file_name],
            'files': files,
            'custom_data': dict(self.custom_data) or None,
            'ros_distro': ROS_DISTRO,
        }}

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

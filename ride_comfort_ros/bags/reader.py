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
Every bag a user has, read as batches of raw messages per topic.

* **rosbag2 MCAP** (any chunk compression): the fast path, ``mcap_chunks`` (chunk index of
  a complete file, else the mcap library's sequential reader for a file cut short).
  rosbag2 **message** compression (each payload zstd) is undone here; **file**
  compression (``.mcap.zstd``) is streamed through zstd into the sequential reader.
* **rosbag2 sqlite3** (``.db3``, Humble's default) and **ROS 1** (``.bag``): rosbags'
  readers, one file at a time (a ``.db3.zstd`` is decompressed to a temporary file first,
  since sqlite needs one).
* **Split bags**: the files of ``metadata.yaml`` in its order; without it, every bag file
  of the directory in the order of its first message's log time.
* A damaged file is reported (file, last good log time) and reading goes on with the next
  file, so one bad file never hides the later good ones.

Batches carry their encoding: ``cdr`` (rosbag2) or ``ros1`` (ROS 1 serialisation).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
import re
import tempfile
from typing import Any, Iterator, Sequence

import yaml

from .mcap_chunks import ChunkCrcError, iter_mcap, read_summary
from ..errors import BagError

BATCH = 5000                 # messages per batch from the rosbags readers
ZSTD_MAGIC = b'\x28\xb5\x2f\xfd'   # the first bytes of a zstd frame
MCAP, SQLITE3, ROS1 = 'mcap', 'sqlite3', 'ros1'
# suffixes of bag files -> (storage, file-compressed)
SUFFIXES = {'.mcap': (MCAP, False), '.mcap.zstd': (MCAP, True), '.db3': (SQLITE3, False),
            '.db3.zstd': (SQLITE3, True), '.bag': (ROS1, False)}


@dataclass
class BagFile:
    """One storage file of a bag."""

    path: Path
    storage: str                      # mcap | sqlite3 | ros1
    file_compressed: bool = False
    message_compressed: bool = False


@dataclass
class BagMessages:
    """What a bag holds, read sequentially; ``warnings`` says what went wrong on the way."""

    path: Path
    files: list[BagFile]
    topics: dict[str, str] = field(default_factory=dict)      # topic -> msgtype
    warnings: list[str] = field(default_factory=list)
    truncated: bool = False
    summaries: dict[Path, Any] = field(default_factory=dict)  # MCAP file -> summary or None

    @property
    def formats(self) -> list[str]:
        """Storage (and compression) of each file, e.g. ``mcap``, ``sqlite3+message-zstd``."""
        return [f.storage + ('+file-zstd' if f.file_compressed else '')
                + ('+message-zstd' if f.message_compressed else '') for f in self.files]


def _suffix(path: Path) -> str | None:
    name = path.name.lower()
    for suffix in sorted(SUFFIXES, key=len, reverse=True):
        if name.endswith(suffix):
            return suffix
    return None


def _natural(path: Path) -> list:
    """Sort key: run_2 before run_10."""
    return [int(p) if p.isdigit() else p for p in re.split(r'(\d+)', path.name)]


def bag_files(path: str | Path) -> tuple[Path, list[BagFile], list[str]]:
    """Find the storage files of a bag (file or directory), in recording order, and warnings."""
    path = Path(path)
    warnings: list[str] = []
    if not path.exists():
        raise BagError(f'bag {path}: no such file or directory')
    if path.is_file():
        suffix = _suffix(path)
        if suffix is None:
            raise BagError(f'bag {path}: not a bag file (.mcap, .db3, .bag, optionally '
                           '.zstd) or a rosbag2 directory')
        storage, compressed = SUFFIXES[suffix]
        return path, [BagFile(path, storage, compressed)], warnings
    meta = path / 'metadata.yaml'
    if meta.is_file():
        return path, _from_metadata(path, meta), warnings
    found = [p for p in path.iterdir() if p.is_file() and _suffix(p) is not None]
    if not found:
        raise BagError(f'bag {path}: no metadata.yaml and no bag file (.mcap, .db3, .bag)')
    files = [BagFile(p, *SUFFIXES[str(_suffix(p))]) for p in found]
    starts = {f.path: _first_log_time(f) for f in files}
    files.sort(key=lambda f: (starts[f.path] is None, starts[f.path] or 0, _natural(f.path)))
    warnings.append(f'bag {path}: no metadata.yaml (recording not closed?); reading '
                    + ', '.join(f.path.name for f in files) + ' in the order of their first '
                    'message')
    return path, files, warnings


def _from_metadata(path: Path, meta: Path) -> list[BagFile]:
    try:
        info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
        storage = info.get('storage_identifier', MCAP)
        names = list(info.get('relative_file_paths', []))
        mode = str(info.get('compression_mode', '') or '').lower()
        fmt = str(info.get('compression_format', '') or '').lower()
    except (yaml.YAMLError, KeyError, TypeError, AttributeError, OSError):
        raise BagError(f'bag {path}: metadata.yaml is not rosbag2 metadata') from None
    if storage not in (MCAP, SQLITE3):
        raise BagError(f"bag {path}: storage '{storage}' is not supported (mcap, sqlite3)")
    if mode not in ('', 'none', 'file', 'message'):
        raise BagError(f"bag {path}: compression mode '{mode}' is not supported")
    if mode in ('file', 'message') and fmt != 'zstd':
        raise BagError(f"bag {path}: compression format '{fmt}' is not supported (zstd)")
    files = [BagFile(path / Path(name).name, storage, mode == 'file', mode == 'message')
             for name in names]
    missing = [f.path.name for f in files if not f.path.is_file()]
    if missing:
        raise BagError(f'bag {path}: file {missing[0]} listed in metadata.yaml is missing')
    return files


def _first_log_time(file: BagFile) -> int | None:
    """Log time of a file's first message (None: unreadable or empty)."""
    try:
        for _, _, times, _ in _iter_file(file, None, BagMessages(file.path, [file])):
            return times[0]
    except Exception:   # noqa: BLE001 - an unreadable file sorts last and is reported later
        return None
    return None


def open_bag(path: str | Path) -> BagMessages:
    """Locate the files of a bag and read its topic list where the files state it."""
    root, files, warnings = bag_files(path)
    bag = BagMessages(root, files, warnings=warnings)
    for file in files:
        if file.storage == MCAP and not file.file_compressed:
            try:
                with file.path.open('rb') as handle:
                    summary = read_summary(handle)
            except OSError:
                summary = None
            bag.summaries[file.path] = summary
            if summary is not None:
                for channel in summary.channels.values():
                    schema = summary.schemas.get(channel.schema_id)
                    bag.topics.setdefault(channel.topic, schema.name if schema else '')
        elif file.storage in (SQLITE3, ROS1) and not file.file_compressed:
            try:
                for topic, msgtype in _rosbags_topics(file).items():
                    bag.topics.setdefault(topic, msgtype)
            except Exception:   # noqa: BLE001 - damaged: reported when it is read
                pass
    return bag


def custom_data(bag: BagMessages, record: str = 'ride_comfort') -> dict[str, str]:
    """
    Return the bag's ``custom_data``: metadata.yaml's, else the MCAP ``record`` before data.

    A bag left by a kill (no metadata.yaml) still carries the record written at open: the
    first MCAP file is read record by record up to its first chunk or message.
    """
    meta = bag.path / 'metadata.yaml' if bag.path.is_dir() else None
    if meta is not None and meta.is_file():
        try:
            info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
            data = info.get('custom_data')
        except (yaml.YAMLError, KeyError, TypeError, AttributeError, OSError):
            data = None
        if isinstance(data, dict):
            return {str(k): str(v) for k, v in data.items()}
    mcaps = [f for f in bag.files if f.storage == MCAP and not f.file_compressed]
    if not mcaps:
        return {}
    from mcap.exceptions import McapError
    from mcap.records import Chunk, Message, Metadata
    from mcap.stream_reader import StreamReader
    found: dict[str, str] = {}
    try:
        with mcaps[0].path.open('rb') as handle:
            for item in StreamReader(handle, skip_magic=False, emit_chunks=True).records:
                if isinstance(item, (Chunk, Message)):
                    break
                if isinstance(item, Metadata) and item.name == record:
                    found = dict(item.metadata)
    except (McapError, OSError, ValueError, EOFError):
        pass              # an unreadable start: no provenance (the reader reports the file)
    return found


def iter_batches(bag: BagMessages, topics: Sequence[str] | None = None
                 ) -> Iterator[tuple[str, list[bytes], list[int], str]]:
    """
    (topic, payloads, log times, encoding) in recording order, file after file.

    A damaged file ends its own reading with ``bag.truncated`` set and a warning naming
    the file and the last good log time; the next file is read as usual.
    """
    wanted = set(topics) if topics is not None else None
    for file in bag.files:
        last: list[int | None] = [None]
        try:
            for topic, payloads, times, encoding in _iter_file(file, wanted, bag):
                last[0] = times[-1]
                yield topic, payloads, times, encoding
        except Exception as exc:   # noqa: BLE001 - any reader failure is a damaged file
            if isinstance(exc, (KeyboardInterrupt, MemoryError)):
                raise
            bag.truncated = True
            at = f'after log time {last[0] / 1e9:.6f} s' if last[0] is not None else \
                'before any message'
            later = ' (later files are still read)' if file is not bag.files[-1] else ''
            # our own finding says what it is; a library's exception text can be anything
            why = str(exc) if isinstance(exc, ChunkCrcError) else type(exc).__name__
            bag.warnings.append(f'bag file {file.path.name}: truncated or corrupt {at} '
                                f'({why}); kept the messages before it' + later)


def _zstd_stream(path: Path):
    """Open a file-compressed bag file as a readable stream (``zstandard``, as mcap uses)."""
    import zstandard
    return zstandard.ZstdDecompressor().stream_reader(path.open('rb'), closefd=True)


def _iter_file(file: BagFile, wanted: set[str] | None, bag: BagMessages):
    if file.storage == MCAP:
        if file.file_compressed:
            with _zstd_stream(file.path) as stream:
                batches = iter_mcap(stream, file.path, bag, wanted, seekable=False)
                yield from _decompressed(batches, file)
        else:
            with file.path.open('rb') as handle:
                yield from _decompressed(iter_mcap(handle, file.path, bag, wanted), file)
        return
    if file.file_compressed:
        with tempfile.TemporaryDirectory() as tmp:
            plain = Path(tmp) / file.path.name[:-len('.zstd')]
            with _zstd_stream(file.path) as src, plain.open('wb') as dst:
                while block := src.read(1 << 20):
                    dst.write(block)
            yield from _decompressed(_iter_rosbags(BagFile(plain, file.storage), wanted, bag),
                                     file)
        return
    yield from _decompressed(_iter_rosbags(file, wanted, bag), file)


def _decompressed(batches, file: BagFile):
    """
    Undo rosbag2 message compression (each payload a zstd frame with its size).

    Known from metadata.yaml, or, for a file read without it, from the zstd magic number
    that starts a compressed payload (a CDR payload starts 00 01 00 00). ``zstandard``'s
    one decompressor for all payloads: 9x faster here than a module-level
    ``zstd.decompress``, which sets one up per call.
    """
    import zstandard
    decompress = zstandard.ZstdDecompressor().decompress
    compressed = file.message_compressed
    for topic, payloads, times, encoding in batches:
        if not compressed and payloads and bytes(payloads[0][:4]) == ZSTD_MAGIC:
            compressed = file.message_compressed = True
        yield topic, ([decompress(p) for p in payloads] if compressed else payloads), times, \
            encoding


def _rosbags_reader(file: BagFile):
    if file.storage == ROS1:
        from rosbags.rosbag1 import Reader as Reader1
        return Reader1(file.path)
    from rosbags.rosbag2 import Reader as Reader2
    return Reader2(file.path)


def _rosbags_topics(file: BagFile) -> dict[str, str]:
    reader = _rosbags_reader(file)
    reader.open()
    try:
        return {c.topic: c.msgtype for c in reader.connections}
    finally:
        reader.close()


def _iter_rosbags(file: BagFile, wanted: set[str] | None, bag: BagMessages):
    """Batches of one sqlite3 or ROS 1 file through rosbags, in log-time order."""
    encoding = 'ros1' if file.storage == ROS1 else 'cdr'
    reader = _rosbags_reader(file)
    reader.open()
    try:
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for c in reader.connections:
            bag.topics.setdefault(c.topic, c.msgtype)
        if not connections:
            return
        groups: dict[str, tuple[list[bytes], list[int]]] = {}
        damage = None
        try:
            for connection, stamp, data in reader.messages(connections=connections):
                payloads, times = groups.setdefault(connection.topic, ([], []))
                payloads.append(data)
                times.append(stamp)
                if len(payloads) >= BATCH:
                    yield connection.topic, payloads, times, encoding
                    del groups[connection.topic]
        except Exception as exc:   # noqa: BLE001 - a damaged file, raised again below
            damage = exc
        # what was read before any damage is still delivered, then the damage reported
        for topic, (payloads, times) in groups.items():
            yield topic, payloads, times, encoding
        if damage is not None:
            raise damage
    finally:
        reader.close()

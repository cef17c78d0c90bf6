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

``rosbags.rosbag2.Writer(version=9, storage_plugin=MCAP)``, cdr encoding; such bags are
accepted by Jazzy's ``ros2 bag info`` / ``ros2 bag play``. The writer is a context manager
that closes the bag on any exit, so an error or Ctrl-C never loses what was already written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .errors import BagError

_TYPESTORES: dict[str, Any] = {}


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

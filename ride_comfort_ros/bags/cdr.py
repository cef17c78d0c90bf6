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
Batch CDR encoding/decoding of fixed-layout messages, with rosbags as the reference.

rosbags serialises one message per Python call (~1e5 msg/s here); a simulated run
produces 2000 IMU and track messages per simulated second, and a replay reads millions.
No library encodes or decodes a batch of same-layout messages at once, so this module does
that one thing: rosbags serialises a template message, the byte offsets of the numeric
fields are found by serialising it again with a sentinel in each field, and whole batches
are then written into / read out of those offsets with numpy. Every layout comes from
rosbags itself, so the bytes are rosbags' bytes (checked in test/test_bag.py).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, Sequence

import numpy as np

LITTLE_ENDIAN_CDR = b'\x00\x01\x00\x00'
_SENTINEL = {'f8': np.frombuffer(b'\x11' * 8, '<f8')[0],
             'i4': np.frombuffer(b'\x11' * 4, '<i4')[0],
             'u4': np.frombuffer(b'\x11' * 4, '<u4')[0],
             'i1': np.frombuffer(b'\x11', '<i1')[0]}


def replace_path(message: Any, path: str, value: Any) -> Any:
    """Copy a rosbags message with the dotted field ``path`` set to ``value``."""
    head, _, rest = path.partition('.')
    if rest:
        value = replace_path(getattr(message, head), rest, value)
    return dataclasses.replace(message, **{head: value})


class FixedLayoutCodec:
    """
    Encode/decode batches of one message type whose byte layout does not vary.

    ``fields`` maps a dotted path to its numpy dtype code and element count, e.g.
    ``{'header.stamp.sec': ('i4', 1), 'linear_acceleration.z': ('f8', 1),
    'position': ('f8', 4)}``. ``template`` gives every other field its value.
    """

    def __init__(self, typestore: Any, msgtype: str, template: Any,
                 fields: Mapping[str, tuple[str, int]]):
        self.msgtype = msgtype
        self.typestore = typestore
        self.fields = dict(fields)
        zeroed = template
        for path, (code, count) in self.fields.items():
            zeroed = replace_path(zeroed, path, self._value(code, count, 0))
        base = np.frombuffer(typestore.serialize_cdr(zeroed, msgtype), np.uint8)
        if bytes(base[:4]) != LITTLE_ENDIAN_CDR:
            raise ValueError(f'{msgtype}: template is not little-endian CDR')
        self.template = base.copy()
        self.offsets: dict[str, int] = {}
        for path, (code, count) in self.fields.items():
            marked = np.frombuffer(typestore.serialize_cdr(
                replace_path(zeroed, path, self._value(code, count, _SENTINEL[code])),
                msgtype), np.uint8)
            if len(marked) != len(base):
                raise ValueError(f'{msgtype}: field {path} changes the layout')
            changed = np.flatnonzero(marked != base)
            width = np.dtype(code).itemsize * count
            if len(changed) != width or changed[-1] - changed[0] + 1 != width:
                raise ValueError(f'{msgtype}: cannot locate field {path}')
            self.offsets[path] = int(changed[0])

    @staticmethod
    def _value(code: str, count: int, value: Any) -> Any:
        if count == 1:
            return float(value) if code == 'f8' else int(value)
        return np.full(count, value, dtype=np.dtype('<' + code))

    @property
    def size(self) -> int:
        return len(self.template)

    def encode(self, columns: Mapping[str, np.ndarray]) -> np.ndarray:
        """Rows of serialised messages, shape (n, size) uint8, one row per message."""
        n = len(next(iter(columns.values())))
        out = np.tile(self.template, (n, 1))
        for path, values in columns.items():
            code, count = self.fields[path]
            o = self.offsets[path]
            raw = np.ascontiguousarray(np.asarray(values).reshape(n, count), dtype='<' + code)
            out[:, o:o + raw.itemsize * count] = raw.view(np.uint8).reshape(n, -1)
        return out

    def decode(self, rows: np.ndarray, paths: Sequence[str] | None = None
               ) -> dict[str, np.ndarray]:
        """Numeric fields of (n, size) uint8 rows; arrays (n,) or (n, count)."""
        out = {}
        for path in paths or self.fields:
            code, count = self.fields[path]
            o = self.offsets[path]
            width = np.dtype(code).itemsize * count
            values = np.ascontiguousarray(rows[:, o:o + width]).view('<' + code)
            out[path] = values[:, 0] if count == 1 else values
        return out

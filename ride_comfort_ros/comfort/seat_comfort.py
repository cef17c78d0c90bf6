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
A seat's rolling N_VA, block by block, from its three sensors' ``BlockHistory``.

EN 12299's N_VA combines the P95 of the same 5-s blocks on the floor, the seat pan and the
backrest (``complete_method``). As N_MV rolls over the last ``evaluation_blocks`` valid
blocks of a point, the seat's value rolls over the last ``evaluation_blocks`` blocks valid
on all three sensors. ``SeatStream`` gives one ``SeatUpdate`` per block end once all three
sensors have closed it (the live node after each drain, ``ComfortOutputs`` per update:
the same rows, so the same numbers). A sensor that stops holds its seat's updates back (a
block it has not closed cannot be valid on all three); the end of the input releases them.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from .complete_method import n_va_of_rms
from .history import BlockHistory

ROLES = ('floor', 'seat', 'backrest')     # a seat's sensors: config keys, --seat, N_VA order


@dataclass(frozen=True)
class SeatUpdate:
    """A seat's rolling N_VA after the block ending at ``stamp_ns``."""

    seat: str
    stamp_ns: int               # end of the block just closed on all three sensors
    n_va: float                 # EN 12299 N_VA over the window; NaN before a common block
    a_zp95_floor: float         # m/s^2, the four P95 N_VA is made of
    a_ya95: float
    a_za95: float
    a_xd95: float
    valid_blocks: int           # blocks valid on all three sensors in the window
    warming_up: bool            # fewer than evaluation_blocks of them


class SeatStream:
    """
    One seat's rolling N_VA over its floor, seat pan and backrest histories.

    ``add(upto_ns)`` after blocks closed (``upto_ns``: only the blocks ending by then, as a
    bag's writer replays a finished record; None: every block so far) and ``finish()`` at
    the end of the input return the updates now due, in stamp order.
    """

    def __init__(self, seat: str, floor: BlockHistory, pan: BlockHistory,
                 backrest: BlockHistory):
        self.seat = seat
        self.histories = (floor, pan, backrest)
        self.evaluation_blocks = floor.evaluation_blocks
        self._seen = [0, 0, 0]                          # rows taken per sensor
        # per sensor, the rms (3,) of its valid blocks not yet combined, by block end
        self._valid: list[dict[int, np.ndarray]] = [{}, {}, {}]
        self._open: set[int] = set()                    # block ends not yet given
        self._window: deque[tuple[float, float, float, float]] = \
            deque(maxlen=self.evaluation_blocks)

    def add(self, upto_ns: int | None = None) -> list[SeatUpdate]:
        """Take the blocks closed (by ``upto_ns``); return the updates all three closed."""
        self._take(upto_ns)
        if not all(self._seen):
            return []
        # the block ends every sensor has reached: what is still open there never comes
        reached = min(int(h.rows['end_ns'][n - 1]) for h, n in zip(self.histories, self._seen))
        return self._release(reached)

    def finish(self) -> list[SeatUpdate]:
        """End of input: every block closed on any sensor gives its update."""
        self._take(None)
        return self._release(max(self._open)) if self._open else []

    def _take(self, upto_ns: int | None) -> None:
        for i, history in enumerate(self.histories):
            rows = history.rows
            seen = self._seen[i]
            stop = len(rows)
            if upto_ns is not None:
                # blocks close in stamp order on a timeline: step on from the last seen
                ends = rows['end_ns']
                stop = seen
                while stop < len(ends) and ends[stop] <= upto_ns:
                    stop += 1
            new = rows[seen:stop]
            valid = new[new['valid']]
            self._valid[i].update(zip(valid['end_ns'].tolist(), valid['rms']))
            self._open.update(new['end_ns'].tolist())
            self._seen[i] = stop

    def _release(self, reached_ns: int) -> list[SeatUpdate]:
        out = []
        for end in sorted(e for e in self._open if e <= reached_ns):
            floor, pan, back = (valid.pop(end, None) for valid in self._valid)
            if floor is not None and pan is not None and back is not None:
                # N_VA's columns, as seat_blocks orders them
                self._window.append((floor[2], pan[1], pan[2], back[0]))
            self._open.discard(end)
            values = n_va_of_rms(np.array(self._window))
            out.append(SeatUpdate(
                self.seat, end, values['n_va'], values['a_zp95_floor'], values['a_ya95'],
                values['a_za95'], values['a_xd95'], values['valid_blocks'],
                values['valid_blocks'] < self.evaluation_blocks))
        return out


def seat_streams(roles: dict[str, dict[str, str]],
                 histories: dict[str, BlockHistory]) -> dict[str, SeatStream]:
    """
    Return a ``SeatStream`` per seat whose three points are all in ``histories``.

    ``roles``: seat name -> floor / seat / backrest -> its point (``SeatPoints.roles``).
    """
    return {name: SeatStream(name, *(histories[p[r]] for r in ROLES))
            for name, p in roles.items() if all(p.get(r) in histories for r in ROLES)}

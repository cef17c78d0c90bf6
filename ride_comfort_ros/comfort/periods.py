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
The evaluation periods as they close, while the blocks come: the live node's and the bags'.

``BlockHistory.periods`` gives every period of a finished record; ``PeriodStream`` gives
the same values (the same rows through the same ``values_of_rows``, so bit for bit) one
period at a time, as soon as it is closed: when a point's block at (or past) the period's
end closes, or at the end of the input for the last, partial one. The grid starts at the
record's first valid block, shared by every point, as ``conclude`` takes it. A stream only
knows the blocks so far, so it takes the earliest first valid block seen and keeps it
once a period has closed: a point whose first valid block comes more than a whole period
after another point's earlier one would be gridded differently offline (not met in
practice: the points of one car are read together).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .history import BlockHistory, values_of_rows


@dataclass(frozen=True)
class PeriodValues:
    """One point's values over one closed evaluation period (a ``BlockHistory.periods`` item)."""

    point: str
    start_ns: int         # the period's start (ns): on the grid from the origin
    end_ns: int           # end of its last closed block (ns): start + 5 min unless cut short
    values: dict          # period_start, period_end (ns) and every method (values_of_rows)


class PeriodStream:
    """
    Closed evaluation periods of several points' ``BlockHistory``: one message per period.

    ``add(point, upto_ns)`` after the point's blocks up to ``upto_ns`` (None: all) closed;
    ``finish()`` at the end of the input. Both return the messages now complete, each a
    list of ``PeriodValues`` of one period (the points that closed it, in point order). A
    period waits for a point that is inside it (its newest block ends after the period's
    start), as ``BlockCollator`` waits for a block, but no longer than until a point that
    closed it is a whole period further: a point that stops or lags does not hold the others
    back, its values follow in a message of their own; each (period, point) comes once.
    """

    def __init__(self, histories: dict[str, BlockHistory]):
        self.histories = dict(histories)
        self.points = list(self.histories)
        first = next(iter(self.histories.values()))
        self.block_ns = first.block_ns
        self.period_ns = first.evaluation_blocks * first.block_ns
        self._seen = dict.fromkeys(self.points, 0)      # rows a point has closed so far
        self._done = dict.fromkeys(self.points, 0)      # rows in periods already given
        self._origin: int | None = None                 # fixed once a period closed
        self._first: dict[str, int | None] = dict.fromkeys(self.points)   # first valid start
        self._looked = dict.fromkeys(self.points, 0)    # rows searched for it
        self._pending: dict[int, dict[str, PeriodValues]] = {}     # start -> point -> values

    def origin(self) -> int | None:
        """Return where the periods start (ns): the earliest first valid block seen."""
        if self._origin is not None:
            return self._origin
        for point, history in self.histories.items():
            if self._first[point] is None:      # only the rows not looked at yet
                rows = history.rows[self._looked[point]:self._seen[point]]
                valid = np.flatnonzero(rows['valid'])
                if len(valid):
                    self._first[point] = int(rows['end_ns'][valid[0]]) - self.block_ns
                self._looked[point] = self._seen[point]
        starts = [f for f in self._first.values() if f is not None]
        return min(starts) if starts else None

    def add(self, point: str, upto_ns: int | None = None) -> list[list[PeriodValues]]:
        """Take ``point``'s blocks that end by ``upto_ns``; return the messages now complete."""
        ends = self.histories[point].rows['end_ns']
        seen = len(ends)
        if upto_ns is not None:
            # blocks close in stamp order on a timeline, so the ends are sorted: step on
            # from the last seen (a search of the rest of a replay's whole history at every
            # update, a strided copy each, took 2.6 s for a day of three points)
            seen = self._seen[point]
            while seen < len(ends) and ends[seen] <= upto_ns:
                seen += 1
        self._seen[point] = max(self._seen[point], seen)
        self._hold(self._closed(point, final=False))
        return self._released(final=False)

    def finish(self) -> list[list[PeriodValues]]:
        """End of input: every point's open period closes (cut short); return the rest."""
        for point in self.points:
            self._seen[point] = len(self.histories[point].rows)
            self._hold(self._closed(point, final=True))
        return self._released(final=True)

    def _closed(self, point: str, final: bool) -> list[PeriodValues]:
        """Return the periods of ``point`` its blocks so far close (every one when ``final``)."""
        origin = self.origin()
        if origin is None:
            return []
        done = self._done[point]
        rows = self.histories[point].rows[done:self._seen[point]]
        # blocks begun before the origin (the filters' settling) belong to no period
        skip = int(np.searchsorted(rows['end_ns'], origin + self.block_ns))
        rows = rows[skip:]
        if not len(rows):
            return []
        ends = rows['end_ns']
        newest = int(ends[-1])
        first = (int(ends[0]) - self.block_ns - origin) // self.period_ns
        if not final and newest < origin + (first + 1) * self.period_ns:
            return []           # the usual case: the open period's end block still to come
        index = (ends - self.block_ns - origin) // self.period_ns
        starts = np.concatenate([[0], np.flatnonzero(np.diff(index)) + 1])
        out = []
        for lo, hi in zip(starts, np.append(starts[1:], len(rows))):
            begin = origin + int(index[lo]) * self.period_ns
            if not final and newest < begin + self.period_ns:
                break           # its block at the period's end has not closed yet
            part = rows[lo:hi]
            end = int(part['end_ns'][-1])
            out.append(PeriodValues(point, begin, end, {'period_start': begin, 'period_end': end,
                                                        **values_of_rows(part)}))
            self._done[point] = done + skip + int(hi)
        if out:
            self._origin = origin       # a period given: its grid stays
        return out

    def _hold(self, periods: list[PeriodValues]) -> None:
        for p in periods:
            self._pending.setdefault(p.start_ns, {})[p.point] = p

    def _newest(self, point: str) -> int | None:
        """End (ns) of the newest block ``point`` has closed; None before its first."""
        seen = self._seen[point]
        return int(self.histories[point].rows['end_ns'][seen - 1]) if seen else None

    def _ready(self, start: int, got: dict[str, PeriodValues]) -> bool:
        end = start + self.period_ns
        if max(self._newest(p) or 0 for p in got) >= end + self.period_ns:
            return True         # a point that closed it is a period further: wait no more
        for q in self.points:
            newest = self._newest(q)
            if q not in got and newest is not None and start < newest < end:
                return False    # inside the period, its end block still to close: it comes
        return True

    def _released(self, final: bool) -> list[list[PeriodValues]]:
        out = []
        for start in sorted(self._pending):
            got = self._pending[start]
            if final or self._ready(start, got):
                out.append([got[p] for p in self.points if p in got])
                del self._pending[start]
        return out


def message_stamp(periods: list[PeriodValues]) -> int:
    """Return a period message's stamp (ns): the end of the last block closed in it."""
    return max(p.end_ns for p in periods)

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
Screening, the first stage of intake: which samples of one point's stream are used at all.

A sample is dropped when a value is not finite, or when its stamp is not after every
earlier one (``duplicate`` if equal to the newest, else ``out_of_order``): the resampler
needs increasing stamps, and a late sample cannot be put back in the past. Each run of
dropped samples is one incident, reported when the run ends, with its count; runs carry
over chunk boundaries, so the incidents do not depend on the chunking. The caller excludes
the blocks the dropped samples' stamps fall in (``screen`` returns them).
"""

from __future__ import annotations

import numpy as np

from .results import DataIncident
from .sampling import NS

EARLIEST = np.iinfo(np.int64).min


class Screening:
    """``screen`` a chunk: the mask of samples to use, the incidents, the stamps to exclude."""

    def __init__(self, point: str):
        self.point = point
        self._open_runs: dict[str, list] = {}      # bad-sample run -> [kind, stamp, after, n]
        self.new_timeline()

    def new_timeline(self) -> None:
        """Forget the stamps seen (a time jump); open runs of non-finite samples go on."""
        self.screened: int | None = None           # last sample accepted by screening
        self.dropped = np.zeros(0, np.int64)       # stamps of dropped non-finite samples

    def newest_before(self, stamps: np.ndarray, finite: np.ndarray) -> np.ndarray:
        """Return the newest finite sample's stamp before each sample (earlier chunks too)."""
        start = self.screened if self.screened is not None else EARLIEST
        ahead = np.where(finite, stamps, EARLIEST)
        return np.maximum.accumulate(np.concatenate([[start], ahead]))[:-1]

    def screen(self, stamps: np.ndarray, finite: np.ndarray, running: np.ndarray,
               late: np.ndarray, passed: int | None,
               incidents: list) -> tuple[np.ndarray, list[np.ndarray]]:
        """
        Return the mask of samples to use and the stamps whose blocks are to be excluded.

        ``running`` is ``newest_before``; ``late`` the finite samples not after it;
        ``passed`` the last stamp the rest of the chain has run (None: none yet).
        """
        bad = ~finite
        ended: list[tuple[int, DataIncident]] = []      # (where the run ended, incident)
        self._count_runs('non_finite', bad, stamps, None, ended)
        # keep the dropped stamps the chain has not passed yet (samples may wait for a
        # measurement): the holes they leave are that incident, not gaps
        kept = self.dropped[self.dropped >= passed] if passed is not None else self.dropped
        self.dropped = np.sort(np.concatenate([kept, stamps[bad]]))
        self._count_runs('late', late, stamps, running, ended)
        # in the order the runs ended, as they would be reported sample by sample
        incidents.extend(i for _, i in sorted(ended, key=lambda e: e[0]))
        good = ~bad & ~late
        if good.any():
            self.screened = int(stamps[good][-1])
        return good, [stamps[bad], running[late]]

    def explained(self, previous: np.ndarray, stamps: np.ndarray) -> np.ndarray:
        """Mask of steps ``previous -> stamps`` with a dropped non-finite sample inside."""
        if not len(self.dropped):
            return np.zeros(len(stamps), bool)
        i = np.searchsorted(self.dropped, previous, side='right')
        return (i < len(self.dropped)) & \
            (self.dropped[np.minimum(i, len(self.dropped) - 1)] < stamps)

    def take_late_run(self) -> int:
        """End the open run of late samples without a report (a jump); return its count."""
        run = self._open_runs.pop('late', None)
        return run[3] if run else 0

    def finish(self) -> list[DataIncident]:
        """Report the runs of dropped samples still open (end of data)."""
        return [self._incident(self._open_runs.pop(key)) for key in list(self._open_runs)]

    def _count_runs(self, key: str, mask: np.ndarray, stamps: np.ndarray,
                    running: np.ndarray | None, incidents: list) -> None:
        """One incident per run of dropped samples, reported when the run ends."""
        open_run = self._open_runs.get(key)
        edges = np.flatnonzero(np.diff(np.concatenate([[open_run is not None], mask])
                                       .astype(np.int8)))
        bounds = [0, *edges.tolist(), len(mask)]
        for lo, hi in zip(bounds[:-1], bounds[1:]):
            if lo == hi:
                continue
            if mask[lo]:
                if open_run is None:            # a run starts here
                    kind = key if running is None else \
                        'duplicate' if stamps[lo] == running[lo] else 'out_of_order'
                    after = None if running is None else int(running[lo])
                    open_run = self._open_runs[key] = [kind, int(stamps[lo]), after, 0]
                open_run[3] += hi - lo
            elif open_run is not None:          # ... and ends here
                incidents.append((lo, self._incident(self._open_runs.pop(key))))
                open_run = None

    def _incident(self, run: list) -> DataIncident:
        kind, stamp, after, count = run
        if kind == 'non_finite':
            return DataIncident(self.point, kind, stamp, f'{count} NaN/inf sample(s) dropped')
        return DataIncident(self.point, kind, stamp, f'{count} sample(s) not after the '
                            f'previous stamp ({after / NS:.6f} s) dropped')

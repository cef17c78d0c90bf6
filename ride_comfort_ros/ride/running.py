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
Which rule says the vehicle ran (``--running auto|speed|all``), and what it excluded.

* ``all``: every block counts (no judge), as before the rule existed.
* ``speed``: the speed rule (``speed``); a recording without a speed source is refused.
* ``auto`` (default): the speed rule where the recording has a speed (a speed topic, or
  GNSS fixes), else the vibration rule (``comfort.standstill``), said in a warning. A speed
  topic without a single usable sample falls back to the vibration rule at the end.

``running_summary`` gives the JSON contract's ``running`` object: the rule, the sources,
the seconds judged running and excluded (per reason, with the intervals), and N_MV per
speed class (EN 12299's evaluation by speed: classes of ``SPEED_CLASS_KMH``).
"""

from __future__ import annotations

import math

import numpy as np

from .located import RideTrack
from .speed import SpeedJudge
from ..comfort.history import comfort_of_blocks
from ..comfort.standstill import (EXCLUSIONS, intervals, QUIET_FACTOR, QUIET_SECONDS,
                                  RUNNING, RUNNING_FACTOR, VibrationRule)

NS = 1_000_000_000
MODES = ('auto', 'speed', 'all')
SPEED_CLASS_KMH = 20.0          # km/h: the width of a speed class


class AutoJudge:
    """The speed rule while the speed has samples; the vibration rule if it never has."""

    @property
    def wants_levels(self) -> bool:
        """Take the blocks' levels only while no speed sample has come (they cost time)."""
        return not len(self.speed.series)

    def __init__(self, speed: SpeedJudge):
        self.speed = speed
        self.vibration = VibrationRule()

    @property
    def rule(self) -> str:
        return 'speed' if len(self.speed.series) else 'vibration'

    def seen(self, stamp_ns: int) -> None:
        self.speed.seen(stamp_ns)

    def end(self) -> None:
        self.speed.end()

    def levels(self, point: str, end_ns: int, levels: np.ndarray) -> None:
        # given only while ``wants_levels``: no speed sample yet, it may never come
        self.vibration.levels(point, end_ns, levels)

    def verdict(self, start_ns: int, end_ns: int, final: bool) -> int | None:
        if len(self.speed.series):
            return self.speed.verdict(start_ns, end_ns, final)
        return self.vibration.verdict(start_ns, end_ns, final)


FIRST_SPEED_WAIT = 60.0         # s of data live for a first speed sample (a GNSS cold start)


class LiveJudge:
    """
    The live node's judge: the speed rule, once its source has given a sample.

    Live there is no whole record for the vibration rule. In ``auto`` mode a block counts
    at once while no speed or GNSS topic is on the graph (``sources`` 0: the node says so
    in its diagnostics); once one is subscribed to but has not spoken yet, a block waits up
    to ``FIRST_SPEED_WAIT`` s of data for its first sample (a receiver's cold start takes
    ~30 s), then counts. ``counted_without_speed`` says how many counted so. In ``speed``
    mode a block without speed is ``NO_SPEED``.
    """

    wants_levels = False

    def __init__(self, speed: SpeedJudge, mode: str):
        self.speed = speed
        self.mode = mode
        self.wait_ns = int(FIRST_SPEED_WAIT * NS)
        self.counted_without_speed = 0
        self.sources = 0                # speed or GNSS topics subscribed to

    def seen(self, stamp_ns: int) -> None:
        self.speed.seen(stamp_ns)

    def levels(self, point: str, end_ns: int, levels: np.ndarray) -> None:
        """Not used: live judges by the speed."""

    def verdict(self, start_ns: int, end_ns: int, final: bool) -> int | None:
        if len(self.speed.series) or self.mode == 'speed':
            return self.speed.verdict(start_ns, end_ns, final)
        data = self.speed.data_ns
        if final or not self.sources or (data is not None and data >= end_ns + self.wait_ns):
            self.counted_without_speed += 1
            return RUNNING
        return None


def make_judge(mode: str, track: RideTrack | None, has_source: bool, min_speed: float):
    """Return the judge of ``mode`` (None for ``all``; the rule it applied: ``rule_of``)."""
    if mode == 'all':
        return None
    if not has_source or track is None:
        return VibrationRule()
    speed = SpeedJudge(track, min_speed)
    return speed if mode == 'speed' else AutoJudge(speed)


def end_of_input(judge) -> None:
    """Tell a judge that no more speed will come (the recording is read)."""
    if isinstance(judge, (AutoJudge, SpeedJudge)):
        judge.end()


def rule_of(judge) -> str:
    """Return the rule a judge applied: 'all', 'speed' or 'vibration'."""
    if judge is None:
        return 'all'
    if isinstance(judge, AutoJudge):
        return judge.rule
    if isinstance(judge, LiveJudge):
        return 'speed' if len(judge.speed.series) else 'all'
    return 'vibration' if isinstance(judge, VibrationRule) else 'speed'


VIBRATION_RULE = (f'the weighted level of the three axes within {QUIET_FACTOR:g}x the '
                  f"record's quietest second for at least {QUIET_SECONDS} s of a block, "
                  f'while its median second is at least {RUNNING_FACTOR:g}x that')


def running_summary(histories: dict, block_ns: int, rule: str, track: RideTrack | None,
                    origin_ns: int | None, min_speed: float,
                    speed_class_kmh: float = SPEED_CLASS_KMH) -> dict:
    """
    Return the ``running`` object: what the rule judged, over every point's blocks.

    Seconds are of the vehicle, not of a point: a block end excluded on any point is
    excluded (the judge's verdict is the vehicle's, so the points agree where their data
    were good). ``origin_ns`` (the record's first stamp) gives the intervals' seconds.
    """
    rows = [h.rows for h in histories.values()]
    ends = np.unique(np.concatenate([r['end_ns'] for r in rows])) if rows else \
        np.array([], np.int64)
    running_ends = np.unique(np.concatenate([r['end_ns'][r['valid']] for r in rows])) \
        if rows else ends
    seconds = block_ns / NS
    origin = origin_ns if origin_ns is not None else (int(ends[0]) - block_ns if len(ends)
                                                      else 0)
    excluded: dict[str, dict] = {}
    total = 0.0
    for code, name in EXCLUSIONS.items():
        hit = np.unique(np.concatenate([r['end_ns'][r['excluded'] == code] for r in rows])) \
            if rows else ends
        if len(hit):
            spans = intervals(hit - block_ns, hit)
            total += len(hit) * seconds
            excluded[name] = {
                'seconds': float(len(hit) * seconds),
                'intervals': [{'start_ns': int(s), 'end_ns': int(e),
                               'start_s': (s - origin) / NS, 'end_s': (e - origin) / NS}
                              for s, e in spans]}
    return {'rule': rule, 'min_speed_kmh': 3.6 * min_speed,
            'running_seconds': float(len(running_ends) * seconds),
            'excluded_seconds': float(total),
            'excluded': excluded,
            'speed_classes': speed_classes(histories, block_ns, track, speed_class_kmh)}


def speed_classes(histories: dict, block_ns: int, track: RideTrack | None,
                  width_kmh: float = SPEED_CLASS_KMH) -> list[dict]:
    """N_MV (EN 12299, 3 axes) per point over the valid blocks of each speed class."""
    if track is None or not len(track.speed):
        return []
    per_point = {}
    for point, history in histories.items():
        rows = history.rows[history.rows['valid']]
        speed = track.mean_speed_kmh(rows['end_ns'] - block_ns, rows['end_ns'])
        per_point[point] = (rows, speed)
    known = np.concatenate([s[np.isfinite(s)] for _, s in per_point.values()])
    if not len(known):
        return []
    out = []
    for k in range(int(known.min() // width_kmh), int(known.max() // width_kmh) + 1):
        lo, hi = k * width_kmh, (k + 1) * width_kmh
        values = {}
        for point, (rows, speed) in per_point.items():
            inside = (speed >= lo) & (speed < hi)
            values[point] = comfort_of_blocks(rows['rms'][inside])
        blocks = {p: v['valid_blocks'] for p, v in values.items()}
        if not any(blocks.values()):
            continue
        out.append({'from_kmh': lo, 'to_kmh': hi, 'valid_blocks': blocks,
                    'n_mv_en12299': {p: _num(v['n_mv_en12299']) for p, v in values.items()}})
    return out


def _num(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def describe(summary: dict) -> list[str]:
    """Return the lines that say what was excluded (the text output and the warnings)."""
    lines = []
    for name, e in summary['excluded'].items():
        spans = ', '.join(f"{i['start_s']:.0f}-{i['end_s']:.0f} s" for i in e['intervals'][:8])
        more = f', ... ({len(e["intervals"]) - 8} more)' if len(e['intervals']) > 8 else ''
        lines.append(f"excluded: {name} {e['seconds']:.0f} s in {len(e['intervals'])} "
                     f"interval{'s' if len(e['intervals']) != 1 else ''}: {spans}{more}")
    return lines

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
Live against offline, block for block (issue 19): one comparison for test_live and the bench.

Live: every ``<point>/block_rms`` the estimator node published on ``/comfort/n_mv``, as the
run recorded it, keyed by the message's header stamp. Offline: ``comfort_series.csv`` of
``ride-comfort replay BAG --out DIR`` on the same bag, keyed by its stamp. A block rms is
the one number of a block alone (N_MV is a window over 60 blocks), so a value under the
wrong stamp shows at once.
"""

import csv
from dataclasses import dataclass, field
import math
from pathlib import Path
import subprocess
import sys

CLI = [sys.executable, '-m', 'ride_comfort_ros.cli']
TOLERANCE = 1e-4    # relative: the issue's; the CSV's 6 decimals of ~0.1 m/s^2 are 1e-5


@dataclass
class Comparison:
    """What live and offline agree on; the lists hold (stamp ms, point) keys."""

    offline_valid: int = 0                 # finite blocks replay found
    live: int = 0                          # block values the node published
    twice: list = field(default_factory=list)       # published more than once
    missing: list = field(default_factory=list)     # valid offline, never published live
    unknown: list = field(default_factory=list)     # published live, no such block offline
    differ: list = field(default_factory=list)      # (key, live, offline) beyond TOLERANCE
    worst: float = 0.0                     # largest relative difference of the finite pairs

    @property
    def equal(self) -> bool:
        return not (self.twice or self.missing or self.unknown or self.differ)

    def line(self) -> str:
        return (f'{self.offline_valid} valid offline, {self.live} live: {len(self.twice)} '
                f'twice, {len(self.missing)} missing, {len(self.unknown)} unknown, '
                f'{len(self.differ)} differ (worst {self.worst:.1e})')


def live_blocks(bag: Path) -> list[tuple[tuple[int, str], float]]:
    """((stamp ms, point), block rms) of every /comfort/n_mv entry, in log-time order."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    out = []
    with Reader(bag) as reader:
        connections = [c for c in reader.connections if c.topic == '/comfort/n_mv']
        for connection, _, data in reader.messages(connections):
            m = store.deserialize_cdr(data, connection.msgtype)
            stamp_ms = round((m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec) / 1e6)
            for name, value in zip(m.name, m.position):
                point, _, quantity = name.partition('/')
                if quantity == 'block_rms':
                    out.append(((stamp_ms, point), float(value)))
    return out


def offline_blocks(bag: Path, out: Path) -> dict[tuple[int, str], float]:
    """(stamp ms, point) -> block rms from ``replay BAG --out OUT`` (NaN: excluded)."""
    subprocess.run(CLI + ['replay', str(bag), '--out', str(out)], check=True,
                   capture_output=True, timeout=300)
    with (out / 'comfort_series.csv').open() as f:
        return {(round(float(r['stamp_s']) * 1000), r['point']): float(r['block_rms_weighted'])
                for r in csv.DictReader(f)}


def compare(live: list, offline: dict) -> Comparison:
    """Compare ``live_blocks`` with ``offline_blocks``."""
    c = Comparison(offline_valid=sum(math.isfinite(v) for v in offline.values()),
                   live=len(live))
    seen = set()
    for key, value in live:
        if key in seen:
            c.twice.append(key)
        seen.add(key)
        if key not in offline:
            c.unknown.append(key)
            continue
        expected = offline[key]
        if math.isnan(value) and math.isnan(expected):
            continue
        difference = abs(value - expected) / abs(expected) if expected else abs(value)
        if not difference <= TOLERANCE:          # NaN against a number too
            c.differ.append((key, value, expected))
        elif math.isfinite(difference):
            c.worst = max(c.worst, difference)
    c.missing = sorted(k for k, v in offline.items() if math.isfinite(v) and k not in seen)
    return c


def run_and_compare(tmp: Path, factor: float, duration: float, speed: float = 250.0
                    ) -> tuple[Comparison, subprocess.CompletedProcess]:
    """``ride-comfort run`` at ``factor`` into ``tmp``/run, then compare with its replay."""
    bag = tmp / f'run_{factor:g}'
    done = subprocess.run(CLI + ['run', '--speed', f'{speed:g}', '--duration', f'{duration:g}',
                                 '--rate-factor', f'{factor:g}', '--out', str(bag)],
                          capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        return Comparison(), done
    return compare(live_blocks(bag), offline_blocks(bag, tmp / f'replay_{factor:g}')), done

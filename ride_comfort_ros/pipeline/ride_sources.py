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
Which topics of a recording tell the vehicle's speed and position, and reading them.

``choose`` picks, per kind, the configured topic or (``auto``) one by type: the speed from
a twist (``TwistStamped``, ``TwistWithCovarianceStamped``: the package's
``/vehicle/speed``, nmea_navsat_driver's ``vel``), else ``nav_msgs/Odometry``; positions
from a ``NavSatFix``. Among several of one kind the package's own name wins, else the first
by name (and the choice is reported, with the others). ``none`` reads no such topic.
"""

from __future__ import annotations

from ..errors import BagError
from ..interface.messages import MotionDecoder
from ..interface.topics import GNSS_TOPIC, NAVSAT_TYPE, resolve, SPEED_TOPIC, SPEED_TYPES
from ..ride.located import RideTrack


def choose(topics: dict[str, str], speed_topic: str = 'auto', gnss_topic: str = 'auto',
           where: str = 'the bag') -> dict[str, dict]:
    """
    Return {'speed': {...}, 'gnss': {...}} of the chosen sources (a kind absent: none).

    Each is {'topic', 'type', 'others'}; a configured topic that is missing or of another
    type is refused (``BagError``, one line).
    """
    chosen = {}
    for kind, wanted, types, default in (('speed', speed_topic, SPEED_TYPES, SPEED_TOPIC),
                                         ('gnss', gnss_topic, (NAVSAT_TYPE,), GNSS_TOPIC)):
        if wanted == 'none':
            continue
        if wanted != 'auto':
            name = resolve(wanted)
            if name not in topics:
                raise BagError(f'{where}: the {kind} topic {name} is not in it '
                               f"(topics: {', '.join(sorted(topics)) or 'none'})")
            if topics[name] not in types:
                raise BagError(f'{where}: the {kind} topic {name} is {topics[name]}, not '
                               f"{' or '.join(types)}")
            chosen[kind] = {'topic': name, 'type': topics[name], 'others': []}
            continue
        for typename in types:          # in order of preference
            found = sorted(t for t, ty in topics.items() if ty == typename)
            if found:
                pick = default if default in found else found[0]
                chosen[kind] = {'topic': pick, 'type': typename,
                                'others': [t for t in found if t != pick]}
                break
    return chosen


def feed(track: RideTrack, kind: str, decoder: MotionDecoder, payloads: list[bytes],
         encoding: str = 'cdr') -> list[str]:
    """Decode a source's messages into ``track`` (``kind``: speed or gnss); the problems."""
    stamps, columns, good, problems = decoder.decode(payloads, encoding)
    if kind == 'speed':
        track.add_speed(stamps[good], columns['speed'][good])
    else:
        track.add_fixes(stamps[good], columns['latitude'][good], columns['longitude'][good],
                        columns['status.status'][good])
    return problems


class RideReader:
    """Decodes the chosen sources' messages into a ``RideTrack``; the problems met."""

    def __init__(self, sources: dict[str, dict]):
        self.sources = sources
        self.track = RideTrack() if sources else None
        self._decoders = {s['topic']: (kind, MotionDecoder(s['topic'], s['type']))
                          for kind, s in sources.items()}
        self.problems: list[str] = []

    @property
    def topics(self) -> list[str]:
        return list(self._decoders)

    def add(self, topic: str, payloads: list[bytes], encoding: str) -> None:
        """Take one batch of a source topic's messages."""
        assert self.track is not None, 'a source topic has a track'
        kind, decoder = self._decoders[topic]
        self.problems += feed(self.track, kind, decoder, payloads, encoding)

    def finish(self) -> None:
        if self.track is not None:
            self.track.finish()

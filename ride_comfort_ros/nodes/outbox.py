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
The estimator's comfort messages, paced: at most one per topic every PACE s.

Right after the 120-s auto-mounting window the estimator closes every block of that window
at once (24 of 5 s): published in one go on reliable KEEP_LAST publishers, a subscriber
with the default depth of 10 kept 11 of 23 (its history overflows before its executor
takes them). Here a topic with nothing waiting is published at once (the steady state: a
block's value ~30 ms after its data, as before); what comes beside waits and goes one per
PACE s, a pace any executor keeps up with (1 ms per message, 20 ms apart).

No ROS: the node hands it its publishers and arms a timer while ``pending``.
"""

from __future__ import annotations

from collections import deque
from typing import Any

PACE = 0.02     # s between two messages of one topic while a burst is being released


class Outbox:
    """Per publisher, the serialised messages still to send, oldest first."""

    def __init__(self):
        self._queues: dict[int, tuple[Any, deque]] = {}     # id -> (publisher, its queue)

    def add(self, publisher, data: bytes) -> None:
        self._queues.setdefault(id(publisher), (publisher, deque()))[1].append(data)

    def send(self) -> bool:
        """Publish the oldest message of each topic; return whether more are waiting."""
        for publisher, queue in self._queues.values():
            if queue:
                publisher.publish(queue.popleft())
        return self.pending

    @property
    def pending(self) -> bool:
        return any(queue for _, queue in self._queues.values())

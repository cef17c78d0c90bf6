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

"""BlockCollator (issue 19): every (stamp, point) block once, under its own stamp."""

import random

from ride_comfort_ros.comfort.estimator import BlockCollator, ComfortUpdate

NS = 1_000_000_000
POINTS = ['centre', 'front', 'rear']
B = 1000 * NS


def update(point, stamp):
    # the value names its block: a value under another stamp is seen at once
    return ComfortUpdate(point, stamp, stamp / NS, 1.0, 1.0, False, 1)


def published(messages):
    """(message stamp, update stamp, point, value) of every update in the messages."""
    return [(s, u.stamp_ns, u.point, u.block_rms) for s, block in messages for u in block]


def test_a_point_more_than_a_block_late_follows_under_its_own_stamp():
    # the F = 16 case of issue 19: rear's blocks 1055..1065 arrive one drain late. They
    # used to go out in the next message, under its stamp (1060 carried rear's 1055)
    c = BlockCollator(POINTS, 5.0)
    out = c.add([update(p, B + 50 * NS) for p in POINTS])
    for k in (55, 60, 65):
        out += c.add([update(p, B + k * NS) for p in ('centre', 'front')])
        out += c.add([update(p, B + (k + 5) * NS) for p in ('centre', 'front')])
        out += c.add([update('rear', B + k * NS)])
    out += c.add([update(p, B + 75 * NS) for p in POINTS]) + c.flush()
    rows = published(out)
    assert all(s == stamp for s, stamp, _, _ in rows)            # never another stamp
    assert all(v == stamp / NS for _, stamp, _, v in rows)
    keys = [(stamp, p) for _, stamp, p, _ in rows]
    assert len(keys) == len(set(keys))                           # none twice
    expected = {(B + k * NS, p) for k in (50, 75) for p in POINTS} | \
        {(B + k * NS, p) for k in (55, 60, 65, 70) for p in ('centre', 'front')} | \
        {(B + k * NS, 'rear') for k in (55, 60, 65)}
    assert set(keys) == expected                                 # none lost
    # rear's 1055 came after 1055 was released: a message of its own, rear alone
    assert [(s, [u.point for u in b]) for s, b in out if s == B + 55 * NS] == \
        [(B + 55 * NS, ['centre', 'front']), (B + 55 * NS, ['rear'])]


def test_any_lag_and_grouping_publishes_each_block_once_under_its_stamp():
    # 3 points x 40 blocks, each point delayed by 0-3 blocks at random, handed over in
    # random groups, some blocks missing (a gap): the published set is the given one
    rng = random.Random(19)
    for trial in range(200):
        given = [update(p, B + 5 * k * NS) for k in range(40) for p in POINTS
                 if rng.random() > 0.05]
        lag = {p: rng.randint(0, 3) for p in POINTS}
        order = sorted(given, key=lambda u: (u.stamp_ns // (5 * NS) + lag[u.point]
                                             + rng.random() * 1.5))
        c, out, i = BlockCollator(POINTS, 5.0), [], 0
        while i < len(order):
            n = rng.randint(1, 6)
            out += c.add(order[i:i + n])
            i += n
        out += c.flush()
        rows = published(out)
        assert all(s == stamp and v == stamp / NS for s, stamp, _, v in rows), trial
        keys = [(stamp, p) for _, stamp, p, _ in rows]
        assert sorted(keys) == sorted((u.stamp_ns, u.point) for u in given), trial


def test_a_block_given_twice_is_published_once():
    c = BlockCollator(POINTS, 5.0)
    out = c.add([update(p, B) for p in POINTS])
    out += c.add([update('rear', B)])              # again, after its release
    out += c.add([update(p, B + 5 * NS) for p in POINTS]) + c.flush()
    assert [(s, len(b)) for s, b in out] == [(B, 3), (B + 5 * NS, 3)]


def test_the_outbox_sends_one_message_per_topic_per_call():
    # nodes/outbox.py: a burst goes out one per topic per PACE tick, oldest first
    from ride_comfort_ros.nodes.outbox import Outbox

    class Publisher:

        def __init__(self):
            self.sent = []

        def publish(self, data):
            self.sent.append(data)
    a, b = Publisher(), Publisher()
    box = Outbox()
    for k in range(3):
        box.add(a, b'a%d' % k)
    box.add(b, b'b0')
    assert box.send() and a.sent == [b'a0'] and b.sent == [b'b0']
    assert box.send() and a.sent == [b'a0', b'a1']
    assert not box.send() and a.sent == [b'a0', b'a1', b'a2'] and not box.pending

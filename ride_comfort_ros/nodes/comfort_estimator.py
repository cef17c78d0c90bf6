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
``comfort_estimator``: rolling N_MV of carbody IMU topics, by header stamps.

The topics may come from live drivers, the simulator, or ``ros2 bag play``.

Subscribes to ``imu_topics`` (best effort, sensor-data QoS); publishes ``/comfort/n_mv``
(sensor_msgs/JointState, see ``topics.py``), ``/comfort/cc`` (continuous comfort, 1 Hz of
data), ``/comfort/<point>/n_mv`` (sensor_msgs/JointState: one point's values, stamped),
``/comfort/methods`` (N_VD, ISO 2631, Sperling per closed evaluation period, as
``replay --out`` writes it), ``/comfort/seat/<name>/n_va`` (per seat of ``seats``: its
rolling EN 12299 N_VA, stamped with each block end) and ``/diagnostics`` (one
DiagnosticStatus per point and per seat, 1 Hz, STALE when a topic goes silent).

Seats (``seats.NAME.floor|seat|backrest``, the flat names ROS makes of the params file's
``seats:`` mapping): each seat's three Imu topics are points as ``replay --seat`` makes them
(``interface.seats.seat_points``): a topic already in ``imu_topics`` is that point, any
other the point ``NAME/floor|seat|backrest``, subscribed to like the IMU topics (a relative
name in the node's namespace); the backrest's x is W_c weighted.
With ``sample_rate: auto`` the rate is measured from the first 10 s of stamps, with
``mounting: auto`` the mounting from the first 120 s; both are then frozen and logged.
Data problems are logged once per incident with topic and stamp, and never stop the node;
a measured rate the weightings cannot serve is a diagnostic ERROR for that point.

The intake is emptied by a timer, not per message, just after the samples past the next
block end are due and at least every 0.5 s (``drain_schedule.py``): at real time a value
~30 ms after its block's last sample, for ~2 drains a second.

Condition monitoring (``identify_period`` > 0): every that many seconds of data the node
identifies the vehicle from the spectra its intake measured (``identification.py``) at the
mean speed heard on ``/vehicle/speed``, publishes the ``identify --json`` object on
``/vehicle/condition`` (std_msgs/String, transient local) and the status
``ride_comfort: condition`` (WARN when a parameter is degraded against
``identify_baseline``). In this node, not a third one, because the intake (rate, mounting,
resampling, gaps) is the estimator's and the spectra fall out of it: a third node would
decode every IMU message a second time. The fit (~1 s of CPU) runs in a worker thread, so
the drain timer keeps emptying the subscriptions meanwhile (numpy releases the GIL in the
FFTs and the eigen-solver).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
import copy
import math
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped, TwistWithCovarianceStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions
from sensor_msgs.msg import Imu, JointState, NavSatFix
from std_msgs.msg import String

from . import ros_parameters
from .drain_schedule import DrainSchedule, FIRST
from .outbox import Outbox, PACE
from .recorder import never_called, take_all
from .runner import run
from ..comfort.estimator import BlockCollator, CC_STEP, ComfortUpdate
from ..comfort.history import running_state
from ..comfort.periods import PeriodStream, PeriodValues
from ..comfort.seat_comfort import seat_streams, SeatUpdate
from ..comfort.stamps import StampChoice
from ..condition.identification import NAMES, nominal_values, SEGMENT
from ..condition.monitor import ConditionMonitor
from ..config.launch_support import ESTIMATOR_READY
from ..config.parameters import (check_mountings, check_point_topics, check_seats,
                                 ESTIMATOR_NODE, ESTIMATOR_PARAMETERS, load_config,
                                 seat_parameters, SHARED_PARAMETERS)
from ..errors import RateError
from ..interface import messages
from ..interface.diagnostics import condition_status, of_vehicle, point_status, seat_status
from ..interface.messages import ImuDecoder, MotionDecoder
from ..interface.seats import seat_points
from ..interface.topics import (CC_TOPIC, COMFORT_TOPIC, CONDITION_TOPIC, DIAGNOSTICS_TOPIC,
                                DIAGNOSTICS_TYPE, GNSS_TOPIC, JOINT_STATE_TYPE, METHODS_TOPIC,
                                NAVSAT_TYPE, node_topic, ODOMETRY_TYPE, point_cc_topic,
                                point_comfort_topic, point_located_topic, point_methods_topic,
                                seat_comfort_topic, SPEED_TOPIC, SPEED_TYPE, SPEED_TYPES,
                                STREAM_DEPTH, STRING_TYPE, TWIST_COVARIANCE_TYPE)
from ..model.track import roughness_for
from ..outputs import strict_json
from ..pipeline.records import EstimatorSettings
from ..pipeline.ride_sources import feed
from ..ride.located import RideTrack
from ..ride.running import FIRST_SPEED_WAIT, LiveJudge
from ..ride.speed import SpeedJudge

NS = 1_000_000_000
# the speed and position messages the running rule reads (interface.messages.MotionDecoder)
RIDE_TYPES = {SPEED_TYPE: TwistStamped, TWIST_COVARIANCE_TYPE: TwistWithCovarianceStamped,
              ODOMETRY_TYPE: Odometry, NAVSAT_TYPE: NavSatFix}
DIAGNOSTICS_PERIOD = 1.0    # s, wall time between /diagnostics messages
# best effort like qos_profile_sensor_data, but deep enough for bursts of samples
# (a drain comes at least every 0.5 s)
SENSOR_QOS = QoSProfile(depth=STREAM_DEPTH, reliability=qos_profile_sensor_data.reliability,
                        durability=qos_profile_sensor_data.durability)
# best effort, so a speed from any driver matches (a reliable publisher matches it too)
SPEED_QOS = QoSProfile(depth=100, reliability=qos_profile_sensor_data.reliability,
                       durability=qos_profile_sensor_data.durability)
# s of speed and fixes the live track keeps (a block waits at most 60 s of data for its
# speed): an hour is 36 000 speed samples and 18 000 fixes, ~1.3 MB
TRACK_KEPT = 3600.0
# the running rule's speed and GNSS topics, drained like the IMU: deep enough for a played
# bag's burst between two drains (160 speed messages a second at rate factor 16)
RIDE_QOS = QoSProfile(depth=5000, reliability=qos_profile_sensor_data.reliability,
                      durability=qos_profile_sensor_data.durability)
OUTPUT_DEPTH = 200          # comfort messages a publisher keeps for its readers
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


class ComfortEstimator(Node):
    """Estimator node; raises RideComfortError at start-up for a bad parameter."""

    def __init__(self, **kwargs):
        super().__init__(ESTIMATOR_NODE, **kwargs)
        config = load_config()
        where = f'node {self.get_fully_qualified_name()}'
        # first: declared, the seats.* names are no unknown parameters to `declare`
        flat_seats = ros_parameters.declare_seats(self, seat_parameters(config.seats))
        names = [s.name for s in ESTIMATOR_PARAMETERS + SHARED_PARAMETERS]
        ros_parameters.declare(self, config.node(ESTIMATOR_NODE), names)
        given = ros_parameters.values(self, names)
        p = {spec.name: spec.check(given[spec.name], where)
             for spec in ESTIMATOR_PARAMETERS + SHARED_PARAMETERS}
        topics, points = p['imu_topics'], p['point_names']
        check_point_topics(topics, points, where)
        mountings = check_mountings(p['mounting'], points, where)
        # a seat's sensors are points too, as replay makes them (one mapping, offline and
        # live); compared in this node's namespace, subscribed to as given
        seats = seat_points(topics, points, check_seats(flat_seats, where), where,
                            self.get_namespace())
        self.carbody_points = list(points)      # the given ones: the vehicle model's
        topics, self.points = seats.topics, list(seats.points)
        self.seat_roles = seats.roles
        self.vehicle_id = p['vehicle_id']
        self.stale_timeout = p['stale_timeout']
        identifying = p['identify_period'] > 0
        # one mounting reaches every point (a seat's own too), one per given point only
        # those (a seat's own: auto), as in replay (EstimatorSettings.monitor)
        settings = EstimatorSettings(p['sample_rate'], p['weighting'], p['block_duration'],
                                     p['evaluation_blocks'],
                                     tuple(mountings[:1] if len(p['mounting']) == 1
                                           else mountings),
                                     SEGMENT if identifying else None, p['units'])
        # the running rule (docs/running.md): the speed rule once a speed or GNSS topic
        # speaks; the topics are subscribed to once the graph shows them with their type
        self.track, self.judge = None, None
        self._wanted: dict[str, str] = {}       # kind -> the resolved topic looked for
        self._auto: dict[str, bool] = {}        # kind -> chosen by type (speed_topic: auto)
        if p['running'] != 'all':
            for kind, name, default in (('speed', p['speed_topic'], SPEED_TOPIC),
                                        ('gnss', p['gnss_topic'], GNSS_TOPIC)):
                if name != 'none':
                    self._wanted[kind] = self.resolve_topic_name(
                        node_topic(default) if name == 'auto' else name)
                    self._auto[kind] = name == 'auto'
            self.track = RideTrack()
            self.judge = LiveJudge(SpeedJudge(self.track, p['min_speed_kmh'] / 3.6),
                                   p['running'])
        self._ride: dict[str, tuple] = {}       # topic -> (subscription, decoder, kind)
        self._looked = -math.inf                # when the graph was last searched (s)
        self.monitor = settings.monitor(self.points, seats.backrests, points, self.judge)
        self.condition: ConditionMonitor | None = None
        if identifying:
            baseline = load_config(p['identify_baseline'] or None)
            roughness = roughness_for(baseline['track_quality'])
            nominal = dict(zip(NAMES, nominal_values(baseline.vehicle, roughness)))
            self.condition = ConditionMonitor(baseline.vehicle, roughness, nominal,
                                              p['identify_period'])
        self._identifying = None              # the fit running in the worker thread
        self._worker = ThreadPoolExecutor(1, thread_name_prefix='identify')
        self._condition: dict | None = None
        self._newest: int | None = None
        self.collator = BlockCollator(self.points, p['block_duration'])
        self.cc_collator = BlockCollator(self.points, CC_STEP)
        self.periods = PeriodStream(self.monitor.histories())
        self._period: dict[str, PeriodValues] = {}      # each point's latest closed period
        self.seats = seat_streams(seats.roles, self.monitor.histories())
        self._seat_latest: dict[str, SeatUpdate] = {}
        self._failure: dict[str, str] = dict.fromkeys(self.points, '')
        self._reported: dict[str, tuple] = dict.fromkeys(self.points, (None, None, 0))
        self._latest: dict[str, ComfortUpdate] = {}
        self._problem: dict[str, str] = dict.fromkeys(self.points, '')
        self._last_arrival: dict[str, float | None] = dict.fromkeys(self.points)
        self._silent: dict[str, bool] = dict.fromkeys(self.points, False)
        self._topics = dict(zip(self.points, topics))
        self._decoders = {pt: ImuDecoder(topic) for topic, pt in zip(topics, self.points)}
        # header stamps, or where a driver leaves them empty the receive time (the live
        # equivalent of a bag's log time)
        self._clocks = {pt: StampChoice(p['stamps'], topic, 'receive time')
                        for topic, pt in zip(topics, self.points)}
        # The IMU intake: raw subscriptions that the _drain timer empties itself (take_all),
        # not one executor callback per message. rclpy's executor wraps every taken message
        # in a coroutine (Executor._take_subscription) and tops out near 8 500 msg/s, a
        # third of what rate_factor 16 sends; `subscriptions` below hides these from it.
        # - No QoS event handlers: with the subscription out of the wait set, its default
        #   handlers (incompatible QoS / type) kept the wait returning at once with nothing
        #   to run, a busy loop of 93 % of a core at real time (bench/bench_nodes.py).
        # - Best effort by default, so any sensor driver matches; where the publisher offers
        #   reliable (the package's simulator), qos_overrides.<topic>.subscription.reliability
        #   := reliable makes the intake lossless under load (`ride-comfort run` sets it).
        #   A profile copy each: rclpy writes an override into the profile it is given.
        self._intake = {pt: self.create_subscription(
            Imu, topic, never_called, copy.copy(SENSOR_QOS), raw=True,
            qos_overriding_options=QoSOverridingOptions.with_default_policies(),
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
            for topic, pt in zip(topics, self.points)}
        # comfort results paced (outbox.py), and a history that holds a whole burst for a
        # reader behind a dropped sample: 120 s of 1-s blocks
        self._comfort = self._publisher(JointState, COMFORT_TOPIC, OUTPUT_DEPTH)
        self._cc = self._publisher(JointState, CC_TOPIC, OUTPUT_DEPTH)
        self._per_point = {pt: self._publisher(JointState, point_comfort_topic(pt), OUTPUT_DEPTH)
                           for pt in self.points}
        self._located = {pt: self._publisher(JointState, point_located_topic(pt), OUTPUT_DEPTH)
                         for pt in self.points} if self.track is not None else {}
        self._methods = self._publisher(JointState, METHODS_TOPIC, OUTPUT_DEPTH)
        # each point's part of /comfort/methods and /comfort/cc, for readers by index
        self._point_methods = {pt: self._publisher(JointState, point_methods_topic(pt),
                                                   OUTPUT_DEPTH) for pt in self.points}
        self._point_cc = {pt: self._publisher(JointState, point_cc_topic(pt), OUTPUT_DEPTH)
                          for pt in self.points}
        self._per_seat = {name: self._publisher(JointState, seat_comfort_topic(name),
                                                OUTPUT_DEPTH) for name in self.seats}
        self._diagnostics = self._publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        if self.condition is not None:
            self._condition_publisher = self._publisher(String, CONDITION_TOPIC, LATCHED_QOS)
            # drained like the IMU intake: an executor callback for each of its 10 messages
            # a second cost a wake-up of the executor each (~1.5 % of a core)
            self._speed = self.create_subscription(
                TwistStamped, node_topic(SPEED_TOPIC), never_called, SPEED_QOS, raw=True,
                event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
        # wall-clock timers: they keep running when a played bag (sim time) stops
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # the drain timer's period is set after each drain (drain_schedule.py)
        self._schedule = DrainSchedule(self.monitor.estimators[self.points[0]].block_ns)
        self._drain_timer = self.create_timer(FIRST, self._drain, clock=steady)
        self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics, clock=steady)
        self._outbox = Outbox()
        self._pacing = self.create_timer(PACE, self._pace, clock=steady)
        self._pacing.cancel()               # armed only while a burst is released
        messages.prepare_codecs((JOINT_STATE_TYPE, DIAGNOSTICS_TYPE,
                                 STRING_TYPE, SPEED_TYPE))
        self._publish_diagnostics()     # STALE "no data yet" at once, not after a period
        rate = 'auto' if p['sample_rate'] is None else f"{p['sample_rate']:g} Hz"
        # the start line, after the subscriptions: replay.launch.py starts its player on it
        self.get_logger().info(f"{ESTIMATOR_READY}{', '.join(topics)}, sample rate {rate}, "
                               f"{p['weighting']} weighting, mounting {', '.join(p['mounting'])}")
        for name, roles in self.seat_roles.items():
            self.get_logger().info(f'seat {name}: N_VA of ' + ', '.join(
                f'{role} {self._topics[point]}' for role, point in roles.items()))

    def _publisher(self, message_type, topic: str, qos):
        # Without rclpy's default event handlers (a log line when a subscriber asks for an
        # incompatible QoS or type): the subscriber's own handlers say the same, and each
        # handler is a waitable that every spin of the executor enters, counts, adds to the
        # wait set and checks: 2 per publisher, 14 for the 7, ~0.4 % of a core at real time
        # (bench/bench_nodes.py).
        # relative: in a namespace the outputs move with the node (/diagnostics stays global)
        return self.create_publisher(
            message_type, node_topic(topic), qos,
            event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))

    @property
    def subscriptions(self):
        """Subscriptions an executor serves: all but the drained IMU and speed (rclpy API)."""
        drained = set(map(id, getattr(self, '_intake', {}).values()))
        drained.add(id(getattr(self, '_speed', None)))
        drained.update(id(sub) for sub, _, _ in getattr(self, '_ride', {}).values())
        return (s for s in super().subscriptions if id(s) not in drained)

    def _take(self, point: str) -> tuple[np.ndarray, np.ndarray] | None:
        """Stamps (ns) and specific force (n, 3) that arrived for ``point`` (None: none)."""
        taken = take_all(self._intake[point])
        if not taken:
            return None
        self._last_arrival[point] = time.monotonic()
        # the serialised messages as rmw delivered them, decoded in one batch by the bag
        # reader's ImuDecoder (no rclpy Imu object per sample)
        header, x, good, problems = self._decoders[point].decode_rows([d for d, _ in taken])
        for problem in problems:                # undecodable messages: counted, said
            self.get_logger().warning(problem)
        received = np.array([info['received_timestamp'] for _, info in taken], np.int64)
        clock = self._clocks[point]
        said = clock.note
        t, x = clock.add(header[good], received[good], x[good])
        if clock.note and not said:
            self.get_logger().warning(clock.note)
        return t, x

    def _take_speeds(self) -> None:
        payloads = [data for data, _ in take_all(self._speed)]
        if payloads and self.condition is not None:
            self.condition.add_speeds(messages.decode_speeds(payloads)[1])

    def _find_ride_topics(self) -> None:
        """
        Subscribe to the speed and GNSS topics the graph now shows (looked for once a second).

        A configured topic is taken by its name; ``auto``, the package's name in this
        node's namespace, else by type (a twist before odometry; then by name) among the
        topics of this namespace and its ``vehicle/`` (nmea_navsat_driver's ``vel`` and
        ``fix``), never another vehicle's namespace.
        """
        now = time.monotonic()
        missing = [k for k in self._wanted if k not in {kind for _, _, kind in
                                                        self._ride.values()}]
        if not missing or now - self._looked < 1.0:
            return
        self._looked = now
        graph = dict(self.get_topic_names_and_types())
        ns = self.get_namespace().rstrip('/')
        near = {t: types for t, types in graph.items()
                if t.rsplit('/', 1)[0] in (ns, f'{ns}/vehicle')}
        for kind in missing:
            kinds = SPEED_TYPES if kind == 'speed' else (NAVSAT_TYPE,)
            picked = next(((self._wanted[kind], t) for t in kinds
                           if t in graph.get(self._wanted[kind], [])), None)
            if picked is None and self._auto[kind]:
                picked = next(((topic, t) for t in kinds for topic in sorted(near)
                               if t in near[topic]), None)
            if picked is None:
                continue
            topic, typename = picked
            sub = self.create_subscription(
                RIDE_TYPES[typename], topic, never_called, copy.copy(RIDE_QOS), raw=True,
                event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
            self._ride[topic] = (sub, MotionDecoder(topic, typename), kind)
            assert self.judge is not None, 'sources are looked for by the running rule'
            self.judge.sources = len(self._ride)
            self.get_logger().info(f'running: {kind} from {topic} ({typename})')

    def _forget(self, newest_ns: int) -> None:
        """Keep the track's last ``TRACK_KEPT`` s of data: memory bounded over weeks."""
        oldest = [int(x[0]) for x in (self.track.measured.stamps, self.track.fitted.stamps,
                                      self.track.fixes['stamp_ns']) if len(x)]
        if oldest and newest_ns - min(oldest) > 2 * TRACK_KEPT * NS:
            self.track.forget_before(newest_ns - int(TRACK_KEPT * NS))

    def _take_ride(self) -> None:
        """Feed the speed and fixes that arrived to the track (the running rule's input)."""
        assert self.track is not None, 'only with a running rule'
        self._find_ride_topics()
        for topic, (sub, decoder, kind) in self._ride.items():
            payloads = [data for data, _ in take_all(sub)]
            if payloads:
                for problem in feed(self.track, kind, decoder, payloads):
                    self.get_logger().warning(problem)

    def _identify(self) -> None:
        """Start a due identification in the worker; publish a finished one."""
        if self._identifying is not None and self._identifying.done():
            answer = self._identifying.result()
            self._identifying = None
            self._condition = answer
            self._condition_publisher.publish(messages.cdr(messages.string_message(
                strict_json(answer))))
            status = condition_status(answer)
            log = self.get_logger().warning if status.level else self.get_logger().info
            log(f'condition: {status.message}')
        if self._newest is None or self._identifying is not None or self.condition is None:
            return
        period = self.condition.step(self.monitor, self._newest, self.carbody_points)
        if period is not None:
            self._identifying = self._worker.submit(self.condition.identify, period)

    def destroy_node(self):
        self._worker.shutdown(wait=False, cancel_futures=True)
        return super().destroy_node()

    def _drain(self) -> None:
        updates: list[ComfortUpdate] = []
        continuous = []
        if self.condition is not None:
            self._take_speeds()
            self._identify()
        if self.track is not None:
            self._take_ride()
        reached = []                # per point that delivered: its newest stamp
        for point in self.points:
            taken = self._take(point)
            if taken is None or self._failure[point] or not len(taken[0]):
                continue
            t, x = taken
            self._newest = max(self._newest or 0, int(t[-1]))
            reached.append(int(t[-1]))
            result = self._evaluate(point, lambda: self.monitor.step(point, t, x))
            if result is not None:
                updates += result.updates
                continuous += result.continuous
        if self.judge is not None:          # blocks the new speed has decided
            updates += self.monitor.release().updates
        self._publish(updates, continuous)
        if self.track is not None and self._newest is not None:
            self._forget(self._newest)
        self._schedule_drain(min(reached) if reached else None)

    def _evaluate(self, point: str, step):
        """Run ``step`` (the point's estimator on new data), log what it found; None: failed."""
        try:
            result = step()
        except RateError as exc:           # measured, and beyond what W_b/W_d can do
            self._failure[point] = str(exc)
            self.get_logger().error(f'{self._topics[point]}: {exc}; point not evaluated')
            return None
        if not result.incidents and any(np.isfinite(u.block_rms) for u in result.updates):
            self._problem[point] = ''     # a valid block since: the problem is over
        for incident in result.incidents:
            self._problem[point] = f'{incident.kind} at {incident.stamp_ns / NS:.3f} s'
            self.get_logger().warning(f'{self._topics[point]}: {incident}')
        self._report(point)
        return result

    def _publish(self, updates: list[ComfortUpdate], continuous: list,
                 final: bool = False) -> None:
        closed = []
        places = self.track.at([u.stamp_ns for u in updates]) \
            if self.track is not None and updates else None
        for i, u in enumerate(updates):
            self._latest[u.point] = u
            self._outbox.add(self._per_point[u.point], messages.cdr(messages.point_message(u)))
            if places is not None:
                state = running_state(self.monitor.estimators[u.point].history.rows, u.stamp_ns)
                self._outbox.add(self._located[u.point], messages.cdr(messages.located_message(
                    u, {k: float(v[i]) for k, v in places.items()}, state)))
        for point in dict.fromkeys(u.point for u in updates):
            closed += self.periods.add(point)       # its history: every block it closed
        for periods in closed + (self.periods.finish() if final else []):
            self._period.update((p.point, p) for p in periods)
            self._outbox.add(self._methods, messages.cdr(messages.methods_message(periods)))
            for period in periods:
                self._outbox.add(self._point_methods[period.point],
                                 messages.cdr(messages.point_methods_message(period)))
        if updates or final:
            for name, stream in self.seats.items():
                for seat in stream.add() + (stream.finish() if final else []):
                    self._seat_latest[name] = seat
                    self._outbox.add(self._per_seat[name],
                                     messages.cdr(messages.seat_message(seat)))
        blocks = self.collator.add(updates) + (self.collator.flush() if final else [])
        for stamp_ns, block in blocks:
            self._outbox.add(self._comfort,
                             messages.cdr(messages.comfort_message(stamp_ns, block)))
        seconds = self.cc_collator.add(continuous) + (self.cc_collator.flush() if final else [])
        for stamp_ns, values in seconds:
            self._outbox.add(self._cc, messages.cdr(messages.cc_message(stamp_ns, values)))
            for value in values:
                self._outbox.add(self._point_cc[value.point],
                                 messages.cdr(messages.point_cc_message(stamp_ns, value)))
        if not self._pacing.is_canceled():
            return                      # a burst is being released: these queue behind it
        if self._outbox.send():         # the first of each topic at once, the rest paced
            self._pacing.reset()

    def _pace(self) -> None:
        if not self._outbox.send():
            self._pacing.cancel()

    def end_input(self) -> None:
        """
        End the input (a stop): evaluate everything that arrived, publish it, log it.

        As ``ride-comfort replay`` ends a bag: what waits is taken and weighed, the last
        block counts if its data reach its end, every block still held by the collators
        goes out. Called once, by the runner, after the last spin.
        """
        self._drain()                       # what arrived since the last drain
        self._drain_timer.cancel()
        updates, continuous = [], []
        for point in self.points:
            if self._failure[point]:
                continue
            result = self._evaluate(point, self.monitor.estimators[point].finish)
            if result is not None:
                updates += sorted(result.updates, key=lambda u: u.stamp_ns)
                continuous += result.continuous
        if self.track is not None:
            self.track.finish()
        if self.judge is not None:          # what still waits for the speed is judged now
            updates += sorted(self.monitor.release(final=True).updates,
                              key=lambda u: u.stamp_ns)
        self._publish(updates, continuous, final=True)
        self._pacing.cancel()
        while self._outbox.send():          # the rest at the same pace, no executor now
            time.sleep(PACE)
        self._publish_diagnostics()
        said = []
        for point in self.points:
            u = self._latest.get(point)
            said.append(f'{point} {u.n_mv_en12299:.3f} ({u.valid_blocks} valid blocks, '
                        f'stamp {u.stamp_ns / NS:.3f} s)' if u is not None
                        else f'{point} no block')
        self.get_logger().info('input ended: N_MV ' + ', '.join(said))
        for name in self.seats:
            seat = self._seat_latest.get(name)
            self.get_logger().info(
                f'input ended: seat {name} N_VA {seat.n_va:.3f} ({seat.valid_blocks} blocks '
                f'valid on its three sensors, stamp {seat.stamp_ns / NS:.3f} s)'
                if seat is not None else f'input ended: seat {name}: no block')

    def _schedule_drain(self, reached_ns: int | None) -> None:
        rates = [e.rate for e in self.monitor.estimators.values() if e.rate]
        delay = self._schedule.next_delay(time.monotonic(), reached_ns,
                                          min(rates) if rates else None)
        self._drain_timer.timer_period_ns = int(delay * NS)
        self._drain_timer.reset()           # from now (a new period counts from the reset)

    def _report(self, point: str) -> None:
        """Log the rate and mounting once each time they are settled."""
        est = self.monitor.estimators[point]
        state = (est.rate, est.mounting, len(est.notes))
        if state == self._reported[point]:
            return
        if est.rate is not None and est.rate != self._reported[point][0]:
            how = 'measured from the stamps' if est.fixed_rate is None else 'given'
            self.get_logger().info(f'{self._topics[point]}: sample rate {est.rate:g} Hz ({how})')
        if est.mounting is not None and est.mounting != self._reported[point][1]:
            m = est.mounting
            self.get_logger().info(
                f'{self._topics[point]}: mounting roll {m.roll_deg:.2f} deg, pitch '
                f'{m.pitch_deg:.2f} deg, yaw {m.yaw_deg:.2f} deg ({m.source}), frozen')
        for note in est.notes[self._reported[point][2]:]:
            self.get_logger().warning(note)
        self._reported[point] = state

    def _extra(self, point: str) -> tuple[tuple[str, str], ...]:
        est = self.monitor.estimators[point]
        out = [('sample_rate', f'{est.rate:g}' if est.rate is not None else 'measuring')]
        if self.judge is not None:
            rows = est.history.rows
            out.append(('running', self._running_text()))
            out.append(('excluded_blocks', str(int((rows['excluded'] > 0).sum()))))
        if est.mounting is not None:
            m = est.mounting
            out.append(('mounting', f'roll {m.roll_deg:.2f} pitch {m.pitch_deg:.2f} yaw '
                                    f'{m.yaw_deg:.2f} deg ({m.source})'))
        return tuple(out)

    def _running_text(self) -> str:
        """Say what the running rule rests on now (the diagnostics' ``running`` value)."""
        assert self.judge is not None and self.track is not None, 'only with a running rule'
        sources = ', '.join(f'{kind} {topic}' for topic, (_, _, kind) in self._ride.items())
        if len(self.track.speed):
            return f'speed above {self.judge.speed.min_speed * 3.6:g} km/h ({sources})'
        if self.judge.mode == 'speed':
            return 'no speed yet: blocks do not count (running: speed)'
        if not sources:
            return (f'no speed or GNSS topic: every block counts, stops too '
                    f'({self.judge.counted_without_speed} so far)')
        return (f'no speed yet ({sources}): a block waits {FIRST_SPEED_WAIT:g} s for it, '
                f'then counts ({self.judge.counted_without_speed} so far)')

    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        statuses = []
        waiting = {}                # point -> why its data do not move its seats on
        for point in self.points:
            arrival = self._last_arrival[point]
            stale = arrival is None or now - arrival > self.stale_timeout
            if stale:
                waiting[point] = 'no data yet' if arrival is None else 'data stopped'
            if self._failure[point] or self.monitor.estimators[point].refusal:
                waiting[point] = 'not evaluated'
            if stale and arrival is not None and not self._silent[point]:
                self.get_logger().warning(f'{self._topics[point]}: no message for '
                                          f'{self.stale_timeout:g} s')
            self._silent[point] = stale
            statuses.append(point_status(
                point, self._latest.get(point), stale, self._problem[point],
                self._failure[point] or self.monitor.estimators[point].refusal,
                self._extra(point), received=arrival is not None,
                warm_up=self.monitor.estimators[point].warm_up(),
                period=messages.named_period_values(self._period[point])
                if point in self._period else ()))
        for name, roles in self.seat_roles.items():
            if name in self.seats:
                why = '; '.join(f'{role} {self._topics[point]}: {waiting[point]}'
                                for role, point in roles.items() if point in waiting)
                statuses.append(seat_status(name, self._seat_latest.get(name), why))
        if self.condition is not None:
            statuses.append(condition_status(self._condition,
                                             self.condition.waiting(self._newest)))
        self._diagnostics.publish(messages.cdr(messages.diagnostics_message(
            self.get_clock().now().nanoseconds,
            [of_vehicle(s, self.get_namespace(), self.vehicle_id) for s in statuses])))


def main(args=None) -> int:
    return run(ESTIMATOR_NODE, ComfortEstimator, args)


if __name__ == '__main__':
    sys.exit(main())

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
``track_vehicle_sim``: the vehicle running over random track, as carbody IMUs.

Publishes ``/carbody/<point>/imu`` (sensor_msgs/Imu) and ``/track/irregularity``
(sensor_msgs/JointState) with sample-exact stamps from the node clock, in bursts of
``BURST`` samples; ``/comfort/predicted_n_mv`` (latched) is the spectral model's value for
the current speed and track. With ``publish_clock`` it is the graph's clock source and runs
``rate_factor`` times faster than real time (0: as fast as it can). ``speed_kmh`` and
``track_quality`` (or ``track_roughness_A``) may change at run time. With a ``route`` the
train follows its speed profile (``speed_kmh`` is the cruise, fixed), ``/vehicle/speed``
follows it and ``/vehicle/gnss/fix`` (sensor_msgs/NavSatFix) gives its position.
"""

from __future__ import annotations

import math
import sys
import time

from geometry_msgs.msg import TwistStamped
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState, NavSatFix

from . import ros_parameters
from .runner import run
from ..config.parameters import (load_config, ROUTE_PARAMETERS, RUN_PARAMETERS,
                                 SHARED_PARAMETERS, SIMULATOR_NODE, SPECS, vehicle_from_mapping,
                                 VEHICLE_NAMES)
from ..errors import ParameterError
from ..interface import messages
from ..interface.topics import (CLOCK_TOPIC, GNSS_TOPIC, imu_topic, node_topic, PREDICTED_TOPIC,
                                SPEED_TOPIC, STREAM_DEPTH, TRACK_TOPIC)
from ..model.imu import imu_samples
from ..model.prediction import predict
from ..model.simulation import TrackVehicleSimulation
from ..model.track import KMH, roughness_for
from ..model.vehicle import POINT_NAMES
from ..pipeline.records import START_NS
from ..pipeline.route import RouteSettings

BURST = 10                  # samples per publication burst (50 Hz at 500 Hz)
MAX_BURST_SECONDS = 0.1     # catch-up limit per timer tick, simulated seconds
HOLD_CLOCK = 0.1            # s of wall time between /clock messages while holding
DYNAMIC = ('speed_kmh', 'track_quality', 'track_roughness_A')
# Reliable, keep last STREAM_DEPTH: a sample the transport drops under load (shared memory
# when a reader is descheduled) is sent again; measured, a best-effort stream lost 1.2 % at
# rate_factor 8 on 2 busy cores. A best-effort subscriber (any sensor-data tool) still
# matches. Keep-last never blocks the simulator.
SENSOR_QOS = QoSProfile(depth=STREAM_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# 10 Hz of data: at rate factor 16 the 60 000-sample history of the streams is 7.5 s; the
# same 7.5 s of /vehicle/speed is 1 200 messages
SPEED_QOS = QoSProfile(depth=1200, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)


class TrackVehicleSim(Node):
    """Simulator node; raises RideComfortError at start-up for a bad parameter."""

    def __init__(self, **kwargs):
        super().__init__(SIMULATOR_NODE, **kwargs)
        config = load_config()
        defaults = {**config.node(SIMULATOR_NODE),
                    **{k: getattr(config.vehicle, k) for k in VEHICLE_NAMES}}
        specs = RUN_PARAMETERS + ROUTE_PARAMETERS + SHARED_PARAMETERS
        names = VEHICLE_NAMES + tuple(s.name for s in specs)
        # bending_frequency and EI are alternatives: both start unset, the package value
        # of bending_frequency applies only when neither is given
        ros_parameters.declare(self, {k: v for k, v in defaults.items()
                                      if k not in ('bending_frequency', 'EI')}, names, DYNAMIC)
        given = ros_parameters.values(self, names)
        if 'bending_frequency' not in given and 'EI' not in given:
            given['bending_frequency'] = defaults['bending_frequency']
        where = f'node {self.get_fully_qualified_name()}'
        self.vehicle = vehicle_from_mapping({k: v for k, v in given.items()
                                             if k in VEHICLE_NAMES}, where)
        run = {spec.name: spec.check(given[spec.name], where)
               for spec in specs if spec.name in given}
        self.run = run
        if run['sample_rate'] is None:
            raise ParameterError(f"{where}: parameter 'sample_rate' = auto: the simulator "
                                 'needs a rate in Hz')
        self.sample_rate = run['sample_rate']
        # as the clock's source, simulated time starts where `simulate` starts it (1000 s):
        # the same samples at the same stamps, so the 5-s blocks (a grid of stamps) fall
        # where simulate's do and a seed gives one result. From the wall time the grid sat
        # at a random phase of the run: one seed gave N_MV 1.248, then 1.236, over 10 or 11
        # valid blocks. In real time the stamps follow the node's clock
        start_ns = START_NS if run['publish_clock'] else self.get_clock().now().nanoseconds
        route = RouteSettings.from_values(run)
        try:
            loaded = route.load()
            motion = route.motion(loaded, run['speed_kmh'] * KMH) if loaded else None
        except ParameterError as exc:
            raise ParameterError(f'{where}: {exc}') from None
        self.sim = TrackVehicleSimulation(self.vehicle, run['speed_kmh'] * KMH,
                                          self._roughness(run),
                                          run['seed'], self.sample_rate, start_ns=start_ns,
                                          motion=motion, sections=route.sections)
        self._receiver = route.receiver(motion, self.sample_rate, run['seed']) \
            if motion is not None else None
        self.total = int(round(run['duration'] * self.sample_rate)) if run['duration'] else 0
        self.finished = False
        # relative names: in a namespace every stream moves with the node (/clock stays)
        self._imu = [self.create_publisher(Imu, node_topic(imu_topic(p)), SENSOR_QOS)
                     for p in POINT_NAMES]
        self._imu_encoders = [messages.ImuEncoder(p) for p in POINT_NAMES]
        self._track_encoder = messages.TrackEncoder()
        self._track = self.create_publisher(JointState, node_topic(TRACK_TOPIC), SENSOR_QOS)
        self._predicted = self.create_publisher(JointState, node_topic(PREDICTED_TOPIC),
                                                LATCHED_QOS)
        self._speed = self.create_publisher(TwistStamped, node_topic(SPEED_TOPIC), SPEED_QOS)
        self._gnss = self.create_publisher(NavSatFix, node_topic(GNSS_TOPIC), SPEED_QOS) \
            if self._receiver is not None else None
        self._clock_publisher = self.create_publisher(Clock, CLOCK_TOPIC, 10) \
            if run['publish_clock'] else None
        self._wall_start = time.monotonic()
        # best-effort samples published before a subscriber has matched are lost: a
        # recorder and an estimator started first ask the simulator to wait for them
        self._waiting_for = run.get('wait_for_subscribers', 0)
        self._held_clock = -math.inf           # when the held start time was last published
        self.add_on_set_parameters_callback(self._check_change)
        self.add_post_set_parameters_callback(self._apply_change)
        self._publish_prediction()
        # bursts stay BURST samples long at any rate: one tick per burst of simulated time
        speed_up = max(run['rate_factor'], 1.0) if run['publish_clock'] else 1.0
        self.create_timer(BURST / (self.sample_rate * speed_up) if run['rate_factor'] or
                          not run['publish_clock'] else 0.001, self._tick)
        self.get_logger().info(
            f"running at {run['speed_kmh']:g} km/h on {self._track_label(run)} track, seed "
            f"{run['seed']}, {self.sample_rate:g} Hz"
            + (f", /clock at {run['rate_factor']:g}x" if self._clock_publisher else ', real time')
            + (f', on route {motion.route.name} ({motion.route.length:.0f} m, '
               f'{len(motion.profile.stops)} stops)' if motion is not None else ''))

    @staticmethod
    def _roughness(run: dict) -> float:
        return run.get('track_roughness_A') or roughness_for(run['track_quality'])

    @staticmethod
    def _track_label(run: dict) -> str:
        a = run.get('track_roughness_A')
        return f'A = {a:g} rad*m' if a else run['track_quality']

    def _check_change(self, parameters) -> SetParametersResult:
        for p in parameters:     # the contract's rule, as at start-up (bounds included)
            if p.name == 'speed_kmh' and self.sim.motion is not None:
                return SetParametersResult(successful=False, reason='on a route the speed '
                                           'follows its profile: speed_kmh is its cruise, '
                                           'fixed at start-up')
            try:
                SPECS[p.name].check(p.value, f'node {self.get_fully_qualified_name()}')
            except ParameterError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_change(self, parameters) -> None:
        changed = {p.name: p.value for p in parameters if p.name in DYNAMIC}
        if not changed:
            return
        self.run.update(changed)
        if 'track_quality' in changed:
            self.run.pop('track_roughness_A', None)
        if 'speed_kmh' in changed:
            self.sim.set_speed(float(changed['speed_kmh']) * KMH)
        if 'track_quality' in changed or 'track_roughness_A' in changed:
            self.sim.set_roughness(self._roughness(self.run))
        self.get_logger().info(f"now {self.run['speed_kmh']:g} km/h on "
                               f'{self._track_label(self.run)} track')
        self._publish_prediction()

    def _publish_prediction(self) -> None:
        n_mv = predict(self.sim.model, self.run['speed_kmh'] * KMH, self._roughness(self.run),
                       self.run['weighting']).n_mv[0, 0]
        # stamped on the stamps' time line: the simulated one as the clock's source
        now = int(self.sim.stamps_ns(self.sim.samples)) if self._clock_publisher \
            else self.get_clock().now().nanoseconds
        self._predicted.publish(messages.cdr(messages.predicted_message(now, POINT_NAMES,
                                                                        n_mv)))

    def _tick(self) -> None:
        if self.finished:
            return
        if self._waiting_for:
            if min(p.get_subscription_count() for p in self._imu) < self._waiting_for:
                self._hold_clock()
                return
            self._waiting_for = 0
            self._wall_start = time.monotonic()
            if not self._clock_publisher:   # in real time the stamps begin now, not when
                #                             the node was made (they lagged by the wait)
                self.sim.start_ns = self.get_clock().now().nanoseconds
            self.get_logger().info('subscribers matched: starting')
        elapsed = time.monotonic() - self._wall_start
        rate = self.run['rate_factor'] if self._clock_publisher else 1.0
        limit = int(MAX_BURST_SECONDS * self.sample_rate)
        due = limit if rate == 0 else min(
            int(elapsed * rate * self.sample_rate) - self.sim.samples, limit)
        if self.total:
            due = min(due, self.total - self.sim.samples)
        if due > 0:
            self._publish(self.sim.step(due))
        if self.total and self.sim.samples >= self.total:
            self.finished = True
            self.get_logger().info(f"duration {self.run['duration']:g} s reached")

    def _hold_clock(self) -> None:
        """
        While holding, publish the start time on /clock, not advancing (every HOLD_CLOCK s).

        rosbag2's recorder under use_sim_time waits for a first /clock before it subscribes
        (rosbag2_transport's recorder, jazzy), and the hold waits for its subscription: with
        no clock until the first sample the two waited for each other for ever (issue 30).
        """
        now = time.monotonic()
        if self._clock_publisher is None or now - self._held_clock < HOLD_CLOCK:
            return
        self._held_clock = now
        self._clock_publisher.publish(messages.cdr(messages.clock_message(self.sim.start_ns)))

    def _publish(self, chunk) -> None:
        # the batch codec's rows are the messages' serialised bytes (messages.py, the one
        # codec): Publisher.publish(bytes) hands them to rmw as they are (publish_raw),
        # so no rclpy message object is built per sample
        stamps = chunk.stamps_ns
        for i, publisher in enumerate(self._imu):
            for row in self._imu_encoders[i].encode(stamps, imu_samples(chunk.carbody, i)):
                publisher.publish(row.tobytes())
        for row in self._track_encoder.encode(stamps, chunk.irregularity,
                                              chunk.irregularity_rate):
            self._track.publish(row.tobytes())
        speed_stamps = messages.speed_stamps(stamps, self.sim.start_ns)
        for stamp, speed in zip(speed_stamps,
                                chunk.speed[np.searchsorted(stamps, speed_stamps)]):
            self._speed.publish(messages.cdr(messages.speed_message(stamp, speed)))
        if self._gnss is not None:
            fixes = self._receiver.fixes(self.sim.samples - len(stamps), self.sim.samples)
            for stamp, lat, lon, alt in zip(self.sim.stamps_ns(fixes.samples), fixes.latitude,
                                            fixes.longitude, fixes.altitude):
                self._gnss.publish(messages.cdr(messages.gnss_message(
                    int(stamp), lat, lon, alt, self._receiver.covariance)))
        if self._clock_publisher:
            self._clock_publisher.publish(messages.cdr(messages.clock_message(
                int(stamps[-1]))))


def main(args=None) -> int:
    return run(SIMULATOR_NODE, TrackVehicleSim, args)


if __name__ == '__main__':
    sys.exit(main())

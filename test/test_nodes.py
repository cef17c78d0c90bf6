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
The nodes with rclpy, in one process: publish into the estimator, check what comes out.

Skipped where rclpy is not importable (no ROS 2 install, as on the CI machine). DDS is kept
on loopback and on a domain of its own.
"""

import json
import math
import os
import time

import pytest

from loopback_dds import use_loopback_dds  # noqa: I100
from ros_required import import_or_skip  # noqa: I100

use_loopback_dds()   # before rclpy (or a launched node) starts DDS

rclpy = import_or_skip('rclpy', 'rclpy not importable: no ROS 2 install here')

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
import numpy as np  # noqa: E402, I100
from rclpy.executors import SingleThreadedExecutor  # noqa: E402, I100
from rclpy.parameter import Parameter  # noqa: E402, I100
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402, I100
from sensor_msgs.msg import Imu, JointState  # noqa: E402, I100

from ride_comfort_ros.comfort.estimator import ComfortMonitor  # noqa: E402, I100
from ride_comfort_ros.comfort.mounting import MountingSpec  # noqa: E402, I100
from ride_comfort_ros.comfort.weighting import weighting_magnitude  # noqa: E402, I100
from ride_comfort_ros.errors import ParameterError, RateError  # noqa: E402, I100
from ride_comfort_ros.interface.topics import CC_FIELDS, METHOD_FIELDS  # noqa: E402, I100
from ride_comfort_ros.nodes.comfort_estimator import ComfortEstimator  # noqa: E402, I100
from ride_comfort_ros.nodes.track_vehicle_sim import TrackVehicleSim  # noqa: E402, I100

NS = 10 ** 9
G = 9.80665
POINTS = ('centre', 'front', 'rear')


@pytest.fixture
def context():
    ctx = rclpy.context.Context()
    # the run's own domain (loopback_dds: CI gives each half of the ROS suite one): a random
    # one in 100-200 met the other half's 151 in about one CI run in five (a test's probe
    # then fed the other half's estimator, and each saw the other's samples as jumps)
    rclpy.init(context=ctx, domain_id=int(os.environ['ROS_DOMAIN_ID']))
    yield ctx
    rclpy.shutdown(context=ctx)


def spin_until(executor, condition, timeout=30.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not condition():
        executor.spin_once(timeout_sec=0.05)
    return condition()


class Probe:
    """A node that publishes IMU samples and records what the package publishes."""

    def __init__(self, context, namespace=''):
        # namespace: the probe names the package's topics under it (/veh1/carbody/...);
        # /diagnostics is global
        self.node = rclpy.create_node('probe', context=context)
        # reliable, and the estimator takes it so (qos_overrides below): in-process under a
        # busy machine a best-effort sample can be dropped, which would fail a value check
        qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
        ns = namespace.rstrip('/')
        self.imu = {p: self.node.create_publisher(Imu, f'{ns}/carbody/{p}/imu', qos)
                    for p in POINTS}
        self.comfort, self.diagnostics, self.predicted, self.track = [], [], [], []
        self.cc = []
        self.node.create_subscription(JointState, f'{ns}/comfort/n_mv', self.comfort.append, 10)
        self.node.create_subscription(JointState, f'{ns}/comfort/cc', self.cc.append, 10)
        self.methods = []
        self.node.create_subscription(JointState, f'{ns}/comfort/methods', self.methods.append,
                                      10)
        # each point's own part of /comfort/methods and /comfort/cc
        self.own = {(p, k): [] for p in POINTS for k in ('methods', 'cc')}
        for (p, k), received in self.own.items():
            self.node.create_subscription(JointState, f'{ns}/comfort/{p}/{k}', received.append,
                                          10)
        self.node.create_subscription(DiagnosticArray, '/diagnostics',
                                      self.diagnostics.append, 10)
        self.node.create_subscription(JointState, f'{ns}/track/irregularity', self.track.append,
                                      qos)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.node.create_subscription(JointState, f'{ns}/comfort/predicted_n_mv',
                                      self.predicted.append, latched)

    def publish(self, point, stamp_ns, z):
        msg = Imu()
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamp_ns // NS), int(stamp_ns % NS)
        msg.header.frame_id = f'carbody_{point}'
        msg.linear_acceleration.z = float(z)
        self.imu[point].publish(msg)


def estimator_node(context, namespace='', **overrides):
    # a level sensor in m/s^2 at a given rate, so that results come after seconds, not
    # minutes; no identification (its status would be one more in every diagnostics
    # message) unless asked
    ns = namespace.rstrip('/')
    params = [Parameter(k, value=v) for k, v in {
        'block_duration': 1.0, 'evaluation_blocks': 5, 'stale_timeout': 0.5,
        'sample_rate': 500.0, 'mounting': ['0,0,0'], 'units': 'm/s2', 'identify_period': 0.0,
        **{f'qos_overrides.{ns}/carbody/{p}/imu.subscription.reliability': 'reliable'
           for p in POINTS}, **overrides}.items()]
    return ComfortEstimator(context=context, parameter_overrides=params,
                            **({'namespace': namespace} if namespace else {}))


def matched(context, **overrides):
    """Return an estimator (``estimator_node``), a probe and their executor, matched."""
    estimator, probe = estimator_node(context, **overrides), Probe(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(estimator)
    executor.add_node(probe.node)
    assert spin_until(executor, lambda: probe.node.count_subscribers('/carbody/rear/imu') >= 1)
    spin_until(executor, lambda: False, timeout=1.0)   # let DDS finish matching endpoints
    return estimator, probe, executor


def stream(executor, probe, seconds, points=POINTS, start=1000 * NS, skip=None, level=G,
           amplitude=0.4):
    """Publish sinusoids (0.4 m/s^2 at 4 Hz on gravity) as fast as the estimator takes them."""
    fs = 500
    t = start + np.arange(int(seconds * fs)) * 2_000_000
    z = level + amplitude * np.sin(2 * np.pi * 4.0 * (t - start) / NS)
    probes = probe if isinstance(probe, dict) else {amplitude: probe}
    for i in range(0, len(t), 25):
        for k in range(i, min(i + 25, len(t))):
            if skip is not None and skip[0] <= t[k] < skip[1]:
                continue
            for gain, each in probes.items():   # several probes: each its amplitude
                for p in points:
                    each.publish(p, t[k], level + (z[k] - level) * gain / amplitude)
        for _ in range(200):       # one callback per spin_once: take every sample sent
            executor.spin_once(timeout_sec=0.0)


def test_estimator_publishes_rolling_n_mv(context):
    # rate measured from the stamps (10 s), then 3 s settling and 5 blocks of 1 s
    estimator = estimator_node(context, sample_rate='auto', stale_timeout=3.0)
    probe = Probe(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(estimator)
    executor.add_node(probe.node)
    assert spin_until(executor, lambda: estimator.count_publishers('/carbody/centre/imu') >= 1
                      and probe.node.count_subscribers('/carbody/centre/imu') >= 1)
    spin_until(executor, lambda: False, timeout=1.0)   # let DDS finish matching endpoints
    # before any data: STALE, saying so; with data but no block yet: OK, warming up
    assert spin_until(executor, lambda: len(probe.diagnostics) > 0)
    assert [(s.level, s.message) for s in probe.diagnostics[-1].status] == \
        [(bytes([3]), 'no data yet')] * 3
    stream(executor, probe, 4.0)
    seen = len(probe.diagnostics)
    assert spin_until(executor, lambda: len(probe.diagnostics) > seen)
    for s in probe.diagnostics[-1].status:
        assert s.level == bytes([0]) and s.message.startswith(
            'warming up: measuring the sample rate: '), s.message
    stream(executor, probe, 18.0, start=1004 * NS)

    def complete():
        return any(dict(zip(m.name, m.position)).get('rear/warming_up') == 0.0
                   for m in probe.comfort)
    assert spin_until(executor, complete)
    last = dict(zip(probe.comfort[-1].name, probe.comfort[-1].position))
    expected = 6 * 0.4 / math.sqrt(2) * weighting_magnitude(np.array([4.0]))[0]
    for p in POINTS:       # sinusoid: 1 % as in test_estimator (digital filter, blocks)
        assert last[f'{p}/n_mv_en12299'] == pytest.approx(expected, rel=0.01)
        assert last[f'{p}/n_mv_vertical_en12299'] == pytest.approx(expected, rel=0.01)
        assert last[f'{p}/n_mv_gaussian'] == pytest.approx(1.6448536 * expected, rel=0.01)
    assert probe.comfort[-1].header.stamp.sec >= 1018          # header stamps, not wall time
    assert estimator.monitor.estimators['front'].rate == 500.0  # measured
    # Cc every second of data; a second touched by a lost sample is NaN, the others hold
    # the 5-s weighted rms of the sinusoid
    assert spin_until(executor, lambda: len(probe.cc) > 5)
    cc = [dict(zip(m.name, m.position))['centre/cc_z'] for m in probe.cc]
    assert sum(math.isfinite(c) for c in cc) >= 3
    assert all(c == pytest.approx(expected / 6, rel=0.01) for c in cc if math.isfinite(c))
    assert spin_until(executor, lambda: len(probe.diagnostics) > 0)
    statuses = {s.hardware_id: s for s in probe.diagnostics[-1].status}
    assert set(statuses) == {f'ride_comfort/{p}' for p in POINTS}
    # N_MV ~1.1 is "good" (Table 1): OK; once data stops for stale_timeout: STALE
    assert spin_until(executor, lambda: all(
        s.level == bytes([3]) for s in probe.diagnostics[-1].status), timeout=10)
    executor.shutdown()
    estimator.destroy_node()


def test_two_vehicles_in_their_namespaces_do_not_see_each_others_data(context):
    # issue 20, 1: two estimators in /veh1 and /veh2 both published on /comfort/... (0.93
    # and 1.86 interleaved) under the same diagnostic names. Now each reads and publishes
    # in its namespace, and its statuses on the global /diagnostics carry the namespace
    # and the vehicle id
    executor = SingleThreadedExecutor(context=context)
    estimators = {ns: estimator_node(context, namespace=ns, vehicle_id=vid)
                  for ns, vid in (('/veh1', 'ICE-1'), ('/veh2', 'ICE-2'))}
    probes = {ns: Probe(context, ns) for ns in estimators}
    root = Probe(context)       # a reader of the un-namespaced topics: must get nothing
    for node in [*estimators.values(), *(p.node for p in probes.values()), root.node]:
        executor.add_node(node)
    assert spin_until(executor, lambda: all(
        p.node.count_subscribers(f'{ns}/carbody/rear/imu') == 1 for ns, p in probes.items()))
    assert root.node.count_subscribers('/carbody/rear/imu') == 0
    spin_until(executor, lambda: False, timeout=1.0)   # let DDS finish matching endpoints
    # the same 4-Hz sine, 0.4 m/s^2 on /veh1 and 0.8 on /veh2: N_MV is linear in it. 9 s:
    # 3 s of settling and the window's 5 1-s blocks, 1 s to spare
    stream(executor, {0.4: probes['/veh1'], 0.8: probes['/veh2']}, 9.0)

    def complete(probe):
        return any(dict(zip(m.name, m.position)).get('rear/warming_up') == 0.0
                   for m in probe.comfort)
    assert spin_until(executor, lambda: all(complete(p) for p in probes.values()))
    last = {ns: dict(zip(p.comfort[-1].name, p.comfort[-1].position))
            for ns, p in probes.items()}
    expected = 6 * 0.4 / math.sqrt(2) * weighting_magnitude(np.array([4.0]))[0]
    for p in POINTS:       # sinusoid: 1 % as in test_estimator (digital filter, blocks)
        assert last['/veh1'][f'{p}/n_mv_en12299'] == pytest.approx(expected, rel=0.01)
        assert last['/veh2'][f'{p}/n_mv_en12299'] == pytest.approx(2 * expected, rel=0.01)
    # every message on a vehicle's topic is that vehicle's: 0.4 and 0.8 never mix
    for ns, gain in (('/veh1', 1.0), ('/veh2', 2.0)):
        values = [v for m in probes[ns].comfort for n, v in zip(m.name, m.position)
                  if n.endswith('/n_mv_en12299') and math.isfinite(v)]
        assert values and all(v == pytest.approx(gain * expected, rel=0.05) for v in values)
    assert root.comfort == [] and root.cc == []
    seen = len(root.diagnostics)
    assert spin_until(executor, lambda: len(root.diagnostics) > seen + 2)
    statuses = {(s.name, s.hardware_id) for m in root.diagnostics[-4:] for s in m.status}
    assert {(f'{ns[1:]}/ride_comfort: {p}', f'ride_comfort/{vid}/{p}')
            for ns, vid in (('/veh1', 'ICE-1'), ('/veh2', 'ICE-2')) for p in POINTS} \
        == statuses
    executor.shutdown()
    for node in estimators.values():
        node.destroy_node()


def test_end_of_input_publishes_every_block_the_estimator_closed(context):
    # issue 19: 6 s of data in 1-s blocks. Blocks 1001..1005 close as data arrive; 1006
    # (its last sample 2 ms before its end) only when the input ends, as replay's finish
    # closes it. After end_input (the stop) every block of every point is out, each once,
    # under its own stamp.
    # /comfort/methods: with 2-block periods from the first valid block (1003 s, after 3 s of
    # settling), [1003, 1005) closes with the block ending 1005 while data come, [1005,
    # 1007) at the stop, cut at 1006 s; each once, with the values of the same samples
    # offline (bit for bit: the same code on the same samples, float64 on the wire)
    estimator = estimator_node(context, stale_timeout=30.0, evaluation_blocks=2)
    probe = Probe(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(estimator)
    executor.add_node(probe.node)
    assert spin_until(executor, lambda: all(
        probe.node.count_subscribers(f'/carbody/{p}/imu') >= 1 for p in POINTS))
    spin_until(executor, lambda: False, timeout=1.0)
    stream(executor, probe, 6.0)

    def published():
        return [(m.header.stamp.sec, n.split('/')[0]) for m in probe.comfort
                for n in m.name if n.endswith('/block_rms')]
    assert spin_until(executor, lambda: len(published()) >= 15)
    spin_until(executor, lambda: False, timeout=0.5)
    assert sorted(published()) == [(s, p) for s in range(1001, 1006) for p in sorted(POINTS)]
    assert [m.header.stamp.sec for m in probe.methods] == [1005]
    estimator.end_input()
    assert spin_until(executor, lambda: len(published()) >= 18 and len(probe.methods) >= 2,
                      timeout=10)
    spin_until(executor, lambda: False, timeout=0.5)
    assert sorted(published()) == [(s, p) for s in range(1001, 1007) for p in sorted(POINTS)]
    assert [m.header.stamp.sec for m in probe.methods] == [1005, 1006]
    offline = ComfortMonitor(list(POINTS), 500.0, 'en12299', 1.0, 2,
                             dict.fromkeys(POINTS, MountingSpec(auto=False)), units='m/s2')
    t = 1000 * NS + np.arange(6 * 500) * 2_000_000
    z = G + 0.4 * np.sin(2 * np.pi * 4.0 * (t - t[0]) / NS)       # what stream() sends
    for p in POINTS:
        offline.step(p, t, np.c_[np.zeros((len(t), 2)), z])
    offline.finish()
    for k, message in enumerate(probe.methods):
        live = dict(zip(message.name, message.position))
        for p in POINTS:
            period = offline.estimators[p].periods(1003 * NS)[k]
            assert [live[f'{p}/{key}'] for key in ('n_vd', 'vdv_z', 'sperling_wz_z',
                                                   'crest_factor_z', 'valid_blocks')] == \
                [period['n_vd'], period['iso2631']['vdv']['z'], period['sperling_wz']['z'],
                 period['iso2631']['crest_factor']['z'], period['valid_blocks']]
    assert [dict(zip(m.name, m.position))['rear/valid_blocks'] for m in probe.methods] == [2, 1]
    # each point's own topics: its part of the shared messages, under the field names alone
    kinds = {'methods': (probe.methods, METHOD_FIELDS), 'cc': (probe.cc, CC_FIELDS)}
    spin_until(executor, lambda: all(len(v) == len(kinds[k][0])
                                     for (_, k), v in probe.own.items()), timeout=5)
    for (p, kind), own in probe.own.items():
        shared, fields = kinds[kind]
        assert len(own) == len(shared) >= 2, (p, kind)
        for a, b in zip(shared, own):
            part = dict(zip(a.name, a.position))
            assert list(b.name) == list(fields) and b.header.stamp == a.header.stamp
            np.testing.assert_equal(list(b.position), [part[f'{p}/{f}'] for f in fields])
    # the statuses after the stop show each point's latest period
    status = {s.name: {v.key: v.value for v in s.values} for s in probe.diagnostics[-1].status}
    assert status['ride_comfort: front']['period_end_stamp'] == '1006.000'
    assert status['ride_comfort: front']['period_valid_blocks'] == '1'
    executor.shutdown()
    estimator.destroy_node()


def test_a_default_depth_subscriber_gets_every_block_of_the_warm_up_burst(context):
    # issue 20 (5): with mounting auto nothing is evaluated for 120 s of data, then every
    # block of the window closes at once (here 1-s blocks: ~120). Published in one go, a
    # subscriber of the default depth 10 kept 11 of 23 (5-s blocks; here, unpaced, 10 of
    # 124). Now each one arrives:
    # as many /comfort/n_mv stamps, /comfort/centre/n_mv values and /comfort/cc seconds as
    # the estimator closes offline on the same samples
    from ride_comfort_ros.interface.messages import ImuEncoder
    from ride_comfort_ros.model.imu import ImuSamples
    estimator = estimator_node(context, mounting=['auto'], stale_timeout=30.0)
    probe = Probe(context)
    values = []
    probe.node.create_subscription(JointState, '/comfort/centre/n_mv', values.append, 10)
    imu = probe.node.create_publisher(Imu, '/carbody/centre/imu', QoSProfile(
        depth=70000, reliability=ReliabilityPolicy.RELIABLE))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(estimator)
    executor.add_node(probe.node)
    assert spin_until(executor, lambda: imu.get_subscription_count() >= 1 and
                      probe.node.count_publishers('/comfort/n_mv') >= 1)
    spin_until(executor, lambda: False, timeout=1.0)
    t = 1000 * NS + np.arange(125 * 500) * 2_000_000
    force = np.zeros((len(t), 3))
    force[:, 2] = G + 0.4 * np.sin(2 * np.pi * 4.0 * (t - t[0]) / NS)
    rows = ImuEncoder('centre').encode(t, ImuSamples(force, np.zeros_like(force)))
    for i in range(0, len(rows), 250):           # 0.5 s of data, then the estimator drains
        for row in rows[i:i + 250]:
            imu.publish(row.tobytes())
        spin_until(executor, lambda: False, timeout=0.03)
    offline = ComfortMonitor(['centre'], 500.0, 'en12299', 1.0, 5, {})
    step = offline.step('centre', t, force)
    blocks, seconds = len(step.updates), len(step.continuous)
    assert blocks >= 120 and seconds >= 120              # the burst: the whole window
    assert spin_until(executor, lambda: len(values) >= blocks and len(probe.cc) >= seconds
                      and len(probe.comfort) >= blocks, timeout=30), \
        (blocks, seconds, len(values), len(probe.cc), len(probe.comfort))
    spin_until(executor, lambda: False, timeout=1.0)   # and no more than that
    assert [m.header.stamp.sec for m in probe.comfort] == [u.stamp_ns // NS for u in step.updates]
    assert len(values) == blocks and len(probe.cc) == seconds
    # the per-point topic is stamped and counts its window's valid blocks: none in the 3 s of
    # settling (1-s blocks), then 1, 2, ... up to the window's 5
    assert [m.header.stamp.sec for m in values] == [u.stamp_ns // NS for u in step.updates]
    assert [m.position[5] for m in values] == [float(u.valid_blocks) for u in step.updates]
    assert [m.position[5] for m in values][:9] == [0, 0, 0, 1, 2, 3, 4, 5, 5]
    executor.shutdown()
    estimator.destroy_node()


def test_data_problem_is_reported_and_other_points_go_on(context):
    estimator, probe = estimator_node(context), Probe(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(estimator)
    executor.add_node(probe.node)
    assert spin_until(executor, lambda: probe.node.count_subscribers('/carbody/rear/imu') >= 1)
    stream(executor, probe, 4.0, points=('centre', 'rear'), skip=(1002 * NS, 1002 * NS + 1))
    stream(executor, probe, 2.0, points=('centre',), start=1004 * NS)
    assert spin_until(executor, lambda: len(probe.diagnostics) > 0)
    assert spin_until(executor, lambda: len(probe.comfort) >= 3)
    values = dict(zip(probe.comfort[-1].name, probe.comfort[-1].position))
    assert values['centre/block_rms'] > 0
    executor.shutdown()
    estimator.destroy_node()


def test_a_mis_scaled_sensor_is_a_diagnostic_error_and_no_n_mv(context):
    # units auto (issue 18): a median |f| of 3.24 is neither 9.81 m/s^2 nor 1 g: after the
    # 10 s the units are read over, every point is ERROR with the median, and no N_MV
    estimator, probe, executor = matched(context, units='auto', stale_timeout=30.0)
    stream(executor, probe, 11.0, level=3.24)
    seen = len(probe.diagnostics)
    assert spin_until(executor, lambda: len(probe.diagnostics) > seen + 1)
    for s in probe.diagnostics[-1].status:
        assert s.level == bytes([2]) and 'median |f| 3.24 is neither' in s.message, s.message
    assert not probe.comfort            # no block, so no /comfort/n_mv message at all
    executor.shutdown()
    estimator.destroy_node()


def test_measured_rate_too_low_is_a_diagnostic_error(context):
    # rate measured from the stamps (auto): 50 Hz on the rear IMU cannot carry 30 Hz, so
    # that point goes to ERROR with the reason and is no longer evaluated; the node and the
    # other points go on
    estimator, probe, executor = matched(context, sample_rate='auto', stale_timeout=30.0)
    for k in range(50 * 12):                       # 12 s at 50 Hz
        probe.publish('rear', 1000 * NS + k * 20_000_000, G)
        if k % 25 == 0:
            for _ in range(60):
                executor.spin_once(timeout_sec=0.0)
    stream(executor, probe, 12.0, points=('centre',))

    def rear_error():
        if not probe.diagnostics:
            return False
        status = {s.hardware_id: s for s in probe.diagnostics[-1].status}
        return status['ride_comfort/rear'].level == bytes([2])
    assert spin_until(executor, rear_error, timeout=15)
    status = {s.hardware_id: s for s in probe.diagnostics[-1].status}
    assert 'sample rate 50 Hz' in status['ride_comfort/rear'].message
    assert status['ride_comfort/centre'].level != bytes([2])
    assert estimator.monitor.estimators['centre'].rate == 500.0
    executor.shutdown()
    estimator.destroy_node()


def test_estimator_rejects_bad_parameters(context):
    with pytest.raises(ParameterError, match="'imu_topics' has 2 entries"):
        estimator_node(context, imu_topics=['/a', '/b'])
    with pytest.raises(ParameterError, match="'weighting'"):
        estimator_node(context, weighting='none')
    with pytest.raises(RateError, match='sample rate 50 Hz'):
        estimator_node(context, sample_rate=50.0)
    with pytest.raises(ParameterError, match="mounting '1,2'"):
        estimator_node(context, mounting=['1,2'])


def sim_node(context, **overrides):
    params = [Parameter(k, value=v) for k, v in {
        'publish_clock': True, 'rate_factor': 0.0, 'duration': 3.0, **overrides}.items()]
    return TrackVehicleSim(context=context, parameter_overrides=params)


def test_simulator_publishes_sample_exact_imu_and_latched_prediction(context):
    sim, probe = sim_node(context), Probe(context)
    received = []
    qos = QoSProfile(depth=2000, reliability=ReliabilityPolicy.BEST_EFFORT)
    probe.node.create_subscription(Imu, '/carbody/front/imu', received.append, qos)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe.node)
    assert spin_until(executor, lambda: probe.node.count_publishers('/carbody/front/imu') >= 1)
    executor.add_node(sim)
    assert spin_until(executor, lambda: sim.finished and len(received) > 500)
    spin_until(executor, lambda: False, timeout=0.5)
    stamps = np.array([m.header.stamp.sec * NS + m.header.stamp.nanosec for m in received])
    steps = np.diff(stamps)
    assert np.all(steps % 2_000_000 == 0) and np.median(steps) == 2_000_000
    z = np.array([m.linear_acceleration.z for m in received])
    assert abs(z.mean() - G) < 0.05
    assert received[0].header.frame_id == 'carbody_front'
    assert received[0].orientation_covariance[0] == -1.0
    assert probe.predicted and 1.0 < probe.predicted[-1].position[0] < 3.0
    assert probe.track and list(probe.track[0].name) == ['axle_1', 'axle_2', 'axle_3',
                                                         'axle_4']
    executor.shutdown()
    sim.destroy_node()


def test_a_real_time_simulator_that_waited_stamps_from_its_start(context):
    # real time, its first sample held for readers that come 3 s late (the launch file's
    # wait_for_subscribers): the stamps begin when it starts, not when it was made (then
    # they lagged the clock by the whole wait). The start comes after the subscriptions,
    # so the first stamp is not before them, however loaded the machine
    sim = sim_node(context, publish_clock=False, rate_factor=1.0, duration=1.0,
                   wait_for_subscribers=1)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(sim)
    spin_until(executor, lambda: False, timeout=3.0)
    reader = rclpy.create_node('late_reader', context=context)
    received = []
    qos = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE)
    subscribed_ns = sim.get_clock().now().nanoseconds
    for p in POINTS:
        reader.create_subscription(Imu, f'/carbody/{p}/imu', received.append, qos)
    executor.add_node(reader)
    assert spin_until(executor, lambda: sim.finished and len(received) >= 3 * 500, timeout=30)
    first = min(m.header.stamp.sec * NS + m.header.stamp.nanosec for m in received)
    assert first >= subscribed_ns, (first - subscribed_ns) / NS
    executor.shutdown()
    reader.destroy_node()
    sim.destroy_node()


def test_simulator_parameters_at_run_time(context):
    sim = sim_node(context, duration=0.0, publish_clock=False)
    before = sim.sim.speed
    assert sim.set_parameters([Parameter('speed_kmh', value=200.0)])[0].successful
    assert sim.sim.speed == pytest.approx(200.0 / 3.6) and before == pytest.approx(250 / 3.6)
    bad = sim.set_parameters([Parameter('speed_kmh', value=-3.0)])[0]
    assert not bad.successful and 'out of range' in bad.reason       # the descriptor's range
    # issue 20 (6): a train standing at a platform; its predicted N_MV is 0 (no excitation)
    assert sim.set_parameters([Parameter('speed_kmh', value=0.0)])[0].successful
    assert sim.sim.speed == 0.0
    bad = sim.set_parameters([Parameter('speed_kmh', value=501.0)])[0]
    assert not bad.successful and 'out of range' in bad.reason       # MAX_SPEED_KMH
    assert sim.set_parameters([Parameter('speed_kmh', value=500.0)])[0].successful
    assert not sim.set_parameters([Parameter('carbody_mass', value=1.0)])[0].successful
    assert sim.set_parameters([Parameter('track_quality', value='high')])[0].successful
    assert not sim.set_parameters([Parameter('track_quality', value='mud')])[0].successful
    sim.destroy_node()


def test_integers_are_taken_for_double_parameters(context):
    # issue 20 (6): `ros2 param set ... speed_kmh 200` and `-p speed_kmh:=200` (YAML: an
    # integer) were refused as the wrong type; the descriptor's range still applies
    sim = sim_node(context, speed_kmh=200, duration=0, publish_clock=False)
    assert sim.sim.speed == pytest.approx(200 / 3.6)
    assert sim.get_parameter('speed_kmh').type_ == Parameter.Type.DOUBLE
    assert sim.set_parameters([Parameter('speed_kmh', value=180)])[0].successful
    assert sim.sim.speed == pytest.approx(180 / 3.6)
    bad = sim.set_parameters([Parameter('speed_kmh', value=501)])[0]
    assert not bad.successful and 'out of range' in bad.reason
    bad = sim.set_parameters([Parameter('speed_kmh', value='200')])[0]
    assert not bad.successful and 'Wrong parameter type' in bad.reason
    sim.destroy_node()
    estimator = estimator_node(context, stale_timeout=3, block_duration=5)
    assert estimator.stale_timeout == 3.0 and isinstance(estimator.stale_timeout, float)
    # a positive quantity's range no longer promises 0 (stale_timeout 0.0 was in the
    # descriptor's range and refused by the node): the range itself says > 0
    (descriptor,) = estimator.describe_parameters(['stale_timeout'])
    assert 0.0 < descriptor.floating_point_range[0].from_value < 1e-300
    estimator.destroy_node()
    with pytest.raises(ParameterError, match='stale_timeout'):
        estimator_node(context, stale_timeout=0.0)


def test_condition_monitoring_is_off_by_default(context):
    # issue 20 (5): on by default, against the simulated car as baseline, and without
    # /vehicle/speed its status went STALE every identify_period. Off with the package
    # config (the simulation launch and `run` turn it on): no condition status at all
    estimator = ComfortEstimator(context=context)
    assert estimator.condition is None
    probe = Probe(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(estimator)
    executor.add_node(probe.node)
    assert spin_until(executor, lambda: len(probe.diagnostics) >= 2)
    names = {s.name for m in probe.diagnostics for s in m.status}
    assert names == {f'ride_comfort: {p}' for p in POINTS}
    executor.shutdown()
    estimator.destroy_node()


def test_a_misspelt_parameter_is_refused(context):
    # issue 20 (2): `imu_topic:` (for imu_topics) was ignored; a parameter of the other
    # node (a shared /** section) and rclpy's own are not refused
    with pytest.raises(ParameterError, match="unknown parameter 'imu_topic'"):
        estimator_node(context, imu_topic='/imu/data')
    with pytest.raises(ParameterError, match="unknown parameter 'sped_kmh'"):
        sim_node(context, sped_kmh=200.0)
    estimator_node(context, speed_kmh=200.0, use_sim_time=False).destroy_node()


SEAT_TOPICS = {'floor': '/carbody/centre/imu', 'seat': '/seat_a/pan',
               'backrest': '/seat_a/back'}
# a sine per axis, m/s^2 and Hz: what N_VA takes of each sensor (floor z, pan y and z,
# backrest x), on gravity
SEAT_SINES = {'floor': [('z', 0.3, 2.0)], 'seat': [('y', 0.2, 1.0), ('z', 0.4, 4.0)],
              'backrest': [('x', 0.5, 6.0)]}
SEATS_FILE = ('comfort_estimator:\n  ros__parameters:\n    seats:\n      A:\n'
              '        floor: carbody/centre/imu\n        seat: /seat_a/pan\n'
              '        backrest: seat_a/back\n')


def seat_force(t, sines):
    f = np.zeros((len(t), 3))
    f[:, 2] = G
    for axis, amplitude, frequency in sines:
        f[:, 'xyz'.index(axis)] += amplitude * np.sin(2 * np.pi * frequency * (t - t[0]) / NS)
    return f


def test_a_params_file_with_a_seat_publishes_its_rolling_n_va_as_offline(context, tmp_path):
    # issue 22: a params file with `seats:` made the node refuse to start ("unknown
    # parameter 'seats.A.floor'"). Now ROS's flat seats.A.* are declared and the seat's
    # topics are points as replay makes them: the floor carbody/centre/imu is the point
    # centre, the pan and the (relative) backrest topic points of their own, the backrest
    # W_c weighted. 8 s of three sines in 1-s blocks, 5-block window: after 3 s of settling
    # blocks 1004..1008 are valid on all three, so one /comfort/seat/A/n_va per block end
    # 1001..1008 (the last at the stop), its valid blocks counting 0 0 0 1 2 3 4 5
    from ride_comfort_ros.comfort.complete_method import n_va, n_va_of_blocks
    from ride_comfort_ros.interface.messages import ImuEncoder
    from ride_comfort_ros.model.imu import ImuSamples
    path = tmp_path / 'seats.yaml'
    path.write_text(SEATS_FILE)
    estimator = ComfortEstimator(
        context=context, cli_args=['--ros-args', '--params-file', str(path)],
        parameter_overrides=[Parameter(k, value=v) for k, v in {
            'block_duration': 1.0, 'evaluation_blocks': 5, 'stale_timeout': 30.0,
            'sample_rate': 500.0, 'mounting': ['0,0,0'], 'units': 'm/s2',
            'identify_period': 0.0,
            **{f'qos_overrides.{t}.subscription.reliability': 'reliable'
               for t in SEAT_TOPICS.values()}}.items()])
    roles = {'floor': 'centre', 'seat': 'A/seat', 'backrest': 'A/backrest'}
    assert estimator.seat_roles == {'A': roles}
    assert [estimator.monitor.estimators[p].backrest for p in roles.values()] == \
        [False, False, True]
    probe = Probe(context)
    values = []
    probe.node.create_subscription(JointState, '/comfort/seat/A/n_va', values.append, 10)
    qos = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
    imu = {role: probe.node.create_publisher(Imu, topic, qos)
           for role, topic in SEAT_TOPICS.items()}
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(estimator)
    executor.add_node(probe.node)
    assert spin_until(executor, lambda: all(p.get_subscription_count() >= 1
                                            for p in imu.values()))
    spin_until(executor, lambda: False, timeout=1.0)   # let DDS finish matching endpoints
    t = 1000 * NS + np.arange(8 * 500) * 2_000_000
    force = {role: seat_force(t, sines) for role, sines in SEAT_SINES.items()}
    rows = {role: ImuEncoder(role).encode(t, ImuSamples(f, np.zeros_like(f)))
            for role, f in force.items()}
    for i in range(0, len(t), 250):             # 0.5 s of data, then the estimator drains
        for role, publisher in imu.items():
            for row in rows[role][i:i + 250]:
                publisher.publish(row.tobytes())
        spin_until(executor, lambda: False, timeout=0.03)
    assert spin_until(executor, lambda: len(values) >= 7, timeout=15)
    estimator.end_input()
    assert spin_until(executor, lambda: len(values) >= 8, timeout=10)
    spin_until(executor, lambda: False, timeout=0.3)
    assert [m.header.stamp.sec for m in values] == list(range(1001, 1009))
    assert [m.position[5] for m in values] == [0, 0, 0, 1, 2, 3, 4, 5]
    assert [m.position[6] for m in values] == [1, 1, 1, 1, 1, 1, 1, 0]     # warming_up
    # offline, the same samples through the same estimators: the same N_VA, float64 exactly
    offline = ComfortMonitor(list(roles.values()), 500.0, 'en12299', 1.0, 5,
                             dict.fromkeys(roles.values(), MountingSpec(auto=False)),
                             units='m/s2', backrests=frozenset({'A/backrest'}))
    for role, point in roles.items():
        offline.step(point, t, force[role])
    offline.finish()
    expected = n_va_of_blocks(*(offline.estimators[p].history.rows for p in roles.values()))
    assert expected['valid_blocks'] == 5
    np.testing.assert_equal(list(values[-1].position[:5]), [expected[k] for k in (
        'n_va', 'a_zp95_floor', 'a_ya95', 'a_za95', 'a_xd95')])
    # and the closed form: a sine's weighted rms is a |W(f)| / sqrt(2); 1 % as the other
    # node tests (digital filters at 500 Hz, 1-s blocks)

    def rms(amplitude, frequency, curve):
        return amplitude * weighting_magnitude(np.array([frequency]), 'en12299', curve)[0] \
            / math.sqrt(2)
    closed = n_va(rms(0.3, 2.0, 'z'), rms(0.2, 1.0, 'y'), rms(0.4, 4.0, 'z'),
                  rms(0.5, 6.0, 'wc'))
    assert values[-1].position[0] == pytest.approx(closed, rel=0.01)
    # its status, after the stop: the latest N_VA to 4 places, over the 5 blocks
    seen = len(probe.diagnostics)             # end_input published the statuses once more
    assert spin_until(executor, lambda: len(probe.diagnostics) > seen, timeout=3)
    status = {s.name: s for s in probe.diagnostics[-1].status}['ride_comfort: seat A']
    keys = {v.key: v.value for v in status.values}
    assert status.level == bytes([0]) and status.message.startswith(f'N_VA {closed:.2f} (')
    assert float(keys['n_va']) == pytest.approx(values[-1].position[0], abs=5e-5)
    assert keys['valid_blocks'] == '5' and keys['warming_up'] == 'false'
    executor.shutdown()
    estimator.destroy_node()


def test_a_bad_seat_is_refused_and_only_seats_names_are_accepted(context):
    # a backrest on a carbody point's topic (named absolute here, relative in the config):
    # W_c on x would change that point's N_MV; a name beside seats.* is still a typo
    seat = {'seats.A.floor': '/f', 'seats.A.seat': '/s'}
    with pytest.raises(ParameterError, match="seat 'A': backrest topic /carbody/rear/imu is "
                       "also point 'rear'"):
        estimator_node(context, **seat, **{'seats.A.backrest': '/carbody/rear/imu'})
    with pytest.raises(ParameterError, match="unknown parameter 'seat.A.backrest'"):
        estimator_node(context, **seat, **{'seat.A.backrest': '/b'})
    with pytest.raises(ParameterError, match="parameter 'seats.A.backrest': .*type"):
        estimator_node(context, **seat, **{'seats.A.backrest': 7})


def test_a_bad_seat_in_a_params_file_is_one_fatal_line_and_exit_2(tmp_path):
    # the node as launch starts it: a seat without its backrest ends it at start-up
    import subprocess
    import sys
    path = tmp_path / 'seats.yaml'
    path.write_text(SEATS_FILE.replace('        backrest: seat_a/back\n', ''))
    done = subprocess.run([sys.executable, '-m', 'ride_comfort_ros.nodes.comfort_estimator',
                           '--ros-args', '--params-file', str(path)],
                          capture_output=True, text=True, timeout=60)
    out = done.stdout + done.stderr
    fatal = [line for line in out.splitlines() if 'FATAL' in line]
    assert done.returncode == 2, out
    assert len(fatal) == 1 and "seat 'A': no backrest topic" in fatal[0], out
    assert 'Traceback' not in out


def test_simulator_rejects_bad_parameters(context):
    with pytest.raises(ParameterError, match="parameter 'carbody_mass': .*range"):
        sim_node(context, carbody_mass=-1.0)                # outside the descriptor's range
    with pytest.raises(ParameterError, match="parameter 'carbody_mass': .*range"):
        sim_node(context, carbody_mass=1.0e300)             # beyond the plausible range
    with pytest.raises(ParameterError, match="parameter 'speed_kmh': .*range"):
        sim_node(context, speed_kmh=-1.0)                   # 0 is standing; below, no speed
    with pytest.raises(ParameterError, match="parameter 'seed'"):
        sim_node(context, seed='seven')                     # wrong type
    with pytest.raises(ParameterError, match='give exactly one'):
        sim_node(context, EI=3.16e9, bending_frequency=8.0)
    node = sim_node(context, EI=3.16e9)             # EI alone replaces bending_frequency
    assert node.vehicle.EI == 3.16e9 and node.vehicle.bending_frequency is None
    node.destroy_node()


def test_estimator_identifies_a_weak_secondary_damper_and_warns(context):
    """Simulator (secondary damping halved) -> estimator with a 60-s identify_period."""
    from geometry_msgs.msg import TwistStamped
    from std_msgs.msg import String
    from ride_comfort_ros.config.parameters import load_config
    damping = load_config().vehicle.secondary_vertical_damping
    sim = sim_node(context, duration=75.0, rate_factor=16.0,
                   secondary_vertical_damping=damping / 2, wait_for_subscribers=1)
    estimator = estimator_node(context, identify_period=60.0, block_duration=5.0,
                               evaluation_blocks=60)
    probe = Probe(context)
    conditions, speeds = [], []
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    probe.node.create_subscription(String, '/vehicle/condition', conditions.append, latched)
    probe.node.create_subscription(TwistStamped, '/vehicle/speed', speeds.append, 100)
    executor = SingleThreadedExecutor(context=context)
    for node in (probe.node, estimator, sim):
        executor.add_node(node)
    assert spin_until(executor, lambda: bool(conditions), timeout=120.0)
    answer = json.loads(conditions[0].data)
    assert speeds and speeds[0].twist.linear.x == pytest.approx(250 / 3.6)
    assert answer['speed_kmh'] == pytest.approx(250.0)
    # 60 s of data: enough for the bending frequency (a sharp peak: within 1 %) and for a
    # damper at half its nominal value (50 % off, the rule's band is 15 %)
    assert answer['bending_frequency']['value'] == pytest.approx(8.0, rel=0.01)
    assert answer['verdicts']['secondary_damping_ratio'] == 'degraded'
    assert answer['change']['secondary_damping_ratio'] == pytest.approx(-0.5, abs=0.1)
    assert spin_until(executor, lambda: any(
        s.name == 'ride_comfort: condition' and s.level == bytes([1])  # WARN
        for m in probe.diagnostics[-2:] for s in m.status), timeout=5.0)
    (status,) = [s for s in probe.diagnostics[-1].status if s.name == 'ride_comfort: condition']
    assert status.message.startswith('degraded: secondary_damping_ratio')
    executor.shutdown()
    for node in (sim, estimator, probe.node):
        node.destroy_node()


def test_a_stop_heard_on_the_speed_topic_is_excluded_live_as_offline(context):
    # issue 28: live, the estimator reads /vehicle/speed (found on the graph) and a block
    # counts only above 10 km/h. 1-s blocks, 13 s of data on the centre point; the speed
    # is 20 m/s, 0 over [1008, 1011) s:
    # the blocks ending 1008 (its end sample reads 0) to 1011 are excluded; each block's
    # /comfort/<point>/located says so, with the same N_MV as offline bit for bit
    from geometry_msgs.msg import TwistStamped
    from ride_comfort_ros.ride.located import RideTrack
    from ride_comfort_ros.ride.running import LiveJudge
    from ride_comfort_ros.ride.speed import SpeedJudge
    estimator = estimator_node(context, stale_timeout=30.0)
    probe = Probe(context)
    speed = probe.node.create_publisher(TwistStamped, '/vehicle/speed',
                                        QoSProfile(depth=500,
                                                   reliability=ReliabilityPolicy.RELIABLE))
    located = []
    probe.node.create_subscription(JointState, '/comfort/centre/located', located.append, 100)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(estimator)
    executor.add_node(probe.node)
    assert spin_until(executor, lambda: len(estimator._ride) == 1 and all(
        probe.node.count_subscribers(f'/carbody/{p}/imu') >= 1 for p in POINTS))
    spin_until(executor, lambda: False, timeout=1.0)
    stamps = 1000 * NS + np.arange(170) * NS // 10
    speeds = np.where((stamps >= 1008 * NS) & (stamps < 1011 * NS), 0.0, 20.0)
    for stamp, v in zip(stamps.tolist(), speeds.tolist()):
        msg = TwistStamped()
        msg.header.stamp.sec, msg.header.stamp.nanosec = stamp // NS, stamp % NS
        msg.twist.linear.x = v
        speed.publish(msg)
    assert spin_until(executor, lambda: len(estimator.track.speed) == 170, timeout=10)
    stream(executor, probe, 13.0, points=('centre',))
    estimator.end_input()
    assert spin_until(executor, lambda: len(located) >= 13, timeout=15)
    spin_until(executor, lambda: False, timeout=0.5)
    live = {m.header.stamp.sec: dict(zip(m.name, m.position)) for m in located}
    assert [s for s, v in sorted(live.items()) if v['running'] == 0.0] == \
        [1008, 1009, 1010, 1011]
    # the speed at each running block's end: 20 m/s (the blocks ending 1008 and 1011 end on
    # a step of it), the fixture has no GNSS, so no position
    assert {s: v['speed_kmh'] for s, v in live.items() if v['running'] == 1.0} == \
        {s: pytest.approx(72.0) for s in range(1004, 1014) if not 1008 <= s <= 1011}
    # the blocks of the filters' settling (3 s) were not judged: their data excluded them
    assert [s for s, v in sorted(live.items()) if math.isnan(v['running'])] == \
        [1001, 1002, 1003]
    assert all(math.isnan(v['lat']) and math.isnan(v['lon']) for v in live.values())
    # offline: the same samples and speeds through the same estimator and judge
    track = RideTrack()
    track.add_speed(stamps, speeds)
    offline = ComfortMonitor(list(POINTS), 500.0, 'en12299', 1.0, 5,
                             dict.fromkeys(POINTS, MountingSpec(auto=False)), units='m/s2',
                             judge=LiveJudge(SpeedJudge(track, 10 / 3.6), 'auto'))
    t = 1000 * NS + np.arange(13 * 500) * 2_000_000
    z = G + 0.4 * np.sin(2 * np.pi * 4.0 * (t - t[0]) / NS)
    updates = []
    updates += offline.step('centre', t, np.c_[np.zeros((len(t), 2)), z]).updates
    updates += offline.finish().updates
    expected = {u.stamp_ns // NS: u.n_mv_en12299 for u in updates if u.point == 'centre'}
    assert set(expected) == set(live)
    for s, v in live.items():
        both_nan = math.isnan(v['n_mv_en12299']) and math.isnan(expected[s])
        assert v['n_mv_en12299'] == expected[s] or both_nan, s
    status = {s.name: {v.key: v.value for v in s.values} for s in probe.diagnostics[-1].status}
    assert status['ride_comfort: centre']['running'].startswith('speed above 10 km/h')
    assert status['ride_comfort: centre']['excluded_blocks'] == '4'
    executor.shutdown()
    estimator.destroy_node()


def test_a_holding_simulator_publishes_its_start_time_on_clock_without_advancing(context):
    # issue 30, 0: rosbag2's recorder under use_sim_time subscribes only after a first
    # /clock, and the simulator held its first sample (and its clock) until the recorder
    # had subscribed: both waited for ever. Holding, it now publishes the start time
    # (1000 s), not advancing; once a reader subscribes it runs and the clock moves on
    from rosgraph_msgs.msg import Clock
    sim = sim_node(context, publish_clock=True, rate_factor=4.0, duration=2.0,
                   wait_for_subscribers=1)
    probe = rclpy.create_node('clock_reader', context=context)
    clocks = []
    probe.create_subscription(Clock, '/clock', clocks.append, 100)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(sim)
    executor.add_node(probe)
    assert spin_until(executor, lambda: len(clocks) >= 5, timeout=15)
    assert sim.sim.samples == 0                   # still holding: nothing simulated
    assert {c.clock.sec * NS + c.clock.nanosec for c in clocks} == {1000 * NS}
    received = []
    for p in POINTS:
        probe.create_subscription(Imu, f'/carbody/{p}/imu', received.append,
                                  QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE))
    assert spin_until(executor, lambda: sim.finished, timeout=30)
    assert max(c.clock.sec * NS + c.clock.nanosec for c in clocks) >= 1001 * NS
    executor.shutdown()
    probe.destroy_node()
    sim.destroy_node()


def test_a_gnss_receiver_alone_found_by_type_gives_the_live_speed(context):
    # issue 28, review: no speed topic, only a receiver's NavSatFix on /fix (found by
    # type in the node's namespace, as nmea_navsat_driver names it): the speed comes
    # from the fixes (5 Hz, 20 m/s north), live as offline
    from sensor_msgs.msg import NavSatFix
    estimator = estimator_node(context, stale_timeout=30.0)
    probe = Probe(context)
    fix = probe.node.create_publisher(NavSatFix, '/fix', QoSProfile(
        depth=500, reliability=ReliabilityPolicy.RELIABLE))
    located = []
    probe.node.create_subscription(JointState, '/comfort/centre/located', located.append, 100)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(estimator)
    executor.add_node(probe.node)
    assert spin_until(executor, lambda: '/fix' in estimator._ride and all(
        probe.node.count_subscribers(f'/carbody/{p}/imu') >= 1 for p in POINTS))
    spin_until(executor, lambda: False, timeout=1.0)
    stamps = 1000 * NS + np.arange(90) * NS // 5
    for stamp in stamps.tolist():
        msg = NavSatFix()
        msg.header.stamp.sec, msg.header.stamp.nanosec = stamp // NS, stamp % NS
        msg.latitude = 48.0 + 20.0 * (stamp - 1000 * NS) / NS / 111_195.08
        msg.longitude = 11.0
        msg.status.status = 0           # STATUS_FIX (Jazzy's default is STATUS_NO_FIX, -1)
        fix.publish(msg)
    # a fix has its speed once the fixes reach 2.5 s past it: 90 - 13 of them by now
    assert spin_until(executor, lambda: len(estimator.track.fitted) >= 77, timeout=10)
    stream(executor, probe, 10.0, points=('centre',))
    estimator.end_input()
    assert spin_until(executor, lambda: len(located) >= 10, timeout=15)
    live = {m.header.stamp.sec: dict(zip(m.name, m.position)) for m in located}
    # every judged block ran, at 72 km/h (the 5-s fit of exact fixes: 1e-6 of it)
    assert [s for s, v in sorted(live.items()) if v['running'] == 1.0] == \
        list(range(1004, 1011))
    assert all(v['speed_kmh'] == pytest.approx(72.0, rel=1e-4)
               for s, v in live.items() if 1002 <= s <= 1010)
    assert live[1010]['lat'] == pytest.approx(48.0 + 200.0 / 111_195.08, abs=1e-9)
    status = {s.name: {v.key: v.value for v in s.values} for s in probe.diagnostics[-1].status}
    assert status['ride_comfort: centre']['running'] == 'speed above 10 km/h (gnss /fix)'
    executor.shutdown()
    estimator.destroy_node()

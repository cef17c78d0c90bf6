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
The nodes at rate factors 1, 4, 16 and as fast as they go: throughput, losses, CPU, latency.

Per rate factor, the simulator node and the estimator node run as processes (DDS on
loopback, shared memory, a domain of its own); this process listens to one IMU topic and
to /comfort/n_mv. Two estimator intakes, in the same run:

* ``drained`` (the package): raw subscriptions drained by the estimator's timer with
  ``take_message`` and batch-decoded by the bag reader's decoder;
* ``callback`` (the baseline, the previous path): one executor callback per message,
  each an rclpy ``Imu`` object whose fields are copied into lists.

Printed per case: simulated seconds per wall second reached, IMU messages per second, the
estimator's losses (gap incidents it reported), its CPU (% of one core, from /proc over
the simulated span) and, at real time, the latency from a block's end stamp to the arrival
of its /comfort/n_mv (median and max, wall clock).

Run: python bench/bench_nodes.py [--seconds S] [--factors 1,4,16,0] [--compare 1,8,16]
(S: simulated seconds above real time; default 120). At real time the drained intake also
runs without the identification's spectra (identify_period 0), to show their cost.

Then, per ``--compare`` factor, live against offline (issue 19): ``ride-comfort run`` (30 s
at real time, else S), and every block rms it published on /comfort/n_mv against
``ride-comfort replay`` of its bag (test/live_vs_replay.py, the test's comparison): blocks
valid offline, published live, published twice, missing live, differing beyond 1e-4.
"""

import argparse
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
from loopback_dds import use_loopback_dds  # noqa: E402, I100 - the one place for DDS settings

NS = 1_000_000_000
CLK_TCK = os.sysconf('SC_CLK_TCK')
FACTORS = (1.0, 4.0, 16.0, 0.0)


def _callback_node():
    """Return the estimator with the previous intake: an executor callback per Imu object."""
    import copy
    from rclpy.qos_overriding_options import QoSOverridingOptions
    from ride_comfort_ros.nodes.comfort_estimator import ComfortEstimator, SENSOR_QOS
    from sensor_msgs.msg import Imu

    class CallbackEstimator(ComfortEstimator):

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            for sub in self._intake.values():
                self.destroy_subscription(sub)
            self._intake = {}
            self._buffers = {p: ([], []) for p in self.points}
            for point in self.points:
                self.create_subscription(Imu, self._topics[point], self._receiver(point),
                                         copy.copy(SENSOR_QOS),
                                         qos_overriding_options=QoSOverridingOptions
                                         .with_default_policies())

        def _receiver(self, point):
            stamps, values = self._buffers[point]

            def receive(msg):
                a = msg.linear_acceleration
                stamps.append(msg.header.stamp.sec * NS + msg.header.stamp.nanosec)
                values.append((a.x, a.y, a.z))
                self._last_arrival[point] = time.monotonic()
            return receive

        def _take(self, point):
            stamps, values = self._buffers[point]
            if not stamps:
                return None
            t = np.array(stamps, dtype=np.int64)
            x = np.array(values, dtype=float).reshape(-1, 3)
            del stamps[:len(t)], values[:len(t)]
            return t, x
    return CallbackEstimator


def _cpu_seconds(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def case(intake: str, factor: float, seconds: float, extra: tuple[str, ...] = ()) -> dict:
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from ride_comfort_ros.interface.topics import RELIABLE, SENSOR
    from ride_comfort_ros.nodes.recorder import QOS, stamp_ns, take_all
    from sensor_msgs.msg import Imu, JointState
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('bench_listener', context=context)
    imu = node.create_subscription(Imu, '/carbody/centre/imu', lambda m: None, QOS[SENSOR],
                                   raw=True)
    comfort = node.create_subscription(JointState, '/comfort/n_mv', lambda m: None,
                                       QOS[RELIABLE], raw=True)
    log = tempfile.NamedTemporaryFile('w+', suffix='.log', delete=False)
    # the intake reliable, as `ride-comfort run` sets it (the simulator offers reliable)
    reliable = [a for p in ('centre', 'front', 'rear') for a in (
        '-p', f'qos_overrides./carbody/{p}/imu.subscription.reliability:=reliable')]
    est = subprocess.Popen([sys.executable, __file__, '--node', intake, '--ros-args', '-p',
                            "mounting:=['0,0,0']", '-p', 'sample_rate:=500.0', *reliable,
                            *extra],
                           stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    while node.count_subscribers('/carbody/centre/imu') < 2:
        time.sleep(0.05)
    # every IMU topic has the estimator; the listener (centre only) matched before that
    sim_args = ['-p', f'duration:={seconds:.1f}', '-p', 'wait_for_subscribers:=1']
    if factor != 1.0:
        sim_args += ['-p', 'publish_clock:=true', '-p', f'rate_factor:={factor:.1f}']
    sim = subprocess.Popen([sys.executable, '-m', 'ride_comfort_ros.nodes.track_vehicle_sim',
                            '--ros-args', *sim_args], stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, start_new_session=True)
    first = last = None
    cpu0 = None
    n_imu = 0
    imu_stamps, imu_arrivals, blocks = [], [], []   # ns; blocks: (end stamp, arrival)
    while sim.poll() is None:
        got = take_all(imu)
        if got:
            now = time.monotonic()
            if first is None:
                first, cpu0 = now, _cpu_seconds(est.pid)
            last, n_imu = now, n_imu + len(got)
            imu_stamps += [stamp_ns(d) for d, _ in got]
            imu_arrivals += [info['received_timestamp'] for _, info in got]
        blocks += [(stamp_ns(d), info['received_timestamp']) for d, info in take_all(comfort)]
        time.sleep(0.002)
    cpu1 = _cpu_seconds(est.pid)
    deadline = time.monotonic() + 3.0
    while time.monotonic() < deadline:      # the last blocks
        blocks += [(stamp_ns(d), info['received_timestamp']) for d, info in take_all(comfort)]
        time.sleep(0.01)
    # latency: a block's /comfort/n_mv arrival after the arrival (here) of the block's last
    # sample, both receive times of this process; the stamps are only used to pair them
    stamps = np.array(imu_stamps, np.int64)
    latencies = []
    for end, arrival in blocks:
        k = np.searchsorted(stamps, end) - 1
        if 0 <= k < len(stamps):
            latencies.append((arrival - imu_arrivals[k]) / NS)
    est.send_signal(signal.SIGINT)
    est.wait(30)
    node.destroy_node()
    context.try_shutdown()
    text = Path(log.name).read_text(errors='replace')
    os.unlink(log.name)
    span = (last - first) if first is not None and last is not None else float('nan')
    return {'intake': intake, 'factor': factor, 'sim_per_wall': seconds / span,
            'imu_per_s': 3 * n_imu / span, 'gaps': len(re.findall(r': gap at ', text)),
            'cpu': 100.0 * (cpu1 - cpu0) / span if cpu0 is not None else float('nan'),
            'latency': latencies, 'listener_imu': n_imu}


def compare(factors, seconds: float) -> None:
    """Print live against replay, block for block, per rate factor (issue 19)."""
    from live_vs_replay import run_and_compare
    print('\nlive vs replay  factor  run wall s  blocks: valid offline, live, twice, missing, '
          'unknown, differ (worst relative)')
    for factor in factors:
        with tempfile.TemporaryDirectory() as tmp:
            start = time.monotonic()
            c, done = run_and_compare(Path(tmp), factor, 30.0 if factor == 1.0 else seconds)
            wall = time.monotonic() - start
        if done.returncode != 0:
            print(f'{"":14s}  {factor:6g}  run failed: {done.stderr.strip()[-200:]}')
            continue
        print(f'{"":14s}  {factor:6g}  {wall:10.1f}  {c.offline_valid}, {c.live}, '
              f'{len(c.twice)}, {len(c.missing)}, {len(c.unknown)}, {len(c.differ)} '
              f'({c.worst:.1e})', flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--seconds', type=float, default=120.0)
    parser.add_argument('--node', choices=('drained', 'callback'))
    parser.add_argument('--factors', default=','.join(f'{f:g}' for f in FACTORS),
                        help='rate factors to run (0: as fast as it goes)')
    parser.add_argument('--compare', default='1,8,16',
                        help='rate factors of the live-vs-replay comparison (empty: none)')
    args, ros_args = parser.parse_known_args()
    if args.node:                          # a child: run one estimator node
        from ride_comfort_ros.nodes.comfort_estimator import ComfortEstimator
        from ride_comfort_ros.nodes.runner import run
        factory = ComfortEstimator if args.node == 'drained' else _callback_node()
        sys.exit(run('comfort_estimator', factory, ros_args))
    use_loopback_dds()
    factors = [float(f) for f in args.factors.split(',') if f]
    if factors:
        print('intake    factor  sim s/wall s  IMU msg/s  gap incidents  estimator CPU  '
              'latency median / max')
    for factor in factors:
        # simulated seconds: 30 s at real time, else the given span (a few wall seconds)
        seconds = 30.0 if factor == 1.0 else args.seconds
        # at real time also the drained intake without identification's spectra (the
        # simulation launch keeps them: identify_period 600 s; the config's default is 0)
        identify = ('-p', 'identify_period:=600.0')       # as the simulation launch runs it
        variants = [('drained', identify), ('callback', identify)] + (
            [('drained', ('-p', 'identify_period:=0.0'))] if factor == 1.0 else [])
        for intake, extra in variants:
            r = case(intake, factor, seconds, extra)
            lat = (f"{1000 * np.median(r['latency']):.0f} / {1000 * max(r['latency']):.0f} ms"
                   if r['latency'] and factor == 1.0 else '-')
            name = 'max' if factor == 0 else f'{factor:g}'
            label = intake + (', no identify' if 'identify_period:=0.0' in extra else '')
            print(f"{label:9s} {name:>6s}  {r['sim_per_wall']:12.1f}  {r['imu_per_s']:9.0f}  "
                  f"{r['gaps']:13d}  {r['cpu']:12.1f} %  {lat}", flush=True)
    compare([float(f) for f in args.compare.split(',') if f], args.seconds)


if __name__ == '__main__':
    main()

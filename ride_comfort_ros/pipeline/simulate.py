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
A simulated run into a bag: track -> vehicle -> IMU -> estimator, recorded as it goes.

It streams in chunks with bounded memory and writes through ``bags.writer.BagWriter``, which
closes the bag on any exit: an error or Ctrl-C keeps everything written so far.
"""

from __future__ import annotations

from pathlib import Path
import sys
from typing import Callable, Sequence

import numpy as np

from .records import (add_summary, closing, ComfortOutputs, ComfortRecord, conclude,
                      conclude_running, EstimatorSettings, measured_spectra, START_NS)
from .route import RouteSettings
from .. import interrupts
from ..bags.writer import BagWriter, DEFAULT_COMPRESSION
from ..comfort.estimator import ComfortMonitor
from ..interface.messages import (gnss_message, ImuEncoder, predicted_message, speed_message,
                                  speed_stamps, TrackEncoder)
from ..interface.topics import (GNSS_TOPIC, imu_topic, IMU_TYPE, JOINT_STATE_TYPE, NAVSAT_TYPE,
                                PREDICTED_TOPIC, SPEED_TOPIC, SPEED_TYPE, TRACK_TOPIC)
from ..model.gnss import GnssReceiver
from ..model.imu import imu_samples
from ..model.prediction import predict
from ..model.simulation import TrackVehicleSimulation
from ..model.track import OMEGA_C, OMEGA_R
from ..model.vehicle import POINT_NAMES
from ..model.vehicle_parameters import VehicleParameters
from ..ride.located import RideTrack
from ..ride.running import end_of_input, make_judge


def _progress(done: float, total: float, width: int = 40) -> None:
    if not sys.stderr.isatty():
        return
    filled = int(width * done / total) if total else width
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done:7.1f} / "
                     f'{total:g} s simulated')
    if done >= total:
        sys.stderr.write('\n')
    sys.stderr.flush()


def simulate(vehicle: VehicleParameters, speed: float, duration: float,
             roughness: float, seed: int, sample_rate: float, out: Path,
             estimator: EstimatorSettings = EstimatorSettings(), chunk_seconds: float = 1.0,
             progress: Callable[[float, float], None] = _progress,
             compression: str = DEFAULT_COMPRESSION, custom_data: dict[str, str] | None = None,
             force: bool = False, route: RouteSettings = RouteSettings()) -> ComfortRecord:
    """
    Run track -> vehicle -> IMU -> estimator at ``speed`` (m/s), recording to ``out``.

    The estimator runs as it would on the recorded bag (``replay`` gives the same numbers).
    SIGINT/SIGTERM (``interrupts.Interrupted``) ends the run early: what was simulated is
    evaluated, the bag closed, and ``record.interrupted`` says which signal it was.
    ``route``: on a route ``speed`` is the cruise speed, /vehicle/speed follows the speed
    profile and /vehicle/gnss/fix is written; its rough sections apply with or without one.
    """
    motion = route.motion(loaded, speed) if (loaded := route.load()) is not None else None
    # the vehicle's steps (here its settling) run held: scipy's lfilter can turn an
    # interrupt raised inside it into a ValueError; the loop's first check raises it
    with interrupts.held():
        sim = TrackVehicleSimulation(vehicle, speed, roughness, seed, sample_rate, START_NS,
                                     motion=motion, sections=route.sections)
    receiver = route.receiver(motion, sample_rate, seed) if motion is not None else None
    points = list(POINT_NAMES)
    # the running rule on the simulated speed (and fixes), as replay reads them from the bag
    record = ComfortRecord(points)
    record.sources = {'speed': {'topic': SPEED_TOPIC, 'type': SPEED_TYPE}}
    if receiver is not None:
        record.sources['gnss'] = {'topic': GNSS_TOPIC, 'type': NAVSAT_TYPE}
    ride = RideTrack()
    judge = make_judge(estimator.running, ride, True, estimator.min_speed)
    monitor = estimator.monitor(points, judge=judge)
    predicted = predict(sim.model, speed, roughness, estimator.weighting).n_mv[0, 0]
    encoders = [ImuEncoder(p) for p in points]
    track = TrackEncoder()
    total = int(round(duration * sample_rate))
    chunk = max(1, int(round(chunk_seconds * sample_rate)))
    with BagWriter(out, compression, custom_data, force, '--out') as writer:
        for p in points:
            writer.add_topic(imu_topic(p), IMU_TYPE)      # offered as the simulator node does
        writer.add_topic(TRACK_TOPIC, JOINT_STATE_TYPE)
        writer.add_topic(PREDICTED_TOPIC, JOINT_STATE_TYPE, transient_local=True)
        writer.add_topic(SPEED_TOPIC, SPEED_TYPE)
        if receiver is not None:
            writer.add_topic(GNSS_TOPIC, NAVSAT_TYPE)
        outputs = ComfortOutputs(writer, points, estimator.block_duration,
                                 histories=monitor.histories(), track=ride)
        writer.write(PREDICTED_TOPIC, START_NS, predicted_message(START_NS, points, predicted))
        done = 0
        try:
            while done < total:
                interrupts.check()
                n = min(chunk, total - done)
                with interrupts.held():     # as above: lfilter could mask the signal
                    c = sim.step(n)
                # the speed and fixes first: the blocks this chunk closes are judged on them
                stamps = speed_stamps(c.stamps_ns, START_NS)
                speeds = c.speed[np.searchsorted(c.stamps_ns, stamps)]
                for stamp, v in zip(stamps, speeds):
                    writer.write(SPEED_TOPIC, stamp, speed_message(stamp, v))
                ride.add_speed(np.asarray(stamps, np.int64), speeds)
                if receiver is not None:
                    write_fixes(writer, receiver, sim, done, done + n, ride)
                for i, p in enumerate(points):
                    samples = imu_samples(c.carbody, i)
                    rows = encoders[i].encode(c.stamps_ns, samples)
                    writer.write_rows(imu_topic(p), c.stamps_ns, rows)
                    # a step is never left half-way, nor its outputs unwritten: a signal
                    # held through the step was raised at its end, and the step's updates
                    # were lost (a point whose 120-s mounting window it released had none)
                    with interrupts.held():
                        result = monitor.step(p, c.stamps_ns, samples.linear_acceleration)
                        record.add(result)
                        outputs.add(result.updates, result.continuous)
                writer.write_rows(TRACK_TOPIC, c.stamps_ns,
                                  track.encode(c.stamps_ns, c.irregularity, c.irregularity_rate))
                done += n
                progress(done / sample_rate, duration)
        except KeyboardInterrupt as exc:     # evaluate and close what was simulated
            record.interrupted = interrupts.signum(exc)
        record.duration = done / sample_rate
        # from here a signal is held: the evaluation and the bag are completed first
        with interrupts.held():
            ride.finish()
            end_of_input(judge)
            result = monitor.finish()
            record.add(result)
            outputs.add(sorted(result.updates, key=lambda u: (u.stamp_ns, u.point)),
                        sorted(result.continuous, key=lambda c: (c.stamp_ns, c.point)))
            outputs.flush()
            add_summary(writer, monitor, predicted=dict(zip(points, map(float, predicted))))
            writer.close()
    record.interrupted = record.interrupted or interrupts.take()
    record.messages_written = writer.count
    record.track, record.first_stamp = ride, START_NS
    conclude(record, monitor, estimator)
    conclude_running(record, monitor, judge, estimator)
    record.warnings += closing(writer)
    record.summary['predicted'] = dict(zip(points, map(float, predicted)))
    return record


def write_fixes(writer: BagWriter, receiver: GnssReceiver, sim: TrackVehicleSimulation,
                first: int, end: int, ride: RideTrack | None = None) -> None:
    """Write the GNSS fixes taken at samples ``first`` <= k < ``end`` of ``sim`` (to ``ride``)."""
    fixes = receiver.fixes(first, end)
    stamps = sim.stamps_ns(fixes.samples)
    for stamp, lat, lon, alt in zip(stamps, fixes.latitude, fixes.longitude, fixes.altitude):
        writer.write(GNSS_TOPIC, int(stamp),
                     gnss_message(int(stamp), lat, lon, alt, receiver.covariance))
    if ride is not None and len(stamps):
        ride.add_fixes(np.asarray(stamps, np.int64), fixes.latitude, fixes.longitude,
                       np.zeros(len(stamps), np.int8))


def ride_spectra(vehicle: VehicleParameters, speed: float, roughness: float, seed: int,
                 durations: Sequence[float], sample_rate: float = 500.0,
                 segment: float | None = None, noise: float = 0.0,
                 track_shape: tuple[float, float] | None = None) -> dict[float, dict]:
    """
    Return the estimator's spectra of a simulated ride, without a bag: duration -> spectra.

    Track -> vehicle -> IMU -> the estimator's intake (rate from the stamps, mounting from
    the first 120 s, resampler) with spectra on, as ``replay`` runs it on the bag that
    ``simulate`` would write (``test_identify.py`` checks the two agree); one ride, its
    first ``d`` seconds for every ``d`` in ``durations``. ``speed`` in m/s. ``noise``: rms
    (m/s^2) of white sensor noise added to each axis of each IMU (seeded by ``seed``).
    ``track_shape``: the track spectrum's corners (Omega_c, Omega_r), rad/m; ORE B176's
    if None.
    """
    from ..condition.identification import SEGMENT
    omega_c, omega_r = (OMEGA_C, OMEGA_R) if track_shape is None else track_shape
    sim = TrackVehicleSimulation(vehicle, speed, roughness, seed, sample_rate, START_NS,
                                 (float(omega_c), float(omega_r)))
    points = list(POINT_NAMES)
    monitors = {d: ComfortMonitor(points, spectrum_segment=segment or SEGMENT)
                for d in durations}
    out: dict[float, dict] = {}
    rng = np.random.default_rng([seed, 12299])
    done, chunk = 0, int(10 * sample_rate)
    while monitors:
        c = sim.step(chunk)
        done += chunk
        forces = [imu_samples(c.carbody, i).linear_acceleration
                  + (rng.normal(0.0, noise, (chunk, 3)) if noise else 0.0)
                  for i in range(len(points))]
        for d, monitor in list(monitors.items()):
            keep = min(chunk, int(round(d * sample_rate)) - (done - chunk))
            for p, force in zip(points, forces):
                monitor.step(p, c.stamps_ns[:keep], force[:keep])
            if keep < chunk or done >= d * sample_rate:
                monitor.finish()
                out[d] = measured_spectra(monitor)
                del monitors[d]
    return out

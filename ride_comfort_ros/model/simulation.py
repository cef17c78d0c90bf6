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
The running vehicle: seeded track under four axles, discretised vehicle, carbody motion.

``TrackVehicleSimulation.step(n)`` returns the next ``n`` samples with sample-exact stamps;
the offline ``simulate`` command and the ``track_vehicle_sim`` node both drive this class.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .route import RouteMotion
from .state_space import CarbodyOutputs, DiscreteVehicle
from .track import (AxleTrackInput, OMEGA_C, OMEGA_R, RouteTrackInput, ScaleMap,
                    SeekableTrackProfile, TrackProfile)
from .vehicle import VehicleModel
from .vehicle_parameters import VehicleParameters

NS = 1_000_000_000
PREROLL = 20.0   # s run before the first sample: ~18 time constants of the slowest mode
TRACK_MARGIN = 100.0   # m of track before a route's start (a reversed run's axles stand there)


@dataclass(frozen=True)
class SimulationChunk:
    """``n`` consecutive samples of the run."""

    stamps_ns: np.ndarray          # (n,) int64, header stamps
    irregularity: np.ndarray       # (n, 4) m, under axles 1..4
    irregularity_rate: np.ndarray  # (n, 4) m/s
    carbody: CarbodyOutputs        # (n, points) each
    speed: np.ndarray              # (n,) m/s, the running speed at each sample


class TrackVehicleSimulation:
    """
    Streaming run of the vehicle over random track; speed (m/s) and roughness changeable.

    The vehicle starts at rest ``PREROLL`` seconds before the first returned sample, so the
    returned record is stationary (the track itself starts stationary). ``track_shape``:
    the track spectrum's corners (Omega_c, Omega_r) in rad/m, ORE B176's by default.

    ``motion`` (a ``RouteMotion``): the train runs a route by its speed profile instead of
    at the constant ``speed``, standing at its start through the preroll; the track is then
    a profile in route coordinates from ``TRACK_MARGIN`` m before the route's first point,
    the same for every run of a seed whatever its direction and start. ``sections``: the
    rough sections' amplitude factor (``track.section_map``), in route coordinates, or
    without a route in m of track from the carbody centre's place at the first sample.
    """

    def __init__(self, vehicle: VehicleParameters, speed: float, roughness: float,
                 seed: int, sample_rate: float, start_ns: int = 0,
                 track_shape: tuple[float, float] = (OMEGA_C, OMEGA_R),
                 motion: RouteMotion | None = None, sections: ScaleMap | None = None):
        self.model = VehicleModel(vehicle)
        self.vehicle = DiscreteVehicle(self.model, sample_rate)
        self.sample_rate = float(sample_rate)
        self.motion = motion
        preroll = int(round(PREROLL * sample_rate))
        self.track: AxleTrackInput | RouteTrackInput
        if motion is None:
            start = -speed * PREROLL + float(self.model.axle_positions.min())
            profile = TrackProfile(1.0, seed, start=start - 1.0, shape=track_shape)
            self.track = AxleTrackInput(profile, self.model.axle_positions, sample_rate,
                                        speed, roughness, start_position=-speed * PREROLL,
                                        sections=sections)
        else:
            self.track = RouteTrackInput(
                SeekableTrackProfile(1.0, seed, start=-TRACK_MARGIN, shape=track_shape),
                self.model.axle_positions, sample_rate, motion, roughness, sections, preroll)
        self.start_ns = int(start_ns)
        self._period_ns = NS / self.sample_rate
        self.samples = 0
        for done in range(0, preroll, 1000):
            self._advance(min(1000, preroll - done))

    @property
    def speed(self) -> float:
        """Return the running speed, in m/s."""
        return self.track.speed

    def set_speed(self, speed: float) -> None:
        """Run at ``speed`` (m/s) from the next sample on (not on a route: ValueError)."""
        if isinstance(self.track, RouteTrackInput):
            raise ValueError('on a route the speed follows its profile')
        self.track.set_speed(speed)

    def set_roughness(self, roughness: float) -> None:
        self.track.set_roughness(roughness)

    def _advance(self, n: int) -> tuple[np.ndarray, np.ndarray, CarbodyOutputs, np.ndarray]:
        if isinstance(self.track, RouteTrackInput):
            eta, eta_dot, speed = self.track.step(n)
        else:
            speed = np.full(n, self.track.speed)
            eta, eta_dot = self.track.step(n)
        return eta, eta_dot, self.vehicle.step(eta, eta_dot), speed

    def stamps_ns(self, k: np.ndarray) -> np.ndarray:
        """Return the stamps (ns) of samples ``k`` (0: the first) of this run."""
        return self.start_ns + np.round(np.asarray(k, dtype=np.float64)
                                        * self._period_ns).astype(np.int64)

    def step(self, n: int) -> SimulationChunk:
        """Simulate the next ``n`` samples."""
        stamps = self.stamps_ns(np.arange(self.samples, self.samples + n))
        eta, eta_dot, carbody, speed = self._advance(n)
        self.samples += n
        return SimulationChunk(stamps, eta, eta_dot, carbody, speed)

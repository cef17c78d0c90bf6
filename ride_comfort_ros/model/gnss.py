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
A GNSS receiver on the carbody: fixes of the train's route position with seeded noise.

The antenna is at the carbody centre; its true position is the route's at the centre's
route coordinate (``RouteMotion``), altitude the route's. Each fix adds an error in the
local east, north and up directions: standard deviation ``sigma`` (m) on east and north,
``VERTICAL_FACTOR`` times that on up, white from fix to fix or, with a correlation time
tau > 0, a first-order Gauss-Markov process (``e_j = rho e_{j-1} + sqrt(1 - rho^2) sigma
w_j``, ``rho = exp(-dt / tau)``, stationary from the first fix). Random numbers come in
blocks of ``BLOCK`` fixes seeded by ``SeedSequence([seed, STREAM, block])``, so the fixes
depend on the seed only, not on how the run is chunked.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from scipy.signal import lfilter

from .route import radii, RouteMotion

VERTICAL_FACTOR = 2.0    # GNSS height errors are about twice the horizontal ones
STREAM = 0x474E5353      # 'GNSS': keeps these numbers apart from the track's


@dataclass(frozen=True)
class Fixes:
    """GNSS fixes at samples ``samples`` of the run; arrays (n,)."""

    samples: np.ndarray      # int64, index of the IMU sample each fix is taken at
    latitude: np.ndarray     # deg WGS84
    longitude: np.ndarray    # deg WGS84
    altitude: np.ndarray     # m


class GnssReceiver:
    """
    Fixes at ``rate`` Hz: fix j at the sample nearest ``j / rate`` s (sample 0 at t = 0).

    ``sigma`` (m): horizontal noise per axis; ``correlation_time`` (s, 0: white).
    ``covariance`` is the NavSatFix diagonal (east, north, up) in m^2.
    """

    BLOCK = 1024

    def __init__(self, motion: RouteMotion, sample_rate: float, rate: float, sigma: float,
                 correlation_time: float, seed: int):
        self.motion = motion
        self.sample_rate = float(sample_rate)
        self.rate = float(rate)
        self.sigma = np.array([sigma, sigma, VERTICAL_FACTOR * sigma], dtype=float)
        self.covariance = self.sigma ** 2
        self.rho = math.exp(-1.0 / (self.rate * correlation_time)) if correlation_time > 0 \
            else 0.0
        self.seed = int(seed)
        self._next = 0                        # index of the next fix
        self._noise = np.empty((0, 3))        # unit noise of fixes _first.._first + len
        self._first = 0
        self._state: np.ndarray | None = None     # last unit error (for the AR(1) recursion)
        self._block = 0

    def _sample_of(self, j: np.ndarray) -> np.ndarray:
        return np.round(j * (self.sample_rate / self.rate)).astype(np.int64)

    def _draw(self) -> None:
        rng = np.random.Generator(np.random.PCG64(
            np.random.SeedSequence([self.seed, STREAM, self._block])))
        w = rng.standard_normal((self.BLOCK, 3))
        gain = math.sqrt(1.0 - self.rho ** 2)
        if not self.rho:
            e = w
        elif self._state is None:         # stationary start: the first error is N(0, 1)
            e = np.empty_like(w)
            e[0] = w[0]
            e[1:], _ = lfilter([gain], [1.0, -self.rho], w[1:], axis=0,
                               zi=(self.rho * w[0])[None, :])
        else:
            e, _ = lfilter([gain], [1.0, -self.rho], w, axis=0,
                           zi=(self.rho * self._state)[None, :])
        self._state = e[-1]
        self._block += 1
        self._noise = np.vstack([self._noise, e])

    def fixes(self, first_sample: int, end_sample: int) -> Fixes:
        """Every fix taken at samples ``first_sample`` <= k < ``end_sample``, in order."""
        taken = []
        while self._sample_of(np.array(self._next)) < end_sample:
            if self._sample_of(np.array(self._next)) >= first_sample:
                taken.append(self._next)
            self._next += 1
        j = np.array(taken, dtype=np.int64)
        while self._first + len(self._noise) < self._next:
            self._draw()
        unit = self._noise[j - self._first] if len(j) else np.empty((0, 3))
        drop = self._next - self._first
        self._noise, self._first = self._noise[drop:], self._first + drop
        samples = self._sample_of(j)
        coordinate, _ = self.motion.at(samples / self.sample_rate)
        latitude, longitude, altitude = self.motion.route.locate(coordinate)
        error = unit * self.sigma
        meridian, prime = radii(latitude)
        return Fixes(samples,
                     latitude + np.degrees(error[:, 1] / meridian),
                     longitude + np.degrees(error[:, 0] / (prime * np.cos(np.radians(latitude)))),
                     altitude + error[:, 2])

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
The vehicle in discrete time: the shared VehicleModel, discretised for a sample rate.

Continuous system ``x' = A x + B u``, ``x = [p, p']``, ``u = [eta (4), eta' (4)]`` from
``VehicleModel.state_matrices``; outputs the vertical acceleration, the local rotation
and its rate at the carbody points. Discretised by ``scipy.signal.cont2discrete`` with a
first-order hold: the poles are exact (``e^{pT}``, so the discrete system is stable whenever
the vehicle is) and the track input is taken piecewise linear between samples.

Simulation runs in the modal coordinates of the discrete system: 14 independent complex
first-order recursions, each one ``scipy.signal.lfilter`` call per chunk, with state kept
between chunks (same numbers however the run is chunked, up to rounding).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from scipy import signal

from .vehicle import POINT_NAMES, VehicleModel
from ..errors import ModelError

# Below this the first-order-hold input error at 20 Hz exceeds ~13 % (sinc^2(f/fs)); at
# 100 Hz it is 13 %, at 200 Hz 3.3 %, at 500 Hz 0.5 %.
MINIMUM_SAMPLE_RATE = 100.0      # Hz
SAMPLES_PER_FASTEST_MODE = 10    # the fastest pole must be resolved by this many samples


@dataclass(frozen=True)
class CarbodyOutputs:
    """One chunk of simulated carbody motion at the points, each (n, points)."""

    acceleration: np.ndarray     # m/s^2, vertical, world frame (no gravity)
    rotation: np.ndarray         # rad, local carbody pitch (nose up positive)
    rotation_rate: np.ndarray    # rad/s


def output_matrices(model: VehicleModel) -> tuple[np.ndarray, np.ndarray]:
    """C (outputs, 14) and D (outputs, 8) for [acceleration, rotation, rotation_rate]."""
    n = model.mass.shape[0]
    m_inv = np.linalg.inv(model.mass)
    points = model.point_displacement
    zeros = np.zeros_like(model.point_rotation)
    c = np.vstack([points @ m_inv @ np.hstack([-model.stiffness, -model.damping]),
                   np.hstack([model.point_rotation, zeros]),
                   np.hstack([zeros, model.point_rotation])])
    d = np.vstack([points @ m_inv @ np.hstack([model.track_stiffness, model.track_damping]),
                   np.zeros((2 * len(points), 2 * model.track_stiffness.shape[1]))])
    assert c.shape[1] == 2 * n
    return c, d


def minimum_sample_rate(model: VehicleModel) -> float:
    """Lowest sample rate (Hz) accepted for ``model``."""
    a, _, _ = model.state_matrices
    fastest = float(np.max(np.abs(np.linalg.eigvals(a)))) / (2.0 * math.pi)
    return max(MINIMUM_SAMPLE_RATE, SAMPLES_PER_FASTEST_MODE * fastest)


class DiscreteVehicle:
    """Streaming discrete-time vehicle: ``step(eta, eta_dot) -> CarbodyOutputs``."""

    def __init__(self, model: VehicleModel, sample_rate: float):
        if not (math.isfinite(sample_rate) and sample_rate > 0.0):
            raise ModelError(f'sample_rate = {sample_rate}: must be a positive number (Hz)')
        lowest = minimum_sample_rate(model)
        if sample_rate < lowest:
            raise ModelError(f'sample_rate = {sample_rate:g} Hz is too low for the vehicle '
                             f'model: need at least {lowest:g} Hz')
        self.model = model
        self.sample_rate = float(sample_rate)
        a, b_eta, b_deta = model.state_matrices
        c, d = output_matrices(model)
        ad, bd, cd, dd, _ = signal.cont2discrete((a, np.hstack([b_eta, b_deta]), c, d),
                                                 1.0 / sample_rate, method='foh')
        if not all(np.all(np.isfinite(m)) for m in (ad, bd, cd, dd)):
            raise ModelError(f'discretised vehicle at {sample_rate:g} Hz is not finite (its '
                             'parameters overflow the model)')
        self.discrete = (ad, bd, cd, dd)
        poles, vectors = np.linalg.eig(ad)
        if np.max(np.abs(poles)) >= 1.0:
            raise ModelError(f'discretised vehicle at {sample_rate:g} Hz is unstable '
                             f'(largest |pole| = {np.max(np.abs(poles)):.6f})')
        self.poles = poles
        self._input = np.linalg.solve(vectors, bd)          # modal input matrix (14, 8)
        self._output = cd @ vectors                          # (outputs, 14)
        self._feedthrough = dd
        self._modal_state = np.zeros(len(poles), dtype=complex)   # vehicle at rest
        self.n_points = len(POINT_NAMES)

    def step(self, eta: np.ndarray, eta_dot: np.ndarray) -> CarbodyOutputs:
        """Advance by ``len(eta)`` samples; ``eta``, ``eta_dot`` are (n, axles)."""
        u = np.vstack([np.asarray(eta, dtype=float).T, np.asarray(eta_dot, dtype=float).T])
        drive = self._input @ u.astype(complex)                 # (14, n): modes in rows
        modal = np.empty_like(drive)
        for k, pole in enumerate(self.poles):
            # q[n+1] = pole q[n] + drive[n], output from q[n]: with b = [0, 1] and
            # zi = q[0], lfilter returns q[0..n-1] and its final state is q[n]
            modal[k], final = signal.lfilter([0.0, 1.0], [1.0, -pole], drive[k],
                                             zi=[self._modal_state[k]])
            self._modal_state[k] = final[0]
        y = ((self._output @ modal).real + self._feedthrough @ u).T
        p = self.n_points
        return CarbodyOutputs(acceleration=y[:, :p], rotation=y[:, p:2 * p],
                              rotation_rate=y[:, 2 * p:])

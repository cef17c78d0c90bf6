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
Vertical track irregularity: the ORE B176 spectrum (eq. 35-37).

Convention (ERRATA item 7): Omega is the wavenumber (rad/m) and S is two-sided in the Fourier
convention ``sigma^2 = (1/2pi) int_{-inf}^{inf} S dOmega = (1/pi) int_0^inf S dOmega``.
"""

from __future__ import annotations

import numpy as np

from .errors import ParameterError
from .parameters import TRACK_QUALITIES

OMEGA_C = 0.8246   # rad/m
OMEGA_R = 0.0206   # rad/m
ROUGHNESS_A = {'high': 4.032e-7, 'low': 1.080e-6}   # rad*m


def roughness_for(track_quality: str) -> float:
    """Coefficient A (rad*m) of a named track quality level."""
    try:
        return ROUGHNESS_A[track_quality]
    except KeyError:
        raise ParameterError(f"track quality {track_quality!r}: must be one of "
                             f"{', '.join(TRACK_QUALITIES)}") from None


def spatial_psd(wavenumber: np.ndarray, roughness: float) -> np.ndarray:
    """S(Omega) of eq. (35), m^2/(rad/m), at wavenumber Omega (rad/m)."""
    w2 = np.square(wavenumber)
    return roughness * OMEGA_C ** 2 / ((w2 + OMEGA_R ** 2) * (w2 + OMEGA_C ** 2))


def temporal_psd(omega: np.ndarray, speed: np.ndarray | float, roughness: float) -> np.ndarray:
    """G(omega) = S(omega/V)/V of eq. (36)-(37), m^2/(rad/s); ``speed`` V in m/s."""
    return spatial_psd(np.asarray(omega) / speed, roughness) / speed


def variance(roughness: float) -> float:
    """sigma^2 = (1/pi) int_0^inf S dOmega in closed form (m^2)."""
    # int_0^inf dx / ((x^2+r^2)(x^2+c^2)) = pi / (2 r c (r + c))
    return roughness * OMEGA_C ** 2 / (2.0 * OMEGA_R * OMEGA_C * (OMEGA_R + OMEGA_C))


KMH = 1.0 / 3.6   # m/s per km/h: speed is in km/h only at the user interface

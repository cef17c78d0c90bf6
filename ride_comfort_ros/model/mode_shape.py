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
First symmetric bending mode of the free-free Euler-Bernoulli carbody beam (eq. 2-4).

The eigenfunction is eq. (2) as printed, normalised as printed, with x measured from one
carbody end. beta*L is the first non-zero root of cos(bL) cosh(bL) = 1 (eq. 4), so the
shape does not depend on EI; only the frequency does.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import integrate, optimize


@lru_cache(maxsize=1)
def first_free_free_root() -> float:
    """First non-zero root of cos(x) cosh(x) - 1 = 0 (eq. 4), about 4.7300."""
    return float(optimize.brentq(lambda x: np.cos(x) * np.cosh(x) - 1.0, 4.0, 5.5, xtol=1e-14))


@dataclass(frozen=True)
class BendingModeShape:
    """X_c(x) of eq. (2) for a beam of length ``length`` (m); x in m from one end."""

    length: float

    @property
    def beta(self) -> float:
        """Return the wavenumber of the first bending mode, in 1/m."""
        return first_free_free_root() / self.length

    @property
    def _sigma(self) -> float:
        bl = first_free_free_root()
        return (np.sin(bl) - np.sinh(bl)) / (np.cos(bl) - np.cosh(bl))

    def value(self, x: np.ndarray | float) -> np.ndarray:
        """X_c(x), dimensionless."""
        bx = self.beta * np.asarray(x, dtype=float)
        return np.sin(bx) + np.sinh(bx) - self._sigma * (np.cos(bx) + np.cosh(bx))

    def slope(self, x: np.ndarray | float) -> np.ndarray:
        """dX_c/dx (1/m)."""
        bx = self.beta * np.asarray(x, dtype=float)
        return self.beta * (np.cos(bx) + np.cosh(bx) - self._sigma * (np.sinh(bx) - np.sin(bx)))

    def curvature(self, x: np.ndarray | float) -> np.ndarray:
        """d²X_c/dx² (1/m²)."""
        bx = self.beta * np.asarray(x, dtype=float)
        return self.beta ** 2 * (-np.sin(bx) + np.sinh(bx)
                                 - self._sigma * (np.cosh(bx) - np.cos(bx)))

    def integral_of_square(self) -> float:
        """∫₀ᴸ X_c² dx (m); the modal mass is rho_c times this (eq. 12)."""
        return _integral(self, 'value')

    def integral_of_curvature_square(self) -> float:
        """∫₀ᴸ (X_c'')² dx (1/m³); the modal stiffness is EI times this (docs/model.md)."""
        return _integral(self, 'curvature')


@lru_cache(maxsize=64)
def _integral(shape: BendingModeShape, function: str) -> float:
    # cached: parameter sweeps rebuild the model many times with the same carbody length
    f = getattr(shape, function)
    return integrate.quad(lambda x: f(x) ** 2, 0.0, shape.length,
                          epsabs=0.0, epsrel=1e-12, limit=200)[0]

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
The paper's parameter studies (section 7): speed, traction stiffness and damping sweeps.

Every function returns N_MV (eq. 47) as an array indexed (bending frequency, swept value,
point) so that figures, tables, tests and benchmarks share one computation. Speeds are in
m/s (convert km/h with ``track.KMH`` at the user interface).
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
from scipy import optimize

from .prediction import predict
from .vehicle import VehicleModel, with_primary_damping_ratio, with_secondary_damping_ratio
from .vehicle_parameters import VehicleParameters

BENDING_FREQUENCIES = (6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0)   # Hz, Fig. 4-6

Values = Sequence[float] | np.ndarray     # a grid of values: a list or an array


def _grid(base: VehicleParameters, bending_frequencies: Values,
          values: Values, vary: Callable[[VehicleParameters, float], VehicleParameters],
          speed: float, roughness: float, weighting: str) -> np.ndarray:
    models = [VehicleModel(vary(base.replace(bending_frequency=float(fb)), float(x)))
              for fb in bending_frequencies for x in values]
    n_mv = predict(models, speed, roughness, weighting).n_mv[:, 0, :]
    return n_mv.reshape(len(bending_frequencies), len(values), -1)


def speed_sweep(base: VehicleParameters, bending_frequencies: Values,
                speeds: Values, roughness: float,
                weighting: str = 'en12299') -> np.ndarray:
    """N_MV against speed (Fig. 4); one eigendecomposition per bending frequency."""
    models = [VehicleModel(base.replace(bending_frequency=float(fb)))
              for fb in bending_frequencies]
    return predict(models, np.asarray(speeds, dtype=float), roughness,
                   weighting).n_mv


def traction_sweep(base: VehicleParameters, bending_frequencies: Values,
                   traction_stiffness: Values, speed: float, roughness: float,
                   weighting: str = 'en12299') -> np.ndarray:
    """N_MV against ``traction_stiffness`` 2k_xc (N/m) (Fig. 5, Table 4)."""
    return _grid(base, bending_frequencies, traction_stiffness,
                 lambda p, k: p.replace(traction_stiffness=k), speed, roughness, weighting)


def secondary_damping_sweep(base: VehicleParameters, bending_frequencies: Values,
                            ratios: Values, speed: float, roughness: float,
                            weighting: str = 'en12299') -> np.ndarray:
    """N_MV against the secondary damping ratio zeta_zc (Fig. 6)."""
    return _grid(base, bending_frequencies, ratios, with_secondary_damping_ratio,
                 speed, roughness, weighting)


def primary_damping_sweep(base: VehicleParameters, bending_frequencies: Values,
                          ratios: Values, speed: float, roughness: float,
                          weighting: str = 'en12299') -> np.ndarray:
    """N_MV against the primary damping ratio zeta_zb (Fig. 7, Table 6)."""
    return _grid(base, bending_frequencies, ratios, with_primary_damping_ratio,
                 speed, roughness, weighting)


def optimal_secondary_damping(base: VehicleParameters, bending_frequency: float,
                              speed: float, roughness: float, weighting: str = 'en12299',
                              ratios: Values = tuple(np.linspace(0.02, 0.5, 40))
                              ) -> np.ndarray:
    """(zeta_zc, N_MV min) per point (Table 5): grid bracket, then bounded Brent search."""
    grid = np.asarray(ratios, dtype=float)
    coarse = secondary_damping_sweep(base, [bending_frequency], grid, speed,
                                     roughness, weighting)[0]
    out = np.empty((coarse.shape[1], 2))
    for point in range(coarse.shape[1]):
        i = int(np.argmin(coarse[:, point]))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]

        def n_mv(ratio: float, point: int = point) -> float:
            return float(secondary_damping_sweep(base, [bending_frequency], [ratio],
                                                 speed, roughness, weighting)[0, 0, point])
        best = optimize.minimize_scalar(n_mv, bounds=(lo, hi), method='bounded',
                                        options={'xatol': 1e-4})
        out[point] = best.x, best.fun
    return out

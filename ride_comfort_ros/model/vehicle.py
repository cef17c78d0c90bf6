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
The 7-degree-of-freedom flexible-carbody vehicle (paper section 2-3): one source of truth.

Coordinates ``p = [z_c, theta_c, T_c, z_b1, theta_b1, z_b2, theta_b2]``: carbody bounce (m),
pitch (rad), bending modal coordinate (m), and bounce/pitch of bogie 1 (the front, leading
bogie) and bogie 2. Pitch angles are nose-up positive, so a point ``s`` metres ahead of the
carbody centre moves by ``+s * theta`` (docs/model.md). Axle 1 is the leading axle.

The equations of motion (23), ``M p'' + C p' + K p = R eta + P eta'``, are assembled from the
potential energy of every spring and the dissipation of every damper (docs/model.md): each
element has an elongation ``e . p + g . eta`` and contributes ``k e e^T`` to K and ``-k e g^T``
to R. This gives the corrected, symmetric eq. (15)-(22) without transcribing matrix A.
The spectral prediction and the time-domain simulator both import these matrices.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
import math

import numpy as np
from scipy.linalg import eigh

from .mode_shape import BendingModeShape
from .vehicle_parameters import VehicleParameters
from ..errors import ModelError

DOF_NAMES = ('carbody_bounce', 'carbody_pitch', 'carbody_bending',
             'bogie1_bounce', 'bogie1_pitch', 'bogie2_bounce', 'bogie2_pitch')
N_DOF = len(DOF_NAMES)
N_AXLES = 4
POINT_NAMES = ('centre', 'front', 'rear')
Z_C, TH_C, T_C, Z_B1, TH_B1, Z_B2, TH_B2 = range(N_DOF)


@dataclass(frozen=True)
class Element:
    """A Kelvin-Voigt spring-damper: elongation = coords . p + track . eta."""

    name: str
    stiffness: float
    damping: float
    coords: np.ndarray          # (N_DOF,)
    track: np.ndarray           # (N_AXLES,)


@dataclass(frozen=True)
class BendingModal:
    """Modal properties of the carbody bending mode (eq. 11-14, docs/model.md)."""

    shape: BendingModeShape
    mass: float                 # kg, m_mc
    stiffness: float            # N/m, k_mc
    damping: float              # N*s/m, c_mc
    epsilon: float              # X_c at the bogie pivots (eq. 13)
    slope_front: float          # dX_c/ds at the front pivot, s forward (1/m); -lambda
    centre_value: float         # X_c(L/2)

    @property
    def frequency(self) -> float:
        """Return the uncoupled bending mode frequency, in Hz."""
        return math.sqrt(self.stiffness / self.mass) / (2.0 * math.pi)


def bending_modal(params: VehicleParameters) -> BendingModal:
    """Mode shape values, modal mass, stiffness and damping of the bending mode."""
    shape = BendingModeShape(params.carbody_length)
    half = params.carbody_length / 2.0
    a_c = params.bogie_pivot_distance / 2.0
    rho = params.carbody_mass / params.carbody_length
    mass = params.modal_mass if params.modal_mass is not None \
        else rho * shape.integral_of_square()
    if params.EI is not None:
        stiffness = params.EI * shape.integral_of_curvature_square()   # docs/model.md
    else:           # VehicleParameters holds exactly one of EI and bending_frequency
        assert params.bending_frequency is not None
        stiffness = mass * (2.0 * math.pi * params.bending_frequency) ** 2
    damping = 2.0 * params.bending_damping_ratio * math.sqrt(stiffness * mass)
    # x runs from the front end (x = L/2 - s); l_1 = L/2 - a_c is the front pivot.
    return BendingModal(
        shape=shape, mass=mass, stiffness=stiffness, damping=damping,
        epsilon=float(shape.value(half - a_c)),
        slope_front=-float(shape.slope(half - a_c)),
        centre_value=float(shape.value(half)))


class VehicleModel:
    """
    Matrices of eq. (23) and the carbody output points, from one parameter set.

    ``mass``, ``damping``, ``stiffness``: (7, 7). ``track_stiffness`` R and
    ``track_damping`` P: (7, 4), acting on the irregularity under axles 1..4 (m, m/s).
    ``point_displacement``: (3, 7) rows giving the vertical carbody displacement at the
    centre, front and rear pivot; ``point_rotation``: the local carbody rotation there.
    """

    def __init__(self, params: VehicleParameters):
        self.parameters = params
        self.bending = bending_modal(params)
        self.elements = tuple(self._elements())
        self.mass = np.diag([params.carbody_mass, params.carbody_pitch_inertia,
                             self.bending.mass, params.bogie_mass,
                             params.bogie_pitch_inertia, params.bogie_mass,
                             params.bogie_pitch_inertia])
        self.stiffness, self.track_stiffness = self._assemble('stiffness')
        self.damping, self.track_damping = self._assemble('damping')
        half_pivot = params.bogie_pivot_distance / 2.0
        half_base = params.bogie_wheelbase / 2.0
        # metres ahead of the carbody centre; axle 1 (leading) meets the track first
        self.axle_positions = np.array([half_pivot + half_base, half_pivot - half_base,
                                        -half_pivot + half_base, -half_pivot - half_base])
        self.point_positions = np.array([0.0, half_pivot, -half_pivot])
        b = self.bending
        self.point_displacement = np.zeros((len(POINT_NAMES), N_DOF))
        self.point_rotation = np.zeros((len(POINT_NAMES), N_DOF))
        for row, (s, x_value, x_slope) in enumerate(
                [(0.0, b.centre_value, 0.0),
                 (half_pivot, b.epsilon, b.slope_front),
                 (-half_pivot, b.epsilon, -b.slope_front)]):
            self.point_displacement[row, [Z_C, TH_C, T_C]] = [1.0, s, x_value]
            self.point_rotation[row, [TH_C, T_C]] = [1.0, x_slope]

    def _elements(self):
        p = self.parameters
        b = self.bending
        a_c = p.bogie_pivot_distance / 2.0
        a_b = p.bogie_wheelbase / 2.0
        for bogie, (z_b, th_b, side) in enumerate([(Z_B1, TH_B1, 1.0), (Z_B2, TH_B2, -1.0)]):
            n = bogie + 1
            rot_c = _row({TH_C: 1.0, T_C: side * b.slope_front})  # carbody rotation at pivot
            yield Element(f'secondary_vertical_{n}', p.secondary_vertical_stiffness,
                          p.secondary_vertical_damping,
                          _row({Z_C: 1.0, TH_C: side * a_c, T_C: b.epsilon, z_b: -1.0}),
                          np.zeros(N_AXLES))
            yield Element(f'secondary_pitch_{n}', p.secondary_pitch_stiffness,
                          p.secondary_pitch_damping, rot_c - _row({th_b: 1.0}),
                          np.zeros(N_AXLES))
            # the rod sits h_c below the neutral axis and h_b above the bogie centre
            yield Element(f'traction_{n}', p.traction_stiffness, p.traction_damping,
                          p.traction_height_carbody * rot_c
                          + _row({th_b: p.traction_height_bogie}), np.zeros(N_AXLES))
            for k, axle_side in enumerate((1.0, -1.0)):
                axle = 2 * bogie + k
                track = np.zeros(N_AXLES)
                track[axle] = -1.0
                yield Element(f'primary_vertical_axle{axle + 1}',
                              p.primary_vertical_stiffness / 2.0,
                              p.primary_vertical_damping / 2.0,
                              _row({z_b: 1.0, th_b: axle_side * a_b}), track)
        yield Element('carbody_bending', b.stiffness, b.damping, _row({T_C: 1.0}),
                      np.zeros(N_AXLES))

    def _assemble(self, attribute: str) -> tuple[np.ndarray, np.ndarray]:
        coords = np.array([e.coords for e in self.elements])            # (elements, dof)
        track = np.array([e.track for e in self.elements])              # (elements, axles)
        value = np.array([getattr(e, attribute) for e in self.elements])
        # sum over elements of value * e e^T and -value * e g^T; symmetrised because a
        # matrix product does not promise bitwise symmetry
        matrix = (coords.T * value) @ coords
        return 0.5 * (matrix + matrix.T), -(coords.T * value) @ track

    @cached_property
    def state_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        First-order form ``x' = A x + B_eta eta + B_deta eta'`` with ``x = [p, p']``.

        Returns ``(A, B_eta, B_deta)`` of shapes (14, 14), (14, 4), (14, 4).
        """
        if not all(np.all(np.isfinite(m)) for m in (self.mass, self.stiffness, self.damping)):
            # the contract's bounds keep a vehicle finite; this names a breach (a library
            # caller's own parameters) instead of numpy's "must not contain infs or NaNs"
            raise ModelError('vehicle matrices are not finite (its parameters overflow the '
                             'model)')
        m_inv = np.linalg.inv(self.mass)
        a = np.block([[np.zeros((N_DOF, N_DOF)), np.eye(N_DOF)],
                      [-m_inv @ self.stiffness, -m_inv @ self.damping]])
        zeros = np.zeros((N_DOF, N_AXLES))
        b_eta = np.vstack([zeros, m_inv @ self.track_stiffness])
        b_deta = np.vstack([zeros, m_inv @ self.track_damping])
        return a, b_eta, b_deta

    def natural_modes(self) -> list[tuple[float, str, float]]:
        """
        Coupled undamped modes: (frequency Hz, dominant motion, its kinetic-energy share).

        The dominant motion is the group of coordinates (see MODE_GROUPS) holding the
        largest share of the mode's kinetic energy ``phi_i M_ii phi_i``.
        """
        eigenvalues, vectors = eigh(self.stiffness, self.mass)
        modes = []
        for value, phi in zip(eigenvalues, vectors.T):
            energy = np.diag(self.mass) * phi ** 2
            shares = {name: energy[list(dofs)].sum() / energy.sum()
                      for name, dofs in MODE_GROUPS.items()}
            name = max(shares, key=lambda n: shares[n])
            modes.append((float(np.sqrt(value) / (2.0 * np.pi)), name, float(shares[name])))
        return modes


MODE_GROUPS = {'carbody bounce': (Z_C,), 'carbody pitch': (TH_C,),
               'carbody bending': (T_C,), 'bogie bounce': (Z_B1, Z_B2),
               'bogie pitch': (TH_B1, TH_B2)}


def _row(entries: dict[int, float]) -> np.ndarray:
    row = np.zeros(N_DOF)
    for index, value in entries.items():
        row[index] = value
    return row


def secondary_damping_ratio(params: VehicleParameters) -> float:
    """zeta_zc = 4c_zc / (2 sqrt(4k_zc m_c)) of eq. (48), both bogies on the carbody."""
    return 2.0 * params.secondary_vertical_damping / (
        2.0 * math.sqrt(2.0 * params.secondary_vertical_stiffness * params.carbody_mass))


def primary_damping_ratio(params: VehicleParameters) -> float:
    """zeta_zb = 4c_zb / (2 sqrt(4k_zb m_b)) of eq. (48), one bogie on its axles."""
    return params.primary_vertical_damping / (
        2.0 * math.sqrt(params.primary_vertical_stiffness * params.bogie_mass))


def with_secondary_damping_ratio(params: VehicleParameters, ratio: float) -> VehicleParameters:
    """Parameters with 2c_zc set for damping ratio ``ratio`` at fixed k and m (eq. 48)."""
    return params.replace(secondary_vertical_damping=params.secondary_vertical_damping
                          * ratio / secondary_damping_ratio(params))


def with_primary_damping_ratio(params: VehicleParameters, ratio: float) -> VehicleParameters:
    """Parameters with 4c_zb set for damping ratio ``ratio`` at fixed k and m (eq. 48)."""
    return params.replace(primary_vertical_damping=params.primary_vertical_damping
                          * ratio / primary_damping_ratio(params))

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
Frequency-domain comfort prediction (paper sections 4-6).

Each vehicle's first-order system is diagonalised once (``x' = A x + ...``, ``A = V L V^-1``,
batched over a parameter grid); every frequency response is then a sum over the 14 poles, a
matrix product with no linear solve per frequency. Speed only enters through the axle phase
delays ``exp(i w s_j / V)`` (eq. 24-25) and the track PSD (eq. 37), so a speed sweep reuses
the per-axle responses, which are computed once per vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence

import numpy as np
from scipy import integrate

from .track import temporal_psd
from .vehicle import VehicleModel
from ..comfort.indices import gaussian_n_mv
from ..comfort.weighting import weighting_magnitude
from ..errors import ModelError

F_MAX = 100.0                          # Hz; docs/model.md: integration range 0-100 Hz
# 0.01 Hz resolves the narrowest feature, the bending peak (2 zeta f ~ 0.24 Hz wide); above
# F_FINE the response is smooth (geometric-filtering ripple >= 2 Hz period) and coarser.
F_FINE, STEP_FINE, STEP_COARSE = 30.0, 0.01, 0.05
MODELS_PER_CHUNK = 16
FREQUENCY_BLOCK = 256                  # frequencies per block in ModalResponse


def frequency_grid(f_max: float = F_MAX) -> np.ndarray:
    """Integration grid (Hz) from 0 to ``f_max``: fine below 30 Hz, coarser above."""
    fine = np.linspace(0.0, min(F_FINE, f_max), int(round(min(F_FINE, f_max) / STEP_FINE)) + 1)
    if f_max <= F_FINE:
        return fine
    n = int(round((f_max - F_FINE) / STEP_COARSE))
    return np.concatenate([fine, np.linspace(F_FINE, f_max, n + 1)[1:]])


class ModalResponse:
    """
    Per-axle displacement responses of the carbody points for a stack of vehicles.

    The eigendecomposition is the only speed-independent work; it is done here, once.
    """

    def __init__(self, models: VehicleModel | Sequence[VehicleModel]):
        self.models = [models] if isinstance(models, VehicleModel) else list(models)
        a, b_eta, b_deta = (np.stack(m) for m in zip(*(v.state_matrices for v in self.models)))
        poles, vectors = np.linalg.eig(a)                      # (n, 14), (n, 14, 14)
        inverse = np.linalg.inv(vectors)
        n_dof = self.models[0].mass.shape[0]
        output = np.stack([v.point_displacement for v in self.models]) @ vectors[:, :n_dof, :]
        self.poles = poles
        # residues (n, modes, points, axles): output[:, p, k] * (V^-1 B)[:, k, a]
        self._res_eta = output.transpose(0, 2, 1)[..., None] * (inverse @ b_eta)[:, :, None, :]
        self._res_deta = output.transpose(0, 2, 1)[..., None] * (inverse @ b_deta)[:, :, None, :]
        self.axle_positions = np.stack([v.axle_positions for v in self.models])   # (n, axles)
        n, k = self._res_eta.shape[:2]
        e, d = self._res_eta.reshape(n, k, -1), self._res_deta.reshape(n, k, -1)
        upper = self.poles.imag > 1e-9 * np.abs(self.poles)
        self._paired = bool(np.all(upper.sum(axis=1) == k // 2)) and k % 2 == 0
        if self._paired:
            # every pole has its conjugate (real A): sum each pair as one real-coefficient
            # second-order term, half the modes and real residue matrices
            order = np.argsort(~upper, axis=1, kind='stable')[:, :k // 2]
            p = np.take_along_axis(self.poles, order, axis=1)[:, :, None]
            r0 = np.take_along_axis(e, order[:, :, None], axis=1)
            r1 = np.take_along_axis(d, order[:, :, None], axis=1)
            self._pair_poles = p[:, :, 0]
            # N(iw) = (C0 + w^2 C2) + i w C1 over D(iw) = |p|^2 - w^2 - 2 i Re(p) w
            self._pair_weights = np.concatenate([
                -2.0 * (r0 * p.conj()).real, -2.0 * r1.real,
                2.0 * r0.real - 2.0 * (r1 * p.conj()).real], axis=1)
        else:
            # rows for [a, b, w a, w b] of axle_response: (a + ib)(e + iw d), real and imag
            self._real_weights = np.concatenate([e.real, -e.imag, -d.imag, -d.real], axis=1)
            self._imag_weights = np.concatenate([e.imag, e.real, d.real, -d.imag], axis=1)

    def axle_response(self, frequency: np.ndarray) -> np.ndarray:
        """
        Displacement of each point per unit irregularity under each axle (m/m).

        Shape (n_models, n_freq, points, axles) at ``frequency`` (Hz).
        """
        omega = np.asarray(frequency, dtype=float) * (2.0 * math.pi)
        n = len(self.poles)
        out = np.empty((n, len(omega), int(np.prod(self._res_eta.shape[2:]))), dtype=complex)
        # frequency blocks small enough for the temporaries to stay in cache
        for lo in range(0, len(omega), FREQUENCY_BLOCK):
            w = omega[lo:lo + FREQUENCY_BLOCK][None, :, None]
            block = out[:, lo:lo + FREQUENCY_BLOCK]
            block.real, block.imag = (self._pair_block(w) if self._paired
                                      else self._pole_block(w))
        return out.reshape(n, len(omega), *self._res_eta.shape[2:])

    def _pair_block(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p = self._pair_poles[:, None, :]
        d_re = (p.real ** 2 + p.imag ** 2) - w * w
        d_im = -2.0 * p.real * w
        scale = 1.0 / (d_re * d_re + d_im * d_im)
        g_re, g_im = d_re * scale, -d_im * scale                    # 1 / D
        w2 = w * w
        real = np.concatenate([g_re, w2 * g_re, -w * g_im], axis=2) @ self._pair_weights
        imag = np.concatenate([g_im, w2 * g_im, w * g_re], axis=2) @ self._pair_weights
        return real, imag

    def _pole_block(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # 1 / (i w - p) = a + i b in real arithmetic (complex division is several times
        # slower); then H = sum_k (a + i b)_k (R_eta + i w R_deta)_k, real and imag parts
        re = -self.poles.real[:, None, :]
        im = w - self.poles.imag[:, None, :]
        scale = 1.0 / (re * re + im * im)
        a, b = re * scale, -im * scale
        stacked = np.concatenate([a, b, w * a, w * b], axis=2)         # (n, f, 4 modes)
        return stacked @ self._real_weights, stacked @ self._imag_weights


def axle_delays(frequency: np.ndarray, speeds: np.ndarray,
                axle_positions: np.ndarray) -> np.ndarray:
    """
    exp(i w s_j / V): the leading axle sees the track first (eq. 25).

    Shape (n_models, n_speed, n_freq, axles); ``speeds`` in m/s, ``axle_positions``
    (n_models, axles) in m ahead of the carbody centre.
    """
    omega = 2.0 * math.pi * np.asarray(frequency)[None, None, :, None]
    delay = (np.asarray(axle_positions)[:, None, None, :]
             / np.asarray(speeds)[None, :, None, None])
    return np.exp(1j * omega * delay)


@dataclass(frozen=True)
class SpectralResult:
    """
    Comfort over a (vehicle, speed) grid; arrays indexed (vehicle, speed, [freq,] point).

    Points are in ``POINT_NAMES`` order. The PSDs are one-sided in Hz
    (``a_rms^2 = int psd df``) and only kept when asked for (``keep_psd=True``).
    """

    frequency: np.ndarray                    # Hz
    speeds: np.ndarray                       # m/s
    a_rms: np.ndarray                        # m/s^2, unweighted
    a_rms_weighted: np.ndarray               # m/s^2, W_ab weighted
    weighting: str
    acceleration_psd: np.ndarray | None = None   # (m/s^2)^2/Hz, unweighted
    weighted_psd: np.ndarray | None = None       # (m/s^2)^2/Hz, W_ab weighted

    @property
    def n_mv(self) -> np.ndarray:
        """Comfort index of eq. (47), paper convention."""
        return gaussian_n_mv(self.a_rms_weighted)


def predict(models: VehicleModel | Sequence[VehicleModel] | ModalResponse,
            speeds: np.ndarray | float, roughness: float, weighting: str = 'en12299',
            frequency: np.ndarray | None = None, keep_psd: bool = False) -> SpectralResult:
    """
    Carbody acceleration spectra and N_MV for every vehicle at every speed (m/s).

    Eq. (32)-(47): H_ac = w^2 H_c, G_ac = G |H_ac|^2, a^2 = (1/pi) int_0^inf G_ac dw,
    on track of roughness A (rad*m).
    """
    f = frequency_grid() if frequency is None else np.asarray(frequency, dtype=float)
    v = np.atleast_1d(np.asarray(speeds, dtype=float))
    if isinstance(models, VehicleModel):
        models = [models]
    if not isinstance(models, ModalResponse) and len(models) > MODELS_PER_CHUNK:
        # bound memory: the per-axle responses take n x freq x 12 complex numbers
        parts = [predict(models[i:i + MODELS_PER_CHUNK], v, roughness, weighting, f, keep_psd)
                 for i in range(0, len(models), MODELS_PER_CHUNK)]
        return SpectralResult(
            frequency=f, speeds=v, weighting=weighting,
            **{name: np.concatenate([getattr(p, name) for p in parts])
               for name in ('a_rms', 'a_rms_weighted', 'acceleration_psd', 'weighted_psd')
               if getattr(parts[0], name) is not None})
    response = models if isinstance(models, ModalResponse) else ModalResponse(models)
    omega = 2.0 * math.pi * f
    per_axle = response.axle_response(f)                                     # (n, f, p, a)
    # vehicles with the same axle geometry share their delays (the usual case)
    positions, which = np.unique(response.axle_positions, axis=0, return_inverse=True)
    # a standing vehicle (V = 0, a train at a platform) sees a still track: no excitation
    # at any frequency above 0, so its spectra and N_MV are 0 (computed at 1 m/s, zeroed)
    standing = v == 0.0
    moving = np.where(standing, 1.0, v)
    delays = axle_delays(f, moving, positions).transpose(0, 2, 3, 1)         # (u, f, a, v)
    displacement = per_axle @ delays[np.ravel(which)]                        # (n, f, p, v)
    power = displacement.real ** 2 + displacement.imag ** 2
    # G_ac in the two-sided rad/s convention of eq. (41); (1/pi) dw = 2 df -> one-sided per Hz
    spectrum = 2.0 * temporal_psd(omega[:, None], moving[None, :], roughness) \
        * (omega ** 4)[:, None] * ~standing[None, :]                         # (f, v)
    w2 = (weighting_magnitude(f, weighting) ** 2)[:, None]
    dx = trapezoid_weights(f)[:, None]
    result = {
        'a_rms': np.sqrt(np.einsum('nfpv,fv->nvp', power, spectrum * dx)),
        'a_rms_weighted': np.sqrt(np.einsum('nfpv,fv->nvp', power, spectrum * w2 * dx))}
    bad = ~np.all(np.isfinite(result['a_rms_weighted']), axis=(1, 2))
    if bad.any():      # the contract's bounds keep a vehicle finite; this names a breach
        raise ModelError(f'spectral prediction is not finite for vehicle {int(np.argmax(bad))} '
                         'of the set (its parameters overflow the model)')
    if keep_psd:
        psd = np.einsum('nfpv,fv->nvfp', power, spectrum)
        result.update(acceleration_psd=psd, weighted_psd=psd * w2.T[None, :, :, None])
    return SpectralResult(frequency=f, speeds=v, weighting=weighting, **result)


def trapezoid_weights(x: np.ndarray) -> np.ndarray:
    """Weights w with sum(w * y) equal to the trapezoidal integral of y over x."""
    dx = np.diff(x)
    w = np.zeros_like(x)
    w[:-1] += dx / 2.0
    w[1:] += dx / 2.0
    return w


def reference_predict(model: VehicleModel, speed: float, roughness: float,
                      weighting: str = 'en12299',
                      frequency: np.ndarray | None = None) -> np.ndarray:
    """
    Weighted a_rms at the points by a plain per-frequency ``numpy.linalg.solve`` (eq. 29).

    The straightforward method, kept as the benchmark baseline and as an independent check
    of the modal method: (-w^2 M + i w C + K) P = (R + i w P_in) eta for each frequency.
    """
    f = frequency_grid() if frequency is None else np.asarray(frequency, dtype=float)
    out = np.empty((len(f), model.point_displacement.shape[0]))
    w_ab = weighting_magnitude(f, weighting)
    for i, fi in enumerate(f):
        w = 2.0 * math.pi * fi
        dynamic = -w * w * model.mass + 1j * w * model.damping + model.stiffness
        eta = np.exp(1j * w * model.axle_positions / speed)
        p = np.linalg.solve(dynamic, (model.track_stiffness + 1j * w * model.track_damping) @ eta)
        g = temporal_psd(w, speed, roughness)
        out[i] = 2.0 * g * w ** 4 * np.abs(model.point_displacement @ p) ** 2 * w_ab[i] ** 2
    return np.sqrt(integrate.trapezoid(out, f, axis=0))

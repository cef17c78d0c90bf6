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

"""The discretised vehicle: same model as the spectral one, stable, accurate, streaming."""

import numpy as np
import pytest
from ride_comfort_ros.errors import ModelError
from ride_comfort_ros.model.prediction import ModalResponse
from ride_comfort_ros.model.state_space import DiscreteVehicle, minimum_sample_rate
from ride_comfort_ros.model.track import KMH
from scipy import signal


def frf_error(model, sample_rate, f_max=20.0, speed=250 * KMH):
    """Largest relative (complex) error of the discrete FRF against the continuous one."""
    vehicle = DiscreteVehicle(model, sample_rate)
    ad, bd, cd, dd = vehicle.discrete
    f = np.linspace(0.3, f_max, 300)
    w = 2 * np.pi * f
    delays = np.exp(1j * w[:, None] * model.axle_positions[None, :] / speed)
    continuous = -(w ** 2)[:, None] * np.einsum(
        'fpa,fa->fp', ModalResponse(model).axle_response(f)[0], delays)
    worst = 0.0
    for wi, e, hc in zip(w, delays, continuous):
        u = np.concatenate([e, 1j * wi * e])
        z = np.exp(1j * wi / sample_rate)
        hd = (cd @ np.linalg.solve(z * np.eye(len(ad)) - ad, bd @ u) + dd @ u)[:3]
        worst = max(worst, float(np.max(np.abs(hd - hc) / np.abs(hc))))
    return worst


def test_frf_matches_spectral_model_at_500_hz(model):
    # first-order hold: exact poles, input error sinc^2(f/fs) - 1 = 0.53 % at 20 Hz
    assert frf_error(model, 500.0) < 0.01


def test_frf_at_200_hz(model):
    # the same hold at 200 Hz: 3.3 % at 20 Hz (stated in docs/time-domain.md)
    assert 0.025 < frf_error(model, 200.0) < 0.035


def test_discrete_system_is_stable(model):
    vehicle = DiscreteVehicle(model, 500.0)
    assert np.max(np.abs(vehicle.poles)) < 1.0
    np.testing.assert_allclose(np.sort(np.abs(vehicle.poles)), np.sort(np.abs(np.exp(
        np.linalg.eigvals(model.state_matrices[0]) / 500.0))), rtol=1e-10)


@pytest.mark.parametrize('rate', [20.0, 60.0, 99.0])
def test_refuses_too_low_sample_rate(model, rate):
    assert minimum_sample_rate(model) >= 100.0
    with pytest.raises(ModelError, match=f'sample_rate = {rate:g} Hz is too low'):
        DiscreteVehicle(model, rate)


def test_chunking_gives_same_output(model):
    rng = np.random.default_rng(0)
    eta = rng.normal(size=(6000, 4)) * 1e-3
    eta_dot = rng.normal(size=(6000, 4)) * 1e-2
    whole = DiscreteVehicle(model, 500.0).step(eta, eta_dot).acceleration
    vehicle = DiscreteVehicle(model, 500.0)
    cuts = [0, 1, 17, 2000, 6000]
    parts = np.vstack([vehicle.step(eta[a:b], eta_dot[a:b]).acceleration
                       for a, b in zip(cuts[:-1], cuts[1:])])
    np.testing.assert_allclose(parts, whole, rtol=0, atol=1e-14 * np.abs(whole).max())


def test_modal_simulation_equals_dlsim(model):
    # the modal lfilter recursion is the discrete state space, as scipy.signal.dlsim runs it
    vehicle = DiscreteVehicle(model, 500.0)
    ad, bd, cd, dd = vehicle.discrete
    rng = np.random.default_rng(1)
    u = rng.normal(size=(3000, 8)) * 1e-3
    _, y = signal.dlsim((ad, bd, cd, dd, 1 / 500.0), u)[:2]
    ours = vehicle.step(u[:, :4], u[:, 4:]).acceleration
    np.testing.assert_allclose(ours, y[:, :3], atol=1e-10 * np.abs(y[:, :3]).max())

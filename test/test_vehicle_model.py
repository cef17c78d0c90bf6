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

"""The 7-DOF model: mode shape, matrices against eq. (29) as corrected, modes, limits."""

import math

import numpy as np
import pytest
from ride_comfort_ros.model.mode_shape import BendingModeShape, first_free_free_root
from ride_comfort_ros.model.prediction import (frequency_grid, ModalResponse, predict,
                                               reference_predict)
from ride_comfort_ros.model.track import KMH, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import VehicleModel


def test_mode_shape_constants(vehicle):
    # docs/model.md, mode shape: beta L = 4.7300, X_c(L/2) ~ 1.237, eps ~ -0.724,
    # rho int X^2 = 35.2 t
    assert first_free_free_root() == pytest.approx(4.730040745, abs=1e-9)
    model = VehicleModel(vehicle)
    assert model.bending.centre_value == pytest.approx(1.237, abs=5e-4)   # printed 3 decimals
    assert model.bending.epsilon == pytest.approx(-0.724, abs=5e-4)
    assert model.bending.mass == pytest.approx(35.2e3, abs=50.0)         # Table 2: 3 digits


def test_mode_shape_satisfies_free_free_beam(vehicle):
    # free ends: X'' = X''' = 0; symmetric about L/2; k_mc = EI int X''^2 = EI beta^4 int X^2
    shape = BendingModeShape(vehicle.carbody_length)
    length = vehicle.carbody_length
    assert abs(shape.curvature(0.0)) < 1e-9 and abs(shape.curvature(length)) < 1e-9
    x = np.linspace(0, length, 101)
    np.testing.assert_allclose(shape.value(x), shape.value(length - x), atol=1e-9)
    assert shape.integral_of_curvature_square() == pytest.approx(
        shape.beta ** 4 * shape.integral_of_square(), rel=1e-8)


def test_table2_ei_gives_8_hz(vehicle):
    # Table 2's EI = 3.16e9 N m^2 and Table 3's 8.00 Hz bending describe the same carbody
    model = VehicleModel(vehicle.replace(EI=3.16e9))
    assert model.bending.frequency == pytest.approx(8.00, abs=0.005)     # printed 2 decimals
    assert model.bending.stiffness == pytest.approx(89.0e6, rel=0.005)   # Table 2 k_mc
    assert model.bending.damping == pytest.approx(53.1e3, rel=0.005)     # Table 2 c_mc


def corrected_matrix_a(v, model, value):
    """
    Eq. (29)'s matrix A as corrected by docs/model.md, transcribed independently.

    ``value(stiffness, damping)`` picks the stiffness (omega = 0) or the damping part.
    """
    b = model.bending
    eps, lam = b.epsilon, b.slope_front
    a_c, a_b = v.bogie_pivot_distance / 2, v.bogie_wheelbase / 2
    h_c, h_b = v.traction_height_carbody, v.traction_height_bogie
    al_zc = value(v.secondary_vertical_stiffness, v.secondary_vertical_damping)
    al_xc = value(v.traction_stiffness, v.traction_damping)
    al_tc = value(v.secondary_pitch_stiffness, v.secondary_pitch_damping)
    al_zb = value(v.primary_vertical_stiffness / 2, v.primary_vertical_damping / 2)
    al_mc = value(b.stiffness, b.damping)
    a1 = 2 * a_c ** 2 * al_zc + 2 * h_c ** 2 * al_xc + 2 * al_tc
    a2 = al_mc + 2 * eps ** 2 * al_zc + 2 * h_c ** 2 * lam ** 2 * al_xc + 2 * lam ** 2 * al_tc
    a3 = h_c * h_b * al_xc - al_tc
    a4 = 2 * a_b ** 2 * al_zb + h_b ** 2 * al_xc + al_tc
    return np.array([
        [2 * al_zc, 0, 2 * eps * al_zc, -al_zc, 0, -al_zc, 0],
        [0, a1, 0, -a_c * al_zc, a3, a_c * al_zc, a3],
        [2 * eps * al_zc, 0, a2, -eps * al_zc, lam * a3, -eps * al_zc, -lam * a3],
        [-al_zc, -a_c * al_zc, -eps * al_zc, 2 * al_zb + al_zc, 0, 0, 0],
        [0, a3, lam * a3, 0, a4, 0, 0],
        [-al_zc, a_c * al_zc, -eps * al_zc, 0, 0, 2 * al_zb + al_zc, 0],
        [0, a3, -lam * a3, 0, 0, 0, a4]])


def test_energy_matrices_equal_corrected_eq29(vehicle, model):
    k = corrected_matrix_a(vehicle, model, lambda k, c: k)
    c = corrected_matrix_a(vehicle, model, lambda k, c: c)
    np.testing.assert_allclose(model.stiffness, k, rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(model.damping, c, rtol=1e-12, atol=1e-9)
    assert np.array_equal(model.mass, np.diag(np.diag(model.mass)))


def test_matrices_symmetric_and_definite(model):
    for matrix in (model.mass, model.damping, model.stiffness):
        assert np.array_equal(matrix, matrix.T)
    assert np.linalg.eigvalsh(model.stiffness).min() > 0.0     # no rigid-body mode on track
    assert np.linalg.eigvalsh(model.damping).min() > -1e-9     # dampers only dissipate


def test_track_input_is_eq29_b_vector(vehicle, model):
    # B = 2 alpha_zb [0, 0, 0, e^{iwa_c/V} cos, i a_b e^{iwa_c/V} sin, e^{-iwa_c/V} cos, ...]
    v_ms, f = 250 * KMH, 3.7
    w = 2 * math.pi * f
    a_c, a_b = vehicle.bogie_pivot_distance / 2, vehicle.bogie_wheelbase / 2
    alpha_zb = (vehicle.primary_vertical_stiffness + 1j * w * vehicle.primary_vertical_damping) / 2
    eta = np.exp(1j * w * model.axle_positions / v_ms)
    force = (model.track_stiffness + 1j * w * model.track_damping) @ eta
    lead, trail = np.exp(1j * w * a_c / v_ms), np.exp(-1j * w * a_c / v_ms)
    expected = 2 * alpha_zb * np.array([
        0, 0, 0, lead * math.cos(w * a_b / v_ms), 1j * a_b * lead * math.sin(w * a_b / v_ms),
        trail * math.cos(w * a_b / v_ms), 1j * a_b * trail * math.sin(w * a_b / v_ms)])
    np.testing.assert_allclose(force, expected, rtol=1e-12, atol=1e-6)


def test_natural_frequencies_near_table3(model):
    # Table 3 lists approximate (uncoupled) values; the coupled undamped 7-DOF frequencies
    # sit close to them. Coupled by the traction rod and the secondary suspension, carbody
    # pitch (1.53 vs 1.46 Hz, +5 %) and bending (8.15 vs 8.00 Hz, +2 %) move the most
    # (docs/model.md: ~1.5 and ~8.15 Hz); bounce and bogie modes are within 2 %.
    found = {}
    for f, name, share in model.natural_modes():
        assert share > 0.95, f'{name} at {f:.2f} Hz is not one dominant motion'
        found.setdefault(name, []).append(f)
    expected = {'carbody bounce': (1.17, 0.02), 'carbody pitch': (1.46, 0.06),
                'carbody bending': (8.00, 0.02), 'bogie bounce': (6.61, 0.02),
                'bogie pitch': (9.63, 0.02)}
    for name, (table3, rel) in expected.items():
        for f in found[name]:
            assert f == pytest.approx(table3, rel=rel), name
    assert found['carbody bending'][0] == pytest.approx(8.15, abs=0.01)
    assert found['carbody pitch'][0] == pytest.approx(1.53, abs=0.01)


def test_modal_method_equals_direct_solve(model, low_track):
    # the fast modal sum and a plain per-frequency linalg.solve of eq. (29) are one model
    f = frequency_grid(40.0)
    fast = predict(model, 250 * KMH, low_track, frequency=f).a_rms_weighted[0, 0]
    direct = reference_predict(model, 250 * KMH, low_track, frequency=f)
    np.testing.assert_allclose(fast, direct, rtol=1e-9)


def test_frequency_grid_converged(model, low_track):
    # the default 0-100 Hz grid against a uniform 0.001 Hz grid: N_MV to 1e-5 relative
    coarse = predict(model, [150 * KMH, 300 * KMH], low_track).n_mv
    fine = predict(model, [150 * KMH, 300 * KMH], low_track,
                   frequency=np.linspace(0.0, 100.0, 100001)).n_mv
    np.testing.assert_allclose(coarse, fine, rtol=1e-5)


def test_stiff_carbody_tends_to_rigid_carbody(vehicle, low_track):
    # As bending_frequency grows, T_c -> 0: the 6-DOF rigid-carbody model (row and column
    # of T_c removed) is the limit. Its centre response is solved independently here.
    rigid = VehicleModel(vehicle)
    keep = [0, 1, 3, 4, 5, 6]
    m, c, k = (x[np.ix_(keep, keep)] for x in (rigid.mass, rigid.damping, rigid.stiffness))
    r, p = rigid.track_stiffness[keep], rigid.track_damping[keep]
    speed = 250 * KMH
    f = frequency_grid()
    from ride_comfort_ros.comfort.weighting import weighting_magnitude
    from ride_comfort_ros.model.track import temporal_psd
    w = 2 * np.pi * f
    dyn = -w[:, None, None] ** 2 * m + 1j * w[:, None, None] * c + k
    eta = np.exp(1j * w[:, None] * rigid.axle_positions[None, :] / speed)
    rhs = np.einsum('fda,fa->fd', r[None] + 1j * w[:, None, None] * p[None], eta)
    z_centre = np.linalg.solve(dyn, rhs[..., None])[:, 0, 0]
    psd = 2 * temporal_psd(w, speed, low_track) * w ** 4 * np.abs(z_centre) ** 2 \
        * weighting_magnitude(f) ** 2
    from scipy.integrate import trapezoid
    rigid_centre = math.sqrt(trapezoid(psd, f))
    errors = []
    for fb in (12.0, 30.0, 100.0, 400.0):
        flexible = predict(VehicleModel(vehicle.replace(bending_frequency=fb)), speed,
                           low_track).a_rms_weighted[0, 0, 0]
        errors.append(abs(flexible / rigid_centre - 1))
    assert all(a > b for a, b in zip(errors, errors[1:]))   # monotone approach
    assert errors[-1] < 0.01                                # within 1 % at 400 Hz


def test_n_mv_scales_with_sqrt_roughness(model):
    # linear system: a_rms ∝ sqrt(A), so N_MV(high)/N_MV(low) = sqrt(4.032e-7 / 1.080e-6)
    speeds = np.array([150.0, 220.0, 300.0]) * KMH
    low = predict(model, speeds, ROUGHNESS_A['low']).n_mv
    high = predict(model, speeds, ROUGHNESS_A['high']).n_mv
    np.testing.assert_allclose(high / low, math.sqrt(4.032e-7 / 1.080e-6), rtol=1e-12)


def test_speed_sweep_reuses_one_decomposition(model, low_track):
    # a speed list in one call equals separate calls: the decomposition is speed independent
    response = ModalResponse(model)
    together = predict(response, [200 * KMH, 300 * KMH], low_track).n_mv[0]
    apart = [predict(model, s * KMH, low_track).n_mv[0, 0] for s in (200, 300)]
    np.testing.assert_allclose(together, apart, rtol=1e-12)


@pytest.mark.parametrize('ratio', [0.12, 1.5])
def test_modal_method_with_and_without_conjugate_pairs(vehicle, low_track, ratio):
    # zeta_zc = 1.5 makes four poles real: the general per-pole sum must take over
    from ride_comfort_ros.model.vehicle import with_secondary_damping_ratio
    model = VehicleModel(with_secondary_damping_ratio(vehicle, ratio))
    assert ModalResponse(model)._paired == (ratio < 1.0)
    f = frequency_grid(40.0)
    fast = predict(model, 200 * KMH, low_track, frequency=f).a_rms_weighted[0, 0]
    np.testing.assert_allclose(fast, reference_predict(model, 200 * KMH, low_track,
                                                       frequency=f), rtol=1e-9)

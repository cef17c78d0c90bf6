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
The paper's printed results, reproduced by the spectral model (eq. 47, EN 12299, low track).

Tolerances: the paper prints two decimals (rounding +-0.005); the project's reading of the
paper (README, The model) finds that a correct implementation lands within about +-0.01
(+-0.03 for Table 4). The issue's acceptance bounds are +-0.02 of N_MV and +-0.035 for
Table 4, which are used here.
"""

import numpy as np
import pytest
from ride_comfort_ros.model import paper, study
from ride_comfort_ros.model.track import KMH

N_MV_TOLERANCE = 0.02        # issue 2 acceptance; the reading of the paper expects ~0.01
TABLE4_TOLERANCE = 0.035     # issue 2 acceptance; the reading of the paper expects ~0.03
ZETA_TOLERANCE = 0.01        # printed to 0.01; the minimum is flat, +-0.005 rounding + search


@pytest.mark.parametrize('bending', sorted(paper.FIG4_QUOTES))
def test_fig4_quoted_values(vehicle, low_track, bending):
    n_mv = study.speed_sweep(vehicle, [bending], [paper.FIG4_SPEED_KMH * KMH], low_track)[0, 0]
    np.testing.assert_allclose(n_mv, paper.FIG4_QUOTES[bending], atol=N_MV_TOLERANCE)


def test_table4_traction_stiffness(vehicle, low_track):
    # docs/model.md: the ten columns are k_xc = 0.1, 1, ..., 9 MN/m and
    # traction_stiffness = 2 k_xc
    n_mv = study.traction_sweep(vehicle, [8.0], 2.0 * np.asarray(paper.TABLE4_KXC),
                                paper.STUDY_SPEED_KMH * KMH, low_track)[0]
    np.testing.assert_allclose(n_mv.T, paper.TABLE4, atol=TABLE4_TOLERANCE)


def test_table4_rises_with_traction_stiffness(vehicle, low_track):
    # Section 7: "the comfort index rises along with the longitudinal stiffness"
    n_mv = study.traction_sweep(vehicle, [8.0], 2.0 * np.asarray(paper.TABLE4_KXC),
                                paper.STUDY_SPEED_KMH * KMH, low_track)[0]
    assert np.all(np.diff(n_mv, axis=0) > 0.0)


@pytest.mark.parametrize('bending', sorted(paper.TABLE5))
def test_table5_optimal_secondary_damping(vehicle, low_track, bending):
    best = study.optimal_secondary_damping(vehicle, bending, paper.STUDY_SPEED_KMH * KMH,
                                           low_track)
    expected = np.asarray(paper.TABLE5[bending])
    np.testing.assert_allclose(best[:, 0], expected[:, 0], atol=ZETA_TOLERANCE)
    np.testing.assert_allclose(best[:, 1], expected[:, 1], atol=N_MV_TOLERANCE)


def test_table6_primary_damping(vehicle, low_track):
    n_mv = study.primary_damping_sweep(vehicle, [8.0], paper.TABLE6_ZETA,
                                       paper.STUDY_SPEED_KMH * KMH, low_track)[0]
    np.testing.assert_allclose(n_mv.T, paper.TABLE6, atol=N_MV_TOLERANCE)


def test_table2_damping_ratios(vehicle):
    # eq. (48) with Table 2: zeta_zc = 0.12 and zeta_zb = 0.22 (printed to two decimals)
    from ride_comfort_ros.model.vehicle import primary_damping_ratio, secondary_damping_ratio
    assert secondary_damping_ratio(vehicle) == pytest.approx(0.12, abs=0.005)
    assert primary_damping_ratio(vehicle) == pytest.approx(0.22, abs=0.005)

# Copyright 2026 insalign_ros contributors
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
"""Observability of the paper's two cases (section "Observability Analyses")."""

import json
import math

import numpy as np
import pytest

from insalign_ros.core.nav import earth, error_model, frames, observability

LATITUDES_DEG = [0.0, 35.7, 60.0, -60.0, 80.0]


@pytest.mark.parametrize('latitude_deg', LATITUDES_DEG)
def test_paper_cases(latitude_deg):
    zupt, zupt_heading = observability.paper_cases(math.radians(latitude_deg))
    assert (zupt.name, zupt.rank, zupt.unobservable) == ('zupt', 9, ('B_N', 'B_E', 'D_E'))
    assert (zupt_heading.name, zupt_heading.rank, zupt_heading.unobservable) == (
        'zupt_heading', 10, ('B_N', 'B_E'))


def test_as_dict_is_the_cli_json():
    cases = [r.as_dict() for r in observability.paper_cases(math.radians(35.7))]
    assert json.dumps({'cases': cases}) == (
        '{"cases": [{"name": "zupt", "rank": 9, "unobservable": ["B_N", "B_E", "D_E"]}, '
        '{"name": "zupt_heading", "rank": 10, "unobservable": ["B_N", "B_E"]}]}')


def _null_vectors(latitude_rad):
    """
    Return the unobservable directions worked out from eq. 9-14 (level, north, at rest).

    dV stays zero for all time iff g phi_E + B_N = 0, -g phi_N + B_E = 0, B_D = 0 and phi is
    constant, which fixes D_N = w_D phi_E, D_D = -w_N phi_E, w_N phi_D = D_E + w_D phi_N.
    """
    g = earth.normal_gravity(latitude_rad)
    w_N, _, w_D = earth.omega_ie_n(latitude_rad)
    i = {name: k for k, name in enumerate(error_model.STATE_NAMES)}
    b_n = np.zeros(12)
    b_n[[i['B_N'], i['phi_E'], i['D_N'], i['D_D']]] = [1.0, -1 / g, -w_D / g, w_N / g]
    b_e = np.zeros(12)
    b_e[[i['B_E'], i['phi_N'], i['phi_D']]] = [1.0, 1 / g, w_D / (g * w_N)]
    d_e = np.zeros(12)
    d_e[[i['D_E'], i['phi_D']]] = [1.0, 1 / w_N]
    return b_n, b_e, d_e


@pytest.mark.parametrize('latitude_deg', LATITUDES_DEG)
def test_unobservable_directions_span_the_null_space(latitude_deg):
    L = math.radians(latitude_deg)
    F = observability.paper_model(L)
    O1 = observability.observability_matrix(F, observability.measurement_matrix(False))
    O2 = observability.observability_matrix(F, observability.measurement_matrix(True))
    b_n, b_e, d_e = _null_vectors(L)
    for v in (b_n, b_e, d_e):
        assert _cancellation(O1, v).max() < 1e-10
    # With the heading, phi_D is measured and D_E is seen: only the two accelerometer
    # directions remain, B_E now with phi_D = 0 (D_E = -w_D / g takes its place).
    w_D = earth.omega_ie_n(L)[2]
    b_e_level = b_e - w_D / earth.normal_gravity(L) * d_e
    assert b_e_level[error_model.PHI_D] == pytest.approx(0.0, abs=1e-20)
    for v in (b_n, b_e_level):
        assert _cancellation(O2, v).max() < 1e-10
    assert _cancellation(O2, b_e).max() == pytest.approx(1.0) or w_D == 0.0
    assert _cancellation(O2, d_e).max() == pytest.approx(1.0)


def _cancellation(obs, v):
    """
    Return |sum_j O_ij v_j| / sum_j |O_ij v_j| per row (0: v is a null vector).

    Rows with no contribution count as 0.
    """
    terms = obs * v
    total = np.abs(terms).sum(axis=1)
    return np.abs(terms.sum(axis=1)) / np.where(total > 0, total, 1.0)


def test_observability_matrix_shape_and_blocks():
    F = observability.paper_model(math.radians(35.7))
    H1 = observability.measurement_matrix(False)
    H2 = observability.measurement_matrix(True)
    assert H1.shape == (3, 12) and H2.shape == (4, 12)
    np.testing.assert_array_equal(H2[3], [0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 0, 0])
    obs = observability.observability_matrix(F, H2)
    assert obs.shape == (48, 12)
    assert observability.observability_matrix(F, H1).shape == (36, 12)
    np.testing.assert_array_equal(obs[:4], H2)
    np.testing.assert_allclose(obs[4:8], H2 @ F, rtol=1e-15)
    np.testing.assert_allclose(obs[44:48], H2 @ np.linalg.matrix_power(F, 11), rtol=1e-12)


def test_stripped_observability_zupt_then_heading():
    F = observability.paper_model(math.radians(35.7))
    segments = [(F, observability.measurement_matrix(False)),
                (F, observability.measurement_matrix(True))]
    obs = observability.stripped_observability_matrix(segments)
    assert obs.shape == (36 + 48, 12)
    result = observability.analyse('zupt_then_heading', obs)
    assert result.rank == 10
    assert result.unobservable == ('B_N', 'B_E')
    # ZUPT twice gains nothing.
    O_zz = observability.stripped_observability_matrix(segments[:1] * 2)
    assert observability.numerical_rank(O_zz) == 9


def test_tilted_attitude_ranks():
    # Any attitude: F with the body-frame biases of a tilted, turned IMU keeps the ranks.
    L = math.radians(35.7)
    C = frames.rot_nb_from_rph(*np.radians([8.0, -6.0, 250.0])).as_matrix()
    F = error_model.system_matrix(C, -earth.gravity_n(L), L)
    O1 = observability.observability_matrix(F, observability.measurement_matrix(False, C))
    O2 = observability.observability_matrix(F, observability.measurement_matrix(True, C))
    assert observability.numerical_rank(O1) == 9
    assert observability.numerical_rank(O2) == 10


def test_numerical_rank_is_scale_invariant():
    # Equilibration: columns spanning 20 decades still count.
    A = np.diag([1.0, 1e-10, 1e10, 0.0])
    assert observability.numerical_rank(A) == 3
    assert observability.unobservable_states(A, names=('a', 'b', 'c', 'd')) == ('d',)
    assert observability.unobservable_states(np.eye(3), names=('a', 'b', 'c')) == ()

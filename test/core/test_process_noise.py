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
"""
The process noise on its own: Qc, inflation, the version the discretization keys on.

Closed forms: Qc is diagonal with VRW^2, ARW^2 and the bias random walks squared (eq. 33,
per axis); ``add_bias_variance`` adds ``var u u^T`` with the null vectors of the ZUPT at rest.
"""

import math

import numpy as np
import pytest

from insalign_ros.core.ekf import N_STATES, process_noise
from insalign_ros.core.ekf.process_noise import ProcessNoise
from insalign_ros.core.nav import earth, error_model

VRW, ARW, BA_RW, BG_RW = 1e-3, 3e-6, 1e-6, 2e-9


def test_qc_is_the_diagonal_density_and_read_only():
    noise = ProcessNoise(VRW, ARW, BA_RW, BG_RW)
    expected = np.concatenate([np.full(3, VRW ** 2), np.full(3, ARW ** 2),
                               np.full(3, BA_RW ** 2), np.full(3, BG_RW ** 2), [0.0]])
    np.testing.assert_array_equal(noise.Qc, np.diag(expected))
    assert noise.Qc.shape == (N_STATES, N_STATES)
    with pytest.raises(ValueError):
        noise.Qc[0, 0] = 1.0
    assert noise.version == 0 and noise.inflation == 1.0


def test_every_change_bumps_the_version():
    noise = ProcessNoise(VRW, ARW, BA_RW, BG_RW)
    noise.inflate(4.0)
    assert noise.version == 1
    assert noise.Qc[0, 0] == pytest.approx(4.0 * VRW ** 2, rel=1e-15)
    assert noise.Qc[3, 3] == pytest.approx(4.0 * ARW ** 2, rel=1e-15)
    assert noise.Qc[6, 6] == BA_RW ** 2  # bias noise is not inflated
    noise.set_white_noise(2e-3, 1e-6)  # the inflation stays on top
    assert noise.version == 2
    assert noise.Qc[1, 1] == pytest.approx(4.0 * 4e-6, rel=1e-15)
    assert noise.Qc[5, 5] == pytest.approx(4.0 * 1e-12, rel=1e-15)
    noise.set_bias_noise(5e-6, 1e-8)
    assert noise.version == 3
    assert noise.Qc[8, 8] == pytest.approx(25e-12, rel=1e-15)
    assert noise.Qc[11, 11] == pytest.approx(1e-16, rel=1e-15)
    noise.inflate(0.5)
    assert noise.inflation == 2.0


def test_inflate_covariance_scales_velocity_and_attitude_only():
    rng = np.random.default_rng(2)
    A = rng.normal(size=(2, N_STATES, N_STATES))
    P = A @ np.swapaxes(A, -1, -2)
    P2 = process_noise.inflate_covariance(P, 9.0)
    np.testing.assert_allclose(P2[:, :6, :6], 9.0 * P[:, :6, :6], rtol=1e-14)
    np.testing.assert_allclose(P2[:, :6, 6:], 3.0 * P[:, :6, 6:], rtol=1e-14)
    np.testing.assert_array_equal(P2[:, 6:, 6:], P[:, 6:, 6:])


def test_add_bias_variance_level_north_closed_form():
    latitude = math.radians(45.0)
    g = 9.8
    w_cos = earth.OMEGA_IE * math.cos(latitude)
    P = np.zeros((1, N_STATES, N_STATES))
    C = np.eye(3)[None]
    a_var, g_var = 1e-8, 1e-16
    P2 = process_noise.add_bias_variance(P, C, g, latitude, True, a_var, g_var)
    ba, bg, phi = error_model.BA, error_model.BG, error_model.PHI
    # Accelerometer: B_N with phi_E = -B_N / g, B_E with phi_N = B_E / g, B_D alone.
    np.testing.assert_allclose(np.diagonal(P2[0])[ba], [a_var] * 3, rtol=1e-15)
    assert P2[0, phi.start + 1, phi.start + 1] == pytest.approx(a_var / g ** 2, rel=1e-15)
    assert P2[0, phi.start, phi.start] == pytest.approx(a_var / g ** 2, rel=1e-15)
    assert P2[0, ba.start, phi.start + 1] == pytest.approx(-a_var / g, rel=1e-15)
    assert P2[0, ba.start + 1, phi.start] == pytest.approx(a_var / g, rel=1e-15)
    # Gyro: the east drift with phi_D = D_E / (Omega cos L); down drift alone; north none.
    assert P2[0, bg.start + 1, bg.start + 1] == pytest.approx(g_var, rel=1e-15)
    assert P2[0, error_model.PHI_D, error_model.PHI_D] == pytest.approx(g_var / w_cos ** 2,
                                                                        rel=1e-15)
    assert P2[0, bg.start + 2, bg.start + 2] == pytest.approx(g_var, rel=1e-15)
    assert P2[0, bg.start, bg.start] == 0.0
    np.testing.assert_array_equal(P2[0], P2[0].T)
    # Unknown heading: no heading widening; zero variances change nothing.
    P3 = process_noise.add_bias_variance(P, C, g, latitude, False, 0.0, g_var)
    assert P3[0, error_model.PHI_D, error_model.PHI_D] == 0.0
    assert P3[0, bg.start + 1, bg.start + 1] == 0.0 and not P3[0, ba].any()


def test_turn_variance_is_the_bound_of_the_moved_misprojection():
    """A 180-deg turn moves an Earth rate misprojected by up to 2 Omega cos L by twice that."""
    L = math.radians(40.0)
    w = earth.OMEGA_IE * math.cos(L)
    # Magnitude 2 sin(turn/2) * 2 w, isotropic in the horizontal plane: half of it squared.
    assert process_noise.turn_variance(math.pi, L) == pytest.approx((4.0 * w) ** 2 / 2.0)
    assert process_noise.turn_variance(math.pi / 3.0, L) == pytest.approx((2.0 * w) ** 2 / 2.0)
    assert process_noise.turn_variance(0.0, L) == 0.0


def test_horizontal_gyro_variance_goes_along_north_and_east_in_body_axes():
    yaw = math.radians(30.0)
    C_nb = np.array([[[math.cos(yaw), -math.sin(yaw), 0.0],
                      [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]]])
    P = process_noise.add_horizontal_gyro_variance(np.zeros((1, N_STATES, N_STATES)), C_nb,
                                                   np.array([4.0]))
    block = P[0, error_model.BG, error_model.BG]
    # Level: N and E span the body's x-y plane whatever the yaw; nothing on z or elsewhere.
    np.testing.assert_allclose(block, np.diag([4.0, 4.0, 0.0]), atol=1e-12)
    assert P[0].sum() == pytest.approx(8.0) and np.trace(P[0]) == pytest.approx(8.0)

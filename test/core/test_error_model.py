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
"""The paper's error model (eq. 22-26, 31-32): F entry by entry, Q, H, heading Jacobian."""

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from insalign_ros.core.nav import earth, error_model, frames, strapdown, units

LAT = math.radians(35.7)


def paper_F(latitude_rad, g, r_n, r_e):
    """Eq. 22-26 written out (with the meridian radius r_n in the phi_E row, r_e elsewhere)."""
    w_N = earth.OMEGA_IE * math.cos(latitude_rad)
    w_D = -earth.OMEGA_IE * math.sin(latitude_rad)
    F11 = np.array([[0.0, 2 * w_D, 0.0],
                    [-2 * w_D, 0.0, 2 * w_N],
                    [0.0, -2 * w_N, 0.0]])
    F12 = np.array([[0.0, g, 0.0],
                    [-g, 0.0, 0.0],
                    [0.0, 0.0, 0.0]])
    F21 = np.array([[0.0, 1 / r_e, 0.0],
                    [-1 / r_n, 0.0, 0.0],
                    [0.0, -math.tan(latitude_rad) / r_e, 0.0]])
    F22 = F11 / 2
    I, Z = np.eye(3), np.zeros((3, 3))
    return np.block([[F11, F12, I, Z],
                     [F21, F22, Z, -I],
                     [np.zeros((6, 12))]])


@pytest.mark.parametrize('latitude_deg', [35.7, 0.0, -60.0, 80.0])
def test_system_matrix_is_the_papers_eq_22_for_level_north(latitude_deg):
    L = math.radians(latitude_deg)
    g = earth.normal_gravity(L)
    r_n, r_e = earth.radii_of_curvature(L)
    F = error_model.system_matrix(np.eye(3), np.array([0.0, 0.0, -g]), L)
    expected = paper_F(L, g, r_n, r_e)
    assert F.shape == (12, 12)
    np.testing.assert_allclose(F, expected, rtol=1e-14, atol=0)
    # Eq. 15 (one radius r for both): the same to the ellipsoid's flattening.
    r = math.sqrt(r_n * r_e)
    np.testing.assert_allclose(F, paper_F(L, g, r, r), rtol=0, atol=1e-9)


def test_system_matrix_named_entries():
    # Eq. 9-14 entry by entry (state order of eq. 20).
    g = earth.normal_gravity(LAT)
    F = error_model.system_matrix(np.eye(3), np.array([0.0, 0.0, -g]), LAT)
    i = {name: k for k, name in enumerate(error_model.STATE_NAMES)}
    w_N, w_D = earth.OMEGA_IE * math.cos(LAT), -earth.OMEGA_IE * math.sin(LAT)
    r_n, r_e = earth.radii_of_curvature(LAT)
    assert F[i['dV_N'], i['phi_E']] == g                      # eq. 9
    assert F[i['dV_N'], i['dV_E']] == pytest.approx(2 * w_D, rel=1e-15)
    assert F[i['dV_N'], i['B_N']] == 1.0
    assert F[i['dV_E'], i['phi_N']] == -g                     # eq. 10
    assert F[i['dV_E'], i['dV_N']] == pytest.approx(-2 * w_D, rel=1e-15)
    assert F[i['dV_D'], i['dV_E']] == pytest.approx(-2 * w_N, rel=1e-15)   # eq. 11
    assert F[i['phi_N'], i['phi_E']] == pytest.approx(w_D, rel=1e-15)      # eq. 12
    assert F[i['phi_N'], i['dV_E']] == pytest.approx(1 / r_e, rel=1e-15)
    assert F[i['phi_N'], i['D_N']] == -1.0
    assert F[i['phi_E'], i['phi_N']] == pytest.approx(-w_D, rel=1e-15)     # eq. 13
    assert F[i['phi_E'], i['phi_D']] == pytest.approx(w_N, rel=1e-15)
    assert F[i['phi_E'], i['dV_N']] == pytest.approx(-1 / r_n, rel=1e-15)
    assert F[i['phi_D'], i['phi_E']] == pytest.approx(-w_N, rel=1e-15)     # eq. 14
    assert F[i['phi_D'], i['dV_E']] == pytest.approx(-math.tan(LAT) / r_e, rel=1e-15)
    assert F[i['phi_D'], i['D_D']] == -1.0
    assert np.count_nonzero(F[6:]) == 0                        # eq. 18
    assert np.count_nonzero(F) == 4 + 2 + 3 + 3 + 4 + 3       # F11 F12 I F21 F22 -I


def test_system_matrix_any_attitude_and_batched():
    rot = Rotation.from_euler('ZYX', np.radians([[250.0, -6.0, 8.0], [10.0, 30.0, -30.0]]))
    C = rot.as_matrix()
    f_n = np.array([[0.1, -0.2, -9.8], [0.0, 0.0, -9.7]])
    F = error_model.system_matrix(C, f_n, LAT, 100.0)
    assert F.shape == (2, 12, 12)
    for k in range(2):
        np.testing.assert_array_equal(F[k, 0:3, 6:9], C[k])        # B = C_nb dfb, eq. 16
        np.testing.assert_array_equal(F[k, 3:6, 9:12], -C[k])      # D = C_nb dwb, eq. 17
        np.testing.assert_allclose(F[k, 0:3, 3:6], error_model.skew(f_n[k]), atol=0)
        Fk = error_model.system_matrix(C[k], f_n[k], LAT, 100.0)
        np.testing.assert_array_equal(F[k], Fk)
    r_n, r_e = earth.radii_of_curvature(LAT)
    assert F[0, 3, 1] == pytest.approx(1 / (r_e + 100.0), rel=1e-15)
    assert F[0, 4, 0] == pytest.approx(-1 / (r_n + 100.0), rel=1e-15)


def test_system_matrix_matches_the_mechanization():
    """
    Columns of expm(F T) against one-sided perturbations of the strapdown mechanization.

    Tilted (roll 8, pitch -6, heading 250 deg): a perturbation of one error state (psi-angle
    convention C_est = (I - [phi x]) C_true, biases in body axes) is mechanized with the
    core's strapdown for 10 s; central differences give the columns of the transition matrix.
    """
    rot = frames.rot_nb_from_rph(*np.radians([8.0, -6.0, 250.0]))
    g_n, w_ie = earth.gravity_n(LAT), earth.omega_ie_n(LAT)
    radii = earth.radii_of_curvature(LAT)
    T, rate = 10.0, 10
    n = int(T * rate)
    Phi = expm(error_model.system_matrix(rot.as_matrix(), -g_n, LAT) * T)

    def mechanize(x0):
        v = x0[0:3].copy()
        C = (Rotation.from_rotvec(-x0[3:6]) * rot).as_matrix()
        f = rot.inv().apply(-g_n) + x0[6:9]
        w = rot.inv().apply(w_ie) + x0[9:12]
        incs = strapdown.segment_increments(np.tile(w, (n, 1)), np.tile(f, (n, 1)),
                                            np.full(n, 1.0 / rate), np.arange(0, n, rate))
        for rv, dv, dur in zip(*incs):
            w_en = strapdown.transport_rate_n(v, LAT, 0.0, radii)
            v = strapdown.update_velocity(v, C, dv, g_n, w_ie, w_en, dur)
            C = strapdown.update_attitude(C, rv, w_ie + w_en, dur)
        phi = (rot * Rotation.from_matrix(C).inv()).as_rotvec()
        return np.concatenate([v, phi, x0[6:12]])

    scale = np.repeat([1e-2, 1e-4, 1e-3, 1e-6], 3)
    for j in range(12):
        dx = np.zeros(12)
        dx[j] = scale[j]
        column = (mechanize(dx) - mechanize(-dx)) / (2 * scale[j])
        # Measured agreement 6e-5 of the column's largest entry.
        np.testing.assert_allclose(column, Phi[:, j], rtol=0,
                                   atol=5e-4 * np.abs(Phi[:, j]).max(),
                                   err_msg=error_model.STATE_NAMES[j])


def test_process_noise_density_is_eq_33():
    Qc = error_model.process_noise_density(0.06 * units.MPS_PER_SQRT_HOUR,
                                           0.01 * units.DEG_PER_SQRT_HOUR)
    # Eq. 33: (0.06 m / 60 s^2)^2 and (0.01 pi/180 rad / 60 s)^2 per second.
    expected = np.diag([(0.06 / 60) ** 2] * 3 + [(0.01 * math.pi / 180 / 60) ** 2] * 3
                       + [0.0] * 6)
    np.testing.assert_allclose(Qc, expected, rtol=1e-14, atol=0)
    Qc = error_model.process_noise_density(1.0, 2.0, 3.0, 4.0)
    np.testing.assert_array_equal(np.diag(Qc), np.repeat([1.0, 4.0, 9.0, 16.0], 3))
    assert np.count_nonzero(Qc - np.diag(np.diag(Qc))) == 0


def test_zupt_matrix_is_eq_31():
    H = error_model.zupt_matrix()
    expected = np.zeros((3, 12))
    expected[0, 0] = expected[1, 1] = expected[2, 2] = 1.0
    np.testing.assert_array_equal(H, expected)


def test_skew():
    a, b = np.array([1.0, -2.0, 3.0]), np.array([0.5, 4.0, -1.0])
    np.testing.assert_allclose(error_model.skew(a) @ b, np.cross(a, b), atol=1e-15)
    S = error_model.skew(np.stack([a, b]))
    assert S.shape == (2, 3, 3)
    np.testing.assert_array_equal(S[1], -S[1].T)


def test_heading_jacobian_level_is_eq_32_with_the_psi_sign():
    np.testing.assert_array_equal(error_model.heading_jacobian(np.eye(3)), [0.0, 0.0, -1.0])
    C = frames.rot_nb_from_rph(0.0, 0.0, math.radians(123.0)).as_matrix()
    np.testing.assert_allclose(error_model.heading_jacobian(C), [0.0, 0.0, -1.0], atol=1e-16)


TILTS_DEG = [(0.0, 0.0, 0.0), (10.0, 0.0, 45.0), (0.0, -10.0, 200.0), (10.0, 10.0, 300.0),
             (-10.0, 10.0, 90.0), (30.0, 0.0, 10.0), (0.0, 30.0, 170.0), (30.0, -30.0, 250.0),
             (-8.0, 6.0, 359.0)]


@pytest.mark.parametrize('rph_deg', TILTS_DEG)
def test_heading_jacobian_matches_finite_differences(rph_deg):
    # C_est = (I - [phi x]) C_true, i.e. rot_est = exp(-phi) rot_true to first order.
    rot_true = frames.rot_nb_from_rph(*np.radians(rph_deg))
    H = error_model.heading_jacobian(rot_true.as_matrix())
    eps = 1e-6
    numeric = np.empty(3)
    for j in range(3):
        d = np.zeros(3)
        d[j] = eps
        up = frames.heading_from_rot_nb(Rotation.from_rotvec(-d) * rot_true)
        down = frames.heading_from_rot_nb(Rotation.from_rotvec(d) * rot_true)
        numeric[j] = frames.wrap_to_pi(up - down) / (2 * eps)
    np.testing.assert_allclose(H, numeric, rtol=0, atol=1e-6)
    # Pitched, a rotation about a horizontal axis changes heading (H_N, H_E = -tan(pitch)
    # (cos, sin)(heading)): the level form (0, 0, -1) is not enough.
    roll, pitch, heading = np.radians(rph_deg)
    np.testing.assert_allclose(H[:2], -math.tan(pitch) * np.array([math.cos(heading),
                                                                   math.sin(heading)]),
                               rtol=0, atol=1e-15)


def test_heading_jacobian_batched():
    rot = frames.rot_nb_from_rph(*np.radians(np.array(TILTS_DEG)).T)
    H = error_model.heading_jacobian(rot.as_matrix())
    assert H.shape == (len(TILTS_DEG), 3)
    for k in range(len(TILTS_DEG)):
        np.testing.assert_array_equal(H[k], error_model.heading_jacobian(rot[k].as_matrix()))


def test_state_layout():
    assert error_model.N_STATES == 12
    assert error_model.STATE_NAMES[error_model.PHI_D] == 'phi_D'
    assert error_model.STATE_NAMES[error_model.BA][2] == 'B_D'
    assert error_model.STATE_NAMES[error_model.BG][1] == 'D_E'

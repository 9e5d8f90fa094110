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
The heading reference on its own: its measurement row, the reset and the state functions.

Closed forms: level, ``H_psi = (0, 0, -1)`` (error_model.heading_jacobian); a turn about down
by ``a`` maps a NED vector ``(n, e, d)`` to ``(n cos a - e sin a, n sin a + e cos a, d)``.
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from insalign_ros.core.ekf import HEADING_REF, heading_reference, N_STATES
from insalign_ros.core.ekf.heading_reference import HeadingReference
from insalign_ros.core.nav import error_model, frames

DEG = math.pi / 180.0
PHI_D = error_model.PHI_D


def _state(runs, seed=0):
    """Return a random mean and SPD covariance over ``runs`` runs (seeded)."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(runs, N_STATES, N_STATES)) * 1e-2
    return rng.normal(size=(runs, N_STATES)) * 1e-3, A @ np.swapaxes(A, -1, -2)


def test_rows_level_white_reference():
    x = np.zeros((2, N_STATES))
    x[:, PHI_D] = [1e-3, -2e-3]
    ref = HeadingReference(np.radians([10.0, 20.0]), 0.5 * DEG, 'white', 0.1)
    C_nb = np.broadcast_to(np.eye(3), (2, 3, 3))
    H, R, nu = ref.rows(x, C_nb, np.radians([10.2, 19.0]))
    assert H.shape == (2, 1, N_STATES) and R.shape == (1, 1) and nu.shape == (2, 1)
    expected = np.zeros(N_STATES)
    expected[PHI_D] = -1.0
    np.testing.assert_array_equal(H[:, 0], [expected, expected])
    assert R[0, 0] == pytest.approx((0.5 * DEG) ** 2, rel=1e-15)
    # INS less reference less the predicted error H x = -phi_D.
    np.testing.assert_allclose(nu[:, 0], [0.2 * DEG + 1e-3, -1.0 * DEG - 2e-3], rtol=1e-12)


def test_rows_constant_reference_has_its_error_state_and_white_fraction():
    x = np.zeros((1, N_STATES))
    x[0, HEADING_REF] = 3e-3
    ref = HeadingReference([0.0], 0.2 * DEG, 'constant', 0.1)
    H, R, nu = ref.rows(x, np.eye(3)[None], np.array([0.0]))
    assert H[0, 0, HEADING_REF] == 1.0 and H[0, 0, PHI_D] == -1.0
    assert R[0, 0] == pytest.approx((0.1 * 0.2 * DEG) ** 2, rel=1e-15)
    assert nu[0, 0] == pytest.approx(-3e-3, rel=1e-15)


def test_rows_wrap_the_innovation_and_follow_a_tilt():
    rot = frames.rot_nb_from_rph(*np.radians([8.0, -6.0, 179.0]))
    C_nb = rot.as_matrix().reshape(1, 3, 3)
    ref = HeadingReference([math.radians(-179.0)], DEG, 'white', 0.1)
    H, _, nu = ref.rows(np.zeros((1, N_STATES)), C_nb, np.radians([179.0]))
    assert nu[0, 0] == pytest.approx(-2.0 * DEG, abs=1e-12)  # not 358 deg
    np.testing.assert_array_equal(H[0, 0, error_model.PHI], error_model.heading_jacobian(C_nb)[0])
    assert abs(H[0, 0, 3]) > 0.05  # tan(6 deg) scale


def test_replace_keeps_the_model_and_optionally_the_sigma():
    ref = HeadingReference([0.1, 0.2], DEG, 'constant', 0.25)
    ref.replace(0.3)
    np.testing.assert_array_equal(ref.heading_rad, [0.3, 0.3])
    assert ref.sigma_rad == DEG and ref.model == 'constant'
    ref.replace([0.4, 0.5], 2 * DEG)
    assert ref.variance == pytest.approx((0.25 * 2 * DEG) ** 2, rel=1e-15)
    with pytest.raises(ValueError, match='`model`'):
        HeadingReference([0.0], DEG, 'pink', 0.1)


def test_needs_reset_bounds():
    sigma = 0.1 * DEG
    var = np.array([np.inf, (0.5 * DEG) ** 2, (0.5 * DEG) ** 2, (10 * DEG) ** 2])
    innovation = np.radians([0.0, 1.0, 2.0, 6.0])
    # inf: unknown; 1 deg < 3 sqrt(0.26) deg = 1.53 deg: kept; 2 deg: beyond 3 sigma;
    # 6 deg within 3 sigma of a wide prior but over the 5 deg linear range.
    np.testing.assert_array_equal(
        heading_reference.needs_reset(innovation, var, sigma), [True, False, True, True])


def test_heading_variance_level_is_p_phi_d():
    _, P = _state(2)
    C = np.broadcast_to(np.eye(3), (2, 3, 3))
    np.testing.assert_allclose(heading_reference.heading_variance(C, P), P[:, PHI_D, PHI_D],
                               rtol=1e-15)


def test_freeze_and_drop_zero_only_their_state():
    x, P = _state(2)
    x0, P0 = x.copy(), P.copy()
    heading_reference.freeze_heading(x, P)
    keep = [i for i in range(N_STATES) if i != PHI_D]
    assert not x[:, PHI_D].any() and not P[:, PHI_D].any() and not P[:, :, PHI_D].any()
    np.testing.assert_array_equal(P[:, keep][:, :, keep], P0[:, keep][:, :, keep])
    np.testing.assert_array_equal(x[:, keep], x0[:, keep])
    heading_reference.drop_reference_state(x, P)
    assert not P[:, HEADING_REF].any() and not P[:, :, HEADING_REF].any()
    assert not x[:, HEADING_REF].any()


def test_reset_turns_the_selected_ins_and_its_error_axes_about_down():
    runs = 2
    x, P = _state(runs, seed=3)
    C_nb = Rotation.from_euler('z', [[0.0], [30.0]], degrees=True).as_matrix()
    v_n = np.array([[1e-3, 2e-3, 3e-3]] * runs)
    a = math.radians(-12.0)  # run 1 is 12 deg ahead of the reference: turn by -12 deg
    innovation = np.array([0.0, -a])
    sel = np.array([False, True])
    sigma = 0.3 * DEG
    C2, v2, x2, P2 = heading_reference.reset_heading(C_nb, v_n, x, P, sel, innovation, sigma,
                                                     'constant')
    # Run 0 untouched.
    np.testing.assert_array_equal(C2[0], C_nb[0])
    np.testing.assert_array_equal(P2[0], P[0])
    np.testing.assert_array_equal(v2[0], v_n[0])
    # Run 1: heading 30 - 12 = 18 deg, the velocity turned about down.
    assert math.degrees(math.atan2(C2[1, 1, 0], C2[1, 0, 0])) == pytest.approx(18.0, abs=1e-12)
    c, s = math.cos(a), math.sin(a)
    np.testing.assert_allclose(v2[1], [1e-3 * c - 2e-3 * s, 1e-3 * s + 2e-3 * c, 3e-3],
                               rtol=1e-12)
    # T P T^T on the velocity block; the untouched bias block is unchanged.
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(P2[1, :3, :3], Rz @ P[1, :3, :3] @ Rz.T, rtol=1e-12, atol=1e-18)
    np.testing.assert_array_equal(P2[1, 6:12, 6:12], P[1, 6:12, 6:12])
    # The heading error is the reference's, fully correlated with its error state (level:
    # H_D = -1): H_psi phi + b has no variance.
    assert P2[1, PHI_D, PHI_D] == pytest.approx(sigma ** 2, rel=1e-15)
    var = P2[1, PHI_D, PHI_D] + P2[1, HEADING_REF, HEADING_REF] - 2 * P2[1, PHI_D, HEADING_REF]
    assert var == pytest.approx(0.0, abs=1e-22)
    assert x2[1, PHI_D] == 0.0
    # The inputs are not modified.
    assert C_nb[1, 0, 0] == pytest.approx(math.cos(math.radians(30.0)), rel=1e-15)

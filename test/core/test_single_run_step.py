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
The one-run predict/update (ekf/single_run_step) against the batched code: bit for bit.

Both take the same run through 150 noisy steps with a knock, intervals not at rest, gated
steps and the zero-rate aid identifying and switching; every array the step leaves is compared
with ``np.array_equal`` (the one-run path must do the same floating-point operations). And the
pieces it is built from against the formulas they replace, bit for bit.
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from helpers import paper_config, perfect_measurements
from insalign_ros.core.ekf import discretization, feedback, measurements, process_noise
from insalign_ros.core.ekf import zero_rate
from insalign_ros.core.ekf.fine_filter import FineAlignmentFilter
from insalign_ros.core.ekf.heading_reference import HeadingReference
from insalign_ros.core.nav import frames, kalman


def _drive(one_run_path, heading, zero_rate_mode):
    """150 steps of one run; returns the filter and every StepResult's arrays per step."""
    config = paper_config(zero_rate=zero_rate_mode, zupt_gate_nis=16.0)
    rot = Rotation.from_euler('xyz', [[0.02, -0.01, 0.7]])
    filt = FineAlignmentFilter(config, rot)
    filt.one_run_path = one_run_path
    if heading:
        filt.set_heading(0.71, 0.01, heading)
    f, w = perfect_measurements(rot, config.latitude_rad)
    rng = np.random.default_rng(5)
    T = config.filter_period_s
    steps = []
    for k in range(150):
        noise = rng.normal(size=(2, 3))
        dv = f * T + noise[0] * 1e-3 + {70: 0.5, 71: -0.5}.get(k, 0.0)  # a knock: gated
        rotvec = w * T + noise[1] * 1e-6 + (2e-4 if k == 100 else 0.0)  # a twitch
        at_rest = None if k % 10 else np.array([k != 40])
        result = filt.step(rotvec, dv, T, at_rest=at_rest)
        steps.append((result.velocity_n, result.nis, result.nis_dof, result.accepted,
                      result.zero_rate_active, result.zero_rate_variance, filt.P, filt.x,
                      filt.C_nb, filt._C_lin, filt.v_n, filt.latitude_rad))
    return filt, steps


@pytest.mark.parametrize('heading, zero_rate_mode', [
    (None, 'auto'), ('constant', 'auto'), ('white', 'on'), (None, 'off')])
def test_one_run_path_is_the_batched_code_bit_for_bit(heading, zero_rate_mode):
    fast, got = _drive(True, heading, zero_rate_mode)
    slow, want = _drive(False, heading, zero_rate_mode)
    for k, (a, b) in enumerate(zip(got, want)):
        for i, (u, v) in enumerate(zip(a, b)):
            if v is None:
                assert u is None
            else:
                assert np.array_equal(u, v) and np.shape(u) == np.shape(v), (k, i)
    flags = np.array([step[3][0] for step in got])
    assert not flags.all() and flags.sum() > 100  # the gate and the moved intervals bit
    if zero_rate_mode != 'off':
        active = np.array([step[4][0] for step in got])
        assert active.sum() > 50 and not active.all()  # the aid identified, then applied


def test_update_one_is_update_cut_to_the_kept_states():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(9, 9))
    P, x = A @ A.T, rng.normal(size=9)
    H, R, nu = rng.normal(size=(4, 9)), np.diag(rng.uniform(0.1, 1.0, 4)), rng.normal(size=4)
    x_all, P_all, nis = kalman.update(x[None], P[None], nu[None], H, R)
    x_cut, P_cut, nis_cut = kalman.update_one(x, P, nu, H, R, 6)
    assert np.array_equal(x_cut, x_all[0, :6]) and np.array_equal(P_cut, P_all[0, :6, :6])
    assert nis_cut == nis[0] and P_cut.flags.c_contiguous
    # The batched code on two runs: the same to round-off (another loop, not the same bits).
    x2, P2, nis2 = kalman.update(np.repeat(x[None], 2, 0), np.repeat(P[None], 2, 0),
                                 np.repeat(nu[None], 2, 0), H, R)
    np.testing.assert_allclose(P_cut, P2[1, :6, :6], rtol=0, atol=1e-12 * np.abs(P2).max())
    assert math.isclose(nis_cut, nis2[1], rel_tol=1e-12)


def test_symmetrized_is_half_the_sum_bit_for_bit():
    rng = np.random.default_rng(4)
    P = rng.normal(size=(19, 19)) * 10.0 ** rng.uniform(-20, 2, (19, 19))
    for M in (P, P[:16, :16]):  # contiguous, and a strided corner
        got = kalman.symmetrized(M)
        assert np.array_equal(got, 0.5 * (M + M.T)) and got.flags.c_contiguous
        assert np.array_equal(got, got.T)


def test_clone_prediction_of_one_run_equals_the_batch():
    rng = np.random.default_rng(6)
    n = 16
    A = rng.normal(size=(n, n))
    P, x = A @ A.T, rng.normal(size=n)
    Phi = np.eye(n) + 0.1 * rng.normal(size=(n, n))
    Qd = np.diag(rng.uniform(0.0, 1e-3, n))
    x_a, P_a = zero_rate.predict_with_clone_one(x, P, Phi, Qd)
    assert np.array_equal(P_a[n:, n:], P[3:6, 3:6]) and np.array_equal(x_a[n:], x[3:6])
    assert np.array_equal(P_a[:n, n:], Phi.dot(P)[:, 3:6]) and np.array_equal(P_a, P_a.T)
    Phi_a, Qd_a = zero_rate.clone_transition(Phi[None], Qd[None])
    x_b, P_b = zero_rate.predict_with_clone(np.repeat(x[None], 2, 0), np.repeat(P[None], 2, 0),
                                            np.repeat(Phi_a, 2, 0), np.repeat(Qd_a, 2, 0))
    np.testing.assert_allclose(P_a, P_b[1], rtol=0, atol=1e-12 * np.abs(P_b).max())
    np.testing.assert_allclose(x_a, x_b[1], rtol=0, atol=1e-12 * np.abs(x_b).max())


def test_heading_row_of_one_run_is_rows_bit_for_bit():
    rng = np.random.default_rng(8)
    zupt = measurements.ZuptRows(1, 0.01)
    for k in range(300):
        C = Rotation.from_euler('xyz', rng.normal(size=3) * [0.3, 0.3, 3.0]).as_matrix()[None]
        x = rng.normal(size=(1, 13)) * 1e-2
        heading = np.array([rng.uniform(-math.pi, math.pi)])
        ref = HeadingReference(frames.wrap_to_pi(heading + rng.normal() * 3.0),
                               rng.uniform(1e-3, 0.1), 'constant' if k % 2 else 'white', 0.3)
        H, R, nu = ref.rows(x, C, heading)
        H_one, r_one, nu_one = ref.row_one(x, C, heading)
        assert np.array_equal(H_one, H[:, 0]) and r_one == R[0, 0] and nu_one == nu[0, 0]
        H_s, R_s, _ = zupt.stack(x, np.zeros((1, 3)), (H, R, nu))
        H_o, R_o = zupt.stack_one(H_one, r_one)
        assert np.array_equal(H_o, H_s[0]) and np.array_equal(R_o, R_s)


def test_reuse_check_on_floats_is_numpys_maximum():
    rng = np.random.default_rng(2)
    for _ in range(200):
        a, b = rng.normal(size=(2, 1, 3, 3)) * 10.0 ** rng.uniform(-8, 0)
        last = discretization.Discretization(0, a, 1.0, None, None, None)
        assert discretization._max_abs_difference(last, b) == np.max(np.abs(a - b))


def test_turn_widening_of_one_run_is_the_batch_bit_for_bit():
    rng = np.random.default_rng(12)
    one, two = process_noise.TurnWidening(1, 0.9), process_noise.TurnWidening(2, 0.9)
    C = Rotation.from_euler('z', [[0.3], [0.3]]).as_matrix()
    P1, P2 = np.eye(13)[None] * 1e-8, np.repeat(np.eye(13)[None] * 1e-8, 2, 0)
    heading = 0.3
    for k in range(300):
        heading = float(frames.wrap_to_pi(heading + (0.05 if 100 <= k < 160 else 0.0)
                                          + rng.normal() * 2e-3))  # a turn, then steady
        at_rest = None if k % 7 else np.array([k % 2 == 0])
        P1 = one.widen(P1, C[:1], np.array([heading]), at_rest)
        P2 = two.widen(P2, C, np.array([heading, heading]),
                       None if at_rest is None else np.repeat(at_rest, 2))
        assert np.array_equal(P1[0], P2[1]) and np.array_equal(one.added, two.added[:1])
        assert np.array_equal(one.ref_rad, two.ref_rad[:1])
    assert P1[0, 9, 9] > 2e-8  # the turn widened the gyro bias


def test_feedback_of_one_run_is_the_batch_formula_bit_for_bit():
    rng = np.random.default_rng(13)
    for _ in range(200):
        x = rng.normal(size=13) * 10.0 ** rng.uniform(-9, -2)
        v, C, C_lin = rng.normal(size=3), *Rotation.random(2, random_state=rng).as_matrix()
        v_n, C_nb, C_l = feedback.correct_one(x, v, C, C_lin)
        phi = x[None, 3:6]
        want_C, want_lin = feedback.correct_attitudes(phi, C[None], C_lin[None])
        assert np.array_equal(v_n, v[None] - x[None, :3])
        assert np.array_equal(C_nb, want_C) and np.array_equal(C_l, want_lin)
        tilt = np.array([[x[3], x[4], 0.0]])
        assert np.array_equal(C_l[0], Rotation.from_rotvec(tilt).as_matrix()[0] @ C_lin)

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
"""Kalman building blocks: Van Loan discretization, prediction, Joseph-form update, NIS."""

import math

import numpy as np
import pytest

from insalign_ros.core.nav import kalman


@pytest.mark.parametrize('q, T', [(2.5, 1.0), (1e-8, 0.01), (3.0, 7.5)])
def test_van_loan_scalar_random_walk(q, T):
    Phi, Qd = kalman.van_loan(np.zeros((1, 1)), np.array([[q]]), T)
    np.testing.assert_allclose(Phi, [[1.0]], rtol=0, atol=1e-15)
    np.testing.assert_allclose(Qd, [[q * T]], rtol=1e-13)


@pytest.mark.parametrize('q, T', [(0.7, 1.0), (2.0, 0.1), (1e-4, 10.0)])
def test_van_loan_constant_velocity(q, T):
    F = np.array([[0.0, 1.0], [0.0, 0.0]])
    Qc = np.diag([0.0, q])
    Phi, Qd = kalman.van_loan(F, Qc, T)
    np.testing.assert_allclose(Phi, [[1.0, T], [0.0, 1.0]], rtol=0, atol=1e-14 * max(T, 1))
    expected = q * np.array([[T ** 3 / 3, T ** 2 / 2], [T ** 2 / 2, T]])
    np.testing.assert_allclose(Qd, expected, rtol=1e-12, atol=1e-15 * q * T ** 3)
    np.testing.assert_array_equal(Qd, Qd.T)


def test_van_loan_ornstein_uhlenbeck():
    a, q, T = 0.3, 2.0, 1.7
    Phi, Qd = kalman.van_loan(np.array([[-a]]), np.array([[q]]), T)
    assert Phi[0, 0] == pytest.approx(math.exp(-a * T), rel=1e-14)
    assert Qd[0, 0] == pytest.approx(q * (1 - math.exp(-2 * a * T)) / (2 * a), rel=1e-13)


def test_van_loan_batched_shapes():
    F = np.array([[0.0, 1.0], [0.0, 0.0]])
    Qc = np.diag([0.0, 1.0])
    Fs = np.stack([F, 2 * F, -F])
    Phi, Qd = kalman.van_loan(Fs, Qc, 0.5)
    assert Phi.shape == Qd.shape == (3, 2, 2)
    for k in range(3):
        Phi_k, Qd_k = kalman.van_loan(Fs[k], Qc, 0.5)
        np.testing.assert_allclose(Phi[k], Phi_k, atol=1e-15)
        np.testing.assert_allclose(Qd[k], Qd_k, atol=1e-15)
    Ts = np.array([0.1, 1.0, 2.0, 4.0])
    Phi, Qd = kalman.van_loan(F, Qc, Ts)
    assert Phi.shape == Qd.shape == (4, 2, 2)
    np.testing.assert_allclose(Phi[:, 0, 1], Ts, rtol=1e-14)
    np.testing.assert_allclose(Qd[:, 0, 0], Ts ** 3 / 3, rtol=1e-12)
    np.testing.assert_allclose(Qd[:, 1, 1], Ts, rtol=1e-12)


def test_predict():
    Phi = np.array([[1.0, 2.0], [0.0, 1.0]])
    Qd = np.diag([0.1, 0.2])
    x, P = kalman.predict(np.array([1.0, -1.0]), np.diag([1.0, 4.0]), Phi, Qd)
    np.testing.assert_allclose(x, [-1.0, -1.0])
    np.testing.assert_allclose(P, [[1.0 + 16.0 + 0.1, 8.0], [8.0, 4.2]])
    # Batched.
    xs, Ps = kalman.predict(np.ones((3, 2)), np.broadcast_to(np.eye(2), (3, 2, 2)), Phi, Qd)
    assert xs.shape == (3, 2) and Ps.shape == (3, 2, 2)


def _random_spd(rng, n, lead=()):
    A = rng.normal(size=lead + (n, n))
    return A @ np.swapaxes(A, -1, -2) + n * np.eye(n)


def test_update_equals_textbook_form():
    rng = np.random.default_rng(21)
    n, m = 6, 3
    P = _random_spd(rng, n)
    H = rng.normal(size=(m, n))
    R = _random_spd(rng, m) * 0.1
    x = rng.normal(size=n)
    y = rng.normal(size=m)
    x_new, P_new, nis = kalman.update(x, P, y, H, R)
    S = H @ P @ H.T + R
    K = P @ H.T @ np.linalg.inv(S)
    np.testing.assert_allclose(x_new, x + K @ y, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(P_new, (np.eye(n) - K @ H) @ P, rtol=1e-10, atol=1e-12)
    assert nis == pytest.approx(y @ np.linalg.solve(S, y), rel=1e-12)
    np.testing.assert_array_equal(P_new, P_new.T)
    assert np.linalg.eigvalsh(P_new).min() > 0.0


def test_update_stays_symmetric_psd_under_repeated_tight_updates():
    # The paper's scales: 1 m/s prior and 1 cm/s ZUPTs, many times over.
    rng = np.random.default_rng(22)
    n = 4
    P = np.diag([1.0, 1.0, 1e-4, 1e-10])
    P[0, 2] = P[2, 0] = 5e-3
    H = np.zeros((2, n))
    H[0, 0] = H[1, 1] = 1.0
    R = np.eye(2) * 1e-4
    x = np.zeros(n)
    for _ in range(500):
        x, P, _ = kalman.update(x, P, rng.normal(0, 0.01, 2), H, R)
    np.testing.assert_array_equal(P, P.T)
    assert np.linalg.eigvalsh(P).min() >= 0.0
    assert P[0, 0] == pytest.approx(1e-4 / 500, rel=0.05)


def test_update_accept_mask_leaves_rejected_runs_untouched():
    rng = np.random.default_rng(23)
    runs, n, m = 5, 4, 2
    P = _random_spd(rng, n, (runs,))
    x = rng.normal(size=(runs, n))
    H = rng.normal(size=(m, n))
    R = np.eye(m) * 0.5
    y = rng.normal(size=(runs, m))
    accept = np.array([True, False, True, False, False])
    x_new, P_new, nis = kalman.update(x, P, y, H, R, accept)
    x_all, P_all, nis_all = kalman.update(x, P, y, H, R)
    for r in range(runs):
        if accept[r]:
            np.testing.assert_allclose(x_new[r], x_all[r], atol=1e-14)
            np.testing.assert_allclose(P_new[r], P_all[r], atol=1e-13)
        else:
            np.testing.assert_array_equal(x_new[r], x[r])
            np.testing.assert_allclose(P_new[r], P[r], rtol=0, atol=1e-15)
    np.testing.assert_allclose(nis, nis_all, rtol=1e-14)  # NIS reported for every run


def test_nis_hand_cases():
    # Scalar: P = 4, R = 5 -> S = 9; innovation 3 -> NIS 1, gain 4/9.
    x, P, nis = kalman.update(np.zeros(2), np.diag([4.0, 1.0]), np.array([3.0]),
                              np.array([[1.0, 0.0]]), np.array([[5.0]]))
    assert nis == pytest.approx(1.0, rel=1e-15)
    np.testing.assert_allclose(x, [4.0 / 3.0, 0.0], rtol=1e-15)
    np.testing.assert_allclose(P, np.diag([4.0 - 16.0 / 9.0, 1.0]), rtol=1e-14)
    # Two measurements: S = diag(2, 4), innovation (2, 2) -> 4/2 + 4/4 = 3.
    _, _, nis = kalman.update(np.zeros(2), np.diag([1.0, 2.0]), np.array([2.0, 2.0]),
                              np.eye(2), np.diag([1.0, 2.0]))
    assert nis == pytest.approx(3.0, rel=1e-15)


def test_update_batched_measurement_matrices():
    rng = np.random.default_rng(24)
    runs, n, m = 3, 5, 4
    P = _random_spd(rng, n, (runs,))
    H = rng.normal(size=(runs, m, n))
    R = np.eye(m)
    x = np.zeros((runs, n))
    y = rng.normal(size=(runs, m))
    x_new, P_new, nis = kalman.update(x, P, y, H, R)
    assert x_new.shape == (runs, n) and P_new.shape == (runs, n, n) and nis.shape == (runs,)
    for r in range(runs):
        xr, Pr, nr = kalman.update(x[r], P[r], y[r], H[r], R)
        np.testing.assert_allclose(x_new[r], xr, atol=1e-14)
        np.testing.assert_allclose(P_new[r], Pr, atol=1e-13)
        assert nis[r] == pytest.approx(nr, rel=1e-13)

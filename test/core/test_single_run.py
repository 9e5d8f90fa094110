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
The filter's single-run fast paths: the bits of scipy and error_model, the decisions.

The one-run step (floats and 2-D arrays) against the batched one (the same run twice): equal to
1e-9 of each quantity's scale after 120 steps with every aid on; the detector's one-run loop
bit for bit.
"""

import math

import numpy as np
from scipy.spatial.transform import Rotation

from helpers import paper_config, perfect_measurements
from insalign_ros.core.ekf import single_run
from insalign_ros.core.ekf.fine_filter import FineAlignmentFilter
from insalign_ros.core.motion.stationarity import StationarityDetector
from insalign_ros.core.nav import error_model, kalman, strapdown
from insalign_ros.core.nav.rotvec import rotvec_to_dcm


def test_rotvec_to_dcm_is_bit_identical_to_scipy():
    rng = np.random.default_rng(7)
    n = 20000
    # Angles from 1e-12 rad (feedback at rest) to 3 rad, both sides of the 1e-3 Taylor switch.
    angle = 10.0 ** rng.uniform(-12.0, 0.5, n)
    axis = rng.normal(size=(n, 3))
    v = axis / np.linalg.norm(axis, axis=1, keepdims=True) * angle[:, None]
    expected = Rotation.from_rotvec(v).as_matrix()
    got = np.array([rotvec_to_dcm(*row) for row in v.tolist()])
    assert np.array_equal(got, expected)
    # Closed form: 90 deg about down turns north into east.
    np.testing.assert_allclose(rotvec_to_dcm(0.0, 0.0, math.pi / 2),
                               [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    assert rotvec_to_dcm(0.0, 0.0, 0.0) == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


def test_heading_jacobian_is_bit_identical_to_error_model():
    rotations = Rotation.random(2000, random_state=3).as_matrix()
    expected = error_model.heading_jacobian(rotations)
    got = np.array([single_run.heading_jacobian(C.tolist()) for C in rotations])
    assert np.array_equal(got, expected)


def test_accelerating_and_zupt_nis_against_numpy():
    rng = np.random.default_rng(11)
    g_n = np.array([0.0, 0.0, 9.8])
    for _ in range(200):
        C = Rotation.random(random_state=rng).as_matrix()
        dv = C.T @ -g_n + rng.normal(size=3) * 0.05  # 1 s at rest plus 0.05 m/s^2
        norm = float(np.linalg.norm(C @ dv + g_n))
        assert single_run.accelerating(C.tolist(), dv.tolist(), 1.0, g_n.tolist(), norm * 0.999)
        assert not single_run.accelerating(C.tolist(), dv.tolist(), 1.0, g_n.tolist(),
                                           norm * 1.001)
        A = rng.normal(size=(3, 3))
        S = A @ A.T + np.eye(3) * 0.1
        nu = rng.normal(size=3)
        expected = float(nu @ np.linalg.inv(S) @ nu)
        assert math.isclose(single_run.zupt_nis(S.tolist(), nu.tolist()), expected,
                            rel_tol=1e-10)


def _drive(runs, config, heading):
    """120 noisy steps (a tilted body, a moved interval, gated steps) of ``runs`` equal runs."""
    rot = Rotation.from_euler('xyz', [[0.02, -0.01, 0.7]] * runs)
    filt = FineAlignmentFilter(config, rot)
    if heading:
        filt.set_heading(0.71, 0.01, 'constant')
    f, w = perfect_measurements(rot, config.latitude_rad)
    rng = np.random.default_rng(5)
    T = config.filter_period_s
    results = []
    for k in range(120):
        noise = rng.normal(size=(2, 3))
        dv = f * T + noise[0] * 1e-3 + (0.5 if k == 70 else 0.0)  # a knock at step 70
        rotvec = w * T + noise[1] * 1e-6
        at_rest = None if k % 10 else np.full(runs, k != 40)
        results.append(filt.step(rotvec, dv, T, at_rest=at_rest).nis)
    return filt, np.array(results)


def test_one_run_step_equals_the_batch_step():
    for heading in (False, True):
        for bias_feedback in (False, True):
            config = paper_config(zero_rate='auto', bias_feedback=bias_feedback)
            one, nis_one = _drive(1, config, heading)
            two, nis_two = _drive(2, config, heading)
            for a, b in ((one.P[0], two.P[1]), (one.C_nb[0], two.C_nb[1]),
                         (one.v_n[0], two.v_n[1]), (one.x[0], two.x[1]),
                         (one.gyro_bias_b[0], two.gyro_bias_b[1]),
                         (nis_one[:, 0], nis_two[:, 1])):
                np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * np.max(np.abs(b)))
            assert np.max(np.abs(one.gyro_bias_b)) > 1e-9  # the biases moved


def test_one_run_kalman_and_strapdown_equal_the_batch():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(2, 7, 7))
    P = A @ np.swapaxes(A, -1, -2)
    P[1] = P[0]
    x = np.repeat(rng.normal(size=(1, 7)), 2, axis=0)
    H, R, nu = rng.normal(size=(4, 7)), np.eye(4) * 0.3, np.repeat(rng.normal(size=(1, 4)), 2, 0)
    Phi, Qd = np.repeat(rng.normal(size=(1, 7, 7)), 2, 0), np.eye(7) * 0.1
    for accept in (None, np.array([False, False])):
        got = kalman.update(x[:1], P[:1], nu[:1], H, R, None if accept is None else accept[:1])
        want = kalman.update(x, P, nu, H, R, accept)
        for g, w in zip(got, want):
            np.testing.assert_allclose(g[0], w[1], rtol=1e-12, atol=1e-12)
    for g, w in zip(kalman.predict(x[:1], P[:1], Phi[:1], Qd), kalman.predict(x, P, Phi, Qd)):
        np.testing.assert_allclose(g[0], w[1], rtol=1e-12, atol=1e-12)
    # The velocity update and transport rate on floats.
    C = Rotation.from_rotvec([0.1, -0.2, 2.0]).as_matrix()
    v, dv = np.array([0.3, -0.2, 0.05]), np.array([0.1, 0.2, -9.8])
    g_n, w_ie, lat, h, T = np.array([0.0, 0.0, 9.8]), np.array([5e-5, 0.0, -5e-5]), 0.6, 80.0, 1.0
    r_n, r_e = 6.35e6, 6.39e6
    w_en = strapdown.transport_rate_n(v, lat, h, (r_n, r_e))
    want = strapdown.update_velocity(v, C, dv, g_n, w_ie, w_en, T)
    got_v, got_w = single_run.mechanize(v.tolist(), C.tolist(), dv.tolist(), g_n.tolist(),
                                        w_ie.tolist(), math.tan(lat), (r_n + h, r_e + h), T)
    np.testing.assert_allclose(got_w, w_en, rtol=1e-14, atol=0)
    np.testing.assert_allclose(got_v, want, rtol=1e-14, atol=1e-16)


def test_one_run_detector_loop_equals_the_batch_loop():
    rng = np.random.default_rng(9)
    k, n = 40, 100
    g = np.array([0.0, 0.0, -9.80])
    f = np.broadcast_to(g, (1, k, n, 3)) + rng.normal(size=(1, k, n, 3)) * 0.01
    f[0, 20:22] += 0.3  # a knock: windows not at rest, then the rest magnitude relearnt
    w = rng.normal(size=(1, k, n, 3)) * 1e-4
    dt = np.full((k, n), 0.01)
    one, two = (StationarityDetector(1e-3, 1e-5, 1e-3, 1e-7, 0.6, runs=r) for r in (1, 2))
    rest = []
    for half in (slice(0, 25), slice(25, k)):  # two calls: the state carries over
        got = one.windows(f[:, half], w[:, half], dt[half])
        want = two.windows(np.repeat(f[:, half], 2, 0), np.repeat(w[:, half], 2, 0), dt[half])
        for name in ('at_rest', 'change', 'magnitude'):
            assert np.array_equal(getattr(got, name)[0], getattr(want, name)[1]), name
        rest.extend(got.at_rest[0])
    assert not rest[20] and rest[10] and rest[-1]  # the knock, and rest before and after
    assert np.array_equal(one._g_ref, two._g_ref[:1])

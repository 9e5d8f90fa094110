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
"""The filter's single-run fast paths: the bits of scipy and error_model, the decisions."""

import math

import numpy as np
from scipy.spatial.transform import Rotation

from insalign_ros.core.ekf import single_run
from insalign_ros.core.ekf.single_run import rotvec_to_dcm
from insalign_ros.core.nav import error_model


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

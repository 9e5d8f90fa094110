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
The discretizer on its own: Van Loan's Phi and Qd, reused while F barely moves.

Closed form at rest for the horizontal velocity: ``Qd_vv = VRW^2 T + g^2 ARW^2 T^3 / 3`` (the
tilt's random walk through ``g``) to first order in the Earth rate.
"""

import math

import numpy as np
import pytest
from scipy import linalg

from insalign_ros.core.ekf import N_STATES
from insalign_ros.core.ekf.discretization import Discretizer, F_REUSE_TOL
from insalign_ros.core.ekf.process_noise import ProcessNoise
from insalign_ros.core.nav import earth

L = math.radians(35.7)
G_N = earth.gravity_n(L, 0.0)


def _discretizer(runs=1):
    return Discretizer(runs, G_N, L, 0.0), ProcessNoise(1e-3, 3e-6, 0.0, 0.0)


def test_phi_is_expm_of_f_and_qd_the_velocity_random_walk():
    disc, noise = _discretizer()
    C = np.eye(3)[None]
    Phi, Qd = disc.transition(C, 0.01, None, noise)
    np.testing.assert_allclose(Phi[0], linalg.expm(disc.system_matrix(C)[0] * 0.01),
                               rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(np.diagonal(Qd[0])[:3], 1e-6 * 0.01, rtol=1e-6)
    np.testing.assert_array_equal(Qd[0], Qd[0].T)
    assert Phi.shape == Qd.shape == (1, N_STATES, N_STATES)


def test_reused_while_the_attitude_barely_moves_and_the_noise_is_the_same():
    disc, noise = _discretizer()
    C = np.eye(3)[None]
    Phi, _ = disc.transition(C, 1.0, None, noise)
    small = C + 0.5 * F_REUSE_TOL
    assert disc.transition(small, 1.0, None, noise)[0] is Phi
    assert disc.transition(C + 2.0 * F_REUSE_TOL, 1.0, None, noise)[0] is not Phi
    Phi = disc.last.Phi
    assert disc.transition(disc.last.C_nb, 2.0, None, noise)[0] is not Phi  # another T
    Phi = disc.last.Phi
    noise.inflate(4.0)
    assert disc.current(noise) is None  # stale: the noise changed
    _, Qd = disc.transition(disc.last.C_nb, 2.0, None, noise)
    assert disc.last.Phi is not Phi and disc.current(noise) is disc.last
    # 4 x (VRW^2 T + g^2 ARW^2 T^3 / 3): the tilt's random walk leaks into the velocity.
    g = abs(G_N[2])
    assert Qd[0, 0, 0] == pytest.approx(4.0 * (1e-6 * 2.0 + g ** 2 * 9e-12 * 8.0 / 3.0), rel=1e-4)


def test_a_moving_interval_keys_on_its_specific_force():
    disc, noise = _discretizer()
    C = np.eye(3)[None]
    f_n = -G_N[None] + [[0.5, 0.0, 0.0]]
    Phi = disc.transition(C, 1.0, f_n, noise)[0]
    assert disc.transition(C, 1.0, f_n + 1e-4, noise)[0] is Phi  # 1e-5 g: same
    assert disc.transition(C, 1.0, None, noise)[0] is not Phi  # rest: another F
    assert disc.transition(C, 1.0, f_n + 0.1, noise)[0] is not Phi


def test_clone_transition_appends_phi_with_no_noise():
    disc, noise = _discretizer(2)
    C = np.broadcast_to(np.eye(3), (2, 3, 3))
    Phi, Qd = disc.transition(C, 1.0, None, noise)
    Phi_a, Qd_a = disc.clone_transition()
    assert disc.clone_transition()[0] is Phi_a  # cached with the discretization
    np.testing.assert_array_equal(Phi_a[:, :N_STATES], Phi)
    np.testing.assert_array_equal(Phi_a[:, N_STATES:, 3:6], np.broadcast_to(np.eye(3), (2, 3, 3)))
    np.testing.assert_array_equal(Qd_a[:, :N_STATES, :N_STATES], Qd)
    assert not Qd_a[:, N_STATES:].any()

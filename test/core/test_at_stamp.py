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
"""The attitude at the stamp: half a sample of body rotation taken back, one or many at once."""

import math

import numpy as np
import pytest

from insalign_ros.core.alignment.fine_solution import at_stamp, at_stamps
from insalign_ros.core.nav import dcm, earth


class _Solution:
    def __init__(self, C_nb):
        self.C_nb = C_nb


def test_a_turn_about_down_goes_back_half_a_sample():
    # Level, facing north, turning at 10 deg/s about down: the heading at the stamp is
    # rate * dt / 2 before the strapdown sums' (less the Earth rate's down part).
    latitude = math.radians(45.0)
    rate, dt = math.radians(10.0), 0.01
    solution = at_stamp(_Solution(np.eye(3)[None]), np.array([[0.0, 0.0, rate]]), dt,
                        latitude)
    omega_down = earth.omega_ie_n(latitude)[2]
    heading = math.atan2(solution.C_nb[0, 1, 0], solution.C_nb[0, 0, 0])
    assert heading == pytest.approx(-(rate - omega_down) * dt / 2, rel=1e-9)
    # After lost samples the rectangle still added half a regular period only.
    capped = at_stamp(_Solution(np.eye(3)[None]), np.array([[0.0, 0.0, rate]]), 0.5,
                      latitude, nominal_dt_s=dt)
    assert np.array_equal(capped.C_nb, solution.C_nb)


def test_batched_equals_one_by_one_bit_for_bit():
    rng = np.random.default_rng(3)
    one_by_one, pending = [], []
    for _ in range(500):
        C_nb = dcm.from_rotvec(rng.normal(size=3) * rng.uniform(0.0, 3.0))[None]
        omega_ib_b = rng.normal(size=(1, 3)) * 10.0 ** rng.uniform(-6.0, 0.5)
        dt = float(rng.choice([0.01, 0.0025, 0.1])) * (1.0 + 1e-3 * rng.normal())
        nominal = [None, 0.01, 0.9 * dt][int(rng.integers(3))]
        one_by_one.append(at_stamp(_Solution(C_nb.copy()), omega_ib_b, dt, 0.7, nominal).C_nb)
        pending.append((_Solution(C_nb.copy()), omega_ib_b, dt, nominal))
    at_stamps(pending, 0.7)
    for expected, (solution, _, _, _) in zip(one_by_one, pending):
        assert solution.C_nb.shape == (1, 3, 3)
        assert np.array_equal(solution.C_nb, expected)


def test_batched_over_runs_equals_one_by_one_bit_for_bit():
    # A Monte Carlo batch: solutions of 3 runs each, stamped together after the steps.
    rng = np.random.default_rng(4)
    one_by_one, pending = [], []
    for _ in range(40):
        C_nb = dcm.from_rotvec(rng.normal(size=(3, 3)) * rng.uniform(0.0, 3.0))
        omega_ib_b = rng.normal(size=(3, 3)) * 10.0 ** rng.uniform(-6.0, 0.5)
        dt = 0.01 * (1.0 + 1e-3 * rng.normal())
        one_by_one.append(at_stamp(_Solution(C_nb.copy()), omega_ib_b, dt, 0.7, 0.01).C_nb)
        pending.append((_Solution(C_nb.copy()), omega_ib_b, dt, 0.01))
    at_stamps(pending, 0.7)
    for expected, (solution, _, _, _) in zip(one_by_one, pending):
        assert solution.C_nb.shape == (3, 3, 3)
        assert np.array_equal(solution.C_nb, expected)

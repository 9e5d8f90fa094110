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
The two-position gyrocompass: heading of a gyro whose bias hides it at one rest.

Closed form (level, a 180-deg turn): the horizontal Earth rate is the mean of the two rests'
rates in the INS frame, whatever the bias, so ``var(alpha) = (s1^2 + s2^2) / (4 (Omega cos
L)^2)`` with ``s_k^2 = ARW^2 / T_k`` (plus the first rest's heading drift); and end to end: a
3.5 deg/h gyro, unknown at one rest, has its heading after one turn.
"""

import dataclasses
import math

import numpy as np
import pytest

from helpers import rph_errors, stamps_ns, T0_NS
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.alignment.gyrocompass import GrowingGyrocompass
from insalign_ros.core.alignment.two_position import MIN_REST_S, SEED_SD_RAD, TwoPosition
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import earth, frames, imu_errors, units
from insalign_ros.core.sim import imu_sim, motion_profile

L = math.radians(35.7)
MID = dataclasses.replace(imu_errors.grade('tactical'), gyro_bias_sd=3.5 * units.DEG_PER_HOUR)
"""A mid-grade gyro: 16 deg of heading floor at one rest at 35.7 deg N."""


def yaw(angle_rad):
    """Level attitude at heading ``angle_rad``, (1, 3, 3)."""
    return frames.rot_nb_from_rph(0.0, 0.0, angle_rad).as_matrix().reshape(1, 3, 3)


def rests(alpha, bias_b, psi1, T=(200.0, 100.0), noise=(0.0, 0.0), config=None):
    """Two level rests, headings psi1 and psi1 + 180 deg, in an INS frame alpha off: solve."""
    config = config or dataclasses.replace(AlignmentConfig(latitude_rad=L).with_sensor(MID),
                                           gyro_bias_sd=1e-4, gyro_bias_rw=0.0)
    positions, gyrocompass = TwoPosition(config, 1), GrowingGyrocompass(config, 1)
    omega_n = earth.omega_ie_n(L)
    f_n = np.array([0.0, 0.0, -earth.normal_gravity(L, 0.0)])
    for k, psi in enumerate((psi1, psi1 + math.pi)):
        C_true, C_ins = yaw(psi), yaw(psi + alpha)  # body -> NED, body -> INS frame
        w_b = C_true[0].T @ omega_n + bias_b + noise[k]
        f_b = C_true[0].T @ f_n
        if k == 1:  # the turn: the first rest ends
            positions.observe(C_ins, gyrocompass, 10.0, np.array([False]))
            gyrocompass.add(np.zeros((1, 3)), np.zeros((1, 3)), 10.0, np.array([False]))
        for _ in range(int(T[k])):
            positions.observe(C_ins, gyrocompass, 1.0, None)
            gyrocompass.add(f_b[None], w_b[None], 1.0)
    return positions.solve(C_ins, gyrocompass), config


def test_noise_free_rests_give_the_ins_heading_error_and_the_bias():
    bias = np.array([2.0, -1.5, 3.0]) * units.DEG_PER_HOUR
    (alpha, _, b, _, _), _ = rests(math.radians(-140.0), bias, math.radians(25.0))
    # Exact but for the bias prior's pull (20 deg/h against data of 0.3 deg/h).
    assert math.degrees(alpha[0]) == pytest.approx(-140.0, abs=1e-3)
    np.testing.assert_allclose(b[0, :2], bias[:2], rtol=2e-3)


def test_heading_variance_is_the_closed_form_of_the_mean_rate():
    (_, var_alpha, _, _, _), config = rests(0.3, np.zeros(3), 1.0)
    horizontal = earth.OMEGA_IE * math.cos(L)
    # The first rest also carries the frozen heading's drift over the 260 s between the rests'
    # middles (vertical bias prior times the gap, turning Earth rate).
    drift = (config.gyro_bias_sd * 260.0 * horizontal) ** 2
    s2 = config.gyro_arw ** 2 * (1.0 / 200.0 + 1.0 / 100.0) + drift
    assert var_alpha[0] == pytest.approx(s2 / (4.0 * horizontal ** 2), rel=1e-3)


def test_rests_that_disagree_on_earth_rate_give_nothing():
    # A 30 deg/h rate that appears in the second rest only (sway, a drifting unit): the two
    # rests' horizontal Earth rate is then 15 deg/h off its size.
    jump = np.array([30.0, 0.0, 0.0]) * units.DEG_PER_HOUR
    solution, _ = rests(0.0, np.zeros(3), 0.5, noise=(np.zeros(3), jump))
    assert solution is None


def test_short_rests_give_nothing():
    solution, _ = rests(0.0, np.zeros(3), 0.5, T=(MIN_REST_S - 2.0, 100.0))
    assert solution is None


def align(motion, duration_s, runs=2, seed=5):
    profile = None if not motion else motion_profile.MotionProfile(
        [motion_profile.parse_segment(motion)])
    rph = np.radians([[6.0, -4.0, 30.0 + 130.0 * r] for r in range(runs)])
    data = [imu_sim.simulate_static_imu(imu_sim.Site(L), rph[r], duration_s, 20.0, MID,
                                        seed * 100 + r, motion=profile) for r in range(runs)]
    f_b, w_b = np.array([d.f_b for d in data]), np.array([d.omega_ib_b for d in data])
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L).with_sensor(MID), runs=runs)
    last = aligner.add_samples(stamps_ns(f_b.shape[1], 20.0), f_b, w_b)[-1]
    k = min(int(round((last.t_ns - T0_NS) * 1e-9 * 20.0)), data[0].rph_true.shape[0] - 1)
    rot = frames.rot_nb_from_rph(*np.array([d.rph_true[k] for d in data]).T)
    return aligner, last, rph_errors(last, rot) / last.rph_sd


def test_mid_grade_gyro_turned_once_has_its_heading():
    aligner, last, z = align('index,at=300,angle_deg=180,turn_s=10', 610.0)
    assert aligner.heading_seed.two_position and last.heading_known
    sd = np.degrees(last.rph_sd[:, 2])
    assert np.all(sd < math.degrees(SEED_SD_RAD)) and np.all(sd > 1.0)
    assert np.abs(z).max() < 3.0


def test_mid_grade_gyro_at_one_rest_stays_unknown():
    aligner, last, _ = align('', 600.0)
    assert not last.heading_known and not aligner.heading_seed.two_position

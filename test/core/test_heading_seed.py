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
"""A heading as soon as the data hold one: the aligner restarts fine from the gyrocompass."""

import math

import numpy as np
import pytest

from helpers import stamps_ns
from insalign_ros.core.alignment import coarse
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import imu_errors, multi_position as mp, units
from insalign_ros.core.sim import imu_sim, motion_profile

L = math.radians(35.7)


def align(grade, duration_s, runs=2, motion=None, rate_hz=20.0):
    spec = imu_errors.grade(grade)
    profile = None if motion is None else motion_profile.MotionProfile(
        [motion_profile.parse_segment(motion)])
    data = [imu_sim.simulate_static_imu(imu_sim.Site(L), np.radians([5.0, -3.0, 40.0 + 70 * r]),
                                        duration_s, rate_hz, spec, 300 + r, motion=profile)
            for r in range(runs)]
    f_b = np.array([d.f_b for d in data])
    w_b = np.array([d.omega_ib_b for d in data])
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L).with_sensor(spec), runs=runs)
    return aligner, aligner.add_samples(stamps_ns(f_b.shape[1], rate_hz), f_b, w_b)


def test_tactical_heading_reported_once_the_gyrocompass_resolves_it():
    aligner, solutions = align('tactical', 100.0)
    cfg = aligner.filter.config
    # 10 s of coarse window: 12 deg, beyond the 10 deg linear range; ~20 s: inside.
    assert math.degrees(coarse.coarse_heading_sd(cfg.gyro_bias_sd, cfg.gyro_arw, 10.0, L)) > 10
    seeded = aligner.heading_seed.seeded_at_s
    assert 15.0 < seeded < 30.0
    known = [s.heading_known for s in solutions]
    first = known.index(True)
    assert not any(known[:first]) and all(known[first:])
    at_seed = math.degrees(solutions[first].rph_sd[:, 2].max())
    assert 8.0 < at_seed <= 10.0
    # From there the filter follows the ZUPT-only covariance of the whole record.
    bound = mp.sequence_bound([mp.Rest(0.0, solutions[-1].elapsed_s + 10.0)],
                              mp.SensorFigures.of(cfg), L, period_s=2.0,
                              initial_attitude_sd_rad=(units.DEG, units.DEG, math.radians(60)))
    assert solutions[-1].rph_sd[:, 2].mean() == pytest.approx(bound.heading_sd_rad[-1],
                                                              rel=0.05)


def test_mems_heading_stays_unknown_through_a_turn():
    aligner, solutions = align('mems', 50.0, motion='index,at=25,angle_deg=180')
    assert not solutions[-1].heading_known
    assert aligner.heading_seed.seeded_at_s is None
    # 36 deg/h of bias: far beyond the linear range (its first-order sigma means little).
    assert np.all(aligner.heading_seed.gyrocompass.heading_sd() > math.radians(30.0))

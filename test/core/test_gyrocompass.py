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
"""The growing gyrocompass: its attitude, its joint prior, and why the prior must be joint."""

import dataclasses
import math

import numpy as np
import pytest

from helpers import perfect_measurements
from insalign_ros.core.alignment import coarse, gyrocompass as gc
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import frames, imu_errors, multi_position as mp, units
from insalign_ros.core.studies.montecarlo import ratio_band

L = math.radians(35.7)
TACTICAL = AlignmentConfig(latitude_rad=L).with_sensor(imu_errors.grade('tactical'))


def draws(runs, duration_s, seed):
    """Mean f_b, omega_ib_b of ``runs`` random attitudes with drawn biases and averaged noise."""
    rng = np.random.default_rng(seed)
    rph = np.radians(np.column_stack([rng.uniform(-10, 10, runs), rng.uniform(-10, 10, runs),
                                      rng.uniform(0, 360, runs)]))
    rot = frames.rot_nb_from_rph(*rph.T)
    f, w = perfect_measurements(rot, L)
    cfg = TACTICAL
    b_a = rng.normal(0.0, cfg.accel_bias_sd, (runs, 3))
    b_g = rng.normal(0.0, cfg.gyro_bias_sd, (runs, 3))
    root_t = math.sqrt(duration_s)
    f = f + b_a + rng.normal(0.0, cfg.accel_vrw / root_t, (runs, 3))
    w = w + b_g + rng.normal(0.0, cfg.gyro_arw / root_t, (runs, 3))
    return rot, f, w, b_a, b_g


def test_heading_sigma_is_the_bias_and_arw_floor_and_honest():
    """600 s of tactical rest: sigma = hypot(D, ARW / sqrt(T)) / (Omega cos L), 4.9 deg."""
    runs, T = 2000, 600.0
    rot, f, w, _, _ = draws(runs, T, seed=5)
    g = gc.GrowingGyrocompass(TACTICAL, runs)
    g.seed(f, w, T)
    sd = g.heading_sd()
    expected = coarse.coarse_heading_sd(TACTICAL.gyro_bias_sd, TACTICAL.gyro_arw, T, L)
    assert sd.mean() == pytest.approx(expected, rel=0.03)
    assert math.degrees(sd.mean()) == pytest.approx(5.1, abs=0.15)
    err = (rot * g.attitude().inv()).as_rotvec()[:, 2]
    lo, hi = ratio_band(runs)
    assert lo < np.sqrt(np.mean((err / sd) ** 2)) < hi


def test_joint_prior_is_not_overconfident_in_any_state():
    """NEES of [phi, B, D] (9 dof) at or below its chi-square band: the correlations hold."""
    runs, T = 2000, 60.0
    rot, f, w, b_a, b_g = draws(runs, T, seed=6)
    P = gc.joint_prior(f, w, T, TACTICAL)[:, 3:, 3:]
    e = np.concatenate([(rot * gc.coarse.coarse_align(f, w, L).inv()).as_rotvec(), b_a, b_g],
                       axis=1)
    nees = np.einsum('ri,rij,rj->r', e, np.linalg.inv(P), e)
    # Heading: exactly consistent; tilt/bias: slightly conservative (second-order margin).
    assert 6.0 < nees.mean() < 9.0 * 1.05
    tilt_bias = np.einsum('ri,rij,rj->r', e[:, [0, 1, 3, 4]],
                          np.linalg.inv(P[:, [0, 1, 3, 4]][:, :, [0, 1, 3, 4]]),
                          e[:, [0, 1, 3, 4]])
    assert tilt_bias.mean() < 4.0 * 1.05


def test_independent_priors_count_the_bias_twice():
    """
    The filter from the gyrocompass at 20 s: the joint prior ends on the ZUPT-only bound.

    The same sigmas taken as independent end 13 % low: the coarse heading error is
    ``D_E / (Omega cos L)`` plus noise, and the filter learns that same ``D_E`` again.
    """
    rot = frames.rot_nb_from_rph(0.0, 0.0, 0.4)
    f, w = perfect_measurements(rot, L)
    joint = gc.joint_prior(f[None], w[None], 20.0, TACTICAL)[0]
    independent = np.diag(np.diag(joint))
    figures = mp.SensorFigures.of(TACTICAL)
    rests = [mp.Rest(0.4, 580.0)]
    ends = [mp.sequence_bound(rests, figures, L, period_s=5.0, P0=P).heading_sd_rad[-1]
            for P in (joint, independent)]
    zupt_only = mp.sequence_bound([mp.Rest(0.4, 600.0)], figures, L, period_s=5.0,
                                  initial_attitude_sd_rad=(units.DEG, units.DEG,
                                                           math.radians(60.0)))
    assert ends[0] == pytest.approx(zupt_only.heading_sd_rad[-1], rel=0.03)
    assert ends[1] < 0.9 * ends[0]


def test_motion_restarts_the_sums_and_sway_is_not_a_heading():
    cfg = TACTICAL
    rot = frames.rot_nb_from_rph(0.0, 0.0, 1.0)
    f, w = perfect_measurements(rot, L)
    g = gc.GrowingGyrocompass(cfg, 2)
    for _ in range(30):
        g.add(np.tile(f, (2, 1)), np.tile(w, (2, 1)), 1.0)
    g.add(np.tile(f, (2, 1)), np.tile(w, (2, 1)), 1.0, at_rest=np.array([True, False]))
    np.testing.assert_allclose(g.duration_s, [31.0, 0.0])
    assert g.heading_sd()[1] == math.inf
    np.testing.assert_allclose(g.attitude()[0].as_matrix(), rot.as_matrix(), atol=1e-9)
    # A 0.2 deg/s sway about down (detector: rest) scatters the interval rates: its leak into
    # the mean rate (0.3 deg of excursion over 30 s) leaves no heading worth the name.
    sway = gc.GrowingGyrocompass(cfg, 1)
    for k in range(30):
        rate = w + np.array([0.0, 0.0, math.radians(0.2) * math.cos(0.7 * k)])
        sway.add(f[None], rate[None], 1.0)
    assert sway.swaying[0] and not g.swaying[0]
    assert sway.heading_sd()[0] > 10.0 * max(g.heading_sd()[0], math.radians(5.0))


def test_a_rocking_body_widens_the_heading_by_its_leak():
    """
    A parked vehicle rocking: the mean rate is off by (theta_end - theta_start) / T.

    Error-free means plus a rocking of 0.01 deg about the horizontal axes, a navigation-grade
    ARW (the leak, 4e-6 rad/s at 60 s, is 40 times its noise): the leak-aware sigma covers
    the heading error at every length, and shrinks as 1/T.
    """
    cfg = AlignmentConfig(latitude_rad=L).with_sensor(imu_errors.grade('navigation'))
    rot = frames.rot_nb_from_rph(0.0, 0.0, 1.0)
    f, w = perfect_measurements(rot, L)
    rng = np.random.default_rng(2)
    t = np.arange(601.0)[:, None, None]  # the intervals' ends [s]
    hz, phase = rng.uniform(0.8, 3.0, (1, 16, 2)), rng.uniform(0.0, 2.0 * np.pi, (1, 16, 2))
    theta = np.sin(2.0 * np.pi * hz * t + phase).sum(axis=1)
    theta = np.radians(0.01) * theta / theta.std(axis=0)
    g = gc.GrowingGyrocompass(dataclasses.replace(cfg, gyro_bias_sd=0.0), 1)
    sds, errors = [], []
    for k in range(600):  # 1-s intervals: the rotation over each is theta's step
        rotvec = w.copy()
        rotvec[:2] += theta[k + 1] - theta[k]
        g.add(f[None], rotvec[None], 1.0)
        if k + 1 in (60, 200, 600):
            sds.append(g.heading_sd()[0])
            heading = frames.heading_from_rot_nb(g.attitude())[0]
            errors.append(abs(frames.wrap_to_pi(heading - 1.0)))
    assert g.swaying[0]
    assert np.all(np.array(errors) < 3.0 * np.array(sds)), (errors, sds)
    assert sds[0] > sds[1] > sds[2] and np.isfinite(sds[2])
    assert max(errors) > 0.1 * sds[0]  # the leak is there: the sigma is not idle

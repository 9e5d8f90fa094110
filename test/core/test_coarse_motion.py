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
"""Coarse alignment under angular motion (the paper's wave and wind sway)."""

import math

import numpy as np
import pytest

from insalign_ros.core.alignment import coarse
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import frames, imu_errors
from insalign_ros.core.sim import imu_sim

L = math.radians(35.7)
RPH = np.radians([1.0, -2.0, 137.0])
PAPER = imu_errors.grade('paper')
SWAY = imu_sim.Disturbances(sway_amplitude_rad=tuple(np.radians([0.5, 0.3, 0.1])),
                            sway_frequency_hz=0.2)


def window(duration_s, disturbances, runs, seed, spec=PAPER, latitude=L):
    data = imu_sim.simulate_static_imu(imu_sim.Site(latitude), RPH, duration_s + 0.01, 100.0,
                                       spec, seed, disturbances, runs=runs)
    t_ns = (np.round(data.t_s * 1e9)).astype(np.int64) + 10 ** 18
    return data, t_ns


def heading_errors_deg(rot_nb, rph_true):
    return np.degrees(frames.wrap_to_pi(frames.rph_from_rot_nb(rot_nb)[2] - rph_true[2]))


@pytest.mark.parametrize('disturbances, expected', [(None, False), (SWAY, True)])
def test_motion_is_detected_only_with_sway(disturbances, expected):
    data, t_ns = window(10.0, disturbances, 8, 1)
    cfg = AlignmentConfig(latitude_rad=L)
    w = coarse.CoarseWindow(t_ns, data.f_b, data.omega_ib_b, cfg)
    assert w.angular_motion is expected
    if not expected:
        assert w.motion_ratio < 2.5  # white noise: ~chi-square(9)/9


def test_static_mems_is_not_motion():
    mems = imu_errors.grade('mems')
    data, t_ns = window(10.0, None, 8, 2, spec=mems)
    cfg = AlignmentConfig(latitude_rad=L).with_sensor(mems)
    assert not coarse.CoarseWindow(t_ns, data.f_b, data.omega_ib_b, cfg).angular_motion


@pytest.mark.parametrize('duration_s', [30.0, 60.0])
def test_inertial_frame_alignment_under_sway_matches_its_sigma(duration_s):
    runs = 80
    data, t_ns = window(duration_s, SWAY, runs, 3)
    dt = np.full(t_ns.size, 0.01)
    rot = coarse.inertial_frame_align(data.omega_ib_b, data.f_b, dt, L)
    truth = data.rph_true[-1]
    err = heading_errors_deg(rot, truth)
    predicted = math.degrees(coarse.inertial_frame_heading_sd(PAPER.accel_vrw,
                                                              PAPER.gyro_bias_sd, duration_s, L))
    ratio = np.sqrt(np.mean(err ** 2)) / predicted
    assert 0.7 < ratio < 1.4, (ratio, predicted)
    # Tilt at the end of the window, sway included, to the accelerometer-bias floor.
    tilt = np.degrees(frames.wrap_to_pi(np.stack(frames.rph_from_rot_nb(rot), -1)[:, :2]
                                        - truth[:2]))
    assert np.sqrt(np.mean(tilt ** 2)) < 0.02


def test_mean_rate_triad_is_ruined_by_sway_but_honest_without():
    runs = 80
    quiet, t_ns = window(10.0, None, runs, 4)
    swaying, _ = window(10.0, SWAY, runs, 4)
    predicted = math.degrees(coarse.coarse_heading_sd(PAPER.gyro_bias_sd, PAPER.gyro_arw, 10.0,
                                                      L))
    err = heading_errors_deg(coarse.coarse_align(quiet.f_b.mean(1), quiet.omega_ib_b.mean(1), L),
                             quiet.rph_true[-1])
    assert 0.75 < np.sqrt(np.mean(err ** 2)) / predicted < 1.3
    err = heading_errors_deg(coarse.coarse_align(swaying.f_b.mean(1),
                                                 swaying.omega_ib_b.mean(1), L),
                             swaying.rph_true[-1])
    assert np.sqrt(np.mean(err ** 2)) > 5 * predicted


def test_aligner_extends_the_window_under_sway_and_stays_honest():
    runs = 20
    data, t_ns = window(90.0, SWAY, runs, 5)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L), runs=runs)
    solutions = aligner.add_samples(t_ns, data.f_b, data.omega_ib_b)
    w = aligner.coarse_window
    assert w.angular_motion
    assert 10.0 < w.duration_s <= 120.0
    assert math.degrees(w.heading_sd) <= 10.0 + 1e-9
    first = solutions[0]
    k = np.searchsorted(t_ns, first.t_ns)
    z = heading_errors_deg(first.rot_nb, data.rph_true[k]) / np.degrees(first.rph_sd[:, 2])
    assert np.sqrt(np.mean(z ** 2)) < 1.5  # the coarse heading sigma is honest
    last = solutions[-1]
    k = np.searchsorted(t_ns, last.t_ns)
    err = heading_errors_deg(last.rot_nb, data.rph_true[k])
    assert np.sqrt(np.mean(err ** 2)) < 3.0  # gyrocompassing converges under sway
    assert np.sqrt(np.mean((err / np.degrees(last.rph_sd[:, 2])) ** 2)) < 1.6


def test_duration_needed_inverts_the_sigma():
    cfg = AlignmentConfig(latitude_rad=L)
    data, t_ns = window(10.0, SWAY, 2, 6)
    w = coarse.CoarseWindow(t_ns, data.f_b, data.omega_ib_b, cfg)
    target = math.radians(5.0)
    t_needed = w.duration_needed_s(target)
    assert coarse.inertial_frame_heading_sd(cfg.accel_vrw, cfg.gyro_bias_sd, t_needed,
                                            L, cfg.gyro_arw) == pytest.approx(target, rel=1e-9)
    # The gyros' ARW counts: without it the window would end sooner than the sigma allows.
    assert coarse.inertial_frame_heading_sd(cfg.accel_vrw, cfg.gyro_bias_sd, t_needed,
                                            L) < target
    assert w.duration_needed_s(coarse.heading_floor(cfg.gyro_bias_sd, L) * 0.5) == math.inf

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
"""Analytic coarse alignment (gravity and Earth rate) and the floors of static alignment."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from helpers import perfect_measurements
from insalign_ros.core.alignment import coarse
from insalign_ros.core.nav import earth, frames, units

ATTITUDES_DEG = [(0.0, 0.0, 0.0),        # level, north
                 (0.0, 0.0, 90.0),       # level, east
                 (0.0, 0.0, 137.0),
                 (0.0, 0.0, 359.5),
                 (10.0, -20.0, 137.0),   # tilted
                 (-30.0, 45.0, 250.0),
                 (180.0, 0.0, 45.0),     # upside down
                 (170.0, -10.0, 300.0)]


def _angle(rot_a, rot_b):
    return np.linalg.norm((rot_a * rot_b.inv()).as_rotvec(), axis=-1)


@pytest.mark.parametrize('latitude_deg', [35.7, -60.0, 0.0, 80.0])
@pytest.mark.parametrize('rph_deg', ATTITUDES_DEG)
def test_coarse_align_recovers_attitude_from_noise_free_means(rph_deg, latitude_deg):
    L = math.radians(latitude_deg)
    rot = frames.rot_nb_from_rph(*np.radians(rph_deg))
    f, w = perfect_measurements(rot, L)
    est = coarse.coarse_align(f, w, L)
    assert _angle(est, rot) < 1e-9


def test_coarse_align_batched():
    L = math.radians(35.7)
    rot = frames.rot_nb_from_rph(*np.radians(np.array(ATTITUDES_DEG)).T)
    f, w = perfect_measurements(rot, L)
    est = coarse.coarse_align(f, w, L)
    assert len(est) == len(ATTITUDES_DEG)
    assert _angle(est, rot).max() < 1e-9


def test_coarse_align_is_exact_in_tilt_with_a_gyro_bias():
    # Gravity is the primary TRIAD vector: a gyro error tilts nothing.
    L = math.radians(35.7)
    rot = frames.rot_nb_from_rph(*np.radians([5.0, -3.0, 60.0]))
    f, w = perfect_measurements(rot, L)
    est = coarse.coarse_align(f, w + np.array([3e-6, -2e-6, 1e-6]), L)
    np.testing.assert_allclose(est.apply(f), [0.0, 0.0, -earth.normal_gravity(L)],
                               atol=1e-12)
    assert _angle(est, rot) > 1e-3  # heading is off (about 0.04 rad)


@pytest.mark.parametrize('rph_deg', ATTITUDES_DEG)
def test_level_roll_pitch_with_given_heading(rph_deg):
    L = math.radians(35.7)
    roll, pitch, heading = np.radians(rph_deg)
    rot = frames.rot_nb_from_rph(roll, pitch, heading)
    f, _ = perfect_measurements(rot, L)
    est = coarse.level(f, heading)
    assert _angle(est, rot) < 1e-12
    est = coarse.level(f, 0.0)
    r, p, h = frames.rph_from_rot_nb(est)
    r_true, p_true, _ = frames.rph_from_rot_nb(rot)
    assert frames.wrap_to_pi(r - r_true) == pytest.approx(0.0, abs=1e-12)
    assert p == pytest.approx(p_true, abs=1e-12)
    assert h == pytest.approx(0.0, abs=1e-12) or h == pytest.approx(2 * math.pi, abs=1e-12)


def test_level_batched_and_bias_tilts():
    # An accelerometer bias B on x looks like a pitch of B/g (the levelling floor).
    g = 9.8
    f = np.array([[0.0, 0.0, -g], [1e-3, 0.0, -g], [0.0, -2e-3, -g]])
    r, p, h = frames.rph_from_rot_nb(coarse.level(f, np.array([0.0, 1.0, 2.0])))
    np.testing.assert_allclose(p, [0.0, math.atan2(1e-3, g), 0.0], atol=1e-15)
    np.testing.assert_allclose(r, [0.0, 0.0, math.atan2(2e-3, g)], atol=1e-15)
    np.testing.assert_allclose(h, [0.0, 1.0, 2.0], atol=1e-15)


def test_coarse_heading_sd_closed_form():
    L = math.radians(35.7)
    bias, arw, T = 0.01 * units.DEG_PER_HOUR, 0.01 * units.DEG_PER_SQRT_HOUR, 10.0
    expected = math.hypot(bias, arw / math.sqrt(T)) / (earth.OMEGA_IE * math.cos(L))
    assert coarse.coarse_heading_sd(bias, arw, T, L) == pytest.approx(expected, rel=1e-14)
    # Paper grade, 10 s: 0.891 deg (the ARW term dominates).
    assert math.degrees(coarse.coarse_heading_sd(bias, arw, T, L)) == pytest.approx(
        0.8912, abs=1e-4)
    assert coarse.coarse_heading_sd(bias, 0.0, T, L) == pytest.approx(
        coarse.heading_floor(bias, L), rel=1e-14)
    # Southern hemisphere: same, |cos L|.
    assert coarse.coarse_heading_sd(bias, arw, T, -L) == pytest.approx(expected, rel=1e-14)
    # MEMS (36 deg/h): far beyond Earth rate.
    assert coarse.coarse_heading_sd(36 * units.DEG_PER_HOUR, 0.3 * units.DEG_PER_SQRT_HOUR,
                                    10.0, L) > 0.5


def test_floors_closed_forms():
    L = math.radians(35.7)
    # D_E / (Omega cos L): 0.01 deg/h -> 0.0469 deg at 35.7 deg.
    floor = coarse.heading_floor(0.01 * units.DEG_PER_HOUR, L)
    assert floor == pytest.approx(0.01 * units.DEG_PER_HOUR / (7.292115e-5 * math.cos(L)),
                                  rel=1e-14)
    assert math.degrees(floor) == pytest.approx(0.04691, abs=1e-5)
    # B / g: 100 ug -> 1.0009e-4 rad (g = 9.7979 at 35.7 deg).
    tilt = coarse.tilt_floor(100 * units.MICRO_G, L)
    assert tilt == pytest.approx(100 * units.MICRO_G / earth.normal_gravity(L), rel=1e-14)
    assert tilt == pytest.approx(1.00089e-4, rel=1e-5)
    assert coarse.tilt_floor(100 * units.MICRO_G, L, 1000.0) > tilt


def test_coarse_heading_sd_predicts_the_scatter():
    """Seeded scatter of coarse_align over noisy means matches coarse_heading_sd."""
    L = math.radians(35.7)
    rng = np.random.default_rng(31)
    runs = 4000
    bias, arw, T = 0.5 * units.DEG_PER_HOUR, 0.1 * units.DEG_PER_SQRT_HOUR, 30.0
    sd = math.hypot(bias, arw / math.sqrt(T))
    rot = Rotation.from_euler('ZYX', [1.0, 0.05, -0.03])
    f, w = perfect_measurements(rot, L)
    w_noisy = w + rng.standard_normal((runs, 3)) * sd
    est = coarse.coarse_align(np.broadcast_to(f, (runs, 3)), w_noisy, L)
    err = frames.wrap_to_pi(frames.heading_from_rot_nb(est) - frames.heading_from_rot_nb(rot))
    predicted = coarse.coarse_heading_sd(bias, arw, T, L)
    assert np.std(err) == pytest.approx(predicted, rel=0.05)
    assert abs(np.mean(err)) < 4 * predicted / math.sqrt(runs)


def test_tapered_weights_and_their_white_noise_cost():
    w = coarse.tapered_weights(1001, 0.1)
    assert w.sum() == pytest.approx(1.0, abs=1e-15)
    assert np.all(w > 0.0) and np.all(np.diff(w[:51]) > 0.0)
    np.testing.assert_allclose(w, w[::-1], rtol=0, atol=1e-18)
    assert np.ptp(w[60:-60]) < 1e-18  # flat between the ramps
    # A Tukey window of taper fraction a: mean(w^2) / mean(w)^2 = (1 - 5a/8) / (1 - a/2)^2.
    assert coarse.white_gain(w) == pytest.approx((1 - 0.0625) / 0.95 ** 2, rel=2e-3)
    np.testing.assert_array_equal(coarse.tapered_weights(2, 0.1), [0.5, 0.5])
    assert coarse.white_gain(coarse.tapered_weights(50, 0.0)) == pytest.approx(1.0, rel=1e-14)


@pytest.mark.parametrize('line_hz', [17.3, 41.9, 10.05])
def test_tapered_mean_does_not_leak_a_vibration_line(line_hz):
    """A plain 10-s mean leaks up to ~2 theta / T of a line; the tapered one < 1/50 of it."""
    theta, T = math.radians(0.002), 10.0
    t = np.arange(1001) / 100.0
    w = coarse.tapered_weights(t.size, coarse.CoarseWindow.TAPER_FRACTION)
    phases = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
    rate = 2.0 * np.pi * line_hz * theta * np.cos(2.0 * np.pi * line_hz * t[:, None] + phases)
    plain, tapered = np.abs(rate.mean(axis=0)).max(), np.abs(w @ rate).max()
    # Sampled: the Dirichlet kernel's pi f dt / sin(pi f dt) over the continuous 2 theta / T.
    x = math.pi * line_hz / 100.0
    assert 0.3 * 2.0 * theta / T < plain <= 2.0 * theta / T * x / math.sin(x) * 1.01
    assert tapered < plain / 50.0


@pytest.mark.parametrize('line_hz', [25.0, 17.3, 41.9])
def test_coarse_heading_under_a_vibration_line(line_hz):
    """
    Paper IMU, angular vibration: the window's heading stays within its sigma.

    The 10-s window holds 1001 samples (its end included, as the aligner's): a non-integer
    number of cycles even at 25 Hz.
    """
    from insalign_ros.core.config import AlignmentConfig
    from insalign_ros.core.nav import imu_errors
    from insalign_ros.core.sim import imu_sim
    L, runs = math.radians(45.0), 24
    spec = imu_errors.GRADES['paper']
    vibration = imu_sim.Disturbances(vibration_frequency_hz=line_hz,
                                     vibration_angular_amplitude_rad=math.radians(0.002))
    rng = np.random.default_rng(5)
    f_b, omega_ib_b, heading_true = [], [], []
    for heading_deg in np.linspace(0.0, 360.0, runs, endpoint=False):  # the leak is fixed in b
        data = imu_sim.simulate_static_imu(imu_sim.Site(L), np.radians([1.0, -2.0, heading_deg]),
                                           10.01, 100.0, spec, rng, vibration)
        f_b.append(data.f_b)
        omega_ib_b.append(data.omega_ib_b)
        heading_true.append(data.rph_true[-1, 2])
    t_ns = np.arange(data.t_s.size, dtype=np.int64) * 10_000_000
    cfg = AlignmentConfig(latitude_rad=L, gyro_arw=spec.gyro_arw, gyro_bias_sd=spec.gyro_bias_sd)
    window = coarse.CoarseWindow(t_ns, np.stack(f_b), np.stack(omega_ib_b), cfg)
    assert not window.angular_motion
    heading = frames.heading_from_rot_nb(window.attitude())
    err = frames.wrap_to_pi(heading - np.array(heading_true))
    ratio = math.sqrt(np.mean(err ** 2)) / window.heading_sd
    # 24 runs: chi-square 99 % band of the RMS ratio; a plain mean gives about 4.5 here.
    assert 0.6 < ratio < 1.35, ratio

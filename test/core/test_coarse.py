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

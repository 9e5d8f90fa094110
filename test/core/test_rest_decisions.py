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
"""The rest decisions: the rest checks at their limits, the coarse window's motion, intervals."""

import dataclasses
import math

import numpy as np
import pytest

from helpers import stamps_ns, T0_NS
from insalign_ros.core.alignment.coarse_window import CoarseBuffer
from insalign_ros.core.alignment.rest_decisions import (GRAVITY_TOLERANCE, MAX_REST_RATE,
                                                        RestDecider)
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.motion.motion_monitor import MotionMonitor
from insalign_ros.core.nav import earth, imu_errors

L = math.radians(45.0)
RATE = 100.0
PERIOD_NS = 10 ** 9
CONFIG = dataclasses.replace(AlignmentConfig(latitude_rad=L).with_sensor(
    imu_errors.GRADES['paper']), stationarity_detector=True)
G = earth.normal_gravity(L, 0.0)


def decider(config=CONFIG, runs=1):
    return RestDecider(config, runs, PERIOD_NS, MotionMonitor(30.0, 10))


def static_record(duration_s, runs=1, seed=11):
    """Level IMU at rest: f_b = (0, 0, -g), Earth rate, seeded white noise of paper grade."""
    rng = np.random.default_rng(seed)
    n = int(duration_s * RATE)
    f = np.array([0.0, 0.0, -G]) + rng.normal(0.0, 1e-4, (runs, n, 3))
    w = earth.omega_ie_n(L) + rng.normal(0.0, 1e-6, (runs, n, 3))
    return stamps_ns(n, RATE), f, w


@pytest.mark.parametrize('factor, refused', [(1.0, False), (1.0 + 0.99 * GRAVITY_TOLERANCE, False),
                                             (1.0 + 1.01 * GRAVITY_TOLERANCE, True),
                                             (1.0 - 1.01 * GRAVITY_TOLERANCE, True)])
def test_rest_check_of_the_mean_force_at_its_limit(factor, refused):
    text = decider().rest_check(np.array([[0.0, 0.0, -G * factor]]), np.zeros((1, 3)))
    assert bool(text) == refused
    if refused:
        assert f'{G * factor:.3f} m/s^2, not gravity ({G:.3f})' in text


def test_rest_check_names_g_units_and_turning():
    rest = decider(runs=2)
    text = rest.rest_check(np.array([[0.0, 0.0, -G], [0.0, 0.0, -1.0]]), np.zeros((2, 3)))
    assert 'not gravity' in text  # the worst run decides; the first run's norm is shown
    f = np.array([[0.0, 0.0, -G]] * 2)
    assert rest.rest_check(f, np.array([[0.0, 0.0, 0.99 * MAX_REST_RATE]] * 2)) == ''
    text = rest.rest_check(f, np.array([[0.0, 0.0, 0.0], [1.01 * MAX_REST_RATE, 0.0, 0.0]]))
    assert text.startswith('mean angular rate is 0.0000 rad/s: the IMU is turning')


def test_detector_off_decides_nothing():
    rest = decider(dataclasses.replace(CONFIG, stationarity_detector=False))
    t, f, w = static_record(3.0)
    buffer = CoarseBuffer(10.0)
    buffer.start(t[0])
    buffer.take(t, f, w)
    assert rest.detector is None and rest.coarse_motion(buffer) == ''
    assert buffer.check_ns == T0_NS  # nothing checked
    assert rest.interval(f, w, np.full(t.size, 0.01), 0, 100) is None
    assert rest.snapshot() is None


def test_coarse_window_at_rest_is_checked_period_by_period():
    rest = decider()
    t, f, w = static_record(3.0)  # last sample at 2.99 s: two complete periods
    buffer = CoarseBuffer(10.0)
    buffer.start(t[0])
    buffer.take(t, f, w)
    assert rest.coarse_motion(buffer) == ''
    assert buffer.check_ns == T0_NS + 2 * PERIOD_NS
    assert rest.motion.events == 0 and buffer.joined()[0].size == 300


def test_a_knock_drops_the_coarse_window_through_its_period():
    rest = decider()
    t, f, w = static_record(4.0)
    w[:, 150:160, 0] += 0.2  # 0.2 rad/s for 0.1 s in the second period
    buffer = CoarseBuffer(10.0)
    buffer.start(t[0])
    buffer.take(t, f, w)
    text = rest.coarse_motion(buffer)
    assert text.startswith('moving (stationarity detector; rate up to ')
    assert rest.motion.events == 1
    # Dropped through the end of the moving period (2 s); the window restarts after it.
    assert buffer.t0_ns == T0_NS + 2 * PERIOD_NS + 10 ** 7
    assert buffer.end_ns == buffer.t0_ns + 10 * PERIOD_NS
    assert buffer.joined()[0].size == 199
    # The periods after the motion count from the first sample after it.
    assert buffer.check_ns == buffer.t0_ns + PERIOD_NS


def test_intervals_at_once_equal_one_by_one_and_restore_takes_the_detector_back():
    rest = decider(runs=2)
    t, f, w = static_record(6.0, runs=2)
    f[1, 310:330, 0] += 0.5  # run 1 pushed in the fourth interval
    dt = np.full(t.size, 1.0 / RATE)
    starts = np.arange(0, 600, 100)
    ends = starts + 99
    dv = f.reshape(2, 6, 100, 3).sum(axis=2) * 0.01
    rotvec = w.reshape(2, 6, 100, 3).sum(axis=2) * 0.01
    C_bb = np.broadcast_to(np.eye(3), (2, 6, 3, 3)) + np.zeros((2, 6, 3, 3))
    C_bb[..., 0, 1], C_bb[..., 1, 0] = -rotvec[..., 2], rotvec[..., 2]
    snapshot = rest.snapshot()
    at_once = rest.intervals(f, w, dt, starts, ends, dv, C_bb)
    assert at_once.shape == (2, 6)
    assert at_once[0].all() and not at_once[1, 3] and at_once[1, :3].all()
    rest.restore(snapshot)
    one_by_one = np.array([rest.interval(f, w, dt, s, s + 100, (dv[:, k], C_bb[:, k]))
                           for k, s in enumerate(starts)]).T
    np.testing.assert_array_equal(one_by_one, at_once)
    # Intervals of different lengths are left to the one-by-one path.
    assert rest.intervals(f, w, dt, np.array([0, 100]), np.array([99, 249]), dv[:, :2],
                          C_bb[:, :2]) is None

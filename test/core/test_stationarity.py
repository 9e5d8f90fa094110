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
"""The stationarity detector: false alarms at rest (grades, sway, vibration), knocks seen."""

import math

import numpy as np
import pytest
from scipy import stats

from helpers import PAPER_LATITUDE_RAD
from insalign_ros.core.motion import stationarity
from insalign_ros.core.nav import imu_errors
from insalign_ros.core.sim import imu_sim, motion_profile as mp

L = PAPER_LATITUDE_RAD
RATE = 100
ALPHA = 1e-4  # the detector's stated false-alarm rate per window (the config default)
SWAY = imu_sim.Disturbances(sway_amplitude_rad=tuple(np.radians([0.5, 0.3, 0.1])),
                            sway_frequency_hz=0.2)
VIBRATION = imu_sim.Disturbances(vibration_frequency_hz=25.0,
                                 vibration_accel_amplitude_mps2=0.2,
                                 vibration_angular_amplitude_rad=1e-4)
RANDOM_VIBRATION = imu_sim.Disturbances(vibration_accel_random_sd_mps2=0.05,
                                        vibration_gyro_random_sd_radps=0.01)


def detector_for(spec, runs, disturbances=None):
    """
    Build the detector as the aligner does from a config ``with_sensor(spec)``.

    Random vibration is white noise, so a user configures it into the noise figures.
    """
    vrw, arw = spec.accel_vrw, spec.gyro_arw
    if disturbances is not None:
        vrw = math.hypot(vrw, disturbances.vibration_accel_random_sd_mps2 / math.sqrt(RATE))
        arw = math.hypot(arw, disturbances.vibration_gyro_random_sd_radps / math.sqrt(RATE))
    return stationarity.StationarityDetector(
        vrw, arw, math.hypot(spec.accel_bias_sd, spec.accel_bias_instability),
        math.hypot(spec.gyro_bias_sd, spec.gyro_bias_instability), L, false_alarm=ALPHA,
        runs=runs)


def moving_windows(spec, runs, duration_s, seed, disturbances=None, motion=None):
    """Detector decisions (windows, runs): True = moving; random attitude per run."""
    rng = np.random.default_rng(seed)
    f_b, w_b = [], []
    for r in range(runs):
        rph = np.radians([rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(0, 360)])
        data = imu_sim.simulate_static_imu(imu_sim.Site(L), rph, duration_s, RATE, spec,
                                           seed * 100 + r, disturbances, motion=motion)
        f_b.append(data.f_b)
        w_b.append(data.omega_ib_b)
    f_b, w_b = np.array(f_b), np.array(w_b)
    detector = detector_for(spec, runs, disturbances)
    dt = np.full(RATE, 1.0 / RATE)
    return np.array([~detector.window(f_b[:, k:k + RATE], w_b[:, k:k + RATE], dt).at_rest
                     for k in range(0, f_b.shape[1], RATE)])


def false_alarm_limit(windows):
    """At or below the stated rate: the count a rate-ALPHA process exceeds with 0.1 %."""
    return int(stats.poisson.ppf(0.999, ALPHA * windows))


CASES = [(grade, None) for grade in imu_errors.GRADES] + [
    (grade, dist) for grade in ('paper', 'mems')
    for dist in (SWAY, VIBRATION, RANDOM_VIBRATION)]


@pytest.mark.parametrize('grade, disturbances', CASES)
def test_false_alarms_at_rest(grade, disturbances):
    # 1500 windows (issue 16: 3000 before, 0 alarms in every case either way); the slow suite
    # has 15000 of another seed.
    moving = moving_windows(imu_errors.GRADES[grade], 5, 300.0, 3, disturbances)
    assert moving.sum() <= false_alarm_limit(moving.size)


@pytest.mark.slow
@pytest.mark.parametrize('grade, disturbances', CASES)
def test_false_alarms_at_rest_many_runs(grade, disturbances):
    moving = moving_windows(imu_errors.GRADES[grade], 25, 600.0, 4, disturbances)
    assert moving.sum() <= false_alarm_limit(moving.size)


KNOCKS = [{'accel_mps2': 0.3}, {'accel_mps2': 0.3, 'axis': 'y'},
          {'accel_mps2': 0.3, 'axis': 'z'},
          # a pure yaw knock of peak rate 0.05 rad/s: Y pi / T = 0.05
          {'accel_mps2': 0.0, 'yaw_deg': math.degrees(0.05 * 2.0 / math.pi)}]


@pytest.mark.parametrize('grade', ['paper', 'navigation', 'mems'])
@pytest.mark.parametrize('knock', KNOCKS)
def test_every_knock_is_detected(grade, knock):
    # 2 s knocks (the shape) at window offsets 0.37 s and 0.9 s, random attitudes.
    for at in (20.37, 20.9):
        motion = mp.MotionProfile([mp.Segment.make('knock', 2.0, at, **knock)])
        moving = moving_windows(imu_errors.GRADES[grade], 5, 30.0, 5, motion=motion)
        assert moving[20:23].any(axis=0).all()  # every run
        assert not moving[:20].any() and not moving[24:].any()  # nothing outside


def test_thresholds_follow_the_noise_figures():
    paper, mems = (detector_for(imu_errors.GRADES[g], 1) for g in ('paper', 'mems'))
    # chi-square thresholds at alpha / 4 per test, whatever the IMU
    assert paper.change_threshold == mems.change_threshold == pytest.approx(
        stats.chi2.isf(ALPHA / 4, 3))
    assert paper.magnitude_threshold == pytest.approx(stats.chi2.isf(ALPHA / 4, 1))
    assert paper.rest_max_rate_radps == 0.03
    with pytest.raises(ValueError, match='false_alarm'):
        stationarity.StationarityDetector(1e-3, 1e-5, 1e-3, 1e-7, L, false_alarm=0.0)

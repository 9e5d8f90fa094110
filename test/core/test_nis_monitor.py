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
"""The NIS consistency monitor, its adaptation, and the implausible-data warnings."""

import math

import numpy as np
import pytest
from scipy import stats

from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import earth, frames, imu_errors
from insalign_ros.core.noise import plausibility
from insalign_ros.core.noise.nis_monitor import NisMonitor
from insalign_ros.core.sim import imu_sim

LAT = math.radians(35.7)


def test_window_bounds_are_chi_square_for_its_dof():
    monitor = NisMonitor(window_steps=30, level=0.999)
    rng = np.random.default_rng(3)
    for nis in rng.chisquare(3, 30):
        monitor.add(np.array([nis]), 3, np.array([True]))
    v = monitor.last
    assert v.dof == 90
    assert v.high == pytest.approx(stats.chi2.ppf(0.9995, 90) / 90)
    assert v.low == pytest.approx(stats.chi2.ppf(0.0005, 90) / 90)


def test_consistent_nis_rarely_fails_and_scaled_nis_fails_with_its_ratio():
    rng = np.random.default_rng(4)
    monitor = NisMonitor()
    for nis in rng.chisquare(3, 30 * 200):  # 200 windows of a consistent filter
        monitor.add(np.array([nis]), 3, np.array([True]))
    assert monitor.failures <= 2  # 0.05 % per window: 0.1 expected
    scaled = NisMonitor()
    ratios = [scaled.add(np.array([4.0 * nis]), 3, np.array([True]))
              for nis in rng.chisquare(3, 30)]
    assert scaled.failures == 1
    assert ratios[-1] == pytest.approx(4.0, rel=0.35)
    assert 'does not match this IMU' in scaled.warning()


def test_rejected_updates_are_not_counted():
    monitor = NisMonitor(window_steps=2)
    monitor.add(np.array([1000.0, 3.0]), 3, np.array([False, True]))
    monitor.add(np.array([3.0, 3.0]), 3, np.array([True, True]))
    assert monitor.last.dof == 9
    assert monitor.last.ratio == pytest.approx(1.0)


def test_matched_inflation_attributes_the_excess_to_the_process_noise():
    monitor = NisMonitor()
    # S = 1.1e-4 per axis of which Qd 1e-6; NIS 4.5x: the excess 3.85e-4 needs Qd x 386.
    assert monitor.matched_inflation(4.5, 1.1e-4, 1e-6) == pytest.approx(386.0)
    assert monitor.inflation == pytest.approx(386.0)


def _vibration_data(seed=2):
    site = imu_sim.Site(LAT)
    dist = imu_sim.Disturbances(vibration_accel_random_sd_mps2=0.2,
                                vibration_gyro_random_sd_radps=math.radians(0.005))
    data = imu_sim.simulate_static_imu(site, np.radians([0.0, 0.0, 30.0]), 600.0, 100.0,
                                       imu_errors.GRADES['paper'], seed, dist)
    t_ns = 10 ** 18 + np.arange(data.t_s.size, dtype=np.int64) * 10_000_000
    return t_ns, data


def test_wrong_figures_given_are_caught_and_adapted():
    """
    Catch and adapt wrong figures given (Table 1 on vibration data).

    Table 1 given on the vibration data (VRW 20x too small): the monitor warns and inflates
    the process noise; roll and pitch then cover their errors (they were 2-3 sigma off).
    """
    t_ns, data = _vibration_data()
    aligner = StaticAligner(AlignmentConfig(latitude_rad=LAT, noise_auto=False,
                                            adapt_noise=True, zero_rate='off'))
    last = aligner.add_samples(t_ns, data.f_b, data.omega_ib_b)[-1]
    consistency = last.noise['consistency']
    assert consistency['windows_failed'] >= 1
    assert consistency['noise_inflation'] > 100.0
    assert any('does not match this IMU' in w for w in last.noise['noise_warnings'])
    error = frames.wrap_to_pi(last.rph[0] - np.radians([0.0, 0.0, 30.0]))
    assert np.all(np.abs(error[:2]) / last.rph_sd[0, :2] < 2.0)


def test_no_warning_on_a_clean_paper_imu():
    site = imu_sim.Site(LAT)
    data = imu_sim.simulate_static_imu(site, np.radians([2.0, 1.0, 80.0]), 120.0, 100.0,
                                       imu_errors.GRADES['paper'], 9)
    t_ns = 10 ** 18 + np.arange(data.t_s.size, dtype=np.int64) * 10_000_000
    aligner = StaticAligner(AlignmentConfig(latitude_rad=LAT, noise_auto=True, zero_rate='off'))
    last = aligner.add_samples(t_ns, data.f_b, data.omega_ib_b)[-1]
    assert last.noise['noise_warnings'] == []
    assert last.noise['consistency']['windows_failed'] == 0


# -- implausible data -----------------------------------------------------------------------
def _rest(rph_deg=(0.0, 0.0, 0.0)):
    rot = frames.rot_nb_from_rph(*np.radians(rph_deg))
    f_b = rot.inv().apply(-earth.gravity_n(LAT))
    omega = rot.inv().apply(earth.omega_ie_n(LAT))
    return f_b, omega


def test_clean_rest_data_give_no_warning():
    assert plausibility.rest_warnings(*_rest((3.0, -2.0, 40.0))) == []


def test_rates_in_deg_per_s_warn():
    f_b, omega = _rest()
    warnings = plausibility.rest_warnings(f_b, np.degrees(omega))
    assert len(warnings) == 1 and 'deg/s instead of rad/s' in warnings[0]


def test_gravity_on_minus_z_warns():
    f_b, omega = _rest()
    warnings = plausibility.rest_warnings(-f_b, omega)
    assert len(warnings) == 1 and 'upside down' in warnings[0]
    # a truly upside-down IMU aligns anyway (a warning, not a refusal)
    site = imu_sim.Site(LAT)
    data = imu_sim.simulate_static_imu(site, np.radians([180.0, 0.0, 60.0]), 60.0, 100.0,
                                       imu_errors.GRADES['paper'], 1)
    t_ns = 10 ** 18 + np.arange(data.t_s.size, dtype=np.int64) * 10_000_000
    aligner = StaticAligner(AlignmentConfig(latitude_rad=LAT, noise_auto=True, zero_rate='off'))
    last = aligner.add_samples(t_ns, data.f_b, data.omega_ib_b)[-1]
    assert any('upside down' in w for w in last.noise['noise_warnings'])
    assert abs(frames.wrap_to_pi(last.rph[0, 0] - math.pi)) < math.radians(0.1)


def test_noise_beyond_any_grade_warns():
    class Estimate:
        gyro_arw = math.radians(10.0) / 60.0  # 10 deg/sqrt(h)
        accel_vrw = 0.001
    f_b, omega = _rest()
    warnings = plausibility.rest_warnings(f_b, omega, Estimate())
    assert len(warnings) == 1 and 'beyond any IMU grade' in warnings[0]


def test_a_wrong_grade_given_is_named():
    """
    Name a wrong grade given (MEMS data, paper figures).

    A MEMS IMU aligned with the paper's figures given: one warning names the identified
    noise and its class, and the monitor reports the mismatch.
    """
    site = imu_sim.Site(LAT)
    data = imu_sim.simulate_static_imu(site, np.radians([1.0, -2.0, 137.0]), 120.0, 100.0,
                                       imu_errors.GRADES['mems'], 5)
    t_ns = 10 ** 18 + np.arange(data.t_s.size, dtype=np.int64) * 10_000_000
    config = AlignmentConfig(latitude_rad=LAT, noise_auto=False, zero_rate='off').with_sensor(
        imu_errors.GRADES['paper'])
    last = StaticAligner(config).add_samples(t_ns, data.f_b, data.omega_ib_b)[-1]
    given = [w for w in last.noise['noise_warnings'] if w.startswith('the given noise')]
    assert len(given) == 1 and 'mems class' in given[0]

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
noise: auto on data it was not configured for (issue 8): identification, honesty, cost.

Every test pins what it depends on: ``noise_auto`` on or off, the grade of the simulated IMU,
the seed, the zero-rate aid (off) and the coarse window (10 s) and filter period (1 s).
"""

import dataclasses
import functools
import math

import numpy as np
import pytest

from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import frames, imu_errors, units
from insalign_ros.core.noise.online import NoiseIdentifier
from insalign_ros.core.sim import imu_sim
from insalign_ros.core.studies import mismatch_study
from insalign_ros.core.studies.montecarlo import ratio_band

LAT = math.radians(35.7)
SITE = imu_sim.Site(LAT)
RANDOM_VIBRATION = imu_sim.Disturbances(vibration_accel_random_sd_mps2=0.2,
                                        vibration_gyro_random_sd_radps=math.radians(0.005))
# The issue's three bad cases: (grade, true roll/pitch/heading [deg], seed, disturbances).
ISSUE_CASES = {
    'mems': ('mems', (1.0, -2.0, 137.0), 5, None),
    'tactical': ('tactical', (1.0, -2.0, 137.0), 5, None),
    'paper + random vibration': ('paper', (0.0, 0.0, 30.0), 2, RANDOM_VIBRATION),
}


def _auto_config():
    """Return noise auto with every other setting these tests depend on pinned."""
    return AlignmentConfig(latitude_rad=LAT, noise_auto=True, zero_rate='off',
                           stationarity_detector=True)


@functools.lru_cache(maxsize=8)
def _align(grade, rph_deg, seed, disturbances, config, duration_s=600.0, rate_hz=100.0):
    """
    Align one simulated run; return (aligner, last solution, |error| / sigma).

    Cached (read only): the vibration bag and the paper IMU of seed 1 are each aligned by two
    tests with the same arguments.
    """
    data = imu_sim.simulate_static_imu(SITE, np.radians(rph_deg), duration_s, rate_hz,
                                       imu_errors.GRADES[grade], seed, disturbances)
    t_ns = 10 ** 18 + np.round(np.arange(data.t_s.size) * 1e9 / rate_hz).astype(np.int64)
    aligner = StaticAligner(config)
    last = aligner.add_samples(t_ns, data.f_b, data.omega_ib_b)[-1]
    error = frames.wrap_to_pi(last.rph[0] - np.radians(rph_deg))
    return aligner, last, np.abs(error) / last.rph_sd[0]


@pytest.mark.parametrize('case', sorted(ISSUE_CASES))
def test_issue_table_reproduced_with_table1_then_honest_with_auto(case):
    """
    Reproduce the issue's table with Table 1, then be honest with noise auto.

    With Table 1 as given (the old default), each bad case is 5+ sigma off somewhere;
    with noise auto every angle is within 3 sigma or the heading is reported unknown, and
    there is no restart.
    """
    grade, rph, seed, disturbances = ISSUE_CASES[case]
    given = AlignmentConfig(latitude_rad=LAT, noise_auto=False, adapt_noise=False,
                            zero_rate='off', stationarity_detector=True)
    _, _, ratio_given = _align(grade, rph, seed, disturbances, given)
    assert np.max(ratio_given) > 5.0
    auto = _auto_config()
    aligner, last, ratio = _align(grade, rph, seed, disturbances, auto)
    assert aligner.resets == 0
    assert np.all(ratio[:2] < 3.0)
    assert (not last.heading_known) or ratio[2] < 3.0
    assert last.noise['noise_mode'] == 'auto'
    assert last.noise['assumptions']['source'].startswith('auto: ')


def test_vibration_bag_does_not_restart_and_says_what_it_identified():
    """
    Stop the restarts on the issue's vibration bag and say what was identified.

    The issue's vibration bag (15 restarts with Table 1): no restart, the paper class, the
    identified ARW is the sensor's and the vibration's together (0.01 and 0.03 deg/sqrt(h)).
    """
    aligner, last, _ = _align('paper', (0.0, 0.0, 30.0), 2, RANDOM_VIBRATION,
                              _auto_config())
    identified = last.noise['noise_identified']
    assert aligner.resets == 0
    assert identified['noise_class'] == 'paper'
    expected_arw = math.hypot(0.01, math.radians(0.005) * math.sqrt(0.01)
                              / units.DEG_PER_SQRT_HOUR)
    assert identified['gyro_arw_dpsh'] == pytest.approx(expected_arw, rel=0.05)
    assert any('beyond any IMU grade' in w for w in last.noise['noise_warnings'])


def test_paper_imu_auto_costs_no_accuracy():
    """Heading sigma at 600 s with noise auto within 5 % of the known-grade 0.132 deg."""
    known = AlignmentConfig(latitude_rad=LAT, noise_auto=False, adapt_noise=False,
                            zero_rate='off', stationarity_detector=True)
    _, last_known, _ = _align('paper', (0.0, 0.0, 0.0), 1, None, known)
    _, last_auto, _ = _align('paper', (0.0, 0.0, 0.0), 1, None,
                             _auto_config())
    sd_known = math.degrees(last_known.rph_sd[0, 2])
    sd_auto = math.degrees(last_auto.rph_sd[0, 2])
    assert sd_known == pytest.approx(0.132, abs=0.002)
    assert sd_auto == pytest.approx(sd_known, rel=0.05)
    assert last_auto.noise['noise_identified']['noise_class'] == 'paper'


@pytest.mark.parametrize('grade', sorted(imu_errors.GRADES))
def test_identification_within_5_percent(grade):
    """Per-sample white noise of every grade from 60 s at 100 Hz (6000 samples per axis)."""
    spec = imu_errors.GRADES[grade]
    data = imu_sim.simulate_static_imu(SITE, np.radians([3.0, -4.0, 200.0]), 60.0, 100.0,
                                       spec, 7, runs=1)
    identifier = NoiseIdentifier()
    identifier.add_samples(data.f_b, data.omega_ib_b, 0.01)
    estimate = identifier.estimate()
    assert estimate.gyro_arw_b == pytest.approx(np.full(3, spec.gyro_arw), rel=0.05)
    assert estimate.accel_vrw_b == pytest.approx(np.full(3, spec.accel_vrw), rel=0.05)


def _identify(disturbances, duration_s=120.0):
    data = imu_sim.simulate_static_imu(SITE, np.radians([1.0, 2.0, 50.0]), duration_s, 100.0,
                                       imu_errors.GRADES['paper'], 3, disturbances, runs=1)
    identifier = NoiseIdentifier()
    identifier.add_samples(data.f_b, data.omega_ib_b, 0.01)
    k = data.f_b.shape[1] // 100
    dv = data.f_b[:, :k * 100].reshape(1, k, 100, 3).sum(axis=2) * 0.01
    rotvec = data.omega_ib_b[:, :k * 100].reshape(1, k, 100, 3).sum(axis=2) * 0.01
    identifier.add_periods(dv, rotvec, np.ones(k))
    return identifier.estimate()


def test_sinusoidal_vibration_is_left_out_of_the_sensor_floor():
    """
    Leave a sinusoidal vibration out of the white noise.

    A 25 Hz engine vibration is large per sample; the spectral floor leaves its line out, so
    the per-sample estimate is the sensor's own noise (before the floor, second differences
    read it and the filter-period estimate, at its 84 % bound, stood in: 5-20 % high).
    """
    estimate = _identify(imu_sim.Disturbances(vibration_accel_amplitude_mps2=0.5,
                                              vibration_angular_amplitude_rad=math.radians(0.01)))
    paper = imu_errors.GRADES['paper']
    assert estimate.accel_scale == 'sample' and estimate.gyro_scale == 'sample'
    assert estimate.gyro_arw == pytest.approx(paper.gyro_arw, rel=0.05)
    assert estimate.accel_vrw == pytest.approx(paper.accel_vrw, rel=0.05)


def test_sway_is_motion_not_noise():
    """Sway (0.5 deg at 0.1 Hz) leaves the per-sample estimate at the sensor's noise."""
    estimate = _identify(imu_sim.Disturbances(
        sway_amplitude_rad=tuple(np.radians([0.5, 0.5, 0.2]))))
    paper = imu_errors.GRADES['paper']
    assert estimate.gyro_scale == 'sample'
    assert estimate.gyro_arw == pytest.approx(paper.gyro_arw, rel=0.05)
    assert estimate.accel_vrw == pytest.approx(paper.accel_vrw, rel=0.05)


def _check_study(result, level=0.95):
    low, high = ratio_band(result.runs, level)
    tested = 3 if result.heading_known else 2
    assert result.resets == 0, result
    assert np.all(result.rms_ratio[:tested] >= low), result
    assert np.all(result.rms_ratio[:tested] <= high), result
    assert np.all(result.max_ratio[:tested] <= 4.0), result


# The default suite: 16 runs of 150 s per case (the slow suite: 50 of 600 s at the issue's 95 %).
# Sway is in the slow suite as a known failure (see there). The small version checks 18 ratios
# at once, so at 95 % one fails by chance on about every other seed: it uses the 99 % band
# (seed 11 at 95 % fails the sinusoidal case's heading, 1.39 > 1.34, and so do the simulator's
# own figures given, 1.42). At 150 s (issue 16; 300 s before) seed 11 gives RMS ratios
# 0.76-1.09 (band 0.57-1.46) and at most 2.8 sigma in every default case.
# The random-vibration case is slow (issue 16: 80 s, the longest of them); the default suite
# keeps its identification (test_issue_table_reproduced_with_table1_then_honest_with_auto).
# The 25 Hz case at 300 s was heading 1.59 (strict xfail) until the coarse window's means were
# tapered: its 1001 samples hold 250.25 cycles, and the plain mean leaked 5e-6 rad/s of the
# line's rate, coarse heading RMS(error/sigma) 4.5 (coarse.tapered_weights; now 1.09).
_SLOW_SMALL_CASES = {'paper + random vibration'}
"""The small cases in the slow suite, at their 300 s."""


def _small_case(case):
    if case in _SLOW_SMALL_CASES:
        return pytest.param(case, 300.0, marks=pytest.mark.slow)
    return pytest.param(case, 150.0)


@pytest.mark.parametrize('case, duration_s', [_small_case(c) for c in mismatch_study.CASES
                                              if 'sway' not in c])
def test_mismatch_monte_carlo_small(case, duration_s):
    _check_study(mismatch_study.run_case(case, runs=16, duration_s=duration_s, seed=11), 0.99)


@pytest.mark.slow
@pytest.mark.parametrize('case', list(mismatch_study.CASES))
def test_mismatch_monte_carlo(case):
    """
    Run the mismatch Monte Carlo (50 runs of 600 s per case).

    >= 50 seeded runs per case, random attitude and heading, no grade given: RMS(error /
    sigma) inside the chi-square 95 % band (heading unknown counts as honest), nothing beyond
    4 sigma, no restart. Sway passes since the swaying coarse window is extended to a 3 deg
    heading sigma (``sway_heading_sd_rad``): from 10 deg its pitch ratio was 1.2-1.3.
    """
    _check_study(mismatch_study.run_case(case, runs=50, duration_s=600.0, seed=1))


def test_chunking_does_not_change_the_result():
    """
    Give the same result however the input is chunked.

    A bag in one call and the live node's feed (here 7-sample chunks) give the same
    solutions with noise auto: the identification never sees samples ahead of its step.
    """
    data = imu_sim.simulate_static_imu(SITE, np.radians([1.0, 2.0, 70.0]), 60.0, 100.0,
                                       imu_errors.GRADES['tactical'], 4, RANDOM_VIBRATION)
    t_ns = 10 ** 18 + np.arange(data.t_s.size, dtype=np.int64) * 10_000_000
    config = _auto_config()
    bulk = StaticAligner(config).add_samples(t_ns, data.f_b, data.omega_ib_b)
    aligner, chunked = StaticAligner(config), []
    for i in range(0, t_ns.size, 7):
        chunked += aligner.add_samples(t_ns[i:i + 7], data.f_b[i:i + 7], data.omega_ib_b[i:i + 7])
    assert len(bulk) == len(chunked) > 40
    np.testing.assert_allclose(chunked[-1].P, bulk[-1].P, rtol=1e-9, atol=1e-30)
    np.testing.assert_allclose(chunked[-1].C_nb, bulk[-1].C_nb, rtol=0, atol=1e-12)
    a, b = chunked[-1].noise, bulk[-1].noise
    for key in ('noise_identified', 'consistency'):
        for name, value in b[key].items():
            if isinstance(value, float):
                assert a[key][name] == pytest.approx(value, rel=1e-9), name
            else:
                assert a[key][name] == value, name
    assert a['assumptions'] == b['assumptions'] and a['noise_warnings'] == b['noise_warnings']


# 12 runs (issue 16): data, K 2.64, heading RMS(error/sigma) 0.60; 25 runs (slow): 2.60, 0.72.
@pytest.mark.parametrize('runs', [12, pytest.param(25, marks=pytest.mark.slow)])
def test_bias_instability_seen_in_the_data_enters_q_and_widens_the_priors(runs):
    """
    Put a bias instability seen in the data into Q and widen the priors.

    A paper-class gyro with a 0.5 deg/h Gauss-Markov instability (300 s), which the class
    table does not have: the Allan variance at 64 s shows it (truth K = 2.45 deg/h/sqrt(h)),
    it enters Q, and the heading is no longer overconfident (7x with the class's prior
    alone, measured while building this).
    """
    spec = dataclasses.replace(imu_errors.GRADES['paper'],
                               gyro_bias_instability=0.5 * units.DEG_PER_HOUR,
                               bias_correlation_time_s=300.0)
    # 50 runs before issue 16 (87 s); at 25 and 12 the figures below still hold (measured)
    data = imu_sim.simulate_static_imu(SITE, np.radians([0.0, 0.0, 40.0]), 600.0, 100.0,
                                       spec, 1, runs=runs)
    t_ns = 10 ** 18 + np.arange(data.t_s.size, dtype=np.int64) * 10_000_000
    aligner = StaticAligner(_auto_config(), runs=runs)
    last = aligner.add_samples(t_ns, data.f_b, data.omega_ib_b)[-1]
    identified = last.noise['noise_identified']
    assert identified['bias_rw_source'] == 'data'
    assert identified['gyro_bias_rw_dph_sqrth'] == pytest.approx(2.45, rel=0.35)
    error = frames.wrap_to_pi(last.rph[:, 2] - math.radians(40.0))
    assert np.sqrt(np.mean((error / last.rph_sd[:, 2]) ** 2)) < 1.0


def test_no_bias_instability_is_read_from_a_clean_paper_imu():
    for seed in range(4):
        _, last, _ = _align('paper', (0.0, 0.0, 0.0), seed, None,
                            _auto_config())
        assert last.noise['noise_identified']['bias_rw_source'] == 'class', seed


def test_noise_free_data_fed_one_sample_per_call():
    """
    Align noise-free data fed one sample per call, as the live node feeds them.

    The identified densities are 0 and the first estimates rest on a handful of filter-period
    differences: no failure (a division by zero dof once dropped the node's messages).
    """
    from helpers import perfect_imu
    t_ns, f_b, omega = perfect_imu(np.radians([1.0, 2.0, 90.0]), LAT, 80.0, 50.0)
    aligner, solutions = StaticAligner(_auto_config()), []
    for k in range(t_ns.size):
        solutions += aligner.add_samples(t_ns[k:k + 1], f_b[k], omega[k])
    assert len(solutions) >= 65 and solutions[-1].noise['noise_mode'] == 'auto'
    assert solutions[-1].noise['noise_identified']['noise_class'] == 'navigation'

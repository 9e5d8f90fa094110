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
The fine-alignment EKF: the paper's covariance analysis, the physical floors, heading models.

The numbers pinned here are the issue's table (section 3): level, L = 35.7 deg, Table 1 and
eq. 33-36 with Table 1's gyro figure, 1 s filter period, noise-free increments.
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from helpers import (DEG, DEG_PER_HOUR, initial_rot_with_errors, MICRO_G, paper_config,
                     PAPER_LATITUDE_RAD, perfect_filter_run, perfect_imu, perfect_measurements,
                     rms_ratio_band, rph_errors, run_aligner, solutions_at, stamps_ns)
from insalign_ros.core.ekf import fine_filter
from insalign_ros.core.ekf.fine_filter import FineAlignmentFilter
from insalign_ros.core.nav import earth, error_model, frames, imu_errors
from insalign_ros.core.sim import imu_sim

L = PAPER_LATITUDE_RAD
TIMES_S = [10, 60, 120, 300, 600]
# The table: sigma at TIMES_S.
ROLL_SD_CASE1_DEG = [0.00894, 0.00597, 0.00595, 0.00595, 0.00595]
HEADING_SD_CASE1_DEG = [0.99993, 0.80490, 0.41361, 0.19510, 0.13186]
HEADING_SD_CASE2_DEG = [0.03161, 0.01293, 0.00919, 0.00602, 0.00474]
DOWN_ACCEL_BIAS_SD_UG = [77.1, 15.9, 10.1, 6.1, 4.2]


def _perfect_filter_run(config, steps, heading=None):
    """Drive FineAlignmentFilter with perfect increments (level, north); P after each step."""
    return perfect_filter_run(config, steps, heading)


@pytest.fixture(scope='module')
def covariance_runs():
    """Case 1 and case 2 (white, 0.1 deg) through the aligner on a perfect 10 Hz record."""
    t_ns, f_b, w_b = perfect_imu((0.0, 0.0, 0.0), L, 600.0 + 0.1, 10.0)
    case1 = run_aligner(paper_config(), t_ns, f_b, w_b)[1]
    case2 = run_aligner(paper_config(), t_ns, f_b, w_b,
                        heading=(0.0, 0.1 * DEG, 'white'))[1]
    return solutions_at(case1, TIMES_S), solutions_at(case2, TIMES_S)


def test_covariance_table_roll_and_heading_case1(covariance_runs):
    case1, _ = covariance_runs
    roll = [math.degrees(s.rph_sd[0, 0]) for s in case1]
    pitch = [math.degrees(s.rph_sd[0, 1]) for s in case1]
    heading = [math.degrees(s.rph_sd[0, 2]) for s in case1]
    np.testing.assert_allclose(roll, ROLL_SD_CASE1_DEG, rtol=0.03)
    np.testing.assert_allclose(heading, HEADING_SD_CASE1_DEG, rtol=0.03)
    np.testing.assert_allclose(pitch, ROLL_SD_CASE1_DEG, rtol=0.03)


def test_covariance_table_heading_case2_white(covariance_runs):
    _, case2 = covariance_runs
    heading = [math.degrees(s.rph_sd[0, 2]) for s in case2]
    np.testing.assert_allclose(heading, HEADING_SD_CASE2_DEG, rtol=0.03)
    # Roll and pitch barely change with the heading (the paper's Figs. 4-5).
    roll = [math.degrees(s.rph_sd[0, 0]) for s in case2]
    np.testing.assert_allclose(roll, ROLL_SD_CASE1_DEG, rtol=0.03)


def test_covariance_table_down_accel_bias(covariance_runs):
    for solutions in covariance_runs:
        down = [s.accel_bias_sd_b[0, 2] / MICRO_G for s in solutions]
        np.testing.assert_allclose(down, DOWN_ACCEL_BIAS_SD_UG, rtol=0.03)


def test_covariance_table_from_the_filter_itself():
    # The same figures straight from P of FineAlignmentFilter.step with the increments
    # rotvec = C_bn omega_ie_n T and dv = C_bn (-g_n) T.
    _, P1 = _perfect_filter_run(paper_config(), 600)
    _, P2 = _perfect_filter_run(paper_config(), 600, heading=(0.0, 0.1 * DEG, 'white'))
    k = np.array(TIMES_S) - 1
    sd1, sd2 = np.sqrt(np.diagonal(P1[k], axis1=1, axis2=2)), np.sqrt(
        np.diagonal(P2[k], axis1=1, axis2=2))
    np.testing.assert_allclose(np.degrees(sd1[:, 3]), ROLL_SD_CASE1_DEG, rtol=0.03)
    np.testing.assert_allclose(np.degrees(sd1[:, 5]), HEADING_SD_CASE1_DEG, rtol=0.03)
    np.testing.assert_allclose(np.degrees(sd2[:, 5]), HEADING_SD_CASE2_DEG, rtol=0.03)
    np.testing.assert_allclose(sd1[:, 8] / MICRO_G, DOWN_ACCEL_BIAS_SD_UG, rtol=0.03)
    # Case 2 makes D_E observable, but with Table 1's 0.01 deg/h prior the east drift is
    # resolved only through the tilt drift D_E t, which the 0.01 deg/sqrt(h) ARW buries for
    # 600 s: measured sigma 4.54e-8 rad/s (case 2) vs 4.84e-8 (case 1, 99.8 % of the prior).
    assert sd2[-1, 10] < 0.96 * sd1[-1, 10]
    assert sd1[-1, 10] > 0.99 * 0.01 * DEG_PER_HOUR
    # Unobservable B_N, B_E keep their prior in both cases (eq. 35: 1 mg... here 0.001 m/s^2).
    for sd in (sd1, sd2):
        np.testing.assert_allclose(sd[-1, 6:8], 0.001, rtol=0.01)


def test_case2_resolves_east_drift_with_a_wide_prior():
    # Eq. 35's literal gyro prior, (0.01 pi/3600 rad/s)^2 = 1.8 deg/h. In case 1 only
    # D_E - w_N phi_D is unobservable, so D_E is bounded by the 1 deg heading prior:
    # sigma -> w_N * 1 deg = 1.03e-6 rad/s (measured 1.04e-6). Case 2 measures phi_D and
    # resolves D_E itself (measured 1.29e-7 rad/s, 12 % of case 1).
    cfg = paper_config(gyro_bias_sd=0.01 * math.pi / 3600)
    _, P1 = _perfect_filter_run(cfg, 600)
    _, P2 = _perfect_filter_run(cfg, 600, heading=(0.0, 0.1 * DEG, 'white'))
    sd1, sd2 = math.sqrt(P1[-1, 10, 10]), math.sqrt(P2[-1, 10, 10])
    assert sd1 == pytest.approx(earth.omega_ie_n(L)[0] * DEG, rel=0.03)
    assert sd2 < 0.5 * sd1
    # The north drift is observable in both cases and converges first (Fig. 8).
    for P in (P1, P2):
        assert math.sqrt(P[-1, 9, 9]) < 0.02 * 0.01 * math.pi / 3600
        assert P[-1, 9, 9] < P[-1, 11, 11]


def test_filter_period_is_configurable():
    # Half the period: twice the ZUPTs; the roll sigma settles lower, the bias sigma faster.
    _, P1 = _perfect_filter_run(paper_config(), 120)
    _, P_half = _perfect_filter_run(paper_config(filter_period_s=0.5), 240)
    assert P_half[-1, 3, 3] < P1[-1, 3, 3]
    assert P_half[-1, 8, 8] < P1[-1, 8, 8]


# Physical floors (no noise, fixed biases): FRD = NED at heading 0, level.
FLOOR_ACCEL_BIAS_UG = np.array([[200.0, -150.0, 0.0],   # the brief's example
                                [200.0, 0.0, 0.0],
                                [0.0, -150.0, 0.0],
                                [0.0, 0.0, 0.0]])
FLOOR_GYRO_BIAS_DEG_H = np.array([[0.0, 0.02, 0.0],
                                  [0.0, 0.02, 0.0],
                                  [0.0, 0.0, 0.0],
                                  [0.0, 0.02, 0.0]])


@pytest.fixture(scope='module')
def floor_run():
    ba = FLOOR_ACCEL_BIAS_UG * MICRO_G
    bg = FLOOR_GYRO_BIAS_DEG_H * DEG_PER_HOUR
    t_ns, f_b, w_b = perfect_imu((0.0, 0.0, 0.0), L, 1200.0 + 0.1, 10.0, ba, bg)
    runs = ba.shape[0]
    _, sols = run_aligner(paper_config(), t_ns, f_b, w_b, runs=runs)
    solution = solutions_at(sols, [1200])[0]
    return ba, bg, rph_errors(solution, Rotation.identity(runs)), solution


def test_tilt_floor_is_horizontal_accel_bias_over_g(floor_run):
    """
    Check roll error = -B_E/g and pitch error = +B_N/g.

    psi-angle convention: dV_N' = g phi_E + B_N, dV_E' = -g phi_N + B_E. ZUPTs null the
    velocity, so phi_E = -B_N/g and phi_N = +B_E/g; rot_est = exp(-phi) rot_true gives
    roll error = -phi_N = -B_E/g and pitch error = -phi_E = +B_N/g.
    """
    ba, _, err, _ = floor_run
    g = earth.normal_gravity(L)
    expected_roll = np.degrees(-ba[:, 1] / g)
    expected_pitch = np.degrees(ba[:, 0] / g)
    err_deg = np.degrees(err)
    for r in range(ba.shape[0]):
        for got, want in ((err_deg[r, 0], expected_roll[r]), (err_deg[r, 1], expected_pitch[r])):
            if want == 0.0:
                assert abs(got) < 1e-4  # 1e-4 deg, vs 0.0086 deg for 150 ug
            else:
                assert got == pytest.approx(want, rel=0.05)
    # 200 ug north: 0.01147 deg of pitch; -150 ug east: 0.00860 deg of roll.
    assert err_deg[0, 1] == pytest.approx(0.01147, rel=0.05)
    assert err_deg[0, 0] == pytest.approx(0.00860, rel=0.05)


def test_heading_floor_is_east_gyro_drift_over_horizontal_earth_rate(floor_run):
    """
    Check heading error = -(D_E + w_D B_E/g) / (Omega cos L).

    phi_E' = -w_D phi_N + w_N phi_D - D_E = 0 at rest, so phi_D = (D_E + w_D phi_N)/w_N
    and the heading error is -phi_D: an east drift turns the INS heading west (negative).

    With phi_N = B_E/g the tilt couples in: for the brief's biases (B_E = -150 ug, D_E =
    0.02 deg/h) w_D B_E/g is 6.6 % of D_E, so the 5 % comparison is made with that term, and
    against D_E/(Omega cos L) alone for the run without an east accelerometer bias.
    """
    ba, bg, err, _ = floor_run
    g = earth.normal_gravity(L)
    w_N, _, w_D = earth.omega_ie_n(L)
    full = -(bg[:, 1] + w_D * ba[:, 1] / g) / w_N
    simple = -bg[:, 1] / (earth.OMEGA_IE * math.cos(L))
    err_deg = np.degrees(err[:, 2])
    assert err_deg[0] == pytest.approx(math.degrees(full[0]), rel=0.05)      # -0.1000 deg
    assert err_deg[1] == pytest.approx(math.degrees(simple[1]), rel=0.05)    # -0.0938 deg
    assert err_deg[3] == pytest.approx(math.degrees(simple[3]), rel=0.05)
    assert math.degrees(simple[3]) == pytest.approx(-0.09382, rel=1e-3)
    # East accelerometer bias alone: the small coupling term only.
    assert err_deg[2] == pytest.approx(math.degrees(full[2]), rel=0.05)      # +0.0062 deg


def test_floors_are_beyond_the_filter_sigma(floor_run):
    # 200 ug is twice the 100 ug the filter assumes: the floor is unobservable, and the
    # reported sigma (about B_prior/g) does not shrink to meet it.
    _, _, _, solution = floor_run
    assert math.degrees(solution.rph_sd[0, 0]) == pytest.approx(0.00595, rel=0.03)


def test_case2_heading_error_vanishes_with_a_perfect_reference():
    bg = FLOOR_GYRO_BIAS_DEG_H[:1] * DEG_PER_HOUR
    t_ns, f_b, w_b = perfect_imu((0.0, 0.0, 0.0), L, 600.1, 10.0,
                                 np.zeros((1, 3)), bg)
    _, sols = run_aligner(paper_config(heading_model='white'), t_ns, f_b, w_b, runs=1,
                          heading=(0.0, 0.1 * DEG, 'white'))
    s = solutions_at(sols, [600])[0]
    err = rph_errors(s, Rotation.identity(1))
    assert abs(math.degrees(err[0, 2])) < 1e-3   # vs 0.094 deg in case 1


# -- heading reference models (section 3) ------------------------------------------------
R_HEADING = 15


@pytest.fixture(scope='module')
def heading_model_data():
    rate = 20.0
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), (0.0, 0.0, 0.0), 300.0 + 1 / rate,
                                       rate, imu_errors.GRADES['paper'], 41, runs=R_HEADING)
    rng = np.random.default_rng(42)
    rot_true = Rotation.identity()
    rot0, _ = initial_rot_with_errors(rot_true, np.radians([1.0, 1.0, 1.0]), rng, R_HEADING)
    drawn_offsets = rng.standard_normal(R_HEADING) * 0.1 * DEG
    return stamps_ns(data.t_s.size, rate), data, rot0, drawn_offsets


def _heading_run(heading_model_data, offsets, model):
    t_ns, data, rot0, _ = heading_model_data
    _, sols = run_aligner(paper_config(), t_ns, data.f_b, data.omega_ib_b, runs=R_HEADING,
                          initial_rot_nb=rot0, heading=(offsets, 0.1 * DEG, model))
    s = solutions_at(sols, [300])[0]
    err = rph_errors(s, Rotation.identity(R_HEADING))[:, 2]
    return err, s.rph_sd[:, 2]


def test_constant_model_is_consistent_with_a_fixed_reference_error(heading_model_data):
    # The reference is 0.1 deg off for every run (a runway known to 0.1 deg).
    offsets = np.full(R_HEADING, 0.1 * DEG)
    err, sd = _heading_run(heading_model_data, offsets, 'constant')
    z = err / sd
    lo, hi = rms_ratio_band(R_HEADING)
    # Measured: mean error 0.074 deg, sigma 0.089 deg, RMS(err/sigma) 0.90.
    assert lo < np.sqrt(np.mean(z ** 2)) < hi
    assert np.abs(z).max() < 3.0
    assert 0.05 * DEG < np.mean(sd) < 0.1 * DEG
    assert abs(np.mean(err)) < 0.1 * DEG


def test_constant_model_consistent_over_drawn_reference_errors(heading_model_data):
    offsets = heading_model_data[3]
    err, sd = _heading_run(heading_model_data, offsets, 'constant')
    lo, hi = rms_ratio_band(R_HEADING)
    assert lo < np.sqrt(np.mean((err / sd) ** 2)) < hi  # measured 0.75


def test_white_model_is_overconfident_with_a_fixed_reference_error(heading_model_data):
    offsets = np.full(R_HEADING, 0.1 * DEG)
    err, sd = _heading_run(heading_model_data, offsets, 'white')
    # sigma about 0.006 deg at 300 s (the table), error about the whole 0.1 deg offset.
    assert np.mean(sd) == pytest.approx(0.00602 * DEG, rel=0.03)
    assert np.mean(err) == pytest.approx(0.1 * DEG, rel=0.1)
    assert np.sqrt(np.mean((err / sd) ** 2)) > 10.0  # measured 16.6


# -- filter mechanics -----------------------------------------------------------------------
def test_step_result_and_closed_loop_feedback():
    cfg = paper_config()
    rot = Rotation.from_rotvec([[1e-3, -2e-3, 5e-3]])
    filt = FineAlignmentFilter(cfg, rot)
    f, w = perfect_measurements(Rotation.identity(1), L)
    result = filt.step(w, f, 1.0)
    assert result.nis.shape == (1,) and result.nis_dof == 3 and result.accepted.all()
    assert result.velocity_n.shape == (1, 3)
    # Velocity and attitude states are fed back and zeroed; the biases stay in the state.
    np.testing.assert_array_equal(filt.x[:, :6], 0.0)
    assert np.abs(filt.x[:, 6:9]).max() > 0.0
    np.testing.assert_allclose(filt.accel_bias_b, filt.x[:, 6:9])
    assert filt.P.shape == (1, fine_filter.N_STATES, fine_filter.N_STATES)
    np.testing.assert_array_equal(filt.P, np.swapaxes(filt.P, -1, -2))
    # One ZUPT after 1 s of a 0.3 deg tilt: the velocity error is seen and corrected.
    assert np.abs(filt.v_n).max() < np.abs(result.velocity_n).max()


def test_bias_feedback_option():
    cfg = paper_config(bias_feedback=True)
    filt = FineAlignmentFilter(cfg, Rotation.identity(1))
    f, w = perfect_measurements(Rotation.identity(1), L)
    ba = np.array([[0.0, 0.0, 300 * MICRO_G]])
    for _ in range(120):
        filt.step(w, (f + ba), 1.0)
    np.testing.assert_array_equal(filt.x[:, 6:12], 0.0)
    assert filt.accel_bias_b[0, 2] == pytest.approx(ba[0, 2], rel=0.05)


def test_initial_covariance_is_eq_35_with_table_1_gyro():
    filt = FineAlignmentFilter(paper_config(), Rotation.identity(2))
    sd = np.sqrt(np.diagonal(filt.P[0]))
    np.testing.assert_allclose(sd[:3], 1.0)
    np.testing.assert_allclose(sd[3:6], DEG)
    np.testing.assert_allclose(sd[6:9], 0.001)
    np.testing.assert_allclose(sd[9:12], 0.01 * DEG_PER_HOUR)  # Table 1, not eq. 35's 1.8
    assert sd[fine_filter.HEADING_REF] == 0.0
    assert filt.runs == 2


def test_unknown_heading_freezes_phi_d():
    filt = FineAlignmentFilter(paper_config(), Rotation.identity(1), heading_known=False)
    f, w = perfect_measurements(Rotation.identity(1), L)
    for _ in range(5):
        filt.step(w, f, 1.0)
    assert filt.P[0, error_model.PHI_D, error_model.PHI_D] == 0.0
    assert filt.x[0, error_model.PHI_D] == 0.0
    # The misprojected Earth rate is carried as extra gyro drift uncertainty.
    assert filt.P[0, 9, 9] > (earth.OMEGA_IE * math.cos(L)) ** 2 * 0.5


def test_set_heading_reset_and_constant_correlation():
    filt = FineAlignmentFilter(paper_config(), Rotation.identity(2))
    # Run 0 within 5 deg and 3 sigma: kept; run 1 ten degrees off: INS heading reset.
    reset = filt.set_heading(np.radians([0.5, 10.0]), 0.1 * DEG, 'constant')
    np.testing.assert_array_equal(reset, [False, True])
    assert filt.heading_rad[1] == pytest.approx(math.radians(10.0), abs=1e-12)
    assert filt.heading_rad[0] == pytest.approx(0.0, abs=1e-15)
    i, b = error_model.PHI_D, fine_filter.HEADING_REF
    assert filt.P[1, i, i] == pytest.approx((0.1 * DEG) ** 2)
    assert filt.P[1, b, b] == pytest.approx((0.1 * DEG) ** 2)
    # Fully correlated after the reset: H_psi phi + b has no variance (H_D = -1 level).
    var = filt.P[1, i, i] + filt.P[1, b, b] - 2 * filt.P[1, i, b]
    assert var == pytest.approx(0.0, abs=1e-20)
    with pytest.raises(ValueError, match='`model`'):
        filt.set_heading(0.0, 0.1 * DEG, 'pink')


def test_propagate_covariance_over_a_gap_grows_p():
    filt = FineAlignmentFilter(paper_config(), Rotation.identity(1))
    f, w = perfect_measurements(Rotation.identity(1), L)
    for _ in range(30):
        filt.step(w, f, 1.0)
    before = filt.P.copy()
    filt.propagate_covariance(20.0)
    # Velocity and tilt sigmas grow (phi_D may shrink a little through its correlations).
    assert np.all(np.diagonal(filt.P[0])[:5] > np.diagonal(before[0])[:5])
    # Without ZUPTs for 20 s, the velocity sigma grows at least by the VRW over 20 s.
    vrw = 0.06 / 60.0
    assert math.sqrt(filt.P[0, 0, 0]) > vrw * math.sqrt(20.0)
    assert math.sqrt(filt.P[0, 0, 0]) > 2.5 * math.sqrt(before[0, 0, 0])  # measured 2.9x


def test_tilted_attitude_heading_measurement_uses_the_tilted_jacobian():
    rot = frames.rot_nb_from_rph(*np.radians([8.0, -6.0, 250.0]))
    filt = FineAlignmentFilter(paper_config(), rot)
    filt.set_heading(math.radians(250.0), 0.1 * DEG, 'white')
    H, R, innovation = filt._measurements(filt.C_nb, np.zeros((1, 3)))
    np.testing.assert_allclose(H[0, 3, 3:6], error_model.heading_jacobian(filt.C_nb)[0])
    assert np.abs(H[0, 3, 3:5]).max() > 0.05  # tan(6 deg) scale
    assert innovation[0, 3] == pytest.approx(0.0, abs=1e-12)
    assert R[3, 3] == pytest.approx((0.1 * DEG) ** 2)

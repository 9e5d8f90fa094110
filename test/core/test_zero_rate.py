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
The zero-angular-rate aid (issue 9).

Covariance table, exactness of the delayed-state update, identification of the body's
angular disturbance, gaps, ``at_rest``, and the figures per second of data with the default
settings. Every test pins the settings its numbers depend on (``zero_rate``,
``coarse_prior``, grade).
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from helpers import (DEG, paper_config, PAPER_LATITUDE_RAD, perfect_filter_run,
                     perfect_measurements, stamps_ns)
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.ekf import zero_rate
from insalign_ros.core.ekf.fine_filter import FineAlignmentFilter
from insalign_ros.core.nav import error_model, frames, imu_errors, kalman
from insalign_ros.core.sim import imu_sim

L = PAPER_LATITUDE_RAD
TIMES_S = [10, 30, 60, 120, 300, 600]
# The table (paper's linear model, P0 of eq. 35, filter from t = 0 at 1 Hz).
ZUPT_ONLY_DEG = [0.9999, 0.9863, 0.8049, 0.4136, 0.1951, 0.1319]
ZUPT_ZERO_RATE_DEG = [0.6654, 0.4586, 0.3440, 0.2527, 0.1668, 0.1232]
ARW_LINE_DEG = [0.8900, 0.5138, 0.3633, 0.2569, 0.1625, 0.1149]
PAPER = imu_errors.GRADES['paper']


def heading_sd_history(config, steps, heading=None, rot=None):
    """Heading sigma [deg] after each step of noise-free increments (level, north)."""
    return perfect_filter_run(config, steps, heading, rot,
                              lambda filt: math.degrees(math.sqrt(filt.heading_variance()[0])))


@pytest.fixture(scope='module')
def tables():
    k = np.array(TIMES_S) - 1
    _, off = heading_sd_history(paper_config(zero_rate='off'), 600)
    _, on = heading_sd_history(paper_config(zero_rate='on', zero_rate_sigma_rad=1e-7), 600)
    return off[k], on[k]


def test_zupt_only_row_pins_the_setup(tables):
    np.testing.assert_allclose(tables[0], ZUPT_ONLY_DEG, rtol=0.03)


def test_covariance_table_with_the_aid_of_a_still_body(tables):
    np.testing.assert_allclose(tables[1], ZUPT_ZERO_RATE_DEG, rtol=0.03)
    # Measured 0.6656 0.4588 0.3442 0.2529 0.1669 0.1233: within 0.05 %.
    np.testing.assert_allclose(tables[1], ZUPT_ZERO_RATE_DEG, rtol=1e-3)


def test_arw_line_is_the_asymptote():
    arw = PAPER.gyro_arw
    line = np.degrees(arw / (7.292115e-5 * math.cos(L) * np.sqrt(TIMES_S)))
    np.testing.assert_allclose(line, ARW_LINE_DEG, rtol=1e-3)


@pytest.mark.parametrize('sigma_rad, expected_deg', [(1e-6, 0.361), (1e-5, 0.698)])
def test_sway_noise_figures_at_60_s(sigma_rad, expected_deg):
    _, sd = heading_sd_history(paper_config(zero_rate='on', zero_rate_sigma_rad=sigma_rad), 60)
    assert sd[-1] == pytest.approx(expected_deg, rel=2e-3)


def test_roll_pitch_and_case2_unchanged_or_better():
    off, _ = heading_sd_history(paper_config(zero_rate='off'), 120)
    on, _ = heading_sd_history(paper_config(zero_rate='on'), 120)
    tilt = error_model.PHI
    assert np.all(np.diagonal(on.P[0, tilt, tilt])[:2] <= np.diagonal(off.P[0, tilt, tilt])[:2]
                  * (1 + 1e-9))
    heading = (0.0, 0.1 * DEG, 'white')
    _, case2_off = heading_sd_history(paper_config(zero_rate='off'), 120, heading)
    _, case2_on = heading_sd_history(paper_config(zero_rate='on'), 120, heading)
    assert np.all(case2_on <= case2_off * (1 + 1e-9))


def test_delayed_state_update_is_the_exact_posterior():
    """
    The cloned filter equals the batch posterior of the whole trajectory (linear model).

    States x_0..x_N (12 paper states), x_(k+1) = Phi x_k + w_k; at every k >= 1 a ZUPT
    y_k = dv_k + r_k and z_k = phi_k - phi_(k-1) + v_k. The joint Gaussian is conditioned in
    one go, so the correlation of z with the process noise is handled by construction.
    """
    cfg = paper_config(zero_rate='on', zero_rate_sigma_rad=3e-6)
    steps = 25
    filt, _ = heading_sd_history(cfg, steps)
    n = error_model.N_STATES
    C = np.eye(3)[None]
    F = error_model.system_matrix(C, -filt._g_n, L)[0]
    Phi, Qd = kalman.van_loan(F, filt.process_noise.Qc[:n, :n], 1.0)
    P0 = filt.P[0, :n, :n] * 0.0
    p0 = np.concatenate([np.ones(3), np.full(3, DEG), np.full(3, cfg.accel_bias_sd),
                         np.full(3, cfg.gyro_bias_sd)]) ** 2
    P0 = np.diag(p0)
    N = steps + 1
    # Trajectory covariance: cov(x_i, x_j) = Phi^(i-j) cov(x_j) for i >= j.
    marg = [P0]
    for _ in range(steps):
        marg.append(Phi @ marg[-1] @ Phi.T + Qd)
    S = np.zeros((N * n, N * n))
    for j in range(N):
        block = marg[j]
        for i in range(j, N):
            S[i * n:(i + 1) * n, j * n:(j + 1) * n] = block
            S[j * n:(j + 1) * n, i * n:(i + 1) * n] = block.T
            block = Phi @ block
    rows = []
    for k in range(1, N):
        zupt = np.zeros((3, N * n))
        zupt[:, k * n:k * n + 3] = np.eye(3)
        dphi = np.zeros((3, N * n))
        dphi[:, k * n + 3:k * n + 6] = np.eye(3)
        dphi[:, (k - 1) * n + 3:(k - 1) * n + 6] = -np.eye(3)
        rows += [zupt, dphi]
    A = np.concatenate(rows)
    R = np.diag(np.tile(np.r_[np.full(3, cfg.zupt_sigma_mps ** 2), np.full(3, 9e-12)], steps))
    post = S - S @ A.T @ np.linalg.solve(A @ S @ A.T + R, A @ S)
    last = post[-n:, -n:]
    np.testing.assert_allclose(filt.P[0, :n, :n].diagonal(), last.diagonal(), rtol=1e-6)


def test_naive_rate_pseudo_measurement_is_overconfident():
    """
    Count the gyro noise twice, and be overconfident.

    The rate ``z / T`` as a measurement of the state at the interval's end, independent of
    the process noise, with R = ARW^2 / T + v^2: its sigma is below the exact posterior of the
    delayed-state update (previous test), so it is overconfident (measured: heading variance
    6 % below at 60 s).
    """
    cfg = paper_config(zero_rate='on', zero_rate_sigma_rad=1e-7)
    exact, _ = heading_sd_history(cfg, 60)
    naive = FineAlignmentFilter(paper_config(zero_rate='off'), Rotation.identity(1))
    f, w = perfect_measurements(Rotation.identity(1), L)
    H = np.zeros((3, naive.P.shape[-1]))
    # d phi / dt = -omega_ie x phi - C_nb D: the rate measured at the end of the interval.
    H[:, error_model.PHI] = -error_model.skew(naive._omega_ie_n)
    H[:, error_model.BG] = -np.eye(3)
    R = np.eye(3) * (cfg.gyro_arw ** 2 + 1e-14)
    for _ in range(60):
        naive.step(w, f, 1.0)
        naive.x, naive.P, _ = kalman.update(naive.x, naive.P, np.zeros((1, 3)), H, R)
    assert naive.heading_variance()[0] < 0.97 * exact.heading_variance()[0]


def test_attitude_increment_is_the_change_of_the_attitude_error():
    rng = np.random.default_rng(3)
    C_true = frames.rot_nb_from_rph(0.1, -0.2, 2.0).as_matrix()[None]
    phi_k = rng.standard_normal((1, 3)) * 1e-3
    phi_k1 = phi_k + rng.standard_normal((1, 3)) * 1e-6
    C_k = Rotation.from_rotvec(-phi_k).as_matrix() @ C_true
    C_k1 = Rotation.from_rotvec(-phi_k1).as_matrix() @ C_true
    z = zero_rate.attitude_increment_n(C_k, C_k1)
    # First order in phi: the residual is |phi| |d phi| ~ 1e-9.
    np.testing.assert_allclose(z, phi_k1 - phi_k, atol=2e-9)


def test_at_rest_false_skips_zupt_and_zero_rate_but_not_the_heading():
    cfg = paper_config(zero_rate='on')
    rot = Rotation.identity(2)
    filt = FineAlignmentFilter(cfg, rot)
    filt.set_heading(0.0, 0.1 * DEG, 'white')
    f, w = perfect_measurements(rot, L)
    P_prior = None
    for k in range(5):
        P_prior = filt.P.copy()
        result = filt.step(w, f, 1.0, at_rest=np.array([True, k < 2]))
    assert result.zero_rate_active.tolist() == [True, False]
    # Run 1 not at rest: its velocity variance grows (no ZUPT), its heading still shrinks.
    assert filt.P[1, 0, 0] > P_prior[1, 0, 0]
    assert filt.P[0, 0, 0] < 1e-3
    free = FineAlignmentFilter(paper_config(zero_rate='off'), Rotation.identity(1))
    for _ in range(5):
        free.step(w[:1], f[:1], 1.0, at_rest=np.array([False]))
    assert free.P[0, 0, 0] > 1.0  # nothing but the model: 1 m/s prior plus growth
    assert filt.heading_variance()[1] < (0.1 * DEG) ** 2


def test_gap_skips_one_zero_rate_update():
    cfg = paper_config(zero_rate='on')
    filt = FineAlignmentFilter(cfg, Rotation.identity(1))
    f, w = perfect_measurements(Rotation.identity(1), L)
    assert filt.step(w, f, 1.0).zero_rate_active.all()
    filt.propagate_covariance(5.0)
    assert not filt.step(w, f, 1.0).zero_rate_active.any()
    assert filt.step(w, f, 1.0).zero_rate_active.all()


def test_unknown_heading_has_no_zero_rate_update():
    cfg = paper_config(zero_rate='on')
    filt = FineAlignmentFilter(cfg, Rotation.identity(1), heading_known=False)
    f, w = perfect_measurements(Rotation.identity(1), L)
    assert not filt.step(w, f, 1.0).zero_rate_active.any()
    assert np.isinf(filt.zero_rate_variance()).all()


def test_config_validation():
    with pytest.raises(ValueError, match='zero_rate'):
        AlignmentConfig(latitude_rad=L, zero_rate='maybe').validate()
    with pytest.raises(ValueError, match='zero_rate_sigma_rad'):
        AlignmentConfig(latitude_rad=L, zero_rate_sigma_rad=0.0).validate()
    with pytest.raises(ValueError, match='coarse_prior'):
        AlignmentConfig(latitude_rad=L, coarse_prior='best').validate()
    assert AlignmentConfig(latitude_rad=L).zero_rate == 'auto'


# -- identification of the body's angular disturbance ------------------------------------
def test_estimator_recovers_a_white_disturbance():
    """Innovations N(0, s0 + R): the identified R is within its sampling error."""
    rng = np.random.default_rng(5)
    q, r = 8.4e-12, 4e-12
    est = zero_rate.DisturbanceEstimator(1, 1e-7, q)
    assert np.isinf(est.variance()).all() and not est.active().any()
    s0 = np.full((1, 3), q)
    for _ in range(2000):
        est.add(rng.standard_normal((1, 3)) * math.sqrt(q + r), s0)
    np.testing.assert_allclose(est.variance(), r, rtol=0.15)
    assert est.active().all()


def test_estimator_floor_and_inactive_when_swaying():
    q = 8.4e-12
    est = zero_rate.DisturbanceEstimator(1, 1e-7, q)
    for _ in range(10):
        est.add(np.zeros((1, 3)), np.full((1, 3), q))  # less scatter than the gyro noise
    np.testing.assert_allclose(est.variance(), 1e-14)
    sway = zero_rate.DisturbanceEstimator(1, 1e-7, q)
    for _ in range(10):
        sway.add(np.full((1, 3), 1e-4), np.full((1, 3), q))  # 100 urad per interval
    assert not sway.active().any()


def test_window_priming_matches_the_gyro_noise():
    rng = np.random.default_rng(8)
    q = PAPER.gyro_arw ** 2
    rate = 100.0
    omega = rng.standard_normal((200, 1001, 3)) * PAPER.gyro_arw * math.sqrt(rate)
    z = zero_rate.window_increments_n(np.broadcast_to(np.eye(3), (200, 3, 3)),
                                      omega[:, 1:], 1.0 / rate, 1.0)
    assert z.shape == (200, 10, 3)
    est = zero_rate.DisturbanceEstimator(200, 1e-7, q)
    est.prime(z)
    # Pure gyro noise: the mean excess over 200 x 27 intervals is 0 within its error.
    mean_excess = est.sum_excess.sum() / est.count.sum()
    assert abs(mean_excess) < 3 * math.sqrt(2.0 / est.count.sum()) * q


# -- the simulator's rest model (the aid is only as true as it) ---------------------------
def test_simulated_rest_keeps_the_true_attitude_constant():
    still = imu_errors.ImuErrorSpec(accel_bias_sd=0.0, accel_vrw=0.0, gyro_bias_sd=0.0,
                                    gyro_arw=0.0)
    rph = np.radians([1.0, -2.0, 137.0])
    jitter = imu_sim.Disturbances(vibration_accel_amplitude_mps2=0.1,
                                  vibration_accel_random_sd_mps2=0.01)
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), rph, 20.0, 100.0, still, 1, jitter)
    np.testing.assert_array_equal(data.rph_true, np.broadcast_to(rph, data.rph_true.shape))
    rot = frames.rot_nb_from_rph(*rph)
    _, w = perfect_measurements(rot, L)
    # The gyros sense the Earth's rotation only: the INS attitude change w.r.t. the
    # local-level frame over every interval is zero.
    np.testing.assert_allclose(data.omega_ib_b, np.broadcast_to(w, data.omega_ib_b.shape),
                               rtol=0, atol=1e-18)
    assert not jitter.moves_attitude
    assert imu_sim.Disturbances(vibration_angular_amplitude_rad=1e-5).moves_attitude
    assert imu_sim.Disturbances(sway_amplitude_rad=(1e-3, 0.0, 0.0)).moves_attitude
    C = np.broadcast_to(rot.as_matrix(), (1, 3, 3))
    z = zero_rate.window_increments_n(C, data.omega_ib_b[None], 0.01, 1.0)
    omega_ie_n = rot.apply(w)
    np.testing.assert_allclose(z + omega_ie_n, 0.0, atol=1e-18)


# -- per second of data, default settings ---------------------------------------------------
@pytest.fixture(scope='module')
def default_runs():
    runs = 25
    rph = np.radians([1.0, -2.0, 137.0])
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), rph, 70.0, 100.0, PAPER, 7, runs=runs)
    t_ns = stamps_ns(data.t_s.size, 100.0)
    cfg = AlignmentConfig(latitude_rad=L, zero_rate='auto', coarse_prior='window')
    aligner = StaticAligner(cfg, runs=runs)
    solutions = aligner.add_samples(t_ns, data.f_b, data.omega_ib_b)
    t_data = np.array([(s.t_ns - t_ns[0]) * 1e-9 for s in solutions])
    sd = np.degrees(np.array([s.rph_sd[:, 2] for s in solutions]))
    err = np.degrees(np.array([frames.wrap_to_pi(s.rph[:, 2] - rph[2]) for s in solutions]))
    return t_data, sd, err


def test_heading_per_second_of_data(default_runs):
    t_data, sd, err = default_runs
    at60 = int(np.argmin(np.abs(t_data - 60.0)))
    at35 = int(np.argmin(np.abs(t_data - 35.0)))
    assert abs(t_data[at60] - 60.0) < 1e-6 and abs(t_data[at35] - 35.0) < 1e-6
    # Measured over these 25 runs: mean sigma 0.382 deg at 60 s, 0.498 at 35 s (ZUPT only
    # with eq. 35's prior: 0.889 and 0.994).
    assert sd[at60].mean() <= 0.40
    assert sd[at35].mean() <= 0.50
    # Honest: RMS error over mean sigma inside the 25-run chi-square band.
    for i in (at35, at60):
        ratio = math.sqrt(np.mean(err[i] ** 2)) / sd[i].mean()
        assert 0.72 <= ratio <= 1.28, ratio


def test_chunking_with_the_aid_does_not_change_the_solutions():
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), np.radians([0.5, 0.5, 40.0]), 20.0,
                                       100.0, PAPER, 9)
    t_ns = stamps_ns(data.t_s.size, 100.0)
    out = []
    for chunk in (None, 13):
        aligner = StaticAligner(AlignmentConfig(latitude_rad=L, zero_rate='auto'))
        if chunk is None:
            out.append(aligner.add_samples(t_ns, data.f_b, data.omega_ib_b))
            continue
        sols = []
        for k in range(0, t_ns.size, chunk):
            sols += aligner.add_samples(t_ns[k:k + chunk], data.f_b[k:k + chunk],
                                        data.omega_ib_b[k:k + chunk])
        out.append(sols)
    assert len(out[0]) == len(out[1]) == 9  # 10 s coarse, then 10.01 ... 19.99 s
    for a, b in zip(*out):
        np.testing.assert_allclose(a.P, b.P, rtol=0, atol=1e-15)
        np.testing.assert_allclose(a.C_nb, b.C_nb, rtol=0, atol=1e-12)


def test_zero_rate_aid_modes_and_the_gap_flag():
    aid = zero_rate.ZeroRateAid(2, 'on', 2e-7, 0.0, 1e-12)
    np.testing.assert_allclose(aid.variance(True), np.full((2, 3), 4e-14), rtol=1e-15)
    assert np.isinf(aid.variance(False)).all()  # unknown heading: no aid
    aid.ready = False
    assert aid.step_variance(True) is None and aid.ready  # one step skipped after a gap
    assert aid.step_variance(True) is not None
    assert zero_rate.ZeroRateAid(2, 'off', 2e-7, 0.0, 1e-12).step_variance(True) is None
    auto = zero_rate.ZeroRateAid(2, 'auto', 2e-7, 0.0, 1e-12)
    assert np.isinf(auto.variance(True)).all()  # not identified yet


def test_zero_rate_aid_rows_and_inactive_runs():
    n = 13
    aid = zero_rate.ZeroRateAid(2, 'on', 1e-6, 0.0, 1e-12)
    x_a, P_a = np.zeros((2, n + 3)), np.broadcast_to(np.eye(n + 3) * 1e-10, (2, n + 3, n + 3))
    H = np.zeros((3, n))
    H[:, :3] = np.eye(3)
    R = np.eye(3) * 1e-4
    C = np.broadcast_to(np.eye(3), (2, 3, 3))
    variance = np.full((2, 3), 1e-12)
    H_a, R_a, nu, active = aid.augment(H, R, np.zeros((2, 3)), (x_a, P_a), C, C, variance,
                                       np.array([True, False]))
    np.testing.assert_array_equal(active, [True, False])
    assert H_a.shape == (6, n + 3)
    np.testing.assert_array_equal(H_a[3:, 3:6], np.eye(3))
    np.testing.assert_array_equal(H_a[3:, n:], -np.eye(3))
    np.testing.assert_array_equal(R_a[0, 3:, 3:], np.eye(3) * 1e-12)
    np.testing.assert_array_equal(R_a[1, 3:, 3:], np.eye(3) * zero_rate.INACTIVE_VARIANCE)
    np.testing.assert_array_equal(R_a[:, :3, :3], np.broadcast_to(R, (2, 3, 3)))
    assert nu.shape == (2, 6) and not nu.any()
    none = aid.augment(H, R, np.zeros((2, 3)), (x_a, P_a), C, C, variance,
                       np.array([False, False]))
    assert none[0] is None and not none[3].any()

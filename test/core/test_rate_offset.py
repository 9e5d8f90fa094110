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
"""A constant rate is not motion; a rotation of gravity is (issue 14, items 1-3)."""

import math

import numpy as np
import pytest

from helpers import stamps_ns, T0_NS
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.alignment.rest_evidence import gravity_problem
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.motion.rate_offset import RateOffset, TURN_S
from insalign_ros.core.nav import earth, frames, imu_errors
from insalign_ros.core.sim import imu_sim, motion_profile

DEG = math.pi / 180.0
L = 32.8 * DEG
RATE = 100.0
RPH = np.array([-1.0, 2.0, 40.0]) * DEG
MEMS = imu_errors.GRADES['mems']


def mems_record(duration_s, seed, offset_dps=(0.0, 0.0, 0.0), accel_scale=(1.0, 1.0, 1.0),
                accel_bias=(0.0, 0.0, 0.0)):
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), RPH, duration_s, RATE, MEMS, seed)
    f_b = data.f_b * np.asarray(accel_scale) + np.asarray(accel_bias)
    w_b = data.omega_ib_b + np.asarray(offset_dps) * DEG
    return stamps_ns(data.t_s.size, RATE), f_b, w_b, data


def tilt_errors_over_sigma(solution):
    roll, pitch, _ = frames.rph_from_rot_nb(solution.rot_nb)
    P = solution.phi_cov_n[0]
    return (abs(float(roll[0]) - RPH[0]) / math.sqrt(P[0, 0]),
            abs(float(pitch[0]) - RPH[1]) / math.sqrt(P[1, 1]))


@pytest.mark.parametrize('offset_dps, seed', [
    ((3.10, -1.05, 0.94), 1), ((10.0, 0.0, 0.0), 2), ((0.0, -7.0, 7.0), 3)])
def test_constant_offset_is_estimated_removed_and_named(offset_dps, seed):
    t_ns, f_b, w_b, data = mems_record(60.0, seed, offset_dps)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, noise_auto=True))
    solutions = aligner.add_samples(t_ns, f_b, w_b)
    assert solutions and aligner.resets == 0
    last = solutions[-1]
    assert not last.heading_known
    # The offset removed is the mean rate less the vertical Earth rate: the added offset, the
    # turn-on bias and the horizontal Earth rate (the part a heading would resolve), to the
    # noise of a 10-s mean (0.3 deg/sqrt(h): 0.0016 deg/s; 5 sigma).
    omega_ie_b = frames.rot_nb_from_rph(*RPH).inv().apply(earth.omega_ie_n(L))
    up_b = -frames.rot_nb_from_rph(*RPH).inv().apply([0.0, 0.0, 1.0])
    expected = (np.asarray(offset_dps) * DEG + data.gyro_bias_b[0]
                + omega_ie_b - np.dot(omega_ie_b, up_b) * up_b)
    np.testing.assert_allclose(aligner.rate_offset.offset_b[0], expected, atol=0.008 * DEG)
    text = [w for w in aligner.noise.warnings if w.startswith('uncalibrated gyro offset')]
    named = [float(v) for v in text[0].split('(')[1].split(')')[0].split(',')]
    np.testing.assert_allclose(named, frames.flu_from_frd(expected) / DEG, atol=0.006)
    # The reported gyro bias is the whole offset; the tilt is honest.
    np.testing.assert_allclose(last.gyro_bias_b[0], expected, atol=0.01 * DEG)
    assert max(tilt_errors_over_sigma(last)) < 3.0


def test_offset_removal_is_chunking_invariant():
    t_ns, f_b, w_b, _ = mems_record(30.0, 4, (2.0, 1.0, -3.0))
    whole = StaticAligner(AlignmentConfig(latitude_rad=L, noise_auto=True))
    a = whole.add_samples(t_ns, f_b, w_b)
    chunked = StaticAligner(AlignmentConfig(latitude_rad=L, noise_auto=True))
    b = []
    for k in range(0, t_ns.size, 37):
        b += chunked.add_samples(t_ns[k:k + 37], f_b[k:k + 37], w_b[k:k + 37])
    assert len(a) == len(b) > 0
    np.testing.assert_allclose(b[-1].C_nb, a[-1].C_nb, atol=1e-12)
    np.testing.assert_allclose(chunked.rate_offset.total_b, whole.rate_offset.total_b,
                               atol=1e-15)


def rotating_record(rate_radps, duration_s=20.0, seed=5):
    """Simulate a body rolling at a constant rate: gravity turns in the body, the gyro agrees."""
    n = int(duration_s * RATE)
    t_s = np.arange(1, n + 1) / RATE
    rot_nb = frames.rot_nb_from_rph(RPH[0] + rate_radps * t_s, np.full(n, RPH[1]),
                                    np.full(n, RPH[2]))
    f_b = rot_nb.inv().apply(-earth.gravity_n(L))
    w_b = rot_nb.inv().apply(earth.omega_ie_n(L)) + np.array([rate_radps, 0.0, 0.0])
    rng = np.random.default_rng(seed)
    f_b = f_b + rng.normal(0.0, MEMS.accel_noise_sd(RATE), f_b.shape)
    w_b = w_b + rng.normal(0.0, MEMS.gyro_noise_sd(RATE), w_b.shape)
    return stamps_ns(n, RATE), f_b, w_b


@pytest.mark.parametrize('rate_dps', [0.5, 2.0, 10.0])
def test_a_rotation_of_gravity_is_not_an_offset(rate_dps):
    t_ns, f_b, w_b = rotating_record(rate_dps * DEG)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, noise_auto=True))
    solutions = aligner.add_samples(t_ns, f_b, w_b)
    assert not aligner.rate_offset.active
    assert not any(w.startswith('uncalibrated gyro offset') for w in aligner.noise.warnings)
    if rate_dps > 1.7:  # above rest_max_rate_radps: motion (slower turns are sway, rest)
        assert solutions == []
        assert 'moving' in aligner.last_error


def test_probe_tells_an_offset_from_a_turn():
    dt = np.full(100, 1.0 / RATE)
    _, f_turn, w_turn = rotating_record(2.0 * DEG, 1.0)
    probe = RateOffset(L, 1e-4)
    probe.probe(f_turn[None], w_turn[None], dt)
    assert not probe.active
    _, f_still, w_still, _ = mems_record(1.0, 6, (2.0, 0.0, 0.0))
    probe.probe(f_still[None], w_still[None], dt)
    assert probe.active
    assert probe.offset_b[0, 0] == pytest.approx(2.0 * DEG, abs=0.05 * DEG)


def knocked_record(turn_s, turn_deg, offset_dps=(0.0, 0.0, 0.0), seed=9, duration_s=80.0):
    """MEMS knocked at t = 0 (2 s), then turning about the vertical at a constant rate."""
    segments = [motion_profile.Segment.make('knock', 2.0, 0.0, accel_mps2=1.5, yaw_deg=10.0)]
    if turn_s:  # a drive at zero speed: the rate steps on and off (abrupt), constant between
        segments.append(motion_profile.Segment.make('drive', turn_s, None, turn_deg=turn_deg))
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), RPH, duration_s, RATE, MEMS, seed,
                                       motion=motion_profile.MotionProfile(segments))
    w_b = data.omega_ib_b + np.asarray(offset_dps) * DEG
    return stamps_ns(data.t_s.size, RATE), data.f_b, w_b, data


@pytest.mark.parametrize('turn_s, turn_deg', [(10.0, 90.0), (0.9 * TURN_S, 180.0)])
def test_a_constant_yaw_turn_after_motion_is_motion_not_an_offset(turn_s, turn_deg):
    # Its constant middle turns nothing the accelerometers see; it ends before TURN_S with a
    # step back to the rest rate: one motion event, knock and turn, and no offset.
    t_ns, f_b, w_b, _ = knocked_record(turn_s, turn_deg)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, noise_auto=True))
    solutions = aligner.add_samples(t_ns, f_b, w_b)
    assert solutions and aligner.resets == 0
    assert not aligner.rate_offset.active
    assert not any(w.startswith('uncalibrated gyro offset') for w in aligner.noise.warnings)
    assert aligner.motion.events == 1
    assert 2.0 + turn_s <= aligner.motion.durations_s[0] <= 2.0 + turn_s + 2.0
    assert (solutions[0].t_ns - T0_NS) * 1e-9 >= 2.0 + turn_s + 10.0  # a rest window after
    assert max(tilt_errors_over_sigma(solutions[-1])) < 3.0


def test_an_offset_after_motion_is_found_once_it_outlasts_a_turn():
    # The boundary: set down after the knock, the constant rate is the gyro's offset. Pending
    # for TURN_S, its periods are then rest (the knock alone was motion), and it is removed.
    offset_dps = (3.10, -1.05, 0.94)
    t_ns, f_b, w_b, data = knocked_record(0.0, 0.0, offset_dps)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, noise_auto=True))
    solutions = aligner.add_samples(t_ns, f_b, w_b)
    assert solutions and aligner.resets == 0
    # The knock's 2 s and the detector period that follows it (3.03 s, as before this hold).
    assert aligner.motion.events == 1 and aligner.motion.durations_s[0] <= 4.0
    assert (solutions[0].t_ns - T0_NS) * 1e-9 >= 2.0 + TURN_S
    omega_ie_b = frames.rot_nb_from_rph(*RPH).inv().apply(earth.omega_ie_n(L))
    up_b = -frames.rot_nb_from_rph(*RPH).inv().apply([0.0, 0.0, 1.0])
    expected = (np.asarray(offset_dps) * DEG + data.gyro_bias_b[0]
                + omega_ie_b - np.dot(omega_ie_b, up_b) * up_b)
    assert aligner.rate_offset.active
    np.testing.assert_allclose(aligner.rate_offset.offset_b[0], expected, atol=0.008 * DEG)
    assert any(w.startswith('uncalibrated gyro offset') for w in aligner.noise.warnings)
    assert max(tilt_errors_over_sigma(solutions[-1])) < 3.0


def test_settle_holds_a_rate_found_after_motion_for_turn_s():
    dt = np.full(100, 1.0 / RATE)
    _, f_b, w_b, _ = mems_record(TURN_S + 2.0, 6, (0.0, 0.0, 4.0))
    still = [(f_b[None, k:k + 100], w_b[None, k:k + 100]) for k in range(0, f_b.shape[0], 100)]
    first = RateOffset(L, 1e-4)  # no motion before: an offset at once
    first.probe(*still[0], dt)
    assert first.pending and first.settle(False, 1.0) == 'offset' and first.active
    held = RateOffset(L, 1e-4)
    assert held.settle(True, 1.0) == ''  # motion seen
    verdicts = []
    for f, w in still[:int(TURN_S) + 1]:
        held.probe(f, w, dt)
        verdicts.append(held.settle(False, 1.0))
    assert verdicts[:int(TURN_S) - 1] == [''] * (int(TURN_S) - 1)
    assert verdicts[int(TURN_S) - 1] == 'offset' and held.active and not held.pending
    # A step of the pending rate back to Earth rate (the turn ended): a turn, offset restored.
    stepped = RateOffset(L, 1e-4)
    stepped.settle(True, 1.0)
    stepped.probe(*still[0], dt)
    assert stepped.pending and stepped.settle(False, 1.0) == ''
    stepped.probe(f_b[None, :100], w_b[None, :100] - 4.0 * DEG * np.array([0, 0, 1.0]), dt)
    assert stepped.settle(False, 1.0) == 'turn'
    assert not stepped.active and not stepped.pending
    # Its data dropped (time jumped back): the pending rate goes, what was before stays.
    stepped.probe(*still[0], dt)
    assert stepped.pending and stepped.active
    stepped.drop_pending()
    assert not stepped.pending and not stepped.active


def test_paper_grade_has_no_offset_to_remove():
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), RPH, 30.0, RATE,
                                       imu_errors.GRADES['paper'], 7)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, noise_auto=True))
    assert aligner.add_samples(stamps_ns(data.t_s.size, RATE), data.f_b, data.omega_ib_b)
    assert not aligner.rate_offset.active
    assert not any('offset' in w or 'specific force' in w for w in aligner.noise.warnings)


@pytest.mark.parametrize('norm, words', [(0.2, 'near 0'), (1.0, 'in g instead of m/s^2'),
                                         (19.5, 'near 2 g'), (11.4, 'beyond any'),
                                         (10.9, ''), (8.7, '')])
def test_only_what_cannot_be_specific_force_is_refused(norm, words):
    problem = gravity_problem(np.array([[0.0, 0.0, -norm]]), 9.795)
    assert (words in problem) if words else problem == ''


def test_norm_error_of_eight_percent_aligns_with_a_covering_tilt_sigma():
    # Vertical scale error +8 %, horizontal biases of the same order: the tilt sigma covers
    # them (assumed uncalibrated), roll/pitch within 3 sigma, the size warned.
    g = earth.normal_gravity(L)
    t_ns, f_b, w_b, _ = mems_record(60.0, 8, (1.0, 2.0, 0.5), accel_scale=(1.0, 1.0, 1.08),
                                    accel_bias=(0.5, -0.4, 0.0))
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, noise_auto=True))
    solutions = aligner.add_samples(t_ns, f_b, w_b)
    assert solutions and aligner.resets == 0
    norm = np.linalg.norm(f_b.mean(axis=0))
    text = [w for w in aligner.noise.warnings if w.startswith('mean specific force')]
    assert text and f'{100.0 * (norm / g - 1.0):+.1f} %' in text[0]
    assert 'assumed as large on the horizontal' in text[0]
    P = solutions[-1].phi_cov_n[0]
    assert math.sqrt(P[0, 0]) > 0.8 * 0.08 * g / g  # ~ the norm error over g [rad]
    assert max(tilt_errors_over_sigma(solutions[-1])) < 3.0
    # Calibrated figures given: the user's prior stays, the warning says so.
    given = StaticAligner(AlignmentConfig(latitude_rad=L).with_sensor(MEMS))
    assert given.add_samples(t_ns, f_b, w_b)
    assert any('taken as calibrated' in w for w in given.noise.warnings)


def test_each_run_has_its_own_offset():
    """Two IMUs in one batch: the one whose rate a class's bias explains keeps its rate."""
    _, f0, w0, data = mems_record(20.0, 5, (0.5, -0.2, 0.3))
    _, f1, w1, _ = mems_record(20.0, 6)
    f_b, w_b = np.stack([f0, f1]), np.stack([w0, w1])
    dt = np.full(f_b.shape[1], 1.0 / RATE)
    offset = RateOffset(L, 0.05 * DEG, runs=2)
    corrected = offset.finish(f_b, w_b, dt)
    assert offset.active and list(offset.active_runs) == [True, False]
    # The added offset, the turn-on bias and the horizontal Earth rate (as above).
    omega_ie_b = frames.rot_nb_from_rph(*RPH).inv().apply(earth.omega_ie_n(L))
    up_b = -frames.rot_nb_from_rph(*RPH).inv().apply([0.0, 0.0, 1.0])
    expected = (np.array([0.5, -0.2, 0.3]) * DEG + data.gyro_bias_b[0]
                + omega_ie_b - np.dot(omega_ie_b, up_b) * up_b)
    np.testing.assert_allclose(offset.offset_b[0], expected, atol=0.008 * DEG)
    np.testing.assert_array_equal(offset.offset_b[1], 0.0)
    np.testing.assert_array_equal(corrected[1], w_b[1])
    # Tracking refines run 0's offset and leaves run 1's Earth rate and bias in its rates.
    rotvec = np.stack([w0[:100].sum(axis=0), w1[:100].sum(axis=0)]) / RATE
    dv = np.stack([f0[:100].sum(axis=0), f1[:100].sum(axis=0)]) / RATE
    out, _ = offset.track(rotvec - offset.offset_b, dv, 1.0, None)
    np.testing.assert_array_equal(out[1], rotvec[1])
    assert np.all(offset.drift_b[1] == 0.0) and np.any(offset.drift_b[0] != 0.0)


def test_uncalibrated_gyros_mean_uncalibrated_accelerometers():
    """A removed offset and |f| = g by chance: the tilt sigma still covers 15 mg (0.86 deg)."""
    t_ns, f_b, w_b, _ = mems_record(60.0, 8, (1.5, -0.8, 0.6))
    f_b = f_b + np.array([8e-3, -6e-3, 0.0]) * 9.81  # horizontal offsets only: |f| ~ g
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, noise_auto=True))
    last = aligner.add_samples(t_ns, f_b, w_b)[-1]
    tilt_sd = np.degrees(last.rph_sd[0, :2])
    assert np.all(tilt_sd >= 0.85) and np.all(tilt_sd < 1.5)
    assert any('horizontal bias 15 mg at least' in w for w in aligner.noise.warnings)
    assert max(tilt_errors_over_sigma(last)) < 2.0

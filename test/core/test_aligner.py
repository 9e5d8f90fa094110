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
"""The streaming StaticAligner: chunking invariance, phases, grades, heading, bad input."""

import dataclasses
import math

import numpy as np
import pytest

from helpers import (DEG, PAPER_LATITUDE_RAD, perfect_imu, rms_ratio_band, rph_errors, stamps_ns,
                     T0_NS)
from insalign_ros.core.alignment import coarse, solution
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.ekf import fine_filter
from insalign_ros.core.nav import frames, imu_errors
from insalign_ros.core.sim import imu_sim

L = PAPER_LATITUDE_RAD
RATE = 100.0
RPH = np.radians([2.0, -1.5, 137.0])
ROT_TRUE = frames.rot_nb_from_rph(*RPH)
PAPER = imu_errors.GRADES['paper']
MEMS = imu_errors.GRADES['mems']


def simulate(duration_s, seed, spec=PAPER, runs=None, rph=RPH, rate=RATE):
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), rph, duration_s, rate, spec, seed,
                                       runs=runs)
    return stamps_ns(data.t_s.size, rate), data.f_b, data.omega_ib_b


def feed(aligner, t_ns, f_b, w_b, chunk=None):
    """Feed a record in one batch (chunk None) or in chunks of ``chunk`` samples."""
    if chunk is None:
        return aligner.add_samples(t_ns, f_b, w_b)
    out = []
    for k in range(0, t_ns.size, chunk):
        out += aligner.add_samples(t_ns[k:k + chunk], f_b[..., k:k + chunk, :],
                                   w_b[..., k:k + chunk, :])
    return out


def assert_same_solutions(a, b):
    assert len(a) == len(b) > 0
    for sa, sb in zip(a, b):
        assert sa.t_ns == sb.t_ns and sa.phase == sb.phase
        np.testing.assert_allclose(sa.C_nb, sb.C_nb, rtol=0, atol=1e-12)
        np.testing.assert_allclose(sa.P, sb.P, rtol=0, atol=1e-15)
        # Chunking changes only the summation order of the running sums (round-off, ~1e-16
        # relative per sum): far below the 1e-9 that node and `insalign align` must agree to.
        np.testing.assert_allclose(sa.accel_bias_b, sb.accel_bias_b, rtol=1e-10, atol=1e-15)


@pytest.fixture(scope='module')
def record_25s():
    return simulate(25.0, 61)


@pytest.mark.parametrize('heading', [None, (137.0, 0.1, 'white'), (137.0, 0.1, 'constant')])
def test_chunking_does_not_change_the_solutions(record_25s, heading):
    t_ns, f_b, w_b = record_25s
    results = []
    for chunk in (None, 7, 1):
        aligner = StaticAligner(AlignmentConfig(latitude_rad=L))
        if heading is not None:
            aligner.set_heading(math.radians(heading[0]), math.radians(heading[1]), heading[2])
        results.append(feed(aligner, t_ns, f_b, w_b, chunk))
    assert len(results[0]) == 14  # 10 s coarse, then one solution per second to 24.99 s
    assert_same_solutions(results[0], results[1])
    assert_same_solutions(results[0], results[2])


def test_gap_in_one_batch_equals_chunked_feeding():
    # A 3 s dropout: the gate must cut the stream the same way however it is fed.
    t_ns, f_b, w_b = simulate(30.0, 62)
    keep = (t_ns < T0_NS + 15 * 10 ** 9) | (t_ns >= T0_NS + 18 * 10 ** 9)
    t_ns, f_b, w_b = t_ns[keep], f_b[keep], w_b[keep]
    batch = StaticAligner(AlignmentConfig(latitude_rad=L))
    chunked = StaticAligner(AlignmentConfig(latitude_rad=L))
    a = feed(batch, t_ns, f_b, w_b)
    b = feed(chunked, t_ns, f_b, w_b, 7)
    assert chunked.gate.counters.gaps == 1
    assert batch.gate.counters.gaps == 1
    assert_same_solutions(a, b)


def test_phases_in_order_with_paper_grade(record_25s):
    t_ns, f_b, w_b = record_25s
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L))
    assert aligner.phase == solution.PHASE_WAITING_FOR_DATA
    assert aligner.solution is None and aligner.filter is None
    assert feed(aligner, t_ns[:500], f_b[:500], w_b[:500]) == []
    assert aligner.phase == solution.PHASE_COARSE
    feed(aligner, t_ns[500:1001], f_b[500:1001], w_b[500:1001])  # 10 s of coarse done
    assert aligner.phase == solution.PHASE_FINE
    assert aligner.filter is not None
    sols = feed(aligner, t_ns[1001:], f_b[1001:], w_b[1001:])
    phases = [s.phase for s in sols]
    assert phases[-1] == solution.PHASE_ALIGNED
    # Monotonic: FINE steps (if any) then ALIGNED.
    assert phases == sorted(phases)
    assert set(phases) <= {solution.PHASE_FINE, solution.PHASE_ALIGNED}
    assert sols[-1].phase_name == 'aligned'
    assert aligner.solution is sols[-1]
    assert sols[-1].samples == t_ns.size
    assert sols[0].elapsed_s == pytest.approx(1.0, abs=1e-9)


def test_coarse_alignment_accuracy_paper_grade():
    runs = 10
    t_ns, f_b, w_b = simulate(10.02, 63, runs=runs)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, coarse_prior='paper'), runs=runs)
    assert aligner.add_samples(t_ns, f_b, w_b) == []
    assert aligner.phase == solution.PHASE_FINE
    rph = np.stack(frames.rph_from_rot_nb(aligner.filter.rot_nb), axis=-1)
    err = frames.wrap_to_pi(rph - RPH)
    predicted = coarse.coarse_heading_sd(PAPER.gyro_bias_sd, PAPER.gyro_arw, 10.0, L)
    assert math.degrees(predicted) == pytest.approx(0.891, abs=1e-3)
    # Heading: gyrocompassing through 10 s of ARW (measured RMS 0.75 deg, max 1.78 deg).
    assert math.degrees(np.sqrt(np.mean(err[:, 2] ** 2))) < 1.5
    assert np.abs(err[:, 2]).max() < 3 * predicted
    # Tilt: accelerometer bias over g (100 ug -> 0.006 deg) plus noise (measured max 0.015).
    assert math.degrees(np.abs(err[:, :2]).max()) < 0.03
    # The fine filter starts from the larger of the paper's 1 deg and the prediction.
    assert math.sqrt(aligner.filter.P[0, 5, 5]) == pytest.approx(DEG)


@pytest.fixture(scope='module')
def mems_run():
    runs = 10
    t_ns, f_b, w_b = simulate(120.01, 64, spec=MEMS, runs=runs)
    cfg = AlignmentConfig(latitude_rad=L).with_sensor(MEMS)
    aligner = StaticAligner(cfg, runs=runs)
    half = 6001
    before = aligner.add_samples(t_ns[:half], f_b[:, :half], w_b[:, :half])
    message = aligner.set_heading(RPH[2], 1.0 * DEG)
    after = aligner.add_samples(t_ns[half:], f_b[:, half:], w_b[:, half:])
    return runs, aligner, before, message, after


def test_with_sensor_copies_the_grade():
    cfg = AlignmentConfig(latitude_rad=L).with_sensor(MEMS)
    assert cfg.accel_vrw == MEMS.accel_vrw and cfg.gyro_arw == MEMS.gyro_arw
    assert cfg.accel_bias_sd == pytest.approx(math.hypot(MEMS.accel_bias_sd,
                                                         MEMS.accel_bias_instability))
    assert cfg.gyro_bias_rw == pytest.approx(
        MEMS.gyro_bias_instability * math.sqrt(2 / MEMS.bias_correlation_time_s))
    assert cfg.latitude_rad == L


def test_mems_heading_unknown_until_given(mems_run):
    runs, _, before, _, _ = mems_run
    assert len(before) == 50
    for s in before:
        assert not s.heading_known
        assert s.phase == solution.PHASE_FINE  # never ALIGNED without a heading
        np.testing.assert_array_equal(s.rph_sd[:, 2], np.pi)
    assert solution.UNKNOWN_HEADING_SD == np.pi


def test_mems_roll_pitch_accurate_and_consistent(mems_run):
    runs, _, before, _, _ = mems_run
    s = before[-1]
    err = rph_errors(s, ROT_TRUE)[:, :2]
    sd = s.rph_sd[:, :2]
    # The 5 mg accelerometer bias sets the floor: sigma ~ 5 mg / g = 0.28 deg.
    assert math.degrees(sd.mean()) == pytest.approx(0.28, abs=0.02)
    assert math.degrees(np.sqrt(np.mean(err ** 2))) < 0.5
    lo, hi = rms_ratio_band(2 * runs)
    assert lo < np.sqrt(np.mean((err / sd) ** 2)) < hi
    assert np.abs(err / sd).max() < 3.5


def test_mems_set_heading_then_heading_known(mems_run):
    runs, aligner, _, message, after = mems_run
    assert 're-initialized' in message
    assert aligner.heading_aided
    s = after[-1]
    assert s.heading_known and s.heading_aided
    err = rph_errors(s, ROT_TRUE)[:, 2]
    sd = s.rph_sd[:, 2]
    assert np.all(np.abs(err) < 3 * sd)
    assert math.degrees(sd.mean()) == pytest.approx(1.0, rel=0.2)


def test_mems_roll_pitch_stay_consistent_after_set_heading(mems_run):
    # Re-initializing the INS heading rotates the INS frame about down: the NED-frame error
    # states (dV, phi) and their covariance must turn with it, else the tilt/accel-bias
    # correlation is misread and the tilt sigma collapses while the error stays.
    runs, _, before, _, after = mems_run
    s = after[-1]
    err = rph_errors(s, ROT_TRUE)[:, :2]
    sd = s.rph_sd[:, :2]
    assert math.degrees(sd.mean()) > 0.2  # the accelerometer-bias floor did not go away
    _, hi = rms_ratio_band(2 * runs)
    assert np.sqrt(np.mean((err / sd) ** 2)) < hi


def test_set_heading_reset_keeps_tilt_sigma_paper_grade():
    # A known heading 10 deg away from the INS heading: the INS heading is reset; the tilt
    # sigma (bounded by the unobservable horizontal accelerometer bias) must not drop.
    t_ns, f_b, w_b = simulate(40.0, 65)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L))
    feed(aligner, t_ns[:3001], f_b[:3001], w_b[:3001])
    before = aligner.solution.rph_sd[0, :2].copy()
    aligner.set_heading(RPH[2] + math.radians(10.0), 0.1 * DEG, 'white')
    sols = feed(aligner, t_ns[3001:], f_b[3001:], w_b[3001:])
    np.testing.assert_allclose(sols[-1].rph_sd[0, :2], before, rtol=0.1)


def test_set_heading_validation_leaves_the_filter_untouched(record_25s):
    t_ns, f_b, w_b = record_25s
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, zero_rate='off'))
    feed(aligner, t_ns[:1501], f_b[:1501], w_b[:1501])
    P, C = aligner.filter.P.copy(), aligner.filter.C_nb.copy()
    bad = [((math.nan, DEG), '`heading`'), ((0.0, 0.0), '`sigma`'), ((0.0, -DEG), '`sigma`'),
           ((0.0, math.nan), '`sigma`'), ((math.inf, DEG), '`heading`'),
           ((0.0, DEG, 'pink'), '`model`')]
    for args, name in bad:
        with pytest.raises(ValueError, match=name):
            aligner.set_heading(*args)
        np.testing.assert_array_equal(aligner.filter.P, P)
        np.testing.assert_array_equal(aligner.filter.C_nb, C)
        assert not aligner.heading_aided
        assert aligner.filter.heading_ref_rad is None
    sols = feed(aligner, t_ns[1501:], f_b[1501:], w_b[1501:])
    assert all(s.nis_dof == 3 and not s.heading_aided for s in sols)


def test_set_heading_before_fine_is_stored(record_25s):
    t_ns, f_b, w_b = record_25s
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, zero_rate='off'))
    assert 'stored' in aligner.set_heading(RPH[2], 0.1 * DEG, 'white')
    assert aligner.heading_aided
    sols = feed(aligner, t_ns, f_b, w_b)
    assert all(s.heading_aided and s.nis_dof == 4 for s in sols)


def test_clear_heading(record_25s):
    t_ns, f_b, w_b = record_25s
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, zero_rate='off'))
    aligner.set_heading(RPH[2], 0.1 * DEG)
    first = feed(aligner, t_ns[:1501], f_b[:1501], w_b[:1501])
    assert first[-1].heading_aided and first[-1].nis_dof == 4
    sd_aided = first[-1].rph_sd[0, 2]
    assert aligner.clear_heading() == 'heading aiding stopped'
    assert not aligner.heading_aided and aligner.filter.heading_ref_rad is None
    rest = feed(aligner, t_ns[1501:], f_b[1501:], w_b[1501:])
    assert all(not s.heading_aided and s.nis_dof == 3 for s in rest)
    # The heading estimate and its sigma stay (they grow only slowly without aiding).
    assert rest[-1].heading_known
    assert rest[-1].rph_sd[0, 2] == pytest.approx(sd_aided, rel=0.5)


def test_heading_measurement_keeps_the_constant_reference_state(record_25s):
    t_ns, f_b, w_b = record_25s
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L))
    feed(aligner, t_ns[:1201], f_b[:1201], w_b[:1201])
    aligner.heading_measurement(RPH[2], 0.1 * DEG, 'constant')
    feed(aligner, t_ns[1201:1801], f_b[1201:1801], w_b[1201:1801])
    b = fine_filter.HEADING_REF
    P_ref = aligner.filter.P[0, b, b]
    assert aligner.heading_measurement(RPH[2] + 1e-4, 0.1 * DEG, 'constant') == \
        'heading reading applied'
    assert aligner.filter.P[0, b, b] == P_ref  # the reference-error state is kept
    assert aligner.filter.heading_ref_rad[0] == pytest.approx(RPH[2] + 1e-4)
    with pytest.raises(ValueError):
        aligner.heading_measurement(math.nan, 0.1 * DEG, 'constant')


def test_backward_time_jump_resets(record_25s):
    t_ns, f_b, w_b = record_25s
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L))
    feed(aligner, t_ns[:2001], f_b[:2001], w_b[:2001])
    assert aligner.phase in (solution.PHASE_FINE, solution.PHASE_ALIGNED)
    # A looping bag: the stamps start over 20 s earlier.
    t_back = t_ns[:600]
    sols = aligner.add_samples(t_back, f_b[:600], w_b[:600])
    assert sols == []
    assert aligner.phase == solution.PHASE_COARSE
    assert aligner.resets == 1
    assert aligner.gate.counters.time_jumps == 1
    assert 'time jumped backwards' in aligner.last_error
    assert aligner.filter is None
    sols = aligner.add_samples(t_ns[600:2001], f_b[600:2001], w_b[600:2001])
    assert aligner.phase in (solution.PHASE_FINE, solution.PHASE_ALIGNED)
    assert sols[0].elapsed_s == pytest.approx(1.0, abs=1e-9)


def test_accelerometer_in_g_never_leaves_coarse():
    t_ns, f_b, w_b = simulate(30.0, 66)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L))
    sols = aligner.add_samples(t_ns, f_b / 9.80665, w_b)
    assert sols == []
    assert aligner.phase == solution.PHASE_COARSE
    assert aligner.filter is None
    assert 'm/s^2' in aligner.last_error
    assert aligner.samples_rejected == 0


def test_rate_beyond_any_gyro_offset_never_leaves_coarse():
    # 0.5 rad/s (29 deg/s) is beyond any gyro's turn-on offset (rate_offset.MAX_OFFSET_RADPS):
    # a turn, even with the gravity direction fixed. A constant rate below it is an offset
    # (issue 14; test_rate_offset.py), a rotation of gravity is motion at any rate.
    t_ns, f_b, w_b = simulate(25.0, 67)
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L))
    assert aligner.add_samples(t_ns, f_b, w_b + np.array([0.0, 0.0, 0.5])) == []
    assert aligner.phase == solution.PHASE_COARSE
    assert 'rad/s' in aligner.last_error


def test_gap_restarts_intervals_and_grows_p():
    t_ns, f_b, w_b = simulate(40.0, 68)
    gap_from, gap_to = T0_NS + 20 * 10 ** 9 + 5 * 10 ** 6, T0_NS + 25 * 10 ** 9 + 5 * 10 ** 6
    keep = (t_ns < gap_from) | (t_ns >= gap_to)
    t_ns, f_b, w_b = t_ns[keep], f_b[keep], w_b[keep]
    k = int(np.searchsorted(t_ns, gap_to))
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L))
    before = feed(aligner, t_ns[:k], f_b[:k], w_b[:k])
    P_before = aligner.filter.P[0].copy()
    feed(aligner, t_ns[k:k + 1], f_b[k:k + 1], w_b[k:k + 1])  # the first sample after it
    assert aligner.gate.counters.gaps == 1
    P_gap = aligner.filter.P[0]
    # 5 s without ZUPTs: velocity variance up by more than the VRW alone (measured 3.7x).
    vrw2 = (0.06 / 60.0) ** 2
    for i in (0, 1):
        assert P_gap[i, i] > 3 * P_before[i, i]
        assert P_gap[i, i] > P_before[i, i] + vrw2 * 5.0
    after = feed(aligner, t_ns[k + 1:], f_b[k + 1:], w_b[k + 1:])
    # Intervals restart at the first sample after the gap.
    assert after[0].t_ns == t_ns[k] + 10 ** 9
    assert len(after) == 14
    assert before[-1].t_ns == t_ns[k - 1]  # the partial interval was flushed at the gap
    assert after[-1].phase == solution.PHASE_ALIGNED


def test_a_gap_after_a_partial_interval_that_restarts_the_alignment():
    # Pushed from 1.5 s (one rejected ZUPT restarts); a 10-s gap ends the open interval
    # (2..2.5 s), whose step restarts the alignment: the gap then has no filter to grow.
    t_ns, f_b, w_b = perfect_imu(RPH, L, 4.0, RATE)
    f_b = f_b.copy()
    f_b[150:, 0] += 2.0
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L, coarse_duration_s=1.0,
                                            motion_reset_count=1, stationarity_detector=False))
    aligner.add_samples(t_ns[:250], f_b[:250], w_b[:250])
    assert aligner.phase == solution.PHASE_FINE and aligner.resets == 0
    aligner.add_samples(t_ns[250:] + 10 ** 10, f_b[250:], w_b[250:])
    assert aligner.gate.counters.gaps == 1 and aligner.resets == 1
    assert 'ZUPTs rejected repeatedly' in aligner.last_reset_reason
    # The 1.5 s after the gap: a new coarse window (the push looks like tilt), then fine.
    assert aligner.phase == solution.PHASE_FINE and aligner.samples_processed == 400


def test_nan_samples_are_dropped_and_counted(record_25s):
    t_ns, f_b, w_b = record_25s
    bad = np.array([5, 333, 1500, 1777, 2222])
    f_nan, w_nan = f_b.copy(), w_b.copy()
    f_nan[bad[:3], 1] = np.nan
    w_nan[bad[3:], 0] = np.inf
    aligner = StaticAligner(AlignmentConfig(latitude_rad=L))
    sols = feed(aligner, t_ns, f_nan, w_nan, 7)
    assert aligner.samples_rejected == 5
    assert aligner.gate.counters.non_finite == 5
    assert sols[-1].rejected == 5
    # Identical to the record without those samples.
    keep = np.setdiff1d(np.arange(t_ns.size), bad)
    reference = StaticAligner(AlignmentConfig(latitude_rad=L))
    ref = reference.add_samples(t_ns[keep], f_b[keep], w_b[keep])
    assert_same_solutions(sols, ref)
    assert all(np.isfinite(s.C_nb).all() and np.isfinite(s.P).all() for s in sols)


@pytest.fixture(scope='module')
def motion_record():
    """At rest, then pushed forward at 0.5 m/s^2 from 20 to 25 s, then at rest to 60 s."""
    t_ns, f_b, w_b = simulate(60.0, 69)
    moving = (t_ns >= T0_NS + 20 * 10 ** 9) & (t_ns < T0_NS + 25 * 10 ** 9)
    f_b = f_b.copy()
    f_b[moving, 0] += 0.5  # far beyond the 1 cm/s ZUPT
    return t_ns, f_b, w_b


# The ZUPT gate alone (no stationarity detector, the behaviour before it existed) is pinned
# here; test/core/test_motion.py covers the same record with the detector.
GATE_ONLY = AlignmentConfig(latitude_rad=L, stationarity_detector=False)


def test_motion_resets_to_coarse(motion_record):
    t_ns, f_b, w_b = motion_record
    aligner = StaticAligner(GATE_ONLY)
    k = int(np.searchsorted(t_ns, T0_NS + 31 * 10 ** 9))
    sols = feed(aligner, t_ns[:k], f_b[:k], w_b[:k], 1)
    assert sum(not s.stationary for s in sols) == 10  # motion_reset_count
    assert aligner.resets == 1
    assert 'not at rest' in aligner.last_error
    assert aligner.phase == solution.PHASE_COARSE
    # Back at rest: coarse again, then fine.
    sols = feed(aligner, t_ns[k:], f_b[k:], w_b[k:], 1)
    assert sols and sols[-1].stationary
    assert sols[-1].phase in (solution.PHASE_FINE, solution.PHASE_ALIGNED)


def test_motion_reset_inside_a_batch_keeps_the_rest_of_the_batch(motion_record):
    # The samples after the interval that triggered the reset start the new coarse
    # alignment, as when they arrive one by one; nothing of the batch is dropped.
    t_ns, f_b, w_b = motion_record
    one_by_one = feed(StaticAligner(GATE_ONLY), t_ns, f_b, w_b, 1)
    batch_aligner = StaticAligner(GATE_ONLY)
    batch = feed(batch_aligner, t_ns, f_b, w_b)
    assert batch_aligner.resets == 1
    assert batch_aligner.samples_processed == t_ns.size
    assert len(one_by_one) == 39
    assert_same_solutions(batch, one_by_one)
    chunked = feed(StaticAligner(GATE_ONLY), t_ns, f_b, w_b, 7)
    assert_same_solutions(chunked, one_by_one)


def test_initial_attitude_per_run_and_config_errors():
    runs = 3
    rot0 = frames.rot_nb_from_rph(np.radians([0.0, 1.0, -1.0]), np.zeros(3),
                                  np.radians([10.0, 20.0, 30.0]))
    cfg = AlignmentConfig(latitude_rad=L, coarse_duration_s=0.0)
    with pytest.raises(ValueError, match='initial_rph_rad'):
        StaticAligner(cfg)
    aligner = StaticAligner(cfg, runs=runs, initial_rot_nb=rot0)
    t_ns, f_b, w_b = perfect_imu(RPH, L, 0.5, RATE)
    aligner.add_samples(t_ns, np.broadcast_to(f_b, (runs,) + f_b.shape),
                        np.broadcast_to(w_b, (runs,) + w_b.shape))
    assert aligner.phase == solution.PHASE_FINE
    np.testing.assert_allclose(aligner.filter.C_nb, rot0.as_matrix(), atol=1e-15)
    with pytest.raises(ValueError, match='shape'):
        aligner.add_samples(t_ns, f_b, w_b)  # missing runs axis
    with pytest.raises(ValueError, match='`latitude`'):
        StaticAligner(AlignmentConfig(latitude_rad=math.radians(91.0)))
    with pytest.raises(ValueError, match='`heading_model`'):
        StaticAligner(dataclasses.replace(cfg, heading_model='pink', initial_rph_rad=(0, 0, 0)))


def test_attitude_is_the_bodys_at_the_stamp_while_it_rocks():
    """
    Report the attitude at the stamp of the interval's last sample, not half a sample later.

    A ROS Imu sample is the rate at its stamp; the strapdown sums hold it over the sample
    before. Error-free IMU rocking 0.1 deg at 1.3 Hz (0.8 deg/s), started from the truth: the
    tilt follows the truth at the stamps to 1e-6 rad; half a sample off it is 7e-5 rad.
    """
    L = math.radians(45.0)
    rock = imu_sim.Disturbances(sway_amplitude_rad=(0.1 * DEG, 0.1 * DEG, 0.03 * DEG),
                                sway_frequency_hz=1.3)
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), np.radians([1.0, -2.0, 70.0]), 30.0,
                                       100.0, imu_errors.ImuErrorSpec(0.0, 0.0, 0.0, 0.0), 1,
                                       rock)
    t_ns = stamps_ns(data.t_s.size, 100.0)
    cfg = AlignmentConfig(latitude_rad=L, initial_rph_rad=tuple(data.rph_true[0]),
                          coarse_duration_s=0.0)
    solutions = StaticAligner(cfg).add_samples(t_ns, data.f_b, data.omega_ib_b)
    assert len(solutions) >= 25
    for s in solutions[-10:]:
        i = int(np.searchsorted(t_ns, s.t_ns))
        assert t_ns[i] == s.t_ns
        tilt_error = frames.wrap_to_pi(s.rph[0, :2] - data.rph_true[i, :2])
        assert np.all(np.abs(tilt_error) < 2e-6), tilt_error

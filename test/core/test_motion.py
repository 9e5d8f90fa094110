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
The alignment kept through knocks, turns and short drives; moving at start-up.

Paper grade, latitude 35.7 deg, random attitude per run, motion at t = 300 s of 600 s (the
issue's checks). Every test pins the settings it depends on (grade figures, detector on,
``max_motion_s``), so a changed default elsewhere does not move its numbers.
"""

import dataclasses
import functools

import motion_study as ms
import numpy as np
import pytest

from helpers import mean_nees_band, rms_ratio_band, T0_NS
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.ekf import fine_filter
from insalign_ros.core.nav import frames

CONFIG = dataclasses.replace(AlignmentConfig(latitude_rad=ms.L).with_sensor(ms.PAPER),
                             stationarity_detector=True, stationarity_false_alarm=1e-4,
                             rest_max_rate_radps=0.03, max_motion_s=30.0,
                             motion_reset_count=10, zupt_gate_nis=30.0, zero_rate='off')


@functools.lru_cache(maxsize=2)
def _undisturbed(runs, seed, rate_hz):
    """Return the same runs at rest, shared by the scenarios of one seed (read only)."""
    return ms.run('rest', runs, seed, 600.0, rate_hz, config=CONFIG)


def check_kept(name, runs, rate_hz, seed):
    """Check one scenario at t = 300 s of 600 s as the issue says."""
    undisturbed = _undisturbed(runs, seed, rate_hz)
    study = ms.run(name, runs, seed, 600.0, rate_hz, config=CONFIG)
    assert study.aligner.resets == 0 and undisturbed.aligner.resets == 0
    assert study.aligner.motion.events >= 1
    end = study.solutions[-1]
    ratio = end.rph_sd[:, 2] / undisturbed.solutions[-1].rph_sd[:, 2]
    assert np.all(ratio <= 1.1), ratio.max()
    # Against the truth after the motion: at the end in the 95 % band, a minute after the
    # motion in the 99 % one (two looks at correlated errors).
    for t_s, level in ((360.0, 0.99), (599.0, 0.95)):
        low, high = rms_ratio_band(runs, level)
        index = next(i for i, s in enumerate(study.solutions)
                     if (s.t_ns - T0_NS) * 1e-9 >= t_s - 1e-6)
        rms = np.sqrt(np.mean(ms.z_scores(study, index) ** 2, axis=0))
        assert np.all((low <= rms) & (rms <= high)), (t_s, rms)
    check_honest_while_moving(study, runs)
    return study


def check_honest_while_moving(study, runs):
    """No ZUPT on data the detector calls moving; attitude NEES consistent while moving."""
    moving = [i for i, s in enumerate(study.solutions) if s.moving]
    for s in study.solutions:
        assert not np.any(s.zupt_applied & ~s.at_rest)
    nees = np.array([ms.attitude_nees(study, i) for i in moving])  # (intervals, runs)
    low, high = mean_nees_band(runs, 3, 0.99)
    assert low <= nees.mean() <= high
    assert np.all(np.abs(ms.z_scores(study, moving[-1])) < 4.0)


# Slow (issue 16: the default suite's longest test, 25 runs of 600 s): the default suite
# keeps a drive through the alignment with every default on
# (test_noise_auto_leaves_the_motion_out[drive]: no restart, heading sigma within 1.1x) and
# honest while moving (test_long_drive_restarts_with_the_reason).
@pytest.mark.slow
def test_short_drive_keeps_the_alignment():
    study = check_kept('drive', 25, 20.0, 1)
    assert 18.0 <= study.aligner.motion.durations_s[0] <= 22.0


@pytest.mark.slow
@pytest.mark.parametrize('name', ['knock', 'turn', 'drive'])
def test_motion_keeps_the_alignment_many_runs(name):
    check_kept(name, 25, 50.0, 11)


def test_long_drive_restarts_with_the_reason():
    study = ms.run('drive60', 5, 3, 100.0, 20.0, config=CONFIG, at_s=20.0)
    assert study.aligner.resets == 1
    assert 'more than max_motion_s = 30 s' in study.aligner.last_reset_reason
    during = [s for s in study.solutions if (s.t_ns - T0_NS) * 1e-9 < 52.0]
    assert any(s.moving for s in during)
    check_honest_while_moving(study, 5)
    assert study.solutions[-1].phase >= 2 and not study.solutions[-1].moving  # aligned again


@pytest.mark.slow
def test_long_drive_restarts_many_runs():
    study = ms.run('drive60', 25, 13, 600.0, 50.0, config=CONFIG)
    assert study.aligner.resets == 1
    assert 'more than max_motion_s' in study.aligner.last_reset_reason
    check_honest_while_moving(study, 25)


def check_startup(name, runs, rate_hz, seed, duration_s):
    study = ms.run(name, runs, seed, duration_s, rate_hz, config=CONFIG)
    a = study.aligner
    assert a.resets == 0
    assert a.motion.events >= 1 and a.motion.durations_s[0] >= 10.0
    first = study.solutions[0]
    assert (first.t_ns - T0_NS) * 1e-9 > 30.0  # coarse alignment waited for rest
    # Never a confident wrong attitude: no error beyond 4 sigma at any output, and no more
    # outputs beyond 3 sigma than the same runs have undisturbed (the static filter's own
    # share, ~1.6 % in the first minutes of fine alignment).
    z = np.array([np.abs(ms.z_scores(study, i)) for i in range(len(study.solutions))])
    assert z.max() < 4.0
    rest = ms.run('rest', runs, seed, duration_s, rate_hz, config=CONFIG)
    z_rest = np.array([np.abs(ms.z_scores(rest, i)) for i in range(len(rest.solutions))])
    assert (z > 3.0).mean() <= (z_rest > 3.0).mean() + 0.005
    low, high = rms_ratio_band(runs)
    rms = np.sqrt(np.mean(ms.z_scores(study, -1) ** 2, axis=0))
    assert np.all((low <= rms) & (rms <= high))
    assert study.solutions[-1].phase == 3  # aligned
    return study


def test_moving_at_startup_waits_and_then_aligns():
    check_startup('startup', 10, 20.0, 5, 200.0)


@pytest.mark.slow
@pytest.mark.parametrize('name', ['startup', 'startup_drive'])
def test_moving_at_startup_many_runs(name):
    check_startup(name, 25, 50.0, 17, 600.0)


def test_status_says_moving_at_startup():
    profile = ms.mp.MotionProfile(ms.segments('startup'))
    data = ms.imu_sim.simulate_static_imu(ms.imu_sim.Site(ms.L), np.radians([3.0, -2.0, 137.0]),
                                          45.0, 50.0, ms.PAPER, 2, motion=profile)
    t_ns = ms.stamps_ns(data.t_s.size, 50.0)
    aligner = StaticAligner(CONFIG)
    k = 20 * 50
    assert aligner.add_samples(t_ns[:k], data.f_b[:k], data.omega_ib_b[:k]) == []
    assert aligner.moving and 'moving' in aligner.last_error
    aligner.add_samples(t_ns[k:], data.f_b[k:], data.omega_ib_b[k:])
    assert not aligner.moving and aligner.motion.events == 1


def test_moving_runs_get_no_zupt_but_the_heading_update():
    rot = frames.rot_nb_from_rph(np.radians([1.0, 1.0]), np.zeros(2), np.radians([30.0, 30.0]))
    filt = fine_filter.FineAlignmentFilter(CONFIG, rot)
    filt.set_heading(np.radians(30.0), np.radians(0.1), 'white')
    P0 = filt.P.copy()
    dv = np.tile(rot.inv().apply(-filt._g_n), 1).reshape(2, 3) + np.array([[0, 0, 0],
                                                                           [0.5, 0, 0]])
    result = filt.step(np.zeros((2, 3)), dv, 1.0, at_rest=np.array([True, False]))
    assert result.accepted.tolist() == [True, False]
    # run 0 had its ZUPT (velocity variance down), run 1 not (up), both the heading update
    assert filt.P[0, 0, 0] < P0[0, 0, 0] and filt.P[1, 0, 0] > P0[1, 0, 0]
    h = filt.heading_variance()
    assert np.all(h < np.radians(0.1) ** 2)


def test_a_velocity_that_never_returns_restarts_with_the_reason():
    # test_aligner's record: pushed at 0.5 m/s^2 from 20 to 25 s with no braking, so the INS
    # keeps 2.5 m/s while the IMU is still again: beyond the filter's linear range.
    data = ms.imu_sim.simulate_static_imu(ms.imu_sim.Site(ms.L), np.radians([2.0, -1.5, 137.0]),
                                          60.0, 100.0, ms.PAPER, 69)
    t_ns = ms.stamps_ns(data.t_s.size, 100.0)
    f_b = data.f_b.copy()
    f_b[(t_ns >= T0_NS + 20 * 10 ** 9) & (t_ns < T0_NS + 25 * 10 ** 9), 0] += 0.5
    aligner = StaticAligner(CONFIG)
    solutions = aligner.add_samples(t_ns, f_b, data.omega_ib_b)
    assert aligner.resets == 1
    assert "beyond the filter's linear range" in aligner.last_reset_reason
    moving = [s for s in solutions if s.moving]
    assert 15 <= len(moving) <= 16  # 5 s detected + 10 rejected ZUPTs at rest (+1 rounding)
    assert solutions[-1].phase >= 2 and not solutions[-1].moving


def test_bulk_and_chunked_input_agree_through_a_motion_restart():
    """
    Feed a bag in one call and in small pieces: the same solutions through a restart.

    The detector decides a whole batch of intervals at once, a feed in small pieces one by
    one; through a 60 s drive that restarts the alignment both give the same solutions (the
    detector is taken back to where the batch stopped at the restart).
    """
    rng = np.random.default_rng(5)
    profile = ms.mp.MotionProfile(ms.segments('drive60', at_s=20.0))
    data = ms.imu_sim.simulate_static_imu(ms.imu_sim.Site(ms.L), np.radians([2.0, -1.0, 40.0]),
                                          140.0, 20.0, ms.PAPER, rng, motion=profile)
    t_ns = ms.stamps_ns(data.t_s.size, 20.0)
    bulk = StaticAligner(CONFIG)
    bulk_solutions = bulk.add_samples(t_ns, data.f_b, data.omega_ib_b)
    assert bulk.resets == 1 and 'max_motion_s' in bulk.last_reset_reason
    fed = StaticAligner(CONFIG)
    fed_solutions = []
    for lo in range(0, t_ns.size, 7):
        fed_solutions += fed.add_samples(t_ns[lo:lo + 7], data.f_b[lo:lo + 7],
                                         data.omega_ib_b[lo:lo + 7])
    assert fed.resets == 1
    assert [s.t_ns for s in fed_solutions] == [s.t_ns for s in bulk_solutions]
    assert [s.moving for s in fed_solutions] == [s.moving for s in bulk_solutions]
    for a, b in zip(bulk_solutions, fed_solutions):
        np.testing.assert_allclose(a.C_nb, b.C_nb, rtol=0, atol=1e-12)
        np.testing.assert_allclose(a.P, b.P, rtol=1e-9, atol=1e-15)


@pytest.fixture(scope='module')
def rest_with_noise_auto():
    """Return the undisturbed runs of test_noise_auto_leaves_the_motion_out (both cases)."""
    return ms.run('rest', 6, 11, 600.0, 50.0,
                  config=AlignmentConfig(latitude_rad=ms.L, noise_auto=True))


@pytest.mark.parametrize('name', ['knock', 'drive'])
def test_noise_auto_leaves_the_motion_out(name, rest_with_noise_auto):
    """
    Identify the noise from the rest only: a knock or a drive is motion, not noise.

    With every default on (noise auto, zero-rate aid, detector) the identified gyro ARW stays
    the simulated one and the heading sigma at 600 s within 1.1x of the undisturbed runs'.
    Before the detector's decisions reached the identification, a knock read as an ARW of
    0.024 deg/sqrt(h) (2.4x) and the heading sigma ended 1.27x the undisturbed one; a drive's
    turned body then looked like bias instability and the heading sigma reached 54 deg.
    """
    config = AlignmentConfig(latitude_rad=ms.L, noise_auto=True)
    rest = rest_with_noise_auto
    moved = ms.run(name, 6, 11, 600.0, 50.0, config=config)
    identified = moved.solutions[-1].noise['noise_identified']
    assert identified['noise_class'] == 'paper'
    assert identified['gyro_arw_dpsh'] == pytest.approx(0.01, rel=0.1)
    assert identified['bias_rw_source'] == 'class'
    ratio = moved.solutions[-1].rph_sd[:, 2] / rest.solutions[-1].rph_sd[:, 2]
    assert np.all(ratio <= 1.1), ratio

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
"""Motion scenarios of the simulator: closed-form truth, consistent IMU output."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from helpers import PAPER_LATITUDE_RAD
from insalign_ros.core.nav import earth, frames, imu_errors
from insalign_ros.core.nav import strapdown
from insalign_ros.core.sim import imu_sim, motion_profile as mp

L = PAPER_LATITUDE_RAD
PERFECT = imu_errors.ImuErrorSpec(0.0, 0.0, 0.0, 0.0)
RPH = np.radians([12.0, -8.0, 137.0])
SCENARIO = [mp.Segment.make('drive', 5.0, 30.0, accel_mps2=0.5),
            mp.Segment.make('drive', 10.0, None, turn_deg=-90.0),
            mp.Segment.make('drive', 5.0, None, accel_mps2=-0.5),
            mp.Segment.make('knock', 2.0, 60.0, accel_mps2=1.5, yaw_deg=10.0),
            mp.Segment.make('turn', 5.0, 70.0, angle_deg=90.0),
            mp.Segment.make('shake', 30.0, 80.0, accel_mps2=0.5, accel_hz=2.0, yaw_deg=20.0,
                            yaw_hz=0.2)]


def test_segments_end_where_they_say():
    profile = mp.MotionProfile(SCENARIO)
    yaw, v_n = profile.evaluate(np.array([29.9, 35.0, 45.0, 50.0, 61.0, 62.0, 75.0, 110.0]),
                                0.0)
    np.testing.assert_allclose(np.degrees(yaw), [0, 0, -90, -90, -90 + 10.0, -90, 0, 0],
                               atol=1e-9)
    np.testing.assert_allclose(v_n[1], [2.5, 0, 0], atol=1e-12)  # forward, heading 0
    np.testing.assert_allclose(v_n[2], [0, -2.5, 0], atol=1e-12)  # turned 90 deg left
    np.testing.assert_allclose(v_n[[0, 3, 5, 6, 7]], 0.0, atol=1e-12)
    # the knock's peak velocity A T / pi mid-way, along the vehicle's heading (west)
    _, v_mid = profile.evaluate(np.array([61.0]), 0.0)
    np.testing.assert_allclose(v_mid[0], [0, -1.5 * 2.0 / math.pi, 0], atol=1e-12)
    assert profile.motion_intervals()[0] == (30.0, 35.0)


def test_parse_flags_and_yaml(tmp_path):
    seg = mp.parse_segment('knock,at=300,accel_mps2=1.5,yaw_deg=10')
    assert (seg.kind, seg.start_s, seg.duration_s) == ('knock', 300.0, 2.0)
    assert seg.param('yaw_deg') == 10.0 and seg.param('axis') == 'x'
    path = tmp_path / 'drive.yaml'
    path.write_text('segments:\n  - {type: drive, at: 300, duration_s: 5, accel_mps2: 0.5}\n'
                    '  - {type: drive, duration_s: 10, turn_deg: -90}\n')
    segs = mp.load_scenario(path)
    assert [s.param('turn_deg') for s in segs] == [0.0, -90.0]
    with pytest.raises(ValueError, match='unknown field'):
        mp.parse_segment('turn,angle=90')
    with pytest.raises(ValueError, match='whole periods'):
        mp.Segment.make('shake', 1.3, accel_mps2=0.5, accel_hz=2.0)
    with pytest.raises(ValueError, match='overlaps'):
        mp.MotionProfile([mp.Segment.make('turn', 5.0, 10.0), mp.Segment.make('turn', 5.0, 12.0)])
    with pytest.raises(ValueError, match='kind'):
        mp.parse_segment('jump,at=3')


def test_static_path_unchanged_and_blocks_do_not_matter():
    site = imu_sim.Site(L)
    spec = imu_errors.GRADES['tactical']
    plain = imu_sim.simulate_static_imu(site, RPH, 20.0, 100.0, spec, 5)
    rest_only = imu_sim.simulate_static_imu(site, RPH, 20.0, 100.0, spec, 5,
                                            motion=mp.MotionProfile([]))
    assert np.array_equal(plain.f_b, rest_only.f_b) and rest_only.velocity_n is None
    profile = mp.MotionProfile([mp.Segment.make('knock', 2.0, 3.0)])
    whole = imu_sim.simulate_static_imu(site, RPH, 20.0, 100.0, spec, 5, motion=profile)
    sim = imu_sim.StaticImuSimulator(site, RPH, 100.0, spec, 5, motion=profile)
    blocks = [sim.next_block(n) for n in (333, 1, 1666)]
    # equal to round-off (scipy rotations of different batch sizes differ in the last bit)
    np.testing.assert_allclose(np.concatenate([b.f_b for b in blocks]), whole.f_b, atol=1e-12)
    np.testing.assert_allclose(np.concatenate([b.omega_ib_b for b in blocks]),
                               whole.omega_ib_b, rtol=0, atol=1e-15)
    # same noise realization as at rest: only the truth moved
    np.testing.assert_allclose(whole.f_b[:299], plain.f_b[:299], rtol=0, atol=1e-12)


def test_strapdown_follows_the_truth_through_every_segment():
    # Noise-free: the project's own 1 Hz two-speed INS reproduces the simulated truth, so the
    # specific force and rate carry Earth rate, transport rate and Coriolis consistently.
    rate = 100
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), RPH, 115.0, rate, PERFECT, 0,
                                       motion=mp.MotionProfile(SCENARIO))
    k0 = 25 * rate - 1
    C = frames.rot_nb_from_rph(*data.rph_true[k0]).as_matrix()
    v = data.velocity_n[k0].copy()
    g_n, omega_ie_n = earth.gravity_n(L), earth.omega_ie_n(L)
    worst_v, worst_phi = 0.0, 0.0
    for k in range(k0 + 1, data.t_s.size - rate, rate):
        part = slice(k, k + rate)
        rotvec, dv, T = strapdown.segment_increments(data.omega_ib_b[part], data.f_b[part],
                                                     np.full(rate, 1.0 / rate), np.array([0]))
        omega_en_n = strapdown.transport_rate_n(v, L, 0.0)
        v = strapdown.update_velocity(v, C, dv[0], g_n, omega_ie_n, omega_en_n, T[0])
        C = strapdown.update_attitude(C, rotvec[0], omega_ie_n + omega_en_n, T[0])
        C_true = frames.rot_nb_from_rph(*data.rph_true[k + rate - 1]).as_matrix()
        worst_phi = max(worst_phi, np.linalg.norm(Rotation.from_matrix(C @ C_true.T)
                                                  .as_rotvec()))
        worst_v = max(worst_v, np.linalg.norm(v - data.velocity_n[k + rate - 1]))
    assert worst_phi < 1e-6  # rad, against a 0.13 deg (2.3e-3 rad) heading sigma
    assert worst_v < 1e-3  # m/s, a tenth of the ZUPT sigma


def test_index_turns_in_place_and_rests_between():
    """Four positions: three 90 deg turns of 10 s, 150 s apart, expand to turn/rest segments."""
    profile = mp.MotionProfile([mp.parse_segment(
        'index,at=150,angle_deg=90,count=3,turn_s=10,rest_s=150')])
    assert [s.kind for s in profile.segments] == ['turn', 'rest'] * 3
    assert profile.end_s == pytest.approx(630.0)
    assert profile.motion_intervals() == [(150.0, 160.0), (310.0, 320.0), (470.0, 480.0)]
    yaw, v_n = profile.evaluate(np.array([100.0, 155.0, 200.0, 400.0, 629.0]), 0.3)
    np.testing.assert_allclose(np.degrees(yaw[[0, 2, 3, 4]]), [0.0, 90.0, 180.0, 270.0],
                               atol=1e-9)
    assert 0.0 < np.degrees(yaw[1]) < 90.0
    np.testing.assert_allclose(v_n, 0.0, atol=1e-12)  # in place: no velocity


def test_index_duration_is_derived_and_checked():
    assert mp.Segment.make('index', None, 300.0).duration_s == pytest.approx(10.0)
    with pytest.raises(ValueError, match='count'):
        mp.Segment.make('index', None, 0.0, count=1.5)
    with pytest.raises(ValueError, match='duration_s'):
        mp.Segment.make('index', 30.0, 0.0, rest_s=5.0)


def test_abrupt_turn_has_a_constant_rate_that_steps():
    """``abrupt: 1``: the rate jumps to angle/duration in one sample and back (issue 14)."""
    profile = mp.MotionProfile([mp.Segment.make('turn', 3.0, 1.0, angle_deg=30.0, abrupt=1.0)])
    t = np.arange(0.0, 6.0, 0.01)
    rate = np.degrees(np.diff(profile.yaw_rad(t))) / 0.01
    np.testing.assert_allclose(rate[(t[1:] > 1.005) & (t[1:] < 3.995)], 10.0, rtol=1e-9)
    np.testing.assert_allclose(rate[(t[1:] < 0.995) | (t[1:] > 4.005)], 0.0, atol=1e-9)
    assert math.degrees(profile.final_yaw_rad) == pytest.approx(30.0)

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
"""Multi-position alignment: observability ranks and the covariance bound of a sequence."""

import math

import pytest

from insalign_ros.core.alignment import coarse
from insalign_ros.core.nav import imu_errors, multi_position as mp, units

LAT = math.radians(35.7)


def test_one_position_is_the_papers_rank_9():
    result = mp.sequence_observability(mp.sequence([0.0], 1.0), LAT)
    assert (result.rank, result.unobservable) == (9, ('B_N', 'B_E', 'D_E'))


def test_one_position_with_heading_is_rank_10():
    result = mp.sequence_observability(mp.sequence([30.0], 1.0), LAT, heading_aided=True)
    assert (result.rank, result.unobservable) == (10, ('B_N', 'B_E'))


@pytest.mark.parametrize('headings', [(0, 180), (0, 90), (0, 90, 180, 270), (10, 55)])
def test_a_turn_about_the_vertical_makes_every_state_observable(headings):
    result = mp.sequence_observability(mp.sequence(headings, 1.0), LAT)
    assert (result.rank, result.unobservable) == (12, ())


def test_one_position_bound_is_the_papers_covariance():
    """ZUPT only from eq. 35's prior: the heading sigma of the paper's filter (0.1319 deg)."""
    bound = mp.sequence_bound(mp.sequence([0.0], 600.0),
                              mp.SensorFigures.of(imu_errors.grade('paper')), LAT)
    assert math.degrees(bound.heading_sd_at(60.0)) == pytest.approx(0.8049, abs=5e-4)
    assert math.degrees(bound.heading_sd_at(600.0)) == pytest.approx(0.1319, abs=5e-4)
    assert bound.t_s.size == 600


def test_tactical_one_position_sits_on_the_gyrocompass_floor():
    """With no heading prior the bound is D_E / (Omega cos L) plus the ARW part."""
    spec = imu_errors.grade('tactical')
    bound = mp.sequence_bound(mp.sequence([0.0], 600.0), mp.SensorFigures.of(spec), LAT,
                              initial_attitude_sd_rad=(units.DEG, units.DEG, math.radians(60)))
    floor = coarse.heading_floor(spec.gyro_bias_sd, LAT)
    arw = coarse.coarse_heading_sd(0.0, spec.gyro_arw, 600.0, LAT)
    assert bound.heading_sd_at(600.0) == pytest.approx(math.hypot(floor, arw), rel=0.05)


def test_two_positions_beat_the_single_position_floor():
    """0/180 separates D_E from Earth rate: the tactical heading falls to the ARW line."""
    spec = imu_errors.grade('tactical')
    figures = mp.SensorFigures.of(spec)
    prior = (units.DEG, units.DEG, math.radians(60))
    one = mp.sequence_bound(mp.sequence([0.0], 600.0), figures, LAT,
                            initial_attitude_sd_rad=prior)
    two = mp.sequence_bound(mp.sequence([0.0, 180.0], 300.0, turn_s=10.0), figures, LAT,
                            initial_attitude_sd_rad=prior)
    floor = coarse.heading_floor(spec.gyro_bias_sd, LAT)
    assert two.heading_sd_rad[-1] < 0.4 * floor < one.heading_sd_rad[-1]
    # The turn itself is not a rest: 10 s without updates.
    assert two.t_s[-1] == pytest.approx(610.0)
    # And the horizontal accelerometer biases become observable: the tilt leaves B / g.
    assert two.tilt_sd_rad[-1].max() < 0.2 * coarse.tilt_floor(spec.accel_bias_sd, LAT)

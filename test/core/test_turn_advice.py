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
"""The advice what a turn in place buys, from the filter's own covariance."""

import math

import numpy as np
import pytest

from insalign_ros.core.alignment import coarse, turn_advice
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import imu_errors, multi_position as mp, units

L = math.radians(35.7)


def covariance_after(config, rest_s):
    """Return the filter's P after ``rest_s`` at one position (the bound) and its sigma."""
    bound = mp.sequence_bound([mp.Rest(0.0, rest_s)], mp.SensorFigures.of(config), L,
                              initial_attitude_sd_rad=(units.DEG, units.DEG, math.radians(60)))
    return bound.P[-1], bound.heading_sd_rad[-1]


def test_tactical_near_its_floor_is_told_to_turn_and_what_it_buys():
    config = AlignmentConfig(latitude_rad=L).with_sensor(imu_errors.grade('tactical'))
    P, sd = covariance_after(config, 300.0)
    advice = turn_advice.advise(P, 0.0, sd, config)
    floor = coarse.heading_floor(config.gyro_bias_sd, L)
    assert advice.floor_rad == pytest.approx(floor)
    assert math.degrees(floor) == pytest.approx(4.9, abs=0.05)
    assert advice.turn_deg == 180.0 and advice.rest_s == 120.0
    # The two-position bound 120 s after the turn, well below staying (4.5 deg).
    assert math.degrees(advice.reach_rad) == pytest.approx(2.05, abs=0.1)
    assert advice.reach_rad < 0.5 * advice.stay_rad
    assert advice.text == ('heading limited by gyro bias (floor 4.9 deg): turn the vehicle '
                           '~180 deg in place and keep it still for 120 s to reach ~2.0 deg')


def test_no_advice_where_arw_limits_or_early():
    paper = AlignmentConfig(latitude_rad=L)
    P, sd = covariance_after(paper, 300.0)
    assert turn_advice.advise(P, 0.0, sd, paper) is None  # paper: 0.17 deg, floor 0.047
    tactical = AlignmentConfig(latitude_rad=L).with_sensor(imu_errors.grade('tactical'))
    P, _ = covariance_after(tactical, 20.0)
    assert turn_advice.advise(P, 0.0, math.radians(9.0), tactical) is None


def test_deferred_advice_is_the_advice_of_the_state_it_was_taken_from():
    config = AlignmentConfig(latitude_rad=L).with_sensor(imu_errors.grade('tactical'))
    P, sd = covariance_after(config, 300.0)

    class Filter:  # what TurnAdvisor reads of a FineAlignmentFilter
        heading_known, heading_ref_rad, heading_rad = True, None, np.array([0.0])

        def __init__(self):
            self.config, self.P = config, np.array([P])

        def heading_variance(self):
            return np.array([sd ** 2])

    fine_filter = Filter()
    advisor = turn_advice.TurnAdvisor(config)
    deferred = advisor.deferred(fine_filter, 0.0)
    assert advisor.deferred(fine_filter, 59.0) is deferred  # within the period: the same
    fine_filter.P[:] = 0.0  # the filter moves on in place; the advice keeps its state
    expected = turn_advice.advise(P, 0.0, sd, config)
    assert deferred() == expected and deferred() is deferred()
    solution_advice = turn_advice.TurnAdvisor(config).advice(Filter(), 0.0)
    assert solution_advice == expected

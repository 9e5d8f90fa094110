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
"""The noise-class table, its decision rule and the turn-on bias priors (ROS-free)."""

import dataclasses
import math

import pytest

from insalign_ros.core.nav import imu_errors, units
from insalign_ros.core.noise import classes as noise_classes
from insalign_ros.core.noise.classes import BOUNDARIES, classify, NOISE_CLASSES, priors

DSQH = units.DEG_PER_SQRT_HOUR


def test_the_classes_are_the_simulator_grades():
    assert sorted(NOISE_CLASSES) == ['mems', 'navigation', 'paper', 'tactical']
    assert set(NOISE_CLASSES) == set(imu_errors.GRADES)
    for name, noise_class in NOISE_CLASSES.items():
        assert noise_class.name == name
        assert noise_class.spec == imu_errors.GRADES[name]
        assert noise_class.source


def test_paper_class_is_table_1():
    paper = NOISE_CLASSES['paper']
    assert paper.gyro_arw == pytest.approx(0.01 * DSQH)
    assert paper.accel_vrw == pytest.approx(0.06 / 60.0)
    assert paper.gyro_bias_sd == pytest.approx(0.01 * math.pi / 180.0 / 3600.0)
    assert paper.accel_bias_sd == pytest.approx(100e-6 * 9.80665)
    assert 'Table 1' in paper.source


def test_the_class_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        NOISE_CLASSES['paper'].gyro_arw = 1.0


def test_boundaries_are_geometric_means_of_neighbours():
    names = [b[0] for b in BOUNDARIES] + [BOUNDARIES[-1][1]]
    assert names == ['navigation', 'paper', 'tactical', 'mems']
    for quiet, noisy, boundary in BOUNDARIES:
        assert boundary == pytest.approx(
            math.sqrt(NOISE_CLASSES[quiet].gyro_arw * NOISE_CLASSES[noisy].gyro_arw))
    # In datasheet units: 0.00447, 0.0354, 0.194 deg/sqrt(h).
    assert [b[2] / DSQH for b in BOUNDARIES] == pytest.approx(
        [math.sqrt(0.002 * 0.01), math.sqrt(0.01 * 0.125), math.sqrt(0.125 * 0.3)])


@pytest.mark.parametrize('name', sorted(NOISE_CLASSES))
def test_each_class_is_its_own_nearest(name):
    noise_class = NOISE_CLASSES[name]
    assert classify(noise_class.gyro_arw, noise_class.accel_vrw) is noise_class
    # 20 % either way (a fit uncertainty) does not move it.
    assert classify(noise_class.gyro_arw * 1.2).name == name
    assert classify(noise_class.gyro_arw / 1.2).name == name


def test_decision_at_the_boundaries():
    for quiet, noisy, boundary in BOUNDARIES:
        assert classify(boundary * 0.999).name == quiet
        assert classify(boundary * 1.001).name == noisy


def test_beyond_the_table():
    assert classify(100.0 * DSQH).name == 'mems'  # noisier than any class
    assert classify(0.84 * DSQH).name == 'mems'   # BMI088 datasheet density
    assert classify(1e-5 * DSQH).name == 'navigation'
    assert classify(0.0).name == 'navigation'


def test_accel_does_not_move_the_decision():
    tactical = NOISE_CLASSES['tactical']
    assert classify(tactical.gyro_arw, 1e-6).name == 'tactical'
    assert classify(tactical.gyro_arw, 1.0).name == 'tactical'


@pytest.mark.parametrize('bad', [-1e-6, math.nan, math.inf])
def test_classify_rejects_bad_figures(bad):
    with pytest.raises(ValueError, match='gyro_arw'):
        classify(bad)
    with pytest.raises(ValueError, match='accel_vrw'):
        classify(1e-5, bad)


def test_priors_state_the_assumption():
    tactical = priors(NOISE_CLASSES['tactical'])
    assert tactical['gyro_bias_sigma'] == pytest.approx(1.0 * units.DEG_PER_HOUR)
    assert tactical['gyro_bias_sigma_dph'] == pytest.approx(1.0)
    assert tactical['accel_bias_sigma'] == pytest.approx(1e-3 * units.G0)
    assert tactical['accel_bias_sigma_ug'] == pytest.approx(1000.0)
    assert tactical['noise_class'] == 'tactical'
    assert tactical['source'] == 'auto: tactical class'
    assert priors('mems')['gyro_bias_sigma_dph'] == pytest.approx(36.0)
    assert priors('paper')['accel_bias_sigma_ug'] == pytest.approx(100.0)
    with pytest.raises(ValueError, match='noise class must be one of'):
        priors('consumer')


def test_noisier_classes_have_larger_priors():
    ordered = [NOISE_CLASSES[n] for n in ('navigation', 'paper', 'tactical', 'mems')]
    sigmas = [c.gyro_bias_sd for c in ordered]
    assert sigmas == sorted(sigmas)
    assert noise_classes.NOISE_CLASSES is NOISE_CLASSES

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
The noise option of ``insalign align`` and ``fine_alignment``: auto, given, and what is said.

Auto is the default only with no grade and no figure; the JSON states what was identified and
what is assumed, and the issue's vibration bag aligns with no restart.
"""

import json

import pytest

from insalign_ros.cli.main import main
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.options import align as align_config
from insalign_ros.options import ConfigError


@pytest.mark.parametrize('values, auto', [
    ({}, True),
    ({'noise': 'auto'}, True),
    ({'noise': 'given'}, False),
    ({'grade': 'paper'}, False),
    ({'grade': 'mems'}, False),
    ({'gyro_arw_dpsh': 0.125}, False),
    ({'gyro_bias_sigma_dph': 1.0}, False),
])
def test_auto_only_without_grade_and_figures(values, auto):
    config = align_config.alignment_config(dict(values, latitude_deg=35.7))
    assert config.noise_auto is auto


def test_noise_given_without_figures_is_the_old_default():
    """Table 1 and eq. 35 (accelerometer bias 0.001 m/s^2), as before noise auto."""
    given = align_config.alignment_config({'latitude_deg': 35.7, 'noise': 'given'})
    old = AlignmentConfig(latitude_rad=given.latitude_rad)
    for name in ('accel_vrw', 'gyro_arw', 'accel_bias_sd', 'gyro_bias_sd'):
        assert getattr(given, name) == pytest.approx(getattr(old, name)), name


def test_bad_noise_mode_is_a_config_error():
    with pytest.raises(ConfigError, match='noise'):
        align_config.alignment_config({'latitude_deg': 35.7, 'noise': 'magic'})


def test_vibration_bag_json_states_identification_assumptions_and_warnings(tmp_path, capsys):
    bag = tmp_path / 'vib.mcap'
    assert main(['sim', '--output', str(bag), '--duration', '120', '--latitude-deg', '35.7',
                 '--grade', 'paper', '--vibration-accel-random-mps2', '0.2',
                 '--vibration-gyro-random-dps', '0.005', '--heading-deg', '30',
                 '--seed', '2']) == 0
    capsys.readouterr()
    assert main(['align', str(bag), '--latitude-deg', '35.7', '--json']) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary['noise_mode'] == 'auto' and summary['resets'] == 0
    assert summary['assumptions'] == {'gyro_bias_sigma_dph': pytest.approx(0.01),
                                      'accel_bias_sigma_ug': pytest.approx(100.0),
                                      'source': 'auto: paper class'}
    assert summary['noise_identified']['noise_class'] == 'paper'
    assert summary['noise_identified']['accel_vrw_mps_sqrth'] == pytest.approx(1.2, rel=0.05)
    assert any('beyond any IMU grade' in w for w in summary['warnings'])
    assert 'noise auto: paper class' in summary['message']
    assert summary['consistency']['state'] in ('ok', 'low')

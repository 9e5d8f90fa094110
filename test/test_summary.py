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
"""The typed alignment summary: its dict is the JSON of ``insalign align``, waiting is honest."""

import json
import math

import numpy as np

from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.alignment.solution import Phase, PHASE_ALIGNED, PHASE_WAITING_FOR_DATA
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import imu_errors
from insalign_ros.core.sim import imu_sim
from insalign_ros.node.live_alignment import LiveAlignment
from insalign_ros.reporting import report
from insalign_ros.reporting.summary import AlignmentSummary

L = math.radians(35.7)
JSON_KEYS = [
    'roll_deg', 'pitch_deg', 'heading_deg', 'roll_sigma_deg', 'pitch_sigma_deg',
    'heading_sigma_deg', 'orientation_enu_xyzw', 'orientation_covariance_enu', 'accel_bias_mps2',
    'accel_bias_sigma_mps2', 'gyro_bias_radps', 'gyro_bias_sigma_radps',
    'velocity_error_enu_mps', 'phase', 'phase_id', 'heading_aided', 'heading_observable',
    'stationary', 'last_nis', 'last_nis_dof', 'zero_rate', 'zero_rate_active',
    'zero_rate_sigma_urad', 'elapsed_s', 'samples', 'rejected_samples', 'stamp_ns', 'moving',
    'motion_events', 'motion_s', 'heading_floor_deg', 'tilt_floor_deg', 'noise_mode',
    'noise_identified', 'assumptions', 'noise_text', 'consistency', 'warnings', 'message',
    'earth_check', 'heading_bias_limited', 'turn_advice']


def test_phase_values_and_words():
    assert [int(p) for p in Phase] == [0, 1, 2, 3]
    assert PHASE_WAITING_FOR_DATA is Phase.WAITING_FOR_DATA and PHASE_ALIGNED == 3
    assert [p.word for p in Phase] == ['waiting_for_data', 'coarse', 'fine', 'aligned']


def test_summary_dict_has_the_json_keys_and_copies():
    spec = imu_errors.GRADES['paper']
    config = AlignmentConfig(latitude_rad=L).with_sensor(spec)
    data = imu_sim.simulate_static_imu(imu_sim.Site(L), np.radians([1.0, -2.0, 30.0]),
                                       config.coarse_duration_s + 3.0, 50.0, spec, 3)
    t_ns = 10 ** 18 + np.round(data.t_s * 1e9).astype(np.int64)
    solution = StaticAligner(config).add_samples(t_ns, data.f_b, data.omega_ib_b)[-1]
    summary = report.summary_of(solution, config)
    as_dict = summary.as_dict()
    assert list(as_dict) == JSON_KEYS
    assert as_dict == report.summarize(solution, config)
    assert as_dict['phase'] == summary.phase_name == Phase(solution.phase).word
    assert as_dict['phase_id'] == int(solution.phase) and type(as_dict['phase_id']) is int
    assert summary.message.startswith(summary.phase_name + ':')
    as_dict['warnings'].append('changed')
    as_dict['accel_bias_mps2'][0] = 1.0
    assert 'changed' not in summary.warnings and summary.accel_bias_mps2[0] != 1.0
    json.dumps(as_dict)


def test_waiting_summary_is_nan_and_says_why():
    live = LiveAlignment(AlignmentConfig(latitude_rad=L))
    waiting = live.current_summary()
    assert isinstance(waiting, AlignmentSummary)
    assert waiting.phase == Phase.WAITING_FOR_DATA and waiting.phase_name == 'waiting_for_data'
    assert waiting.message == 'waiting_for_data: waiting for IMU data'
    not_estimated = (waiting.roll_deg, waiting.heading_sigma_deg, *waiting.gyro_bias_radps)
    assert all(math.isnan(v) for v in not_estimated)
    assert waiting.stamp_ns is None and waiting.zero_rate_sigma_urad is None
    assert math.isfinite(waiting.heading_floor_deg) and waiting.warnings == []
    assert list(waiting.as_dict()) == JSON_KEYS

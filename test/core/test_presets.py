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
"""Presets of real parts and their real errors (issue 14, item 6)."""

import math

import numpy as np
import pytest
from scipy import signal

from insalign_ros.core.sim import imu_sim, presets, sensor_errors
from insalign_ros.core.studies import mismatch_study

DEG = math.pi / 180.0


def record(name, seed, duration_s=20.0, rate_hz=100.0):
    spec, real = presets.preset(name)
    data = imu_sim.simulate_static_imu(imu_sim.Site(0.6), np.radians([1.0, -2.0, 30.0]),
                                       duration_s, rate_hz, spec, seed)
    return data, real, sensor_errors.apply(real, data.t_s, data.f_b, data.omega_ib_b,
                                           np.random.default_rng(seed))


@pytest.mark.parametrize('name', sorted(presets.PRESETS))
def test_every_preset_is_valid_and_in_the_mismatch_study(name):
    spec, real = presets.preset(name)
    spec.validate()
    assert f'preset {name}' in mismatch_study.ALL_CASES


def test_consumer_preset_has_deg_per_s_offsets_and_percent_norm_errors():
    offsets, norms = [], []
    for seed in range(40):
        data, _, (_, f_b, w_b) = record('xsens-dot', seed, 2.0)
        offsets.append((w_b - data.omega_ib_b).mean(axis=0))
        norms.append(np.linalg.norm(f_b.mean(axis=0)) / np.linalg.norm(data.f_b.mean(axis=0)))
    # 1.5 deg/s per axis and 1.5 % scale (chi-square 120 / 40 dof bands, 99.9 %).
    assert 1.2 * DEG < np.sqrt(np.mean(np.square(offsets))) < 1.9 * DEG
    assert 0.008 < np.std(norms) < 0.025


def test_industrial_preset_is_quantized_to_its_lsb():
    _, real, (_, f_b, w_b) = record('adis16405', 1)
    steps = w_b / real.gyro_lsb_radps
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)
    assert np.unique(np.round(steps[:, 0])).size > 10  # noise spans many LSBs
    accel_steps = f_b / real.accel_lsb_mps2
    np.testing.assert_allclose(accel_steps, np.round(accel_steps), atol=1e-9)


def test_vibration_line_at_a_non_integer_frequency():
    data, real, (_, f_b, _) = record('hg4930', 2, 40.0)
    freq, psd = signal.welch(f_b[:, 0] - data.f_b[:, 0], fs=100.0, nperseg=1024)
    assert freq[np.argmax(psd)] == pytest.approx(17.3, abs=0.1)


def test_time_tag_jitter_over_a_regular_clock():
    _, real, (jitter, _, _) = record('xsens-dot', 3)
    assert np.std(jitter) == pytest.approx(real.stamp_jitter_s, rel=0.1)


@pytest.mark.parametrize('name', ['xsens-dot', 'adis16405', 'hg4930'])
def test_a_stream_of_blocks_is_the_record_at_once(name):
    """Stream block by block: RealErrorModel gives what apply() gives at once, bit for bit."""
    data, real, (jitter, f_b, w_b) = record(name, 6, 12.0)
    model = sensor_errors.RealErrorModel(real, np.random.default_rng(6))
    parts = [model.apply(data.t_s[lo:hi], data.f_b[lo:hi], data.omega_ib_b[lo:hi])
             for lo, hi in ((0, 317), (317, 318), (318, 1200))]
    for k, whole in enumerate((jitter, f_b, w_b)):
        assert np.concatenate([p[k] for p in parts]).tobytes() == whole.tobytes()


def test_real_imu_simulator_adds_the_part_to_the_grade():
    from insalign_ros.core.sim.real_imu import RealImuSimulator
    spec, real = presets.preset('xsens-dot')
    site, rph = imu_sim.Site(0.6), np.radians([1.0, -2.0, 30.0])
    plain = imu_sim.StaticImuSimulator(site, rph, 120.0, spec, 3).next_block(600)
    sim = RealImuSimulator(imu_sim.StaticImuSimulator(site, rph, 120.0, spec, 3), real, 9)
    first, second = sim.next_block(250), sim.next_block(350)
    model = sensor_errors.RealErrorModel(real, np.random.default_rng(9))
    jitter, f_b, w_b = model.apply(plain.t_s, plain.f_b, plain.omega_ib_b)
    np.testing.assert_array_equal(np.concatenate([first.f_b, second.f_b]), f_b)
    np.testing.assert_array_equal(np.concatenate([first.omega_ib_b, second.omega_ib_b]), w_b)
    np.testing.assert_array_equal(
        np.concatenate([first.stamp_offset_s, second.stamp_offset_s]), jitter)
    # Truth: the grade's biases plus the part's offsets and warm-up (decaying from t = 0).
    expected = plain.gyro_bias_b + model.gyro_offset_b + model.warmup_b(plain.t_s)
    np.testing.assert_allclose(np.concatenate([first.gyro_bias_b, second.gyro_bias_b]),
                               expected, rtol=0, atol=1e-18)
    np.testing.assert_allclose(sim.gyro_turn_on_bias_b,
                               sim._simulator.gyro_turn_on_bias_b + model.gyro_offset_b)
    assert sim.samples_done == 600 and sim.rate_hz == 120.0  # the wrapped simulator's
    with pytest.raises(ValueError, match='one run'):
        RealImuSimulator(imu_sim.StaticImuSimulator(site, rph, 120.0, spec, 3, runs=2), real, 9)


_PESSIMISTIC = pytest.mark.xfail(strict=True, reason=(
    'uncalibrated part (its gyro offset removed): the tilt sigma assumes horizontal '
    'accelerometer errors of at least 15 mg and as large as |f| - g (issue 14, item 3; '
    "rest_evidence.UNCALIBRATED_ACCEL_SD), larger than the preset's, so RMS(error/sigma) is "
    'below the band (50 single runs of 600 s: xsens-dot 0.72/0.61, adis16405 0.53/0.45); '
    'without the floor xsens-dot was overconfident (1.95, max 4.8); docs/real_imus.md'))


# hg4930 is met since the window's heading carries its covariance with the gyro bias
# (fine_start.correlate_window_heading): heading RMS(error/sigma) 1.37 -> 1.04.
_NOT_MET = {  # issue 14, item 6: measured (50 runs of 600 s, seed 1), open
    'preset adis16470': ('tilt RMS(error/sigma) 0.15/0.18, max 1.0: pessimistic, its 0.1 deg/s '
                         'gyro offset is removed, so the accelerometers are taken as '
                         'uncalibrated (15 mg) where the part has 2 mg'),
    # With the spectral floor: navigation class, ARW 0.0020 (before: paper, 0.0221); tilt 0.86,
    # 0.81, heading 0.74: the class's gyro bias prior 0.0054 deg/h against the preset's 0.0036.
    # Rocking 0.01 deg RMS since: 0.86, 0.82, 0.73.
    'preset rlg-nav': 'heading RMS(error/sigma) 0.73 (pessimistic): class prior 0.0054 deg/h',
}


def _marks(case):
    if case in ('preset xsens-dot', 'preset adis16405'):
        return [_PESSIMISTIC]
    if case in _NOT_MET:
        return [pytest.mark.xfail(strict=True, reason=f'not met yet: {_NOT_MET[case]}; '
                                  'docs/real_imus.md')]
    return []


@pytest.mark.slow
@pytest.mark.parametrize('case', [pytest.param(c, marks=_marks(c))
                                  for c in mismatch_study.PRESET_CASES])
def test_preset_mismatch_monte_carlo(case):
    """Run 50 runs of 600 s per preset, no grade given: 95 % band, <= 4 sigma, no restart."""
    result = mismatch_study.run_case(case, runs=50, duration_s=600.0, seed=1)
    tested = 3 if result.heading_known else 2
    low, high = result.band
    assert result.resets == 0, result
    assert np.all((result.rms_ratio[:tested] >= low) & (result.rms_ratio[:tested] <= high))
    assert np.all(result.max_ratio[:tested] <= 4.0), result


def test_vehicle_presets_rock_and_bench_presets_do_not():
    from insalign_ros.options.sim import SimConfig
    for name in presets.PRESETS:
        environment = presets.disturbances(name, seed=3)
        assert environment.rocking_seed == 3
        assert environment.moves_attitude == (name in ('stim300', 'rlg-nav')), name
    config = SimConfig('cli', preset='rlg-nav', seed=8)
    rocking = config.disturbances()
    assert rocking.rocking_seed == 8 and np.allclose(rocking.rocking_sd_rad,
                                                     np.radians([0.01, 0.01, 0.003]))
    assert not SimConfig('cli', preset='xsens-dot').disturbances().moves_attitude
    with pytest.raises(ValueError, match='preset'):
        presets.disturbances('bmi088')

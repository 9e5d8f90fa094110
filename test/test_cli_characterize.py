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
"""``insalign characterize``: figures, files and errors, end to end from simulated bags."""

import json
import math

import pytest
import yaml

from insalign_ros.cli.characterize import OUTPUT_FILES
from insalign_ros.cli.main import main
from insalign_ros.core.nav import imu_errors, units
from insalign_ros.core.noise import classes as noise_classes
from insalign_ros.node import params as node_params

KALIBR_KEYS = {'accelerometer_noise_density', 'accelerometer_random_walk',
               'gyroscope_noise_density', 'gyroscope_random_walk', 'rostopic', 'update_rate'}


def simulate(path, duration=600, **options):
    argv = ['sim', '--output', str(path), '--duration-s', str(duration)]
    for key, value in options.items():
        argv += ['--' + key.replace('_', '-'), str(value)]
    assert main(argv) == 0
    return path


def characterize(capsys, bag, out_dir, *argv, code=0):
    capsys.readouterr()
    result = main(['characterize', str(bag), '--output-dir', str(out_dir), *map(str, argv)])
    out = capsys.readouterr()
    assert result == code, out.err
    return out


@pytest.fixture(scope='module')
def mems_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('characterize') / 'mems.mcap'
    return simulate(path, grade='mems', seed=31, roll_deg=1.0, pitch_deg=-2.0)


@pytest.fixture(scope='module')
def mems_result(mems_bag, tmp_path_factory):
    out_dir = tmp_path_factory.mktemp('mems_out')
    code = main(['characterize', str(mems_bag), '--output-dir', str(out_dir), '--json'])
    assert code == 0
    return out_dir


def _json(capsys, bag, out_dir, *argv):
    out = characterize(capsys, bag, out_dir, '--json', *argv)
    assert out.err == ''  # no progress bar, no warning
    return json.loads(out.out.strip().splitlines()[-1])


def test_json_figures_of_a_mems_imu(mems_bag, tmp_path, capsys):
    result = _json(capsys, mems_bag, tmp_path)
    spec = imu_errors.GRADES['mems']
    assert result['topic'] == '/imu/data_raw' and result['samples'] == 60000
    assert result['rate_hz'] == pytest.approx(100.0)
    for sensor, density in (('gyro', spec.gyro_arw), ('accel', spec.accel_vrw)):
        assert set(result[sensor]) == {'x', 'y', 'z'}
        for axis in result[sensor].values():
            assert axis['white_noise'] == pytest.approx(density, rel=0.05)
            assert axis['white_noise_sigma'] < 0.02 * density
            # 600 clusters at 1 s: 2.9 % 1-sigma, so 5 % is not a bound for it; 3 sigma is.
            assert abs(axis['density_at_filter_period'] - density) \
                < 3.0 * axis['density_at_filter_period_sigma']
    assert result['noise_class'] == 'mems'
    assert result['assumptions']['source'] == 'auto: mems class'
    assert result['assumptions']['gyro_bias_sigma_dph'] == pytest.approx(36.0)
    assert result['units']['gyro']['white_noise'] == 'rad/sqrt(s)'
    assert set(result['files']) == set(OUTPUT_FILES)


def test_the_kalibr_file_reads_back_in_kalibr_units(mems_result):
    kalibr = yaml.safe_load((mems_result / OUTPUT_FILES['kalibr']).read_text())
    assert set(kalibr) == KALIBR_KEYS
    spec = imu_errors.GRADES['mems']
    # Continuous-time densities: m/s^2/sqrt(Hz) = m/s/sqrt(s), rad/s/sqrt(Hz) = rad/sqrt(s).
    assert kalibr['accelerometer_noise_density'] == pytest.approx(spec.accel_vrw, rel=0.05)
    assert kalibr['gyroscope_noise_density'] == pytest.approx(spec.gyro_arw, rel=0.05)
    assert kalibr['gyroscope_noise_density'] == pytest.approx(0.3 * units.DEG_PER_SQRT_HOUR,
                                                              rel=0.05)
    for key in ('accelerometer_random_walk', 'gyroscope_random_walk'):
        assert isinstance(kalibr[key], float) and 0.0 < kalibr[key] < 1.0
    # The gyro's Gauss-Markov bias (5 deg/h, 300 s) is a walk of s sqrt(2/T) for tau << T:
    # what the file holds is of that size (a 2-sigma bound if no +1/2 region is read).
    walk = spec.gyro_bias_instability * math.sqrt(2.0 / spec.bias_correlation_time_s)
    assert 0.1 * walk < kalibr['gyroscope_random_walk'] < 10.0 * walk
    assert kalibr['rostopic'] == '/imu/data_raw'
    assert kalibr['update_rate'] == 100.0


def test_the_parameter_file_holds_only_node_parameters(mems_result):
    text = (mems_result / OUTPUT_FILES['params']).read_text()
    params = yaml.safe_load(text)['fine_alignment']['ros__parameters']
    declared = {option.name for option in node_params.ALL_OPTIONS}
    assert set(params) <= declared
    assert params['grade'] == ''
    # The worst of three axes at the filter period (2.9 % 1-sigma each on 600 s).
    assert params['gyro_arw_dpsh'] == pytest.approx(0.3, rel=0.1)
    assert params['accel_vrw_mps_sqrth'] == pytest.approx(0.1, rel=0.1)
    mems = noise_classes.NOISE_CLASSES['mems']
    assert params['gyro_bias_sigma_dph'] == pytest.approx(mems.gyro_bias_sd / units.DEG_PER_HOUR)
    assert params['accel_bias_sigma_ug'] == pytest.approx(mems.accel_bias_sd / units.MICRO_G)
    # The node accepts them as a whole configuration (latitude comes on the command line).
    settings = node_params.check({**params, 'latitude_deg': 45.0})
    assert settings.config.gyro_arw == pytest.approx(0.3 * units.DEG_PER_SQRT_HOUR, rel=0.1)
    assert settings.config.gyro_bias_sd == pytest.approx(mems.gyro_bias_sd)
    assert 'assumed priors of the\n# "mems" noise class' in text


def test_rclpy_reads_the_parameter_file(mems_result):
    from rclpy.parameter import parameter_dict_from_yaml_file
    params = parameter_dict_from_yaml_file(str(mems_result / OUTPUT_FILES['params']),
                                           target_nodes=['fine_alignment'])
    assert params['gyro_arw_dpsh'].value.double_value == pytest.approx(0.3, rel=0.1)
    assert params['grade'].value.string_value == ''


def test_the_figure_is_a_png(mems_result):
    data = (mems_result / OUTPUT_FILES['figure']).read_bytes()
    assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 20_000


def test_table_output(mems_bag, tmp_path, capsys):
    out = characterize(capsys, mems_bag, tmp_path).out
    assert 'white noise (-1/2 at 1 s)' in out and 'deg/sqrt(h)' in out
    assert 'noise class  mems' in out
    assert 'assumed turn-on biases (not identifiable at rest): gyro 36 deg/h' in out
    assert out.count(str(tmp_path)) == 3


# --- errors: one clear line each ---------------------------------------------------------

def _one_error_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('insalign characterize: error: '), err
    return err[0]


def test_missing_topic(mems_bag, tmp_path, capsys):
    assert main(['characterize', str(mems_bag), '-o', str(tmp_path), '--topic', '/nope']) == 1
    line = _one_error_line(capsys)
    assert "'/nope'" in line and '/imu/data_raw' in line


def test_too_short_bag_says_how_long_is_needed(tmp_path, capsys):
    bag = simulate(tmp_path / 'short.mcap', duration=30)
    assert main(['characterize', str(bag), '-o', str(tmp_path)]) == 1
    line = _one_error_line(capsys)
    assert 'lasts 30.0 s' in line and 'at least 60 s' in line


def test_corrupt_and_missing_bags(tmp_path, capsys):
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(b'this is not an mcap file at all' * 10)
    assert main(['characterize', str(bad), '-o', str(tmp_path)]) == 1
    _one_error_line(capsys)
    assert main(['characterize', str(tmp_path / 'missing.mcap'), '-o', str(tmp_path)]) == 1
    _one_error_line(capsys)


def test_truncated_bag_is_characterized_up_to_the_cut(mems_bag, tmp_path, capsys):
    data = mems_bag.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:len(data) // 2])
    assert main(['characterize', str(cut), '-o', str(tmp_path), '--json']) == 0
    out = capsys.readouterr()
    assert 'warning' in out.err
    result = json.loads(out.out.strip().splitlines()[-1])
    assert result['truncated'] is True and 20000 < result['samples'] < 40000


def test_outputs_are_not_overwritten_unless_asked(mems_bag, tmp_path, capsys):
    (tmp_path / OUTPUT_FILES['kalibr']).write_text('mine\n')
    assert main(['characterize', str(mems_bag), '-o', str(tmp_path)]) == 2
    assert 'pass --overwrite' in _one_error_line(capsys)
    assert (tmp_path / OUTPUT_FILES['kalibr']).read_text() == 'mine\n'
    assert main(['characterize', str(mems_bag), '-o', str(tmp_path), '--overwrite']) == 0


@pytest.mark.parametrize('argv, text', [
    (['--output-dir', '/nonexistent/dir'], 'is not a directory'),
    (['--filter-period-s', '0'], '--filter-period-s must be positive'),
    (['--filter-period-s', '400'], 'filter_period_s'),
])
def test_bad_options(mems_bag, tmp_path, capsys, argv, text):
    argv = ['-o', str(tmp_path)] + argv if '--output-dir' not in argv else argv
    code = main(['characterize', str(mems_bag), *argv])
    assert code in (1, 2)
    assert text in _one_error_line(capsys)


@pytest.mark.slow
def test_three_hour_tactical_bag(tmp_path, capsys):
    from insalign_ros.core.noise import allan, allan_theory
    bag = simulate(tmp_path / 'tactical3h.mcap', duration=10800, grade='tactical', seed=32)
    result = _json(capsys, bag, tmp_path)
    spec = imu_errors.GRADES['tactical']
    tau_s = allan.cluster_sizes(result['samples'], 100.0) / 100.0
    assert result['noise_class'] == 'tactical'
    for sensor, white, gm in (('gyro', spec.gyro_arw, spec.gyro_bias_instability),
                              ('accel', spec.accel_vrw, spec.accel_bias_instability)):
        reference = allan_theory.bias_instability_reference(
            white, gm, spec.bias_correlation_time_s, tau_s)
        for axis in result[sensor].values():
            assert axis['white_noise'] == pytest.approx(white, rel=0.05)
            if sensor == 'accel':  # floor near 150 s: read within 30 %
                assert axis['bias_instability_resolved']
                assert axis['bias_instability'] == pytest.approx(reference, rel=0.3)
            else:  # floor beyond 1800 s: a bound that does not claim less than is there
                assert axis['bias_instability'] >= 0.7 * reference

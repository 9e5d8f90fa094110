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
"""``insalign sim --preset``: a real part's bag, and what ``insalign align`` makes of it."""

import json

import numpy as np
import pytest

from insalign_ros.bag.reader import read_imu
from insalign_ros.cli.main import main
from insalign_ros.core.sim import presets

pytest.importorskip('rclpy')


def simulate(path, *options):
    assert main(['sim', '--output', str(path), '--latitude-deg', '32.8', '--roll-deg', '1.5',
                 '--pitch-deg', '-2', '--heading-deg', '40', *options]) == 0
    return path


def test_consumer_part_bag_aligns_with_its_offset_and_norm_error_named(tmp_path, capsys):
    """An Xsens DOT-like bag: offsets of deg/s, |f| percents off g, jittered stamps."""
    path = simulate(tmp_path / 'dot.mcap', '--preset', 'xsens-dot', '--duration', '60',
                    '--rate', '120', '--seed', '4')
    assert 'preset xsens-dot' in capsys.readouterr().out
    data, _ = read_imu(path)
    dt = np.diff(data['stamp_ns']) * 1e-9
    assert np.all(dt > 0.0) and 0.1e-3 < np.std(dt) < 0.5e-3  # 0.2 ms jitter, twice per step
    # rad/s: a MEMS offset (1.5 deg/s per axis), 0.01 rad/s at least for this seed
    assert np.linalg.norm(data['angular_velocity'].mean(axis=0)) > 0.01
    code = main(['align', str(path), '--latitude-deg', '32.8', '--json'])
    out = capsys.readouterr()
    assert code == 0, out.err
    result = json.loads(out.out.strip().splitlines()[-1])
    assert result['resets'] == 0 and not result['heading_observable']
    warnings = ' '.join(result['warnings'])
    assert 'uncalibrated gyro offset' in warnings and 'mean specific force' in warnings
    for angle, truth in (('roll', 1.5), ('pitch', -2.0)):
        assert abs(result[f'{angle}_deg'] - truth) < 3.0 * result[f'{angle}_sigma_deg'], result


def test_industrial_part_bag_is_quantized_and_its_truth_names_the_part(tmp_path):
    path = simulate(tmp_path / 'adis.mcap', '--preset', 'adis16405', '--duration', '5',
                    '--seed', '2')
    spec, real = presets.PRESETS['adis16405']
    data, _ = read_imu(path)
    steps = data['angular_velocity'] / real.gyro_lsb_radps
    np.testing.assert_allclose(steps, np.round(steps), rtol=0, atol=1e-6)
    assert np.unique(np.round(steps[:, 0])).size > 5
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    import pathlib
    with AnyReader([pathlib.Path(path)],
                   default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        (connection,) = [c for c in reader.connections if c.topic == '/imu/truth/config']
        _, _, raw = next(reader.messages([connection]))
        truth = json.loads(reader.deserialize(raw, connection.msgtype).data)
    assert truth['preset'] == 'adis16405'
    offsets = np.array(truth['real_errors']['gyro_offset_frd_radps'])
    # The truth turn-on bias (FLU) holds the part's offset (0.35 deg/s per axis) beside the
    # grade's turn-on bias (36 deg/h).
    turn_on = np.array(truth['turn_on_bias_flu']['gyro_radps'])
    assert np.abs(offsets).max() > 0.1 * real.gyro_offset_sd_radps
    np.testing.assert_allclose(np.abs(turn_on), np.abs(offsets), rtol=0,
                               atol=4.0 * spec.gyro_bias_sd)


def test_unknown_preset_is_one_error_line(tmp_path, capsys):
    assert main(['sim', '--output', str(tmp_path / 'x.mcap'), '--preset', 'bmi088']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and '--preset' in err[0] and 'xsens-dot' in err[0]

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
"""Tests of ``insalign info``."""

import numpy as np

from insalign_ros.bag import BagWriter, encode_imu_array
from insalign_ros.cli import info
from insalign_ros.cli.main import main

T0 = 1_700_000_000_000_000_000


def _bag(path, n=250):
    stamps = T0 + np.arange(n, dtype=np.int64) * 10_000_000
    with BagWriter(path, flush_period_s=None, chunk_size=16_384) as bag:
        bag.add_topic('/imu/data_raw', 'sensor_msgs/msg/Imu', 'sensor_data')
        bag.add_topic('/chatter', 'std_msgs/msg/String')
        bag.write_many('/imu/data_raw', encode_imu_array(stamps, 'imu', gyro=[0, 0, 0],
                                                         accel=[0, 0, 9.8]), stamps)
        bag.write('/chatter', b'\x00\x01\x00\x00\x03\x00\x00\x00hi\x00', T0)
    return path


def test_info_prints_like_ros2_bag_info(tmp_path, capsys):
    path = _bag(tmp_path / 'run.mcap')
    assert main(['info', str(path)]) == 0
    out, err = capsys.readouterr()
    assert err == ''
    lines = out.splitlines()
    assert 'Files:             run.mcap' in lines
    assert 'Storage id:        mcap' in lines
    assert 'ROS Distro:        jazzy' in lines
    assert 'Duration:          2.490000000s' in lines
    assert 'Messages:          251' in lines
    assert any(line.startswith('Start:') and '(1700000000.000000000)' in line for line in lines)
    assert ('Topic information: Topic: /imu/data_raw | Type: sensor_msgs/msg/Imu | Count: 250 | '
            'Serialization Format: cdr') in lines
    assert ('                   Topic: /chatter | Type: std_msgs/msg/String | Count: 1 | '
            'Serialization Format: cdr') in lines


def test_info_on_truncated_and_bad_files(tmp_path, capsys):
    path = _bag(tmp_path / 'run.mcap')
    data = path.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:len(data) // 2])
    assert main(['info', str(cut)]) == 0
    out, err = capsys.readouterr()
    assert 'Topic information: Topic: /imu/data_raw' in out
    assert err.count('\n') == 1 and 'truncated' in err
    garbage = tmp_path / 'garbage.mcap'
    garbage.write_bytes(b'\x00' * 100)
    assert main(['info', str(garbage)]) == 1
    out, err = capsys.readouterr()
    assert out == '' and err.count('\n') == 1 and 'not an MCAP file' in err
    assert main(['info', str(tmp_path / 'missing.mcap')]) == 1
    assert capsys.readouterr().err.startswith('insalign info: cannot read bag')


def test_format_size():
    assert info.format_size(532) == '532 B'
    assert info.format_size(1536) == '1.5 KiB'
    assert info.format_size(5 * 1024**3) == '5.0 GiB'

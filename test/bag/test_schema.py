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
"""Tests of insalign_ros.bag.schema: ros2msg texts as rosbag2 builds them, and type hashes."""

import json
import os
import sys

import pytest

from insalign_ros.bag import schema

DELIM = '\n' + '=' * 80 + '\nMSG: '
TYPES = (
    'sensor_msgs/msg/Imu',
    'geometry_msgs/msg/PoseWithCovarianceStamped',
    'diagnostic_msgs/msg/DiagnosticArray',
    'rosgraph_msgs/msg/Clock',
    'geometry_msgs/msg/QuaternionStamped',
    'std_msgs/msg/String',
)


def _share(package):
    return os.path.join(sys.prefix, 'share', package)


def _msg_text(type_name):
    package, namespace, name = type_name.split('/')
    with open(os.path.join(_share(package), namespace, name + '.msg'), encoding='utf-8') as f:
        return f.read()


def test_imu_definition_matches_rosbag2():
    text = schema.message_definition('sensor_msgs/msg/Imu')
    assert len(text) == 2756
    assert text.startswith(_msg_text('sensor_msgs/msg/Imu'))
    headers = [line for line in text.split('\n') if line.startswith('MSG: ')]
    assert headers == ['MSG: geometry_msgs/Quaternion', 'MSG: geometry_msgs/Vector3',
                       'MSG: std_msgs/Header', 'MSG: builtin_interfaces/Time']
    assert DELIM + 'geometry_msgs/Quaternion\n' + _msg_text('geometry_msgs/msg/Quaternion') \
        in text
    assert schema.message_definition('sensor_msgs/Imu') == text


@pytest.mark.parametrize('type_name', TYPES)
def test_definitions_are_complete_and_parse(type_name):
    rosbags_typesys = pytest.importorskip('rosbags.typesys')
    text = schema.message_definition(type_name)
    parts = text.split(DELIM)
    assert parts[0] == _msg_text(type_name)
    names = [part.split('\n', 1)[0] for part in parts[1:]]
    assert len(names) == len(set(names))
    for name, part in zip(names, parts[1:]):
        package, short = name.split('/')
        assert part.split('\n', 1)[1] == _msg_text(f'{package}/msg/{short}')
    types = rosbags_typesys.get_types_from_msg(text, type_name)
    assert type_name in types
    assert schema.message_definition_with_encoding(type_name)[0] == 'ros2msg'


@pytest.mark.parametrize('type_name', TYPES)
def test_type_hash_from_json(type_name):
    package, namespace, name = type_name.split('/')
    with open(os.path.join(_share(package), namespace, name + '.json'), encoding='utf-8') as f:
        expected = json.load(f)['type_hashes'][0]['hash_string']
    assert schema.type_hash(type_name) == expected
    assert expected.startswith('RIHS01_') and len(expected) == 7 + 64


def test_custom_interface_once_installed():
    type_name = 'insalign_interfaces/msg/AlignmentStatus'
    if not os.path.isfile(os.path.join(_share('insalign_interfaces'), 'msg',
                                       'AlignmentStatus.msg')):
        pytest.skip('insalign_interfaces is not installed in this prefix')
    text = schema.message_definition(type_name)
    assert text.startswith(_msg_text(type_name))
    assert 'MSG: std_msgs/Header' in text
    assert schema.type_hash(type_name).startswith('RIHS01_')


def test_bad_and_missing_types():
    with pytest.raises(ValueError, match='`type_name`'):
        schema.message_definition('not a type')
    with pytest.raises(ValueError, match='`type_name`'):
        schema.message_definition(42)
    with pytest.raises(schema.DefinitionNotFoundError):
        schema.message_definition('no_such_pkg_xyz/msg/Thing')
    with pytest.raises(schema.DefinitionNotFoundError):
        schema.message_definition('std_msgs/msg/NoSuchMessage')
    with pytest.raises(schema.DefinitionNotFoundError):
        schema.type_hash('std_msgs/msg/NoSuchMessage')


def test_ament_prefix_path_defaults_to_sys_prefix(monkeypatch):
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    assert schema.ensure_ament_prefix_path() == sys.prefix
    assert os.environ['AMENT_PREFIX_PATH'] == sys.prefix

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
"""The test suite's Fast DDS profile (test/fastdds_tests.xml) is valid and the one in use."""

import os
import pathlib
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

import pytest

pytest.importorskip('rclpy')

PROFILES = str(pathlib.Path(__file__).resolve().parents[1] / 'fastdds_tests.xml')
NS = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def test_participants_announce_every_quarter_second():
    root = ElementTree.parse(PROFILES).getroot()
    (participant,) = root.findall('f:participant', NS)
    assert participant.get('is_default_profile') == 'true'
    lease = participant.find('f:rtps/f:builtin/f:discovery_config/f:leaseAnnouncement', NS)
    seconds = int(lease.find('f:sec', NS).text) + int(lease.find('f:nanosec', NS).text) * 1e-9
    assert seconds == 0.25


def test_a_node_loads_it_without_an_error(tmp_path):
    if os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] != PROFILES:
        pytest.skip('the caller set its own FASTRTPS_DEFAULT_PROFILES_FILE')
    code = ('import rclpy; rclpy.init(); node = rclpy.create_node("profile_check"); '
            'node.destroy_node(); rclpy.shutdown(); print("ok")')
    broken = tmp_path / 'broken.xml'
    broken.write_text('<profiles><participant>')  # what a broken file gives: Fast DDS says so
    bad = dict(os.environ, FASTRTPS_DEFAULT_PROFILES_FILE=str(broken))
    runs = [subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                           text=True, timeout=60) for env in (os.environ, bad)]
    good, broken_out = (run.stdout + run.stderr for run in runs)
    assert good.strip() == 'ok', good  # Fast DDS logs a profile it cannot load to stdout:
    assert 'XML' in broken_out and 'loadXMLFile' in broken_out, broken_out

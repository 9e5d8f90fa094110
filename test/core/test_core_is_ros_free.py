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
"""The alignment core imports without ROS: no rclpy, no message packages."""

import json
import pathlib
import re
import subprocess
import sys

import insalign_ros.core

CORE_DIR = pathlib.Path(insalign_ros.core.__file__).parent
MODULES = sorted('.'.join(p.relative_to(CORE_DIR).with_suffix('').parts)
                 for p in CORE_DIR.rglob('*.py') if p.stem != '__init__')
"""Every core module, dotted below ``insalign_ros.core`` (``nav.earth``, ``config``, ...)."""
EXPECTED = {'alignment.aligner', 'alignment.coarse', 'config', 'nav.earth', 'nav.error_model',
            'ekf.fine_filter', 'nav.frames', 'nav.imu_errors', 'sim.imu_sim',
            'alignment.input_gate', 'nav.kalman', 'nav.observability', 'alignment.solution',
            'nav.strapdown', 'nav.units'}

_PROBE = ('import importlib, json, sys\n'
          'for name in {modules!r}:\n'
          "    importlib.import_module('insalign_ros.core.' + name)\n"
          'print(json.dumps(sorted(sys.modules)))\n')


def test_every_expected_module_exists():
    assert EXPECTED <= set(MODULES)


def test_importing_every_core_module_loads_no_ros():
    out = subprocess.run([sys.executable, '-c', _PROBE.format(modules=MODULES)],
                         capture_output=True, text=True, timeout=120, check=True)
    loaded = set(json.loads(out.stdout.strip().splitlines()[-1]))
    assert {'insalign_ros.core.' + m for m in MODULES} <= loaded
    ros = sorted(m for m in loaded
                 if m == 'rclpy' or m.startswith('rclpy.') or m.split('.')[0].endswith('_msgs')
                 or m.split('.')[0] in ('rosidl_runtime_py', 'rosbag2_py', 'rcl_interfaces'))
    assert ros == []
    # The core needs only numpy, scipy and the standard library (plus itself).
    assert 'numpy' in loaded and 'scipy' in loaded


def test_no_ros_import_in_core_sources():
    pattern = re.compile(r'^\s*(import|from)\s+(rclpy|\w+_msgs|rosidl\w*|rcl_interfaces)\b',
                         re.MULTILINE)
    offenders = []
    for path in sorted(CORE_DIR.rglob('*.py')):
        text = path.read_text()
        if 'import rclpy' in text or pattern.search(text):
            offenders.append(path.name)
    assert offenders == []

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
"""SIGINT stops a node as SIGTERM does: the context shuts down, no KeyboardInterrupt anywhere."""

import json
import pathlib
import subprocess
import sys

import pytest

pytest.importorskip('rclpy')

ROOT = pathlib.Path(__file__).resolve().parents[2]

_PROBE = """
import json, os, signal, sys, time
import rclpy
from insalign_ros.node import support
seen = {}
def spin(node):
    try:  # a callback's body: a KeyboardInterrupt at its entry would escape its own try
        os.kill(os.getpid(), getattr(signal, sys.argv[1]))
        deadline = time.monotonic() + 10.0  # rclpy's signal thread shuts the context down
        while rclpy.ok() and time.monotonic() < deadline:
            time.sleep(0.01)
        seen['interrupted'] = False
    except KeyboardInterrupt:
        seen['interrupted'] = True
    seen['context_ok'] = rclpy.ok()
code = support.run_node([], lambda: rclpy.create_node('signal_probe'), spin)
print(json.dumps({'code': code, **seen}))
"""


@pytest.mark.parametrize('sig', ['SIGINT', 'SIGTERM'])
def test_a_signal_shuts_the_context_down_without_keyboard_interrupt(sig):
    # Under load a SIGINT once landed at the entry of the IMU callback: the KeyboardInterrupt
    # escaped into the executor, which logged it as FATAL through a rosout already gone.
    done = subprocess.run([sys.executable, '-c', _PROBE, sig], cwd=ROOT, capture_output=True,
                          text=True, timeout=60, check=True)
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result == {'code': 0, 'interrupted': False, 'context_ok': False}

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
"""The one bootstrap: the node package and ``insalign montecarlo`` run OpenBLAS single-threaded."""

import os
import subprocess
import sys

import pytest

PRELUDE = 'import importlib.abc\nimport os\nimport sys\n'
NODE = 'import insalign_ros.node\n'
REPORT = 'print(os.environ.get("OPENBLAS_NUM_THREADS"), "numpy" in sys.modules, flush=True)\n'
# insalign montecarlo, stopped with the report where it imports the study (before numpy)
STUDY = ('class Stop(importlib.abc.MetaPathFinder):\n'
         '    def find_spec(self, name, path, target=None):\n'
         '        if name == "insalign_ros.core.studies.montecarlo":\n'
         '            ' + REPORT +
         '            os._exit(0)\n'
         'sys.meta_path.insert(0, Stop())\n'
         'from insalign_ros.cli.main import main\n'
         'main(["montecarlo", "--quiet"])\n')


def _run(code, threads=None):
    env = {k: v for k, v in os.environ.items() if k != 'OPENBLAS_NUM_THREADS'}
    if threads is not None:
        env['OPENBLAS_NUM_THREADS'] = threads
    out = subprocess.run([sys.executable, '-c', PRELUDE + code + REPORT], env=env,
                         capture_output=True, text=True, timeout=120, check=True).stdout
    return out.strip().splitlines()[-1]


@pytest.mark.parametrize('entry', [NODE, STUDY], ids=['node', 'montecarlo'])
def test_entry_points_limit_blas_threads_before_numpy(entry):
    assert _run(entry) == '1 False'


def test_the_environment_wins():
    assert _run(NODE, threads='2') == '2 False'


def test_no_op_once_numpy_is_loaded():
    assert _run('import numpy\n' + NODE) == 'None True'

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
"""What ``insalign --help`` and ``insalign align`` import (issue 16: start-up in 0.25 s)."""

import json
import math
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SAMPLE_BAG = ROOT / 'bags' / 'paper_level_north_lat45.mcap'
SWAY_BAG = ROOT / 'bags' / 'paper_sway_h250_lat60.mcap'
HEAVY = ('matplotlib', 'allantools', 'scipy.stats', 'scipy.signal', 'scipy.optimize',
         'scipy.interpolate', 'rclpy')
"""Packages no sub-command below may import: plotting, Allan deviation, statistics, ROS."""

_PROBE = """
import contextlib, io, json, sys
from insalign_ros.cli.main import main
out = io.StringIO()
with contextlib.redirect_stdout(out):
    try:
        code = main(sys.argv[1:])
    except SystemExit as exit:
        code = exit.code
print(json.dumps({'code': code, 'stdout': out.getvalue(), 'modules': sorted(sys.modules)}))
"""


def _imports(*argv):
    """Run ``insalign ARGV`` in a fresh interpreter; return its exit code, stdout, modules."""
    done = subprocess.run([sys.executable, '-c', _PROBE, *map(str, argv)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120, check=True)
    result = json.loads(done.stdout.strip().splitlines()[-1])
    return result['code'], result['stdout'], set(result['modules'])


def _loaded(modules, package):
    return sorted(m for m in modules if m == package or m.startswith(package + '.'))


def test_help_imports_no_sub_command_and_no_numpy():
    code, stdout, modules = _imports('--help')
    assert code == 0
    assert 'characterize' in stdout and 'align recorded bags offline' in stdout
    assert _loaded(modules, 'numpy') == []
    assert [m for m in modules if m.startswith('insalign_ros.') and m not in (
        'insalign_ros.cli', 'insalign_ros.cli.main')] == []


@pytest.mark.parametrize('bag, latitude, phase',
                         [(SAMPLE_BAG, 45, 'aligned'), (SWAY_BAG, 60, 'fine')])
def test_align_imports_neither_plots_nor_statistics_nor_scipy(bag, latitude, phase):
    # scipy.linalg, .special, .spatial and .ndimage cost 0.39 s with their array-API layer
    # (the 600-s bag's goal is 0.5 s): a default alignment uses none of them (the sway bag:
    # the inertial-frame coarse alignment).
    code, stdout, modules = _imports('align', bag, '--latitude-deg', latitude, '--json')
    assert code == 0
    assert json.loads(stdout.splitlines()[-1])['phase'] == phase
    assert 'insalign_ros.core.alignment.aligner' in modules  # the probe did align
    # numpy.ma: np.unique and np.median import it (11 ms and its docstrings).
    for package in HEAVY + ('scipy', 'yaml', 'multiprocessing', 'numpy.ma'):
        assert _loaded(modules, package) == [], package


def test_align_help_imports_only_the_align_command():
    code, stdout, modules = _imports('align', '--help')
    assert code == 0 and '--latitude-deg' in stdout
    assert _loaded(modules, 'insalign_ros.cli') == [
        'insalign_ros.cli', 'insalign_ros.cli.align', 'insalign_ros.cli.align_output',
        'insalign_ros.cli.allocator', 'insalign_ros.cli.main']
    for package in HEAVY:
        assert _loaded(modules, package) == [], package


def test_openblas_runs_one_thread_unless_the_environment_says_otherwise():
    # Its worker thread only spins on the filter's small products (the ADIS16405 record: 37-43 s
    # of CPU with it, 6 s without); the variable must be set before numpy is imported.
    probe = ('import contextlib, io, os, sys\n'
             'from insalign_ros.cli.main import main\n'
             'with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n'
             '    main(["align", "--help"])\n'
             'print(os.environ.get("OPENBLAS_NUM_THREADS"), "numpy" in sys.modules)')
    for given, expected in ((None, '1 True'), ('2', '2 True')):
        env = {k: v for k, v in os.environ.items() if k != 'OPENBLAS_NUM_THREADS'}
        if given is not None:
            env['OPENBLAS_NUM_THREADS'] = given
        done = subprocess.run([sys.executable, '-c', probe], cwd=ROOT, env=env,
                              capture_output=True, text=True, timeout=120, check=True)
        assert done.stdout.strip().splitlines()[-1] == expected


_LIVE_PROBE = """
import json, sys
import numpy as np
from insalign_ros.bag.reader import read_imu
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.node import live_alignment
data, _ = read_imu(sys.argv[1])
live = live_alignment.LiveAlignment(AlignmentConfig(latitude_rad=np.radians(45.0)))
for t, f, w in zip(data['stamp_ns'][:12000].tolist(), data['linear_acceleration'][:12000],
                   data['angular_velocity'][:12000]):
    live.feed(t, f, w)
heading, _ = live_alignment.heading_from_pose([0.0, 0.0, 0.0, 1.0], 1e-4)
live._propagate(live._live.t_ns + 10_000_000, data['angular_velocity'][-1])  # moving: carried
print(json.dumps({'fine': live.solution is not None, 'heading': heading,
                  'scipy': sorted(m for m in sys.modules if m.split('.')[0] == 'scipy')}))
"""


def test_the_live_node_path_imports_no_scipy():
    # A fine_alignment node imported scipy.spatial for a heading pose and for the attitude it
    # carries while moving: 0.36 s of its 0.7-s start.
    done = subprocess.run([sys.executable, '-c', _LIVE_PROBE, str(SAMPLE_BAG)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120, check=True)
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result['fine'] and result['heading'] == pytest.approx(math.pi / 2, abs=1e-15)
    assert result['scipy'] == []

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
"""``python -m insalign_ros.tools.demo --quick`` end to end (imu_sim + fine_alignment)."""

import importlib.util
import re
import subprocess
import sys

import pytest

pytest.importorskip('rclpy')

from insalign_ros.bag.reader import bag_summary  # noqa: E402
from insalign_ros.tools import demo  # noqa: E402
from insalign_ros.tools import ros_process  # noqa: E402

ROW = re.compile(r'^(roll|pitch|heading)\s+(\S+)' + r' \|\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)' * 2,
                 re.M)
DEMO_TIMEOUT_S = 120.0


def parse_table(stdout):
    """{name: (true, (est, sigma, err, ratio) case 1, (...) case 2)} from the result table."""
    rows = {}
    for match in ROW.finditer(stdout):
        values = [float(v) for v in match.groups()[1:]]
        rows[match.group(1)] = (values[0], tuple(values[1:5]), tuple(values[5:9]))
    return rows


def test_wrap_deg():
    assert demo.wrap_deg(359.5 - 0.0) == pytest.approx(-0.5)
    assert demo.wrap_deg(-190.0) == pytest.approx(170.0)
    assert demo.wrap_deg(180.0) == pytest.approx(180.0)


NEEDS_NODE = pytest.mark.skipif(importlib.util.find_spec(demo.NODE_MODULE) is None,
                                reason='the fine_alignment node is not there yet')


@NEEDS_NODE
def test_quick_demo_of_60_s_case1_then_case2(tmp_path):
    """
    The demo's steps and checks on 60 s of simulated time (--quick: 120 s, the slow suite).

    Case 1 gets the knock only (no drive): the wiring, the live lines, the service call, the
    table within 4 sigma, the recorded bag and its picture are the same.
    """
    check_demo(tmp_path / 'demo.mcap', 60.0)


@NEEDS_NODE
@pytest.mark.slow
def test_quick_demo_case1_then_case2(tmp_path):
    check_demo(tmp_path / 'demo.mcap', None)


def check_demo(bag, duration_s):
    """Run ``demo --quick`` (for ``duration_s`` [s] of simulated time if given) and check it."""
    cmd = [sys.executable, '-m', 'insalign_ros.tools.demo', '--quick', '--record', str(bag)]
    if duration_s is not None:
        cmd += ['--duration-s', f'{duration_s:g}']
    try:
        result = subprocess.run(cmd, env=ros_process.ros_environment(), capture_output=True,
                                text=True, timeout=DEMO_TIMEOUT_S, cwd=str(ros_process.REPO))
    except subprocess.TimeoutExpired as err:
        pytest.fail(f'demo did not finish in {DEMO_TIMEOUT_S:g} s: {err.stdout} {err.stderr}')
    out = result.stdout
    assert result.returncode == 0, out + result.stderr
    # live: case 1 lines, the service call, case 2 lines, in that order
    case1 = out.index('case 1: zero-velocity updates and the zero-angular-rate aid')
    call = out.index(
        'case 2: calling /fine_alignment/set_heading heading_deg=137.05 sigma_deg=0.1')
    assert case1 < call < out.index('-> accepted:')
    lines = re.findall(r'^  t = +(\d+) s  (\w+) +(case \d)', out, re.M)
    assert len(lines) >= (duration_s or 120.0) / demo.PRINT_EVERY_S - 2.0
    assert any(c == 'case 1' and p in ('FINE', 'ALIGNED') for _, p, c in lines)
    assert lines[-1][2] == 'case 2'
    assert 'exit codes imu_sim 0, fine_alignment 0' in out
    # the table: truth, both cases
    rows = parse_table(out)
    assert set(rows) == {'roll', 'pitch', 'heading'}
    for name, (true, first, second) in rows.items():
        assert true == demo.TRUTH[f'{name}_deg']
        for est, sigma, err, ratio in (first, second):
            assert sigma > 0.0
            assert abs(err) <= 4.0 * sigma + 1e-4, (name, est, sigma)
    heading1, heading2 = rows['heading'][1][1], rows['heading'][2][1]
    assert heading2 < heading1
    assert heading2 <= demo.HEADING_SIGMA_DEG * 1.05  # the reference bounds it
    # the recorded bag
    assert f'bag: {bag}' in out
    summary = bag_summary(bag)
    topics = {t.name: t.message_count for t in summary.topics}
    for topic in ('/imu/data', '/fine_alignment/status', '/imu/data_raw'):
        assert topics.get(topic, 0) > 0, topics
    assert 'Topic: /fine_alignment/status' in out  # the insalign info summary
    png = bag.with_suffix('.png')  # the alignment picture beside the bag
    assert f'plot: {png}' in out and png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_bad_arguments_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        demo.main(['--duration-s', '100', '--heading-at-s', '200'])
    assert exc.value.code == 2

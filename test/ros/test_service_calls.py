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
"""
``insalign set-heading | clear-heading | status`` against a fake node in the test process.

The fake node (its own context, spun in a thread) offers ``~/set_heading``,
``~/clear_heading`` and a transient-local ``~/status``, so these tests do not depend on the
real fine_alignment node.
"""

import json
import math
import subprocess
import sys
import threading
import time
import uuid

import pytest

pytest.importorskip('rclpy')

from insalign_interfaces.msg import AlignmentStatus  # noqa: E402, I100
from insalign_interfaces.srv import SetHeading  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from insalign_ros.cli import main as cli  # noqa: E402
from insalign_ros.cli import service_calls  # noqa: E402
from insalign_ros.tools import ros_process  # noqa: E402


class FakeAligner:
    """A node with fine_alignment's services and status topic; records the requests."""

    def __init__(self, delay_s=0.0):
        self.name = f'fake_align_{uuid.uuid4().hex[:8]}'
        self.requests = []
        self.delay_s = delay_s
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(self.name, context=self.context)
        self.node.create_service(SetHeading, '~/set_heading', self._set_heading)
        self.node.create_service(Trigger, '~/clear_heading', self._clear_heading)
        self.status_pub = self.node.create_publisher(
            AlignmentStatus, '~/status',
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    @property
    def fqn(self):
        return '/' + self.name

    def _set_heading(self, request, response):
        time.sleep(self.delay_s)
        self.requests.append(('set', request.heading_deg, request.sigma_deg))
        if not (math.isfinite(request.sigma_deg) and request.sigma_deg > 0.0):
            response.success, response.message = False, 'sigma_deg must be positive'
        else:
            response.success = True
            response.message = f'heading {request.heading_deg:g} +- {request.sigma_deg:g} deg'
        return response

    def _clear_heading(self, request, response):
        self.requests.append(('clear',))
        response.success, response.message = True, 'heading aiding cleared'
        return response

    def close(self):
        self.executor.shutdown()
        self.thread.join(timeout=5.0)
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def fake():
    server = FakeAligner()
    yield server
    server.close()


def run_cli(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_set_heading_success(fake, capsys):
    code, out, err = run_cli(capsys, 'set-heading', '137.5', '--sigma-deg', '0.1',
                             '--node', fake.fqn)
    assert code == 0, err
    assert fake.requests == [('set', 137.5, 0.1)]
    assert out.strip() == f'{fake.fqn}/set_heading: accepted: heading 137.5 +- 0.1 deg'


def test_set_heading_negative_and_node_without_slash(fake, capsys):
    code, out, err = run_cli(capsys, 'set-heading', '-20', '--node', fake.name)
    assert code == 0, err
    assert fake.requests == [('set', -20.0, service_calls.DEFAULT_SIGMA_DEG)]


def test_set_heading_refused_exits_1(fake, capsys):
    code, out, err = run_cli(capsys, 'set-heading', '10', '--sigma-deg', '-1', '--node',
                             fake.fqn)
    assert code == 1
    assert 'refused: sigma_deg must be positive' in out


def test_clear_heading(fake, capsys):
    code, out, err = run_cli(capsys, 'clear-heading', '--node', fake.fqn)
    assert code == 0, err
    assert fake.requests == [('clear',)]
    assert 'accepted: heading aiding cleared' in out


@pytest.mark.parametrize('command', [['set-heading', '1'], ['clear-heading'], ['status']])
def test_not_found_one_line_exit_1(capsys, command):
    started = time.monotonic()
    code, out, err = run_cli(capsys, *command, '--node', f'/nobody_{uuid.uuid4().hex[:6]}',
                             '--timeout', '0.5')
    assert code == 1
    assert time.monotonic() - started < 10.0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f'insalign {command[0]}: error: '), err
    assert 'within 0.5 s' in lines[0]


def test_no_answer_within_timeout_exits_1(capsys):
    server = FakeAligner(delay_s=1.0)  # twice the timeout; close() waits it out
    try:
        code, out, err = run_cli(capsys, 'set-heading', '1', '--node', server.fqn,
                                 '--timeout', '0.5')
    finally:
        server.close()
    assert code == 1 and 'did not answer within 0.5 s' in err


def status_message():
    msg = AlignmentStatus()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1700000300, 500_000_000
    msg.header.frame_id = 'imu_link'
    msg.phase = AlignmentStatus.PHASE_FINE
    msg.heading_aided, msg.heading_observable, msg.stationary = True, True, True
    msg.roll_deg, msg.pitch_deg, msg.heading_deg = 1.0012, -1.9987, 137.0421
    msg.roll_sigma_deg, msg.pitch_sigma_deg, msg.heading_sigma_deg = 0.0021, 0.0022, 0.0987
    msg.accel_bias.x, msg.gyro_bias.z = 9.8e-4, 4.8e-8
    msg.heading_floor_deg, msg.tilt_floor_deg = 0.0676, 0.0057
    msg.last_nis, msg.last_nis_dof = 2.5, 3
    msg.elapsed_s = 290.0
    msg.samples_processed, msg.samples_rejected = 30000, 2
    msg.message = 'fine alignment: heading sigma 0.099 deg'
    return msg


def test_status_readable_and_json(fake, capsys):
    fake.status_pub.publish(status_message())
    code, out, err = run_cli(capsys, 'status', '--node', fake.fqn)
    assert code == 0, err
    assert f'{fake.fqn}/status' in out
    assert 'phase        FINE' in out
    assert 'aided: yes   observable: yes   stationary: yes' in out
    assert 'heading        137.04210 deg  +- 0.09870 deg' in out
    assert 'floors       heading 0.06760 deg, tilt 0.00570 deg' in out
    assert 'last NIS     2.500 (3 dof)' in out
    assert '30000 processed, 2 rejected' in out
    assert 'fine alignment: heading sigma 0.099 deg' in out
    code, out, err = run_cli(capsys, 'status', '--node', fake.fqn, '--json')
    assert code == 0, err
    lines = out.strip().splitlines()
    assert len(lines) == 1
    data = json.loads(lines[0])
    assert data['phase'] == 2 and data['phase_name'] == 'FINE'
    assert data['heading_deg'] == 137.0421 and data['heading_sigma_deg'] == 0.0987
    assert data['accel_bias'] == {'x': 9.8e-4, 'y': 0.0, 'z': 0.0}
    assert data['header']['frame_id'] == 'imu_link'
    assert data['stamp'] == pytest.approx(1700000300.5)
    assert data['samples_processed'] == 30000


def test_status_publisher_without_message_exits_1(fake, capsys):
    code, out, err = run_cli(capsys, 'status', '--node', fake.fqn, '--timeout', '0.5')
    assert code == 1 and '1 publisher(s) but no message' in err


def test_console_script_in_a_subprocess(fake):
    cmd = [sys.executable, '-m', 'insalign_ros.cli.main', 'set-heading', '42', '--sigma-deg',
           '0.2', '--node', fake.fqn]
    result = subprocess.run(cmd, env=ros_process.ros_environment(), capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert fake.requests == [('set', 42.0, 0.2)]
    assert 'accepted' in result.stdout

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
imu_sim and fine_alignment as two processes over Fast DDS.

Accuracy against the truth, set-heading (case 2), refused requests, recording across SIGKILL,
SIGINT and SIGTERM, the parameter file and the missing latitude.
"""

import math
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip('rclpy')

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from insalign_interfaces.msg import AlignmentStatus  # noqa: E402
from insalign_interfaces.srv import SetHeading  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402

from insalign_ros.bag.reader import bag_summary  # noqa: E402
from insalign_ros.core.nav import frames  # noqa: E402
from insalign_ros.messages import imu_wire  # noqa: E402

SIM, NODE = 'sim_node.imu_sim_node', 'insalign_ros.node.fine_alignment'
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
HEADING_DEG = 30.0
SEED = 2  # a typical draw: offline its worst attitude error is 1.1 sigma from 60 s on (seed 3
# draws accelerometer biases that tilt it by about 3 sigma, unobservably, as the paper says)
START_TIMEOUT_S = 30.0


def start_pair(start_node, rate_hz, time_scale, *node_params):
    sim = start_node(SIM, f'rate_hz:={rate_hz}', f'time_scale:={time_scale}',
                     'publish_clock:=true', 'publish_truth:=false', 'grade:=paper',
                     f'seed:={SEED}', f'heading_deg:={HEADING_DEG}', 'latitude_deg:=45.0')
    node = start_node(NODE, 'latitude_deg:=45.0', 'use_sim_time:=true', *node_params)
    return sim, node


def watch(graph, node):
    """Latest status and imu/data (raw bytes) of `node`, as they arrive."""
    seen = {'status': [], 'imu': None}
    graph.node.create_subscription(AlignmentStatus, f'/{node.name}/status',
                                   seen['status'].append, LATCHED)
    graph.node.create_subscription(Imu, '/imu/data', lambda data: seen.__setitem__('imu', data),
                                   QoSProfile(depth=100), raw=True)
    return seen


def wait_status(graph, seen, node, predicate, timeout_s):
    ok = graph.spin_until(lambda: (seen['status'] and predicate(seen['status'][-1]))
                          or node.proc.poll() is not None, timeout_s)
    assert node.proc.poll() is None, f'node exited: {node.wait(5)} {node.stderr}'
    assert ok, f'status never matched; last: {seen["status"][-1:]}'
    return seen['status'][-1]


def assert_within_3_sigma(status, imu_bytes):
    truth = (0.0, 0.0, HEADING_DEG)
    for name, true in zip(('roll', 'pitch', 'heading'), truth):
        error = (getattr(status, name + '_deg') - true + 180.0) % 360.0 - 180.0
        assert abs(error) < 3.0 * getattr(status, name + '_sigma_deg'), (name, error, status)
    _, _, frame_id, d = imu_wire.decode(imu_bytes)
    assert frame_id == 'imu_link'
    rot_true = frames.rot_enu_flu_from_rot_nb(frames.rot_nb_from_rph(
        0.0, 0.0, math.radians(HEADING_DEG)))
    phi_enu = (Rotation.from_quat(d[0:4]) * rot_true.inv()).as_rotvec()  # about ENU axes
    sigma = np.sqrt(np.diag(np.reshape(d[4:13], (3, 3))))
    assert np.all(np.abs(phi_enu) < 3.0 * sigma), (phi_enu, sigma)


def test_sim_to_node_within_3_sigma_then_set_heading_case_2(graph, start_node):
    sim, node = start_pair(start_node, 50.0, 20.0)
    seen = watch(graph, node)
    diagnostics = []
    graph.node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)
    # 60 s: SEED 2's worst attitude error offline is 1.1 sigma from 60 s on (100 s before)
    status = wait_status(graph, seen, node, lambda s: s.elapsed_s >= 60.0, START_TIMEOUT_S)
    stamps = [d.header.stamp.sec for d in diagnostics
              if d.status and d.status[0].name.startswith(node.name)]
    assert stamps and 1_700_000_000 < stamps[-1] < 1_700_000_400  # node clock = sim time
    graph.spin_for(0.1)
    assert seen['imu'] is not None and status.phase == AlignmentStatus.PHASE_ALIGNED
    assert not status.heading_aided and status.heading_observable
    assert_within_3_sigma(status, seen['imu'])
    sigma_gyrocompass = status.heading_sigma_deg
    assert 0.1 < sigma_gyrocompass < 1.0
    client = graph.node.create_client(SetHeading, f'/{node.name}/set_heading')
    for heading, sigma in ((math.nan, 0.05), (HEADING_DEG, 0.0), (400.0, 0.05)):
        response = graph.call(client, SetHeading.Request(heading_deg=heading, sigma_deg=sigma))
        assert not response.success and response.message.startswith('rejected')
    status = wait_status(graph, seen, node, lambda s: s.elapsed_s >= status.elapsed_s + 2.0,
                         10.0)
    assert not status.heading_aided  # the refused requests changed nothing
    response = graph.call(client, SetHeading.Request(heading_deg=HEADING_DEG, sigma_deg=0.05))
    assert response.success and 'heading aiding started' in response.message
    t_set = status.elapsed_s
    status = wait_status(graph, seen, node, lambda s: s.heading_aided
                         and s.elapsed_s >= t_set + 10.0, 15.0)
    assert status.heading_sigma_deg < 0.06  # about the reference sigma (constant model)
    graph.spin_for(0.1)
    assert_within_3_sigma(status, seen['imu'])
    assert node.stop(signal.SIGINT) == 0 and sim.stop(signal.SIGINT) == 0


def rosbags_counts(path):
    highlevel = pytest.importorskip('rosbags.highlevel')
    counts = {}
    with highlevel.AnyReader([path]) as bag:
        for conn, _, data in bag.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            bag.deserialize(data, conn.msgtype)
    return counts


def test_sigkill_leaves_a_bag_rosbags_reads(graph, start_node, tmp_path):
    path = tmp_path / 'killed.mcap'
    sim, node = start_pair(start_node, 100.0, 5.0, f'record_path:={path}',
                           'coarse_duration_s:=2.0')
    seen = watch(graph, node)
    wait_status(graph, seen, node, lambda s: s.phase >= AlignmentStatus.PHASE_FINE
                and s.elapsed_s >= 5.0, START_TIMEOUT_S)
    client = graph.node.create_client(SetParameters, f'/{node.name}/set_parameters')
    for name, value, ok in (('expected_rate_hz', 100.0, True), ('latitude_deg', 100.0, False)):
        request = SetParameters.Request(parameters=[Parameter(name, value=value)
                                                    .to_parameter_msg()])
        assert graph.call(client, request).results[0].successful == ok, name
    graph.spin_for(1.5)  # at least one flush after imu/data began
    node.proc.send_signal(signal.SIGKILL)
    assert node.wait(10.0) == -signal.SIGKILL
    assert not bag_summary(path).finalized  # no summary: it was killed
    counts = rosbags_counts(path)
    assert counts['/imu/data_raw'] > 500 and counts['/imu/data'] > 100
    assert counts[f'/{node.name}/status'] >= 3
    assert sim.stop(signal.SIGINT) == 0


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_exits_0_and_finalizes_the_bag(graph, start_node, tmp_path, sig):
    sim, node = start_pair(start_node, 100.0, 5.0, f'record_path:={tmp_path}/',
                           'coarse_duration_s:=2.0')
    seen = watch(graph, node)
    wait_status(graph, seen, node, lambda s: s.phase >= AlignmentStatus.PHASE_FINE,
                START_TIMEOUT_S)
    graph.spin_for(0.3)
    assert node.stop(sig) == 0, node.stderr
    assert 'Traceback' not in node.stderr and 'recorder closed' in node.stderr
    assert 'rosout' not in node.stderr, node.stderr
    (path,) = tmp_path.glob(f'{node.name}_*.mcap')
    summary = bag_summary(path)
    assert summary.finalized and not summary.truncated
    counts = rosbags_counts(path)
    assert counts['/imu/data'] > 0 and counts['/imu/data_raw'] > counts['/imu/data']
    assert sim.stop(signal.SIGINT) == 0


def test_params_file_and_missing_latitude(tmp_path):
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = dict(os.environ, PYTHONPATH=repo)
    cmd = [sys.executable, '-m', NODE, '--ros-args',  # the file's node name: fine_alignment
           '--params-file', os.path.join(repo, 'config', 'fine_alignment.yaml')]
    missing = subprocess.run(cmd + ['-p', 'wait_for_fix:=false'], env=env, cwd=repo,
                             capture_output=True, text=True, timeout=30)  # else: waits for a fix
    assert missing.returncode == 1 and '`latitude_deg` is required' in missing.stderr
    started = subprocess.Popen(cmd + ['-p', 'latitude_deg:=45'], env=env, cwd=repo,
                               stderr=subprocess.PIPE, text=True)
    try:
        line = started.stderr.readline()
        assert 'aligning' in line and 'latitude 45 deg' in line, line
    finally:
        started.send_signal(signal.SIGINT)
        assert started.wait(10) == 0

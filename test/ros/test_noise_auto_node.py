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
A MEMS imu_sim and a default fine_alignment (noise: auto) as two processes (issue 8).

The node is told nothing about the IMU: it must end with the heading unknown (a MEMS gyro
cannot resolve Earth rate) and say in /diagnostics which noise it identified and what it
assumes.
"""

import signal

import pytest

pytest.importorskip('rclpy')

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from insalign_interfaces.msg import AlignmentStatus  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile  # noqa: E402

SIM, NODE = 'sim_node.imu_sim_node', 'insalign_ros.node.fine_alignment'
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_mems_imu_with_default_node_reports_heading_unknown_and_the_identified_noise(
        graph, start_node):
    sim = start_node(SIM, 'rate_hz:=50.0', 'time_scale:=20.0', 'publish_clock:=true',
                     'publish_truth:=false', 'grade:=mems', 'seed:=5', 'heading_deg:=137.0',
                     'roll_deg:=1.0', 'pitch_deg:=-2.0', 'latitude_deg:=35.7')
    node = start_node(NODE, 'latitude_deg:=35.7', 'use_sim_time:=true')
    statuses, diagnostics = [], []
    graph.node.create_subscription(AlignmentStatus, f'/{node.name}/status', statuses.append,
                                   LATCHED)
    graph.node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)

    def done():
        return (statuses and statuses[-1].elapsed_s >= 40.0) or node.proc.poll() is not None

    def alignment():
        return [s for d in diagnostics for s in d.status if s.name == f'{node.name}: alignment']

    assert graph.spin_until(done, 40.0), statuses[-1:]
    assert node.proc.poll() is None, node.stderr
    seen = len(alignment())
    assert graph.spin_until(lambda: len(alignment()) > seen, 3.0)  # the next diagnostics
    status = statuses[-1]
    assert not status.heading_observable
    assert 'heading unknown' in status.message and 'mems class' in status.message
    values = {kv.key: kv.value for kv in alignment()[-1].values}
    assert values['noise_mode'] == 'auto'
    assert values['identified_noise_class'] == 'mems'
    assert values['assumed_source'] == 'auto: mems class'
    assert float(values['assumed_gyro_bias_sigma_dph']) > 30.0
    assert node.stop(signal.SIGINT) == 0 and sim.stop(signal.SIGINT) == 0

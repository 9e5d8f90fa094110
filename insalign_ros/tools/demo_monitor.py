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
The demo's own ROS node: the latest AlignmentStatus, the simulated time, set_heading calls.

:class:`Monitor` runs in a context of its own (``domain_id`` of the demo) and counts what the
demo reports: status messages, motion events and restarts after fine alignment.
"""

import os
import time

ALIGN_NODE = 'fine_alignment'
"""Name of the aligning node the demo starts and watches."""


class Monitor:
    """The demo's own node: latest status, simulated time from /clock, service calls."""

    def __init__(self, domain_id):
        import rclpy
        from insalign_interfaces.msg import AlignmentStatus
        from insalign_interfaces.srv import SetHeading
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from rclpy.signals import SignalHandlerOptions
        from rosgraph_msgs.msg import Clock

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f'insalign_demo_{os.getpid()}', context=self.context,
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.status = None
        self.status_count = 0
        self.motion_events = 0
        self.restarts = 0
        self._moving = False
        self._fine_seen = False
        self.clock_ns = None
        latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.node.create_subscription(AlignmentStatus, f'/{ALIGN_NODE}/status',
                                      self._on_status, latched)
        self.node.create_subscription(Clock, '/clock', self._on_clock,
                                      QoSProfile(depth=1,
                                                 reliability=ReliabilityPolicy.BEST_EFFORT))
        self.set_heading = self.node.create_client(SetHeading, f'/{ALIGN_NODE}/set_heading')
        self.SetHeading = SetHeading

    def _on_status(self, msg):
        self.status = msg
        self.status_count += 1
        moving = 'MOVING' in msg.message
        self.motion_events += moving and not self._moving
        self._moving = moving
        if msg.phase >= msg.PHASE_FINE:
            self._fine_seen = True
        elif self._fine_seen:  # back to coarse after fine alignment: a restart
            self.restarts += 1
            self._fine_seen = False

    def _on_clock(self, msg):
        self.clock_ns = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec

    def spin(self, seconds):
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            self.executor.spin_once(timeout_sec=min(left, 0.05))

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()

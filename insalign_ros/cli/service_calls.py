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
``insalign set-heading | clear-heading | status``: talk to a running fine_alignment node.

- ``set-heading DEG [--sigma-deg S]`` calls ``<node>/set_heading``
  (insalign_interfaces/srv/SetHeading: heading of the body x axis clockwise from true north,
  and its 1-sigma) and prints the answer;
- ``clear-heading`` calls ``<node>/clear_heading`` (std_srvs/srv/Trigger);
- ``status [--json]`` prints the latest ``<node>/status`` (AlignmentStatus; the node publishes
  it reliable and transient-local, so it arrives at once).

Exit codes: 0 on success; 1 if the node refused the request, the service or status did not
show up within ``--timeout`` seconds, or the call got no answer.
"""

import json
import math
import os
import sys
import time
import uuid

from insalign_ros.core.alignment.phase import Phase

DEFAULT_NODE = '/fine_alignment'
DEFAULT_TIMEOUT_S = 5.0
DEFAULT_SIGMA_DEG = 1.0


class CallError(RuntimeError):
    """A failure reported as one line (exit code 1)."""


def add_parser(subparsers, name, help_text):
    """Register one of ``set-heading``, ``clear-heading``, ``status`` (switch on `name`)."""
    parser = subparsers.add_parser(name, help=help_text, description=help_text)
    if name == 'set-heading':
        parser.add_argument('heading_deg', type=float, metavar='DEG',
                            help='heading of the body x axis, degrees clockwise from true '
                            'north')
        parser.add_argument('--sigma-deg', type=float, default=DEFAULT_SIGMA_DEG, metavar='S',
                            help='1-sigma of the heading [deg] (default: %(default)g)')
    parser.add_argument('--node', default=DEFAULT_NODE, metavar='NAME',
                        help='fully qualified node name (default: %(default)s)')
    parser.add_argument('--timeout', type=float, default=DEFAULT_TIMEOUT_S, metavar='S',
                        help='seconds to wait for the service or the status (default: '
                        '%(default)g)')
    if name == 'status':
        parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.set_defaults(func=run, command_name=name)
    return parser


def node_name(text: str) -> str:
    """``fine_alignment`` -> ``/fine_alignment``; trailing slashes dropped."""
    text = text.strip().rstrip('/')
    if not text:
        raise CallError('--node must not be empty')
    return text if text.startswith('/') else '/' + text


class _Session:
    """A short-lived rclpy node in a private context, without rclpy's signal handlers."""

    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(
            f'insalign_cli_{os.getpid()}_{uuid.uuid4().hex[:6]}', context=self.context,
            start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()

    def call(self, srv_type, service, request, timeout_s):
        """Call `service` and return its response; CallError if absent or silent."""
        client = self.node.create_client(srv_type, service)
        if not client.wait_for_service(timeout_sec=timeout_s):
            raise CallError(f'service {service} not available within {timeout_s:g} s (is the '
                            f'node running, on ROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID", 0)}'
                            '?)')
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        if not future.done():
            raise CallError(f'{service} did not answer within {timeout_s:g} s')
        if future.exception() is not None:
            raise CallError(f'{service} failed: {future.exception()}')
        return future.result()

    def latest(self, msg_type, topic, qos, timeout_s):
        """First message on `topic` within `timeout_s` (a latched one arrives at once)."""
        received = []
        self.node.create_subscription(msg_type, topic, received.append, qos)
        end = time.monotonic() + timeout_s
        while not received and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))
        if not received:
            publishers = self.node.count_publishers(topic)
            why = ('no publisher' if not publishers
                   else f'{publishers} publisher(s) but no message')
            raise CallError(f'no {topic} within {timeout_s:g} s ({why}; is the node running, on '
                            f'ROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID", 0)}?)')
        return received[-1]


def status_qos():
    """Reliable, transient-local, depth 1: what the node offers for ``~/status``."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def message_to_dict(msg):
    """Convert a ROS message to plain Python (nested dicts, lists, numbers, strings)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {name: message_to_dict(getattr(msg, name))
                for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or type(msg).__name__ == 'ndarray':
        return [message_to_dict(v) for v in msg]
    if isinstance(msg, float) and not math.isfinite(msg):
        return None
    return msg


def phase_name(value) -> str:
    """Return an AlignmentStatus phase's name ('ALIGNED'), or 'UNKNOWN(7)'."""
    try:
        return Phase(value).name
    except ValueError:
        return f'UNKNOWN({value})'


def status_dict(msg) -> dict:
    """Convert an AlignmentStatus to a dict, plus ``phase_name`` and ``stamp`` [s]."""
    out = message_to_dict(msg)
    out['phase_name'] = phase_name(msg.phase)
    out['stamp'] = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    return out


def _vec(v, fmt):
    return ' '.join(format(c, fmt) for c in (v.x, v.y, v.z))


def format_status(msg, topic='') -> str:
    """Format an AlignmentStatus as a readable block."""
    phase = phase_name(msg.phase)
    stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    lines = [
        f'{topic or "status"}  stamp {stamp:.3f}  frame {msg.header.frame_id or "-"}',
        f'phase        {phase}  (elapsed {msg.elapsed_s:.1f} s)',
        f'heading      aided: {_yes(msg.heading_aided)}   observable: '
        f'{_yes(msg.heading_observable)}   stationary: {_yes(msg.stationary)}',
    ]
    for name in ('roll', 'pitch', 'heading'):
        lines.append(f'{name:12s} {getattr(msg, name + "_deg"):11.5f} deg  +- '
                     f'{getattr(msg, name + "_sigma_deg"):.5f} deg')
    lines += [
        f'floors       heading {msg.heading_floor_deg:.5f} deg, tilt {msg.tilt_floor_deg:.5f} '
        'deg',
        f'accel bias   {_vec(msg.accel_bias, "+.3e")} m/s^2  +- '
        f'{_vec(msg.accel_bias_sigma, ".1e")}  (FLU)',
        f'gyro bias    {_vec(msg.gyro_bias, "+.3e")} rad/s  +- '
        f'{_vec(msg.gyro_bias_sigma, ".1e")}  (FLU)',
        f'velocity err {_vec(msg.velocity_error, "+.2e")} m/s (ENU)',
        f'last NIS     {msg.last_nis:.3f} ({msg.last_nis_dof} dof)',
        f'zero rate    aid on: {_yes(msg.zero_rate_active)}   noise '
        f'{msg.zero_rate_sigma_urad:.3g} urad per interval',
        f'samples      {msg.samples_processed} processed, {msg.samples_rejected} rejected',
    ]
    if msg.message:
        lines.append(f'message      {msg.message}')
    return '\n'.join(lines)


def _yes(flag):
    return 'yes' if flag else 'no'


def run(args) -> int:
    """Run ``set-heading``, ``clear-heading`` or ``status``; exit code."""
    name = args.command_name
    try:
        node = node_name(args.node)
        if not (math.isfinite(args.timeout) and args.timeout > 0.0):
            raise CallError(f'--timeout must be positive seconds, got {args.timeout:g}')
        session = _Session()
        try:
            if name == 'status':
                return _status(session, node, args)
            return _call(session, node, name, args)
        finally:
            session.close()
    except CallError as err:
        print(f'insalign {name}: error: {err}', file=sys.stderr)
        return 1


def _call(session, node, name, args) -> int:
    if name == 'set-heading':
        from insalign_interfaces.srv import SetHeading

        service = f'{node}/set_heading'
        request = SetHeading.Request(heading_deg=float(args.heading_deg),
                                     sigma_deg=float(args.sigma_deg))
        response = session.call(SetHeading, service, request, args.timeout)
    else:
        from std_srvs.srv import Trigger

        service = f'{node}/clear_heading'
        response = session.call(Trigger, service, Trigger.Request(), args.timeout)
    verdict = 'accepted' if response.success else 'refused'
    print(f'{service}: {verdict}: {response.message}' if response.message
          else f'{service}: {verdict}')
    return 0 if response.success else 1


def _status(session, node, args) -> int:
    from insalign_interfaces.msg import AlignmentStatus

    topic = f'{node}/status'
    msg = session.latest(AlignmentStatus, topic, status_qos(), args.timeout)
    if args.json:
        print(json.dumps(status_dict(msg), sort_keys=True))
    else:
        print(format_status(msg, topic))
    return 0

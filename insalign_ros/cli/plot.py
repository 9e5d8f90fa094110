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
``insalign plot OUT.mcap``: the alignment picture of a bag the node or ``--output`` wrote.

Reads the ``insalign_interfaces/msg/AlignmentStatus`` topic (``/fine_alignment/status``, or the
only one) and, when the node recorded it, ``/diagnostics`` for the identified ARW and the
assumed gyro bias (the ARW line); draws :mod:`insalign_ros.reporting.alignment_plot` to
``OUT.png`` beside the bag (or ``--output``).
"""

import math
import os
import sys

STATUS_TYPE = 'insalign_interfaces/msg/AlignmentStatus'
DIAGNOSTICS_TYPE = 'diagnostic_msgs/msg/DiagnosticArray'
PHASE_FINE = 2


def add_parser(subparsers, name, help_text):
    """Register ``insalign plot``."""
    parser = subparsers.add_parser(name, help=help_text, description=__doc__.split('\n\n')[0])
    parser.add_argument('bag', metavar='BAG', help='bag with AlignmentStatus messages (.mcap)')
    parser.add_argument('--output', '-o', default=None, metavar='OUT.png',
                        help='PNG to write (default: the bag with .png)')
    parser.add_argument('--status-topic', default=None,
                        help='AlignmentStatus topic (default: the only one)')
    parser.add_argument('--latitude-deg', type=float, default=None,
                        help='latitude for the ARW line when the bag has no /diagnostics')
    parser.add_argument('--gyro-arw-dpsh', type=float, default=None,
                        help='gyro ARW for the ARW line [deg/sqrt(h)] (default: identified)')
    parser.set_defaults(func=run)
    return parser


def _fail(text, code=1):
    print(f'insalign plot: error: {text}', file=sys.stderr)
    return code


def _summary(msg) -> dict:
    """Return the report keys of one AlignmentStatus message."""
    s = {name: getattr(msg, name) for name in (
        'roll_deg', 'pitch_deg', 'heading_deg', 'roll_sigma_deg', 'pitch_sigma_deg',
        'heading_sigma_deg', 'heading_floor_deg', 'tilt_floor_deg', 'heading_aided',
        'heading_observable', 'stationary', 'zero_rate_active')}
    s['moving'] = bool(getattr(msg, 'moving', False))
    s['stamp_ns'] = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
    s['phase'] = {2: 'fine', 3: 'aligned'}.get(msg.phase, 'waiting')
    return s


def read_bag(path, status_topic=None):
    """Return (status summaries of the fine phases, diagnostics values, first stamp [ns])."""
    from rclpy.serialization import deserialize_message

    from insalign_ros.bag import bag_summary, BagReadError, iter_bag
    from insalign_ros.bag.schema import ensure_ament_prefix_path
    ensure_ament_prefix_path()
    from diagnostic_msgs.msg import DiagnosticArray
    from insalign_interfaces.msg import AlignmentStatus
    topics = bag_summary(path).topics
    status = [t.name for t in topics if t.type_name == STATUS_TYPE]
    if status_topic is not None:
        status = [t for t in status if t.lstrip('/') == status_topic.lstrip('/')]
    if len(status) != 1:
        raise BagReadError(f'{path}: {len(status)} {STATUS_TYPE} topics {status}; pass '
                           '--status-topic' if status else f'{path}: no {STATUS_TYPE} '
                           f'topic (record the node, or `insalign align --output`)')
    diag = [t.name for t in topics if t.type_name == DIAGNOSTICS_TYPE]
    summaries, values, t0 = [], {}, None
    for topic, _, t_ns, cdr in iter_bag(path, topics=status + diag):
        t0 = t_ns if t0 is None else min(t0, t_ns)
        if topic in diag:
            for st in deserialize_message(cdr, DiagnosticArray).status:
                if st.name.endswith(': alignment'):
                    values = {kv.key: kv.value for kv in st.values}
            continue
        msg = deserialize_message(cdr, AlignmentStatus)
        if msg.phase >= PHASE_FINE:
            summaries.append(_summary(msg))
    return summaries, values, t0


def _number(values, key):
    try:
        return float(values[key])
    except (KeyError, ValueError):
        return math.nan


def arw_coefficient(last, values, latitude_deg=None, gyro_arw_dpsh=None) -> float:
    """Return the ARW-line coefficient [deg sqrt(s)] from the arguments or the diagnostics."""
    from insalign_ros.core.nav import units
    from insalign_ros.reporting import alignment_plot
    arw_dpsh = gyro_arw_dpsh or _number(values, 'identified_gyro_arw_dpsh')
    arw = arw_dpsh * units.DEG_PER_SQRT_HOUR
    if latitude_deg is not None:
        return alignment_plot.heading_arw_coefficient(arw, math.radians(latitude_deg))
    # The heading floor is bias / (Omega cos L): the same Omega cos L scales the ARW.
    bias = _number(values, 'assumed_gyro_bias_sigma_dph') * units.DEG_PER_HOUR
    return last['heading_floor_deg'] * arw / bias if bias > 0 else math.nan


def plot_bag(path, output=None, status_topic=None, latitude_deg=None, gyro_arw_dpsh=None):
    """Draw the picture of a recorded bag; return the PNG path (``BagReadError``)."""
    from insalign_ros.bag import BagReadError
    from insalign_ros.reporting import alignment_plot
    summaries, values, t0 = read_bag(path, status_topic)
    if not summaries:
        raise BagReadError(f'{path}: no AlignmentStatus of fine alignment (phase >= FINE)')
    output = output or os.path.splitext(os.fspath(path))[0] + '.png'
    coefficient = arw_coefficient(summaries[-1], values, latitude_deg, gyro_arw_dpsh)
    if not math.isfinite(coefficient):
        print('insalign plot: note: no ARW line (no identified ARW in a /diagnostics of the '
              'bag: pass --gyro-arw-dpsh and --latitude-deg)', file=sys.stderr)
    alignment_plot.plot(output, alignment_plot.history(summaries, t0), summaries[-1],
                        os.path.basename(os.fspath(path)), coefficient)
    return output


def run(args) -> int:
    """Write the PNG; exit code 0, or 1 if the bag has no alignment to draw."""
    from insalign_ros.bag import BagReadError
    try:
        output = plot_bag(args.bag, args.output, args.status_topic, args.latitude_deg,
                          args.gyro_arw_dpsh)
    except (BagReadError, OSError, ValueError) as err:
        return _fail(str(err).splitlines()[0])
    print(output)
    return 0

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
``insalign align``: align a recorded bag offline, as fast as the machine allows.

The bag's ``sensor_msgs/Imu`` (REP-145: FLU, specific force with gravity, rate w.r.t. inertial
space) is read, decoded and fed batch by batch (memory independent of the bag's length) to the
same :class:`~insalign_ros.core.alignment.aligner.StaticAligner` the live ``fine_alignment``
node runs, with time from the message stamps. ``--output`` writes what the node publishes
(``/imu/data`` and ``/fine_alignment/status``) as a ROS 2 bag.
"""

import dataclasses
import json
import math
import os
import sys

from insalign_ros.cli import align_output
from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import HEADING_MODELS
from insalign_ros.core.nav import frames
from insalign_ros.options import align as align_config
from insalign_ros.options import ConfigError
from insalign_ros.options import position as fix_position
from insalign_ros.reporting import report

NODE_NAME = 'fine_alignment'
OUTPUT_IMU_TOPIC = align_output.OUTPUT_IMU_TOPIC
OUTPUT_STATUS_TOPIC = align_output.OUTPUT_STATUS_TOPIC


def add_parser(subparsers, name, help_text):
    """Register ``insalign align``."""
    parser = subparsers.add_parser(
        name, help=help_text, description=__doc__.split('\n\n')[0],
        epilog='Angles are degrees, aerospace convention (FRD body in NED): heading clockwise '
               'from true north. JSON orientation and covariance are REP-103 (ENU, FLU).')
    parser.add_argument('bag', metavar='BAG', nargs='+',
                        help='input bag (.mcap); several bags, directories or globs: '
                             'aligned in parallel, one JSON line each (--json-lines)')
    parser.add_argument('--fix-topic', default=None,
                        help='sensor_msgs/NavSatFix topic giving the site when --latitude-deg '
                             'is not given (default: the only NavSatFix topic)')
    parser.add_argument('--plot', default=None, metavar='OUT.png',
                        help='draw roll, pitch and heading with their sigmas to this PNG')
    parser.add_argument('--json-lines', action='store_true',
                        help='one JSON object per bag (implied by several bags)')
    parser.add_argument('--jobs', '-j', type=int, default=None, metavar='N',
                        help='bags aligned at once (default: the number of cores)')
    parser.add_argument('--topic', default=None,
                        help='sensor_msgs/Imu topic (default: the only Imu topic, or '
                             '/imu/data_raw)')
    parser.add_argument('--heading-deg', type=float, default=None,
                        help='known heading of the body x axis, degrees clockwise from true '
                             'north, used from the start (case 2)')
    parser.add_argument('--heading-sigma-deg', type=float, default=0.1,
                        help='1-sigma of --heading-deg [deg] (default: 0.1)')
    parser.add_argument('--output', '-o', default=None, metavar='OUT.mcap',
                        help='write /imu/data and /fine_alignment/status to this bag')
    parser.add_argument('--overwrite', action='store_true',
                        help='replace an existing --output file')
    parser.add_argument('--world-frame', choices=('enu', 'ned'), default='enu',
                        help='world frame of --output orientations (default: enu, REP-103)')
    parser.add_argument('--json', action='store_true',
                        help='make the last line of stdout one JSON object')
    parser.add_argument('--frame-id', default=None,
                        help='align only the messages of this frame_id (a topic carrying '
                             'several interleaved IMUs is refused otherwise)')
    parser.add_argument('--heading-force', action='store_true',
                        help='apply --heading-deg even when it contradicts the gyrocompass by '
                             'more than 5 sigma (default: not applied, with a warning)')
    align_config.add_arguments(parser)
    parser.set_defaults(func=run)
    return parser


def _fail(text, code=1):
    print(f'insalign align: error: {text}', file=sys.stderr)
    return code


def run(args) -> int:
    """Align the bag; print the result; exit code (0 ok, 1 data problem, 2 bad options)."""
    if isinstance(args.bag, list):  # BAG...: several go to insalign_ros.cli.batch
        from insalign_ros.cli import batch
        if batch.is_batch(args):
            return batch.run(args)
        args.bag = args.bag[0]
    from insalign_ros.bag import BagReadError
    position, position_warnings = None, []
    try:  # the site: the options, the bag's NavSatFix, else the gyros (core earth_check)
        values = align_config.values_from_args(args)
        try:
            values, position, position_warnings = fix_position.from_bag(
                args.bag, values, getattr(args, 'fix_topic', None))
        except ConfigError as err:
            if values.get('latitude_deg') is not None or getattr(args, 'fix_topic', None):
                raise
            position_warnings = [f'no site from the bag ({str(err).split(": ", 1)[-1]}): the '
                                 'gyros are to measure the latitude']
        config = align_config.alignment_config(values, latitude_optional=True)
    except ConfigError as err:
        return _fail(str(err), 2)
    except (BagReadError, OSError) as err:
        return _fail(str(err).splitlines()[0] if str(err) else repr(err))
    model = args.heading_model or config.heading_model
    if args.heading_deg is not None:
        try:
            align_config.check_heading_request(args.heading_deg, args.heading_sigma_deg)
        except ValueError as err:
            return _fail(f'--heading-deg/--heading-sigma-deg: {err}', 2)
        if model not in HEADING_MODELS:
            return _fail(f'--heading-model must be one of {HEADING_MODELS}', 2)
    from insalign_ros.bag.imu_checks import CheckedImuStream
    plot = getattr(args, 'plot', None)
    try:
        if args.output and os.path.exists(args.output) and os.path.samefile(args.bag,
                                                                            args.output):
            return _fail(f'--output {args.output} is the input bag', 2)
        stream = CheckedImuStream(args.bag, args.topic, align_output.ROW_FIELDS[1:]
                                  if args.output else ('angular_velocity', 'linear_acceleration'),
                                  args.frame_id)
    except (BagReadError, OSError) as err:
        return _fail(str(err).splitlines()[0] if str(err) else repr(err))
    output = None
    if args.output:
        try:
            output = align_output.OutputBag(args.output, config, stream.last_frame_id(),
                                            args.world_frame, args.overwrite)
        except (BagReadError, OSError) as err:
            return _fail(f'cannot write {args.output}: {err}')
    try:  # --plot draws every solution: only then are they all kept
        result = align_batches(stream, config, args.heading_deg, args.heading_sigma_deg,
                               model, output, keep=bool(plot), heading_force=args.heading_force)
    except (BagReadError, OSError) as err:
        _discard(output, args.output)
        return _fail(str(err).splitlines()[0] if str(err) else repr(err))
    bag_report = stream.report
    if bag_report.warnings:
        print(f'insalign align: warning: {bag_report.warning}', file=sys.stderr)
    if result['last'] is None:
        _discard(output, args.output)
        return _fail(f'no alignment: {result["reason"]}')
    summary = result['summary']
    summary.update({'bag': os.fspath(args.bag), 'topic': bag_report.topic,
                    'truncated': bag_report.truncated,
                    'warnings': position_warnings + list(bag_report.warnings)
                    + summary['warnings'], 'latitude_deg': result['latitude_deg'],
                    'longitude_deg': math.degrees(config.longitude_rad),
                    'height_m': config.height_m,
                    **(position.as_dict() if position is not None else {})})
    for text in position_warnings:
        print(f'insalign align: warning: {text}', file=sys.stderr)
    if output is not None:
        try:
            output.close()
        except OSError as err:
            return _fail(f'cannot write {args.output}: {err}')
        summary['output'] = os.fspath(args.output)
    if plot:
        from insalign_ros.reporting import alignment_plot  # matplotlib only with --plot
        try:
            alignment_plot.plot_solutions(plot, result['solutions'], config, summary,
                                          result['first_ns'])
        except OSError as err:
            return _fail(f'cannot write {plot}: {err}')
        summary['plot'] = os.fspath(plot)
    print_summary(summary, args.json)
    return 0


def _discard(output, path):
    """Close and remove an output bag that holds no alignment."""
    if output is not None:
        try:
            output.abort()
            os.remove(path)
        except OSError:
            pass


def align_arrays(data: dict, config, heading_deg=None, heading_sigma_deg=0.1, model=None,
                 heading_force=False):
    """Run the aligner over decoded Imu arrays (REP-145 FLU); returns solutions and summary."""
    return align_batches([data], config, heading_deg, heading_sigma_deg, model, keep=True,
                         heading_force=heading_force)


def align_batches(batches, config, heading_deg=None, heading_sigma_deg=0.1, model=None,
                  output=None, keep=False, heading_force=False):
    """
    Run the aligner over batches of decoded Imu arrays (REP-145 FLU), in order.

    Returns a dict: ``last`` solution (None if none), ``aligner``, ``duration_s``,
    ``first_ns`` (the first stamp), and ``summary`` (or the ``reason`` there is none);
    ``solutions``, all of them, with ``keep`` (otherwise only the last: a long bag makes one
    per filter period). ``output`` (an :class:`~insalign_ros.cli.align_output.OutputBag`) is
    given every batch and its solutions.
    """
    aligner = StaticAligner(config)
    if heading_deg is not None:
        aligner.set_heading(math.radians(heading_deg), math.radians(heading_sigma_deg), model,
                            force=heading_force)
    kept, last, samples, first_ns, last_ns = [], None, 0, None, None
    for data in batches:
        t_ns = data['stamp_ns']
        f_b = frames.frd_from_flu(data['linear_acceleration'])
        omega_ib_b = frames.frd_from_flu(data['angular_velocity'])
        solutions = aligner.add_samples(t_ns, f_b, omega_ib_b)
        if output is not None:  # statuses with the latitude in use (given, or the gyros')
            output.set_latitude(aligner.latitude_rad)
            output.add(data, solutions)
        if solutions:
            last = solutions[-1]
            kept += solutions if keep else []
        if t_ns.size:
            samples += t_ns.size
            first_ns = t_ns[0] if first_ns is None else first_ns
            last_ns = t_ns[-1]
    duration_s = float(last_ns - first_ns) * 1e-9 if samples else 0.0
    result = {'solutions': kept if keep else [last] if last else [], 'last': last,
              'aligner': aligner, 'duration_s': duration_s,
              'first_ns': None if first_ns is None else int(first_ns)}
    if last is None:
        result['reason'] = (aligner.last_error or
                            f'{samples} samples over {duration_s:.1f} s were not enough '
                            f'(coarse alignment takes {config.coarse_duration_s:g} s, then one '
                            f'filter period of {config.filter_period_s:g} s)')
        return result
    result['latitude_deg'] = math.degrees(aligner.latitude_rad)
    summary = report.summarize(last, dataclasses.replace(
        config, latitude_rad=aligner.latitude_rad))
    summary['samples'] = int(samples)
    summary['rejected_samples'] = aligner.samples_rejected
    summary['duration_s'] = duration_s
    summary['resets'] = aligner.resets
    summary['last_reset_reason'] = aligner.last_reset_reason
    summary['motion_events'] = aligner.motion.events
    summary['motion_durations_s'] = [round(d, 3) for d in aligner.motion.durations_s]
    summary['input_counters'] = dict(vars(aligner.gate.counters))
    result['summary'] = summary
    return result


def print_summary(summary: dict, as_json: bool) -> None:
    """Return a readable table, or (``as_json``) one JSON object on the last line."""
    if as_json:
        print(json.dumps(summary, sort_keys=True))
        return
    s = summary
    print(f'bag       {s["bag"]}  ({s["topic"]}, {s["samples"]} samples, '
          f'{s["duration_s"]:.1f} s, {s["rejected_samples"]} rejected)')
    print(f'phase     {s["phase"]}   heading aided: {s["heading_aided"]}   '
          f'heading observable: {s["heading_observable"]}')
    for name in ('roll', 'pitch', 'heading'):
        print(f'{name:9s} {s[name + "_deg"]:12.5f} deg  +- {s[name + "_sigma_deg"]:.5f} deg')
    print(f'floors    heading {s["heading_floor_deg"]:.4f} deg, tilt {s["tilt_floor_deg"]:.5f} '
          'deg')
    print('accel bias (FLU) ' + ' '.join(f'{v:+.3e}' for v in s['accel_bias_mps2'])
          + ' m/s^2  +- ' + ' '.join(f'{v:.1e}' for v in s['accel_bias_sigma_mps2']))
    print('gyro bias  (FLU) ' + ' '.join(f'{v:+.3e}' for v in s['gyro_bias_radps'])
          + ' rad/s  +- ' + ' '.join(f'{v:.1e}' for v in s['gyro_bias_sigma_radps']))
    if s.get('noise_text'):
        print(f'noise     {s["noise_text"]}')
    for text in s.get('warnings', []):
        print(f'warning   {text}')
    if s.get('position_text'):
        print(f'position  {s["position_text"]}')
    if s.get('output'):
        print(f'output    {s["output"]}')
    if s.get('plot'):
        print(f'plot      {s["plot"]}')
    print(s['message'])

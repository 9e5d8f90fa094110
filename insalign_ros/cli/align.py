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
space) is read in bulk and fed to the same
:class:`~insalign_ros.core.alignment.aligner.StaticAligner`
the live ``fine_alignment`` node runs, with time from the message stamps. ``--output`` writes
what the node publishes (``/imu/data`` and ``/fine_alignment/status``) as a ROS 2 bag.
"""

import dataclasses
import json
import math
import os
import sys

import numpy as np

from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.config import HEADING_MODELS
from insalign_ros.core.nav import frames
from insalign_ros.options import align as align_config
from insalign_ros.options import ConfigError
from insalign_ros.options import position as fix_position
from insalign_ros.reporting import report

NODE_NAME = 'fine_alignment'
OUTPUT_IMU_TOPIC = '/imu/data'
OUTPUT_STATUS_TOPIC = f'/{NODE_NAME}/status'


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
    parser.add_argument('--frame-id', default=None,
                        help='align only the messages of this frame_id (a topic carrying '
                             'several interleaved IMUs is refused otherwise)')
    parser.add_argument('--heading-force', action='store_true',
                        help='apply --heading-deg even when it contradicts the gyrocompass by '
                             'more than 5 sigma (default: not applied, with a warning)')
    parser.add_argument('--output', '-o', default=None, metavar='OUT.mcap',
                        help='write /imu/data and /fine_alignment/status to this bag')
    parser.add_argument('--overwrite', action='store_true',
                        help='replace an existing --output file')
    parser.add_argument('--world-frame', choices=('enu', 'ned'), default='enu',
                        help='world frame of --output orientations (default: enu, REP-103)')
    parser.add_argument('--json', action='store_true',
                        help='make the last line of stdout one JSON object')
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
    from insalign_ros.bag.imu_checks import read_imu_checked
    try:
        data, bag_report = read_imu_checked(args.bag, args.topic, args.frame_id)
    except (BagReadError, OSError) as err:
        return _fail(str(err).splitlines()[0] if str(err) else repr(err))
    if bag_report.warnings:
        print(f'insalign align: warning: {bag_report.warning}', file=sys.stderr)
    result = align_arrays(data, config, args.heading_deg, args.heading_sigma_deg, model,
                          args.heading_force)
    if result['solutions'] == []:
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
    if args.output:
        try:
            write_output(args.output, data, result, config, args.world_frame, args.overwrite)
        except OSError as err:
            return _fail(f'cannot write {args.output}: {err}')
        summary['output'] = os.fspath(args.output)
    if getattr(args, 'plot', None):
        from insalign_ros.reporting import alignment_plot  # matplotlib only with --plot
        try:
            alignment_plot.plot_solutions(args.plot, result['solutions'], config, summary,
                                          int(data['stamp_ns'][0]))
        except OSError as err:
            return _fail(f'cannot write {args.plot}: {err}')
        summary['plot'] = os.fspath(args.plot)
    print_summary(summary, args.json)
    return 0


def align_arrays(data: dict, config, heading_deg=None, heading_sigma_deg=0.1, model=None,
                 heading_force=False):
    """Run the aligner over decoded Imu arrays (REP-145 FLU); returns solutions and summary."""
    aligner = StaticAligner(config)
    if heading_deg is not None:
        aligner.set_heading(math.radians(heading_deg), math.radians(heading_sigma_deg), model,
                            force=heading_force)
    t_ns = data['stamp_ns']
    f_b = frames.frd_from_flu(data['linear_acceleration'])
    omega_ib_b = frames.frd_from_flu(data['angular_velocity'])
    solutions = aligner.add_samples(t_ns, f_b, omega_ib_b)
    duration_s = float(t_ns[-1] - t_ns[0]) * 1e-9 if t_ns.size else 0.0
    result = {'solutions': solutions, 'aligner': aligner, 'duration_s': duration_s}
    if not solutions:
        result['reason'] = (aligner.last_error or
                            f'{t_ns.size} samples over {duration_s:.1f} s were not enough '
                            f'(coarse alignment takes {config.coarse_duration_s:g} s, then one '
                            f'filter period of {config.filter_period_s:g} s)')
        return result
    result['latitude_deg'] = math.degrees(aligner.latitude_rad)
    summary = report.summarize(solutions[-1], dataclasses.replace(
        config, latitude_rad=aligner.latitude_rad))
    summary['samples'] = int(t_ns.size)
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


def write_output(path, data: dict, result: dict, config, world_frame='enu',
                 overwrite=False) -> None:
    """Write ``/imu/data`` (every input sample once a solution exists) and the status."""
    from insalign_ros.bag import BagWriter, encode_imu_array
    from insalign_ros.messages import status as alignment_msgs
    solutions = result['solutions']
    outputs = report.output_arrays(solutions, world_frame)
    t_ns = data['stamp_ns']
    solution_t = np.array([s.t_ns for s in solutions], dtype=np.int64)
    # The solution in force at each sample: the latest one stamped at or before it.
    index = np.searchsorted(solution_t, t_ns, side='right') - 1
    keep = index >= 0
    index = index[keep]
    frame_id = data['frame_id'] if isinstance(data['frame_id'], str) else data['frame_id'][-1]
    gyro = data['angular_velocity'][keep]
    accel = data['linear_acceleration'][keep]
    if world_frame == 'ned':
        frame_id += '_ned'
        gyro, accel = frames.frd_from_flu(gyro), frames.frd_from_flu(accel)
    gyro_cov = data['angular_velocity_covariance'][keep].copy()
    accel_cov = data['linear_acceleration_covariance'][keep].copy()
    if world_frame == 'ned':  # FLU -> FRD flips the signs of the xy/xz off-diagonals too
        gyro_cov = frames.cov_flu_from_frd(gyro_cov.reshape(-1, 3, 3)).reshape(-1, 9)
        accel_cov = frames.cov_flu_from_frd(accel_cov.reshape(-1, 3, 3)).reshape(-1, 9)
    gyro_cov[:, [0, 4, 8]] += outputs['gyro_bias_var'][index]
    accel_cov[:, [0, 4, 8]] += outputs['accel_bias_var'][index]
    rows = encode_imu_array(
        t_ns[keep], frame_id, gyro=gyro - outputs['gyro_bias'][index],
        accel=accel - outputs['accel_bias'][index],
        orientation_xyzw=outputs['orientation_xyzw'][index],
        orientation_cov=outputs['orientation_covariance'][index], gyro_cov=gyro_cov,
        accel_cov=accel_cov)
    with BagWriter(path, flush_period_s=None, overwrite=overwrite) as writer:
        writer.add_topic(OUTPUT_IMU_TOPIC, alignment_msgs.IMU_TYPE, 'reliable')
        writer.add_topic(OUTPUT_STATUS_TOPIC, alignment_msgs.STATUS_TYPE, 'reliable')
        writer.write_many(OUTPUT_IMU_TOPIC, rows, t_ns[keep])
        for solution in solutions:
            summary = report.summary_of(solution, config)
            writer.write_message(OUTPUT_STATUS_TOPIC, alignment_msgs.status_msg(
                summary, solution.t_ns, frame_id), solution.t_ns)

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
``insalign characterize``: identify the noise of the IMU of a bag recorded at rest.

Per axis: the overlapping Allan deviation and its IEEE-952 reading (white noise, bias
instability, rate random walk, each with its 1-sigma fit uncertainty), the white noise the
filter sees at the IMU interval and at its period, and the noise class. Writes the Allan
deviation figure, Kalibr's ``imu.yaml`` and a ``fine_alignment`` parameter file.
"""

import json
import os
import sys

import numpy as np

OUTPUT_FILES = {'figure': 'allan_deviation.png', 'kalibr': 'imu.yaml',
                'params': 'fine_alignment_noise.yaml'}
"""Names of the files written to --output-dir."""


def add_parser(subparsers, name, help_text):
    """Register ``insalign characterize``."""
    parser = subparsers.add_parser(
        name, help=help_text, description=__doc__.split('\n\n')[0].strip().replace('``', ''),
        epilog='Record the IMU at rest, undisturbed: an hour or more to see the bias '
               'instability (at least 60 s for the white noise). The figures are per axis of '
               'the bag (FLU).')
    parser.add_argument('bag', metavar='BAG', help='input bag (.mcap) recorded at rest')
    parser.add_argument('--topic', default=None,
                        help='sensor_msgs/Imu topic (default: the only Imu topic, or '
                             '/imu/data_raw)')
    parser.add_argument('--output-dir', '-o', default='.', metavar='DIR',
                        help='where to write ' + ', '.join(OUTPUT_FILES.values())
                        + ' (default: the current directory)')
    parser.add_argument('--filter-period-s', type=float, default=1.0, metavar='S',
                        help='filter period whose time scale is evaluated [s] (default: 1)')
    parser.add_argument('--overwrite', action='store_true', help='replace existing files')
    parser.add_argument('--json', action='store_true',
                        help='make the last line of stdout one JSON object (no progress bar)')
    parser.set_defaults(func=run)
    return parser


def _fail(text, code=1):
    print(f'insalign characterize: error: {text}', file=sys.stderr)
    return code


def _progress(args):
    from tqdm import tqdm
    return tqdm(total=7, desc='characterize', unit='step', file=sys.stderr, leave=False,
                disable=args.json or not sys.stderr.isatty())


def run(args) -> int:
    """Characterize the bag; exit code 0 ok, 1 data problem, 2 bad options or outputs."""
    paths = {key: os.path.join(args.output_dir, name) for key, name in OUTPUT_FILES.items()}
    if not args.overwrite:
        existing = [p for p in paths.values() if os.path.exists(p)]
        if existing:
            return _fail(f'{existing[0]} exists (pass --overwrite to replace it)', 2)
    if not os.path.isdir(args.output_dir):
        return _fail(f'--output-dir {args.output_dir!r} is not a directory', 2)
    if not (np.isfinite(args.filter_period_s) and args.filter_period_s > 0.0):
        return _fail(f'--filter-period-s must be positive seconds, got {args.filter_period_s}',
                     2)
    from insalign_ros.bag import BagReadError
    from insalign_ros.core.noise.allan import identify_noise
    with _progress(args) as bar:
        bar.set_postfix_str('reading')
        try:
            data, bag_report = _read(args.bag, args.topic)
        except (BagReadError, OSError) as err:
            return _fail(str(err).splitlines()[0] if str(err) else repr(err))
        if bag_report.warnings:
            bar.clear()
            print(f'insalign characterize: warning: {bag_report.warning}', file=sys.stderr)
        bar.update(1)
        bar.set_postfix_str('Allan deviation')
        t_ns = data['stamp_ns']
        t_s = (t_ns - (t_ns[0] if t_ns.size else 0)) * 1e-9
        try:
            noise = identify_noise(t_s, data['linear_acceleration'], data['angular_velocity'],
                                   args.filter_period_s, progress=bar.update)
        except ValueError as err:
            return _fail(f'{os.fspath(args.bag)} ({bag_report.topic}): {err}')
    return _report(args, noise, bag_report, paths)


def _read(path, topic):
    """
    Read the stamps, rates and specific forces of the bag, batch by batch.

    The Allan deviation needs the whole record per axis: these three columns (56 bytes per
    sample) are all that is kept of it, not the file nor the other Imu fields.
    """
    from insalign_ros.bag.imu_stream import ImuStream
    fields = ('stamp_ns', 'angular_velocity', 'linear_acceleration')
    stream = ImuStream(path, topic, fields[1:])
    columns = {key: [] for key in fields}
    for batch in stream:
        for key in fields:
            columns[key].append(batch[key])
    data = {}
    for key in fields:  # one column at a time: the batches of the others are freed meanwhile
        parts = columns.pop(key)
        data[key] = (np.concatenate(parts) if parts else
                     np.empty((0,) if key == 'stamp_ns' else (0, 3),
                              dtype=np.int64 if key == 'stamp_ns' else float))
        del parts
    return data, stream.report


def _report(args, noise, bag_report, paths) -> int:
    from insalign_ros.reporting import allan_plot, noise_report
    bag_name = os.path.basename(os.fspath(args.bag))
    try:
        allan_plot.write_allan_figure(noise, paths['figure'], f'{bag_name} ({bag_report.topic})')
        for key, text in (('kalibr', noise_report.kalibr_yaml(noise, bag_report.topic)),
                          ('params', noise_report.params_yaml(noise, bag_name))):
            with open(paths[key], 'w', encoding='utf-8') as stream:
                stream.write(text)
    except OSError as err:
        return _fail(f'cannot write to {args.output_dir}: {err}', 2)
    if args.json:
        summary = noise_report.summary(noise)
        summary.update({'bag': os.fspath(args.bag), 'topic': bag_report.topic,
                        'truncated': bag_report.truncated, 'warnings': bag_report.warnings,
                        'files': paths, 'kalibr': noise_report.kalibr_imu(noise,
                                                                          bag_report.topic),
                        'fine_alignment': noise_report.fine_alignment_params(noise)})
        print(json.dumps(summary, sort_keys=True))
        return 0
    print(f'bag       {os.fspath(args.bag)}  ({bag_report.topic}, {noise.samples} samples, '
          f'{noise.duration_s:.1f} s at {noise.rate_hz:g} Hz)')
    print(noise_report.format_table(noise))
    for key, path in paths.items():
        print(f'{key:9s} {path}')
    return 0

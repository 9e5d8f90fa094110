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
``insalign sim``: simulate a static IMU and write a ROS 2 MCAP bag, as fast as possible.

The bag holds, on the IMU topic (default ``/imu/data_raw``, sensor-data QoS), REP-145
``sensor_msgs/Imu`` in FLU, and beside it the ground truth:

- ``<ns>/truth/config`` (std_msgs/String, once, transient-local): JSON of the site, true
  attitude, grade, every error figure, seed, rate, disturbances, drawn turn-on biases;
- ``<ns>/truth/orientation`` (geometry_msgs/QuaternionStamped, 1 Hz): FLU sensor w.r.t. ENU;
- ``<ns>/truth/accel_bias``, ``<ns>/truth/gyro_bias`` (geometry_msgs/Vector3Stamped, 1 Hz):
  true biases, FLU, SI.

Stamps run from ``--start-time-s`` (a fixed epoch by default): the same options give the same
file, byte for byte.
"""

import os
import sys
import time

import numpy as np

from insalign_ros.core.nav import frames
from insalign_ros.options import sim as sim_config
from insalign_ros.options.sim import ConfigError, TRUTH_TYPES

BLOCK_SAMPLES = 100_000
"""Samples simulated and encoded per block (bounds memory for long records)."""


def add_parser(subparsers, name, help_text):
    """Register ``insalign sim``."""
    parser = subparsers.add_parser(
        name, help=help_text, description=__doc__.split('\n\n')[0],
        epilog='Angles in degrees, aerospace convention (FRD body in NED): heading clockwise '
               'from true north, pitch nose-up, roll right-side-down. The bag is REP-145 FLU.')
    parser.add_argument('--output', '-o', required=True, metavar='BAG.mcap',
                        help='output bag (a single .mcap file)')
    parser.add_argument('--overwrite', action='store_true', help='replace an existing file')
    sim_config.add_arguments(parser)
    parser.set_defaults(func=run)
    return parser


def run(args) -> int:
    """Validate the options, write the bag, print one summary line; exit code."""
    try:
        config = sim_config.config_from_args(args).validate()
        if config.duration_s <= 0.0:
            raise ConfigError(sim_config.OPTIONS_BY_NAME['duration_s'],
                              f'must be positive seconds, got {config.duration_s}')
    except ConfigError as err:
        flag = f' ({err.option.flag})' if err.option is not None else ''
        print(f'insalign sim: error{flag}: {err}', file=sys.stderr)
        return 2
    if os.path.exists(args.output) and not args.overwrite:
        print(f'insalign sim: error: {args.output} exists (use --overwrite)', file=sys.stderr)
        return 2
    started = time.perf_counter()
    stats = write_sim_bag(config, args.output, overwrite=args.overwrite)
    elapsed = time.perf_counter() - started
    print(f'wrote {args.output}: {stats["imu_messages"]} Imu messages on {config.topic} '
          f'({config.duration_s:g} s at {config.rate_hz:g} Hz, {config.sensor_name}, seed '
          f'{config.seed}) + truth on {stats["truth_topics"]["orientation"].rsplit("/", 1)[0]}'
          f'/*, {os.path.getsize(args.output) / 1e6:.2f} MB in {elapsed:.2f} s')
    return 0


def write_sim_bag(config: sim_config.SimConfig, path, overwrite: bool = False) -> dict:
    """
    Simulate ``config`` and write it to the MCAP file ``path``; return counts and topics.

    Messages are written in stamp order (log time = stamp); at equal stamps the truth comes
    before the IMU sample it describes.
    """
    # Imported here so that `insalign --help` does not load the message packages.
    from insalign_ros.bag import imu_cdr
    from insalign_ros.bag.writer import BagWriter
    from insalign_ros.messages import imu as messages

    config.validate()
    simulator = config.simulator()
    topics = sim_config.truth_topics(config.topic)
    n_total = int(round(config.duration_s * config.rate_hz))
    counts = {'imu_messages': 0, 'truth_messages': 0}
    # No time-based flushing: chunk boundaries must not depend on wall time.
    with BagWriter(path, compression='zstd', flush_period_s=None, overwrite=overwrite) as bag:
        bag.add_topic(config.topic, imu_cdr.TYPE_NAME, qos='sensor_data')
        for key, type_name in TRUTH_TYPES.items():
            bag.add_topic(topics[key], type_name,
                          qos='transient_local' if key == 'config' else 'reliable')
        t0 = config.start_time_ns
        bag.write_message(topics['config'], messages.string_msg(config.truth_json(simulator)),
                          t0)
        counts['truth_messages'] += 1
        while simulator.samples_done < n_total:
            block = simulator.next_block(min(BLOCK_SAMPLES, n_total - simulator.samples_done))
            stamps = config.stamps_ns(block.first_index, len(block.t_s))
            if block.stamp_offset_s is not None:  # a preset's time-tag jitter
                stamps = stamps + np.round(block.stamp_offset_s * 1e9).astype(np.int64)
            fields = messages.rep145_imu_arrays(block.f_b, block.omega_ib_b,
                                                block.accel_noise_sd, block.gyro_noise_sd)
            rows = imu_cdr.encode_imu_array(stamps, config.frame_id, **fields)
            truth_idx = np.flatnonzero(sim_config.truth_sample_mask(block.t_s, config.rate_hz))
            bounds = list(truth_idx) + [len(stamps)]
            if not bounds or bounds[0] != 0:
                bounds.insert(0, 0)
            for start, stop in zip(bounds[:-1], bounds[1:]):
                if start in truth_idx:
                    counts['truth_messages'] += _write_truth(bag, messages, topics, config,
                                                             block, start, int(stamps[start]))
                bag.write_many(config.topic, rows[start:stop], stamps[start:stop])
            counts['imu_messages'] += len(stamps)
    counts['truth_topics'] = topics
    return counts


def _write_truth(bag, messages, topics, config, block, i, stamp_ns) -> int:
    """Write the truth of sample i of the block at stamp_ns; return the number of messages."""
    rot_nb = frames.rot_nb_from_rph(*block.rph_true[i])
    for key, msg in (
            ('orientation', messages.orientation_msg(stamp_ns, config.frame_id, rot_nb)),
            ('accel_bias', messages.body_vector_msg(stamp_ns, config.frame_id,
                                                    block.accel_bias_b[i])),
            ('gyro_bias', messages.body_vector_msg(stamp_ns, config.frame_id,
                                                   block.gyro_bias_b[i]))):
        bag.write_message(topics[key], msg, stamp_ns)
    return 3

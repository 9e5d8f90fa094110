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
Throughput of the bag I/O path for 60 000 ``sensor_msgs/Imu`` messages (600 s at 100 Hz).

Prints messages per second for the insalign codec, writer and reader, next to rclpy
``serialize_message`` / ``deserialize_message`` and rosbags' reader. Run::

    AMENT_PREFIX_PATH=.venv .venv/bin/python bench/bench_bag_io.py [--n 60000]
"""

import argparse
import os
import pathlib
import sys
import tempfile
import time

import numpy as np

from insalign_ros.bag import BagWriter, encode_imu, encode_imu_array, read_imu
from insalign_ros.bag.schema import ensure_ament_prefix_path

TOPIC = '/imu/data_raw'
T0 = 1_700_000_000_000_000_000


def _best(func, repeat):
    """Run ``func`` `repeat` times; return (best wall time [s], last result)."""
    best, result = float('inf'), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = func()
        best = min(best, time.perf_counter() - start)
    return best, result


def _sample(n):
    rng = np.random.default_rng(1)
    stamps = T0 + np.arange(n, dtype=np.int64) * 10_000_000
    return stamps, {
        'gyro': rng.normal(scale=1e-4, size=(n, 3)) + [0.0, 5e-5, -3e-5],
        'accel': rng.normal(scale=2e-3, size=(n, 3)) + [0.1, -0.05, 9.80],
        'gyro_cov': np.eye(3).reshape(9) * 1e-8,
        'accel_cov': np.eye(3).reshape(9) * 4e-6,
    }


def _write(path, rows, stamps):
    with BagWriter(path, flush_period_s=None, overwrite=True) as bag:
        bag.add_topic(TOPIC, 'sensor_msgs/msg/Imu', 'sensor_data')
        bag.write_many(TOPIC, rows, stamps)


def _write_single(path, msgs, stamps):
    with BagWriter(path, flush_period_s=None, overwrite=True) as bag:
        bag.add_topic(TOPIC, 'sensor_msgs/msg/Imu', 'sensor_data')
        for data, t in zip(msgs, stamps.tolist()):
            bag.write(TOPIC, data, t)


def _rclpy_messages(msgs):
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu
    return [deserialize_message(m, Imu) for m in msgs]


def _rosbags_read(path):
    from rosbags.highlevel import AnyReader
    with AnyReader([pathlib.Path(path)]) as bag:
        return [bag.deserialize(data, conn.msgtype) for conn, _, data in bag.messages()]


def main(argv=None):
    """Run the benchmark and print one line per operation."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--n', type=int, default=60_000, help='number of Imu messages')
    parser.add_argument('--repeat', type=int, default=3, help='repetitions (best is kept)')
    args = parser.parse_args(argv)
    ensure_ament_prefix_path()
    n, repeat = args.n, args.repeat
    stamps, fields = _sample(n)

    def line(name, seconds, note=''):
        print(f'{name:<44} {n / seconds:>12,.0f} msg/s {seconds * 1e3:>9.1f} ms  {note}')

    print(f'{n} sensor_msgs/Imu messages, best of {repeat}')
    seconds, rows = _best(lambda: encode_imu_array(stamps, 'imu_link', **fields), repeat)
    line('encode_imu_array (numpy rows)', seconds)
    seconds, msgs = _best(lambda: encode_imu(stamps, 'imu_link', **fields), repeat)
    line('encode_imu (list of bytes)', seconds, f'{len(msgs[0])} B each')
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, 'bench.mcap')
        seconds, _ = _best(lambda: _write(path, rows, stamps), repeat)
        line('BagWriter.write_many, zstd', seconds, f'{os.path.getsize(path) / 1e6:.2f} MB')
        seconds, _ = _best(lambda: _write_single(path, msgs, stamps), repeat)
        line('BagWriter.write per message, zstd', seconds)
        seconds, _ = _best(lambda: (_write(path, encode_imu_array(stamps, 'imu_link', **fields),
                                           stamps)), repeat)
        line('encode + write (end to end)', seconds)
        seconds, (arrays, report) = _best(lambda: read_imu(path), repeat)
        assert report.message_count == n and np.array_equal(arrays['stamp_ns'], stamps)
        line('read_imu (read + decode)', seconds)
        try:
            from rclpy.serialization import serialize_message
        except ImportError:
            print('rclpy not available: reference figures skipped', file=sys.stderr)
            return 0
        imu_msgs = _rclpy_messages(msgs)
        seconds, _ = _best(lambda: [serialize_message(m) for m in imu_msgs], 1)
        line('rclpy serialize_message (reference)', seconds)
        seconds, _ = _best(lambda: _rclpy_messages(msgs), 1)
        line('rclpy deserialize_message (reference)', seconds)
        try:
            seconds, out = _best(lambda: _rosbags_read(path), 1)
        except ImportError:
            print('rosbags not available: reference skipped', file=sys.stderr)
        else:
            assert len(out) == n
            line('rosbags AnyReader read + deserialize (ref.)', seconds)
    return 0


if __name__ == '__main__':
    sys.exit(main())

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
"""ImuStream: read_imu's messages, in read_imu's order, batch by batch (issue 16, streaming)."""

import numpy as np
import pytest

from insalign_ros.bag import BagWriter, imu_cdr, read_imu
from insalign_ros.bag.imu_stream import IMU_FIELDS, ImuStream

T0 = 1_700_000_000_000_000_000
IMU = '/imu/data_raw'


def _bag(path, rng, stamps, log_times, frame_ids=None, chunk_size=16 * 1024):
    n = len(stamps)
    fields = {'gyro': rng.normal(scale=1e-4, size=(n, 3)),
              'accel': rng.normal(scale=1e-3, size=(n, 3)) + [0.0, 0.0, 9.81]}
    with BagWriter(path, chunk_size=chunk_size, flush_period_s=None) as bag:
        bag.add_topic(IMU, 'sensor_msgs/msg/Imu', 'sensor_data')
        bag.add_topic('/other', 'sensor_msgs/msg/Imu', 'sensor_data')
        for i in range(0, n, 100):
            frame = 'imu_link' if frame_ids is None else frame_ids[i // 100]
            rows = imu_cdr.encode_imu_array(stamps[i:i + 100], frame,
                                            **{k: v[i:i + 100] for k, v in fields.items()})
            bag.write_many(IMU, rows, log_times[i:i + 100])
            bag.write_many('/other', rows[:1], log_times[i:i + 1])
    return path


def _joined(batches, key):
    values = [b[key] for b in batches]
    if isinstance(values[0], np.ndarray):
        return np.concatenate(values)
    return [name for b, v in zip(batches, values)
            for name in ([v] * b['stamp_ns'].size if isinstance(v, str) else v)]


def _assert_same_as_read_imu(path, batch, fields=None, topic=IMU):
    expected, report = read_imu(path, topic)
    stream = ImuStream(path, topic, fields, batch=batch)
    batches = list(stream)
    assert all(b['stamp_ns'].size >= batch for b in batches[:-1])
    assert stream.report == report
    for key in ('stamp_ns', 'log_time_ns') + (IMU_FIELDS if fields is None else tuple(fields)):
        assert np.array_equal(_joined(batches, key), expected[key]), key
    assert set(batches[0]) == {'stamp_ns', 'frame_id', 'log_time_ns'} | set(
        IMU_FIELDS if fields is None else fields)
    frames = _joined(batches, 'frame_id')
    expected_frames = expected['frame_id']
    if isinstance(expected_frames, str):
        expected_frames = [expected_frames] * len(frames)
    assert frames == expected_frames
    last = expected_frames[-1] if expected_frames else ''
    assert stream.last_frame_id() == last
    return batches


@pytest.mark.parametrize('batch', [1, 700, 10**6])
def test_in_order_bag_is_read_imu_in_batches(tmp_path, rng, batch):
    stamps = T0 + np.arange(3000, dtype=np.int64) * 10_000_000
    path = _bag(tmp_path / 'a.mcap', rng, stamps, stamps)
    batches = _assert_same_as_read_imu(path, batch)
    assert len(batches) == 1 if batch > 3000 else len(batches) > 1
    _assert_same_as_read_imu(path, 500, fields=('angular_velocity',))


def test_chunks_out_of_log_time_order_are_merged_as_read_imu_merges_them(tmp_path, rng):
    # Blocks of 100 written in a shuffled order, with ties: chunks overlap in time.
    blocks = rng.permutation(30)
    log_times = np.concatenate([T0 + (b * 100 + np.arange(100) // 2) * 10_000_000
                                for b in blocks]).astype(np.int64)
    stamps = log_times + 5
    frames = [f'imu_{b % 3}' for b in range(30)]
    path = _bag(tmp_path / 'b.mcap', rng, stamps, log_times, frame_ids=frames)
    expected, _ = read_imu(path, IMU)
    assert np.any(np.diff(expected['log_time_ns']) == 0)  # the ties are there
    for batch in (1, 250, 10**6):
        _assert_same_as_read_imu(path, batch)


def test_empty_topic_and_unknown_fields(tmp_path, rng):
    stamps = T0 + np.arange(200, dtype=np.int64) * 10_000_000
    path = _bag(tmp_path / 'c.mcap', rng, stamps, stamps)
    with pytest.raises(ValueError, match='unknown Imu fields'):
        ImuStream(path, IMU, ('velocity',))
    with BagWriter(tmp_path / 'empty.mcap', flush_period_s=None) as bag:
        bag.add_topic(IMU, 'sensor_msgs/msg/Imu', 'sensor_data')
    stream = ImuStream(tmp_path / 'empty.mcap')
    assert list(stream) == [] and stream.report.message_count == 0
    assert stream.last_frame_id() == ''

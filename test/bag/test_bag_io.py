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
"""Round trips of BagWriter / reader through rosbags, mcap and insalign's own reader."""

import errno
import os
import pathlib
import shutil
import time

import numpy as np
import pytest
import yaml

from insalign_ros.bag import bag_summary, BagReadError, BagWriteError, BagWriter, iter_bag
from insalign_ros.bag import imu_cdr, qos, read_imu, reader, writer

T0 = 1_700_000_000_000_000_000
N_IMU = 3000
IMU = '/imu/data_raw'


def _imu_arrays(rng, n=N_IMU):
    stamps = T0 + np.arange(n, dtype=np.int64) * 10_000_000
    return stamps, {'gyro': rng.normal(scale=1e-4, size=(n, 3)),
                    'accel': rng.normal(scale=1e-3, size=(n, 3)) + [0.0, 0.0, 9.81],
                    'gyro_cov': np.eye(3).reshape(9) * 1e-8,
                    'accel_cov': np.eye(3).reshape(9) * 1e-6}


def _write_bag(path, stamps, fields, *, chunk_size=64 * 1024, flush_period_s=None, **kwargs):
    """Imu (vectorized) plus String and DiagnosticArray (rclpy) messages, in log-time order."""
    pytest.importorskip('rclpy')
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from std_msgs.msg import String
    rows = imu_cdr.encode_imu_array(stamps, 'imu_link', **fields)
    with BagWriter(path, chunk_size=chunk_size, flush_period_s=flush_period_s, **kwargs) as bag:
        bag.add_topic(IMU, 'sensor_msgs/msg/Imu', 'sensor_data')
        bag.add_topic('chatter', 'std_msgs/msg/String')
        bag.add_topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray')
        for block in range(0, len(stamps), 500):
            t = int(stamps[block])
            bag.write_message('/chatter', String(data=f'block {block}'), t)
            diag = DiagnosticArray()
            diag.header.frame_id = 'ab'
            diag.header.stamp.sec = t // 10**9
            diag.status = [DiagnosticStatus(level=b'\x01', name='imu', message=f'ok {block}',
                                            values=[KeyValue(key='n', value=str(block))])]
            bag.write_message('/diagnostics', diag, t)
            bag.write_many(IMU, rows[block:block + 500], stamps[block:block + 500])
    return rows


@pytest.fixture
def bag_file(tmp_path, rng):
    stamps, fields = _imu_arrays(rng)
    path = tmp_path / 'test.mcap'
    rows = _write_bag(path, stamps, fields)
    return path, stamps, fields, rows


def test_rosbags_reads_everything(bag_file):
    highlevel = pytest.importorskip('rosbags.highlevel')
    path, stamps, fields, rows = bag_file
    imu_t, gyro, accel, strings, diags, raw = [], [], [], [], [], []
    with highlevel.AnyReader([pathlib.Path(path)]) as bag:
        assert bag.message_count == N_IMU + 2 * 6
        qos_by_topic = {c.topic: c.ext.offered_qos_profiles[0] for c in bag.connections}
        assert qos_by_topic[IMU].reliability.name == 'BEST_EFFORT'
        assert qos_by_topic['/chatter'].reliability.name == 'RELIABLE'
        for conn, t, data in bag.messages():
            msg = bag.deserialize(data, conn.msgtype)
            if conn.topic == IMU:
                imu_t.append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
                gyro.append([msg.angular_velocity.x, msg.angular_velocity.y,
                             msg.angular_velocity.z])
                accel.append(msg.linear_acceleration.z)
                raw.append(bytes(data))
            elif conn.topic == '/chatter':
                strings.append(msg.data)
            else:
                diags.append((msg.header.frame_id, msg.status[0].message,
                              msg.status[0].values[0].value))
    assert np.array_equal(imu_t, stamps)
    assert np.array_equal(gyro, fields['gyro'])
    assert np.array_equal(accel, fields['accel'][:, 2])
    assert raw == [bytes(r) for r in rows]
    assert strings == [f'block {b}' for b in range(0, N_IMU, 500)]
    assert diags == [('ab', f'ok {b}', str(b)) for b in range(0, N_IMU, 500)]


def test_own_reader_matches(bag_file):
    path, stamps, fields, rows = bag_file
    arrays, report = read_imu(path, topic='imu/data_raw')
    assert not report.truncated and report.finalized and report.warnings == []
    assert report.message_count == N_IMU and report.topic == IMU
    assert arrays['frame_id'] == 'imu_link'
    assert np.array_equal(arrays['stamp_ns'], stamps)
    assert np.array_equal(arrays['log_time_ns'], stamps)
    assert np.array_equal(arrays['angular_velocity'], fields['gyro'])
    assert np.array_equal(arrays['linear_acceleration'], fields['accel'])
    assert np.array_equal(arrays['angular_velocity_covariance'][5], fields['gyro_cov'])
    messages = list(iter_bag(path))
    assert len(messages) == N_IMU + 12
    times = [m[2] for m in messages]
    assert times == sorted(times)
    imu = [m[3] for m in messages if m[0] == IMU]
    assert imu == [bytes(r) for r in rows]
    assert {m[1] for m in messages if m[0] == '/chatter'} == {'std_msgs/msg/String'}
    assert [m[0] for m in iter_bag(path, topics=['/diagnostics'])] == ['/diagnostics'] * 6


def test_mcap_records_and_rosbag2_metadata(bag_file):
    mcap_reader = pytest.importorskip('mcap.reader')
    path = bag_file[0]
    with open(path, 'rb') as stream:
        bag = mcap_reader.make_reader(stream, validate_crcs=True)
        header = bag.get_header()
        assert (header.profile, header.library) == ('ros2', writer.LIBRARY)
        summary = bag.get_summary()
        assert summary.statistics.message_count == N_IMU + 12
        assert len(summary.chunk_indexes) > 3
        channels = {c.topic: c for c in summary.channels.values()}
        imu = channels[IMU]
        assert imu.message_encoding == 'cdr'
        assert set(imu.metadata) == {'offered_qos_profiles', 'topic_type_hash'}
        assert imu.metadata['offered_qos_profiles'] == qos.SENSOR_DATA_QOS_YAML
        assert imu.metadata['topic_type_hash'].startswith('RIHS01_7d9a00ff')
        imu_schema = summary.schemas[imu.schema_id]
        assert (imu_schema.name, imu_schema.encoding) == ('sensor_msgs/msg/Imu', 'ros2msg')
        assert len(imu_schema.data) == 2756
        n = sum(1 for _ in bag.iter_messages(log_time_order=True))
        assert n == N_IMU + 12
        records = [m for m in bag.iter_metadata() if m.name == 'rosbag2']
    assert len(records) == 1
    meta = yaml.safe_load(records[0].metadata['serialized_metadata'])
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['ros_distro'] == 'jazzy' and meta['compression_format'] == ''
    assert meta['message_count'] == N_IMU + 12
    assert meta['starting_time']['nanoseconds_since_epoch'] == T0
    assert meta['duration']['nanoseconds'] == (N_IMU - 1) * 10_000_000
    assert meta['relative_file_paths'] == ['test.mcap']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    assert counts == {IMU: N_IMU, '/chatter': 6, '/diagnostics': 6}
    imu_meta = meta['topics_with_message_count'][0]['topic_metadata']
    assert imu_meta['offered_qos_profiles'] == yaml.safe_load(qos.SENSOR_DATA_QOS_YAML)
    assert imu_meta['type_description_hash'] == imu.metadata['topic_type_hash']


def test_deterministic_bytes(tmp_path, rng):
    stamps, fields = _imu_arrays(rng, 1200)
    for name in ('a', 'b'):  # the file name is part of the rosbag2 metadata
        (tmp_path / name).mkdir()
        _write_bag(tmp_path / name / 'bag.mcap', stamps, fields)
    first, second = ((tmp_path / name / 'bag.mcap').read_bytes() for name in ('a', 'b'))
    assert first == second


def test_single_writes_equal_bulk_writes(tmp_path, rng):
    stamps, fields = _imu_arrays(rng, 700)
    msgs = imu_cdr.encode_imu(stamps, 'imu', **fields)
    for name, bulk in (('bulk', True), ('single', False)):
        (tmp_path / name).mkdir()
        with BagWriter(tmp_path / name / 'bag.mcap', chunk_size=20_000,
                       flush_period_s=None) as bag:
            bag.add_topic(IMU, 'sensor_msgs/msg/Imu', 'sensor_data')
            if bulk:
                bag.write_many(IMU, msgs, stamps)
            else:
                for data, t in zip(msgs, stamps.tolist()):
                    bag.write(IMU, data, t)
    bulk, single = ((tmp_path / name / 'bag.mcap').read_bytes() for name in ('bulk', 'single'))
    assert bulk == single


def test_truncated_file_is_read_partially(bag_file, tmp_path):
    path, stamps, fields, _ = bag_file
    data = path.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:int(len(data) * 0.6)])
    arrays, report = read_imu(cut)
    assert report.truncated and 'truncated' in report.warning
    assert 0.4 * N_IMU < report.message_count < N_IMU
    k = report.message_count
    assert np.array_equal(arrays['stamp_ns'], stamps[:k])
    assert np.array_equal(arrays['angular_velocity'], fields['gyro'][:k])
    summary = bag_summary(cut)
    assert summary.truncated and not summary.finalized
    assert {t.name for t in summary.topics} == {IMU, '/chatter', '/diagnostics'}
    assert summary.message_count == sum(1 for _ in iter_bag(cut))
    for fraction in (0.0001, 0.01, 0.3, 0.9, 0.999):  # every cut point is survivable
        cut.write_bytes(data[:max(8, int(len(data) * fraction))])
        try:
            arrays, report = read_imu(cut)
        except BagReadError as err:
            assert 'no sensor_msgs/msg/Imu topic' in str(err)
        else:
            assert report.truncated
            assert np.array_equal(arrays['stamp_ns'], stamps[:report.message_count])


def test_unfinished_file_is_valid_mcap(tmp_path, rng):
    """A writer that was never closed leaves a footer-terminated file (what SIGKILL leaves)."""
    highlevel = pytest.importorskip('rosbags.highlevel')
    stamps, fields = _imu_arrays(rng, 1000)
    bag = BagWriter(tmp_path / 'live.mcap', flush_period_s=None)
    bag.add_topic(IMU, 'sensor_msgs/msg/Imu', 'sensor_data')
    bag.write_many(IMU, imu_cdr.encode_imu_array(stamps[:600], 'imu', gyro=fields['gyro'][:600],
                                                 accel=fields['accel'][:600]), stamps[:600])
    bag.flush()
    bag.write(IMU, imu_cdr.encode_imu(stamps[600:601], 'imu', gyro=[0, 0, 0],
                                      accel=[0, 0, 0])[0], int(stamps[600]))
    snapshot = tmp_path / 'snapshot.mcap'
    shutil.copy(tmp_path / 'live.mcap', snapshot)
    bag.close()
    assert bag.flushed_message_count == 601
    with highlevel.AnyReader([snapshot]) as rb:
        assert rb.message_count == 600
    arrays, report = read_imu(snapshot)
    assert report.message_count == 600 and not report.truncated and not report.finalized
    assert np.array_equal(arrays['angular_velocity'], fields['gyro'][:600])
    assert read_imu(tmp_path / 'live.mcap')[1].message_count == 601


def test_not_mcap_empty_and_unknown_topic(bag_file, tmp_path):
    garbage = tmp_path / 'garbage.mcap'
    garbage.write_bytes(b'this is not an mcap file at all' * 10)
    with pytest.raises(BagReadError, match='not an MCAP file'):
        read_imu(garbage)
    empty = tmp_path / 'empty.mcap'
    empty.write_bytes(b'')
    with pytest.raises(BagReadError, match='empty'):
        bag_summary(empty)
    with pytest.raises(BagReadError, match='cannot read'):
        list(iter_bag(tmp_path / 'missing.mcap'))
    path = bag_file[0]
    with pytest.raises(BagReadError, match="available topics: .*'/chatter'") as info:
        read_imu(path, topic='/nope')
    assert '\n' not in str(info.value)
    with pytest.raises(BagReadError, match='not sensor_msgs/msg/Imu'):
        read_imu(path, topic='/chatter')
    with pytest.raises(BagReadError, match='/nope'):
        list(iter_bag(path, topics='/nope'))
    assert issubclass(BagReadError, ValueError)


def test_corrupt_chunk_is_skipped_with_warning(bag_file, tmp_path):
    mcap_reader = pytest.importorskip('mcap.reader')
    path, stamps, _, _ = bag_file
    with open(path, 'rb') as stream:
        second = mcap_reader.make_reader(stream).get_summary().chunk_indexes[1]
    data = bytearray(path.read_bytes())
    middle = second.chunk_start_offset + second.chunk_length // 2
    data[middle:middle + 64] = bytes(64)
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(bytes(data))
    arrays, report = read_imu(bad)
    assert 'corrupt chunk' in report.warning and not report.truncated
    assert 0 < report.message_count < N_IMU
    assert np.all(np.isin(arrays['stamp_ns'], stamps))


def test_write_errors(tmp_path, monkeypatch):
    path = tmp_path / 'x.mcap'
    path.write_bytes(b'old')
    with pytest.raises(BagWriteError) as info:
        BagWriter(path)
    assert info.value.errno == errno.EEXIST and info.value.filename == str(path)
    with pytest.raises(BagWriteError, match='cannot write bag') as info:
        BagWriter(tmp_path / 'no_dir' / 'x.mcap')
    assert info.value.errno == errno.ENOENT and isinstance(info.value, OSError)
    if os.path.exists('/dev/full'):
        with pytest.raises(BagWriteError) as info:
            BagWriter('/dev/full', overwrite=True)
        assert info.value.errno == errno.ENOSPC
    bag = BagWriter(path, overwrite=True, flush_period_s=None)
    bag.add_topic('/s', 'std_msgs/msg/String')

    def full(*args):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(writer.os, 'pwrite', full)
    bag.write('/s', b'\x00\x01\x00\x00\x01\x00\x00\x00\x00', T0)
    with pytest.raises(BagWriteError, match='No space left') as first:
        bag.flush()
    for action in (lambda: bag.write('/s', b'\x00\x01\x00\x00\x01\x00\x00\x00\x00', T0),
                   bag.flush, lambda: bag.add_topic('/t', 'std_msgs/msg/String')):
        with pytest.raises(BagWriteError) as again:
            action()
        assert str(again.value) == str(first.value)
    bag.close()
    monkeypatch.undo()
    assert bag_summary(path).message_count == 0  # the header made it: still an MCAP file


def test_writer_argument_errors(tmp_path):
    with BagWriter(tmp_path / 'a.mcap', flush_period_s=None) as bag:
        bag.add_topic('/imu', 'sensor_msgs/msg/Imu', 'sensor_data')
        assert bag.add_topic('imu', 'sensor_msgs/msg/Imu') == 1
        with pytest.raises(ValueError, match='already has type'):
            bag.add_topic('/imu', 'std_msgs/msg/String')
        with pytest.raises(ValueError, match='`topic`'):
            bag.write('/other', b'', T0)
        with pytest.raises(ValueError, match='`log_time_ns`'):
            bag.write('/imu', b'', -5)
        with pytest.raises(ValueError, match='`qos`'):
            bag.add_topic('/x', 'std_msgs/msg/String', qos='fastest')
        with pytest.raises(ValueError, match='`log_time_ns`'):
            bag.write_many('/imu', [b'a', b'b'], [1])
    with pytest.raises(ValueError, match='closed'):
        bag.write('/imu', b'', T0)
    with pytest.raises(ValueError, match='`compression`'):
        BagWriter(tmp_path / 'b.mcap', compression='lz4')


def test_qos_strings_and_uncompressed(tmp_path):
    reliable = yaml.safe_load(qos.RELIABLE_QOS_YAML)
    assert reliable[0]['reliability'] == 'reliable' and reliable[0]['history'] == 'unknown'
    assert qos.RELIABLE_QOS_YAML.startswith('- history: unknown\n  depth: 0\n')
    assert not qos.RELIABLE_QOS_YAML.endswith('\n')
    custom = qos.offered_qos_yaml([qos.qos_profile('best_effort', history='keep_last',
                                                   depth=5)])
    path = tmp_path / 'plain.mcap'
    with BagWriter(path, compression=None, flush_period_s=None,
                   custom_data={'run': 'test 1'}) as bag:
        bag.add_topic('/a', 'rosgraph_msgs/msg/Clock', custom)
        bag.add_topic('/b', 'geometry_msgs/msg/QuaternionStamped', 'transient_local')
        bag.write('/a', b'\x00\x01\x00\x00' + bytes(8), T0)
    summary = bag_summary(path)
    assert summary.compression == 'none' and summary.message_count == 1
    assert summary.topics[0].offered_qos_profiles == custom
    parsed = yaml.safe_load(reader._Bag(path).metadata['rosbag2']['serialized_metadata'])
    assert parsed['custom_data'] == {'run': 'test 1'}
    assert parsed['topics_with_message_count'][0]['topic_metadata'][
        'offered_qos_profiles'][0]['depth'] == 5


def test_custom_interface_topic(tmp_path):
    from insalign_ros.bag import schema
    try:
        schema.message_definition('insalign_interfaces/msg/AlignmentStatus')
    except schema.DefinitionNotFoundError:
        pytest.skip('insalign_interfaces is not installed')
    path = tmp_path / 'status.mcap'
    with BagWriter(path, flush_period_s=None) as bag:
        bag.add_topic('/fine_alignment/status', 'insalign_interfaces/msg/AlignmentStatus',
                      'transient_local')
    summary = bag_summary(path)
    assert summary.topics[0].type_name == 'insalign_interfaces/msg/AlignmentStatus'
    assert summary.topics[0].type_hash.startswith('RIHS01_')


def test_idle_writer_is_flushed_by_its_timer(tmp_path):
    """Messages reach the disk within flush_period_s even if no further write comes."""
    path = tmp_path / 'idle.mcap'
    stamps = T0 + np.arange(10, dtype=np.int64)
    bag = BagWriter(path, flush_period_s=0.2)
    bag.add_topic(IMU, 'sensor_msgs/msg/Imu', 'sensor_data')
    bag.write_many(IMU, imu_cdr.encode_imu(stamps, 'imu', gyro=[0, 0, 0], accel=[0, 0, 0]),
                   stamps)
    assert bag.flushed_message_count == 0
    deadline = time.monotonic() + 5.0
    while bag.flushed_message_count < 10 and time.monotonic() < deadline:
        time.sleep(0.05)
    snapshot = tmp_path / 'snapshot.mcap'
    shutil.copy(path, snapshot)
    bag.close()
    assert read_imu(snapshot)[1].message_count == 10


def test_yaml_like_yaml_cpp():
    text = qos.yaml_cpp_dump({'version': 9, 'files': [], 'topics': [{'name': '/a', 'q': []}],
                              'empty': '', 'custom_data': None})
    assert text == ('version: 9\nfiles:\n  []\ntopics:\n  - name: /a\n    q:\n      []\n'
                    'empty: ""\ncustom_data: ~')
    assert yaml.safe_load(text)['topics'][0] == {'name': '/a', 'q': []}
    assert qos.resolve_qos('') == ('[]', [])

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
"""Tests of the vectorized Imu CDR codec against rclpy and rosbags."""

import numpy as np
import pytest

from insalign_ros.bag import imu_cdr

FRAME_IDS = [''.join(chr(ord('a') + i) for i in range(k)) for k in range(10)]
T0 = 1_700_000_000_000_000_000


def _fields(rng, n):
    return {
        'gyro': rng.normal(size=(n, 3)),
        'accel': rng.normal(size=(n, 3)),
        'orientation_xyzw': rng.normal(size=(n, 4)),
        'orientation_cov': rng.normal(size=(n, 9)),
        'gyro_cov': rng.normal(size=9),
        'accel_cov': rng.normal(size=(n, 9)),
    }


def _stamps(rng, n):
    return T0 + np.sort(rng.integers(0, 10**12, size=n))


def _padding_mask(frame_id):
    """Return a mask that is True at the alignment padding bytes of an Imu CDR message."""
    str_len = len(frame_id.encode()) + 1
    size = imu_cdr.message_size(str_len - 1)
    mask = np.zeros(size, dtype=bool)
    mask[2:4] = True  # encapsulation options
    mask[16 + str_len:imu_cdr._doubles_offset(str_len)] = True
    return mask


def _msg_arrays(msg):
    return {
        'stamp_ns': msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
        'orientation': [msg.orientation.x, msg.orientation.y, msg.orientation.z,
                        msg.orientation.w],
        'angular_velocity': [msg.angular_velocity.x, msg.angular_velocity.y,
                             msg.angular_velocity.z],
        'linear_acceleration': [msg.linear_acceleration.x, msg.linear_acceleration.y,
                                msg.linear_acceleration.z],
        'orientation_covariance': list(msg.orientation_covariance),
        'angular_velocity_covariance': list(msg.angular_velocity_covariance),
        'linear_acceleration_covariance': list(msg.linear_acceleration_covariance),
    }


def _expected(fields, stamps, i):
    gyro_cov = np.broadcast_to(fields['gyro_cov'], (len(stamps), 9))
    return {
        'stamp_ns': int(stamps[i]),
        'orientation': fields['orientation_xyzw'][i].tolist(),
        'angular_velocity': fields['gyro'][i].tolist(),
        'linear_acceleration': fields['accel'][i].tolist(),
        'orientation_covariance': fields['orientation_cov'][i].tolist(),
        'angular_velocity_covariance': gyro_cov[i].tolist(),
        'linear_acceleration_covariance': fields['accel_cov'][i].tolist(),
    }


@pytest.mark.parametrize('frame_id', FRAME_IDS)
def test_round_trip_with_rclpy(frame_id, rng):
    pytest.importorskip('rclpy')
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import Imu
    n = 6
    stamps, fields = _stamps(rng, n), _fields(rng, n)
    encoded = imu_cdr.encode_imu(stamps, frame_id, **fields)
    mask = _padding_mask(frame_id)
    ours = np.frombuffer(b''.join(encoded), dtype=np.uint8).reshape(n, -1)
    assert not ours[:, mask[:ours.shape[1]]].any(), 'padding must be zero'
    ref = []
    for i, data in enumerate(encoded):
        msg = deserialize_message(data, Imu)
        assert msg.header.frame_id == frame_id
        assert _msg_arrays(msg) == _expected(fields, stamps, i)
        ref.append(serialize_message(msg))
        theirs = np.frombuffer(ref[-1], dtype=np.uint8)
        assert theirs.shape == ours[i].shape
        assert np.array_equal(theirs[~mask], ours[i][~mask])
    decoded = imu_cdr.decode_imu(ref)
    assert decoded['frame_id'] == frame_id
    assert np.array_equal(decoded['stamp_ns'], stamps)
    assert np.array_equal(decoded['angular_velocity'], fields['gyro'])
    assert np.array_equal(decoded['linear_acceleration'], fields['accel'])
    assert np.array_equal(decoded['orientation'], fields['orientation_xyzw'])
    assert np.array_equal(decoded['orientation_covariance'], fields['orientation_cov'])
    assert np.array_equal(decoded['angular_velocity_covariance'],
                          np.broadcast_to(fields['gyro_cov'], (n, 9)))
    assert np.array_equal(decoded['linear_acceleration_covariance'], fields['accel_cov'])


@pytest.mark.parametrize('frame_id', ['', 'imu', 'imu_link', 'base_imu_frame'])
def test_against_rosbags(frame_id, rng):
    stores = pytest.importorskip('rosbags.typesys')
    typestore = stores.get_typestore(stores.Stores.ROS2_JAZZY)
    n = 4
    stamps, fields = _stamps(rng, n), _fields(rng, n)
    encoded = imu_cdr.encode_imu(stamps, frame_id, **fields)
    theirs = []
    for i, data in enumerate(encoded):
        msg = typestore.deserialize_cdr(data, 'sensor_msgs/msg/Imu')
        assert msg.header.frame_id == frame_id
        assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == stamps[i]
        assert np.array_equal(msg.orientation_covariance, fields['orientation_cov'][i])
        assert msg.linear_acceleration.z == fields['accel'][i, 2]
        theirs.append(typestore.serialize_cdr(msg, 'sensor_msgs/msg/Imu'))
    assert theirs == encoded  # rosbags writes zero padding too: byte-identical


def test_big_endian_and_mixed_frames(rng):
    n = 5
    stamps, fields = _stamps(rng, n), _fields(rng, n)
    little = imu_cdr.encode_imu(stamps, 'a', **fields)
    big = imu_cdr.encode_imu(stamps, 'other_frame', big_endian=True, **fields)
    assert big[0][:4] == b'\x00\x00\x00\x00' and little[0][:4] == b'\x00\x01\x00\x00'
    decoded = imu_cdr.decode_imu(little + big)
    assert decoded['frame_id'] == ['a'] * n + ['other_frame'] * n
    assert np.array_equal(decoded['stamp_ns'], np.concatenate([stamps, stamps]))
    assert np.array_equal(decoded['angular_velocity'], np.vstack([fields['gyro']] * 2))


def test_only_the_fields_asked_for(rng):
    n = 7
    stamps, fields = _stamps(rng, n), _fields(rng, n)
    messages = imu_cdr.encode_imu(stamps, 'a', **fields) + imu_cdr.encode_imu(
        stamps, 'other_frame', big_endian=True, **fields)
    buf = b''.join(messages)
    lengths = np.array([len(m) for m in messages])
    offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    whole = imu_cdr.decode_imu_segments([(buf, offsets, lengths)])
    asked = ('angular_velocity', 'linear_acceleration_covariance')
    some = imu_cdr.decode_imu_segments([(buf, offsets, lengths)], asked)
    assert set(some) == {'stamp_ns', 'frame_id', *asked}
    for key in ('stamp_ns', *asked):
        assert np.array_equal(some[key], whole[key])
    assert some['frame_id'] == whole['frame_id'] == ['a'] * n + ['other_frame'] * n
    with pytest.raises(ValueError, match='orientation_cov'):
        imu_cdr.decode_imu_segments([(buf, offsets, lengths)], ['orientation_cov'])
    bad = bytearray(buf)
    bad[0] = 7  # unsupported encapsulation: found when no field of it is asked for, too
    with pytest.raises(imu_cdr.CdrDecodeError, match='encapsulation'):
        imu_cdr.decode_imu_segments([(bytes(bad), offsets, lengths)], ['angular_velocity'])


def test_deterministic_and_defaults():
    stamps = T0 + np.arange(3) * 10_000_000
    a = imu_cdr.encode_imu(stamps, 'imu', gyro=[0.0, 0.0, 1e-5], accel=[0.0, 0.0, 9.8])
    b = imu_cdr.encode_imu(stamps, 'imu', gyro=[0.0, 0.0, 1e-5], accel=[0.0, 0.0, 9.8])
    assert a == b and len(a[0]) == imu_cdr.message_size(3)
    decoded = imu_cdr.decode_imu(a)
    assert np.array_equal(decoded['orientation'][0], [0.0, 0.0, 0.0, 1.0])
    assert decoded['orientation_covariance'][0, 0] == -1.0
    empty = imu_cdr.decode_imu([])
    assert empty['stamp_ns'].shape == (0,) and empty['angular_velocity'].shape == (0, 3)
    pre_epoch = imu_cdr.decode_imu(imu_cdr.encode_imu([-1], '', gyro=[0, 0, 0], accel=[0, 0, 0]))
    assert pre_epoch['stamp_ns'][0] == -1


def test_malformed_messages_are_rejected():
    good = imu_cdr.encode_imu([T0], 'imu', gyro=[0, 0, 0], accel=[0, 0, 0])[0]
    with pytest.raises(imu_cdr.CdrDecodeError, match='too short'):
        imu_cdr.decode_imu([good, good[:100]])
    bad_len = bytearray(good)
    bad_len[12:16] = (10_000).to_bytes(4, 'little')
    with pytest.raises(imu_cdr.CdrDecodeError, match='string length'):
        imu_cdr.decode_imu([bytes(bad_len)])
    xcdr2 = bytearray(good)
    xcdr2[1] = 0x07
    with pytest.raises(imu_cdr.CdrDecodeError, match='encapsulation'):
        imu_cdr.decode_imu([bytes(xcdr2)])
    no_nul = bytearray(good)
    no_nul[19] = ord('x')
    with pytest.raises(ValueError, match='NUL'):
        imu_cdr.decode_imu([bytes(no_nul)])


def test_encode_argument_errors():
    with pytest.raises(ValueError, match='`stamp_ns`'):
        imu_cdr.encode_imu([1.5], 'imu', gyro=[0, 0, 0], accel=[0, 0, 0])
    with pytest.raises(ValueError, match='`gyro`'):
        imu_cdr.encode_imu([1, 2], 'imu', gyro=np.zeros((3, 3)), accel=[0, 0, 0])
    with pytest.raises(ValueError, match='`frame_id`'):
        imu_cdr.encode_imu([1], 'a\x00b', gyro=[0, 0, 0], accel=[0, 0, 0])
    with pytest.raises(ValueError, match='`stamp_ns`'):
        imu_cdr.encode_imu([2**31 * 10**9], 'imu', gyro=[0, 0, 0], accel=[0, 0, 0])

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
Vectorized CDR codec for ``sensor_msgs/msg/Imu`` (numpy, no rclpy).

``rclpy.serialization`` tops out near 50 000 Imu messages/s; this codec encodes and decodes
several hundred thousand per second by treating all messages with the same ``frame_id`` length
as rows of one fixed-layout array.

Wire layout (XCDR1, the RTPS SerializedPayload framing rmw uses), offsets in bytes from the
start of the message; alignment is relative to the payload, which starts after the 4-byte
encapsulation header::

    0   encapsulation    00 01 00 00 (little-endian) or 00 00 00 00 (big-endian)
    4   stamp.sec        int32
    8   stamp.nanosec    uint32
    12  frame_id length  uint32 L, counting the terminating NUL
    16  frame_id         L bytes, NUL-terminated
    d   37 float64       orientation (4), orientation_covariance (9), angular_velocity (3),
                         angular_velocity_covariance (9), linear_acceleration (3),
                         linear_acceleration_covariance (9)

with ``d = 4 + align8(12 + L)`` and a total size of ``d + 296``. The encoder writes zero padding,
so its output equals ``rclpy.serialization.serialize_message`` except in rclpy's uninitialized
padding bytes, and is deterministic.
"""

import numpy as np

TYPE_NAME = 'sensor_msgs/msg/Imu'
N_DOUBLES = 37
PAYLOAD_DOUBLES_BYTES = 8 * N_DOUBLES
MIN_SIZE = 4 + 16 + PAYLOAD_DOUBLES_BYTES  # empty frame_id: 316 bytes
_FIELDS = (  # (output key, first double, number of doubles)
    ('orientation', 0, 4),
    ('orientation_covariance', 4, 9),
    ('angular_velocity', 13, 3),
    ('angular_velocity_covariance', 16, 9),
    ('linear_acceleration', 25, 3),
    ('linear_acceleration_covariance', 28, 9),
)
DEFAULT_ORIENTATION_XYZW = (0.0, 0.0, 0.0, 1.0)
# REP-145: orientation_covariance[0] = -1 means "no orientation estimate".
NO_ORIENTATION_COVARIANCE = (-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


class CdrDecodeError(ValueError):
    """A message is not a valid CDR-encoded ``sensor_msgs/msg/Imu``."""


def message_size(frame_id_len):
    """Return the CDR size [bytes] of an Imu whose frame_id has `frame_id_len` UTF-8 bytes."""
    return _doubles_offset(frame_id_len + 1) + PAYLOAD_DOUBLES_BYTES


def _doubles_offset(string_len_field):
    """Absolute offset of the first double, given the CDR string length field L."""
    return 4 + ((12 + int(string_len_field) + 7) & ~7)


def _rows(name, value, n, width):
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape == (width,) or (width == 9 and arr.shape == (3, 3)):
        return np.broadcast_to(arr.reshape(width), (n, width))
    if arr.shape == (n, width) or (width == 9 and arr.shape == (n, 3, 3)):
        return arr.reshape(n, width)
    raise ValueError(f'`{name}` must have shape ({width},) or ({n}, {width}), got {arr.shape}')


def encode_imu_array(stamp_ns, frame_id, *, gyro, accel,
                     orientation_xyzw=DEFAULT_ORIENTATION_XYZW,
                     orientation_cov=NO_ORIENTATION_COVARIANCE,
                     gyro_cov=(0.0,) * 9, accel_cov=(0.0,) * 9, big_endian=False):
    """
    Encode n Imu messages as the rows of one uint8 array.

    Parameters are those of :func:`encode_imu`.

    Returns
    -------
    numpy.ndarray
        uint8, shape (n, size) with ``size = message_size(len(frame_id.encode()))``; row i is the
        CDR of message i.

    """
    stamp = np.asarray(stamp_ns)
    if stamp.ndim != 1 or not np.issubdtype(stamp.dtype, np.integer):
        raise ValueError(
            f'`stamp_ns` must be a 1-D integer array [ns], got dtype {stamp.dtype} '
            f'shape {stamp.shape}')
    if not isinstance(frame_id, str):
        raise ValueError(f'`frame_id` must be a str, got {type(frame_id).__name__}')
    frame = frame_id.encode('utf-8')
    if b'\x00' in frame:
        raise ValueError(f'`frame_id` must not contain NUL characters, got {frame_id!r}')
    n = stamp.shape[0]
    stamp = stamp.astype(np.int64)
    sec, nanosec = np.divmod(stamp, 1_000_000_000)
    if n and (sec.min() < -2**31 or sec.max() >= 2**31):
        raise ValueError('`stamp_ns` must fit an int32 number of seconds [ns]')
    doubles = np.empty((n, N_DOUBLES), dtype='>f8' if big_endian else '<f8')
    for (key, start, width), value in zip(_FIELDS, (orientation_xyzw, orientation_cov, gyro,
                                                    gyro_cov, accel, accel_cov)):
        argname = {'orientation': 'orientation_xyzw', 'orientation_covariance': 'orientation_cov',
                   'angular_velocity': 'gyro', 'angular_velocity_covariance': 'gyro_cov',
                   'linear_acceleration': 'accel',
                   'linear_acceleration_covariance': 'accel_cov'}[key]
        doubles[:, start:start + width] = _rows(argname, value, n, width)
    str_len = len(frame) + 1
    d0 = _doubles_offset(str_len)
    size = d0 + PAYLOAD_DOUBLES_BYTES
    out = np.zeros((n, size), dtype=np.uint8)
    order = '>' if big_endian else '<'
    out[:, 1] = 0 if big_endian else 1
    head = np.empty((n, 3), dtype=order + 'u4')
    head[:, 0] = sec.astype(np.int32).view(np.uint32)
    head[:, 1] = nanosec
    head[:, 2] = str_len
    out[:, 4:16] = head.view(np.uint8).reshape(n, 12)
    out[:, 16:16 + len(frame)] = np.frombuffer(frame, dtype=np.uint8)
    out[:, d0:] = doubles.view(np.uint8).reshape(n, PAYLOAD_DOUBLES_BYTES)
    return out


def encode_imu(stamp_ns, frame_id, *, gyro, accel, orientation_xyzw=DEFAULT_ORIENTATION_XYZW,
               orientation_cov=NO_ORIENTATION_COVARIANCE, gyro_cov=(0.0,) * 9,
               accel_cov=(0.0,) * 9, big_endian=False):
    """
    Encode n ``sensor_msgs/msg/Imu`` messages to CDR.

    Parameters
    ----------
    stamp_ns : array_like of int
        ``header.stamp`` [ns since the epoch], shape (n,); int64.
    frame_id : str
        ``header.frame_id``, shared by all messages.
    gyro : array_like
        ``angular_velocity`` [rad/s], shape (n, 3) or (3,).
    accel : array_like
        ``linear_acceleration`` [m/s^2], shape (n, 3) or (3,).
    orientation_xyzw : array_like
        ``orientation`` quaternion, scalar last, shape (n, 4) or (4,); default identity.
    orientation_cov : array_like
        Row-major 3x3 [rad^2], shape (n, 9), (9,) or (3, 3); default ``[-1, 0, ...]``
        (REP-145: no orientation estimate).
    gyro_cov : array_like
        [rad^2/s^2], shape (n, 9), (9,) or (3, 3); default zeros (unknown).
    accel_cov : array_like
        [m^2/s^4], shape (n, 9), (9,) or (3, 3); default zeros (unknown).
    big_endian : bool
        Write big-endian CDR (encapsulation ``00 00``) instead of little-endian (``00 01``).

    Returns
    -------
    list of bytes
        n CDR messages, each ``message_size(len(frame_id.encode()))`` bytes long.

    Raises
    ------
    ValueError
        If a shape is wrong, `stamp_ns` is not integer or out of the int32-seconds range, or
        `frame_id` is not a NUL-free str.

    """
    rows = encode_imu_array(stamp_ns, frame_id, gyro=gyro, accel=accel,
                            orientation_xyzw=orientation_xyzw, orientation_cov=orientation_cov,
                            gyro_cov=gyro_cov, accel_cov=accel_cov, big_endian=big_endian)
    size = rows.shape[1]
    buf = rows.tobytes()
    return [buf[i:i + size] for i in range(0, len(buf), size)]


def _empty_result(n, fields):
    result = {'stamp_ns': np.empty(n, dtype=np.int64), 'frame_id': ''}
    for key, _, width in fields:
        result[key] = np.empty((n, width), dtype=np.float64)
    return result


def _wanted(fields):
    """Return the ``_FIELDS`` rows of the keys ``fields`` (None: all)."""
    if fields is None:
        return _FIELDS
    unknown = set(fields) - {key for key, _, _ in _FIELDS} - {'stamp_ns'}
    if unknown:
        raise ValueError(f'unknown Imu fields {sorted(unknown)}')
    return tuple(row for row in _FIELDS if row[0] in fields)


def _group_dtype(order, str_len, itemsize):
    names = ['enc', 'sec', 'nanosec', 'doubles']
    formats = ['u1', order + 'i4', order + 'u4', (order + 'f8', (N_DOUBLES,))]
    offsets = [1, 4, 8, _doubles_offset(str_len)]
    if str_len > 1:
        names.append('frame')
        formats.append(f'S{str_len - 1}')
        offsets.append(16)
    if str_len > 0:
        names.append('nul')
        formats.append('u1')
        offsets.append(16 + str_len - 1)
    return np.dtype({'names': names, 'formats': formats, 'offsets': offsets,
                     'itemsize': itemsize})


def _view_group(u8, offsets, dtype, size):
    """Structured view (zero-copy when equally spaced) of messages at `offsets`."""
    m = len(offsets)
    if m > 1:
        steps = np.diff(offsets)
        stride = int(steps[0])
        equally_spaced = stride >= size and bool(np.all(steps == stride))
    else:
        stride, equally_spaced = size, True
    if equally_spaced:
        base = np.frombuffer(u8, dtype=dtype, count=1, offset=int(offsets[0]))
        return np.lib.stride_tricks.as_strided(base, shape=(m,), strides=(stride,),
                                               writeable=False)
    # Records at any byte offsets: a view with a 1-byte stride, gathered by one fancy index
    # (a copy of m records in C; joining m byte slices in Python cost ~0.7 us per message).
    every = np.lib.stride_tricks.as_strided(np.frombuffer(u8, dtype=dtype, count=1),
                                            shape=(u8.shape[0] - size + 1,), strides=(1,),
                                            writeable=False)
    return every[offsets]


def _check_segment(u8, offsets, lengths):
    """Validate the framing of the messages of one buffer; return (string length, big) arrays."""
    if offsets.shape != lengths.shape or offsets.ndim != 1:
        raise CdrDecodeError('`offsets` and `lengths` must be 1-D arrays of equal length')
    if offsets.min() < 0 or int((offsets + lengths).max()) > u8.shape[0]:
        raise CdrDecodeError('`offsets`/`lengths` point outside `buf`')
    short = np.flatnonzero(lengths < MIN_SIZE)
    if short.size:
        i = int(short[0])
        raise CdrDecodeError(f'`messages[{i}]` is too short for {TYPE_NAME}: '
                             f'{int(lengths[i])} bytes (need >= {MIN_SIZE})')
    head = u8[offsets[:, None] + np.arange(16)]
    bad = np.flatnonzero((head[:, 0] != 0) | (head[:, 1] > 1))
    if bad.size:
        i = int(bad[0])
        raise CdrDecodeError(f'`messages[{i}]` has unsupported CDR encapsulation '
                             f'{bytes(head[i, :2]).hex()} (expected 0001 or 0000, XCDR1)')
    big = head[:, 1] == 0
    raw_len = np.ascontiguousarray(head[:, 12:16])
    str_len = np.where(big, raw_len.view('>u4')[:, 0], raw_len.view('<u4')[:, 0])
    str_len = str_len.astype(np.int64)
    need = 4 + ((12 + str_len + 7) & ~7) + PAYLOAD_DOUBLES_BYTES
    bad = np.flatnonzero(need > lengths)
    if bad.size:
        i = int(bad[0])
        raise CdrDecodeError(f'`messages[{i}]` has a bad frame_id string length '
                             f'{int(str_len[i])} for a {int(lengths[i])}-byte message')
    return str_len, big


class _Frames:
    """Collects frame ids: one common str while they agree, else one str per message."""

    def __init__(self, n):
        self.n, self.common, self.per_message = n, None, None

    def assign(self, idx, values):
        if self.per_message is None:
            if len(values) == 1 and self.common in (None, values[0]):
                self.common = values[0]
                return
            self.per_message = [self.common] * self.n
        if len(values) == 1:
            for i in idx.tolist():
                self.per_message[i] = values[0]
        else:
            for i, value in zip(idx.tolist(), values):
                self.per_message[i] = value

    def value(self):
        if self.per_message is not None:
            return self.per_message
        return self.common or ''


def _decode_segment(result, frames, base, u8, offsets, lengths, fields=_FIELDS):
    str_len, big = _check_segment(u8, offsets, lengths)
    key = str_len * 2 + big
    # Almost always one group; np.unique would import numpy.ma (11 ms of start-up) to learn
    # that the keys are not masked.
    first = key[0] if key.size else 0
    groups = np.array([first]) if key.size and np.all(key == first) else np.unique(key)
    for k in groups.tolist():
        if groups.size == 1:
            idx, sel = np.arange(offsets.size), slice(base, base + offsets.size)
        else:
            idx = np.flatnonzero(key == k)
            sel = base + idx
        length_field, is_big = k // 2, bool(k % 2)
        size = _doubles_offset(length_field) + PAYLOAD_DOUBLES_BYTES
        view = _view_group(u8, offsets[idx], _group_dtype('>' if is_big else '<', length_field,
                                                          size), size)
        if length_field > 0 and np.any(view['nul'] != 0):
            i = int(idx[np.flatnonzero(view['nul'] != 0)[0]])
            raise CdrDecodeError(f'`messages[{i}]` frame_id is not NUL-terminated')
        stamp = view['sec'].astype(np.int64)
        stamp *= 1_000_000_000
        stamp += view['nanosec']
        result['stamp_ns'][sel] = stamp
        doubles = view['doubles']  # copied field by field: only those asked for
        for name, start, width in fields:
            result[name][sel] = doubles[:, start:start + width]
        if length_field > 1:
            names = view['frame']
            if bool(np.all(names == names[0])):
                values = [names[0].decode('utf-8', errors='replace')]
            else:
                values = [v.decode('utf-8', errors='replace') for v in names.tolist()]
        else:
            values = ['']
        frames.assign(base + idx, values)


def decode_imu_segments(segments, fields=None):
    """
    Decode Imu messages spread over several buffers into one set of arrays.

    Parameters
    ----------
    segments : sequence of (buf, offsets, lengths)
        For each bytes-like `buf`, the start [bytes] and length [bytes] of each of its messages,
        int arrays of shape (m,). Messages keep the order of `segments`, then of `offsets`.
    fields : collection of str or None
        The float fields to decode (keys of :func:`decode_imu`'s result); None: all. Every
        message is checked whole either way.

    Returns
    -------
    dict
        See :func:`decode_imu` (``stamp_ns``, ``frame_id`` and the fields asked for).

    Raises
    ------
    CdrDecodeError
        If a message is too short, has an unsupported encapsulation or a bad string length.

    """
    wanted = _wanted(fields)
    prepared = [(np.frombuffer(buf, dtype=np.uint8), np.asarray(off, dtype=np.int64),
                 np.asarray(length, dtype=np.int64)) for buf, off, length in segments]
    n = sum(off.shape[0] for _, off, _ in prepared)
    result = _empty_result(n, wanted)
    frames = _Frames(n)
    base = 0
    for u8, off, length in prepared:
        if off.size:
            _decode_segment(result, frames, base, u8, off, length, wanted)
        base += off.shape[0]
    result['frame_id'] = frames.value()
    return result


def decode_imu_buffer(buf, offsets, lengths):
    """
    Decode Imu messages stored at `offsets` in one buffer.

    Parameters
    ----------
    buf : bytes-like
        Buffer holding the messages (e.g. a decompressed MCAP chunk).
    offsets : array_like of int
        Start of each CDR message in `buf` [bytes], shape (n,).
    lengths : array_like of int
        Length of each message [bytes], shape (n,).

    Returns
    -------
    dict
        See :func:`decode_imu`.

    Raises
    ------
    CdrDecodeError
        If a message is too short, has an unsupported encapsulation or a bad string length.

    """
    return decode_imu_segments([(buf, offsets, lengths)])


def decode_imu(messages):
    """
    Decode a sequence of CDR ``sensor_msgs/msg/Imu`` messages in bulk.

    Parameters
    ----------
    messages : sequence of bytes-like
        CDR messages (little- or big-endian XCDR1), e.g. from
        ``rclpy.serialization.serialize_message`` or an MCAP file.

    Returns
    -------
    dict
        ``stamp_ns`` int64 (n,) [ns]; ``frame_id`` the common str, or a list of n str if the
        messages differ; float64 ``orientation`` (n, 4) (x, y, z, w), ``orientation_covariance``
        (n, 9), ``angular_velocity`` (n, 3) [rad/s], ``angular_velocity_covariance`` (n, 9),
        ``linear_acceleration`` (n, 3) [m/s^2], ``linear_acceleration_covariance`` (n, 9).

    Raises
    ------
    CdrDecodeError
        If a message is malformed (too short, bad string length, unsupported encapsulation).

    """
    lengths = np.fromiter((len(m) for m in messages), dtype=np.int64, count=len(messages))
    buf = b''.join(messages)
    offsets = np.zeros(len(lengths), dtype=np.int64)
    if len(lengths) > 1:
        np.cumsum(lengths[:-1], out=offsets[1:])
    return decode_imu_buffer(buf, offsets, lengths)

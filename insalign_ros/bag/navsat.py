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
``sensor_msgs/msg/NavSatFix`` in a bag: a CDR codec and the fixes of one topic as arrays.

GNSS fixes come at 1-10 Hz, so a ``struct`` loop is fast enough (no vectorized codec as for
Imu). Layout (CDR, alignment counted from after the 4-byte encapsulation header):
``header`` (int32 sec, uint32 nanosec, string frame_id), ``status`` (int8 status,
uint16 service), float64 latitude, longitude, altitude [deg, deg, m above the WGS-84
ellipsoid, NaN if unknown], float64[9] position_covariance, uint8 position_covariance_type.
"""

import struct

import numpy as np

from insalign_ros.bag import reader
from insalign_ros.bag.mcap_file import BagFile, BagReadError

NAVSAT_TYPE = 'sensor_msgs/msg/NavSatFix'
STATUS_NO_FIX = -1
STATUS_FIX = 0
"""``sensor_msgs/NavSatStatus``: a fix is valid when ``status >= STATUS_FIX``."""


class NavSatDecodeError(ValueError):
    """A NavSatFix message is malformed (cut short, bad encapsulation, bad string)."""


def _align(offset, size):
    return (offset + size - 1) & ~(size - 1)


def encode_navsat_fix(stamp_ns, frame_id, latitude_deg, longitude_deg, altitude_m,
                      status=STATUS_FIX, service=1, covariance=(0.0,) * 9,
                      covariance_type=0) -> bytes:
    """Encode one NavSatFix as little-endian CDR (padding zeroed)."""
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    frame = frame_id.encode('utf-8') + b'\x00'
    body = bytearray(struct.pack('<iII', sec, nanosec, len(frame)) + frame)
    body += struct.pack('<b', status)
    body += b'\x00' * (_align(len(body), 2) - len(body)) + struct.pack('<H', service)
    body += b'\x00' * (_align(len(body), 8) - len(body))
    body += struct.pack('<12d', latitude_deg, longitude_deg, altitude_m, *covariance)
    body += struct.pack('<B', covariance_type)
    return b'\x00\x01\x00\x00' + bytes(body)


def decode_navsat_fix(cdr) -> dict:
    """
    Decode one NavSatFix CDR message.

    Returns a dict: ``stamp_ns``, ``frame_id``, ``status``, ``service``, ``latitude_deg``,
    ``longitude_deg``, ``altitude_m``, ``position_covariance`` (9 floats),
    ``position_covariance_type``. Raises :class:`NavSatDecodeError` if it is malformed.
    """
    buf = bytes(cdr)
    if len(buf) < 4 or buf[0] != 0 or buf[1] not in (0, 1):
        raise NavSatDecodeError(f'not a CDR message (encapsulation {buf[:2].hex() or "none"})')
    order = '<' if buf[1] == 1 else '>'
    body = memoryview(buf)[4:]
    try:
        sec, nanosec, n = struct.unpack_from(order + 'iII', body, 0)
        if n < 1 or 12 + n > len(body) or body[12 + n - 1] != 0:
            raise NavSatDecodeError(f'frame_id length {n} does not fit the message')
        frame_id = bytes(body[12:12 + n - 1]).decode('utf-8', errors='replace')
        p = 12 + n
        (status,) = struct.unpack_from(order + 'b', body, p)
        p = _align(p + 1, 2)
        (service,) = struct.unpack_from(order + 'H', body, p)
        p = _align(p + 2, 8)
        values = struct.unpack_from(order + '12d', body, p)
        (cov_type,) = struct.unpack_from(order + 'B', body, p + 96)
    except struct.error:
        raise NavSatDecodeError(f'message cut short ({len(buf)} bytes)') from None
    return {'stamp_ns': sec * 1_000_000_000 + nanosec, 'frame_id': frame_id,
            'status': status, 'service': service, 'latitude_deg': values[0],
            'longitude_deg': values[1], 'altitude_m': values[2],
            'position_covariance': list(values[3:]), 'position_covariance_type': cov_type}


def navsat_topics(path) -> list:
    """Return the NavSatFix topics of a bag, sorted."""
    # Mapped: the table needs the record headers only (reading a 150-MB bag whole cost
    # `insalign align` 0.07 s before its IMU stream mapped it again).
    table = BagFile(path, mapped=True).topic_table()
    return sorted({reader._slash(row[0]) for row in table.values() if row[1] == NAVSAT_TYPE})


def read_fixes(path, topic=None):
    """
    Read the NavSatFix messages of one topic of a bag.

    Parameters
    ----------
    path : str or os.PathLike
        ``.mcap`` file.
    topic : str or None
        NavSatFix topic (leading ``/`` optional); None picks the only one.

    Returns
    -------
    dict or None
        None if `topic` is None and the bag has no NavSatFix topic; else arrays
        ``stamp_ns`` (int64), ``status`` (int8), ``latitude_deg``, ``longitude_deg``,
        ``altitude_m`` (float64), ``undecodable`` (count of malformed messages dropped) and
        ``topic``.

    Raises
    ------
    BagReadError
        If the file is unreadable, `topic` is missing or not NavSatFix, or `topic` is None and
        there are several NavSatFix topics.

    """
    topics = navsat_topics(path)
    if topic is None:
        if not topics:
            return None
        if len(topics) > 1:
            raise BagReadError(f'several {NAVSAT_TYPE} topics {topics}; pass --fix-topic')
        topic = topics[0]
    elif reader._slash(topic) not in topics:
        raise BagReadError(f'topic {reader._slash(topic)!r} is not a {NAVSAT_TYPE} topic of '
                           f'the bag ({NAVSAT_TYPE} topics: {topics or "none"})')
    rows, bad = [], 0
    for _, _, _, cdr in reader.iter_bag(path, topics=[topic]):
        try:
            m = decode_navsat_fix(cdr)
        except NavSatDecodeError:
            bad += 1
            continue
        rows.append((m['stamp_ns'], m['status'], m['latitude_deg'], m['longitude_deg'],
                     m['altitude_m']))
    cols = list(zip(*rows)) if rows else [()] * 5
    return {'topic': reader._slash(topic), 'undecodable': bad,
            'stamp_ns': np.array(cols[0], dtype=np.int64),
            'status': np.array(cols[1], dtype=np.int8),
            'latitude_deg': np.array(cols[2], dtype=np.float64),
            'longitude_deg': np.array(cols[3], dtype=np.float64),
            'altitude_m': np.array(cols[4], dtype=np.float64)}

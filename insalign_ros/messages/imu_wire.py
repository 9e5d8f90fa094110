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
One ``sensor_msgs/Imu`` at a time, straight from and to its CDR bytes (no rclpy, no numpy).

The live node subscribes and publishes serialized messages: building a Python ``Imu`` costs
about 30 us each way, parsing the bytes here about 2 us. The wire layout is the one documented
in :mod:`insalign_ros.bag.imu_cdr` (XCDR1: encapsulation, stamp, frame_id, then 37 float64 in
field order); :mod:`insalign_ros.bag.imu_cdr` handles whole bags vectorized, this module one
message per callback.
"""

import struct

from insalign_ros.bag import imu_cdr

N_DOUBLES = imu_cdr.N_DOUBLES
GYRO = slice(13, 16)
"""angular_velocity among the 37 doubles."""
GYRO_COV = slice(16, 25)
ACCEL = slice(25, 28)
"""linear_acceleration among the 37 doubles."""
ACCEL_COV = slice(28, 37)

_HEAD = {'<': struct.Struct('<iII'), '>': struct.Struct('>iII')}
_DOUBLES = {'<': struct.Struct('<37d'), '>': struct.Struct('>37d')}
_ENCAPSULATION = {1: '<', 0: '>'}  # CDR_LE / CDR_BE (XCDR1, as rmw_fastrtps writes)


class ImuWireError(ValueError):
    """The bytes are not a CDR sensor_msgs/Imu."""


def decode(data):
    """
    Parse one serialized Imu.

    Returns
    -------
    (int, int, str, tuple)
        ``stamp.sec``, ``stamp.nanosec``, ``frame_id`` and the 37 doubles (orientation,
        orientation_covariance, angular_velocity, its covariance, linear_acceleration, its
        covariance).

    Raises
    ------
    ImuWireError
        On a short buffer, an unknown encapsulation or a bad frame_id.

    """
    if len(data) < imu_cdr.MIN_SIZE or data[0] != 0 or data[1] not in _ENCAPSULATION:
        raise ImuWireError(f'not a CDR sensor_msgs/Imu ({len(data)} bytes)')
    order = _ENCAPSULATION[data[1]]
    sec, nanosec, length = _HEAD[order].unpack_from(data, 4)
    offset = 4 + ((12 + length + 7) & ~7)
    if length < 1 or offset + 8 * N_DOUBLES > len(data) or data[15 + length] != 0:
        raise ImuWireError(f'bad frame_id length {length} in a {len(data)}-byte Imu')
    try:
        frame_id = bytes(data[16:15 + length]).decode('utf-8')
    except UnicodeDecodeError:
        raise ImuWireError('frame_id is not UTF-8') from None
    return sec, nanosec, frame_id, _DOUBLES[order].unpack_from(data, offset)


class Encoder:
    """Serialize Imu messages with a fixed ``frame_id`` (little-endian CDR, zero padding)."""

    def __init__(self, frame_id: str):
        frame = frame_id.encode('utf-8')
        if b'\x00' in frame:
            raise ValueError(f'`frame_id` must not contain NUL characters, got {frame_id!r}')
        length = len(frame) + 1
        padding = (12 + length + 7 & ~7) - (12 + length)
        self.frame_id = frame_id
        self._frame_part = struct.pack('<I', length) + frame + b'\x00' * (1 + padding)
        self._stamp = struct.Struct('<4siI')

    def encode(self, sec: int, nanosec: int, doubles) -> bytes:
        """Return the CDR bytes of one Imu with this frame_id; ``doubles``: the 37 values."""
        return (self._stamp.pack(b'\x00\x01\x00\x00', sec, nanosec) + self._frame_part
                + _DOUBLES['<'].pack(*doubles))

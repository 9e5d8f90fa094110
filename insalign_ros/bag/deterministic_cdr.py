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
Deterministic CDR of rclpy messages: ``serialize_message`` with its alignment padding zeroed.

rclpy leaves the XCDR1 alignment padding bytes uninitialized, so equal messages serialize to
different bytes between runs. :func:`serialize_deterministic` walks the message's field types
(rosidl_parser definitions) to locate the padding, zeroes it, and checks the result by
deserializing it. rclpy and rosidl_parser are imported only when it is called.
"""


_BASIC_SIZES = {'boolean': 1, 'octet': 1, 'char': 1, 'int8': 1, 'uint8': 1, 'int16': 2,
                'uint16': 2, 'int32': 4, 'uint32': 4, 'int64': 8, 'uint64': 8, 'float': 4,
                'double': 8}


class _Unsupported(Exception):
    pass


def _padding_ranges(msg):
    """Payload-relative [start, end) ranges of the XCDR1 alignment padding of `msg`."""
    from rosidl_parser import definition as idl
    pads, pos = [], 0

    def align(size):
        nonlocal pos
        size = min(size, 8)
        aligned = (pos + size - 1) // size * size
        if aligned > pos:
            pads.append((pos, aligned))
        pos = aligned

    def elements(elem_type, values):
        nonlocal pos
        if isinstance(elem_type, idl.BasicType):
            size = _BASIC_SIZES.get(elem_type.typename)
            if size is None:
                raise _Unsupported(elem_type.typename)
            if len(values):
                align(size)
                pos += size * len(values)
        else:
            for value in values:
                one(elem_type, value)

    def one(slot_type, value):
        nonlocal pos
        if isinstance(slot_type, idl.BasicType):
            elements(slot_type, [value])
        elif isinstance(slot_type, idl.AbstractWString):
            raise _Unsupported('wstring')
        elif isinstance(slot_type, idl.AbstractString):
            align(4)
            pos += 4 + len(value.encode('utf-8')) + 1
        elif isinstance(slot_type, idl.NamespacedType):
            fields(value)
        elif isinstance(slot_type, idl.Array):
            elements(slot_type.value_type, value)
        elif isinstance(slot_type, idl.AbstractSequence):
            align(4)
            pos += 4
            elements(slot_type.value_type, value)
        else:
            raise _Unsupported(type(slot_type).__name__)

    def fields(value):
        for name, slot_type in zip(value.get_fields_and_field_types(), value.SLOT_TYPES):
            one(slot_type, getattr(value, name))

    fields(msg)
    return pads, pos


def serialize_deterministic(msg):
    """
    ``rclpy.serialization.serialize_message`` with the alignment padding set to zero.

    Parameters
    ----------
    msg : ROS 2 message
        Any rclpy message instance.

    Returns
    -------
    bytes
        Little-endian CDR. If the padding cannot be located for sure (wstring fields, a
        layout that does not add up, NaN fields that defeat the round-trip check) rclpy's
        bytes are returned unchanged.

    """
    from rclpy.serialization import deserialize_message, serialize_message
    data = serialize_message(msg)
    try:
        pads, end = _padding_ranges(msg)
    except _Unsupported:
        return data
    if not pads or data[:2] != b'\x00\x01' or end + 4 != len(data):
        return data
    zeroed = bytearray(data)
    for lo, hi in pads:
        zeroed[4 + lo:4 + hi] = bytes(hi - lo)
    zeroed = bytes(zeroed)
    if zeroed != data and deserialize_message(zeroed, type(msg)) != msg:
        return data
    return zeroed

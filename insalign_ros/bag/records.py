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
MCAP record framing: magic, opcodes, strings and maps, and the records both sides share.

Everything here is the byte layout of the MCAP specification (little-endian; a record is opcode
u8, content length u64, content), encoded for the writer and decoded for the reader, so that the
two cannot disagree on it.
"""

import struct

MAGIC = b'\x89MCAP0\r\n'
LIBRARY = 'insalign_ros'
PROFILE = 'ros2'
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE = 0x01, 0x02, 0x03, 0x04, 0x05
OP_CHUNK, OP_MESSAGE_INDEX, OP_CHUNK_INDEX = 0x06, 0x07, 0x08
OP_STATISTICS, OP_METADATA, OP_METADATA_INDEX = 0x0B, 0x0C, 0x0D
OP_SUMMARY_OFFSET, OP_DATA_END = 0x0E, 0x0F
MESSAGE_HEADER = struct.Struct('<BQHIQQ')  # opcode, length, channel, sequence, log, publish
RECORD_HEAD = struct.Struct('<BQ')  # opcode, content length
MESSAGE_HEAD = struct.Struct('<HIQ')  # channel, sequence, log time: the start of a Message
_FOOTER_CONTENT = struct.Struct('<QQI')

# -- encoding ---------------------------------------------------------------------------------


def encode_string(text):
    """Encode a string: u32 byte length, then UTF-8."""
    data = text.encode('utf-8')
    return struct.pack('<I', len(data)) + data


def encode_map(pairs):
    """Encode a string-to-string map: u32 byte length, then the (key, value) strings."""
    body = b''.join(encode_string(k) + encode_string(v) for k, v in pairs)
    return struct.pack('<I', len(body)) + body


def record(opcode, content):
    """Frame `content` as one MCAP record: opcode (u8), length (u64), content."""
    return struct.pack('<BQ', opcode, len(content)) + content


def footer(summary_start=0, summary_offset_start=0, summary_crc=0):
    """Return the Footer record followed by the closing magic."""
    content = _FOOTER_CONTENT.pack(summary_start, summary_offset_start, summary_crc)
    return record(OP_FOOTER, content) + MAGIC


def header_record(profile=PROFILE, library=LIBRARY):
    """Return the Header record (profile, library)."""
    return record(OP_HEADER, encode_string(profile) + encode_string(library))


def schema_record(sid, type_name, encoding, text):
    """Return a Schema record: id `sid`, type name, schema encoding, definition `text`."""
    data = text.encode('utf-8')
    return record(OP_SCHEMA, struct.pack('<H', sid) + encode_string(type_name)
                  + encode_string(encoding) + struct.pack('<I', len(data)) + data)


def channel_record(cid, sid, topic, message_encoding, metadata):
    """Return a Channel record; `metadata` is a sequence of (key, value) string pairs."""
    return record(OP_CHANNEL, struct.pack('<HH', cid, sid) + encode_string(topic)
                  + encode_string(message_encoding) + encode_map(metadata))


def metadata_record(name, metadata):
    """Return a Metadata record `name`; `metadata` is a sequence of (key, value) pairs."""
    return record(OP_METADATA, encode_string(name) + encode_map(metadata))


DATA_END = record(OP_DATA_END, struct.pack('<I', 0))  # DataEnd without a data section CRC

# -- decoding ---------------------------------------------------------------------------------


def decode_string(buf, pos):
    """Decode the string at ``buf[pos]``: (text, end position); struct.error if it is cut."""
    (n,) = struct.unpack_from('<I', buf, pos)
    end = pos + 4 + n
    if end > len(buf):
        raise struct.error('string runs past its record')
    return bytes(buf[pos + 4:end]).decode('utf-8', errors='replace'), end


def decode_string_map(buf, pos):
    """Decode the string-to-string map at ``buf[pos]``: (dict, end position)."""
    (n,) = struct.unpack_from('<I', buf, pos)
    end, out = pos + 4 + n, {}
    pos += 4
    while pos < end:
        key, pos = decode_string(buf, pos)
        out[key], pos = decode_string(buf, pos)
    return out, end

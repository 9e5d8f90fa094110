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
The end of a finished bag: Metadata, DataEnd, the summary section and the real Footer.

:func:`closing_blob` writes what ``BagWriter.close()`` puts in place of the unfinished tail:
the Metadata record, ``DataEnd``, the summary (Schema, Channel, Statistics, ChunkIndex and
MetadataIndex groups, then one SummaryOffset per group) and a Footer with the summary CRC.
:func:`read_summary` reads back what the reader uses of it.
"""

import struct
import zlib

from insalign_ros.bag.records import DATA_END, decode_string, encode_string, MAGIC, OP_CHANNEL
from insalign_ros.bag.records import OP_CHUNK_INDEX, OP_FOOTER, OP_METADATA_INDEX, OP_SCHEMA
from insalign_ros.bag.records import OP_STATISTICS, OP_SUMMARY_OFFSET, record, RECORD_HEAD


def closing_blob(offset, metadata, schemas, channels, counts, chunk_indexes, start, end):
    """
    Bytes that end a bag whose data section ends at `offset`.

    Parameters
    ----------
    offset : int
        File offset of the blob: the end of the last chunk written [bytes].
    metadata : tuple of (str, bytes)
        Name and bytes of the one Metadata record.
    schemas, channels : list of bytes
        The Schema and Channel records, repeated in the summary.
    counts : dict of int to int
        Messages per channel id (in channel order).
    chunk_indexes : list of bytes
        ChunkIndex records, in file order.
    start, end : int or None
        Earliest and latest log time [ns since the epoch]; None for an empty bag.

    Returns
    -------
    bytes
        Metadata record through the closing magic.

    """
    name, meta = metadata
    summary_start = offset + len(meta) + len(DATA_END)
    count_map = b''.join(struct.pack('<HQ', cid, counts[cid]) for cid in counts)
    stats = record(OP_STATISTICS, struct.pack(
        '<QHIIIIQQ', sum(counts.values()), len(schemas), len(channels), 0, 1,
        len(chunk_indexes), start or 0, end or 0)
        + struct.pack('<I', len(count_map)) + count_map)
    meta_index = record(OP_METADATA_INDEX, struct.pack('<QQ', offset, len(meta))
                        + encode_string(name))
    groups = ((OP_SCHEMA, schemas), (OP_CHANNEL, channels), (OP_STATISTICS, [stats]),
              (OP_CHUNK_INDEX, chunk_indexes), (OP_METADATA_INDEX, [meta_index]))
    summary, offsets, pos = [], [], summary_start
    for opcode, recs in groups:
        if recs:
            blob = b''.join(recs)
            offsets.append(record(OP_SUMMARY_OFFSET, struct.pack('<BQQ', opcode, pos,
                                                                 len(blob))))
            summary.append(blob)
            pos += len(blob)
    summary = b''.join(summary + offsets)
    footer_head = struct.pack('<BQQQ', OP_FOOTER, 20, summary_start, pos)
    crc = zlib.crc32(footer_head, zlib.crc32(summary))
    return meta + DATA_END + summary + footer_head + struct.pack('<I', crc) + MAGIC


def read_summary(buf, data_start, register):
    """
    Parse the summary section of the file `buf`, if it has one.

    Parameters
    ----------
    buf : bytes
        The whole file.
    data_start : int
        End of the Header record; a summary cannot start before it.
    register : callable
        ``register(buf, opcode, content_offset)`` for each Schema and Channel record.

    Returns
    -------
    dict or None
        ``statistics`` (the Statistics fields and {channel id: count}, or None),
        ``chunk_indexes`` (the compression of each chunk) and ``metadata_index``
        ({name: record offset}); None if the file has no (valid) Footer pointing at a summary.

    Raises
    ------
    struct.error
        If the summary section is malformed.

    """
    if len(buf) < 8 + 37 + 9 or buf[-8:] != MAGIC or buf[-37] != OP_FOOTER:
        return None
    summary_start, _, _ = struct.unpack_from('<QQI', buf, len(buf) - 28)
    if not summary_start or not data_start <= summary_start <= len(buf) - 37:
        return None
    summary = {'statistics': None, 'chunk_indexes': [], 'metadata_index': {}}
    pos, end = summary_start, len(buf) - 37
    while pos + 9 <= end:
        op, length = RECORD_HEAD.unpack_from(buf, pos)
        lo, pos = pos + 9, pos + 9 + length
        if op in (OP_SCHEMA, OP_CHANNEL):
            register(buf, op, lo)
        elif op == OP_STATISTICS:
            vals = struct.unpack_from('<QHIIIIQQ', buf, lo)
            counts_len = struct.unpack_from('<I', buf, lo + 42)[0]
            counts = dict(struct.iter_unpack('<HQ', buf[lo + 46:lo + 46 + counts_len]))
            summary['statistics'] = (vals, counts)
        elif op == OP_CHUNK_INDEX:
            map_len = struct.unpack_from('<I', buf, lo + 32)[0]
            comp, _ = decode_string(buf, lo + 44 + map_len)
            summary['chunk_indexes'].append(comp)
        elif op == OP_METADATA_INDEX:
            offset, _ = struct.unpack_from('<QQ', buf, lo)
            name, _ = decode_string(buf, lo + 16)
            summary['metadata_index'][name] = offset
    return summary

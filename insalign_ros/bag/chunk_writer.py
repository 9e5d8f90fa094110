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
The open chunk of the writer: message records, their message index, and the Chunk record.

Messages are appended to one uncompressed buffer (one record at a time, or many equal-size
rows at once with numpy), with the time and offset of each for the channel's MessageIndex.
:meth:`OpenChunk.encode` compresses the buffer into a Chunk record followed by its
MessageIndex records, and returns the ChunkIndex record the summary section lists for it.
When a chunk is full is the writer's decision (its size, count and age limits), not this one's.
"""

import struct
import zlib

import numpy as np

from insalign_ros.bag.records import encode_string, MESSAGE_HEADER, OP_CHUNK, OP_CHUNK_INDEX
from insalign_ros.bag.records import OP_MESSAGE, OP_MESSAGE_INDEX, record


class OpenChunk:
    """
    Records of the chunk being filled (uncompressed), its time range and message index.

    Attributes
    ----------
    data : bytearray
        The Message records so far.
    message_count : int
        Messages in `data`.
    start, end : int or None
        Earliest and latest log time [ns since the epoch]; None while empty.

    """

    def __init__(self):
        self.data = bytearray()
        self.message_count = 0
        self.start = None
        self.end = None
        self._idx_time = {}  # channel id -> log times [ns]
        self._idx_off = {}  # channel id -> record offsets in `data` [bytes]

    def append(self, cid, seq, log_time_ns, publish_time_ns, cdr_bytes):
        """Append one Message record (times in ns, `seq` already wrapped to u32)."""
        data = self.data
        self._idx_time.setdefault(cid, []).append(log_time_ns)
        self._idx_off.setdefault(cid, []).append(len(data))
        data += MESSAGE_HEADER.pack(OP_MESSAGE, 22 + len(cdr_bytes), cid, seq, log_time_ns,
                                    publish_time_ns)
        data += cdr_bytes
        self._extend(1, log_time_ns, log_time_ns)

    def append_rows(self, cid, seq0, rows, log_t, pub_t):
        """
        Append one Message record per row of `rows` (uint8, (k, size)) in one numpy copy.

        `seq0` is the sequence number of the first row; `log_t` and `pub_t` are the k times
        [ns]. The bytes are those k :meth:`append` calls would give.
        """
        k, size = rows.shape
        rec_size = MESSAGE_HEADER.size + size
        dtype = np.dtype([('op', 'u1'), ('len', '<u8'), ('ch', '<u2'), ('seq', '<u4'),
                          ('log', '<u8'), ('pub', '<u8'), ('data', 'u1', (size,))])
        recs = np.empty(k, dtype=dtype)
        recs['op'] = OP_MESSAGE
        recs['len'] = 22 + size
        recs['ch'] = cid
        recs['seq'] = (seq0 + np.arange(k, dtype=np.uint64)) & 0xFFFFFFFF
        recs['log'] = log_t
        recs['pub'] = pub_t
        recs['data'] = rows
        base = len(self.data)
        self._idx_time.setdefault(cid, []).extend(log_t.tolist())
        self._idx_off.setdefault(cid, []).extend(range(base, base + k * rec_size, rec_size))
        self.data += memoryview(recs).cast('B')
        self._extend(k, int(log_t.min()), int(log_t.max()))

    def _extend(self, k, t_min, t_max):
        if self.message_count == 0:
            self.start, self.end = t_min, t_max
        else:
            self.start = min(self.start, t_min)
            self.end = max(self.end, t_max)
        self.message_count += k

    def _message_indexes(self, chunk_end_offset):
        """Message index records of the chunk, and their file offsets by channel."""
        parts, offsets, pos = [], {}, chunk_end_offset
        for cid in sorted(self._idx_time):
            times = np.asarray(self._idx_time[cid], dtype=np.uint64)
            offs = np.asarray(self._idx_off[cid], dtype=np.uint64)
            if times.size > 1 and np.any(times[1:] < times[:-1]):
                order = np.argsort(times, kind='stable')
                times, offs = times[order], offs[order]
            pairs = np.empty((times.size, 2), dtype='<u8')
            pairs[:, 0], pairs[:, 1] = times, offs
            rec = record(OP_MESSAGE_INDEX, struct.pack('<HI', cid, pairs.nbytes)
                         + pairs.tobytes())
            offsets[cid] = pos
            pos += len(rec)
            parts.append(rec)
        return parts, offsets, pos - chunk_end_offset

    def encode(self, chunk_offset, compression, compressor):
        """
        Compress the chunk into its Chunk and MessageIndex records, to write at `chunk_offset`.

        Parameters
        ----------
        chunk_offset : int
            File offset the Chunk record will be written at [bytes].
        compression : str
            ``'zstd'`` or ``''`` (stored in the record).
        compressor : zstandard.ZstdCompressor or None
            None stores the records uncompressed.

        Returns
        -------
        parts : list of bytes
            Chunk record then MessageIndex records, contiguous in the file.
        chunk_index : bytes
            The ChunkIndex record for the summary section.

        """
        data = bytes(self.data)
        comp = compressor.compress(data) if compressor else data
        head = struct.pack('<QQQI', self.start, self.end, len(data), zlib.crc32(data)) \
            + encode_string(compression) + struct.pack('<Q', len(comp))
        chunk_len = 9 + len(head) + len(comp)
        idx_parts, idx_offsets, idx_len = self._message_indexes(chunk_offset + chunk_len)
        parts = [struct.pack('<BQ', OP_CHUNK, len(head) + len(comp)), head, comp]
        parts += idx_parts
        offsets_map = b''.join(struct.pack('<HQ', c, o) for c, o in idx_offsets.items())
        chunk_index = record(OP_CHUNK_INDEX, b''.join((
            struct.pack('<QQQQ', self.start, self.end, chunk_offset, chunk_len),
            struct.pack('<I', len(offsets_map)), offsets_map,
            struct.pack('<Q', idx_len), encode_string(compression),
            struct.pack('<QQ', len(comp), len(data)))))
        return parts, chunk_index

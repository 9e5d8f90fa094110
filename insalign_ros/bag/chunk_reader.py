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
Chunks of a bag being read: decompression, record walk, message-index lookup, salvage.

A :class:`Chunk` is where a Chunk record's data lies in the file. Its messages are found from
its MessageIndex records when they are usable (:func:`from_index`: a few numpy operations, no
Python loop per message), and otherwise by walking its records (:func:`walk`).
:func:`salvage` recovers the complete messages of a chunk cut short by the end of the file.
"""

import struct
import zlib

import numpy as np

from insalign_ros.bag.records import decode_string, MESSAGE_HEAD, OP_CHANNEL, OP_MESSAGE
from insalign_ros.bag.records import OP_SCHEMA, RECORD_HEAD

_CHUNK_HEAD = struct.Struct('<QQQI')  # start, end, uncompressed size, uncompressed CRC


class Chunk:
    """
    One chunk: time range, compression, data at ``buf[lo:hi]``, and what was read of it.

    ``index`` maps channel id to the (log time, offset) pairs of its MessageIndex record,
    ``data`` caches the decompressed records and ``walked`` the message arrays of
    :func:`walk`. A ``partial`` chunk was salvaged from a truncated file.
    """

    __slots__ = ('start', 'end', 'compression', 'usize', 'crc', 'lo', 'hi', 'index', 'partial',
                 'walked', 'data')

    def __init__(self, start, end, compression, usize, crc, lo, hi, partial=False):
        self.start, self.end, self.compression = start, end, compression
        self.usize, self.crc, self.lo, self.hi = usize, crc, lo, hi
        self.index = {}
        self.partial = partial
        self.walked = None
        self.data = None


def chunk_head(buf, lo):
    """
    Decode the Chunk record whose content starts at ``buf[lo]``.

    Returns (start, end, uncompressed size, CRC, compression, data start, data end).
    """
    start, end, usize, crc = _CHUNK_HEAD.unpack_from(buf, lo)
    compression, p = decode_string(buf, lo + 28)
    (clen,) = struct.unpack_from('<Q', buf, p)
    return start, end, usize, crc, compression, p + 8, p + 8 + clen


def decompress(buf, chunk, zstd):
    """
    Return the records of `chunk`, checked against its size and CRC (any error if corrupt).

    `zstd` is a ``zstandard.ZstdDecompressor``; lz4 chunks need the ``lz4`` package.
    """
    raw = memoryview(buf)[chunk.lo:chunk.hi]
    if chunk.compression == 'zstd':
        out = zstd.decompress(raw, max_output_size=chunk.usize)
    elif chunk.compression == 'lz4':
        import lz4.frame
        out = lz4.frame.decompress(bytes(raw))
    elif chunk.compression == '':
        out = bytes(raw)
    else:
        raise ValueError(f'unsupported chunk compression {chunk.compression!r}')
    if len(out) != chunk.usize:
        raise ValueError(f'chunk size {len(out)} != {chunk.usize}')
    if chunk.crc and zlib.crc32(out) != chunk.crc:
        raise ValueError('chunk CRC mismatch')
    return out


def salvage(buf, lo, zstd):
    """
    Return a partial :class:`Chunk` of the records of a Chunk cut by the end of `buf`.

    `lo` is where the record's content starts; the data is decompressed as far as it goes
    (a streaming decompressor returns what the complete frames hold). None if nothing can be
    recovered.
    """
    n = len(buf)
    try:
        start, end, usize, crc, compression, dlo, _ = chunk_head(buf, lo)
    except (struct.error, ValueError):
        return None
    if dlo >= n:
        return None
    data = buf[dlo:n]
    try:
        if compression == 'zstd':
            data = zstd.decompressobj().decompress(data)
        elif compression == 'lz4':
            import lz4.frame
            data = lz4.frame.LZ4FrameDecompressor().decompress(data)
    except Exception:  # noqa: B902 - any decoder error just means nothing is salvageable
        return None
    chunk = Chunk(start, end, compression, usize, 0, dlo, n, partial=True)
    chunk.data = data
    return chunk


def walk(data, register):
    """
    Walk the records of a chunk's `data`.

    Parameters
    ----------
    data : bytes
        Decompressed records.
    register : callable
        ``register(data, opcode, content_offset)`` for each Schema and Channel record.

    Returns
    -------
    arrays : tuple of numpy.ndarray
        int64 (channel, log time [ns], data offset, data length) of every message, in file
        order.
    complete : bool
        False if `data` ends inside a record.

    """
    n, pos, rows = len(data), 0, []
    while pos + 9 <= n:
        op, length = RECORD_HEAD.unpack_from(data, pos)
        hi = pos + 9 + length
        if hi > n:
            break
        if op == OP_MESSAGE and length >= 22:
            cid, _, log_time = MESSAGE_HEAD.unpack_from(data, pos + 9)
            rows.append((cid, log_time, pos + 31, length - 22))
        elif op in (OP_SCHEMA, OP_CHANNEL):
            try:
                register(data, op, pos + 9)
            except struct.error:
                pass
        pos = hi
    cols = zip(*rows) if rows else ((), (), (), ())
    return tuple(np.array(col, dtype=np.int64) for col in cols), pos == n


def from_index(chunk, data, cids):
    """
    Message arrays of the channels `cids` of `chunk`, from its MessageIndex records.

    Returns the arrays of :func:`walk` (grouped by channel), or None if the index does not
    match the records in `data` (then walk them instead).
    """
    parts = [(cid, chunk.index[cid]) for cid in sorted(cids) if cid in chunk.index]
    if not parts:
        return tuple(np.empty(0, dtype=np.int64) for _ in range(4))
    cid = np.concatenate([np.full(len(p), c, dtype=np.int64) for c, p in parts])
    pairs = np.concatenate([p for _, p in parts]).astype(np.int64)
    times, offs = pairs[:, 0], pairs[:, 1]
    u8 = np.frombuffer(data, dtype=np.uint8)
    if offs.size and (offs.min() < 0 or offs.max() + 31 > u8.size):
        return None
    head = u8[offs[:, None] + np.arange(11)]
    lengths = head[:, 1:9].copy().view('<u8')[:, 0].astype(np.int64)
    channels = head[:, 9:11].copy().view('<u2')[:, 0]
    if (np.any(head[:, 0] != OP_MESSAGE) or np.any(channels != cid) or np.any(lengths < 22)
            or np.any(offs + 9 + lengths > u8.size)):
        return None
    return cid, times, offs + 31, lengths - 22

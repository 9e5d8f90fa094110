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
The parsed structure of one MCAP file, read as far as its records are complete.

:class:`BagFile` reads the whole file (or maps it, ``mapped=True``: then memory is what
:meth:`BagFile.unmap` has not yet given back), its Header and (if the file was finished) its
summary section, then walks the data section once: Schema, Channel and Metadata records are
decoded, chunks are only located (see :mod:`~insalign_ros.bag.chunk_reader`; they are
decompressed when their messages are asked for), and loose Message records are collected.

Recovery of truncated files: the walk stops at the first record that the end of the file cuts
(or that is invalid), keeps everything before it, salvages the complete messages of a cut
chunk, and notes a warning; ``truncated`` then is True. Only an empty file or one that is not
MCAP at all raises :class:`BagReadError`.
"""

import mmap
import os
import struct

import numpy as np
import zstandard

from insalign_ros.bag import chunk_reader
from insalign_ros.bag.records import decode_string, decode_string_map, MAGIC, MESSAGE_HEAD
from insalign_ros.bag.records import OP_CHANNEL, OP_CHUNK, OP_DATA_END, OP_FOOTER, OP_HEADER
from insalign_ros.bag.records import OP_MESSAGE, OP_MESSAGE_INDEX, OP_METADATA, OP_SCHEMA
from insalign_ros.bag.records import RECORD_HEAD
from insalign_ros.bag.summary_section import read_summary


_WALK_UNMAP = 1 << 25
"""Bytes walked between two :meth:`BagFile.unmap` calls of the walk (mapped files only)."""


class BagReadError(ValueError):
    """The bag cannot be read (not an MCAP file, empty, unknown topic...)."""


class BagFile:
    """
    The parsed structure of one MCAP file (records walked, chunks decompressed lazily).

    Attributes
    ----------
    path : str
        The file.
    buf : bytes or mmap.mmap
        Its whole content (a read-only map with ``mapped=True``: a file that another
        process cuts shorter while it is mapped must not be read, the pages past its new end
        would fault).
    schemas : dict
        {schema id: (type name, schema encoding)}.
    channels : dict
        {channel id: (topic, schema id, message encoding, metadata dict)}.
    metadata : dict
        {Metadata record name: dict}.
    chunks : list of chunk_reader.Chunk
        In file order; loose messages form a last pseudo chunk with ``lo == 0``.
    summary : dict or None
        What :func:`insalign_ros.bag.summary_section.read_summary` found.
    truncated : bool
        The file is cut short or damaged; ``warnings`` says where.
    warnings : list of str
        What went wrong while reading.

    Raises
    ------
    BagReadError
        If the file cannot be read, is empty, or is not MCAP.

    """

    def __init__(self, path, mapped=False):
        self.path = os.fspath(path)
        try:
            with open(self.path, 'rb') as stream:
                self.buf = _map(stream) if mapped else stream.read()
        except OSError as err:
            raise BagReadError(f'cannot read bag {self.path!r}: {err.strerror}') from None
        if not self.buf:
            raise BagReadError(f'{self.path!r} is empty, not an MCAP bag')
        if self.buf[:8] != MAGIC:
            raise BagReadError(f'{self.path!r} is not an MCAP file (bad magic bytes)')
        self.schemas, self.channels, self.metadata = {}, {}, {}
        self.chunks, self.warnings = [], []
        self.truncated = False
        self.summary = None
        self.profile = self.library = ''
        self._zstd = zstandard.ZstdDecompressor()
        self._read_header()
        self._read_summary()
        self._walk_top()

    def _warn(self, text, truncated=True):
        self.warnings.append(text)
        self.truncated = self.truncated or truncated

    def _read_header(self):
        buf = self.buf
        if len(buf) < 17 or buf[8] != OP_HEADER:
            if len(buf) < 17:
                self._warn('file is truncated inside the MCAP header')
                self.pos = len(buf)
                return
            raise BagReadError(f'{self.path!r} is not a valid MCAP file (no Header record)')
        (length,) = struct.unpack_from('<Q', buf, 9)
        self.pos = 17 + length
        if self.pos > len(buf):
            self._warn('file is truncated inside the MCAP header')
            return
        try:
            self.profile, p = decode_string(buf, 17)
            self.library, _ = decode_string(buf, p)
        except struct.error:
            raise BagReadError(f'{self.path!r} has a malformed MCAP Header record') from None
        if self.profile != 'ros2':
            self.warnings.append(f'MCAP profile is {self.profile!r}, not ros2')

    def _read_summary(self):
        try:
            self.summary = read_summary(self.buf, self.pos, self.register)
        except struct.error:
            self.warnings.append('summary section is malformed; scanned the data instead')

    def register(self, buf, op, lo):
        """Register the Schema, Channel or Metadata record whose content starts at buf[lo]."""
        if op == OP_SCHEMA:
            (sid,) = struct.unpack_from('<H', buf, lo)
            name, p = decode_string(buf, lo + 2)
            encoding, p = decode_string(buf, p)
            self.schemas[sid] = (name, encoding)
        elif op == OP_CHANNEL:
            cid, sid = struct.unpack_from('<HH', buf, lo)
            topic, p = decode_string(buf, lo + 4)
            encoding, p = decode_string(buf, p)
            meta, _ = decode_string_map(buf, p)
            self.channels[cid] = (topic, sid, encoding, meta)
        elif op == OP_METADATA:
            name, p = decode_string(buf, lo)
            self.metadata[name], _ = decode_string_map(buf, p)

    # -- data section ---------------------------------------------------------------------

    def _walk_top(self):
        buf, n, pos = self.buf, len(self.buf), self.pos
        last_chunk, ended = None, False
        given_back = 0
        loose = []
        while not self.truncated:
            if pos + 9 > n:
                if last_chunk is not None:
                    last_chunk.index = {}  # its message indexes may be incomplete
                self._warn(f'file is truncated at byte {n}: no DataEnd/Footer record')
                break
            op, length = RECORD_HEAD.unpack_from(buf, pos)
            lo, hi = pos + 9, pos + 9 + length
            if op == 0 or 0x10 <= op < 0x80:
                self._warn(f'invalid record (opcode 0x{op:02x}) at byte {pos}; '
                           f'stopped reading there')
                break
            if hi > n:
                if last_chunk is not None:
                    last_chunk.index = {}
                if op == OP_CHUNK:
                    salvaged = chunk_reader.salvage(buf, lo, self._zstd)
                    if salvaged is not None:
                        self.chunks.append(salvaged)
                self._warn(f'file is truncated at byte {n} inside a record at byte {pos} '
                           f'(opcode 0x{op:02x})')
                break
            try:
                if op == OP_CHUNK:
                    last_chunk = self._chunk_record(lo, hi)
                elif op == OP_MESSAGE_INDEX and last_chunk is not None:
                    cid, size = struct.unpack_from('<HI', buf, lo)
                    pairs = np.frombuffer(buf, dtype='<u8', count=size // 8, offset=lo + 6)
                    last_chunk.index[cid] = pairs.reshape(-1, 2)
                elif op == OP_MESSAGE and length >= 22:
                    cid, _, log_time = MESSAGE_HEAD.unpack_from(buf, lo)
                    loose.append((cid, log_time, lo + 22, length - 22))
                elif op in (OP_SCHEMA, OP_CHANNEL, OP_METADATA):
                    self.register(buf, op, lo)
                elif op in (OP_DATA_END, OP_FOOTER):
                    ended = True
                    break
            except (struct.error, ValueError) as err:
                self._warn(f'malformed record (opcode 0x{op:02x}) at byte {pos}: {err}')
                break
            if op not in (OP_CHUNK, OP_MESSAGE_INDEX):
                last_chunk = None
            pos = hi
            if pos > given_back + _WALK_UNMAP:  # each header touched mapped 64 kB around it
                self.unmap(given_back, pos - _WALK_UNMAP // 2)
                given_back = pos - _WALK_UNMAP // 2
        if ended and (n < 37 or buf[-8:] != MAGIC):
            self._warn('file is truncated after its data section (summary/footer missing)')
        if loose:
            pseudo = chunk_reader.Chunk(0, 0, '', 0, 0, 0, 0)
            pseudo.data = buf
            pseudo.walked = tuple(np.array(col, dtype=np.int64) for col in zip(*loose))
            self.chunks.append(pseudo)

    def _chunk_record(self, lo, hi):
        start, end, usize, crc, compression, dlo, dhi = chunk_reader.chunk_head(self.buf, lo)
        if dhi > hi:
            raise ValueError('chunk data runs past its record')
        chunk = chunk_reader.Chunk(start, end, compression, usize, crc, dlo, dhi)
        self.chunks.append(chunk)
        return chunk

    # -- chunks -----------------------------------------------------------------------------

    def data(self, chunk):
        """Decompressed records of `chunk` (b'' if corrupt, with a warning)."""
        if chunk.data is None:
            try:
                out = chunk_reader.decompress(self.buf, chunk, self._zstd)
            except Exception as err:  # noqa: B902 - zstd/lz4 raise their own error types
                self._warn(f'skipped corrupt chunk at byte {chunk.lo}: {err}', truncated=False)
                out = b''
            chunk.data = out
        return chunk.data

    def forget(self, chunk):
        """Drop what was decompressed and walked of `chunk` (read again if asked again)."""
        if chunk.lo and not chunk.partial:  # loose messages (lo == 0) and a salvaged chunk
            # keep their data: the file itself, or what only salvage could decompress
            chunk.data = None
            chunk.walked = None

    def unmap(self, lo, hi):
        """
        Give back the mapped pages of the file's bytes ``lo:hi`` (``mapped=True`` only).

        A page given back is read again from the file (the page cache) if it is touched
        later: reading a bag once, front to back, so takes memory independent of its length.
        """
        if isinstance(self.buf, mmap.mmap):
            lo = max(lo - lo % mmap.PAGESIZE, 0)
            hi = min(hi, len(self.buf))
            if hi > lo:
                self.buf.madvise(mmap.MADV_DONTNEED, lo, hi - lo)

    def walk(self, chunk):
        """(channel, log time, data offset, data length) arrays of every message in `chunk`."""
        if chunk.walked is None:
            walked, complete = chunk_reader.walk(self.data(chunk), self.register)
            if not complete and not chunk.partial:
                self._warn(f'chunk at byte {chunk.lo} ends inside a record', truncated=False)
            chunk.walked = walked
        return chunk.walked

    def messages(self, chunk, cids=None):
        """Arrays (channel, log time, offset, length) of `chunk`, in log-time order."""
        if cids is not None and chunk.walked is None and chunk.index \
                and not cids & chunk.index.keys():
            return None
        out = None
        if chunk.walked is None and chunk.index:
            out = chunk_reader.from_index(chunk, self.data(chunk),
                                          cids if cids is not None else chunk.index.keys())
        if out is None:
            out = self.walk(chunk)
            if cids is not None:
                keep = np.isin(out[0], list(cids))
                out = tuple(col[keep] for col in out)
        cid, times, offs, lengths = out
        if times.size > 1 and np.any(times[1:] < times[:-1]):
            order = np.lexsort((offs, times))
            out = tuple(col[order] for col in out)
        return out

    def ensure_channels(self):
        """Walk the chunks that may hold Channel records (those without usable indexes)."""
        for chunk in self.chunks:
            if chunk.walked is None and (not chunk.index
                                         or chunk.index.keys() - self.channels.keys()):
                self.walk(chunk)

    def topic_table(self):
        """{channel id: (topic, type name, message encoding, metadata)}."""
        self.ensure_channels()
        return {cid: (topic, self.schemas.get(sid, ('', ''))[0], enc, meta)
                for cid, (topic, sid, enc, meta) in self.channels.items()}


def _map(stream):
    """Map an open file read-only; an empty file gives b'' (mmap refuses zero length)."""
    if os.fstat(stream.fileno()).st_size == 0:
        return b''
    return mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ)

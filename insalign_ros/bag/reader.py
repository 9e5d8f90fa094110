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
"""Fast, truncation-tolerant reader of ROS 2 MCAP bags.

The file is read into memory and its records are walked directly (``struct.unpack_from``,
zstd/lz4 chunk decompression); message indexes, when present, locate the messages of a channel
without a Python loop, so :func:`read_imu` decodes 60 000 Imu messages in tens of milliseconds.

A file that is cut short (a killed recorder, a partial copy) is read as far as its records are
complete, including the complete messages of a partially written chunk; the returned
:class:`ReadReport` then has ``truncated=True`` and a warning. A file that is empty or not an
MCAP file at all raises :class:`BagReadError`.
"""

import dataclasses
import heapq
import os
import struct
import zlib

import numpy as np
import zstandard

from insalign_ros.bag import imu_cdr
from insalign_ros.bag.writer import MAGIC
from insalign_ros.bag.writer import OP_CHANNEL, OP_CHUNK, OP_CHUNK_INDEX, OP_DATA_END
from insalign_ros.bag.writer import OP_FOOTER, OP_HEADER, OP_MESSAGE, OP_MESSAGE_INDEX
from insalign_ros.bag.writer import OP_METADATA, OP_METADATA_INDEX, OP_SCHEMA, OP_STATISTICS

IMU_TYPE = 'sensor_msgs/msg/Imu'
DEFAULT_IMU_TOPIC = '/imu/data_raw'
_REC = struct.Struct('<BQ')
_MSG = struct.Struct('<HIQ')  # channel, sequence, log time
_CHUNK_HEAD = struct.Struct('<QQQI')


class BagReadError(ValueError):
    """The bag cannot be read (not an MCAP file, empty, unknown topic...)."""


@dataclasses.dataclass
class ReadReport:
    """What :func:`read_imu` read, and what went wrong on the way."""

    path: str
    topic: str = ''
    type_name: str = ''
    message_count: int = 0
    truncated: bool = False
    finalized: bool = False  # the file has its summary section (the writer was closed)
    warnings: list = dataclasses.field(default_factory=list)

    @property
    def warning(self):
        """All warnings in one line ('' if none)."""
        return '; '.join(self.warnings)


@dataclasses.dataclass
class TopicSummary:
    """One topic of a bag, as ``ros2 bag info`` lists it."""

    name: str
    type_name: str
    message_count: int
    serialization_format: str
    offered_qos_profiles: str = ''
    type_hash: str = ''


@dataclasses.dataclass
class BagSummary:
    """Metadata of a bag, from its summary section or, failing that, a scan."""

    path: str
    size_bytes: int
    storage_id: str
    profile: str
    library: str
    ros_distro: str
    compression: str
    message_count: int
    start_ns: int
    end_ns: int
    topics: list
    chunk_count: int
    finalized: bool
    truncated: bool
    warnings: list

    @property
    def duration_ns(self):
        """``end_ns - start_ns`` [ns] (0 for an empty bag)."""
        return self.end_ns - self.start_ns if self.message_count else 0


def _string(buf, pos):
    (n,) = struct.unpack_from('<I', buf, pos)
    end = pos + 4 + n
    if end > len(buf):
        raise struct.error('string runs past its record')
    return bytes(buf[pos + 4:end]).decode('utf-8', errors='replace'), end


def _string_map(buf, pos):
    (n,) = struct.unpack_from('<I', buf, pos)
    end, out = pos + 4 + n, {}
    pos += 4
    while pos < end:
        key, pos = _string(buf, pos)
        out[key], pos = _string(buf, pos)
    return out, end


class _Chunk:
    __slots__ = ('start', 'end', 'compression', 'usize', 'crc', 'lo', 'hi', 'index', 'partial',
                 'walked', 'data')

    def __init__(self, start, end, compression, usize, crc, lo, hi, partial=False):
        self.start, self.end, self.compression = start, end, compression
        self.usize, self.crc, self.lo, self.hi = usize, crc, lo, hi
        self.index = {}
        self.partial = partial
        self.walked = None
        self.data = None


class _Bag:
    """The parsed structure of one MCAP file (records walked, chunks decompressed lazily)."""

    def __init__(self, path):
        self.path = os.fspath(path)
        try:
            with open(self.path, 'rb') as stream:
                self.buf = stream.read()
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
            self.profile, p = _string(buf, 17)
            self.library, _ = _string(buf, p)
        except struct.error:
            raise BagReadError(f'{self.path!r} has a malformed MCAP Header record') from None
        if self.profile != 'ros2':
            self.warnings.append(f'MCAP profile is {self.profile!r}, not ros2')

    def _read_summary(self):
        buf = self.buf
        if len(buf) < 8 + 37 + 9 or buf[-8:] != MAGIC or buf[-37] != OP_FOOTER:
            return
        summary_start, _, _ = struct.unpack_from('<QQI', buf, len(buf) - 28)
        if not summary_start or not self.pos <= summary_start <= len(buf) - 37:
            return
        summary = {'statistics': None, 'chunk_indexes': [], 'metadata_index': {}}
        pos, end = summary_start, len(buf) - 37
        try:
            while pos + 9 <= end:
                op, length = _REC.unpack_from(buf, pos)
                lo, pos = pos + 9, pos + 9 + length
                if op in (OP_SCHEMA, OP_CHANNEL):
                    self._record(buf, op, lo)
                elif op == OP_STATISTICS:
                    vals = struct.unpack_from('<QHIIIIQQ', buf, lo)
                    counts_len = struct.unpack_from('<I', buf, lo + 42)[0]
                    counts = dict(struct.iter_unpack('<HQ', buf[lo + 46:lo + 46 + counts_len]))
                    summary['statistics'] = (vals, counts)
                elif op == OP_CHUNK_INDEX:
                    map_len = struct.unpack_from('<I', buf, lo + 32)[0]
                    comp, _ = _string(buf, lo + 44 + map_len)
                    summary['chunk_indexes'].append(comp)
                elif op == OP_METADATA_INDEX:
                    offset, _ = struct.unpack_from('<QQ', buf, lo)
                    name, _ = _string(buf, lo + 16)
                    summary['metadata_index'][name] = offset
        except struct.error:
            self.warnings.append('summary section is malformed; scanned the data instead')
            return
        self.summary = summary

    def _record(self, buf, op, lo):
        """Register the Schema, Channel or Metadata record whose content starts at buf[lo]."""
        if op == OP_SCHEMA:
            (sid,) = struct.unpack_from('<H', buf, lo)
            name, p = _string(buf, lo + 2)
            encoding, p = _string(buf, p)
            self.schemas[sid] = (name, encoding)
        elif op == OP_CHANNEL:
            cid, sid = struct.unpack_from('<HH', buf, lo)
            topic, p = _string(buf, lo + 4)
            encoding, p = _string(buf, p)
            meta, _ = _string_map(buf, p)
            self.channels[cid] = (topic, sid, encoding, meta)
        elif op == OP_METADATA:
            name, p = _string(buf, lo)
            self.metadata[name], _ = _string_map(buf, p)

    # -- data section ---------------------------------------------------------------------

    def _walk_top(self):
        buf, n, pos = self.buf, len(self.buf), self.pos
        last_chunk, ended = None, False
        loose = []
        while not self.truncated:
            if pos + 9 > n:
                if last_chunk is not None:
                    last_chunk.index = {}  # its message indexes may be incomplete
                self._warn(f'file is truncated at byte {n}: no DataEnd/Footer record')
                break
            op, length = _REC.unpack_from(buf, pos)
            lo, hi = pos + 9, pos + 9 + length
            if op == 0 or 0x10 <= op < 0x80:
                self._warn(f'invalid record (opcode 0x{op:02x}) at byte {pos}; '
                           f'stopped reading there')
                break
            if hi > n:
                if last_chunk is not None:
                    last_chunk.index = {}
                if op == OP_CHUNK:
                    self._partial_chunk(lo, n)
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
                    cid, _, log_time = _MSG.unpack_from(buf, lo)
                    loose.append((cid, log_time, lo + 22, length - 22))
                elif op in (OP_SCHEMA, OP_CHANNEL, OP_METADATA):
                    self._record(buf, op, lo)
                elif op in (OP_DATA_END, OP_FOOTER):
                    ended = True
                    break
            except (struct.error, ValueError) as err:
                self._warn(f'malformed record (opcode 0x{op:02x}) at byte {pos}: {err}')
                break
            if op not in (OP_CHUNK, OP_MESSAGE_INDEX):
                last_chunk = None
            pos = hi
        if ended and (n < 37 or buf[-8:] != MAGIC):
            self._warn('file is truncated after its data section (summary/footer missing)')
        if loose:
            pseudo = _Chunk(0, 0, '', 0, 0, 0, 0)
            pseudo.data = buf
            pseudo.walked = tuple(np.array(col, dtype=np.int64) for col in zip(*loose))
            self.chunks.append(pseudo)

    def _chunk_head(self, lo, hi):
        start, end, usize, crc = _CHUNK_HEAD.unpack_from(self.buf, lo)
        compression, p = _string(self.buf, lo + 28)
        (clen,) = struct.unpack_from('<Q', self.buf, p)
        return start, end, usize, crc, compression, p + 8, p + 8 + clen

    def _chunk_record(self, lo, hi):
        start, end, usize, crc, compression, dlo, dhi = self._chunk_head(lo, hi)
        if dhi > hi:
            raise ValueError('chunk data runs past its record')
        chunk = _Chunk(start, end, compression, usize, crc, dlo, dhi)
        self.chunks.append(chunk)
        return chunk

    def _partial_chunk(self, lo, n):
        """Salvage the complete messages of a chunk cut by the end of the file."""
        try:
            start, end, usize, crc, compression, dlo, _ = self._chunk_head(lo, n)
        except (struct.error, ValueError):
            return
        if dlo >= n:
            return
        data = self.buf[dlo:n]
        try:
            if compression == 'zstd':
                data = self._zstd.decompressobj().decompress(data)
            elif compression == 'lz4':
                import lz4.frame
                data = lz4.frame.LZ4FrameDecompressor().decompress(data)
        except Exception:  # noqa: B902 - any decoder error just means nothing is salvageable
            return
        chunk = _Chunk(start, end, compression, usize, 0, dlo, n, partial=True)
        chunk.data = data
        self.chunks.append(chunk)

    def data(self, chunk):
        """Decompressed records of `chunk` (b'' if corrupt, with a warning)."""
        if chunk.data is None:
            raw = memoryview(self.buf)[chunk.lo:chunk.hi]
            try:
                if chunk.compression == 'zstd':
                    out = self._zstd.decompress(raw, max_output_size=chunk.usize)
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
            except Exception as err:  # noqa: B902 - zstd/lz4 raise their own error types
                self._warn(f'skipped corrupt chunk at byte {chunk.lo}: {err}', truncated=False)
                out = b''
            chunk.data = out
        return chunk.data

    def walk(self, chunk):
        """(channel, log time, data offset, data length) arrays of every message in `chunk`."""
        if chunk.walked is None:
            buf = self.data(chunk)
            n, pos, rows = len(buf), 0, []
            while pos + 9 <= n:
                op, length = _REC.unpack_from(buf, pos)
                hi = pos + 9 + length
                if hi > n:
                    break
                if op == OP_MESSAGE and length >= 22:
                    cid, _, log_time = _MSG.unpack_from(buf, pos + 9)
                    rows.append((cid, log_time, pos + 31, length - 22))
                elif op in (OP_SCHEMA, OP_CHANNEL):
                    try:
                        self._record(buf, op, pos + 9)
                    except struct.error:
                        pass
                pos = hi
            if pos != n and not chunk.partial:
                self._warn(f'chunk at byte {chunk.lo} ends inside a record', truncated=False)
            cols = zip(*rows) if rows else ((), (), (), ())
            chunk.walked = tuple(np.array(col, dtype=np.int64) for col in cols)
        return chunk.walked

    def _from_index(self, chunk, cids):
        buf = self.data(chunk)
        parts = [(cid, chunk.index[cid]) for cid in sorted(cids) if cid in chunk.index]
        if not parts:
            return tuple(np.empty(0, dtype=np.int64) for _ in range(4))
        cid = np.concatenate([np.full(len(p), c, dtype=np.int64) for c, p in parts])
        pairs = np.concatenate([p for _, p in parts]).astype(np.int64)
        times, offs = pairs[:, 0], pairs[:, 1]
        u8 = np.frombuffer(buf, dtype=np.uint8)
        if offs.size and (offs.min() < 0 or offs.max() + 31 > u8.size):
            return None
        head = u8[offs[:, None] + np.arange(11)]
        lengths = head[:, 1:9].copy().view('<u8')[:, 0].astype(np.int64)
        channels = head[:, 9:11].copy().view('<u2')[:, 0]
        if (np.any(head[:, 0] != OP_MESSAGE) or np.any(channels != cid) or np.any(lengths < 22)
                or np.any(offs + 9 + lengths > u8.size)):
            return None
        return cid, times, offs + 31, lengths - 22

    def messages(self, chunk, cids=None):
        """Arrays (channel, log time, offset, length) of `chunk`, in log-time order."""
        if cids is not None and chunk.walked is None and chunk.index \
                and not cids & chunk.index.keys():
            return None
        out = None
        if chunk.walked is None and chunk.index:
            out = self._from_index(chunk, cids if cids is not None else chunk.index.keys())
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


def _slash(topic):
    return topic if topic.startswith('/') else '/' + topic


def _select(table, topics):
    """Channel ids of the topics named in `topics` (None: all), or BagReadError."""
    if topics is None:
        return set(table)
    if isinstance(topics, str):
        topics = [topics]
    wanted = {_slash(t) for t in topics}
    cids = {cid for cid, row in table.items() if _slash(row[0]) in wanted}
    missing = wanted - {_slash(table[cid][0]) for cid in cids}
    if missing:
        available = sorted({row[0] for row in table.values()})
        raise BagReadError(f'topic(s) {sorted(missing)} not in the bag; '
                           f'available topics: {available}')
    return cids


def _ordered(bag, cids):
    """[(chunk data, (channel, time, offset, length) arrays)] of the chunks holding `cids`."""
    parts = []
    for chunk in bag.chunks:
        arrays = bag.messages(chunk, cids)
        if arrays is not None and arrays[1].size:
            parts.append((bag.data(chunk), arrays))
    return parts


def iter_bag(path, topics=None):
    """Iterate over the messages of an MCAP bag in log-time order.

    Parameters
    ----------
    path : str or os.PathLike
        ``.mcap`` file.
    topics : str, iterable of str or None
        Only these topics (leading ``/`` optional); None for all.

    Yields
    ------
    tuple
        ``(topic, type_name, log_time_ns, cdr_bytes)``.

    Raises
    ------
    BagReadError
        If the file is not a readable MCAP file or a topic is not in it. A truncated file is
        read as far as possible without raising.

    """
    bag = _Bag(path)
    table = bag.topic_table()
    cids = _select(table, topics)
    parts = _ordered(bag, cids)

    def gen(data, arrays):
        mv = memoryview(data)
        for cid, t, off, n in zip(*(a.tolist() for a in arrays)):
            row = table.get(cid)
            if row is not None:
                yield t, row[0], row[1], bytes(mv[off:off + n])

    sequential = all(parts[i][1][1][0] >= parts[i - 1][1][1][-1] for i in range(1, len(parts)))
    streams = [gen(data, arrays) for data, arrays in parts]
    merged = ((x for s in streams for x in s) if sequential
              else heapq.merge(*streams, key=lambda item: item[0]))
    for t, topic, type_name, data in merged:
        yield topic, type_name, t, data


def _imu_channels(table, topic):
    imu = {cid: row for cid, row in table.items() if row[1] == IMU_TYPE}
    if topic is not None:
        cids = _select(table, topic)
        bad = sorted({table[c][1] for c in cids} - {IMU_TYPE})
        if bad:
            raise BagReadError(f'topic {_slash(topic)!r} has type {bad[0]}, not {IMU_TYPE}')
        return cids
    names = sorted({_slash(row[0]) for row in imu.values()})
    if len(names) == 1:
        return set(imu)
    if DEFAULT_IMU_TOPIC in names:
        return {cid for cid, row in imu.items() if _slash(row[0]) == DEFAULT_IMU_TOPIC}
    available = sorted(f'{row[0]} ({row[1]})' for row in table.values())
    if not names:
        raise BagReadError(f'no {IMU_TYPE} topic in the bag; available topics: {available}')
    raise BagReadError(f'several {IMU_TYPE} topics {names}; pass `topic`')


def read_imu(path, topic=None):
    """Read and decode every ``sensor_msgs/msg/Imu`` message of one topic in bulk.

    Parameters
    ----------
    path : str or os.PathLike
        ``.mcap`` file.
    topic : str or None
        Imu topic (leading ``/`` optional). None picks the only Imu topic, or
        ``/imu/data_raw`` if there are several.

    Returns
    -------
    arrays : dict
        The arrays of :func:`insalign_ros.bag.imu_cdr.decode_imu` plus ``log_time_ns``
        int64 (n,) [ns], sorted by log time.
    report : ReadReport
        Topic, count, and ``truncated`` / ``warnings`` for damaged files.

    Raises
    ------
    BagReadError
        If the file is not MCAP or empty, the topic is unknown or not Imu, or a message is
        malformed.

    """
    bag = _Bag(path)
    table = bag.topic_table()
    cids = _imu_channels(table, topic)
    parts = _ordered(bag, cids)
    try:
        arrays = imu_cdr.decode_imu_segments([(data, off, n) for data, (_, _, off, n) in parts])
    except imu_cdr.CdrDecodeError as err:
        raise BagReadError(f'{bag.path!r}: {err}') from None
    log_time = (np.concatenate([arrays[1] for _, arrays in parts]) if parts
                else np.empty(0, dtype=np.int64))
    if log_time.size > 1 and np.any(log_time[1:] < log_time[:-1]):
        order = np.argsort(log_time, kind='stable')
        log_time = log_time[order]
        for key, value in arrays.items():
            if isinstance(value, np.ndarray):
                arrays[key] = value[order]
            elif isinstance(value, list):
                arrays[key] = [value[i] for i in order.tolist()]
    arrays['log_time_ns'] = log_time
    name = table[next(iter(cids))][0] if cids else ''
    report = ReadReport(path=bag.path, topic=name, type_name=IMU_TYPE,
                        message_count=int(log_time.size), truncated=bag.truncated,
                        finalized=bag.summary is not None, warnings=list(bag.warnings))
    return arrays, report


def bag_summary(path):
    """Summarize a bag like ``ros2 bag info``: topics, types, counts, time range, compression.

    Uses the summary section when the file has one, and scans the records otherwise (so an
    unfinished or truncated file works too).

    Parameters
    ----------
    path : str or os.PathLike
        ``.mcap`` file.

    Returns
    -------
    BagSummary
        Times in ns since the epoch; ``finalized`` tells whether the summary section was used.

    Raises
    ------
    BagReadError
        If the file is empty or not MCAP.

    """
    bag = _Bag(path)
    summary = bag.summary
    counts, compressions = {}, set()
    if summary is not None and summary['statistics'] is not None:
        (count, *_rest, start, end), counts = summary['statistics']
        compressions.update(summary['chunk_indexes'])
        chunk_count = len(summary['chunk_indexes'])
        offset = summary['metadata_index'].get('rosbag2')
        if offset is not None and 'rosbag2' not in bag.metadata:
            try:
                bag._record(bag.buf, OP_METADATA, offset + 9)
            except struct.error:
                pass
    else:
        count, start, end = 0, None, None
        for chunk in bag.chunks:
            cid, t, _, _ = bag.messages(chunk)
            for c, k in zip(*np.unique(cid, return_counts=True)):
                counts[int(c)] = counts.get(int(c), 0) + int(k)
            if t.size:
                count += int(t.size)
                start = int(t.min()) if start is None else min(start, int(t.min()))
                end = int(t.max()) if end is None else max(end, int(t.max()))
            if chunk.lo:
                compressions.add(chunk.compression)
        chunk_count = sum(1 for c in bag.chunks if c.lo)
        start, end = start or 0, end or 0
    table = bag.topic_table()
    topics = [TopicSummary(name=row[0], type_name=row[1], message_count=int(counts.get(cid, 0)),
                           serialization_format=row[2],
                           offered_qos_profiles=row[3].get('offered_qos_profiles', ''),
                           type_hash=row[3].get('topic_type_hash', ''))
              for cid, row in sorted(table.items())]
    return BagSummary(
        path=bag.path, size_bytes=len(bag.buf), storage_id='mcap', profile=bag.profile,
        library=bag.library, ros_distro=_ros_distro(bag.metadata.get('rosbag2', {})),
        compression=', '.join(sorted(c or 'none' for c in compressions)),
        message_count=int(count), start_ns=int(start), end_ns=int(end), topics=topics,
        chunk_count=chunk_count, finalized=summary is not None, truncated=bag.truncated,
        warnings=list(bag.warnings))


def _ros_distro(record):
    text = record.get('serialized_metadata', '')
    for line in text.splitlines():
        if line.startswith('ros_distro:'):
            return line.split(':', 1)[1].strip().strip('"')
    return record.get('ROS_DISTRO', '')

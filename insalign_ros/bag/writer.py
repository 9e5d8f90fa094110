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
"""Crash-safe, deterministic writer of single-file ROS 2 MCAP bags.

The file is what rosbag2_storage_mcap (Jazzy) writes, so ``ros2 bag info/play file.mcap``,
Foxglove, rosbags and the mcap tools read it: profile ``ros2``, schemas ``ros2msg`` built from
the installed ``.msg`` files, channels ``cdr`` with ``offered_qos_profiles`` and
``topic_type_hash`` metadata, zstd chunks with message indexes, the ``rosbag2`` metadata record
(BagMetadata version 9) and a full summary section.

Crash safety: the file on disk is a valid MCAP at all times. Every flush writes the pending
records, the closed chunk and its message indexes followed by ``DataEnd``, an empty ``Footer``
and the closing magic, in one ``pwrite`` at the end of the data written so far; the next flush
overwrites that tail. A chunk is flushed when it reaches ``chunk_size`` bytes, ``flush_messages``
messages, or is ``flush_period_s`` of wall time old (checked on every write and by a daemon
thread), so a SIGKILLed recorder loses at most the last period. ``close()`` replaces the tail with
the metadata record, the summary and the real footer.

Determinism: no clock, host or version enters the bytes. Pass ``flush_period_s=None`` to make
chunk boundaries independent of wall time; then equal inputs give byte-identical files.
"""

import errno
import os
import struct
import threading
import time
import weakref
import zlib

import numpy as np
import zstandard

from insalign_ros.bag import qos as qos_mod
from insalign_ros.bag import schema as schema_mod

MAGIC = b'\x89MCAP0\r\n'
LIBRARY = 'insalign_ros'
PROFILE = 'ros2'
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE = 0x01, 0x02, 0x03, 0x04, 0x05
OP_CHUNK, OP_MESSAGE_INDEX, OP_CHUNK_INDEX = 0x06, 0x07, 0x08
OP_STATISTICS, OP_METADATA, OP_METADATA_INDEX = 0x0B, 0x0C, 0x0D
OP_SUMMARY_OFFSET, OP_DATA_END = 0x0E, 0x0F
MESSAGE_HEADER = struct.Struct('<BQHIQQ')  # opcode, length, channel, sequence, log, publish
DEFAULT_CHUNK_SIZE = 768 * 1024  # bytes of uncompressed records, as mcap-cpp / rosbag2
_U64_MAX = 2**64 - 1
_FOOTER_CONTENT = struct.Struct('<QQI')


def _str(text):
    data = text.encode('utf-8')
    return struct.pack('<I', len(data)) + data


def _map(pairs):
    body = b''.join(_str(k) + _str(v) for k, v in pairs)
    return struct.pack('<I', len(body)) + body


def record(opcode, content):
    """Frame `content` as one MCAP record: opcode (u8), length (u64), content."""
    return struct.pack('<BQ', opcode, len(content)) + content


def footer(summary_start=0, summary_offset_start=0, summary_crc=0):
    """Return the Footer record followed by the closing magic."""
    content = _FOOTER_CONTENT.pack(summary_start, summary_offset_start, summary_crc)
    return record(OP_FOOTER, content) + MAGIC


_TAIL = record(OP_DATA_END, struct.pack('<I', 0)) + footer()  # tail of an unfinished file


class BagWriteError(OSError):
    """Writing the bag failed (unwritable path, disk full...); ``filename`` is the bag path."""


def _name(topic):
    if not isinstance(topic, str) or not topic.strip('/'):
        raise ValueError(f'`topic` must be a non-empty topic name, got {topic!r}')
    return topic if topic.startswith('/') else '/' + topic


class BagWriter:
    """Write ROS 2 messages into one ``.mcap`` file.

    Parameters
    ----------
    path : str or os.PathLike
        Output file (conventionally ``*.mcap``); a single file, not a rosbag2 folder.
    compression : {'zstd', None}
        Chunk compression; ``None`` or ``''`` stores chunks uncompressed.
    chunk_size : int
        Close a chunk once its uncompressed records reach this size [bytes].
    flush_period_s : float or None
        Close and write the open chunk once it is this old [s of wall time]; None disables
        time-based flushing (needed for byte-identical output).
    flush_messages : int or None
        Close the open chunk after this many messages; None for no limit.
    compression_level : int
        zstd level.
    overwrite : bool
        Replace an existing file; otherwise an existing `path` raises :class:`BagWriteError`.
    fsync : bool
        ``os.fsync`` after every flush (survives power loss, not only a killed process).
    ros_distro : str
        Written into the rosbag2 metadata record.
    custom_data : dict of str to str or None
        rosbag2 ``custom_data``.

    Raises
    ------
    BagWriteError
        If the file cannot be created or written.
    ValueError
        If an argument is invalid.

    """

    def __init__(self, path, *, compression='zstd', chunk_size=DEFAULT_CHUNK_SIZE,
                 flush_period_s=2.0, flush_messages=None, compression_level=1,
                 overwrite=False, fsync=False, ros_distro='jazzy', custom_data=None):
        if compression not in ('zstd', None, ''):
            raise ValueError(f"`compression` must be 'zstd' or None, got {compression!r}")
        if not isinstance(chunk_size, int) or chunk_size <= 0:
            raise ValueError(f'`chunk_size` must be a positive int [bytes], got {chunk_size!r}')
        if flush_period_s is not None and not flush_period_s > 0:
            raise ValueError(
                f'`flush_period_s` must be positive seconds or None, got {flush_period_s!r}')
        if flush_messages is not None and (not isinstance(flush_messages, int)
                                           or flush_messages <= 0):
            raise ValueError(f'`flush_messages` must be a positive int or None, '
                             f'got {flush_messages!r}')
        self.path = os.fspath(path)
        self._compression = compression or ''
        self._compressor = (zstandard.ZstdCompressor(level=compression_level)
                            if self._compression else None)
        self._chunk_size = chunk_size
        self._flush_period_s = flush_period_s
        self._flush_messages = flush_messages
        self._fsync = fsync
        self._ros_distro = ros_distro
        self._custom_data = dict(custom_data) if custom_data else None
        self._lock = threading.RLock()
        self._error = None
        self._closed = False
        self._fd = None
        self._schemas = {}  # type name -> (id, record bytes)
        self._channels = {}  # topic (with and without leading '/') -> channel id
        self._topics = []  # (channel id, topic, type, qos profiles, type hash, record bytes)
        self._counts = {}  # channel id -> messages
        self._seq = {}
        self._pending = bytearray()  # top-level records not yet on disk
        self._chunk_indexes = []
        self._message_count = 0
        self._flushed_count = 0
        self._start = None
        self._end = None
        self._reset_chunk()
        self._last_flush = time.monotonic()
        self._thread = None
        flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL)
        try:
            self._fd = os.open(self.path, flags | getattr(os, 'O_CLOEXEC', 0), 0o644)
        except OSError as err:
            self._fail(err)
        header = record(OP_HEADER, _str(PROFILE) + _str(LIBRARY))
        self._pos = 0
        self._write_at(MAGIC + header + _TAIL, len(MAGIC + header))

    # -- public API ---------------------------------------------------------------------------

    @property
    def message_count(self):
        """Messages written so far (including those still in the open chunk)."""
        return self._message_count

    @property
    def flushed_message_count(self):
        """Messages already on disk in a readable file."""
        return self._flushed_count

    @property
    def closed(self):
        """True once :meth:`close` has run."""
        return self._closed

    def add_topic(self, topic, type_name, qos='reliable', *, definition=None, type_hash=None):
        """Register a topic; returns its MCAP channel id (the same id for a repeated call).

        Parameters
        ----------
        topic : str
            Topic name; a missing leading ``/`` is added.
        type_name : str
            e.g. ``'sensor_msgs/msg/Imu'``; its definition is read from the installed files.
        qos : str or list of dict
            ``'reliable'``, ``'sensor_data'``, ``'transient_local'``, a rosbag2 QoS YAML string
            or a list of profile dicts (see :func:`insalign_ros.bag.qos.resolve_qos`).
        definition : tuple of (str, str) or None
            ``(schema_encoding, text)`` for a type that is not installed.
        type_hash : str or None
            RIHS01 hash; by default read from the installed ``.json`` ('' if absent).

        Returns
        -------
        int
            Channel id.

        Raises
        ------
        ValueError
            If the topic exists with another type or an argument is malformed.
        insalign_ros.bag.schema.DefinitionNotFoundError
            If the type is not installed and no `definition` is given.

        """
        name = _name(topic)
        type_name = schema_mod.normalize_type_name(type_name)
        qos_yaml, profiles = qos_mod.resolve_qos(qos)
        with self._lock:
            self._check_open()
            if name in self._channels:
                cid = self._channels[name]
                existing = next(t for t in self._topics if t[0] == cid)
                if existing[2] != type_name:
                    raise ValueError(f'`topic` {name!r} already has type {existing[2]}, '
                                     f'not {type_name}')
                return cid
            if type_name not in self._schemas:
                encoding, text = (definition if definition is not None
                                  else schema_mod.message_definition_with_encoding(type_name))
                sid = len(self._schemas) + 1
                data = text.encode('utf-8')
                rec = record(OP_SCHEMA, struct.pack('<H', sid) + _str(type_name)
                             + _str(encoding) + struct.pack('<I', len(data)) + data)
                self._schemas[type_name] = (sid, rec)
                self._pending += rec
            if type_hash is None:
                try:
                    type_hash = schema_mod.type_hash(type_name)
                except schema_mod.DefinitionNotFoundError:
                    type_hash = ''
            cid = len(self._topics) + 1
            meta = _map((('offered_qos_profiles', qos_yaml), ('topic_type_hash', type_hash)))
            rec = record(OP_CHANNEL, struct.pack('<HH', cid, self._schemas[type_name][0])
                         + _str(name) + _str('cdr') + meta)
            self._pending += rec
            self._topics.append((cid, name, type_name, profiles, type_hash, rec))
            self._channels[name] = cid
            self._channels[name[1:]] = cid
            self._counts[cid] = 0
            self._seq[cid] = 0
            return cid

    def write(self, topic, cdr_bytes, log_time_ns, publish_time_ns=None):
        """Append one serialized message.

        Parameters
        ----------
        topic : str
            A topic registered with :meth:`add_topic` (leading ``/`` optional).
        cdr_bytes : bytes-like
            The CDR message.
        log_time_ns : int
            Receive time [ns since the epoch]; ``ros2 bag play`` replays in this order.
        publish_time_ns : int or None
            Publish time [ns]; defaults to `log_time_ns`.

        Raises
        ------
        BagWriteError
            If writing failed now or earlier.
        ValueError
            If the topic is unknown or a time is not a non-negative int.

        """
        log_time_ns = self._time('log_time_ns', log_time_ns)
        publish_time_ns = (log_time_ns if publish_time_ns is None
                           else self._time('publish_time_ns', publish_time_ns))
        with self._lock:
            self._check_open()
            cid = self._cid(topic)
            seq = self._seq[cid]
            self._seq[cid] = (seq + 1) & 0xFFFFFFFF
            chunk = self._chunk
            self._idx_time.setdefault(cid, []).append(log_time_ns)
            self._idx_off.setdefault(cid, []).append(len(chunk))
            chunk += MESSAGE_HEADER.pack(OP_MESSAGE, 22 + len(cdr_bytes), cid, seq, log_time_ns,
                                         publish_time_ns)
            chunk += cdr_bytes
            self._account(cid, 1, log_time_ns, log_time_ns)
            self._maybe_flush()

    def write_many(self, topic, messages, log_time_ns, publish_time_ns=None):
        """Append many messages of one topic at once (vectorized when they have equal sizes).

        Parameters
        ----------
        topic : str
            A registered topic.
        messages : sequence of bytes-like, or numpy.ndarray
            n CDR messages, or a uint8 array of shape (n, size) with one message per row
            (as :func:`insalign_ros.bag.imu_cdr.encode_imu_array` returns).
        log_time_ns : array_like of int
            shape (n,) [ns].
        publish_time_ns : array_like of int or None
            shape (n,) [ns]; defaults to `log_time_ns`.

        Raises
        ------
        BagWriteError
            If writing failed now or earlier.
        ValueError
            On a shape mismatch or negative times.

        """
        log_t = np.asarray(log_time_ns)
        n = len(messages)
        if log_t.shape != (n,) or (n and not np.issubdtype(log_t.dtype, np.integer)):
            raise ValueError(f'`log_time_ns` must be {n} integers [ns], got shape {log_t.shape}')
        pub_t = log_t if publish_time_ns is None else np.asarray(publish_time_ns)
        if pub_t.shape != (n,) or (n and not np.issubdtype(pub_t.dtype, np.integer)):
            raise ValueError(f'`publish_time_ns` must be {n} integers [ns], got {pub_t.shape}')
        if n and (log_t.min() < 0 or pub_t.min() < 0):
            raise ValueError('`log_time_ns` and `publish_time_ns` must be non-negative [ns]')
        if n == 0:
            return
        rows = messages if isinstance(messages, np.ndarray) else None
        if rows is None:
            sizes = {len(m) for m in messages}
            if len(sizes) == 1:
                rows = np.frombuffer(b''.join(messages), dtype=np.uint8).reshape(n, -1)
        if rows is None or rows.ndim != 2 or rows.dtype != np.uint8:
            if rows is not None:
                raise ValueError(f'`messages` array must be uint8 of shape (n, size), '
                                 f'got {rows.dtype} {rows.shape}')
            for data, t_log, t_pub in zip(messages, log_t.tolist(), pub_t.tolist()):
                self.write(topic, data, t_log, t_pub)
            return
        with self._lock:
            self._check_open()
            cid = self._cid(topic)
            start = 0
            while start < n:
                start = self._append_rows(cid, rows, log_t, pub_t, start)
                self._maybe_flush()

    def write_message(self, topic, msg, log_time_ns, publish_time_ns=None):
        """Serialize a ROS message with rclpy and append it (rclpy is imported only here).

        rclpy leaves its CDR alignment padding uninitialized (it differs between runs); the
        padding is zeroed here, and the result checked by deserializing it, so that equal
        messages give equal bytes. See :meth:`write` for the other parameters.
        """
        self.write(topic, serialize_deterministic(msg), log_time_ns, publish_time_ns)

    def flush(self):
        """Close the open chunk and write it, so that the file on disk holds every message."""
        with self._lock:
            self._check_open()
            self._flush_locked()

    def close(self):
        """Flush, write the rosbag2 metadata record, the summary and the footer; idempotent.

        Raises
        ------
        BagWriteError
            If the final write fails (the file then still holds every flushed chunk).

        """
        with self._lock:
            if self._closed:
                return
            try:
                if self._error is None:
                    self._flush_locked()
                    self._finish()
            finally:
                self._closed = True
                self._stop_thread()
                if self._fd is not None:
                    try:
                        os.close(self._fd)
                    except OSError as err:
                        if self._error is None:
                            self._fail(err)
                    finally:
                        self._fd = None

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()

    def __del__(self):
        try:
            if not self._closed and self._fd is not None:
                self.close()
        except Exception:  # noqa: B902 - never raise from a finalizer
            pass

    # -- internals ----------------------------------------------------------------------------

    @staticmethod
    def _time(name, value):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
                or not 0 <= value <= _U64_MAX:
            raise ValueError(f'`{name}` must be a non-negative int [ns], got {value!r}')
        return int(value)

    def _cid(self, topic):
        try:
            return self._channels[topic]
        except (KeyError, TypeError):
            known = sorted(t[1] for t in self._topics)
            raise ValueError(f'`topic` {topic!r} was not added with add_topic(); '
                             f'known topics: {known}') from None

    def _check_open(self):
        if self._error is not None:
            raise self._error.with_traceback(None)
        if self._closed:
            raise ValueError(f'bag {self.path!r} is closed')

    def _fail(self, err):
        self._error = BagWriteError(err.errno or errno.EIO,
                                    f'cannot write bag: {err.strerror or err}', self.path)
        raise self._error from err

    def _write_at(self, blob, advance):
        view = memoryview(blob)
        offset = self._pos
        try:
            while view:
                written = os.pwrite(self._fd, view, offset)
                if written <= 0:
                    raise OSError(errno.EIO, 'short write')
                view = view[written:]
                offset += written
            if self._fsync:
                os.fsync(self._fd)
        except OSError as err:
            self._fail(err)
        self._pos += advance

    def _reset_chunk(self):
        self._chunk = bytearray()
        self._chunk_messages = 0
        self._chunk_start = None
        self._chunk_end = None
        self._chunk_t0 = None
        self._idx_time = {}
        self._idx_off = {}

    def _account(self, cid, k, t_min, t_max):
        self._counts[cid] += k
        self._message_count += k
        if self._chunk_messages == 0:
            self._chunk_start, self._chunk_end = t_min, t_max
            if self._flush_period_s is not None:
                self._chunk_t0 = time.monotonic()
                if self._thread is None:
                    self._start_thread()
        else:
            self._chunk_start = min(self._chunk_start, t_min)
            self._chunk_end = max(self._chunk_end, t_max)
        self._chunk_messages += k
        if self._start is None:
            self._start, self._end = t_min, t_max
        else:
            self._start = min(self._start, t_min)
            self._end = max(self._end, t_max)

    def _due(self):
        if not self._chunk_messages:
            return False
        if len(self._chunk) >= self._chunk_size:
            return True
        if self._flush_messages is not None and self._chunk_messages >= self._flush_messages:
            return True
        return (self._chunk_t0 is not None
                and time.monotonic() - self._chunk_t0 >= self._flush_period_s)

    def _maybe_flush(self):
        if self._due():
            self._flush_locked()

    def _append_rows(self, cid, rows, log_t, pub_t, start):
        size = rows.shape[1]
        rec_size = MESSAGE_HEADER.size + size
        # As many records as make the chunk reach chunk_size (the record that crosses it
        # included), exactly as a sequence of write() calls would.
        room = -(-(self._chunk_size - len(self._chunk)) // rec_size)
        if self._flush_messages is not None:
            room = min(room, self._flush_messages - self._chunk_messages)
        if room <= 0 and self._chunk_messages:
            self._flush_locked()
            return start
        k = min(max(room, 1), rows.shape[0] - start)
        stop = start + k
        dtype = np.dtype([('op', 'u1'), ('len', '<u8'), ('ch', '<u2'), ('seq', '<u4'),
                          ('log', '<u8'), ('pub', '<u8'), ('data', 'u1', (size,))])
        recs = np.empty(k, dtype=dtype)
        recs['op'] = OP_MESSAGE
        recs['len'] = 22 + size
        recs['ch'] = cid
        seq0 = self._seq[cid]
        recs['seq'] = (seq0 + np.arange(k, dtype=np.uint64)) & 0xFFFFFFFF
        self._seq[cid] = (seq0 + k) & 0xFFFFFFFF
        t_log = log_t[start:stop]
        recs['log'] = t_log
        recs['pub'] = pub_t[start:stop]
        recs['data'] = rows[start:stop]
        base = len(self._chunk)
        self._idx_time.setdefault(cid, []).extend(t_log.tolist())
        self._idx_off.setdefault(cid, []).extend(range(base, base + k * rec_size, rec_size))
        self._chunk += memoryview(recs).cast('B')
        self._account(cid, k, int(t_log.min()), int(t_log.max()))
        return stop

    def _message_indexes(self, chunk_end_offset):
        """Message index records of the open chunk, and their file offsets by channel."""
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

    def _flush_locked(self):
        if self._error is not None:
            raise self._error.with_traceback(None)
        if not self._chunk_messages and not self._pending:
            return
        parts = [bytes(self._pending)]
        if self._chunk_messages:
            data = bytes(self._chunk)
            comp = self._compressor.compress(data) if self._compressor else data
            head = struct.pack('<QQQI', self._chunk_start, self._chunk_end, len(data),
                               zlib.crc32(data)) + _str(self._compression) \
                + struct.pack('<Q', len(comp))
            chunk_offset = self._pos + len(self._pending)
            chunk_len = 9 + len(head) + len(comp)
            idx_parts, idx_offsets, idx_len = self._message_indexes(chunk_offset + chunk_len)
            parts += [struct.pack('<BQ', OP_CHUNK, len(head) + len(comp)), head, comp]
            parts += idx_parts
            offsets_map = b''.join(struct.pack('<HQ', c, o) for c, o in idx_offsets.items())
            self._chunk_indexes.append(record(OP_CHUNK_INDEX, b''.join((
                struct.pack('<QQQQ', self._chunk_start, self._chunk_end, chunk_offset,
                            chunk_len),
                struct.pack('<I', len(offsets_map)), offsets_map,
                struct.pack('<Q', idx_len), _str(self._compression),
                struct.pack('<QQ', len(comp), len(data))))))
        body = b''.join(parts)
        self._write_at(body + _TAIL, len(body))
        self._pending = bytearray()
        self._flushed_count = self._message_count
        self._reset_chunk()

    def _metadata_yaml(self):
        start = self._start if self._start is not None else 0
        duration = (self._end - self._start) if self._start is not None else 0
        base = os.path.basename(self.path)
        topics = [{
            'topic_metadata': {
                'name': name,
                'type': type_name,
                'serialization_format': 'cdr',
                'offered_qos_profiles': profiles,
                'type_description_hash': thash,
            },
            'message_count': self._counts[cid],
        } for cid, name, type_name, profiles, thash, _ in self._topics]
        return qos_mod.yaml_cpp_dump({
            'version': 9,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': self._message_count,
            'topics_with_message_count': topics,
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [base],
            'files': [{'path': base, 'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration},
                       'message_count': self._message_count}],
            'custom_data': self._custom_data,
            'ros_distro': self._ros_distro,
        })

    def _finish(self):
        meta = record(OP_METADATA, _str('rosbag2')
                      + _map((('serialized_metadata', self._metadata_yaml()),)))
        meta_offset = self._pos
        data_end = record(OP_DATA_END, struct.pack('<I', 0))
        summary_start = meta_offset + len(meta) + len(data_end)
        counts = b''.join(struct.pack('<HQ', cid, self._counts[cid]) for cid in self._counts)
        stats = record(OP_STATISTICS, struct.pack(
            '<QHIIIIQQ', self._message_count, len(self._schemas), len(self._topics), 0, 1,
            len(self._chunk_indexes), self._start or 0, self._end or 0)
            + struct.pack('<I', len(counts)) + counts)
        meta_index = record(OP_METADATA_INDEX, struct.pack('<QQ', meta_offset, len(meta))
                            + _str('rosbag2'))
        groups = ((OP_SCHEMA, [rec for _, rec in self._schemas.values()]),
                  (OP_CHANNEL, [t[5] for t in self._topics]),
                  (OP_STATISTICS, [stats]),
                  (OP_CHUNK_INDEX, self._chunk_indexes),
                  (OP_METADATA_INDEX, [meta_index]))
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
        blob = meta + data_end + summary + footer_head + struct.pack('<I', crc) + MAGIC
        self._write_at(blob, len(blob))
        try:
            os.ftruncate(self._fd, self._pos)
        except OSError:
            pass  # not a regular file (e.g. a pipe or /dev/full); nothing stale to cut

    def _start_thread(self):
        self._stop_event = threading.Event()
        interval = min(0.25, self._flush_period_s / 4.0)
        self._thread = threading.Thread(
            target=_flush_loop, args=(weakref.ref(self), self._stop_event, interval),
            name='insalign-bag-flush', daemon=True)
        self._thread.start()

    def _stop_thread(self):
        if self._thread is None:
            return
        self._stop_event.set()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout=1.0)

    def _timer_tick(self):
        with self._lock:
            if self._closed or self._error is not None:
                return
            if self._chunk_t0 is not None and self._due():
                try:
                    self._flush_locked()
                except BagWriteError:
                    pass  # stored in self._error; the next write() raises it


def _flush_loop(writer_ref, stop, interval):
    """Daemon loop: flush the writer's chunk when it gets too old (holds only a weakref)."""
    while not stop.wait(interval):
        writer = writer_ref()
        if writer is None:
            return
        writer._timer_tick()
        del writer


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
    """``rclpy.serialization.serialize_message`` with the alignment padding set to zero.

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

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
Crash-safe, deterministic writer of single-file ROS 2 MCAP bags.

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

This module holds :class:`BagWriter`; the pieces are in :mod:`~insalign_ros.bag.flush_policy`
(when a chunk is written), :mod:`~insalign_ros.bag.message_batch` (stamps, batches as rows),
:mod:`~insalign_ros.bag.records` (record encoding),
:mod:`~insalign_ros.bag.channels` (schemas and channels), :mod:`~insalign_ros.bag.chunk_writer`
(the open chunk, its compression and message index), :mod:`~insalign_ros.bag.crash_safe` (the
valid tail, the flush timer), :mod:`~insalign_ros.bag.rosbag2_metadata`,
:mod:`~insalign_ros.bag.summary_section` and :mod:`~insalign_ros.bag.deterministic_cdr`.
"""

import errno
import os
import threading

import zstandard

from insalign_ros.bag import qos as qos_mod
from insalign_ros.bag import rosbag2_metadata
from insalign_ros.bag import schema as schema_mod
from insalign_ros.bag.channels import Channels, topic_name
from insalign_ros.bag.chunk_writer import OpenChunk
from insalign_ros.bag.crash_safe import FlushTimer, TailFile, UNFINISHED_TAIL
from insalign_ros.bag.deterministic_cdr import serialize_deterministic
from insalign_ros.bag.flush_policy import FlushPolicy
from insalign_ros.bag.message_batch import as_rows, batch_stamps, stamp_ns
from insalign_ros.bag.records import footer, header_record, LIBRARY, MAGIC
from insalign_ros.bag.records import MESSAGE_HEADER, OP_CHANNEL, OP_CHUNK, OP_CHUNK_INDEX
from insalign_ros.bag.records import OP_DATA_END, OP_FOOTER, OP_HEADER, OP_MESSAGE
from insalign_ros.bag.records import OP_MESSAGE_INDEX, OP_METADATA, OP_METADATA_INDEX
from insalign_ros.bag.records import OP_SCHEMA, OP_STATISTICS, OP_SUMMARY_OFFSET, PROFILE
from insalign_ros.bag.records import record
from insalign_ros.bag.summary_section import closing_blob

__all__ = [
    'BagWriteError', 'BagWriter', 'DEFAULT_CHUNK_SIZE', 'LIBRARY', 'MAGIC', 'MESSAGE_HEADER',
    'OP_CHANNEL', 'OP_CHUNK', 'OP_CHUNK_INDEX', 'OP_DATA_END', 'OP_FOOTER', 'OP_HEADER',
    'OP_MESSAGE', 'OP_MESSAGE_INDEX', 'OP_METADATA', 'OP_METADATA_INDEX', 'OP_SCHEMA',
    'OP_STATISTICS', 'OP_SUMMARY_OFFSET', 'PROFILE', 'footer', 'record',
    'serialize_deterministic',
]

DEFAULT_CHUNK_SIZE = 768 * 1024  # bytes of uncompressed records, as mcap-cpp / rosbag2


class BagWriteError(OSError):
    """Writing the bag failed (unwritable path, disk full...); ``filename`` is the bag path."""


class BagWriter:
    """
    Write ROS 2 messages into one ``.mcap`` file.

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
        self._policy = FlushPolicy(chunk_size, flush_period_s, flush_messages)
        self.path = os.fspath(path)
        self._compression = compression or ''
        self._compressor = (zstandard.ZstdCompressor(level=compression_level)
                            if self._compression else None)
        self._ros_distro = ros_distro
        self._custom_data = dict(custom_data) if custom_data else None
        self._lock = threading.RLock()
        self._error = None
        self._closed = False
        self._file = None
        self._channels = Channels()
        self._pending = bytearray()  # top-level records not yet on disk
        self._chunk_indexes = []
        self._message_count = 0
        self._flushed_count = 0
        self._start = None
        self._end = None
        self._reset_chunk()
        self._timer = None
        try:
            self._file = TailFile(self.path, overwrite, fsync)
        except OSError as err:
            self._fail(err)
        start = MAGIC + header_record(PROFILE, LIBRARY)
        self._write_at(start + UNFINISHED_TAIL, len(start))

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
        """Whether :meth:`close` has run."""
        return self._closed

    def add_topic(self, topic, type_name, qos='reliable', *, definition=None, type_hash=None):
        """
        Register a topic; returns its MCAP channel id (the same id for a repeated call).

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
        name = topic_name(topic)
        type_name = schema_mod.normalize_type_name(type_name)
        qos_yaml, profiles = qos_mod.resolve_qos(qos)
        with self._lock:
            self._check_open()
            return self._channels.add(name, type_name, qos_yaml, profiles, definition,
                                      type_hash, self._pending)

    def write(self, topic, cdr_bytes, log_time_ns, publish_time_ns=None):
        """
        Append one serialized message.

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
        log_time_ns = stamp_ns('log_time_ns', log_time_ns)
        publish_time_ns = (log_time_ns if publish_time_ns is None
                           else stamp_ns('publish_time_ns', publish_time_ns))
        with self._lock:
            self._check_open()
            cid = self._channels.id_of(topic)
            seq = self._channels.take_seq(cid)
            self._chunk.append(cid, seq, log_time_ns, publish_time_ns, cdr_bytes)
            self._account(cid, 1, log_time_ns, log_time_ns)
            self._maybe_flush()

    def write_many(self, topic, messages, log_time_ns, publish_time_ns=None):
        """
        Append many messages of one topic at once (vectorized when they have equal sizes).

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
        n = len(messages)
        log_t, pub_t = batch_stamps(n, log_time_ns, publish_time_ns)
        if n == 0:
            return
        rows = as_rows(messages)
        if rows is None:
            for data, t_log, t_pub in zip(messages, log_t.tolist(), pub_t.tolist()):
                self.write(topic, data, t_log, t_pub)
            return
        with self._lock:
            self._check_open()
            cid = self._channels.id_of(topic)
            start = 0
            while start < n:
                start = self._append_rows(cid, rows, log_t, pub_t, start)
                self._maybe_flush()

    def write_message(self, topic, msg, log_time_ns, publish_time_ns=None):
        """
        Serialize a ROS message with rclpy and append it (rclpy is imported only here).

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
        """
        Flush, write the rosbag2 metadata record, the summary and the footer; idempotent.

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
                if self._timer is not None:
                    self._timer.stop()
                if self._file is not None:
                    try:
                        self._file.close()
                    except OSError as err:
                        if self._error is None:
                            self._fail(err)
                    finally:
                        self._file = None

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()

    def __del__(self):
        try:
            if not self._closed and self._file is not None:
                self.close()
        except Exception:  # noqa: B902 - never raise from a finalizer
            pass

    # -- internals ----------------------------------------------------------------------------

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
        try:
            self._file.write(blob, advance)
        except OSError as err:
            self._fail(err)

    def _reset_chunk(self):
        self._chunk = OpenChunk()
        self._policy.new_chunk()

    def _account(self, cid, k, t_min, t_max):
        """Count `k` messages just added to the open chunk, with log times in [t_min, t_max]."""
        self._channels.counts[cid] += k
        self._message_count += k
        if self._policy.start_clock() and self._timer is None:
            self._timer = FlushTimer(self._timer_tick, self._policy.timer_period_s)
        if self._start is None:
            self._start, self._end = t_min, t_max
        else:
            self._start = min(self._start, t_min)
            self._end = max(self._end, t_max)

    def _maybe_flush(self):
        if self._policy.due(self._chunk):
            self._flush_locked()

    def _append_rows(self, cid, rows, log_t, pub_t, start):
        room = self._policy.room(self._chunk, MESSAGE_HEADER.size + rows.shape[1])
        if room <= 0 and self._chunk.message_count:
            self._flush_locked()
            return start
        k = min(max(room, 1), rows.shape[0] - start)
        stop = start + k
        seq0 = self._channels.take_seq(cid, k)
        t_log = log_t[start:stop]
        self._chunk.append_rows(cid, seq0, rows[start:stop], t_log, pub_t[start:stop])
        self._account(cid, k, int(t_log.min()), int(t_log.max()))
        return stop

    def _flush_locked(self):
        if self._error is not None:
            raise self._error.with_traceback(None)
        if not self._chunk.message_count and not self._pending:
            return
        parts = [bytes(self._pending)]
        if self._chunk.message_count:
            chunk_parts, chunk_index = self._chunk.encode(
                self._file.pos + len(self._pending), self._compression, self._compressor)
            parts += chunk_parts
            self._chunk_indexes.append(chunk_index)
        body = b''.join(parts)
        self._write_at(body + UNFINISHED_TAIL, len(body))
        self._pending = bytearray()
        self._flushed_count = self._message_count
        self._reset_chunk()

    def _finish(self):
        channels = self._channels
        meta = rosbag2_metadata.metadata_record(
            os.path.basename(self.path), channels.metadata_topics(), self._message_count,
            self._start, self._end, self._custom_data, self._ros_distro)
        blob = closing_blob(self._file.pos, (rosbag2_metadata.RECORD_NAME, meta),
                            channels.schema_records(), channels.channel_records(),
                            channels.counts, self._chunk_indexes, self._start, self._end)
        self._write_at(blob, len(blob))
        self._file.cut()

    def _timer_tick(self):
        with self._lock:
            if self._closed or self._error is not None:
                return
            if self._policy.clock_running and self._policy.due(self._chunk):
                try:
                    self._flush_locked()
                except BagWriteError:
                    pass  # stored in self._error; the next write() raises it

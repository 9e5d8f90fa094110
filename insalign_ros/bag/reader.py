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
Fast, truncation-tolerant reader of ROS 2 MCAP bags.

The file is read into memory and its records are walked directly (``struct.unpack_from``,
zstd/lz4 chunk decompression); message indexes, when present, locate the messages of a channel
without a Python loop, so :func:`read_imu` decodes 60 000 Imu messages in tens of milliseconds.

A file that is cut short (a killed recorder, a partial copy) is read as far as its records are
complete, including the complete messages of a partially written chunk; the returned
:class:`ReadReport` then has ``truncated=True`` and a warning. A file that is empty or not an
MCAP file at all raises :class:`BagReadError`.

This module holds the public functions and their result types; the file structure and its
recovery are in :mod:`~insalign_ros.bag.mcap_file`, the chunks in
:mod:`~insalign_ros.bag.chunk_reader`.
"""

import dataclasses
import heapq
import struct

import numpy as np

from insalign_ros.bag import imu_cdr
from insalign_ros.bag import rosbag2_metadata
from insalign_ros.bag.mcap_file import BagFile as _Bag, BagReadError
# OP_METADATA, and the record constants this module imported from writer.py before the split:
from insalign_ros.bag.records import MAGIC, OP_CHANNEL, OP_CHUNK, OP_CHUNK_INDEX  # noqa: F401
from insalign_ros.bag.records import OP_DATA_END, OP_FOOTER, OP_HEADER  # noqa: F401
from insalign_ros.bag.records import OP_MESSAGE, OP_MESSAGE_INDEX, OP_METADATA  # noqa: F401
from insalign_ros.bag.records import OP_METADATA_INDEX, OP_SCHEMA, OP_STATISTICS  # noqa: F401

IMU_TYPE = 'sensor_msgs/msg/Imu'
DEFAULT_IMU_TOPIC = '/imu/data_raw'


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
    """
    Iterate over the messages of an MCAP bag in log-time order.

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


def decode_in_log_order(path, parts, fields=None) -> dict:
    """
    Decode Imu message segments and order them by log time (``log_time_ns`` added).

    ``parts`` is ``[(chunk data, (.., log times, offsets, sizes)), ...]`` as the chunk reader
    gives them; ``fields`` as :func:`~insalign_ros.bag.imu_cdr.decode_imu_segments`'s; a
    decoding failure is a ``BagReadError`` naming ``path``.
    """
    try:
        arrays = imu_cdr.decode_imu_segments(
            [(data, off, n) for data, (_, _, off, n) in parts], fields)
    except imu_cdr.CdrDecodeError as err:
        raise BagReadError(f'{path!r}: {err}') from None
    log_time = (np.concatenate([index[1] for _, index in parts]) if parts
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
    return arrays


def read_imu(path, topic=None):
    """
    Read and decode every ``sensor_msgs/msg/Imu`` message of one topic in bulk.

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
    arrays = decode_in_log_order(bag.path, _ordered(bag, cids))
    name = table[next(iter(cids))][0] if cids else ''
    report = ReadReport(path=bag.path, topic=name, type_name=IMU_TYPE,
                        message_count=int(arrays['log_time_ns'].size), truncated=bag.truncated,
                        finalized=bag.summary is not None, warnings=list(bag.warnings))
    return arrays, report


def bag_summary(path):
    """
    Summarize a bag like ``ros2 bag info``: topics, types, counts, time range, compression.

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
        offset = summary['metadata_index'].get(rosbag2_metadata.RECORD_NAME)
        if offset is not None and rosbag2_metadata.RECORD_NAME not in bag.metadata:
            try:
                bag.register(bag.buf, OP_METADATA, offset + 9)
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
        library=bag.library, ros_distro=rosbag2_metadata.ros_distro(
            bag.metadata.get(rosbag2_metadata.RECORD_NAME, {})),
        compression=', '.join(sorted(c or 'none' for c in compressions)),
        message_count=int(count), start_ns=int(start), end_ns=int(end), topics=topics,
        chunk_count=chunk_count, finalized=summary is not None, truncated=bag.truncated,
        warnings=list(bag.warnings))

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
The Imu messages of a bag, decoded batch by batch in log-time order (``insalign align``).

:func:`read_imu` holds the whole file and every decoded field at once (about 300 bytes per
message besides the file); :class:`ImuStream` maps the file, decodes its chunks in order and
gives their pages back as it goes, and keeps only the fields asked for, so its memory is one
batch, whatever the bag's length. It yields what :func:`read_imu` returns, cut into batches
of at least ``batch`` messages (the last may be shorter): the same messages in the same order.

Order: chunks are read in file order, in groups that the time ranges of their Chunk records
(the actual times for a salvaged chunk and loose messages) show to follow one another; a group
is sorted by log time (stable, as :func:`read_imu` sorts the whole bag), so chunks that
overlap in time are merged as there.
"""

import numpy as np

from insalign_ros.bag import imu_cdr
from insalign_ros.bag.mcap_file import BagFile
from insalign_ros.bag.reader import _imu_channels, decode_in_log_order, IMU_TYPE, ReadReport

STREAM_MESSAGES = 1 << 17
"""Messages per batch by default (131 072: 22 min at 100 Hz, 37 MB with every field)."""
FAULT_AROUND = 1 << 20
"""Bytes before a group that reading it may have mapped again (Linux maps 64 kB; margin)."""
IMU_FIELDS = tuple(name for name, _, _ in imu_cdr._FIELDS)
"""The array fields of a decoded Imu (besides ``stamp_ns``, ``frame_id``, ``log_time_ns``)."""


class ImuStream:
    """
    Iterate over the Imu messages of one topic in batches; see the module docstring.

    Parameters
    ----------
    path : str or os.PathLike
        ``.mcap`` file.
    topic : str or None
        As for :func:`~insalign_ros.bag.reader.read_imu`.
    fields : iterable of str or None
        The fields of :data:`IMU_FIELDS` to keep (None: all); ``stamp_ns``, ``frame_id``
        and ``log_time_ns`` always come.
    batch : int or None
        Fewest messages per batch (but the last); None: :data:`STREAM_MESSAGES`.

    Attributes
    ----------
    report : ReadReport
        Topic and type from the start; count, ``truncated`` and warnings grow as the chunks
        are read (final once the iteration ended).

    Raises
    ------
    BagReadError
        As :func:`~insalign_ros.bag.reader.read_imu`; a malformed message raises it during
        the iteration.

    """

    def __init__(self, path, topic=None, fields=None, batch=None):
        self._bag = bag = BagFile(path, mapped=True)
        table = bag.topic_table()
        for chunk in bag.chunks:  # topic_table may have walked chunks for their channels
            bag.forget(chunk)
        bag.unmap(0, len(bag.buf))
        self._cids = _imu_channels(table, topic)
        self._fields = IMU_FIELDS if fields is None else tuple(fields)
        unknown = set(self._fields) - set(IMU_FIELDS)
        if unknown:
            raise ValueError(f'unknown Imu fields {sorted(unknown)}')
        self._batch = max(1, int(STREAM_MESSAGES if batch is None else batch))
        self._overlap = False
        self._groups = _groups(bag, self._cids)
        name = table[next(iter(self._cids))][0] if self._cids else ''
        self.report = ReadReport(path=bag.path, topic=name, type_name=IMU_TYPE,
                                 truncated=bag.truncated, finalized=bag.summary is not None,
                                 warnings=list(bag.warnings))

    def __iter__(self):
        """Yield dicts of arrays like :func:`read_imu`'s, of at least ``batch`` messages."""
        pending, count, latest = [], 0, None
        bag, cursor = self._bag, 0
        for k, group in enumerate(self._groups):
            decoded = self._decode(group)
            upto = self._groups[k + 1][0].lo if k + 1 < len(self._groups) else len(bag.buf)
            for chunk in group:
                bag.forget(chunk)
            # From before `cursor`: the kernel maps the pages around a faulting one (fault-around,
            # 64 kB), so reading this group mapped the end of the previous one again.
            bag.unmap(cursor - FAULT_AROUND, upto)
            cursor = upto
            n = decoded['log_time_ns'].size
            self._update_report(n and latest is not None and decoded['log_time_ns'][0] < latest)
            if not n:
                continue
            latest = int(decoded['log_time_ns'][-1])
            self.report.message_count += n
            pending.append(decoded)
            count += n
            if count >= self._batch:
                yield join_batches(pending)
                pending, count = [], 0
        if pending:
            yield join_batches(pending)

    def last_frame_id(self) -> str:
        """Return the ``frame_id`` of the bag's last message in log-time order ('' if none)."""
        for group in reversed(self._groups):
            decoded = self._decode(group)
            for chunk in group:
                self._bag.forget(chunk)
            if decoded['log_time_ns'].size:
                frame_id = decoded['frame_id']
                return frame_id if isinstance(frame_id, str) else frame_id[-1]
        return ''

    def _decode(self, group):
        bag = self._bag
        parts = []
        for chunk in group:
            arrays = bag.messages(chunk, self._cids)
            if arrays is not None and arrays[1].size:
                parts.append((bag.data(chunk), arrays))
        arrays = decode_in_log_order(bag.path, parts, self._fields)
        out = {'stamp_ns': arrays['stamp_ns'], 'frame_id': arrays['frame_id'],
               'log_time_ns': arrays['log_time_ns']}
        out.update((name, arrays[name]) for name in self._fields)
        return out

    def _update_report(self, overlap=False):
        self._overlap = self._overlap or overlap
        self.report.truncated = self._bag.truncated
        self.report.warnings[:] = self._bag.warnings + ([_OVERLAP] if self._overlap else [])


_OVERLAP = ('chunks hold messages outside the time ranges they declare: read in file order '
            'where they overlap')


def _groups(bag, cids):
    """Chunks (file order) holding `cids`, in groups whose log times follow one another."""
    parts = []
    for chunk in bag.chunks:
        if chunk.lo == 0 or chunk.partial:  # loose messages, salvaged: their own times
            arrays = bag.messages(chunk, cids)
            if arrays is None or not arrays[1].size:
                continue
            parts.append((chunk, int(arrays[1].min()), int(arrays[1].max())))
        elif chunk.walked is None and chunk.index and not cids & chunk.index.keys():
            continue  # its message indexes show that it holds none of `cids`
        else:
            parts.append((chunk, int(chunk.start), int(chunk.end)))
    # A group ends where every later chunk starts at or after every earlier one has ended.
    later_start = np.minimum.accumulate([start for _, start, _ in parts][::-1])[::-1]
    groups, ended = [], None
    for (chunk, start, end), later in zip(parts, later_start):
        if ended is None or later >= ended:
            groups.append([chunk])
        else:
            groups[-1].append(chunk)
        ended = end if ended is None else max(ended, end)
    return groups


def join_batches(decoded):
    """One dict from the dicts of consecutive groups (frame_id: one str while they agree)."""
    if len(decoded) == 1:
        return decoded[0]
    out = {key: np.concatenate([d[key] for d in decoded])
           for key, value in decoded[0].items() if isinstance(value, np.ndarray)}
    frames = [d['frame_id'] for d in decoded]
    if all(isinstance(f, str) for f in frames) and len(set(frames)) == 1:
        out['frame_id'] = frames[0]
    else:
        out['frame_id'] = [name for f, d in zip(frames, decoded)
                           for name in ([f] * d['stamp_ns'].size if isinstance(f, str) else f)]
    return out

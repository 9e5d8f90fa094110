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
Checks of a bag's Imu messages before alignment: formats, sensors, stamps, each named.

- **Message-compressed MCAP** (rosbag2 ``--compression-mode message``: every message a zstd
  frame): read, each message decompressed (:func:`read_imu_checked`).
- **Interleaved sensors**: a ``frame_id`` that takes several values on one topic is two IMUs
  on one topic: refused with the ids found, or one is kept (``frame_id``).
- **Stamps**: all zero, or whole seconds only: the bag's log time is used, with a warning;
  stamps implying more than :data:`MAX_RATE_HZ` (microseconds written as nanoseconds?) are
  refused by name.
"""

import collections
import dataclasses

import numpy as np

from insalign_ros.bag import imu_cdr
from insalign_ros.bag.reader import BagReadError, IMU_TYPE, iter_bag, ReadReport

MAX_RATE_HZ = 10_000.0
"""Stamps closer than this rate implies are not an IMU's (a unit mistake)."""
_ZSTD_MAGIC = b'\x28\xb5\x2f\xfd'
_MESSAGE_COMPRESSED = ('the bag is message-compressed (rosbag2 --compression-mode message): '
                       'every message was zstd-decompressed')


def read_imu_checked(path, topic=None, frame_id=None):
    """
    Read and check an Imu topic whole: :class:`CheckedImuStream`'s batches joined.

    Returns ``(arrays, report)`` like :func:`read_imu`; ``report.warnings`` gains the warnings
    of the checks and ``report.message_count`` counts the messages kept. A refusal is a
    ``BagReadError`` whose text names the cause.
    """
    from insalign_ros.bag.imu_stream import join_batches
    stream = CheckedImuStream(path, topic, None, frame_id)
    batches = list(stream)
    report = stream.report
    if not batches:
        raise BagReadError(f'{path!r}: no Imu message on {report.topic or "the topic"}')
    arrays = join_batches(batches)
    report.message_count = int(arrays['stamp_ns'].size)
    return arrays, report


def _interleaved(ids: collections.Counter) -> BagReadError:
    """Return the refusal of a topic whose ``frame_id`` takes several values (ids named)."""
    found = ', '.join(f'{k!r} ({v} messages)' for k, v in ids.most_common())
    return BagReadError(f'{len(ids)} sensors interleaved on one topic: frame_id takes the '
                        f'values {found}; they are not one IMU. Choose one with --frame-id')


def select_frame(arrays: dict, frame_id=None) -> dict:
    """Refuse interleaved ``frame_id`` values (the ids named), or keep ``frame_id``'s messages."""
    ids = arrays['frame_id']
    if isinstance(ids, str):
        if frame_id is not None and ids != frame_id:
            raise BagReadError(f'no message has frame_id {frame_id!r}; the topic has {ids!r}')
        return arrays
    counts = collections.Counter(ids)
    if frame_id is None:
        raise _interleaved(counts)
    found = ', '.join(f'{k!r} ({v} messages)' for k, v in counts.most_common())
    keep = np.array([i == frame_id for i in ids])
    if not keep.any():
        raise BagReadError(f'no message has frame_id {frame_id!r}; the topic has {found}')
    out = {}
    for key, value in arrays.items():
        if isinstance(value, np.ndarray) and value.shape[:1] == keep.shape:
            out[key] = value[keep]
        elif isinstance(value, list):
            out[key] = [v for v, k in zip(value, keep.tolist()) if k]
        else:
            out[key] = value
    out['frame_id'] = frame_id
    return out


def check_stamps(arrays: dict) -> tuple:
    """Return ``(arrays, warnings)``: stamps replaced by the log time where they carry none."""
    t = np.asarray(arrays['stamp_ns'], dtype=np.int64)
    log = np.asarray(arrays.get('log_time_ns', np.zeros(0)), dtype=np.int64)
    if t.size < 2:
        return arrays, []
    problem = ''
    if not np.any(t):
        problem = 'every header.stamp is zero (the driver does not stamp its messages)'
    elif np.all(t % 1_000_000_000 == 0):
        problem = ('every header.stamp is a whole second (nanosec always 0: the driver drops '
                   'the fraction)')
    if problem:
        if log.size != t.size or not np.all(np.diff(log) > 0):
            raise BagReadError(f"{problem}, and the bag's log times are not increasing either: "
                               'no time base to align on')
        arrays = dict(arrays, stamp_ns=log)
        return arrays, [f"{problem}: aligning on the bag's log time (receive time: its jitter "
                        'is in the integration)']
    dt = np.diff(t)
    positive = dt[dt > 0]
    if positive.size and np.median(positive) < 1e9 / MAX_RATE_HZ:
        rate = 1e9 / float(np.median(positive))
        hint = ''
        if log.size == t.size and log[-1] > log[0]:
            ratio = float(log[-1] - log[0]) / max(float(t[-1] - t[0]), 1.0)
            hint = f' The log time runs {ratio:.4g} times as fast.'
        raise BagReadError(f'the stamps imply {rate:.4g} Hz, above any IMU ({MAX_RATE_HZ:g} Hz): '
                           f'are they microseconds written as nanoseconds?{hint}')
    return arrays, []


def _read_message_compressed(path, topic):
    """Return the Imu arrays of a message-compressed bag, or None if it is not one."""
    try:
        messages = [(t, data) for name, type_name, t, data in iter_bag(path, topic)
                    if type_name == IMU_TYPE]
    except BagReadError:
        return None
    if not messages or not all(data[:4] == _ZSTD_MAGIC for _, data in messages[:10]):
        return None
    import zstandard
    decompressor = zstandard.ZstdDecompressor()
    try:
        raw = [decompressor.decompress(data, max_output_size=1 << 20) for _, data in messages]
        arrays = imu_cdr.decode_imu(raw)
    except (zstandard.ZstdError, imu_cdr.CdrDecodeError) as err:
        raise BagReadError(f'the bag is message-compressed (zstd per message), but a message '
                           f'does not decompress to an Imu: {err}') from None
    arrays['log_time_ns'] = np.array([t for t, _ in messages], dtype=np.int64)
    return arrays


class CheckedImuStream:
    """
    The batches of an :class:`~insalign_ros.bag.imu_stream.ImuStream`, each checked as above.

    A message-compressed bag cannot be streamed by chunk: it is read whole (rare, and
    written by rosbag2 only on request). A ``frame_id`` first seen in a later batch counts as
    interleaved too. ``report`` carries the stream's warnings and those of the checks.
    """

    def __init__(self, path, topic=None, fields=None, frame_id=None):
        """Open the bag (``BagReadError`` names what is wrong); ``fields`` as ImuStream's."""
        from insalign_ros.bag.imu_stream import ImuStream
        self._path, self._topic, self._frame_id = path, topic, frame_id
        self._whole = None
        self._checks = []
        self._ids = collections.Counter()
        try:
            self._stream = ImuStream(path, topic, fields)
        except BagReadError:
            if not self._read_whole():
                raise

    def _read_whole(self) -> bool:
        """Read a message-compressed bag whole; False if it is not one."""
        self._whole = _read_message_compressed(self._path, self._topic)
        if self._whole is None:
            return False
        self._stream = None
        self._report = ReadReport(path=str(self._path), topic=self._topic or '',
                                  type_name=IMU_TYPE,
                                  message_count=int(self._whole['stamp_ns'].size),
                                  finalized=True)
        self._checks.append(_MESSAGE_COMPRESSED)
        return True

    def _batches(self):
        """Yield the stream's batches; a bag whose messages are zstd frames is read whole."""
        if self._stream is None:
            yield self._whole
            return
        batches = iter(self._stream)
        try:
            first = next(batches)
        except StopIteration:
            return
        except BagReadError:
            if not self._read_whole():
                raise
            yield self._whole
            return
        yield first
        yield from batches

    @property
    def report(self) -> ReadReport:
        """Return the read report with the checks' warnings (each once)."""
        base = self._report if self._stream is None else self._stream.report
        return dataclasses.replace(base, warnings=list(base.warnings) + self._checks)

    def last_frame_id(self) -> str:
        """Return the ``frame_id`` the output carries (the selected one, else the last)."""
        if self._frame_id is not None:
            return self._frame_id
        if self._stream is not None:
            return self._stream.last_frame_id()
        ids = self._whole['frame_id']
        return ids if isinstance(ids, str) else ids[-1]

    def __iter__(self):
        """Yield the checked batches in log-time order."""
        for arrays in self._batches():
            ids = arrays['frame_id']
            self._ids.update([ids] if isinstance(ids, str) else ids)
            if self._frame_id is None and len(self._ids) > 1:
                raise _interleaved(self._ids)
            if (self._frame_id is not None and isinstance(ids, str)
                    and ids != self._frame_id):
                continue  # a batch of another sensor only
            arrays = select_frame(arrays, self._frame_id)
            arrays, warnings = check_stamps(arrays)
            self._checks.extend(w for w in warnings if w not in self._checks)
            yield arrays
        if self._frame_id is not None and self._frame_id not in self._ids:
            found = ', '.join(f'{k!r}' for k, _ in self._ids.most_common())
            raise BagReadError(f'no message has frame_id {self._frame_id!r}; the topic has '
                               f'{found or "no messages"}')

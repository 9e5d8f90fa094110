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
The node's MCAP recorder, never fatal: the project's crash-safe BagWriter.

A failure (unwritable path, existing file, disk full) is reported once through ``on_error``,
kept in :attr:`Recorder.error` for the diagnostics, and ends the recording; every later write is
a no-op, so the filter keeps running. Chunks are flushed every :data:`FLUSH_PERIOD_S` of wall
time by the writer's own thread: a killed node loses at most that much.
"""

import datetime
import os

from insalign_ros.bag import BagWriteError, BagWriter

FLUSH_PERIOD_S = 1.0
"""Longest time a recorded message stays in memory [s of wall time]."""


def bag_path(record_path: str, node_name: str) -> str:
    """
    Return the file to write: ``record_path``, or a new time-named file in that directory.

    A directory is an existing one or a path ending with a separator.
    """
    if record_path.endswith(os.sep) or os.path.isdir(record_path):
        stamp = datetime.datetime.now().strftime('%Y%m%d_%H%M%S')
        return os.path.join(record_path, f'{node_name}_{stamp}.mcap')
    return record_path


class Recorder:
    """Record serialized messages of a few topics into one ``.mcap`` file."""

    def __init__(self, path: str, topics, on_error):
        """``topics``: (topic, type name, qos) tuples; ``on_error(text)`` is called once."""
        self.path = path
        self.error = ''
        self._on_error = on_error
        self._writer = None
        self._count = self._flushed = 0
        try:
            self._writer = BagWriter(path, flush_period_s=FLUSH_PERIOD_S)
            for topic, type_name, qos in topics:
                self._writer.add_topic(topic, type_name, qos)
        except (OSError, ValueError) as err:
            self._fail(err)

    @property
    def state(self) -> str:
        """Return the state: 'recording', 'failed' or 'closed'."""
        if self.error:
            return 'failed'
        return 'recording' if self._writer is not None else 'closed'

    @property
    def message_count(self) -> int:
        """Messages handed to the writer."""
        return self._writer.message_count if self._writer is not None else self._count

    @property
    def flushed_count(self) -> int:
        """Messages on disk in a readable file."""
        return (self._writer.flushed_message_count if self._writer is not None
                else self._flushed)

    def write(self, topic: str, cdr: bytes, t_ns: int) -> None:
        """Append one CDR message with log time ``t_ns`` [ns] (clamped to >= 0)."""
        if self._writer is not None:
            try:
                self._writer.write(topic, cdr, max(int(t_ns), 0))
            except (OSError, ValueError) as err:
                self._fail(err)

    def write_message(self, topic: str, msg, t_ns: int) -> None:
        """Serialize a ROS message and append it."""
        if self._writer is not None:
            try:
                self._writer.write_message(topic, msg, max(int(t_ns), 0))
            except (OSError, ValueError) as err:
                self._fail(err)

    def close(self) -> None:
        """Write the summary and close the file (idempotent)."""
        if self._writer is not None:
            writer = self._writer
            try:
                writer.close()
            except (OSError, ValueError) as err:
                self._fail(err)
            finally:
                self._count, self._flushed = writer.message_count, writer.flushed_message_count
                self._writer = None

    def _fail(self, err) -> None:
        writer, self._writer = self._writer, None
        self._count = writer.message_count if writer is not None else 0
        self._flushed = writer.flushed_message_count if writer is not None else 0
        if writer is not None:
            try:
                writer.close()  # keeps every chunk flushed so far readable
            except (OSError, ValueError):
                pass
        text = str(err) if isinstance(err, BagWriteError) else f'cannot record: {err}'
        self.error = f'{text} ({self.path})' if self.path not in text else text
        self._on_error(self.error)

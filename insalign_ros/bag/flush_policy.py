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
When the open chunk of a bag is closed and written: its size, its message count, its age.

A chunk is due once its uncompressed records reach ``chunk_size`` bytes, once it holds
``flush_messages`` messages, or once it is ``flush_period_s`` of wall time old (the age is
measured from its first message with ``time.monotonic``; None turns it off, which makes chunk
boundaries, and so the bytes, independent of wall time).
"""

import time


class FlushPolicy:
    """The three limits of an open chunk, and the wall-time clock of the current one."""

    def __init__(self, chunk_size, flush_period_s, flush_messages):
        if not isinstance(chunk_size, int) or chunk_size <= 0:
            raise ValueError(f'`chunk_size` must be a positive int [bytes], got {chunk_size!r}')
        if flush_period_s is not None and not flush_period_s > 0:
            raise ValueError(
                f'`flush_period_s` must be positive seconds or None, got {flush_period_s!r}')
        if flush_messages is not None and (not isinstance(flush_messages, int)
                                           or flush_messages <= 0):
            raise ValueError(f'`flush_messages` must be a positive int or None, '
                             f'got {flush_messages!r}')
        self.chunk_size = chunk_size
        self.flush_period_s = flush_period_s
        self.flush_messages = flush_messages
        self._t0 = None  # monotonic time of the chunk's first message, if timed

    @property
    def timer_period_s(self) -> float:
        """Period of the thread that checks the age of the chunk [s]."""
        return min(0.25, self.flush_period_s / 4.0)

    @property
    def clock_running(self) -> bool:
        """Return whether the age of the current chunk is being measured."""
        return self._t0 is not None

    def start_clock(self) -> bool:
        """Start timing the chunk at its first message; True if it started now."""
        if self._t0 is not None or self.flush_period_s is None:
            return False
        self._t0 = time.monotonic()
        return True

    def new_chunk(self) -> None:
        """Forget the clock of the chunk just written."""
        self._t0 = None

    def due(self, chunk) -> bool:
        """Return whether the open chunk (an :class:`~.chunk_writer.OpenChunk`) must be written."""
        if not chunk.message_count:
            return False
        if len(chunk.data) >= self.chunk_size:
            return True
        if self.flush_messages is not None and chunk.message_count >= self.flush_messages:
            return True
        return self._t0 is not None and time.monotonic() - self._t0 >= self.flush_period_s

    def room(self, chunk, record_size) -> int:
        """
        Return how many records of ``record_size`` bytes the open chunk takes before it is due.

        The record that crosses ``chunk_size`` included, exactly as one write at a time.
        """
        room = -(-(self.chunk_size - len(chunk.data)) // record_size)
        if self.flush_messages is not None:
            room = min(room, self.flush_messages - chunk.message_count)
        return room

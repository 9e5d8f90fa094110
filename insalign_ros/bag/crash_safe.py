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
Crash safety of an unfinished bag: a file that always ends in a valid tail, and a flush timer.

:class:`TailFile` writes by position. Each flush writes the new data followed by
:data:`UNFINISHED_TAIL` (``DataEnd``, an empty ``Footer`` and the closing magic) in one
``pwrite`` at the end of the data written so far, and advances only past the data, so the next
flush overwrites that tail: at every moment the file on disk is a complete MCAP file. The
:class:`FlushTimer` daemon thread bounds how old the unflushed data may get, so a SIGKILLed
recorder loses at most its flush period.
"""

import errno
import os
import threading
import weakref

from insalign_ros.bag.records import DATA_END, footer

UNFINISHED_TAIL = DATA_END + footer()


class TailFile:
    """
    A new bag file written by offset; `pos` is the end of the data written so far [bytes].

    Parameters
    ----------
    path : str
        File to create.
    overwrite : bool
        Truncate an existing file; otherwise an existing `path` raises FileExistsError.
    fsync : bool
        ``os.fsync`` after every write.

    Raises
    ------
    OSError
        If the file cannot be created (also from :meth:`write` if it cannot be written).

    """

    def __init__(self, path, overwrite, fsync):
        flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL)
        self._fd = os.open(path, flags | getattr(os, 'O_CLOEXEC', 0), 0o644)
        self._fsync = fsync
        self.pos = 0

    def write(self, blob, advance):
        """Write `blob` at `pos`, then move `pos` on by `advance` bytes (the rest is the tail)."""
        view = memoryview(blob)
        offset = self.pos
        while view:
            written = os.pwrite(self._fd, view, offset)
            if written <= 0:
                raise OSError(errno.EIO, 'short write')
            view = view[written:]
            offset += written
        if self._fsync:
            os.fsync(self._fd)
        self.pos += advance

    def cut(self):
        """Cut the file at `pos` (drops a stale longer tail); a no-op for non-regular files."""
        try:
            os.ftruncate(self._fd, self.pos)
        except OSError:
            pass  # not a regular file (e.g. a pipe or /dev/full); nothing stale to cut

    def close(self):
        """Close the file descriptor (OSError if the close reports a write error)."""
        os.close(self._fd)


class FlushTimer:
    """
    Daemon thread that calls `tick` every `interval` seconds until stopped.

    It holds `tick` (a bound method) only through a weak reference, so an abandoned writer is
    still freed, and its finalizer still closes the file; the thread then ends by itself.
    """

    def __init__(self, tick, interval):
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=_loop, args=(weakref.WeakMethod(tick), self._stop, interval),
            name='insalign-bag-flush', daemon=True)
        self._thread.start()

    def stop(self):
        """Stop the thread; wait for it (up to 1 s) unless called from the thread itself."""
        self._stop.set()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout=1.0)


def _loop(tick_ref, stop, interval):
    while not stop.wait(interval):
        tick = tick_ref()
        if tick is None:
            return
        tick()
        del tick

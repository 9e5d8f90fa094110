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
What the writer is given: stamps [ns] checked one by one, and a batch of messages as rows.

A batch of n messages of equal size becomes one uint8 array of shape (n, size), which the open
chunk appends vectorized; messages of different sizes are written one at a time.
"""

import numpy as np

_U64_MAX = 2**64 - 1


def stamp_ns(name, value) -> int:
    """Return ``value`` as an int [ns]; ValueError naming ``name`` unless it fits a uint64."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
            or not 0 <= value <= _U64_MAX:
        raise ValueError(f'`{name}` must be a non-negative int [ns], got {value!r}')
    return int(value)


def batch_stamps(n, log_time_ns, publish_time_ns=None):
    """
    Return the (log, publish) stamps of n messages as arrays, shape (n,) [ns].

    ``publish_time_ns`` None means the log times; ValueError on a shape, type or sign error.
    """
    log_t = np.asarray(log_time_ns)
    if log_t.shape != (n,) or (n and not np.issubdtype(log_t.dtype, np.integer)):
        raise ValueError(f'`log_time_ns` must be {n} integers [ns], got shape {log_t.shape}')
    pub_t = log_t if publish_time_ns is None else np.asarray(publish_time_ns)
    if pub_t.shape != (n,) or (n and not np.issubdtype(pub_t.dtype, np.integer)):
        raise ValueError(f'`publish_time_ns` must be {n} integers [ns], got {pub_t.shape}')
    if n and (log_t.min() < 0 or pub_t.min() < 0):
        raise ValueError('`log_time_ns` and `publish_time_ns` must be non-negative [ns]')
    return log_t, pub_t


def as_rows(messages):
    """
    Return n messages as a uint8 array (n, size), or None if their sizes differ.

    ``messages``: a sequence of bytes-like, or already such an array (ValueError if it is an
    array of another dtype or shape).
    """
    if isinstance(messages, np.ndarray):
        if messages.ndim != 2 or messages.dtype != np.uint8:
            raise ValueError(f'`messages` array must be uint8 of shape (n, size), '
                             f'got {messages.dtype} {messages.shape}')
        return messages
    if len({len(m) for m in messages}) != 1:
        return None
    return np.frombuffer(b''.join(messages), dtype=np.uint8).reshape(len(messages), -1)

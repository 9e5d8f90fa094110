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
"""The writer's parts: when a chunk is closed (FlushPolicy), what a write is given (batches)."""

import types

import pytest

from insalign_ros.bag.flush_policy import FlushPolicy


def chunk(size, count):
    return types.SimpleNamespace(data=b'\x00' * size, message_count=count)


@pytest.mark.parametrize('args, message', [
    ((0, None, None), '`chunk_size` must be a positive int'),
    ((100, 0.0, None), '`flush_period_s` must be positive'),
    ((100, None, 0), '`flush_messages` must be a positive int'),
])
def test_bad_limits_are_named(args, message):
    with pytest.raises(ValueError, match=message):
        FlushPolicy(*args)


def test_due_by_size_and_count_and_room():
    policy = FlushPolicy(100, None, 5)
    assert not policy.due(chunk(0, 0))
    assert not policy.due(chunk(99, 4)) and policy.due(chunk(100, 1)) and policy.due(chunk(1, 5))
    assert policy.room(chunk(0, 0), 30) == 4  # the record that crosses 100 bytes included
    assert policy.room(chunk(0, 3), 30) == 2  # the message limit is nearer
    assert not policy.start_clock() and not policy.clock_running  # untimed


def test_due_by_age(monkeypatch):
    now = [1000.0]
    monkeypatch.setattr('insalign_ros.bag.flush_policy.time.monotonic', lambda: now[0])
    policy = FlushPolicy(10 ** 6, 2.0, None)
    assert policy.timer_period_s == 0.25
    assert policy.start_clock() and not policy.start_clock()  # started once per chunk
    now[0] += 1.9
    assert not policy.due(chunk(10, 1))
    now[0] += 0.1
    assert policy.due(chunk(10, 1))
    policy.new_chunk()
    assert not policy.clock_running and not policy.due(chunk(10, 1))


def test_message_batches_become_rows_or_stay_single():
    import numpy as np

    from insalign_ros.bag.message_batch import as_rows, batch_stamps, stamp_ns
    rows = as_rows([b'ab', b'cd', b'ef'])
    assert rows.dtype == np.uint8 and rows.shape == (3, 2) and bytes(rows[1]) == b'cd'
    assert as_rows([b'ab', b'c']) is None  # sizes differ: one write each
    with pytest.raises(ValueError, match='uint8 of shape'):
        as_rows(np.zeros((2, 3), dtype=np.int16))
    log_t, pub_t = batch_stamps(2, [5, 6])
    assert pub_t is log_t and log_t.tolist() == [5, 6]
    with pytest.raises(ValueError, match='non-negative'):
        batch_stamps(2, [5, -6])
    with pytest.raises(ValueError, match='must be 3 integers'):
        batch_stamps(3, [5, 6])
    assert stamp_ns('t', np.int64(7)) == 7
    with pytest.raises(ValueError, match='`t` must be a non-negative int'):
        stamp_ns('t', True)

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
"""Defined reactions to bad IMU input: every sample accepted or counted under one reason."""

import numpy as np
import pytest

from insalign_ros.core.alignment import input_gate
from insalign_ros.core.alignment.input_gate import GateCounters, InputGate

S = 1_000_000_000  # one second in ns
MS = 1_000_000


def record(n, t0_ns=S, period_ns=10 * MS, runs=None):
    t = t0_ns + period_ns * np.arange(n, dtype=np.int64)
    lead = () if runs is None else (runs,)
    f = np.broadcast_to([0.0, 0.0, -9.8], lead + (n, 3)).copy()
    w = np.broadcast_to([5e-5, 0.0, -4e-5], lead + (n, 3)).copy()
    return t, f, w


def kinds(segments):
    return [s.kind for s in segments]


def data_indices(segments):
    return [list(s.index) for s in segments if s.kind == 'data']


def test_fast_path_returns_one_segment():
    gate = InputGate(1.0, 1.0)
    t, f, w = record(100)
    segments = gate.split(t, f, w)
    assert len(segments) == 1
    assert segments[0].kind == 'data'
    np.testing.assert_array_equal(segments[0].index, np.arange(100))
    assert gate.last_t_ns == t[-1]
    assert gate.counters == GateCounters()
    # The next batch continues seamlessly.
    t2, f2, w2 = record(50, t0_ns=t[-1] + 10 * MS)
    segments = gate.split(t2, f2, w2)
    assert kinds(segments) == ['data'] and segments[0].index.size == 50
    assert gate.counters.rejected == 0


def test_empty_batch():
    gate = InputGate(1.0, 1.0)
    assert gate.split(np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3))) == []
    assert gate.last_t_ns is None


def test_non_finite_samples_are_dropped_and_counted():
    gate = InputGate(1.0, 1.0)
    t, f, w = record(10)
    f[2, 0] = np.nan
    w[5, 2] = np.inf
    f[7, 1] = -np.inf
    segments = gate.split(t, f, w)
    assert data_indices(segments) == [[0, 1, 3, 4, 6, 8, 9]]
    assert gate.counters.non_finite == 3
    assert gate.counters.rejected == 3


def test_zero_and_negative_stamps():
    gate = InputGate(1.0, 1.0)
    t, f, w = record(6)
    t[0] = 0
    t[3] = -5
    segments = gate.split(t, f, w)
    assert data_indices(segments) == [[1, 2, 4, 5]]
    assert gate.counters.zero_stamp == 2


def test_duplicates_and_small_backward_steps():
    gate = InputGate(1.0, 1.0)
    t = np.array([1000, 1010, 1010, 1020, 1015, 1030, 1030, 1025, 1040], dtype=np.int64) * MS
    _, f, w = record(t.size)
    segments = gate.split(t, f, w)
    assert kinds(segments) == ['data']
    assert data_indices(segments) == [[0, 1, 3, 5, 8]]
    assert gate.counters.duplicate == 2
    assert gate.counters.out_of_order == 2
    assert gate.counters.time_jumps == 0
    assert gate.last_t_ns == 1040 * MS


def test_duplicate_of_the_previous_batch():
    gate = InputGate(1.0, 1.0)
    t, f, w = record(5)
    gate.split(t, f, w)
    segments = gate.split(t[-1:], f[-1:], w[-1:])
    assert data_indices(segments) == []
    assert gate.counters.duplicate == 1


def test_backward_jump_is_a_reset_segment():
    gate = InputGate(max_gap_s=1.0, time_jump_back_s=1.0)
    t1, f, w = record(5, t0_ns=100 * S)
    t2, _, _ = record(5, t0_ns=50 * S)  # a looping bag starts over 50 s earlier
    t = np.concatenate([t1, t2])
    segments = gate.split(t, np.concatenate([f, f]), np.concatenate([w, w]))
    assert kinds(segments) == ['data', 'reset', 'data']
    assert data_indices(segments) == [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9]]
    assert gate.counters.time_jumps == 1
    assert gate.counters.rejected == 0
    assert gate.last_t_ns == t2[-1]


def test_backward_jump_threshold():
    # 0.9 s back with time_jump_back_s = 1: out of order (dropped); 1.1 s back: reset.
    gate = InputGate(max_gap_s=5.0, time_jump_back_s=1.0)
    t = np.array([10 * S, 10 * S - 900 * MS, 10 * S + 10 * MS, 10 * S - 1090 * MS],
                 dtype=np.int64)
    _, f, w = record(4)
    segments = gate.split(t, f, w)
    assert kinds(segments) == ['data', 'reset', 'data']
    assert data_indices(segments) == [[0, 2], [3]]
    assert gate.counters.out_of_order == 1 and gate.counters.time_jumps == 1


def test_gap_segment_carries_its_length():
    gate = InputGate(max_gap_s=1.0, time_jump_back_s=1.0)
    t = np.array([1 * S, 2 * S, 3 * S, 3 * S + 1500 * MS, 4 * S + 500 * MS], dtype=np.int64)
    _, f, w = record(t.size)
    gate.split(t[:1], f[:1], w[:1])  # the gate has seen a sample before
    segments = gate.split(t[1:], f[1:], w[1:])
    assert kinds(segments) == ['data', 'gap', 'data']
    assert segments[1].gap_ns == 1500 * MS
    assert segments[1].index is None
    assert gate.counters.gaps == 1
    # Exactly max_gap_s is not a gap.
    gate = InputGate(max_gap_s=1.0, time_jump_back_s=1.0)
    gate.split(t[:1], f[:1], w[:1])
    assert kinds(gate.split(t[1:2], f[1:2], w[1:2])) == ['data']
    assert gate.counters.gaps == 0


def test_gap_between_batches():
    gate = InputGate(max_gap_s=1.0, time_jump_back_s=1.0)
    t1, f, w = record(5)
    gate.split(t1, f, w)
    t2, _, _ = record(5, t0_ns=t1[-1] + 3 * S)
    segments = gate.split(t2, f, w)
    assert kinds(segments) == ['gap', 'data']
    assert segments[0].gap_ns == 3 * S
    assert gate.counters.gaps == 1


def test_gap_inside_the_first_batch():
    # A fresh gate (or one after restart) must still see a gap inside the batch: the first
    # batch of a bag with a dropout is cut exactly as when it is fed in two pieces.
    t = np.array([1, 2, 3, 10, 11], dtype=np.int64) * S
    _, f, w = record(t.size)
    gate = InputGate(max_gap_s=1.0, time_jump_back_s=1.0)
    segments = gate.split(t, f, w)
    assert kinds(segments) == ['data', 'gap', 'data']
    assert segments[1].gap_ns == 7 * S
    assert gate.counters.gaps == 1


def test_implausible_values():
    gate = InputGate(1.0, 1.0)
    t, f, w = record(6)
    f[1] = [0.0, 0.0, -16.5 * 9.80665]  # beyond 16 g
    w[3] = [0.0, 36.0, 0.0]              # beyond 35 rad/s (2000 deg/s)
    f[4] = [0.0, 0.0, -15.9 * 9.80665]  # within range
    segments = gate.split(t, f, w)
    assert data_indices(segments) == [[0, 2, 4, 5]]
    assert gate.counters.implausible == 2
    assert input_gate.MAX_SPECIFIC_FORCE == pytest.approx(16 * 9.80665)
    assert input_gate.MAX_RATE == 35.0


def test_one_bad_run_drops_the_sample_for_all_runs():
    gate = InputGate(1.0, 1.0)
    t, f, w = record(5, runs=3)
    f[1, 2, 0] = np.nan
    w[2, 4, 1] = 100.0
    segments = gate.split(t, f, w)
    assert data_indices(segments) == [[0, 1, 3]]
    assert gate.counters.non_finite == 1 and gate.counters.implausible == 1


def test_each_sample_counted_once_with_the_first_reason():
    gate = InputGate(1.0, 1.0)
    t, f, w = record(4)
    t[1] = 0
    f[1, 0] = np.nan       # non-finite and zero stamp: counted as non-finite
    t[2] = t[0]
    f[2, 2] = 1e6          # implausible and duplicate: counted as implausible
    gate.split(t, f, w)
    c = gate.counters
    assert (c.non_finite, c.zero_stamp, c.implausible, c.duplicate) == (1, 0, 1, 0)
    assert c.rejected == 2


def test_counters_accumulate_and_restart_keeps_them():
    gate = InputGate(max_gap_s=1.0, time_jump_back_s=1.0)
    t, f, w = record(10)
    f[3, 0] = np.nan
    t[6] = t[5]
    gate.split(t, f, w)
    assert gate.counters.rejected == 2
    gate.restart()
    assert gate.last_t_ns is None
    # After restart an earlier stamp is accepted as a fresh start, not a jump.
    t2, f2, w2 = record(3, t0_ns=S // 2)
    segments = gate.split(t2, f2, w2)
    assert kinds(segments) == ['data']
    assert gate.counters.rejected == 2 and gate.counters.time_jumps == 0


@pytest.mark.parametrize('runs', [None, 2])
def test_whole_batch_bound_and_per_sample_limit_agree(runs):
    # Components above half a limit leave the whole-array bound to the per-sample norms: a
    # sample at 0.9 of the limit is kept, one at 1.01 of it counted implausible.
    limit = input_gate.MAX_SPECIFIC_FORCE
    t, f, w = record(4, runs=runs)
    f[..., 1, :] = [0.9 * limit / np.sqrt(2), 0.9 * limit / np.sqrt(2), 0.0]
    f[..., 2, :] = [0.0, 0.0, -1.01 * limit]
    gate = InputGate(1.0, 1.0)
    segments = gate.split(t, f, w)
    assert data_indices(segments) == [[0, 1, 3]]
    assert gate.counters.implausible == 1 and gate.counters.rejected == 1

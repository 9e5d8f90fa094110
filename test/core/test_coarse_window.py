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
"""The coarse-window buffer: chunks joined in order, the window's cursors, what moved dropped."""

import numpy as np

from helpers import stamps_ns, T0_NS
from insalign_ros.core.alignment.coarse_window import CoarseBuffer

RATE = 100.0  # Hz: 10 ms between samples


def record(n, runs=2, seed=3):
    """``n`` stamps and seeded random f_b, omega_ib_b (runs, n, 3): values to recognise."""
    rng = np.random.default_rng(seed)
    return stamps_ns(n, RATE), rng.normal(size=(runs, n, 3)), rng.normal(size=(runs, n, 3))


def test_take_stops_at_the_sample_that_completes_the_window():
    t, f, w = record(250)
    buffer = CoarseBuffer(1.0)
    assert not buffer.active
    buffer.start(t[0])
    assert buffer.active
    assert (buffer.t0_ns, buffer.end_ns, buffer.check_ns) == (T0_NS, T0_NS + 10 ** 9, T0_NS)
    taken = [buffer.take(t[lo:lo + 70], f[:, lo:lo + 70], w[:, lo:lo + 70])
             for lo in (0, 70)]
    # Sample 100 is stamped exactly at the end: it completes the window and is the last in.
    assert taken == [70, 31]
    t_all, f_all, w_all = buffer.joined()
    np.testing.assert_array_equal(t_all, t[:101])
    np.testing.assert_array_equal(f_all, f[:, :101])
    np.testing.assert_array_equal(w_all, w[:, :101])
    assert buffer.joined()[0] is t_all  # joined once, kept joined


def test_drop_through_reanchors_the_window_and_keeps_the_check_cursor():
    t, f, w = record(80)
    buffer = CoarseBuffer(0.5)
    buffer.start(t[0])
    buffer.take(t[:40], f[:, :40], w[:, :40])
    buffer.check_ns = int(t[30])
    assert buffer.drop_through(int(t[25]))
    t_all, f_all, _ = buffer.joined()
    assert t_all.size == 14  # samples 26..39
    np.testing.assert_array_equal(f_all, f[:, 26:40])
    assert buffer.t0_ns == T0_NS + 26 * 10 ** 7
    assert buffer.end_ns == buffer.t0_ns + 5 * 10 ** 8
    assert buffer.check_ns == int(t[30])
    # Dropping through the last sample leaves nothing: the buffer waits for a new window.
    assert not buffer.drop_through(int(t[39]))
    assert not buffer.active


def test_clear_then_start_begins_a_fresh_window():
    t, f, w = record(30)
    buffer = CoarseBuffer(0.1)
    buffer.start(t[0])
    assert buffer.take(t, f, w) == 11
    buffer.clear()
    assert not buffer.active
    buffer.start(t[11])
    assert buffer.take(t[11:], f[:, 11:], w[:, 11:]) == 11
    assert buffer.end_ns == int(t[21])
    np.testing.assert_array_equal(buffer.joined()[0], t[11:22])

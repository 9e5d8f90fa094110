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
"""The fine filter's interval clock: intervals in integer ns, complete when a sample ends one."""

import numpy as np

from insalign_ros.core.alignment.fine_intervals import FineIntervals

PERIOD_NS = 10 ** 9
STEP_NS = 10 ** 7  # 100 Hz


def samples(lo, hi, runs=1):
    """Return samples lo..hi-1 of a 100 Hz record from t = 0, valued by their index."""
    k = np.arange(lo, hi)
    values = np.broadcast_to(k[None, :, None].astype(float), (runs, k.size, 3))
    return k * STEP_NS, values, -values


def test_an_interval_completes_with_the_sample_that_ends_it():
    clock = FineIntervals(PERIOD_NS)
    clock.start(0)
    assert clock.add(*samples(1, 100)) is None  # 0.99 s: the first interval is still open
    batch = clock.add(*samples(100, 101))  # the sample at 1.00 s ends it
    assert batch.n_done == 100 and batch.starts.tolist() == [0]
    assert batch.ends.tolist() == [99]
    np.testing.assert_array_equal(batch.t_ns, np.arange(1, 101) * STEP_NS)
    np.testing.assert_allclose(batch.dt_s, 0.01, rtol=1e-12)


def test_a_bulk_feed_cuts_the_same_intervals_and_keeps_one_open():
    clock = FineIntervals(PERIOD_NS)
    clock.start(0)
    batch = clock.add(*samples(1, 351))
    assert batch.n_done == 300 and batch.starts.tolist() == [0, 100, 200]
    assert batch.ends.tolist() == [99, 199, 299]
    assert batch.t_ns.size == 350  # the open interval's 50 samples come back next time
    batch = clock.add(*samples(351, 402))
    assert batch.n_done == 100 and batch.starts.tolist() == [0]
    np.testing.assert_array_equal(batch.f_b[0, :, 0], np.arange(301, 402))


def test_flush_hands_back_the_open_interval_and_the_next_sample_is_the_origin():
    clock = FineIntervals(PERIOD_NS)
    clock.start(0)
    clock.add(*samples(1, 41))
    t_ns, f_b, _, dt_s = clock.flush()
    assert t_ns.size == 40 and f_b[0, -1, 0] == 40.0
    assert clock.flush() is None
    # After a gap: the sample at 5.00 s is the origin, the interval ends at 6.00 s.
    assert clock.add(*samples(500, 600)) is None
    batch = clock.add(*samples(600, 601))
    assert batch.n_done == 100 and batch.t_ns[0] == 501 * STEP_NS


def test_stop_drops_the_buffer():
    clock = FineIntervals(PERIOD_NS)
    clock.start(0)
    clock.add(*samples(1, 60))
    clock.stop()
    assert clock.flush() is None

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
The fine filter's interval clock: samples buffered until their filter interval is complete.

Intervals are fixed in integer nanoseconds from the first fine sample (or the first after a
gap), and an interval is complete as soon as a sample reaches its end, so chunking the input
(one message at a time, or a whole bag) does not change which samples an interval holds. The
buffer holds at most one incomplete interval.
"""

import typing

import numpy as np


class Batch(typing.NamedTuple):
    """Joined samples whose first ``n_done`` fill the complete intervals starting at ``starts``."""

    t_ns: np.ndarray
    """Stamps (n,) [ns]."""
    f_b: np.ndarray
    """Specific force, FRD (runs, n, 3) [m/s^2]."""
    omega_ib_b: np.ndarray
    """Angular rate w.r.t. inertial space, FRD (runs, n, 3) [rad/s]."""
    dt_s: np.ndarray
    """Sample intervals (n,) [s]: sample k covers (t[k-1], t[k]]."""
    starts: np.ndarray
    """Index of each complete interval's first sample (k,)."""
    n_done: int
    """Samples in complete intervals; the rest stay buffered."""

    @property
    def ends(self) -> np.ndarray:
        """Index of each complete interval's last sample (k,)."""
        return np.append(self.starts[1:], self.n_done) - 1


class FineIntervals:
    """The interval clock of period ``period_ns`` [ns] and the samples of the open interval."""

    def __init__(self, period_ns: int):
        """Create a stopped clock; :meth:`start` sets its origin."""
        self.period_ns = int(period_ns)
        self._t_start_ns = 0  # start of the first interval not yet complete
        self._t_prev_ns = None  # stamp of the last sample taken (None: next one is the origin)
        self._pending = []  # (t_ns, f_b, omega_ib_b, dt_s) chunks not yet in a full interval

    def start(self, t_ns: int):
        """Start the intervals at the stamp ``t_ns`` [ns] (the end of the coarse window)."""
        self._t_start_ns = self._t_prev_ns = int(t_ns)
        self._pending = []

    def stop(self):
        """Drop the buffer; the next sample given is the new time origin (a restart)."""
        self._t_prev_ns = None
        self._pending = []

    def add(self, t_ns, f_b, omega_ib_b) -> Batch | None:
        """
        Buffer samples; return the batch of newly complete intervals, or None.

        ``t_ns`` (n,) [ns]; ``f_b`` [m/s^2], ``omega_ib_b`` [rad/s], FRD (runs, n, 3). After
        :meth:`stop` or :meth:`flush` the first sample only sets the time origin.
        """
        if self._t_prev_ns is None and t_ns.size:
            self._t_start_ns = self._t_prev_ns = int(t_ns[0])
            t_ns, f_b, omega_ib_b = t_ns[1:], f_b[:, 1:], omega_ib_b[:, 1:]
        if t_ns.size == 0:
            return None
        dt_s = np.diff(t_ns, prepend=self._t_prev_ns) * 1e-9
        self._t_prev_ns = int(t_ns[-1])
        self._pending.append((t_ns, f_b, omega_ib_b, dt_s))
        last_interval = (int(t_ns[-1]) - self._t_start_ns - 1) // self.period_ns
        last_end = self._t_start_ns + (last_interval + 1) * self.period_ns
        # The interval holding the newest sample is complete only if that sample ends it.
        n_complete = last_interval + 1 if int(t_ns[-1]) == last_end else last_interval
        if n_complete <= 0:
            return None
        t_all, f_all, w_all, dt_all = self._joined()
        interval = (t_all - self._t_start_ns - 1) // self.period_ns
        n_done = int(np.searchsorted(interval, n_complete, side='left'))
        self._pending = [] if n_done == t_all.size else [
            (t_all[n_done:], f_all[:, n_done:], w_all[:, n_done:], dt_all[n_done:])]
        if n_done == 0:
            return None
        done = interval[:n_done]
        self._t_start_ns += int(done[-1] + 1) * self.period_ns
        starts = np.flatnonzero(np.diff(done, prepend=done[0] - 1))
        return Batch(t_all, f_all, w_all, dt_all, starts, n_done)

    def flush(self):
        """
        Take the open interval's samples out (a gap ends it early); None when there are none.

        Returns stamps (n,) [ns], f_b, omega_ib_b FRD (runs, n, 3), dt (n,) [s]; the next
        sample given is the new time origin.
        """
        self._t_prev_ns = None
        if not self._pending:
            return None
        data = self._joined()
        self._pending = []
        return data

    def _joined(self):
        """Join the pending chunks: stamps (n,), f_b and omega_ib_b (runs, n, 3), dt (n,)."""
        if len(self._pending) == 1:
            return self._pending[0]
        return (np.concatenate([p[0] for p in self._pending]),
                np.concatenate([p[1] for p in self._pending], axis=1),
                np.concatenate([p[2] for p in self._pending], axis=1),
                np.concatenate([p[3] for p in self._pending]))

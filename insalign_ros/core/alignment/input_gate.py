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
Defined reactions to bad IMU input, shared by the live node and offline alignment.

Every sample is either accepted or counted under one reason; the stream is cut where the
aligner must react (a backward time jump resets it, a long gap restarts the filter
intervals). Nothing here raises on data: bad data is counted, never fatal.
"""

import dataclasses
import math

import numpy as np

MAX_SPECIFIC_FORCE = 16.0 * 9.80665
"""Specific force beyond which a sample is implausible for an IMU at rest [m/s^2]."""
MAX_RATE = 35.0
"""Angular rate beyond which a sample is implausible (2000 deg/s) [rad/s]."""


@dataclasses.dataclass
class GateCounters:
    """How many samples were rejected, and why; how many time jumps and gaps were seen."""

    non_finite: int = 0
    zero_stamp: int = 0
    duplicate: int = 0
    out_of_order: int = 0
    implausible: int = 0
    time_jumps: int = 0
    gaps: int = 0

    @property
    def rejected(self) -> int:
        """Return the samples dropped, all reasons."""
        return (self.non_finite + self.zero_stamp + self.duplicate + self.out_of_order
                + self.implausible)


@dataclasses.dataclass(frozen=True)
class Segment:
    """
    A piece of the stream.

    ``kind`` is 'data' (``index`` of accepted samples), 'reset' (a backward time jump before them)
    or 'gap' (``gap_ns`` of missing data before them).
    """

    kind: str
    index: np.ndarray | None = None
    gap_ns: int = 0


_ONE_SAMPLE = Segment('data', np.arange(1))


def _all_plausible(f_b, omega_ib_b) -> bool:
    """
    Return True if every sample is finite and well inside the magnitude limits.

    A sufficient test on whole arrays: every component below half a limit bounds each norm by
    0.87 of it (the per-sample norms over stride-3 rows cost a bag 0.1 s per million samples).
    False sends the batch to the per-sample checks.
    """
    f_b, omega_ib_b = np.asarray(f_b), np.asarray(omega_ib_b)
    if not (np.isfinite(f_b).all() and np.isfinite(omega_ib_b).all()):
        return False
    return bool(np.abs(f_b).max(initial=0.0) < 0.5 * MAX_SPECIFIC_FORCE
                and np.abs(omega_ib_b).max(initial=0.0) < 0.5 * MAX_RATE)


class InputGate:
    """Checks stamps and values sample by sample; remembers the last accepted stamp."""

    def __init__(self, max_gap_s: float, time_jump_back_s: float):
        self.max_gap_ns = int(max_gap_s * 1e9)
        self.jump_back_ns = int(time_jump_back_s * 1e9)
        self.last_t_ns = None
        self.counters = GateCounters()

    def restart(self):
        """Forget the last stamp (after a reset), keep the counters."""
        self.last_t_ns = None

    def split(self, t_ns, f_b, omega_ib_b) -> list:
        """Cut a batch into segments; ``f_b``/``omega_ib_b`` have shape ([runs,] n, 3)."""
        t_ns = np.asarray(t_ns, dtype=np.int64)
        if t_ns.size == 0:
            return []
        if t_ns.size == 1 and np.shape(f_b)[0] == 1 and self._accepts_one(
                int(t_ns[0]), f_b, omega_ib_b):
            return [_ONE_SAMPLE]
        dt = np.diff(t_ns, prepend=t_ns[0] - 1 if self.last_t_ns is None else self.last_t_ns)
        stamps_ok = (t_ns > 0).all() and (dt > 0).all() and dt.max() <= self.max_gap_ns
        if stamps_ok and _all_plausible(f_b, omega_ib_b):
            self.last_t_ns = int(t_ns[-1])
            return [Segment('data', np.arange(t_ns.size))]
        finite = np.isfinite(f_b).all(axis=-1) & np.isfinite(omega_ib_b).all(axis=-1)
        plausible = ((np.linalg.norm(f_b, axis=-1) < MAX_SPECIFIC_FORCE)
                     & (np.linalg.norm(omega_ib_b, axis=-1) < MAX_RATE))
        if finite.ndim > 1:
            finite, plausible = finite.all(axis=0), plausible.all(axis=0)
        return self._split_slowly(t_ns, finite, plausible)

    def _accepts_one(self, t, f_b, omega_ib_b) -> bool:
        """
        Check one sample on the scalar fast path of the live node (one message per call).

        True and the stamp kept if the sample passes every check; False sends it through the full
        path.
        """
        f = np.reshape(f_b, 3).tolist()
        w = np.reshape(omega_ib_b, 3).tolist()
        if not all(map(math.isfinite, f + w)) or t <= 0:
            return False
        if (math.hypot(*f) >= MAX_SPECIFIC_FORCE or math.hypot(*w) >= MAX_RATE):
            return False
        if self.last_t_ns is not None and not 0 < t - self.last_t_ns <= self.max_gap_ns:
            return False
        self.last_t_ns = t
        return True

    def _split_slowly(self, t_ns, finite, plausible):
        c = self.counters
        segments, current = [], []

        def close(kind=None, gap_ns=0):
            if current:
                segments.append(Segment('data', np.array(current)))
                current.clear()
            if kind:
                segments.append(Segment(kind, None, gap_ns))

        for i, t in enumerate(t_ns.tolist()):
            if not finite[i]:
                c.non_finite += 1
            elif t <= 0:
                c.zero_stamp += 1
            elif not plausible[i]:
                c.implausible += 1
            elif self.last_t_ns is not None and t == self.last_t_ns:
                c.duplicate += 1
            elif self.last_t_ns is not None and t < self.last_t_ns - self.jump_back_ns:
                c.time_jumps += 1
                close('reset')
                self.last_t_ns = t
                current.append(i)
            elif self.last_t_ns is not None and t < self.last_t_ns:
                c.out_of_order += 1
            else:
                if self.last_t_ns is not None and t - self.last_t_ns > self.max_gap_ns:
                    c.gaps += 1
                    close('gap', t - self.last_t_ns)
                self.last_t_ns = t
                current.append(i)
        close()
        return segments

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
The coarse-window buffer: the samples collected for coarse alignment and their cursors.

Not the analytic solution (that is :class:`~insalign_ros.core.alignment.coarse.CoarseWindow`):
:class:`CoarseBuffer` only holds the samples that arrived since the window started, where the
window ends, and how far the stationarity detector has checked it. Its size is bounded by
the longest window (``coarse_max_duration_s``): what moved is dropped, what is refused cleared.
"""

import numpy as np


class CoarseBuffer:
    """
    Samples of the coarse window, in arrival chunks, with the window's cursors.

    ``t0_ns``: stamp of the window's first sample; ``end_ns``: the stamp that completes it;
    ``check_ns``: the detector has checked the window's periods up to this stamp [ns].
    """

    def __init__(self, duration_s: float):
        """Create an empty buffer for windows of ``duration_s`` [s] (extendable)."""
        self.duration_ns = int(round(duration_s * 1e9))
        self.t0_ns = self.end_ns = self.check_ns = 0
        self._chunks = None

    @property
    def active(self) -> bool:
        """Whether a window is being collected (False before its first sample)."""
        return self._chunks is not None

    def start(self, t0_ns: int):
        """Start a window at the sample stamped ``t0_ns`` [ns]."""
        self._chunks = []
        self.t0_ns = int(t0_ns)
        self.end_ns = self.t0_ns + self.duration_ns
        self.check_ns = self.t0_ns

    def clear(self):
        """Drop the window (refused, or a gap): the next sample starts a new one."""
        self._chunks = None

    def take(self, t_ns, f_b, omega_ib_b) -> int:
        """
        Append the samples up to the one that completes the window; return how many.

        ``t_ns`` (n,) [ns]; ``f_b`` [m/s^2], ``omega_ib_b`` [rad/s], FRD, (runs, n, 3).
        """
        n_in = min(int(np.searchsorted(t_ns, self.end_ns, side='left')) + 1, t_ns.size)
        self._chunks.append((t_ns[:n_in], f_b[:, :n_in], omega_ib_b[:, :n_in]))
        return n_in

    def joined(self):
        """Join the chunks, kept so: stamps (n,) [ns], f_b, omega_ib_b FRD (runs, n, 3)."""
        chunks = self._chunks
        if len(chunks) > 1:
            chunks[:] = [(np.concatenate([c[0] for c in chunks]),
                          np.concatenate([c[1] for c in chunks], axis=1),
                          np.concatenate([c[2] for c in chunks], axis=1))]
        return chunks[0]

    def drop_through(self, t_ns: int) -> bool:
        """
        Drop the samples stamped up to ``t_ns`` [ns]; the window restarts at the next one.

        Its end moves to a full window after the new first sample; the check cursor stays.
        Returns False (and clears the buffer) when no sample is left.
        """
        t_all, f_all, w_all = self.joined()
        keep = t_all > t_ns
        if not keep.any():
            self.clear()
            return False
        self._chunks = [(t_all[keep], f_all[:, keep], w_all[:, keep])]
        self.t0_ns = int(t_all[keep][0])
        self.end_ns = self.t0_ns + self.duration_ns
        return True

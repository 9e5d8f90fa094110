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
Samples lost in transport: bridge the gap between the samples either side, and say how much.

A subscriber that falls behind loses Imu messages in bursts (a starved node: 34 % of them,
gaps of up to 0.5 s, during a drive). The strapdown sums hold the sample after a gap over all
of it (a rectangle); during a turn that misses ``(omega_k - omega_{k-1}) dt / 2`` of rotation
per gap, and the same sign gap after gap: 3.5 deg of heading after a 90 deg turn, at a 0.63
deg sigma. :func:`bridge` holds the mean of the two ends instead (a linear interpolation: the
first-order error is gone) and returns, per sample, the attitude variance of what the ends
cannot tell, ``(|omega_k - omega_{k-1}| dt / 2)^2``: nothing at rest, where the two ends
differ by the noise, and the size of a turn's missing rotation while it moves.
"""

import numpy as np

GAP_FACTOR = 1.5
"""A sample more than this times the regular period after the one before follows a gap."""


def bridge(omega_ib_b, f_b, dt_s, starts, previous=None):
    """
    Return ``(omega_ib_b, f_b, variance)`` with the samples after gaps bridged.

    ``omega_ib_b`` [rad/s], ``f_b`` [m/s^2] FRD (runs, n, 3); ``dt_s`` (n,) the time each
    sample covers [s] (sample k: ``(t[k-1], t[k]]``); ``starts`` the first sample of each
    filter interval (its regular period is the median of its samples' ``dt``: the same
    however the input is chunked); ``previous`` the ``(omega_ib_b, f_b)`` (runs, 3) of the
    sample before the first (None: the first is left as it is). ``variance`` (runs, n)
    [rad^2] is the attitude variance each sample adds (zero but after gaps), or None when
    there is no gap (the arrays are then the inputs, unchanged).
    """
    dt = np.asarray(dt_s, dtype=float)
    if dt.size < 2 or not np.any(dt > GAP_FACTOR * dt.min()):  # the cheap test first
        return omega_ib_b, f_b, None
    bounds = np.append(np.asarray(starts), dt.size)
    nominal = np.empty(dt.size)
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        nominal[lo:hi] = np.median(dt[lo:hi])
    gap = np.flatnonzero(dt > GAP_FACTOR * nominal)
    if previous is None:
        gap = gap[gap > 0]
    if gap.size == 0:
        return omega_ib_b, f_b, None
    w_first, f_first = previous if previous is not None else (omega_ib_b[:, 0], f_b[:, 0])
    w_before = np.concatenate([w_first[:, None], omega_ib_b[:, :-1]], axis=1)
    f_before = np.concatenate([f_first[:, None], f_b[:, :-1]], axis=1)
    omega, force = omega_ib_b.copy(), f_b.copy()
    omega[:, gap] = 0.5 * (w_before[:, gap] + omega_ib_b[:, gap])
    force[:, gap] = 0.5 * (f_before[:, gap] + f_b[:, gap])
    variance = np.zeros(omega.shape[:2])
    step = np.linalg.norm(omega_ib_b[:, gap] - w_before[:, gap], axis=-1)
    variance[:, gap] = (0.5 * step * dt[gap]) ** 2
    return omega, force, variance


def bridge_long_gap(fine_filter, before, after, gap_s):
    """
    Carry ``fine_filter`` over a gap too long for :func:`bridge` on the mean of its ends.

    Over such a gap the filter's covariance grows by its process noise (the caller's
    ``propagate_covariance``), but its attitude stood still: right at rest, but a body turning
    when the messages stopped turned on unseen (a starved node lost 1.07 s of a 9 deg/s turn:
    heading 9.6 deg off at a 0.57 deg sigma). As for short gaps, the ends' mean rate and force
    are held over it (``before``, ``after``: ``(omega_ib_b, f_b)`` (runs, 3) FRD of the samples
    either side, offset removed), and the attitude widened by what the ends cannot tell,
    ``(|omega_after - omega_before| gap / 2)^2``: at rest the noise of the two ends, about
    the rotation their mean adds.
    """
    (w0, f0), (w1, f1) = before, after
    fine_filter.coast(0.5 * (w0 + w1) * gap_s, 0.5 * (f0 + f1) * gap_s, gap_s)
    fine_filter.add_attitude_variance((np.linalg.norm(w1 - w0, axis=-1) * gap_s / 2.0) ** 2)

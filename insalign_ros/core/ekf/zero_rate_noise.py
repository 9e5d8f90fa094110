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
The zero-rate aid's measurement noise, identified from its innovations (covariance matching).

``auto`` (:mod:`~insalign_ros.core.ekf.zero_rate`) takes the body's angular disturbance per
filter interval, per run and NED axis [rad^2], from :class:`DisturbanceEstimator`: the scatter
of the innovations beyond what the filter's own model (gyro noise, state uncertainty) explains.
"""

import math

import numpy as np

MIN_SAMPLES = 5
"""Intervals per axis before ``auto`` trusts its identified noise."""
BOUND_SIGMAS = 0.0
"""The identified excess variance is used at its mean plus this many standard errors (0: the
mean itself; measured: a bound of 1 keeps a still paper-grade body at 0.53 deg after 35 s
instead of 0.49, with the same consistency)."""
INACTIVE_RATIO = 100.0
"""``auto`` switches the aid off for a run whose identified noise variance exceeds this many
times the gyro noise of one interval (it would add nothing)."""
STATE_SHARE = 1.0
"""An innovation is used for identification only while the state uncertainty adds at most this
share of the gyro noise to its variance."""
CLIP_SIGMAS = 4.0
"""An innovation enters the identification with at most this many of its predicted sigmas
(the clipped chi-square(1) mean is 0.9989 of the unclipped one)."""


class DisturbanceEstimator:
    """
    The body's angular disturbance per interval, per run and NED axis [rad^2].

    Covariance matching: with a consistent model ``E[nu_i^2] = S0_ii + R_i``, so the mean of
    ``nu_i^2 - S0_ii`` estimates ``R_i``; it is used at its mean plus ``BOUND_SIGMAS`` standard
    errors (``sqrt(2 / n)`` of the total variance for Gaussian innovations), never below
    ``floor_sd**2``. A coarse window primes it with the scatter of its increments about their
    mean (:meth:`prime`).
    """

    def __init__(self, runs, floor_sd_rad, interval_gyro_var):
        self.floor_var = float(floor_sd_rad) ** 2
        self.interval_gyro_var = float(interval_gyro_var)
        self.sum_excess = np.zeros((runs, 3))
        self.sum_model = np.zeros((runs, 3))
        self.count = np.zeros((runs, 3))
        self.inactive_above = INACTIVE_RATIO * max(self.interval_gyro_var, self.floor_var)
        self.clean_below = (1.0 + STATE_SHARE) * self.interval_gyro_var
        self._variance_one_cache = None  # one run: the variance after the last add_one

    def prime(self, z_n):
        """
        Scatter of a window's increments ``z_n`` (runs, k, 3) [rad] about their mean.

        The mean holds the misprojected Earth rate and the drift (constant over the window);
        what is left is the gyro noise, ``interval_gyro_var`` per interval, plus ``v``.
        """
        k = z_n.shape[1]
        if k < 3:
            return
        dof = k - 1
        self._variance_one_cache = None
        scatter = np.sum((z_n - z_n.mean(axis=1, keepdims=True)) ** 2, axis=1)
        self.sum_excess += scatter - dof * self.interval_gyro_var
        self.sum_model += dof * self.interval_gyro_var
        self.count += dof

    def add(self, nu, s0, mask=None, clip=None):
        """
        Add one interval's innovations ``nu`` (runs, 3) with their model variances ``s0``.

        ``clip`` (runs, 3) bounds each ``nu^2`` (a motion edge the detector missed must not
        dominate the mean for ever; a body that really is that noisy still raises it).
        """
        self._variance_one_cache = None
        nu2 = nu * nu if clip is None else np.minimum(nu * nu, clip)
        # Only innovations whose variance is mostly gyro noise: while the state's own
        # uncertainty dominates (the heading error in the east axis early on), a small or large
        # innovation says more about the error of this run than about the body, and an R
        # chosen from it would be chosen by the error it should cover.
        w = (s0 <= self.clean_below).astype(float)
        if mask is not None:
            w *= mask[:, None]
        self.sum_excess += w * (nu2 - s0)
        self.sum_model += w * s0
        self.count += w

    def add_one(self, nu, s0, at_rest, clip):
        """:meth:`add` of one run on floats (lists of 3; ``at_rest`` the mask)."""
        (e0, e1, e2), (m0, m1, m2), (c0, c1, c2) = (
            self.sum_excess[0].tolist(), self.sum_model[0].tolist(), self.count[0].tolist())
        clean_below, rest = self.clean_below, float(at_rest)
        (n0, n1, n2), (s_0, s_1, s_2) = nu, s0
        w0 = float(s_0 <= clean_below) * rest
        w1 = float(s_1 <= clean_below) * rest
        w2 = float(s_2 <= clean_below) * rest
        excess = [e0 + w0 * (min(n0 * n0, clip[0]) - s_0), e1 + w1 * (min(n1 * n1, clip[1]) - s_1),
                  e2 + w2 * (min(n2 * n2, clip[2]) - s_2)]
        count = [c0 + w0, c1 + w1, c2 + w2]
        self.sum_excess[0], self.count[0] = excess, count
        self.sum_model[0] = m0 + w0 * s_0, m1 + w1 * s_1, m2 + w2 * s_2
        self._variance_one_cache = self._variance_of(excess, count)

    def variance(self):
        """
        Return the measurement variance per run and axis [rad^2], shape (runs, 3).

        It is inf until ``MIN_SAMPLES`` intervals are in.
        """
        if self.count.shape[0] == 1 and not BOUND_SIGMAS:
            return self._variance_one()
        n = np.maximum(self.count, 1.0)
        bound = self.sum_excess / n
        if BOUND_SIGMAS:
            total = self.sum_model / n + np.maximum(bound, 0.0)
            bound = bound + BOUND_SIGMAS * math.sqrt(2.0) * total / np.sqrt(n)
        var = np.maximum(bound, self.floor_var)
        known = self.count >= MIN_SAMPLES
        if not known.all():
            # An axis not identified yet (the east one while the heading is poor) takes the
            # largest of the identified ones: a disturbance rarely spares one axis.
            others = np.where(known, var, -np.inf).max(axis=-1, keepdims=True)
            var = np.where(known, var, np.where(np.isfinite(others), others, np.inf))
        return var

    def _variance_one(self):
        """
        :meth:`variance` of one run on floats (the same element-wise operations).

        Kept from the last :meth:`add_one` (the sums change only through :meth:`prime`,
        :meth:`add` and :meth:`add_one`); the array is shared, read only.
        """
        if self._variance_one_cache is None:
            self._variance_one_cache = self._variance_of(self.sum_excess[0].tolist(),
                                                         self.count[0].tolist())
        return self._variance_one_cache

    def _variance_of(self, excess, count):
        """Return the one-run variance (1, 3) of the sums ``excess`` and ``count`` (lists)."""
        floor = self.floor_var
        (e0, e1, e2), (c0, c1, c2) = excess, count
        var = [max(e0 / max(c0, 1.0), floor), max(e1 / max(c1, 1.0), floor),
               max(e2 / max(c2, 1.0), floor)]
        if c0 < MIN_SAMPLES or c1 < MIN_SAMPLES or c2 < MIN_SAMPLES:
            known = [c >= MIN_SAMPLES for c in count]
            others = max((v for v, k in zip(var, known) if k), default=math.inf)
            var = [v if k else others for v, k in zip(var, known)]
        var = np.array([var])
        var.setflags(write=False)
        return var

    def active(self, variance=None):
        """Return the runs for which the aid is worth applying, shape (runs,)."""
        var = self.variance() if variance is None else variance
        return (var <= self.inactive_above).all(axis=-1)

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
Bias instability seen in the rest data, as the bias random walk the filter's Q needs.

The filter-period means of the sensor at rest are kept as cluster sums (a few kB for any
length). At the longest cluster time ``tau = 2^j T`` with at least :data:`MIN_CLUSTERS`
clusters (where a random walk stands out most from white noise: ``tau`` against ``1 / tau``),
the Allan variance (successive differences of cluster means, pooled over runs) is compared
with what the identified white noise explains, ``q / tau``. Where the excess is significant
(chi-square, :data:`LEVEL`, strict: the test is repeated at every refinement) it is read as
rate random walk, ``AVAR = K^2 tau / 3``
(IEEE 952), so ``K^2 = 3 (AVAR - q/tau) / tau`` [unit/sqrt(s)]. One cluster time, not the
largest ``K`` over several: a maximum over noisy estimates is biased up. A Gauss-Markov
bias of sigma ``s`` and correlation time ``tc`` looks like that at ``tau << tc``, with
``K = s sqrt(2 / tc)``, the same mapping :meth:`AlignmentConfig.with_sensor` uses.

Slow motion (sway) also raises long-tau Allan variances; the caller skips this where the
filter-period white-noise estimate already showed motion.
"""

import functools

import numpy as np

from insalign_ros.core.nav import quantiles

MIN_CLUSTERS = 8
"""Fewest clusters a cluster time needs."""
LEVEL = 1.0 - 1e-5
"""Confidence that an excess over the white noise is real."""


@functools.lru_cache(maxsize=256)
def _upper_ratio(dof: float) -> float:
    """``chi2.ppf(LEVEL, dof) / dof`` (cached: one costs ~14 us)."""
    return float(quantiles.chi2_ppf(LEVEL, dof)) / dof


def allan_edf(differences: int) -> float:
    """
    Equivalent degrees of freedom of a non-overlapping Allan variance of white noise.

    ``M`` successive differences of cluster means are not independent (neighbours share a
    mean: correlation -1/2), so their sum of squares has ``2 M^2 / (3 M - 1)`` degrees of
    freedom, not ``M`` (2 mean^2 / variance). Counting ``M`` (14 differences: 14 against
    9.6) put the test's false alarms near 1e-4 instead of its 1e-5 (a white paper-grade gyro
    read as a 6e-6 rad/s/sqrt(s) random walk: heading sigma 102 deg after 600 s).
    """
    return 2.0 * differences ** 2 / (3.0 * differences - 1.0)


class _ClusterSums:
    """
    Cluster sums of one continuous record of period means, at the cluster times still needed.

    :meth:`PeriodHistory.random_walk` uses ``m`` periods per cluster with ``8 m <= k < 16 m``
    (``k`` periods so far), so a cluster size is kept from the moment its first cluster is
    complete until ``k`` reaches ``16 m``: at most five sizes of at most 15 clusters, whatever
    the record's length. Every sum adds its periods one by one in order, as numpy's sum over
    the periods of a cluster does, so the means are the same to the last bit. The sum of all
    periods so far is the running first cluster of every size not yet complete.
    """

    def __init__(self):
        self.count = 0
        self._prefix = None  # sum of all periods so far (runs, 3)
        self._levels = {}  # m -> [complete cluster sums, sum of the open cluster, its count]

    def add(self, values):
        """Add period means (runs, k, 3) in order."""
        lo = 0
        while lo < values.shape[1]:
            # Up to the next power of two of the count, where a size appears and one retires.
            hi = min(values.shape[1], lo + (1 << self.count.bit_length()) - self.count)
            segment = values[:, lo:hi]
            for m, level in self._levels.items():
                level[1], level[2] = _continue(level[0], level[1], level[2], m, segment)
            self._prefix = _sequential_sum(self._prefix, segment)
            self.count += hi - lo
            lo = hi
            if self.count >= 2 and self.count & (self.count - 1) == 0:
                self._levels.pop(self.count // 16, None)  # 16 m is a power of two as well
                self._levels[self.count] = [[self._prefix.copy()], None, 0]

    def means(self, m):
        """Return the complete cluster means of ``m`` periods each, (runs, k // m, 3)."""
        return np.stack(self._levels[m][0], axis=1) / m


def _sequential_sum(start, values):
    """Return ``start`` (runs, 3) or None plus values (runs, n, 3), added one by one in order."""
    if start is not None:
        values = np.concatenate([start[:, None], values], axis=1)
    return values.sum(axis=1)  # over a middle axis numpy adds in order, like a cluster's mean


def _continue(complete, open_sum, count, m, values):
    """Add values (runs, n, 3) to the clusters of ``m``; return the open cluster's sum, count."""
    lo = 0
    if count:
        lo = min(m - count, values.shape[1])
        open_sum, count = _sequential_sum(open_sum, values[:, :lo]), count + lo
        if count < m:
            return open_sum, count
        complete.append(open_sum)
    full = (values.shape[1] - lo) // m
    if full:
        sums = values[:, lo:lo + full * m].reshape(values.shape[0], full, m, 3).sum(axis=2)
        complete.extend(sums.transpose(1, 0, 2))
    rest = values[:, lo + full * m:]
    if rest.shape[1] == 0:
        return None, 0
    return _sequential_sum(None, rest), rest.shape[1]


class PeriodHistory:
    """
    The period means of one sensor triad, taken in interval by interval (runs, k, 3).

    Bounded memory for any record length: the record is kept as the cluster sums the Allan
    variance of :meth:`random_walk` needs (:class:`_ClusterSums`), not period by period.
    """

    def __init__(self):
        self._kept = _ClusterSums()
        self._queue = []  # [values (runs, k, 3), next index]
        self._period_s = None

    def add(self, mean_b, period_s, queued):
        """
        Add period means (runs, k, 3) over ``period_s`` [s] each.

        Period means (runs, k, 3) over ``period_s`` [s] each; ``queued``: wait for
        :meth:`commit`.
        """
        self._period_s = float(np.mean(period_s)) if np.size(period_s) else self._period_s
        if queued:
            self._queue.append([mean_b, 0])
        else:
            self._kept.add(mean_b)

    def commit(self, n, keep=None):
        """
        Take in the next ``n`` queued periods.

        ``keep`` (bool (n,)) False marks a period of motion: the body may have turned, so the
        record before it is no longer comparable and a new one starts after it (as at a gap).
        """
        done = 0
        while n > 0 and self._queue:
            values, j = self._queue[0]
            k = min(n, values.shape[1] - j)
            taken = values[:, j:j + k]
            if keep is not None and not keep[done:done + k].all():
                self._kept = _ClusterSums()
                taken = taken[:, np.flatnonzero(~keep[done:done + k])[-1] + 1:]
            self._kept.add(taken)
            self._queue[0][1] = j + k
            n -= k
            done += k
            if j + k == values.shape[1]:
                self._queue.pop(0)

    def restart(self):
        """Start a new continuous record after a gap (the old one is dropped)."""
        self._kept = _ClusterSums()
        self._queue = []

    def random_walk(self, q_white) -> np.ndarray:
        """
        Return the bias random walk per axis [unit/sqrt(s)] beyond the white noise.

        Bias random walk per axis [unit/sqrt(s)] explaining the excess over the white
        density ``q_white`` (3,) [unit^2 s]; zeros where there is no significant excess.
        """
        k = self._kept.count
        if k == 0 or self._period_s is None:
            return np.zeros(3)
        if k // 2 < MIN_CLUSTERS:
            return np.zeros(3)
        m = 2
        while k // (2 * m) >= MIN_CLUSTERS:
            m *= 2
        means = self._kept.means(m)
        d = np.diff(means, axis=1)
        terms = d.shape[0] * d.shape[1]
        avar = 0.5 * np.einsum('rni,rni->i', d, d) / terms
        dof = d.shape[0] * allan_edf(d.shape[1])  # runs are independent
        tau = m * self._period_s
        white = q_white / tau
        significant = avar > white * _upper_ratio(dof)
        return np.sqrt(np.where(significant, 3.0 * (avar - white) / tau, 0.0))

    @property
    def seconds(self) -> float:
        """Length of the record taken in [s]."""
        if self._period_s is None:
            return 0.0
        return self._period_s * self._kept.count

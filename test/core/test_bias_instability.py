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
"""The bias-instability check keeps cluster sums: bounded for any length, the same variance."""

import numpy as np
import pytest

from insalign_ros.core.noise import bias_instability


def direct_random_walk(y, period_s, q_white):
    """Return the random walk of the period means y (runs, k, 3) computed from all of them."""
    k = y.shape[1]
    m = 2
    while k // (2 * m) >= bias_instability.MIN_CLUSTERS:
        m *= 2
    clusters = k // m
    means = y[:, :clusters * m].reshape(y.shape[0], clusters, m, 3).mean(axis=2)
    d = np.diff(means, axis=1)
    avar = 0.5 * np.einsum('rni,rni->i', d, d) / (d.shape[0] * d.shape[1])
    dof = d.shape[0] * 2.0 * d.shape[1] ** 2 / (3.0 * d.shape[1] - 1.0)
    tau = m * period_s
    white = q_white / tau
    significant = avar > white * bias_instability._upper_ratio(dof)
    return np.sqrt(np.where(significant, 3.0 * (avar - white) / tau, 0.0))


@pytest.mark.parametrize('differences', [7, 14, 30])
def test_allan_edf_of_white_noise(differences):
    """Successive differences share a mean: 2 M^2 / (3 M - 1) dof, 9.56 for 14, not 14."""
    rng = np.random.default_rng(differences)
    sums = np.sum(np.diff(rng.standard_normal((40000, differences + 1)), axis=1) ** 2, axis=1)
    edf = 2.0 * sums.mean() ** 2 / sums.var()
    assert bias_instability.allan_edf(differences) == pytest.approx(edf, rel=0.03)
    assert bias_instability.allan_edf(differences) < 0.72 * differences


def test_cluster_sums_give_the_allan_variance_of_the_whole_record_to_the_bit():
    rng = np.random.default_rng(4)
    q_white = np.full(3, 1e-6)  # density [unit^2 s] of the white part, period 1 s
    k_rw = np.array([0.0, 2e-5, 1e-4])  # random walk per axis [unit/sqrt(s)]
    y = rng.normal(0.0, 1e-3, (2, 3000, 3)) + np.cumsum(
        rng.normal(0.0, 1.0, (2, 3000, 3)) * k_rw, axis=1)
    history = bias_instability.PeriodHistory()
    found = 0
    for lo in range(0, 3000, 61):  # chunks of 61 periods, queued and committed
        history.add(y[:, lo:lo + 61], np.ones(min(61, 3000 - lo)), queued=True)
        history.commit(61)
        direct = direct_random_walk(y[:, :lo + 61], 1.0, q_white)
        kept = history.random_walk(q_white)
        assert kept.tobytes() == direct.tobytes()
        found += int(kept[2] > 0)
    assert history.seconds == 3000.0
    assert found > 20  # the strong random walk is seen (the comparison is not all zeros)
    assert 0.7 * k_rw[2] < kept[2] < 1.4 * k_rw[2]
    assert kept[0] == 0.0


def test_a_motion_or_a_gap_starts_a_new_record():
    rng = np.random.default_rng(5)
    y = rng.normal(0.0, 1.0, (1, 400, 3))
    history = bias_instability.PeriodHistory()
    history.add(y[:, :300], np.ones(300), queued=True)
    keep = np.ones(300, dtype=bool)
    keep[99] = False  # a moving period: the record restarts after it
    history.commit(300, keep)
    assert history.seconds == 200.0
    q = np.full(3, 0.5)
    assert history.random_walk(q).tobytes() == direct_random_walk(y[:, 100:300], 1.0, q).tobytes()
    history.restart()
    assert history.seconds == 0.0 and not history.random_walk(q).any()


def test_the_kept_sums_stay_bounded_for_a_day_of_periods():
    history = bias_instability.PeriodHistory()
    values = np.zeros((1, 600, 3))
    for _ in range(144):  # 86 400 periods of 1 s
        history.add(values, np.ones(600), queued=False)
    sums = history._kept
    assert sums.count == 86400
    # The cluster sizes still needed: 8 m <= k < 16 m now, or later (m <= k).
    assert sorted(sums._levels) == [8192, 16384, 32768, 65536]
    assert sum(len(level[0]) for level in sums._levels.values()) <= 4 * 15

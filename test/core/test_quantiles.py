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
"""The chi-square and normal quantiles without scipy.stats are scipy.stats' to the bit."""

import numpy as np
import pytest
from scipy import stats

from insalign_ros.core.nav import quantiles

PROBABILITIES = (1e-5, 5e-4, 0.01, 0.16, 0.5, 0.84, 0.99, 0.9995, 1.0 - 1e-5)
DOFS = (1, 2, 3, 6, 29, 30, 31, 180, 3000, 123456)


@pytest.mark.parametrize('dof', DOFS)
def test_chi_square_quantiles_equal_scipy_stats(dof):
    p = np.array(PROBABILITIES)
    assert np.array_equal(quantiles.chi2_ppf(p, dof), stats.chi2.ppf(p, dof))
    assert np.array_equal(quantiles.chi2_isf(p, dof), stats.chi2.isf(p, dof))
    for one in PROBABILITIES:  # the scalar calls the modules make
        assert float(quantiles.chi2_ppf(one, dof)) == float(stats.chi2.ppf(one, dof))
        assert float(quantiles.chi2_isf(one, dof)) == float(stats.chi2.isf(one, dof))


def test_normal_quantiles_equal_scipy_stats():
    p = np.array(PROBABILITIES)
    assert np.array_equal(quantiles.norm_ppf(p), stats.norm.ppf(p))


def test_known_values():
    assert quantiles.chi2_ppf(0.95, 1) == pytest.approx(3.841458820694124, rel=1e-14)
    assert quantiles.chi2_isf(0.05, 3) == pytest.approx(7.814727903251178, rel=1e-14)
    assert quantiles.norm_ppf(0.975) == pytest.approx(1.959963984540054, rel=1e-14)

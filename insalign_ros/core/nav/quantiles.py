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
Chi-square and normal quantiles from ``scipy.special``, without importing ``scipy.stats``.

``scipy.stats`` costs about 0.5 s to import on this machine, more than the rest of
``insalign align``'s start-up; these are the very expressions its ``chi2.ppf``,
``chi2.isf`` and ``norm.ppf`` evaluate (scipy 1.17 ``_continuous_distns``), so the results
are bit-identical (pinned by ``test/core/test_quantiles.py``). The values a default alignment
asks for come from :mod:`~insalign_ros.core.nav.quantile_table` (scipy's, cached): only other
arguments import ``scipy.special`` (0.24 s), on first use.
"""

import numpy as np

from insalign_ros.core.nav import quantile_table


def _special():
    from scipy import special  # lazily: 0.24 s of start-up, see the module docstring
    return special


def _cached_ppf(p, dof):
    """Return the cached ``chi2.ppf(p, dof)`` (float) or None."""
    return quantile_table.CHI2_PPF.get((p, float(dof)))


def chi2_ppf(p, dof):
    """Return the ``p`` quantile of a chi-square with ``dof`` degrees of freedom."""
    if np.ndim(p) == 0 and np.ndim(dof) == 0:
        cached = _cached_ppf(float(p), dof)
        if cached is not None:
            return np.float64(cached)
    elif np.ndim(p) == 1 and np.ndim(dof) == 0:
        cached = [_cached_ppf(float(q), dof) for q in p]
        if None not in cached:
            return np.array(cached)
    return 2.0 * _special().gammaincinv(dof / 2, p)


def chi2_isf(p, dof):
    """Return the value a chi-square with ``dof`` degrees of freedom exceeds with chance ``p``."""
    if np.ndim(p) == 0 and np.ndim(dof) == 0:
        cached = quantile_table.CHI2_ISF.get((float(p), dof))
        if cached is not None:
            return np.float64(cached)
    return _special().chdtri(dof, p)


def norm_ppf(p):
    """Return the ``p`` quantile of the standard normal distribution."""
    if np.ndim(p) == 0:
        cached = quantile_table.NORM_PPF.get(float(p))
        if cached is not None:
            return np.float64(cached)
    return _special().ndtri(p)

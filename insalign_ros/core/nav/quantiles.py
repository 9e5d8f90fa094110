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
are bit-identical (pinned by ``test/core/test_quantiles.py``).
"""

from scipy import special


def chi2_ppf(p, dof):
    """Return the ``p`` quantile of a chi-square with ``dof`` degrees of freedom."""
    return 2.0 * special.gammaincinv(dof / 2, p)


def chi2_isf(p, dof):
    """Return the value a chi-square with ``dof`` degrees of freedom exceeds with chance ``p``."""
    return special.chdtri(dof, p)


def norm_ppf(p):
    """Return the ``p`` quantile of the standard normal distribution."""
    return special.ndtri(p)

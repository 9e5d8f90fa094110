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
Without a heading, no update splits the tilt from a horizontal accelerometer bias.

At rest the ZUPT sees ``g phi_E + (C_nb B)_N`` and ``-g phi_N + (C_nb B)_E`` (eq. 22-26); the
other combinations, along the null vectors of :func:`null_vectors`, are separable only through
the Earth-rate couplings and the body's turns. Those need gyros that resolve Earth rate: with
an offset removed they cannot (heading unknown for the record), and whatever the filter reads
there is its gyro drift (ADIS16405 over 2.78 h: the estimate walked along them to 3.2 deg of
roll against the accelerometers' 0.13, with a 0.91-deg sigma). So for those runs
(``FineAlignmentFilter.earth_rate_blind``), while the heading is unknown, the gain of every
update is mapped (:func:`gain_map`) so that it never moves the horizontal (NED) projection of
the accelerometer bias estimate: what the ZUPT sees goes to the tilt, which then follows the
accelerometers, and the Joseph form keeps the covariance that of this estimate (the tilt sigma
carries the bias prior and its walk, nothing learnt along the null vectors). A heading that is
only not resolved yet (a good gyro, the heading seed to come) keeps the optimal gain.
"""

import numpy as np

from insalign_ros.core.nav import error_model

_PAIRS = ((0, 4, -1.0), (1, 3, 1.0))
"""(NED axis of the bias projection, index of the tilt state, sign of its 1/g part)."""


def null_vectors(C_nb, g, n_states):
    """
    Return the rest null vectors ``u`` and their bias selectors ``w``, each (2, runs, n).

    ``u``: a horizontal (NED axis N or E) accelerometer bias of 1 m/s^2 and the tilt that hides
    it from the ZUPT; ``w . x`` reads that bias projection from a state ``x``. ``C_nb`` (runs,
    3, 3) FRD -> NED, ``g`` [m/s^2], ``n_states`` the filter's state count (clones included).
    """
    runs = C_nb.shape[0]
    u = np.zeros((2, runs, n_states))
    w = np.zeros((2, runs, n_states))
    for k, (axis, phi, sign) in enumerate(_PAIRS):
        u[k, :, error_model.BA] = C_nb[:, axis, :]
        w[k, :, error_model.BA] = C_nb[:, axis, :]
        u[k, :, phi] = sign / g
    return u, w


def gain_map(C_nb, g, n_states, runs):
    """
    Return ``M`` (runs, n, n): the gain ``M K`` moves no horizontal bias projection.

    Only in ``runs`` (bool (runs,)): the others keep their gain (identity).
    """
    u, w = null_vectors(C_nb, g, n_states)
    u = u * np.asarray(runs, dtype=float)[None, :, None]
    return np.eye(n_states) - np.einsum('kri,krj->rij', u, w)

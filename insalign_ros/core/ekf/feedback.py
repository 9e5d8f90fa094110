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
Apply the closed loop's attitude feedback to the filter's attitudes.

The estimate takes the whole attitude correction, the linearization attitude its tilt part
only (a heading correction must not read as a turn of the body, see
:class:`~insalign_ros.core.ekf.fine_filter.FineAlignmentFilter`); both DCM stacks are kept
orthonormal against round-off.
"""

import numpy as np

from insalign_ros.core.nav import dcm, rotvec

ORTHONORMALIZE_STEPS = 100
"""Feedbacks between two re-orthonormalizations of the DCMs."""


def correct_attitudes(phi, C_nb, C_lin):
    """
    Return ``C_nb`` corrected by ``phi`` and ``C_lin`` by its tilt part.

    ``phi`` (runs, 3) [rad] is the attitude error estimate, ``C_nb`` and ``C_lin`` the
    estimate's and the linearization's DCM stacks (runs, 3, 3).
    """
    runs = phi.shape[0]
    if runs == 1:  # scipy's algorithm on floats: the same bits, a tenth of the time
        p = phi[0].tolist()
        C_phi = np.array(rotvec.rotvec_to_dcm(*p))
        C_tilt = np.array(rotvec.rotvec_to_dcm(p[0], p[1], 0.0))
        return C_phi.dot(C_nb[0])[None], C_tilt.dot(C_lin[0])[None]
    else:
        tilt = phi.copy()
        tilt[:, 2] = 0.0
        both = dcm.from_rotvec(np.concatenate([phi, tilt]))
        C_phi, C_tilt = both[:runs], both[runs:]
    return C_phi @ C_nb, C_tilt @ C_lin


def correct_one(x, v_n, C_nb, C_lin):
    """
    One run's velocity and attitude feedback on floats (the batched path's bits).

    ``x`` (n,) the error state (velocity [m/s], then attitude [rad] errors), ``v_n`` (3,) NED
    [m/s], ``C_nb`` and ``C_lin`` (3, 3). Returns the corrected ``v_n`` (1, 3), ``C_nb`` and
    ``C_lin`` (1, 3, 3).
    """
    dv0, dv1, dv2, p0, p1, p2 = x[:6].tolist()
    v0, v1, v2 = v_n.tolist()
    C_phi = np.array(rotvec.rotvec_to_dcm(p0, p1, p2))
    C_tilt = np.array(rotvec.rotvec_to_dcm(p0, p1, 0.0))
    return (np.array([[v0 - dv0, v1 - dv1, v2 - dv2]]), C_phi.dot(C_nb)[None],
            C_tilt.dot(C_lin)[None])


def orthonormalize(C):
    """Return the nearest rotation matrices of a DCM stack (runs, 3, 3)."""
    return dcm.orthonormalize(C)

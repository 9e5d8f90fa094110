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
The linear error model of the paper (eq. 19-26, 31-32), generalized to any attitude.

State order (eq. 20): ``dV_N dV_E dV_D phi_N phi_E phi_D`` followed by the accelerometer bias
and gyro drift. The paper writes the biases in NED (``B_N..``, ``D_N..``); the filter keeps them
in the body frame (FRD), so that they stay constant when the attitude estimate changes, and
the paper's model is the level, north-facing special case (``C_nb = I``).

With the psi-angle error convention of :mod:`insalign_ros.core` the velocity error obeys
``dV' = [f_n x] phi - 2 [omega_ie x] dV + C_nb B_b`` and the attitude error
``phi' = -[omega_ie x] phi + F21 dV - C_nb D_b``; at rest ``f_n = (0, 0, -g)`` and these are
eq. 9-14 term by term (``F12 = [f_n x]`` is eq. 24, ``F22 = F11 / 2`` is eq. 26).
"""

import numpy as np

from insalign_ros.core.nav import earth

N_STATES = 12
"""The paper's 12 error states."""
DV = slice(0, 3)
PHI = slice(3, 6)
BA = slice(6, 9)
BG = slice(9, 12)
PHI_D = 5
"""Index of the heading error phi_D."""
STATE_NAMES = ('dV_N', 'dV_E', 'dV_D', 'phi_N', 'phi_E', 'phi_D',
               'B_N', 'B_E', 'B_D', 'D_N', 'D_E', 'D_D')
"""State names of eq. 20 (bias names are the paper's n-frame ones)."""


def skew(v):
    """Cross-product matrix ``[v x]``, shape (..., 3, 3)."""
    v = np.asarray(v, dtype=float)
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def system_matrix(C_nb, f_n, latitude_rad, height_m=0.0):
    """
    Continuous-time error dynamics F (eq. 22), shape (..., 12, 12).

    Parameters
    ----------
    C_nb : ndarray, shape (..., 3, 3)
        Estimated attitude, FRD -> NED.
    f_n : ndarray, shape (..., 3)
        Specific force in NED [m/s^2] (``(0, 0, -g)`` at rest).
    latitude_rad : float
        Geodetic latitude [rad].
    height_m : float
        Height above the ellipsoid [m].

    """
    C_nb = np.asarray(C_nb, dtype=float)
    lead = np.broadcast_shapes(C_nb.shape[:-2], np.shape(f_n)[:-1])
    r_n, r_e = earth.radii_of_curvature(latitude_rad)
    omega_ie_n = earth.omega_ie_n(latitude_rad)
    F = np.zeros(lead + (N_STATES, N_STATES))
    F[..., DV, DV] = -2.0 * skew(omega_ie_n)                       # F11, eq. 23
    F[..., DV, PHI] = skew(f_n)                                     # F12, eq. 24
    F[..., DV, BA] = C_nb                                           # B = C_nb dfb, eq. 16
    F[..., PHI, DV] = np.array([[0.0, 1.0 / (r_e + height_m), 0.0],  # F21, eq. 25
                                [-1.0 / (r_n + height_m), 0.0, 0.0],
                                [0.0, -np.tan(latitude_rad) / (r_e + height_m), 0.0]])
    F[..., PHI, PHI] = -skew(omega_ie_n)                            # F22 = F11 / 2, eq. 26
    F[..., PHI, BG] = -C_nb                                         # D = C_nb dwb, eq. 17
    return F


def process_noise_density(accel_vrw, gyro_arw, accel_bias_rw=0.0, gyro_bias_rw=0.0):
    """
    Continuous process-noise density Qc (eq. 21, 33), shape (12, 12).

    ``accel_vrw`` [m/s/sqrt(s)] drives the velocity errors and ``gyro_arw`` [rad/sqrt(s)] the
    attitude errors; both are isotropic, so the body-to-NED rotation leaves them unchanged.
    Bias random walks [unit/sqrt(s)] are zero for the paper's random constants (eq. 18).
    """
    return np.diag(np.repeat([accel_vrw ** 2, gyro_arw ** 2,
                              accel_bias_rw ** 2, gyro_bias_rw ** 2], 3))


def zupt_matrix():
    """ZUPT measurement matrix (eq. 31), shape (3, 12)."""
    H = np.zeros((3, N_STATES))
    H[:, DV] = np.eye(3)
    return H


def heading_jacobian(C_nb):
    """
    Row of H for the heading measurement (eq. 32) for any tilt, shape (..., 3).

    Heading ``psi = atan2(C[1,0], C[0,0])``; with ``C_est = (I - [phi x]) C_true`` its error is
    ``d psi = H_psi . phi``. Level, this is ``(0, 0, -1)``: the paper's eq. 32 writes +1, the
    sign of its own phi convention; the covariance is the same either way.
    """
    C = np.asarray(C_nb, dtype=float)
    c00, c10, c20 = C[..., 0, 0], C[..., 1, 0], C[..., 2, 0]
    scale = c20 / (c00 ** 2 + c10 ** 2)
    h = np.empty(C.shape[:-2] + (3,))
    h[..., 0] = c00 * scale
    h[..., 1] = c10 * scale
    h[..., 2] = -1.0
    return h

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
Stack the fine filter's measurement rows: ZUPT (eq. 28, 31) and heading (eq. 29, 32).

:class:`ZuptRows` holds the ZUPT's H and R for ``runs`` alignments, stacks them with the
heading reference's row while heading aiding is on, and computes the NIS of the ZUPT part
alone for the motion gate.
"""

import numpy as np

from insalign_ros.core.ekf import N_STATES, single_run
from insalign_ros.core.nav import error_model


class ZuptRows:
    """The ZUPT measurement (H, R) of ``runs`` alignments and its stacking with the heading."""

    def __init__(self, runs, zupt_sigma_mps):
        self.runs = runs
        self.H = np.zeros((3, N_STATES))
        """ZUPT rows (3, N_STATES): the velocity error states."""
        self.H[:, error_model.DV] = np.eye(3)
        self.R = np.eye(3) * zupt_sigma_mps ** 2
        """ZUPT noise covariance (3, 3) [m^2/s^2]."""
        self._H_runs = np.broadcast_to(self.H, (runs, 3, N_STATES))
        self._R_stacked = None  # ZUPT and heading R (4, 4), while the reference keeps its sigma

    def stack(self, x, velocity_n, heading_rows=None):
        """
        Return the stacked H, R and innovations of ZUPT and, if given, heading.

        ``heading_rows`` is the heading reference's ``(H_psi, R_psi, nu_psi)``; None without
        heading aiding (the ZUPT alone).
        """
        x_dv = x[:, error_model.DV]
        innovation = velocity_n - x_dv
        if heading_rows is None:
            return self.H, self.R, innovation
        H_psi, R_psi, nu_psi = heading_rows
        H = np.concatenate([self._H_runs, H_psi], axis=1)
        R = self._R_stacked
        if R is None or R[3, 3] != R_psi[0, 0]:  # the reference's variance is fixed mostly
            R = self._R_stacked = np.zeros((4, 4))
            R[:3, :3] = self.R
            R[3:, 3:] = R_psi
        return H, R, np.concatenate([innovation, nu_psi], axis=1)

    def stack_one(self, H_psi, R_psi):
        """
        One run's stacked ZUPT and heading H (4, N_STATES) and R (4, 4).

        ``H_psi`` (1, N_STATES) and ``R_psi`` [rad^2] (a float) are the heading row and its
        variance; the same blocks as :meth:`stack`.
        """
        H = np.empty((4, N_STATES))
        H[:3] = self.H
        H[3:] = H_psi
        R = self._R_stacked
        if R is None or R[3, 3] != R_psi:
            R = self._R_stacked = np.zeros((4, 4))
            R[:3, :3] = self.R
            R[3, 3] = R_psi
        return H, R

    def gate_nis(self, P, innovation, nis, rows):
        """
        Return the NIS of the ZUPT part of an update, shape (runs,).

        Without other aiding (``rows`` == 3) that is the update's own ``nis``; otherwise it
        is computed from the prior ``P`` and the first three ``innovation`` components.
        """
        if rows > 3 and self.runs == 1:
            return np.array([single_run.zupt_nis(
                (P[0, :3, :3] + self.R).tolist(), innovation[0, :3].tolist())])
        if rows > 3:
            zupt_S_inv = np.linalg.inv(P[:, :3, :3] + self.R)
            return np.einsum('ri,rij,rj->r', innovation[:, :3], zupt_S_inv,
                             innovation[:, :3])
        return nis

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
Heading-reference aiding of the fine filter: the reference state, set/replace/clear, reset.

A mixin of :class:`~insalign_ros.core.ekf.fine_filter.FineAlignmentFilter` (it works on the
filter's ``x``, ``P``, ``C_nb`` and ``config``); the heading measurement rows themselves are
built with the ZUPT's in the filter step.
"""

import numpy as np
from scipy.spatial.transform import Rotation

from insalign_ros.core.config import HEADING_MODELS
from insalign_ros.core.ekf import HEADING_REF, N_STATES
from insalign_ros.core.nav import error_model, frames

_PHI_D = error_model.PHI_D


class HeadingAiding:
    """Known-heading aiding (case 2) of the fine filter."""

    def set_heading(self, heading_rad, sigma_rad, model=None):
        """
        Start (or replace) heading aiding with a reference heading [rad] and its sigma.

        Returns the runs whose INS heading was re-initialized to the reference because it
        was unknown or outside the linear range (more than 3 sigma off or over 5 deg).
        """
        model = self.config.heading_model if model is None else model
        if model not in HEADING_MODELS:
            raise ValueError(f'`model` must be one of {HEADING_MODELS}, got {model!r}')
        heading_rad = np.broadcast_to(np.asarray(heading_rad, dtype=float), (self.runs,))
        sigma = float(sigma_rad)
        self._drop_reference_state()
        innovation = frames.wrap_to_pi(self.heading_rad - heading_rad)
        P_psi = self.heading_variance()
        reset = (~np.isfinite(P_psi) | (np.abs(innovation) > 3.0 * np.sqrt(P_psi + sigma ** 2))
                 | (np.abs(innovation) > np.radians(5.0)))
        if not self.heading_known:
            reset[:] = True
        if np.any(reset):
            self._reset_heading(reset, innovation, sigma, model)
        if model == 'constant':
            self.P[~reset, HEADING_REF, HEADING_REF] = sigma ** 2
        self.heading_ref_rad = heading_rad.copy()
        self.heading_sigma_rad = sigma
        self.heading_model = model
        self.heading_known = True
        return reset

    def update_reference(self, heading_rad, sigma_rad=None):
        """
        Apply a new reading of the same heading source [rad].

        Only the measured value (and optionally its sigma) changes; a ``constant``-model reference
        error state is kept.
        """
        if self.heading_ref_rad is None:
            raise ValueError('no heading reference is set: call set_heading first')
        self.heading_ref_rad = np.broadcast_to(np.asarray(heading_rad, dtype=float),
                                               (self.runs,)).copy()
        if sigma_rad is not None:
            self.heading_sigma_rad = float(sigma_rad)

    def clear_heading(self):
        """Stop heading aiding (the heading estimate and its covariance stay)."""
        self._drop_reference_state()
        self.heading_ref_rad = None
        self.heading_sigma_rad = None
        self.heading_model = None

    def _drop_reference_state(self):
        # Marginalizing a state: delete its row and column; the other states are unchanged.
        self.x[:, HEADING_REF] = 0.0
        self.P[:, HEADING_REF, :] = 0.0
        self.P[:, :, HEADING_REF] = 0.0

    def _freeze_heading(self):
        self.x[:, _PHI_D] = 0.0
        self.P[:, _PHI_D, :] = 0.0
        self.P[:, :, _PHI_D] = 0.0

    def _reset_heading(self, runs, innovation, sigma, model):
        """
        Rotate the INS about down so its heading equals the reference (selected runs).

        The velocity and attitude errors live on the INS's own NED axes, which turn with it:
        they and their covariance rotate too (``T P T^T``), so the learnt tilt/accelerometer-
        bias correlation (``g phi_E + (C_nb B)_N`` is what ZUPTs see) stays consistent.
        """
        rotvec = np.zeros((self.runs, 3))
        rotvec[runs, 2] = -innovation[runs]
        C_turn = Rotation.from_rotvec(rotvec).as_matrix()
        self.C_nb = C_turn @ self.C_nb
        T = np.broadcast_to(np.eye(N_STATES), self.P.shape).copy()
        T[:, error_model.DV, error_model.DV] = C_turn
        T[:, error_model.PHI, error_model.PHI] = C_turn
        self.P = T @ self.P @ np.swapaxes(T, -1, -2)
        self.x = (T @ self.x[..., None])[..., 0]
        self.v_n = (C_turn @ self.v_n[..., None])[..., 0]
        sel = np.flatnonzero(runs)
        self.P[sel, _PHI_D, :] = 0.0
        self.P[sel, :, _PHI_D] = 0.0
        self.P[sel, _PHI_D, _PHI_D] = sigma ** 2
        self.x[sel, _PHI_D] = 0.0
        if model == 'constant':
            # The INS heading now carries the reference's own error: fully correlated, so that
            # H_psi phi + b has (almost) no variance right after the reset.
            h_d = error_model.heading_jacobian(self.C_nb[sel])[:, 2]
            self.P[sel, HEADING_REF, HEADING_REF] = sigma ** 2
            self.P[sel, _PHI_D, HEADING_REF] = -h_d * sigma ** 2
            self.P[sel, HEADING_REF, _PHI_D] = -h_d * sigma ** 2

    def heading_variance(self):
        """Variance of the INS heading error [rad^2], shape (runs,); inf when unknown."""
        if not self.heading_known:
            return np.full(self.runs, np.inf)
        h = error_model.heading_jacobian(self.C_nb)
        P_phi = self.P[:, error_model.PHI, error_model.PHI]
        return np.einsum('ri,rij,rj->r', h, P_phi, h)

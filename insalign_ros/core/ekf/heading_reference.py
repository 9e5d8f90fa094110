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
The heading reference of the fine filter (case 2): the reference and its measurement row.

:class:`HeadingReference` owns what a heading source says (the reading per run, its sigma, its
error model) and turns it into a measurement row of the filter (eq. 29, 32), the way a pyins
``Measurement`` returns its ``H``, ``R`` and innovation. What a new reference does to the INS
itself (turning it about down to the reference, dropping or freezing heading states) are
functions on the filter's explicit state arrays, so that nothing here reaches into the filter.

The state is the fine filter's (:mod:`insalign_ros.core.ekf`): ``x`` (runs, N_STATES),
``P`` (runs, N_STATES, N_STATES), ``C_nb`` FRD -> NED (runs, 3, 3), ``v_n`` NED [m/s] (runs, 3).
"""

import math

import numpy as np

from insalign_ros.core.config import HEADING_MODELS
from insalign_ros.core.ekf import HEADING_REF, N_STATES, single_run
from insalign_ros.core.nav import dcm, error_model, frames

_PHI_D = error_model.PHI_D
_LINEAR_RANGE_RAD = np.radians(5.0)


class HeadingReference:
    """A heading source: its reading per run [rad], its sigma [rad] and its error model."""

    def __init__(self, heading_rad, sigma_rad, model, white_fraction):
        """
        Hold a reference of ``model`` (one of ``HEADING_MODELS``).

        ``heading_rad`` (runs,) is the measured heading, ``sigma_rad`` its 1-sigma error;
        ``white_fraction`` is the share of that sigma that is fresh at every update when the
        error is ``constant`` (the rest is the reference-error state ``HEADING_REF``).
        """
        if model not in HEADING_MODELS:
            raise ValueError(f'`model` must be one of {HEADING_MODELS}, got {model!r}')
        self.heading_rad = np.array(heading_rad, dtype=float)
        self.sigma_rad = float(sigma_rad)
        self.model = model
        self.white_fraction = float(white_fraction)

    def replace(self, heading_rad, sigma_rad=None):
        """Take a new reading of the same source [rad] (and optionally a new sigma)."""
        self.heading_rad = np.broadcast_to(np.asarray(heading_rad, dtype=float),
                                           self.heading_rad.shape).copy()
        if sigma_rad is not None:
            self.sigma_rad = float(sigma_rad)

    @property
    def variance(self) -> float:
        """Noise variance of one reading in the update [rad^2]."""
        if self.model == 'constant':
            return (self.white_fraction * self.sigma_rad) ** 2
        return self.sigma_rad ** 2

    def rows(self, x, C_nb, heading_ins_rad):
        """
        Return the measurement row: ``H`` (runs, 1, N_STATES), ``R`` (1, 1), innovation (runs, 1).

        ``H`` is the heading Jacobian of the INS attitude ``C_nb`` (eq. 32 for any tilt) plus
        1 on ``HEADING_REF`` for a ``constant`` reference; the innovation is the INS heading
        ``heading_ins_rad`` (runs,) less the reading and the predicted error ``H x``, wrapped.
        """
        runs = x.shape[0]
        H = np.zeros((runs, 1, N_STATES))
        H[:, 0, error_model.PHI] = error_model.heading_jacobian(C_nb)
        if self.model == 'constant':
            H[:, 0, HEADING_REF] = 1.0
        predicted = np.einsum('ri,ri->r', H[:, 0], x)
        innovation = frames.wrap_to_pi(heading_ins_rad - self.heading_rad - predicted)
        return H, np.array([[self.variance]]), innovation[:, None]

    def row_one(self, x, C_nb, heading_ins_rad):
        """
        :meth:`rows` of one run: ``H`` (1, N_STATES), the variance and the innovation (floats).

        The heading Jacobian and the wrap on floats (bit for bit numpy's element-wise
        operations), the predicted error ``H x`` by the same ``einsum`` on the same operands.
        """
        H = np.zeros((1, N_STATES))
        H[0, 3], H[0, 4], H[0, 5] = single_run.heading_jacobian(C_nb[0].tolist())
        if self.model == 'constant':
            H[0, HEADING_REF] = 1.0
        predicted = np.einsum('ri,ri->r', H, x)
        error = float(heading_ins_rad[0]) - float(self.heading_rad[0]) - float(predicted[0])
        return H, self.variance, (error + math.pi) % (2.0 * math.pi) - math.pi


def needs_reset(innovation_rad, heading_variance, sigma_rad):
    """
    Return the runs whose INS heading must be re-initialized to a new reference.

    Those whose heading is unknown (``heading_variance`` inf) or whose ``innovation_rad``
    (INS less reference, (runs,)) is outside the linear range: more than 3 sigma of the sum of
    both variances or more than 5 deg.
    """
    magnitude = np.abs(innovation_rad)
    return (~np.isfinite(heading_variance)
            | (magnitude > 3.0 * np.sqrt(heading_variance + sigma_rad ** 2))
            | (magnitude > _LINEAR_RANGE_RAD))


def heading_variance(C_nb, P):
    """Variance of the INS heading error [rad^2], shape (runs,) (the heading must be known)."""
    h = error_model.heading_jacobian(C_nb)
    P_phi = P[:, error_model.PHI, error_model.PHI]
    return np.einsum('ri,rij,rj->r', h, P_phi, h)


def drop_reference_state(x, P):
    """Marginalize the reference-error state in place: zero its entries, keep the others."""
    x[:, HEADING_REF] = 0.0
    P[:, HEADING_REF, :] = 0.0
    P[:, :, HEADING_REF] = 0.0


def freeze_heading(x, P):
    """Freeze the heading error in place (no information: its row and column are zero)."""
    x[:, _PHI_D] = 0.0
    P[:, _PHI_D, :] = 0.0
    P[:, :, _PHI_D] = 0.0


def reset_heading(C_nb, v_n, x, P, runs, innovation_rad, sigma_rad, model):
    """
    Turn the INS of ``runs`` (bool (runs,)) about down so that its heading is the reference.

    ``innovation_rad`` (runs,) is the INS heading less the reference. The velocity and attitude
    errors live on the INS's own NED axes, which turn with it: they and their covariance rotate
    too (``T P T^T``), so the learnt tilt/accelerometer-bias correlation (``g phi_E + (C_nb
    B)_N`` is what ZUPTs see) stays consistent. The heading error of those runs becomes the
    reference's, ``sigma_rad``; with a ``constant`` reference it is fully correlated with the
    reference-error state. Returns new ``C_nb, v_n, x, P``.
    """
    n_runs = C_nb.shape[0]
    rotvec = np.zeros((n_runs, 3))
    rotvec[runs, 2] = -innovation_rad[runs]
    C_turn = dcm.from_rotvec(rotvec)
    C_nb = C_turn @ C_nb
    T = np.broadcast_to(np.eye(N_STATES), P.shape).copy()
    T[:, error_model.DV, error_model.DV] = C_turn
    T[:, error_model.PHI, error_model.PHI] = C_turn
    P = T @ P @ np.swapaxes(T, -1, -2)
    x = (T @ x[..., None])[..., 0]
    v_n = (C_turn @ v_n[..., None])[..., 0]
    sel = np.flatnonzero(runs)
    variance = sigma_rad ** 2
    P[sel, _PHI_D, :] = 0.0
    P[sel, :, _PHI_D] = 0.0
    P[sel, _PHI_D, _PHI_D] = variance
    x[sel, _PHI_D] = 0.0
    if model == 'constant':
        # The INS heading now carries the reference's own error: fully correlated, so that
        # H_psi phi + b has (almost) no variance right after the reset.
        h_d = error_model.heading_jacobian(C_nb[sel])[:, 2]
        P[sel, HEADING_REF, HEADING_REF] = variance
        P[sel, _PHI_D, HEADING_REF] = -h_d * variance
        P[sel, HEADING_REF, _PHI_D] = -h_d * variance
    return C_nb, v_n, x, P

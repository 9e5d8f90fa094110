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
A snapshot of the alignment after one filter step, with derived angles and sigmas.

Derived quantities (Euler angles, their sigmas) are computed on first access only, so that
offline alignment of long records pays for them only where they are used.
"""

import functools

import numpy as np

from insalign_ros.core.alignment.phase import Phase
from insalign_ros.core.nav import error_model, frames


# The names the aligner and its tests use.
PHASE_WAITING_FOR_DATA = Phase.WAITING_FOR_DATA
PHASE_COARSE = Phase.COARSE
PHASE_FINE = Phase.FINE
PHASE_ALIGNED = Phase.ALIGNED

UNKNOWN_HEADING_SD = np.pi
"""Heading sigma reported while heading is unknown [rad]."""


class Solution:
    """Alignment state at stamp ``t_ns``; arrays carry a leading runs axis."""

    def __init__(self, *, t_ns, phase, C_nb, P, accel_bias_b, gyro_bias_b, velocity_n,
                 nis, nis_dof, stationary, heading_known, heading_aided, elapsed_s,
                 samples, rejected, message='', moving=False, motion_events=0,
                 motion_s=0.0, at_rest=None, zupt_applied=None, zero_rate_active=None,
                 zero_rate_variance=None, noise=None):
        self.t_ns = int(t_ns)
        self.phase = int(phase)
        self.C_nb = C_nb
        """Attitude DCM FRD -> NED, shape (runs, 3, 3)."""
        self.P = P
        """Error-state covariance, shape (runs, 13, 13); units of the states."""
        self.accel_bias_b = accel_bias_b
        """Accelerometer bias estimate, FRD [m/s^2], shape (runs, 3)."""
        self.gyro_bias_b = gyro_bias_b
        """Gyro drift estimate, FRD [rad/s], shape (runs, 3)."""
        self.velocity_n = velocity_n
        """INS velocity before the last ZUPT, NED [m/s], shape (runs, 3)."""
        self.nis = nis
        self.nis_dof = int(nis_dof)
        self.stationary = bool(stationary)
        self.heading_known = bool(heading_known)
        self.heading_aided = bool(heading_aided)
        self.elapsed_s = float(elapsed_s)
        self.samples = int(samples)
        self.rejected = int(rejected)
        self.message = message
        self.moving = bool(moving)
        """True while a motion event runs (detector or ZUPT gate): the filter coasts."""
        self.motion_events = int(motion_events)
        """Motion events since start-up."""
        self.motion_s = float(motion_s)
        """Duration of the running motion event [s] (0 at rest)."""
        self._turn_advice = None  # a TurnAdvice, None, or a callable giving one on demand
        self.at_rest = at_rest
        """The stationarity detector's decision on the interval, bool (runs,); None when the
        detector is off."""
        self.zupt_applied = zupt_applied
        """Runs whose ZUPT was applied in the interval, bool (runs,)."""
        self.zero_rate_active = zero_rate_active
        """Runs whose last step had the zero-angular-rate update, shape (runs,) (or None)."""
        self.zero_rate_variance = zero_rate_variance
        """Noise variance of that update per run and NED axis [rad^2 per filter interval],
        shape (runs, 3): inf while off or not identified (or None)."""
        self.noise = noise
        """What the noise model is (identified or given), its assumptions, the consistency
        monitor and warnings: a dict of NoiseSupervisor.summary(), or None."""

    @property
    def turn_advice(self):
        """
        Return what turning in place would buy the heading (``turn_advice.TurnAdvice``).

        Set when the heading is limited by the gyro bias; None otherwise (and in batched runs).
        Computed on first access (``TurnAdvisor.deferred``).
        """
        if callable(self._turn_advice):
            self._turn_advice = self._turn_advice()
        return self._turn_advice

    @turn_advice.setter
    def turn_advice(self, value):
        self._turn_advice = value

    @functools.cached_property
    def rot_nb(self):
        """Attitude FRD -> NED (a ``Rotation`` stack over runs)."""
        from scipy.spatial.transform import Rotation  # lazily: 0.2 s of start-up
        return Rotation.from_matrix(self.C_nb)

    @functools.cached_property
    def rph(self):
        """Roll, pitch, heading [rad], heading in [0, 2 pi), shape (runs, 3)."""
        return np.stack(frames.rph_from_C_nb(self.C_nb), axis=-1)

    @functools.cached_property
    def phi_cov_n(self):
        """Attitude-error covariance about NED axes [rad^2], shape (runs, 3, 3)."""
        return self.P[:, error_model.PHI, error_model.PHI]

    @functools.cached_property
    def rph_cov(self):
        """
        Covariance of roll, pitch, heading [rad^2], shape (runs, 3, 3).

        First order: with ``rot_true = Rotation.from_rotvec(phi) * rot_est`` and
        ``C = Rz(heading) Ry(pitch) Rx(roll)``, a small rotation about NED axes is
        ``phi = M d(roll, pitch, heading)`` with ``M = [Rz Ry e_x, Rz e_y, e_z]``, so the
        Euler-angle covariance is ``M^-1 P_phi M^-T``.
        """
        roll, pitch, heading = np.moveaxis(self.rph, -1, 0)
        M = np.zeros(roll.shape + (3, 3))
        M[..., 0, 0] = np.cos(heading) * np.cos(pitch)
        M[..., 1, 0] = np.sin(heading) * np.cos(pitch)
        M[..., 2, 0] = -np.sin(pitch)
        M[..., 0, 1] = -np.sin(heading)
        M[..., 1, 1] = np.cos(heading)
        M[..., 2, 2] = 1.0
        J = np.linalg.inv(M)
        return J @ self.phi_cov_n @ np.swapaxes(J, -1, -2)

    @functools.cached_property
    def rph_sd(self):
        """1-sigma of roll, pitch, heading [rad], shape (runs, 3); heading pi when unknown."""
        sd = np.sqrt(np.clip(np.diagonal(self.rph_cov, axis1=-2, axis2=-1), 0.0, None))
        if not self.heading_known:
            sd = sd.copy()
            sd[:, 2] = UNKNOWN_HEADING_SD
        return sd

    @functools.cached_property
    def accel_bias_sd_b(self):
        """1-sigma of the accelerometer bias estimate, FRD [m/s^2], shape (runs, 3)."""
        return np.sqrt(np.diagonal(self.P[:, error_model.BA, error_model.BA], 0, -2, -1))

    @functools.cached_property
    def gyro_bias_sd_b(self):
        """1-sigma of the gyro drift estimate, FRD [rad/s], shape (runs, 3)."""
        return np.sqrt(np.diagonal(self.P[:, error_model.BG, error_model.BG], 0, -2, -1))

    @functools.cached_property
    def zero_rate_sigma_rad(self):
        """Noise of the zero-rate update [rad per interval], RMS over NED axes, (runs,)."""
        if self.zero_rate_variance is None:
            return np.full(self.C_nb.shape[0], np.inf)
        return np.sqrt(np.mean(self.zero_rate_variance, axis=-1))

    @property
    def phase_name(self) -> str:
        """Phase as a word."""
        return Phase(self.phase).word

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
Noise adaptation of the fine filter: new white noise, bias noise and priors, inflation.

A mixin of :class:`~insalign_ros.core.ekf.fine_filter.FineAlignmentFilter`, the methods noise
auto (:mod:`insalign_ros.core.noise.supervisor`) and the consistency monitor
(:mod:`insalign_ros.core.noise.nis_monitor`) call on the running filter.
"""

import math

import numpy as np

from insalign_ros.core.ekf import N_STATES
from insalign_ros.core.nav import earth, error_model

_PHI_D = error_model.PHI_D


class NoiseAdaptation:
    """Changing the filter's noise model while it runs."""

    def set_white_noise(self, accel_vrw, gyro_arw):
        """
        Use new white-noise densities from the next step on.

        Use new white-noise densities (VRW [m/s/sqrt(s)], ARW [rad/sqrt(s)]) from the next
        step on; any inflation applied by :meth:`inflate_noise` is kept on top.
        """
        scale = self._noise_inflation
        self._Qc[:3, :3] = np.eye(3) * accel_vrw ** 2 * scale
        self._Qc[3:6, 3:6] = np.eye(3) * gyro_arw ** 2 * scale
        self._cache = None

    def set_bias_noise(self, accel_bias_rw, gyro_bias_rw):
        """Use new bias random walks [m/s^2/sqrt(s), rad/s/sqrt(s)] from the next step on."""
        self._Qc[6:9, 6:9] = np.eye(3) * accel_bias_rw ** 2
        self._Qc[9:12, 9:12] = np.eye(3) * gyro_bias_rw ** 2
        self._cache = None

    def add_bias_variance(self, accel_var, gyro_var):
        """
        Widen the bias priors (bias instability found late).

        Widen the bias priors by ``accel_var`` [m^2/s^4] and ``gyro_var`` [rad^2/s^2] per
        axis (bias instability found late: the bias is that much less certain than assumed).

        The horizontal biases are unobservable at rest: ZUPTs see only ``g phi_E - B_N``,
        ``g phi_N + B_E`` and ``Omega cos L phi_D - D_E`` (from F at rest, eq. 22-26), so the
        filter's tilt and heading already carry whatever those biases are. More bias variance
        is therefore added along those unobservable directions, attitude and bias together
        (``T P T^T`` with the null vector), which widens roll, pitch and heading at once by the
        floors ``B / g`` and ``D_E / (Omega cos L)``; the vertical axes get the bias variance
        alone.
        """
        g = float(np.linalg.norm(self._g_n))
        w_cos = earth.OMEGA_IE * math.cos(self.config.latitude_rad)
        C = self.C_nb  # rows: NED axes in body coordinates
        for var, bias, pairs in (
                (accel_var, error_model.BA, ((0, 4, -1.0 / g),
                                             (1, 3, 1.0 / g))),
                (gyro_var, error_model.BG, ((1, _PHI_D, 1.0 / w_cos),))):
            if var <= 0.0:
                continue
            for axis, phi, gain in pairs:  # phi: 3 = phi_N, 4 = phi_E, 5 = phi_D
                if phi == _PHI_D and not self.heading_known:
                    continue
                u = np.zeros((self.runs, N_STATES))
                u[:, bias] = C[:, axis, :]
                u[:, phi] = gain
                self.P += var * u[:, :, None] * u[:, None, :]
            down = np.zeros((self.runs, N_STATES))
            down[:, bias] = C[:, 2, :]
            self.P += var * down[:, :, None] * down[:, None, :]

    def inflate_noise(self, factor):
        """
        Scale the white process noise and the velocity/attitude covariance.

        Scale the white process noise (VRW, ARW) and the velocity/attitude covariance by
        ``factor`` (variances): the remedy of the consistency monitor (core/nis_monitor).
        """
        factor = float(factor)
        self._noise_inflation *= factor
        self._Qc[:6, :6] *= factor
        d = np.ones(N_STATES)
        d[:6] = np.sqrt(factor)
        self.P = self.P * d[:, None] * d[None, :]
        self._cache = None

    def zupt_innovation_parts(self):
        """
        Return the ZUPT innovation variance and its white-process-noise share.

        Per-axis variances [m^2/s^2] of a ZUPT innovation, averaged over runs and axes:
        the whole predicted one ``H P H^T + R`` and the share of the last interval's white
        process noise ``H Qd H^T`` (for covariance matching of Q, core/nis_monitor).
        """
        qd = 0.0 if self._cache is None else float(
            np.mean(np.trace(np.broadcast_to(self._cache[3], (self.runs, N_STATES, N_STATES))
                             [:, :3, :3], axis1=-2, axis2=-1))) / 3.0
        s = (float(np.mean(np.trace(self.P[:, :3, :3], axis1=-2, axis2=-1)))
             + float(np.trace(self._R_zupt))) / 3.0 + qd
        return s, qd

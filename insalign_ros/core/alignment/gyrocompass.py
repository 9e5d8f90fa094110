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
A gyrocompass that grows with the record: mean-rate alignment on all rest data so far.

The 10-s coarse window cannot resolve Earth rate with a tactical IMU (its heading sigma is
12 deg), yet after a minute at rest the mean rate holds a heading to 6 deg and after ten
minutes to the gyro-bias floor ``D_E / (Omega cos L)``. This keeps the running sums of the
filter intervals' increments at rest since the last motion, and gives the attitude
(:func:`~.coarse.coarse_align` on the means) with the **joint** prior covariance of the
attitude error and the sensor biases: the coarse heading error is the noise plus
``D_E / (Omega cos L)``, so it is correlated with the gyro-bias state, and the tilt error with
the accelerometer-bias state. A filter started with the two independent would count the same
bias twice (tactical: 4.2 deg reported where the error is 4.7 deg).
"""

import dataclasses
import math
import typing

import numpy as np

from insalign_ros.core.alignment import coarse
from insalign_ros.core.nav import dcm, earth, error_model, units

if typing.TYPE_CHECKING:
    from scipy.spatial.transform import Rotation

MOTION_RATIO = 4.0
"""Interval rates scattering more than this times the ARW's variance are angular motion (sway,
rocking), as :class:`~.coarse.CoarseWindow` decides: the mean rate then carries the motion's
leak, ``(theta_end - theta_start) / T`` (:meth:`GrowingGyrocompass.motion_arw`)."""
_MIN_INTERVALS = 5  # before this many intervals the scatter is not judged


def joint_prior(f_b_mean, omega_ib_b_mean, duration_s, config) -> np.ndarray:
    """
    Return the covariance of the 12 paper states after a mean-rate gyrocompass.

    ``f_b_mean`` [m/s^2] and ``omega_ib_b_mean`` [rad/s] are FRD means over ``duration_s``
    [s] (scalar or (runs,)), shape (runs, 3); ``config`` gives the noise (VRW, ARW), the bias
    priors and their random walks. The attitude error ``phi`` (NED, ``C_true = exp(phi)
    C_est``) is ``J e`` with ``e`` the error of the means (bias + averaged white noise, FRD)
    and ``J`` the Jacobian of :func:`~.coarse.coarse_align` (central differences); the bias states
    (FRD, prior mean 0) are the biases themselves, hence ``cov(phi, b) = J_b P_b``.
    Returns shape (runs, 12, 12), SI (velocity: ``config.initial_velocity_sd``).
    """
    f = np.atleast_2d(np.asarray(f_b_mean, dtype=float))
    w = np.atleast_2d(np.asarray(omega_ib_b_mean, dtype=float))
    runs = f.shape[0]
    T = np.maximum(np.broadcast_to(np.asarray(duration_s, dtype=float), (runs,)),
                   1e-9)[:, None, None]
    J = _coarse_jacobian(f, w, config.latitude_rad)  # (runs, 3, 6): d phi / d (e_f, e_w)
    Pa = config.accel_bias_sd ** 2 * np.eye(3)
    Pg = config.gyro_bias_sd ** 2 * np.eye(3)
    # The mean of a random-walking bias differs from its value now by ~ rw sqrt(T / 3).
    var_f = Pa + (config.accel_vrw ** 2 / T + config.accel_bias_rw ** 2 * T / 3.0) * np.eye(3)
    var_w = Pg + (config.gyro_arw ** 2 / T + config.gyro_bias_rw ** 2 * T / 3.0) * np.eye(3)
    J_f, J_w = J[:, :, :3], J[:, :, 3:]
    P = np.zeros((runs, error_model.N_STATES, error_model.N_STATES))
    P[:, error_model.DV, error_model.DV] = config.initial_velocity_sd ** 2 * np.eye(3)
    P[:, error_model.PHI, error_model.PHI] = (J_f @ var_f @ np.swapaxes(J_f, -1, -2)
                                              + J_w @ var_w @ np.swapaxes(J_w, -1, -2))
    # J is taken at the estimate, off in heading by psi: the bias's tilt then points psi off,
    # a second-order error psi |B| / g (tactical at 600 s: 10 times the VRW part).
    psi_var = P[:, error_model.PHI_D, error_model.PHI_D]
    tilt = [error_model.PHI.start, error_model.PHI.start + 1]
    P[:, tilt, tilt] += (psi_var * (config.accel_bias_sd / units.G0) ** 2)[:, None]
    P[:, error_model.PHI, error_model.BA] = J_f @ Pa
    P[:, error_model.PHI, error_model.BG] = J_w @ Pg
    P[:, error_model.BA, error_model.PHI] = np.swapaxes(J_f @ Pa, -1, -2)
    P[:, error_model.BG, error_model.PHI] = np.swapaxes(J_w @ Pg, -1, -2)
    P[:, error_model.BA, error_model.BA] = Pa
    P[:, error_model.BG, error_model.BG] = Pg
    return P


def _coarse_jacobian(f, w, latitude_rad):
    """Return ``d phi / d (e_f, e_w)`` of coarse_align at the means, shape (runs, 3, 6)."""
    C_est = coarse.coarse_dcm(f, w, latitude_rad).reshape(-1, 3, 3)
    steps = (1e-4 * np.linalg.norm(f, axis=-1).mean() / units.G0,
             1e-3 * earth.OMEGA_IE * abs(math.cos(latitude_rad)))
    J = np.zeros((f.shape[0], 3, 6))
    for i in range(6):
        h = steps[i // 3] * (units.G0 if i < 3 else 1.0)
        phi = []
        for sign in (1.0, -1.0):
            e = np.zeros((f.shape[0], 6))
            e[:, i] = sign * h
            # The truth is the alignment of the error-free means: measured minus error.
            C_true = coarse.coarse_dcm(f - e[:, :3], w - e[:, 3:],
                                       latitude_rad).reshape(-1, 3, 3)
            phi.append(dcm.rotvec_from_dcm(C_true @ np.swapaxes(C_est, -1, -2)))
        J[:, :, i] = (phi[0] - phi[1]) / (2.0 * h)
    return J


class GrowingGyrocompass:
    """
    Mean specific force and rate over the rest since the last motion, per run.

    Fed the filter intervals' increments (``dv_b`` [m/s], ``rotvec_b`` [rad], FRD, over
    ``duration_s``): at rest the body does not turn, so their sums over the time at rest are
    the integrals of f_b and omega_ib_b, and their ratio to it the means.
    """

    def __init__(self, config, runs):
        """Start empty; ``config`` (identified noise, bias priors, latitude) sizes the prior."""
        self.config = config
        self.runs = int(runs)
        self.restart()

    def restart(self, runs=None):
        """Forget the sums of ``runs`` (bool (runs,); all by default), e.g. after motion."""
        sel = np.ones(self.runs, dtype=bool) if runs is None else np.asarray(runs, dtype=bool)
        if not hasattr(self, 'duration_s'):
            self.dv_b = np.zeros((self.runs, 3))
            self.rotvec_b = np.zeros((self.runs, 3))
            self.duration_s = np.zeros(self.runs)
            self._rate_sq = np.zeros((self.runs, 3))  # sum of T * rate^2 (scatter check)
            self._intervals = np.zeros(self.runs, dtype=int)
            # Least-squares line through the running rotation (t_i, Theta_i) at the intervals'
            # ends: sums of t, t^2, Theta, t Theta, Theta^2 (its residual is the motion).
            self._fit_t = np.zeros((self.runs, 2))
            self._fit_y = np.zeros((self.runs, 3, 3))
        for array in (self.dv_b, self.rotvec_b, self.duration_s, self._rate_sq,
                      self._intervals, self._fit_t, self._fit_y):
            array[sel] = 0

    def seed(self, f_b_mean, omega_ib_b_mean, duration_s):
        """Start from a coarse window's means (FRD, (runs, 3)) over ``duration_s`` [s]."""
        self.restart()
        self.dv_b[:] = np.asarray(f_b_mean, dtype=float) * duration_s
        self.rotvec_b[:] = np.asarray(omega_ib_b_mean, dtype=float) * duration_s
        self.duration_s[:] = duration_s

    def add(self, dv_b, rotvec_b, duration_s, at_rest=None):
        """Add one interval; runs not at rest (bool (runs,), None: all) start over."""
        T = float(duration_s)
        moving = None if at_rest is None else ~np.asarray(at_rest, dtype=bool)
        if moving is None or not moving.any():  # all at rest: whole arrays, no masks
            self.dv_b += dv_b
            self.rotvec_b += rotvec_b
            self.duration_s += T
            self._rate_sq += rotvec_b ** 2 / T
            self._intervals += 1
            self._add_fit_point(slice(None))
            return
        self.restart(moving)
        keep = ~moving
        self.dv_b[keep] += dv_b[keep]
        self.rotvec_b[keep] += rotvec_b[keep]
        self.duration_s[keep] += T
        self._rate_sq[keep] += rotvec_b[keep] ** 2 / T
        self._intervals[keep] += 1
        self._add_fit_point(keep)

    def _add_fit_point(self, sel):
        t, y = self.duration_s[sel], self.rotvec_b[sel]
        self._fit_t[sel] += np.stack([t, t * t], axis=-1)
        self._fit_y[sel] += np.stack([y, t[:, None] * y, y * y], axis=-2)

    def motion_arw(self) -> np.ndarray:
        """
        ARW [rad/sqrt(s)] per run that also covers a rocking body's leak into the mean rate.

        At rest with angular motion about a fixed mean (a parked vehicle rocking, sway) the
        running rotation is Earth rate and bias along a line plus the motion ``theta(t)``;
        the mean rate is off by ``(theta(T) - theta(0)) / T``, of variance ``2 theta_rms^2 /
        T^2`` (ends uncorrelated), with ``theta_rms`` the residual of the line through the
        running rotation. Counted as white noise over the rest: ``ARW^2 + 2 theta_rms^2 / T``
        (the largest axis). Runs without motion (:attr:`swaying` False) keep the ARW.
        """
        arw = np.full(self.runs, float(self.config.gyro_arw))
        moving = self.swaying & (self._intervals >= 3)
        if not moving.any():
            return arw
        n = self._intervals[moving].astype(float)[:, None]
        st, stt = self._fit_t[moving, 0][:, None], self._fit_t[moving, 1][:, None]
        sy, sty, syy = (self._fit_y[moving, k] for k in range(3))
        ctt = stt - st * st / n
        cty = sty - st * sy / n
        residual = np.maximum(syy - sy * sy / n - cty * cty / np.maximum(ctt, 1e-300), 0.0)
        theta_var = (residual / np.maximum(n - 2.0, 1.0)).max(axis=-1)
        T = np.maximum(self.duration_s[moving], 1e-9)
        arw[moving] = np.sqrt(arw[moving] ** 2 + 2.0 * theta_var / T)
        return arw

    @property
    def swaying(self) -> np.ndarray:
        """Return the runs whose interval rates scatter beyond the ARW (sway), bool (runs,)."""
        T = np.maximum(self.duration_s, 1e-9)
        mean = self.rotvec_b / T[:, None]
        # Variance of the interval rates about their mean, against ARW^2 / interval.
        n = np.maximum(self._intervals, 1)
        spread = (self._rate_sq - T[:, None] * mean ** 2) / np.maximum(n - 1, 1)[:, None]
        expected = self.config.gyro_arw ** 2 + 1e-30
        scattered = spread.max(axis=-1) > MOTION_RATIO * expected
        return (self._intervals >= _MIN_INTERVALS) & scattered

    def means(self):
        """Mean f_b [m/s^2] and omega_ib_b [rad/s], FRD, shape (runs, 3) each."""
        T = np.maximum(self.duration_s, 1e-9)[:, None]
        return self.dv_b / T, self.rotvec_b / T

    def attitude(self) -> 'Rotation':
        """Gyrocompass attitude FRD -> NED of every run (level north for runs without rest)."""
        return coarse.coarse_align(*self._means_or_level_north(), self.config.latitude_rad)

    def attitude_dcm(self):
        """Return the DCMs (runs, 3, 3) of :meth:`attitude`."""
        return coarse.coarse_dcm(*self._means_or_level_north(), self.config.latitude_rad)

    def _means_or_level_north(self):
        f, w = self.means()
        empty = self.duration_s <= 0.0
        f[empty] = (0.0, 0.0, -units.G0)
        w[empty] = earth.omega_ie_n(self.config.latitude_rad)
        return f, w

    def prior(self) -> np.ndarray:
        """
        Return :func:`joint_prior` over each run's rest, shape (runs, 12, 12).

        A rocking run's rate noise covers its motion's leak (:meth:`motion_arw`).
        """
        return self._prior(np.ones(self.runs, dtype=bool))

    def _prior(self, runs):
        """:meth:`prior` of the selected runs (bool (runs,)), shape (k, 12, 12)."""
        f, w = self.means()
        arw = self.motion_arw()[runs]
        f, w, T = f[runs], w[runs], self.duration_s[runs]
        if np.all(arw == self.config.gyro_arw):
            return joint_prior(f, w, T, self.config)
        return np.concatenate([
            joint_prior(f[r:r + 1], w[r:r + 1], T[r:r + 1],
                        dataclasses.replace(self.config, gyro_arw=float(arw[r])))
            for r in range(arw.size)])

    def heading_sd(self) -> np.ndarray:
        """1-sigma heading error of :meth:`attitude` [rad], shape (runs,); inf if unusable."""
        sd = np.full(self.runs, math.inf)
        ok = self.duration_s > 0.0
        if not ok.any():
            return sd
        f, w = self.means()
        P = self._prior(ok)
        C_nb = coarse.coarse_dcm(f[ok], w[ok], self.config.latitude_rad).reshape(-1, 3, 3)
        h = error_model.heading_jacobian(C_nb)
        sd[ok] = np.sqrt(np.einsum('ri,rij,rj->r', h, P[:, error_model.PHI, error_model.PHI], h))
        return sd

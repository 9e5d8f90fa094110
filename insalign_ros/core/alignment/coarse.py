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
"""Analytic coarse alignment at rest, and the physical accuracy floors of static alignment."""

import math
import typing

import numpy as np

from insalign_ros.core.nav import dcm, earth, frames, strapdown

if typing.TYPE_CHECKING:
    from scipy.spatial.transform import Rotation


def _rotation(C):
    """``Rotation.from_matrix(C)``, scipy.spatial imported only here (0.2 s of start-up)."""
    from scipy.spatial.transform import Rotation
    return Rotation.from_matrix(C)


def _triad(primary, secondary):
    """Orthonormal triad (as matrix columns) from two non-parallel vectors, shape (..., 3, 3)."""
    t1 = primary / np.linalg.norm(primary, axis=-1, keepdims=True)
    t2 = strapdown.cross(primary, secondary)
    t2 = t2 / np.linalg.norm(t2, axis=-1, keepdims=True)
    return np.stack([t1, t2, strapdown.cross(t1, t2)], axis=-1)


def _coarse_matrix(f_b_mean, omega_ib_b_mean, latitude_rad):
    up_b = -np.asarray(f_b_mean, dtype=float)
    up_n = np.array([0.0, 0.0, 1.0])  # -f_n / |f_n|: gravity reaction points up, NED z down
    M_b = _triad(up_b, np.asarray(omega_ib_b_mean, dtype=float))
    M_n = _triad(up_n, earth.omega_ie_n(latitude_rad))
    return M_n @ np.swapaxes(M_b, -1, -2)


def coarse_align(f_b_mean, omega_ib_b_mean, latitude_rad) -> 'Rotation':
    """
    Gyrocompass-and-level attitude FRD -> NED from mean specific force and rate at rest.

    TRIAD with gravity as the primary vector (exact levelling) and Earth rate for heading.
    ``f_b_mean`` [m/s^2] and ``omega_ib_b_mean`` [rad/s] are FRD, shape ([runs,] 3).
    """
    return _rotation(_coarse_matrix(f_b_mean, omega_ib_b_mean, latitude_rad))


def coarse_dcm(f_b_mean, omega_ib_b_mean, latitude_rad):
    """Return the DCM(s) ([runs,] 3, 3) of :func:`coarse_align` (without scipy)."""
    return dcm.orthonormalize(_coarse_matrix(f_b_mean, omega_ib_b_mean, latitude_rad))


def _level_angles(f_b_mean):
    f = -np.asarray(f_b_mean, dtype=float)
    return np.arctan2(f[..., 1], f[..., 2]), np.arctan2(-f[..., 0], np.hypot(f[..., 1], f[..., 2]))


def level(f_b_mean, heading_rad) -> 'Rotation':
    """Attitude from the gravity direction alone, with a given heading [rad] (FRD -> NED)."""
    return frames.rot_nb_from_rph(*_level_angles(f_b_mean), heading_rad)


def level_dcm(f_b_mean, heading_rad):
    """Return the DCM(s) ([runs,] 3, 3) of :func:`level` (without scipy)."""
    return frames.C_nb_from_rph(*_level_angles(f_b_mean), heading_rad)


def coarse_heading_sd(gyro_bias_sd, gyro_arw, duration_s, latitude_rad) -> float:
    """
    Predicted 1-sigma heading error of :func:`coarse_align` [rad] (first order).

    The horizontal Earth rate ``Omega cos L`` is sensed through a gyro error of bias plus
    the angle random walk averaged over the window, ``ARW / sqrt(T)``.
    """
    horizontal_rate = earth.OMEGA_IE * abs(math.cos(latitude_rad))
    rate_error = math.hypot(gyro_bias_sd, gyro_arw / math.sqrt(max(duration_s, 1e-9)))
    return rate_error / horizontal_rate


def heading_floor(gyro_bias_sd, latitude_rad) -> float:
    """
    Return the gyrocompass floor of heading ``D_E / (Omega cos L)`` [rad].

    The east gyro drift is indistinguishable from the east component of Earth rate (unobservable in
    case 1).
    """
    return gyro_bias_sd / (earth.OMEGA_IE * abs(math.cos(latitude_rad)))


def tilt_floor(accel_bias_sd, latitude_rad, height_m=0.0) -> float:
    """
    Return the levelling floor ``B / g`` [rad].

    A horizontal accelerometer bias is indistinguishable from a tilt (B_N, B_E unobservable).
    """
    return accel_bias_sd / earth.normal_gravity(latitude_rad, height_m)


def inertial_frame_align(omega_ib_b, f_b, dt_s, latitude_rad, block=10) -> 'Rotation':
    """Return :func:`inertial_frame_dcm` as a ``Rotation`` (one per run)."""
    return _rotation(inertial_frame_dcm(omega_ib_b, f_b, dt_s, latitude_rad, block))


def inertial_frame_dcm(omega_ib_b, f_b, dt_s, latitude_rad, block=10):
    """
    Coarse alignment in inertial frames (PSINS ``aligni0``), robust to sway and vibration.

    The gyros carry the body frame from its pose at the start, ``b0``, to every later pose,
    so the specific-force integral ``V_b0(t) = int C_b0b f_b dt`` is free of any angular
    motion. In the navigation frame frozen in inertial space at the start, ``n0``, the same
    integral is known in closed form: gravity turning with the Earth. TRIAD on the integrals at
    the middle and the end of the window gives ``C_n0b0``, hence the attitude at the end::

        C_nb(T) = C_nn0(T) C_n0b0 C_b0b(T)

    Parameters
    ----------
    omega_ib_b, f_b : ndarray, shape ([runs,] N, 3)
        Rate [rad/s] and specific force [m/s^2], FRD; sample k covers ``dt_s[k]``.
    dt_s : ndarray, shape (N,)
        Sample intervals [s].
    latitude_rad : float
        Geodetic latitude [rad].
    block : int
        Samples per strapdown increment of the attitude chain.

    Returns
    -------
    ndarray, shape ([runs,] 3, 3)
        FRD -> NED attitude (DCM, orthonormalized) at the end of the window.

    """
    omega_ib_b = np.asarray(omega_ib_b, dtype=float)
    lead = omega_ib_b.shape[:-2]
    omega = omega_ib_b.reshape((-1,) + omega_ib_b.shape[-2:])
    force = np.asarray(f_b, dtype=float).reshape(omega.shape)
    starts = np.arange(0, omega.shape[-2], block)
    rotvec, dv, duration = strapdown.segment_increments(omega, force, dt_s, starts)
    C_b0b_all = dcm.from_rotvec(rotvec.reshape(-1, 3)).reshape(rotvec.shape + (3,))
    runs, K = rotvec.shape[0], rotvec.shape[1]
    C_b0b = np.broadcast_to(np.eye(3), (runs, 3, 3)).copy()
    V_b0 = np.zeros((runs, K, 3))
    total = np.zeros((runs, 3))
    for k in range(K):
        total = total + (C_b0b @ dv[:, k, :, None])[..., 0]
        V_b0[:, k] = total
        C_b0b = C_b0b @ C_b0b_all[:, k]
    t = np.cumsum(duration)
    mid = int(np.searchsorted(t, 0.5 * t[-1]))
    V_n0 = _gravity_integral_n0(latitude_rad, np.array([t[mid], t[-1]]))
    M_b = _triad(V_b0[:, -1], V_b0[:, mid])
    M_n = _triad(V_n0[1], V_n0[0])
    C_n0b0 = M_n @ np.swapaxes(M_b, -1, -2)
    C_nn0 = dcm.from_rotvec(earth.omega_ie_n(latitude_rad) * t[-1]).T
    C_nb = C_nn0 @ C_n0b0 @ C_b0b
    return dcm.orthonormalize(C_nb.reshape(lead + (3, 3)) if lead else C_nb[0])


def _gravity_integral_n0(latitude_rad, t_s):
    """
    ``int_0^t C_n0n(tau) f_n dtau`` at rest [m/s], n0 = NED frozen at t = 0, shape (k, 3).

    ``C_n0n(tau)`` turns by Earth rate: with axis ``u``, rate ``W`` and ``f_n = (0, 0, -g)``,
    the integral is ``f sin(Wt)/W + (u x f)(1 - cos Wt)/W + u (u.f)(t - sin(Wt)/W)``.
    """
    omega = earth.omega_ie_n(latitude_rad)
    rate = np.linalg.norm(omega)
    u = omega / rate
    f = np.array([0.0, 0.0, -earth.normal_gravity(latitude_rad)])
    wt = rate * np.asarray(t_s, dtype=float)[:, None]
    return (f * np.sin(wt) / rate + np.cross(u, f) * (1.0 - np.cos(wt)) / rate
            + u * np.dot(u, f) * (np.asarray(t_s)[:, None] - np.sin(wt) / rate))


def inertial_frame_heading_sd(accel_vrw, gyro_bias_sd, duration_s, latitude_rad,
                              gyro_arw=0.0) -> float:
    """
    Predicted 1-sigma heading error of :func:`inertial_frame_align` [rad] (first order).

    Earth rate turns gravity in inertial space, so the specific-force integral bends sideways
    by ``g cos(L) Omega T^2 / 4`` between the middle and the end of the window, against a
    velocity-random-walk error of ``VRW sqrt(T)``; the east gyro drift floor adds as usual,
    and so does the gyros' angle random walk, as in :func:`coarse_heading_sd` (the frame the
    gyros carry walks by ``ARW sqrt(T)``: a tactical gyro over 120 s, 3.9 deg). Checked by
    simulation (test_coarse): within about 25 % at 10-60 s.
    """
    noise = _inertial_frame_noise_gain(accel_vrw, latitude_rad) / max(duration_s, 1e-9) ** 1.5
    return math.hypot(noise, coarse_heading_sd(gyro_bias_sd, gyro_arw, duration_s,
                                               latitude_rad))


def _inertial_frame_noise_gain(accel_vrw, latitude_rad) -> float:
    """
    Return ``4 VRW / (g cos(L) Omega)`` [rad s^1.5].

    The VRW term of the inertial-frame heading sigma is this over ``T^1.5`` (nominal g: a first-
    order prediction).
    """
    return 4.0 * accel_vrw / (9.8 * earth.OMEGA_IE * abs(math.cos(latitude_rad)))


def tapered_weights(n: int, taper_fraction: float) -> np.ndarray:
    """
    Weights (n,) summing to 1: flat, with raised-cosine ends (a Tukey window).

    ``taper_fraction`` of the samples (half at each end) ramp up and down. A rectangular mean
    leaks a vibration line by up to ``2 theta / T`` (angle amplitude theta, window T) when the
    window holds a non-integer number of its cycles: 0.002 deg at 17.3 Hz over 10 s is 7e-6
    rad/s, a tenth of Earth rate, 8 deg of heading. Smooth ends cut that leak by about
    ``(2 f tau)^2`` (taper length tau) at a small cost for white noise (:func:`white_gain`).
    """
    if n < 3 or taper_fraction <= 0.0:
        return np.full(max(n, 1), 1.0 / max(n, 1))
    ramp = max(1, int(round(0.5 * taper_fraction * n)))
    w = np.ones(n)
    edge = 0.5 * (1.0 - np.cos(np.pi * (np.arange(ramp) + 0.5) / ramp))
    w[:ramp] = edge
    w[n - ramp:] = edge[::-1]
    return w / w.sum()


def white_gain(weights) -> float:
    """Variance of the weighted mean of white noise over that of the plain mean (>= 1)."""
    return float(weights.size * np.dot(weights, weights))


class CoarseWindow:
    """
    The samples of a coarse-alignment window and the attitude they give.

    A window without angular motion is aligned from mean specific force and rate (TRIAD), the
    most accurate over short windows. Angular motion (wave or wind sway) makes the mean rate
    useless for heading (a 0.1 deg heading sway leaves a net rotation ten times the Earth's
    over 10 s), so such a window is aligned in inertial frames, which needs longer windows.
    Motion is declared when the rates' 1 s block means scatter more than ``MOTION_RATIO``
    times what the configured angle random walk explains. The means are tapered
    (:func:`tapered_weights`): engine lines at any frequency do not leak into them.
    """

    BLOCK_S = 1.0
    MOTION_RATIO = 4.0
    TAPER_FRACTION = 0.1
    """10 %: white-noise variance x1.04 (:func:`white_gain`); a 10 Hz line's leak /100."""

    def __init__(self, t_ns, f_b, omega_ib_b, config):
        """``f_b`` [m/s^2], ``omega_ib_b`` [rad/s] FRD, shape (runs, N, 3); ``t_ns`` (N,)."""
        self.t_ns = np.asarray(t_ns, dtype=np.int64)
        self.f_b = np.asarray(f_b, dtype=float)
        self.omega_ib_b = np.asarray(omega_ib_b, dtype=float)
        self.config = config
        self.duration_s = float(self.t_ns[-1] - self.t_ns[0]) * 1e-9
        weights = tapered_weights(self.t_ns.size, self.TAPER_FRACTION)
        self.f_mean = np.einsum('rnk,n->rk', self.f_b, weights)
        """Tapered mean specific force [m/s^2] FRD, (runs, 3)."""
        self.omega_mean = np.einsum('rnk,n->rk', self.omega_ib_b, weights)
        """Tapered mean rate [rad/s] FRD, (runs, 3)."""
        self.averaging_s = self.duration_s / white_gain(weights)
        """The plain-mean window length with the same white-noise variance of the means [s]."""
        self.motion_ratio = self._motion_ratio()
        self.angular_motion = self.motion_ratio > self.MOTION_RATIO

    def _motion_ratio(self) -> float:
        n = self.t_ns.size
        if n < 3 or self.duration_s <= 0.0:
            return 0.0
        dt = self.duration_s / (n - 1)
        block = max(1, int(round(self.BLOCK_S / dt)))
        blocks = n // block
        if blocks < 3:
            return 0.0
        # Hann-weighted block means: a vibration line at a non-integer number of cycles per
        # block would leak into plain 1-s means and read as sway.
        weights = tapered_weights(block, 1.0)
        means = np.einsum('rbnk,n->rbk', self.omega_ib_b[:, :blocks * block].reshape(
            self.omega_ib_b.shape[0], blocks, block, 3), weights)
        expected = self.config.gyro_arw ** 2 * white_gain(weights) / (block * dt) + 1e-20
        return float(np.max(means.var(axis=1, ddof=1)) / expected)

    @property
    def heading_sd(self) -> float:
        """Predicted 1-sigma heading error of :meth:`attitude` [rad]."""
        cfg = self.config
        if self.angular_motion:
            return inertial_frame_heading_sd(cfg.accel_vrw, cfg.gyro_bias_sd, self.duration_s,
                                             cfg.latitude_rad, cfg.gyro_arw)
        return coarse_heading_sd(cfg.gyro_bias_sd, cfg.gyro_arw, self.averaging_s,
                                 cfg.latitude_rad)

    def duration_needed_s(self, heading_sd_rad) -> float:
        """
        Return the window length [s] at which :meth:`heading_sd` reaches ``heading_sd_rad``.

        Inf if the drift floor alone exceeds it.
        """
        cfg = self.config
        floor = heading_floor(cfg.gyro_bias_sd, cfg.latitude_rad)
        if heading_sd_rad <= floor:
            return math.inf

        def excess(duration_s):
            return inertial_frame_heading_sd(cfg.accel_vrw, cfg.gyro_bias_sd, duration_s,
                                             cfg.latitude_rad, cfg.gyro_arw) - heading_sd_rad

        # The sigma falls monotonically with the window: bisect in log time.
        low, high = 1e-3, 1e9
        if excess(high) > 0.0:
            return math.inf
        for _ in range(60):
            middle = math.sqrt(low * high)
            low, high = (middle, high) if excess(middle) > 0.0 else (low, middle)
        return high

    def attitude(self) -> 'Rotation':
        """Attitude FRD -> NED at the last sample of the window, one per run."""
        return _rotation(self.attitude_dcm())

    def attitude_dcm(self):
        """Return the DCMs (runs, 3, 3) of :meth:`attitude`."""
        if not self.angular_motion:
            return coarse_dcm(self.f_mean, self.omega_mean, self.config.latitude_rad)
        dt = np.diff(self.t_ns, prepend=self.t_ns[0]) * 1e-9
        dt[0] = self.duration_s / max(self.t_ns.size - 1, 1)
        return inertial_frame_dcm(self.omega_ib_b, self.f_b, dt, self.config.latitude_rad)

    def level(self, heading_rad) -> 'Rotation':
        """Roll and pitch from the mean gravity direction, with a given heading [rad]."""
        return level(self.f_mean, heading_rad)

    def level_dcm(self, heading_rad):
        """Return the DCMs (runs, 3, 3) of :meth:`level`."""
        return level_dcm(self.f_mean, heading_rad)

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
Vectorized simulation of a static (or swaying) strapdown IMU on the rotating Earth.

The output is what a REP-145 IMU measures, in the core's FRD body frame: specific force
``f_b`` (gravity reaction included, about (0, 0, -g) when level) and angular rate w.r.t.
inertial space ``omega_ib_b`` (Earth rate included). :mod:`insalign_ros.core.nav.frames` turns
them into FLU at the ROS edge.

Two forms share one implementation:

- :class:`StaticImuSimulator` streams: each :meth:`~StaticImuSimulator.next_block` continues
  time, the turn-on biases and the Gauss-Markov states (the live node uses it);
- :func:`simulate_static_imu` makes a whole record at once (bags, tests, Monte Carlo).

Random numbers are drawn in a fixed layout, :data:`DRAW_COLUMNS` normals per sample (and per
run), whichever errors are switched on. The output for a seed therefore does not depend on how
the record is cut into blocks (``simulate_static_imu`` equals the concatenated ``next_block``
calls), and switching a disturbance on does not change the noise realization.
"""

import dataclasses
import math

import numpy as np
from scipy.spatial.transform import Rotation

from insalign_ros.core.nav import earth, frames, strapdown
from insalign_ros.core.nav.imu_errors import ImuErrorSpec
from insalign_ros.core.sim.disturbances import add_vibration, attitude_history
from insalign_ros.core.sim.disturbances import body_rate_from_euler_rates, Disturbances
from insalign_ros.core.sim.motion_profile import MotionProfile

DRAW_COLUMNS = 18
"""Standard normals per sample: accel noise, gyro noise, accel and gyro Gauss-Markov driving
noise, random accel and gyro vibration (3 axes each, in that order)."""

MAX_RATE_HZ = 1e5
"""Highest sample rate accepted [Hz]."""

_ACCEL_NOISE, _GYRO_NOISE = slice(0, 3), slice(3, 6)
_ACCEL_GM, _GYRO_GM = slice(6, 9), slice(9, 12)
_ACCEL_VIB, _GYRO_VIB = slice(12, 15), slice(15, 18)


@dataclasses.dataclass(frozen=True)
class Site:
    """Where the IMU sits: geodetic latitude and longitude [rad], height [m]."""

    latitude_rad: float
    longitude_rad: float = 0.0
    height_m: float = 0.0

    def validate(self) -> 'Site':
        """Raise ValueError on a latitude beyond +-90 deg or non-finite values."""
        earth.check_latitude(self.latitude_rad)
        if not math.isfinite(self.longitude_rad) or abs(self.longitude_rad) > math.pi:
            raise ValueError('`longitude` must be finite and within [-180, 180] deg, got '
                             f'{math.degrees(self.longitude_rad)} deg')
        if not math.isfinite(self.height_m) or not -1e4 < self.height_m < 1e5:
            raise ValueError(f'`height_m` must be within (-10 km, 100 km), got {self.height_m}')
        return self


@dataclasses.dataclass
class StaticImuData:
    """A simulated record. Leading axis (runs,) only when several runs were asked for."""

    t_s: np.ndarray
    """Sample times from the start of the simulation [s], shape (n,)."""
    f_b: np.ndarray
    """Measured specific force, FRD [m/s^2], shape ([runs,] n, 3)."""
    omega_ib_b: np.ndarray
    """Measured angular rate w.r.t. inertial space, FRD [rad/s], shape ([runs,] n, 3)."""
    rph_true: np.ndarray
    """True roll, pitch, heading [rad] per sample, shape (n, 3)."""
    accel_bias_b: np.ndarray
    """True accelerometer bias, FRD [m/s^2], shape ([runs,] n, 3)."""
    gyro_bias_b: np.ndarray
    """True gyro bias, FRD [rad/s], shape ([runs,] n, 3)."""
    accel_noise_sd: float
    """Per-sample white-noise sigma of specific force [m/s^2]."""
    gyro_noise_sd: float
    """Per-sample white-noise sigma of angular rate [rad/s]."""
    rate_hz: float
    """Sample rate [Hz]."""
    first_index: int = 0
    """Index of the first sample since the start of the simulation."""
    velocity_n: np.ndarray | None = None
    """True velocity w.r.t. the Earth, NED [m/s], shape (n, 3); None at rest (no motion)."""
    stamp_offset_s: np.ndarray | None = None
    """Time-tag jitter to add to the sample stamps [s], shape (n,); None: regular stamps."""

    @property
    def rph_mean(self) -> np.ndarray:
        """Mean true attitude (roll, pitch, heading) [rad], shape (3,)."""
        return self.rph_true[0] if np.all(self.rph_true == self.rph_true[0]) else \
            self.rph_true.mean(axis=0)

    @property
    def rot_nb_true(self) -> Rotation:
        """Return the true rotation FRD body -> NED per sample (n rotations)."""
        return frames.rot_nb_from_rph(*self.rph_true.T)


def _check_rph(rph_rad) -> np.ndarray:
    rph_rad = np.asarray(rph_rad, dtype=float)
    if rph_rad.shape != (3,) or not np.all(np.isfinite(rph_rad)):
        raise ValueError(f'`rph_rad` must be 3 finite angles [rad], got {rph_rad}')
    if abs(rph_rad[1]) >= np.pi / 2 - 1e-6:
        raise ValueError('`pitch` must be within (-90, 90) deg: heading is undefined at 90')
    return rph_rad


def _check_rate(rate_hz) -> float:
    rate_hz = float(rate_hz)
    if not (math.isfinite(rate_hz) and 0.0 < rate_hz <= MAX_RATE_HZ):
        raise ValueError(
            f'`rate_hz` must be a positive number of Hz up to {MAX_RATE_HZ:g}, got {rate_hz}')
    return rate_hz


class StaticImuSimulator:
    """
    Stream IMU samples of a static (or swaying) sensor, block after block.

    Parameters
    ----------
    site : Site
        Latitude, longitude [rad] and height [m].
    rph_rad : array_like, shape (3,)
        Mean true roll, pitch, heading [rad] (aerospace convention, FRD in NED).
    rate_hz : float
        Sample rate [Hz].
    spec : ImuErrorSpec
        Sensor errors; per-run constant biases are drawn from the turn-on sigmas at construction.
    rng : numpy.random.Generator or int or None
        Source of randomness (an int seeds ``numpy.random.default_rng``).
    disturbances : Disturbances, optional
        Sway and vibration; none by default.
    runs : int, optional
        Number of independent runs sharing the true attitude (a leading axis on the arrays).
    motion : MotionProfile, optional
        A motion scenario (:mod:`insalign_ros.core.sim.motion_profile`) on top of the rest
        attitude and the sway; None (the default) keeps the static model unchanged.

    Notes
    -----
    The Gauss-Markov bias ``x`` follows ``x[k] = a x[k-1] + sqrt(1 - a^2) sd w[k]`` with
    ``a = exp(-dt / tau)`` and ``x[-1]`` drawn from the stationary distribution, so the process
    is stationary from the first sample.

    """

    def __init__(self, site: Site, rph_rad, rate_hz: float, spec: ImuErrorSpec, rng,
                 disturbances: Disturbances | None = None, runs: int | None = None,
                 motion: MotionProfile | None = None):
        spec.validate()
        if runs is not None and (int(runs) != runs or runs < 1):
            raise ValueError(f'`runs` must be a positive integer, got {runs}')
        self._spec = spec
        self._lead = () if runs is None else (int(runs),)
        self._rng = np.random.default_rng(rng)
        self._site = site.validate()
        self._rph = _check_rph(rph_rad)
        self._disturbances = (disturbances or Disturbances()).validate()
        self._rate_hz = _check_rate(rate_hz)
        self._motion = motion if motion is not None and motion.moves else None
        self._t_base_s = 0.0
        self._k_since_base = 0
        self._samples = 0
        self._update_truth()
        # Turn-on biases, then the Gauss-Markov states at k = -1: shape ([runs,] 3).
        draws = self._rng.standard_normal(self._lead + (4, 3))
        self._accel_bias0 = draws[..., 0, :] * spec.accel_bias_sd
        self._gyro_bias0 = draws[..., 1, :] * spec.gyro_bias_sd
        self._accel_gm = draws[..., 2, :] * spec.accel_bias_instability
        self._gyro_gm = draws[..., 3, :] * spec.gyro_bias_instability

    # ----------------------------------------------------------------- properties
    @property
    def spec(self) -> ImuErrorSpec:
        """Return the sensor error figures (SI)."""
        return self._spec

    @property
    def site(self) -> Site:
        """Return the current site."""
        return self._site

    @property
    def rph_rad(self) -> np.ndarray:
        """Return the current mean true roll, pitch, heading [rad], shape (3,)."""
        return self._rph.copy()

    @property
    def disturbances(self) -> Disturbances:
        """Return the current disturbances."""
        return self._disturbances

    @property
    def motion(self) -> MotionProfile | None:
        """Return the motion scenario (None: at rest)."""
        return self._motion

    @property
    def rate_hz(self) -> float:
        """Return the current sample rate [Hz]."""
        return self._rate_hz

    @property
    def samples_done(self) -> int:
        """Return the number of samples produced so far."""
        return self._samples

    @property
    def t_next_s(self) -> float:
        """Time of the next sample since the start of the simulation [s]."""
        return self._t_base_s + self._k_since_base / self._rate_hz

    @property
    def accel_noise_sd(self) -> float:
        """Per-sample white-noise sigma of specific force at the current rate [m/s^2]."""
        return self._spec.accel_noise_sd(self._rate_hz)

    @property
    def gyro_noise_sd(self) -> float:
        """Per-sample white-noise sigma of angular rate at the current rate [rad/s]."""
        return self._spec.gyro_noise_sd(self._rate_hz)

    @property
    def accel_turn_on_bias_b(self) -> np.ndarray:
        """Per-run constant accelerometer bias, FRD [m/s^2], shape ([runs,] 3)."""
        return self._accel_bias0.copy()

    @property
    def gyro_turn_on_bias_b(self) -> np.ndarray:
        """Per-run constant gyro bias, FRD [rad/s], shape ([runs,] 3)."""
        return self._gyro_bias0.copy()

    # ----------------------------------------------------------------- changes
    def reconfigure(self, site: Site | None = None, rph_rad=None,
                    disturbances: Disturbances | None = None,
                    rate_hz: float | None = None) -> None:
        """
        Change the truth or the rate from the next sample on; errors and time continue.

        Everything is validated before anything changes, so a ValueError leaves the simulator
        as it was.
        """
        new_site = self._site if site is None else site.validate()
        new_rph = self._rph if rph_rad is None else _check_rph(rph_rad)
        new_dist = self._disturbances if disturbances is None else disturbances.validate()
        new_rate = self._rate_hz if rate_hz is None else _check_rate(rate_hz)
        if new_rate != self._rate_hz:
            self._t_base_s = self.t_next_s
            self._k_since_base = 0
        self._site, self._rph, self._disturbances, self._rate_hz = (
            new_site, new_rph, new_dist, new_rate)
        self._update_truth()

    def _update_truth(self):
        self._g_n = earth.gravity_n(self._site.latitude_rad, self._site.height_m)
        self._omega_ie_n = earth.omega_ie_n(self._site.latitude_rad)

    # ----------------------------------------------------------------- simulation
    def next_block(self, n: int) -> StaticImuData:
        """
        Simulate the next ``n`` samples.

        Returns
        -------
        StaticImuData
            ``t_s`` continues from the previous block; arrays have shape ([runs,] n, 3).

        """
        if int(n) != n or n < 0:
            raise ValueError(f'`n` must be a non-negative number of samples, got {n}')
        n = int(n)
        spec, d, rate = self._spec, self._disturbances, self._rate_hz
        dt = 1.0 / rate
        t_s = self._t_base_s + (self._k_since_base + np.arange(n)) * dt
        draws = self._rng.standard_normal((n,) + self._lead + (DRAW_COLUMNS,))
        draws = np.moveaxis(draws, 0, -2)  # ([runs,] n, DRAW_COLUMNS)

        velocity_n = None
        if self._motion is None:
            f_true_b, omega_true_b, rph = self._truth(t_s)
        else:
            f_true_b, omega_true_b, rph, velocity_n = self._motion_truth(t_s, dt)
        accel_gm, self._accel_gm = _gauss_markov(
            self._accel_gm, draws[..., _ACCEL_GM], spec.accel_bias_instability,
            spec.bias_correlation_time_s, dt)
        gyro_gm, self._gyro_gm = _gauss_markov(
            self._gyro_gm, draws[..., _GYRO_GM], spec.gyro_bias_instability,
            spec.bias_correlation_time_s, dt)
        accel_bias = self._accel_bias0[..., None, :] + accel_gm
        gyro_bias = self._gyro_bias0[..., None, :] + gyro_gm
        accel_noise_sd, gyro_noise_sd = spec.accel_noise_sd(rate), spec.gyro_noise_sd(rate)
        f_b = f_true_b + accel_bias + draws[..., _ACCEL_NOISE] * accel_noise_sd
        omega_ib_b = omega_true_b + gyro_bias + draws[..., _GYRO_NOISE] * gyro_noise_sd

        f_b, omega_ib_b = add_vibration(d, t_s, f_b, omega_ib_b, draws[..., _ACCEL_VIB],
                                        draws[..., _GYRO_VIB])

        first = self._samples
        self._k_since_base += n
        self._samples += n
        return StaticImuData(
            t_s=t_s, f_b=f_b, omega_ib_b=omega_ib_b, rph_true=rph,
            accel_bias_b=accel_bias, gyro_bias_b=gyro_bias, accel_noise_sd=accel_noise_sd,
            gyro_noise_sd=gyro_noise_sd, rate_hz=rate, first_index=first,
            velocity_n=velocity_n)

    def _truth(self, t_s):
        """Error-free specific force and rate, FRD, shape (n, 3), and the true rph (n, 3)."""
        if not self._disturbances.moves_attitude:
            rot_bn = frames.rot_nb_from_rph(*self._rph).inv()
            rph = np.broadcast_to(self._rph, (len(t_s), 3)).copy()
            f = rot_bn.apply(-self._g_n)
            omega = rot_bn.apply(self._omega_ie_n)
            return np.tile(f, (len(t_s), 1)), np.tile(omega, (len(t_s), 1)), rph
        rph, rph_dot = attitude_history(t_s, self._rph, self._disturbances)
        if len(t_s) == 0:
            return np.zeros((0, 3)), np.zeros((0, 3)), rph
        rot_bn = frames.rot_nb_from_rph(rph[:, 0], rph[:, 1], rph[:, 2]).inv()
        f_true_b = rot_bn.apply(-self._g_n)
        omega_true_b = rot_bn.apply(self._omega_ie_n) + body_rate_from_euler_rates(rph, rph_dot)
        return f_true_b, omega_true_b, rph

    def _motion_truth(self, t_s, dt):
        """
        Return the error-free specific force and rate of the moving IMU, with the truth.

        Specific force and rate are FRD, shape (n, 3); the true rph (n, 3) and NED velocity
        (n, 3) come with them.

        Sample k is the mean over (t[k] - dt, t[k]] (an integrating IMU, as the strapdown
        reads it): the rate is the rotation vector between the attitudes at both ends over
        dt, the specific force the velocity change over dt plus Coriolis and minus gravity,
        both turned into the body at mid-sample; Earth and transport rate are added there.
        """
        motion, heading0 = self._motion, self._rph[2]
        rph_k, _ = attitude_history(t_s, self._rph, self._disturbances)
        rph_p, _ = attitude_history(t_s - dt, self._rph, self._disturbances)
        yaw_k, v_k = motion.evaluate(t_s, heading0)
        yaw_p, v_p = motion.evaluate(t_s - dt, heading0)
        rph_k[:, 2] += yaw_k
        rph_p[:, 2] += yaw_p
        if len(t_s) == 0:
            return np.zeros((0, 3)), np.zeros((0, 3)), rph_k, np.zeros((0, 3))
        rot_k = frames.rot_nb_from_rph(rph_k[:, 0], rph_k[:, 1], rph_k[:, 2])
        rot_p = frames.rot_nb_from_rph(rph_p[:, 0], rph_p[:, 1], rph_p[:, 2])
        rotvec_b = (rot_p.inv() * rot_k).as_rotvec()
        rot_bn_mid = (rot_p * Rotation.from_rotvec(0.5 * rotvec_b)).inv()
        v_mid = 0.5 * (v_k + v_p)
        omega_en_n = strapdown.transport_rate_n(v_mid, self._site.latitude_rad,
                                                self._site.height_m)
        f_n = ((v_k - v_p) / dt + strapdown.cross(2.0 * self._omega_ie_n + omega_en_n, v_mid)
               - self._g_n)
        omega_ib_b = rotvec_b / dt + rot_bn_mid.apply(self._omega_ie_n + omega_en_n)
        return rot_bn_mid.apply(f_n), omega_ib_b, rph_k, v_k


def _gauss_markov(x_prev, w, sd, tau_s, dt_s):
    """
    Continue first-order Gauss-Markov sequences along axis -2.

    ``x_prev`` has shape ([runs,] 3), ``w`` (standard normals) ([runs,] n, 3). Returns the
    sequence, shape ([runs,] n, 3), and its last state.
    """
    if sd == 0.0 or w.shape[-2] == 0:
        return np.zeros(w.shape), x_prev
    from scipy import signal  # lazily: importing scipy.signal takes over a second
    a = math.exp(-dt_s / tau_s)
    x = signal.lfilter([1.0], [1.0, -a], w * (sd * math.sqrt(1.0 - a * a)), axis=-2,
                       zi=(a * x_prev)[..., None, :])[0]
    return x, x[..., -1, :].copy()


def simulate_static_imu(site: Site, rph_rad, duration_s: float, rate_hz: float,
                        spec: ImuErrorSpec, rng, disturbances: Disturbances | None = None,
                        runs: int | None = None,
                        motion: MotionProfile | None = None) -> StaticImuData:
    """
    Simulate a static IMU record in one go (deterministic for an integer seed).

    Parameters
    ----------
    site : Site
        Latitude, longitude [rad] and height [m].
    rph_rad : array_like, shape (3,)
        Mean true roll, pitch, heading [rad] (aerospace convention, FRD in NED).
    duration_s, rate_hz : float
        Record length [s] and sample rate [Hz]; ``round(duration_s * rate_hz)`` samples.
    spec : ImuErrorSpec
        Sensor errors (per-run constant biases drawn from the turn-on sigmas).
    rng : numpy.random.Generator or int or None
        Source of randomness (an int seeds ``numpy.random.default_rng``).
    disturbances : Disturbances, optional
        Sway and vibration; none by default.
    runs : int, optional
        Number of independent runs sharing the true attitude (a leading axis on the arrays).
    motion : MotionProfile, optional
        A motion scenario; None keeps the IMU at rest (with its sway).

    Returns
    -------
    StaticImuData
        Identical to :meth:`StaticImuSimulator.next_block` calls on a simulator built with the
        same arguments, however the record is cut into blocks.

    """
    if not (math.isfinite(duration_s) and duration_s > 0.0):
        raise ValueError(f'`duration_s` must be positive seconds, got {duration_s}')
    rate_hz = _check_rate(rate_hz)
    simulator = StaticImuSimulator(site, rph_rad, rate_hz, spec, rng, disturbances, runs, motion)
    return simulator.next_block(int(round(duration_s * rate_hz)))

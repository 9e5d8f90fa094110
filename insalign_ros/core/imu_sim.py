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
"""Vectorized simulation of a static (or swaying) strapdown IMU on the rotating Earth.

The output is what a REP-145 IMU measures, in the core's FRD body frame: specific force
f_b (gravity reaction included, about (0, 0, -g) when level) and angular rate w.r.t.
inertial space omega_ib_b (Earth rate included). The frames module turns
them into FLU at the ROS edge.
"""

import dataclasses
import math

import numpy as np
from scipy import signal

from insalign_ros.core import earth, frames
from insalign_ros.core.imu_errors import ImuErrorSpec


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


@dataclasses.dataclass(frozen=True)
class Disturbances:
    """The violations of rest the paper names; everything is off by default.

    Sway (wave or wind) and sinusoidal angular vibration move the attitude about its fixed mean;
    sinusoidal and random engine vibration add to the measured specific force and rate.
    """

    sway_amplitude_rad: tuple = (0.0, 0.0, 0.0)
    """Roll, pitch, heading amplitude of the slow sway [rad]."""
    sway_frequency_hz: float = 0.1
    """Sway frequency [Hz]."""
    vibration_frequency_hz: float = 25.0
    """Engine vibration frequency [Hz]."""
    vibration_accel_amplitude_mps2: float = 0.0
    """Sinusoidal linear vibration amplitude on every axis [m/s^2]."""
    vibration_angular_amplitude_rad: float = 0.0
    """Sinusoidal angular vibration amplitude (attitude, every axis) [rad]."""
    vibration_accel_random_sd_mps2: float = 0.0
    """Random (white, per sample) linear vibration [m/s^2]."""
    vibration_gyro_random_sd_radps: float = 0.0
    """Random (white, per sample) angular-rate vibration [rad/s]."""

    def validate(self) -> 'Disturbances':
        """Raise ValueError on negative or non-finite figures."""
        values = dict(dataclasses.asdict(self))
        amplitudes = values.pop('sway_amplitude_rad')
        if len(amplitudes) != 3:
            raise ValueError('`sway_amplitude_rad` must hold roll, pitch, heading amplitudes')
        for name, value in [('sway_amplitude_rad', a) for a in amplitudes] + list(values.items()):
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f'`{name}` must be finite and non-negative, got {value}')
        if self.sway_frequency_hz <= 0.0 or self.vibration_frequency_hz <= 0.0:
            raise ValueError('disturbance frequencies must be positive [Hz]')
        return self


@dataclasses.dataclass
class StaticImuData:
    """A simulated record. Leading axis (runs,) only when several runs were asked for."""

    t_s: np.ndarray
    """Sample times from the start [s], shape (n,)."""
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

    @property
    def rph_mean(self) -> np.ndarray:
        """Mean true attitude (roll, pitch, heading) [rad], shape (3,)."""
        return self.rph_true[0] if np.all(self.rph_true == self.rph_true[0]) else \
            self.rph_true.mean(axis=0)


def _attitude_history(t_s, rph_rad, disturbances):
    """True Euler angles and their rates, shapes (n, 3), under sway and angular vibration."""
    rph = np.broadcast_to(np.asarray(rph_rad, dtype=float), (len(t_s), 3)).copy()
    rph_dot = np.zeros_like(rph)
    # Fixed phases keep the axes from moving in lock-step, without consuming random numbers.
    phases = np.array([0.0, np.pi / 3.0, 2.0 * np.pi / 3.0])
    oscillations = [(np.asarray(disturbances.sway_amplitude_rad, dtype=float),
                     disturbances.sway_frequency_hz),
                    (np.full(3, disturbances.vibration_angular_amplitude_rad),
                     disturbances.vibration_frequency_hz)]
    for amplitude, frequency in oscillations:
        if not np.any(amplitude):
            continue
        w = 2.0 * np.pi * frequency
        arg = w * t_s[:, None] + phases
        rph += amplitude * np.sin(arg)
        rph_dot += amplitude * w * np.cos(arg)
    return rph, rph_dot


def _body_rate_from_euler_rates(rph, rph_dot):
    """Angular rate of body w.r.t. NED in FRD [rad/s] from ZYX Euler angles and rates."""
    roll, pitch = rph[:, 0], rph[:, 1]
    droll, dpitch, dheading = rph_dot.T
    return np.stack([
        droll - dheading * np.sin(pitch),
        dpitch * np.cos(roll) + dheading * np.sin(roll) * np.cos(pitch),
        -dpitch * np.sin(roll) + dheading * np.cos(roll) * np.cos(pitch)], axis=-1)


def _gauss_markov(rng, sd, tau_s, dt_s, shape):
    """First-order Gauss-Markov sequences along axis -2, stationary from the first sample."""
    if sd == 0.0:
        return np.zeros(shape)
    a = math.exp(-dt_s / tau_s)
    w = rng.standard_normal(shape) * (sd * math.sqrt(1.0 - a * a))
    w[..., 0, :] = rng.standard_normal(shape[:-2] + (shape[-1],)) * sd
    return signal.lfilter([1.0], [1.0, -a], w, axis=-2)


def simulate_static_imu(site: Site, rph_rad, duration_s: float, rate_hz: float,
                        spec: ImuErrorSpec, rng, disturbances: Disturbances | None = None,
                        runs: int | None = None) -> StaticImuData:
    """Simulate a static IMU.

    Parameters
    ----------
    site : Site
        Latitude, longitude [rad] and height [m].
    rph_rad : array_like, shape (3,)
        Mean true roll, pitch, heading [rad] (aerospace convention, FRD in NED).
    duration_s, rate_hz : float
        Record length [s] and sample rate [Hz]; round(duration_s * rate_hz) samples.
    spec : ImuErrorSpec
        Sensor errors (per-run constant biases drawn from the turn-on sigmas).
    rng : numpy.random.Generator or int
        Source of randomness (an int seeds default_rng).
    disturbances : Disturbances, optional
        Sway and vibration; none by default.
    runs : int, optional
        Number of independent runs sharing the true attitude (a leading axis on the arrays).
    """
    site.validate()
    spec.validate()
    disturbances = (disturbances or Disturbances()).validate()
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise ValueError(f'`rate_hz` must be a positive number of Hz, got {rate_hz}')
    if not (math.isfinite(duration_s) and duration_s > 0.0):
        raise ValueError(f'`duration_s` must be positive seconds, got {duration_s}')
    rph_rad = np.asarray(rph_rad, dtype=float)
    if rph_rad.shape != (3,) or not np.all(np.isfinite(rph_rad)):
        raise ValueError(f'`rph_rad` must be 3 finite angles [rad], got {rph_rad}')
    if abs(rph_rad[1]) >= np.pi / 2 - 1e-6:
        raise ValueError('`pitch` must be within (-90, 90) deg: heading is undefined at 90')
    rng = np.random.default_rng(rng)
    n = int(round(duration_s * rate_hz))
    dt = 1.0 / rate_hz
    t_s = np.arange(n) * dt
    lead = () if runs is None else (int(runs),)

    rph, rph_dot = _attitude_history(t_s, rph_rad, disturbances)
    rot_nb = frames.rot_nb_from_rph(rph[:, 0], rph[:, 1], rph[:, 2])
    g_n = earth.gravity_n(site.latitude_rad, site.height_m)
    omega_ie_n = earth.omega_ie_n(site.latitude_rad)
    f_true_b = rot_nb.inv().apply(-g_n)
    omega_true_b = rot_nb.inv().apply(omega_ie_n) + _body_rate_from_euler_rates(rph, rph_dot)

    # Draw order is fixed (biases, then Gauss-Markov, then white noise): same seed, same data.
    accel_bias = rng.standard_normal(lead + (1, 3)) * spec.accel_bias_sd
    gyro_bias = rng.standard_normal(lead + (1, 3)) * spec.gyro_bias_sd
    shape = lead + (n, 3)
    accel_bias = accel_bias + _gauss_markov(
        rng, spec.accel_bias_instability, spec.bias_correlation_time_s, dt, shape)
    gyro_bias = gyro_bias + _gauss_markov(
        rng, spec.gyro_bias_instability, spec.bias_correlation_time_s, dt, shape)
    accel_noise_sd = spec.accel_noise_sd(rate_hz)
    gyro_noise_sd = spec.gyro_noise_sd(rate_hz)
    f_b = f_true_b + accel_bias + rng.standard_normal(shape) * accel_noise_sd
    omega_ib_b = omega_true_b + gyro_bias + rng.standard_normal(shape) * gyro_noise_sd

    d = disturbances
    if d.vibration_accel_amplitude_mps2:
        f_b = f_b + d.vibration_accel_amplitude_mps2 * np.sin(
            2.0 * np.pi * d.vibration_frequency_hz * t_s[:, None] + np.array([0.0, 1.0, 2.0]))
    if d.vibration_accel_random_sd_mps2:
        f_b = f_b + rng.standard_normal(shape) * d.vibration_accel_random_sd_mps2
    if d.vibration_gyro_random_sd_radps:
        omega_ib_b = omega_ib_b + rng.standard_normal(shape) * d.vibration_gyro_random_sd_radps

    return StaticImuData(
        t_s=t_s, f_b=f_b, omega_ib_b=omega_ib_b, rph_true=rph,
        accel_bias_b=np.broadcast_to(accel_bias, shape), gyro_bias_b=np.broadcast_to(
            gyro_bias, shape), accel_noise_sd=accel_noise_sd, gyro_noise_sd=gyro_noise_sd,
        rate_hz=float(rate_hz))

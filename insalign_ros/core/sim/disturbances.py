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
Model the disturbances of rest for the IMU simulator: sway, rocking and vibration.

:class:`Disturbances` holds the figures; :func:`attitude_history` and
:func:`body_rate_from_euler_rates` give the attitude motion of sway and angular vibration,
:func:`add_vibration` adds the linear and random vibration to the measurements.
"""

import dataclasses
import math

import numpy as np

# Fixed phases keep the axes from moving in lock-step, without consuming random numbers.
_ANGULAR_PHASES = np.array([0.0, np.pi / 3.0, 2.0 * np.pi / 3.0])
_LINEAR_PHASES = np.array([0.0, 1.0, 2.0])


@dataclasses.dataclass(frozen=True)
class Disturbances:
    """
    The violations of rest the paper names; everything is off by default.

    Sway (wave or wind) and sinusoidal angular vibration move the attitude about its fixed mean
    (the measured rate follows from the attitude motion); sinusoidal and random engine
    vibration add to the measured specific force and rate.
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
    rocking_sd_rad: tuple = (0.0, 0.0, 0.0)
    """RMS roll, pitch, heading of a parked vehicle's random rocking [rad] (:func:`rocking`)."""
    rocking_band_hz: tuple = (0.8, 3.0)
    """Band of the rocking [Hz]: a car body's bounce and pitch modes on its suspension."""
    rocking_seed: int = 0
    """Seed of the rocking's frequencies and phases (the same seed, the same motion)."""

    def validate(self) -> 'Disturbances':
        """Raise ValueError on negative or non-finite figures."""
        values = dict(dataclasses.asdict(self))
        amplitudes = values.pop('sway_amplitude_rad')
        rocking = values.pop('rocking_sd_rad')
        band = values.pop('rocking_band_hz')
        values.pop('rocking_seed')
        if len(amplitudes) != 3 or len(rocking) != 3:
            raise ValueError('`sway_amplitude_rad` and `rocking_sd_rad` must hold roll, pitch, '
                             'heading figures')
        if len(band) != 2 or not 0.0 < band[0] < band[1] < math.inf:
            raise ValueError(f'`rocking_band_hz` must be (low, high) with 0 < low < high, got '
                             f'{band}')
        for name, value in ([('sway_amplitude_rad', a) for a in amplitudes]
                            + [('rocking_sd_rad', a) for a in rocking] + list(values.items())):
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f'`{name}` must be finite and non-negative, got {value}')
        if self.sway_frequency_hz <= 0.0 or self.vibration_frequency_hz <= 0.0:
            raise ValueError('disturbance frequencies must be positive [Hz]')
        return self

    @property
    def moves_attitude(self) -> bool:
        """Return True if sway or angular vibration makes the attitude time-varying."""
        return bool(np.any(self.sway_amplitude_rad) or self.vibration_angular_amplitude_rad
                    or np.any(self.rocking_sd_rad))


ROCKING_COMPONENTS = 16
"""Sinusoids per axis in :func:`rocking` (enough for a Gaussian-looking, band-limited motion)."""


def rocking(disturbances):
    """
    Return the rocking as oscillations: ``[(amplitudes (3,), frequency_hz, phases (3,)), ...]``.

    A parked vehicle rocks on its suspension (engine running, wind, people inside): a random,
    band-limited motion. It is modelled as :data:`ROCKING_COMPONENTS` sinusoids per axis with
    frequencies uniform in the band and random phases, drawn from ``rocking_seed`` alone (a
    function of time: blocks of any size give the same motion), each of amplitude
    ``sd sqrt(2 / K)`` so that the RMS per axis is ``rocking_sd_rad``.
    """
    sd = np.asarray(disturbances.rocking_sd_rad, dtype=float)
    if not np.any(sd):
        return []
    rng = np.random.default_rng(disturbances.rocking_seed)
    low, high = disturbances.rocking_band_hz
    frequencies = rng.uniform(low, high, ROCKING_COMPONENTS)
    phases = rng.uniform(0.0, 2.0 * np.pi, (ROCKING_COMPONENTS, 3))
    amplitude = sd * math.sqrt(2.0 / ROCKING_COMPONENTS)
    return [(amplitude, float(f), p) for f, p in zip(frequencies, phases)]


def attitude_history(t_s, rph_rad, disturbances):
    """Return the true Euler angles [rad] and rates [rad/s], shape (n, 3), under sway/vibration."""
    rph = np.broadcast_to(np.asarray(rph_rad, dtype=float), (len(t_s), 3)).copy()
    rph_dot = np.zeros_like(rph)
    oscillations = [(np.asarray(disturbances.sway_amplitude_rad, dtype=float),
                     disturbances.sway_frequency_hz, _ANGULAR_PHASES),
                    (np.full(3, disturbances.vibration_angular_amplitude_rad),
                     disturbances.vibration_frequency_hz, _ANGULAR_PHASES)]
    for amplitude, frequency, phases in oscillations + rocking(disturbances):
        if not np.any(amplitude):
            continue
        w = 2.0 * np.pi * frequency
        arg = w * t_s[:, None] + phases
        rph += amplitude * np.sin(arg)
        rph_dot += amplitude * w * np.cos(arg)
    return rph, rph_dot


def body_rate_from_euler_rates(rph, rph_dot):
    """Angular rate of body w.r.t. NED in FRD [rad/s] from ZYX Euler angles and rates."""
    roll, pitch = rph[:, 0], rph[:, 1]
    droll, dpitch, dheading = rph_dot.T
    return np.stack([
        droll - dheading * np.sin(pitch),
        dpitch * np.cos(roll) + dheading * np.sin(roll) * np.cos(pitch),
        -dpitch * np.sin(roll) + dheading * np.cos(roll) * np.cos(pitch)], axis=-1)


def add_vibration(disturbances, t_s, f_b, omega_ib_b, accel_draws, gyro_draws):
    """
    Return the specific force and rate with the engine vibration added.

    Sinusoidal linear vibration at ``t_s`` [s] and random (white) linear and angular-rate
    vibration from the standard normals ``accel_draws`` and ``gyro_draws`` (shaped as
    ``f_b`` and ``omega_ib_b``, ([runs,] n, 3)).
    """
    d = disturbances
    if d.vibration_accel_amplitude_mps2:
        f_b = f_b + d.vibration_accel_amplitude_mps2 * np.sin(
            2.0 * np.pi * d.vibration_frequency_hz * t_s[:, None] + _LINEAR_PHASES)
    if d.vibration_accel_random_sd_mps2:
        f_b = f_b + accel_draws * d.vibration_accel_random_sd_mps2
    if d.vibration_gyro_random_sd_radps:
        omega_ib_b = omega_ib_b + gyro_draws * d.vibration_gyro_random_sd_radps
    return f_b, omega_ib_b

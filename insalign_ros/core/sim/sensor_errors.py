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
What real IMUs add to the simulator's white noise and biases (issue 14, item 6).

Applied on top of a :func:`~insalign_ros.core.sim.imu_sim.simulate_static_imu` record: per-axis
turn-on offsets of MEMS size (deg/s), accelerometer scale-factor and bias errors that move |f|
off g by percents, a warm-up bias transient, vibration lines at non-integer frequencies
(engine harmonics), quantization (LSB steps) and time-tag jitter over a fixed sample clock.
Every error is drawn per run from ``rng``; all are off by default.
"""

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class RealErrors:
    """Errors of a real part beyond the grade's white noise and Gauss-Markov biases (SI)."""

    gyro_offset_sd_radps: float = 0.0
    """Per-axis turn-on gyro offset, 1 sigma [rad/s] (uncalibrated MEMS: 0.1-3 deg/s)."""
    accel_scale_sd: float = 0.0
    """Per-axis accelerometer scale-factor error, 1 sigma [fraction]."""
    accel_offset_sd_mps2: float = 0.0
    """Per-axis accelerometer turn-on offset beyond the grade's bias, 1 sigma [m/s^2]."""
    warmup_gyro_radps: float = 0.0
    """Warm-up transient of the gyro bias at switch-on, per axis 1 sigma [rad/s]."""
    warmup_tau_s: float = 60.0
    """Time constant of the warm-up transient (exponential decay) [s]."""
    vibration_lines: tuple = ()
    """Engine lines ``(frequency_hz, accel_amplitude_mps2, gyro_amplitude_radps)``: sinusoids
    with random phases on every axis (non-integer frequencies: not nulled by the 1-s period)."""
    gyro_lsb_radps: float = 0.0
    """Gyro quantization step [rad/s] (0 = none)."""
    accel_lsb_mps2: float = 0.0
    """Accelerometer quantization step [m/s^2] (0 = none)."""
    stamp_jitter_s: float = 0.0
    """Time-tag jitter, 1 sigma [s], over the fixed sample clock (the samples stay regular)."""


class RealErrorModel:
    """
    One part's drawn real errors (:class:`RealErrors`), applied block after block.

    The per-axis scale factors, offsets, warm-up amplitude and line phases are drawn once from
    ``rng`` at construction; :meth:`apply` adds them to each block of samples in time order
    and draws that block's time-tag jitter. One block gives what :func:`apply` gives.
    """

    def __init__(self, errors: RealErrors, rng):
        self.errors = errors
        draws = rng.standard_normal((5, 3))
        self.accel_scale = 1.0 + errors.accel_scale_sd * draws[0]
        """Per-axis accelerometer scale factor, FRD (3,)."""
        self.accel_offset_b = errors.accel_offset_sd_mps2 * draws[1]
        """Accelerometer turn-on offset, FRD [m/s^2] (3,)."""
        self.gyro_offset_b = errors.gyro_offset_sd_radps * draws[2]
        """Gyro turn-on offset, FRD [rad/s] (3,)."""
        self.warmup_gyro_b = errors.warmup_gyro_radps * draws[3]
        """Amplitude of the gyro warm-up transient at the first sample, FRD [rad/s] (3,)."""
        self.line_phases = [rng.uniform(0.0, 2.0 * np.pi, (2, 3)) for _ in errors.vibration_lines]
        """Per line: phases [rad] of its specific-force and rate sinusoids per axis, (2, 3)."""
        self._rng = rng
        self._t0_s = None

    def warmup_b(self, t_s) -> np.ndarray:
        """Gyro warm-up transient at ``t_s`` (n,) [s], FRD [rad/s], shape (n, 3)."""
        t = np.asarray(t_s, dtype=float)
        if not self.errors.warmup_gyro_radps:
            return np.zeros((t.size, 3))
        t0 = t[0] if self._t0_s is None else self._t0_s
        return self.warmup_gyro_b * np.exp(-(t - t0) / self.errors.warmup_tau_s)[:, None]

    def apply(self, t_s, f_b, omega_ib_b):
        """
        Return ``(stamp_offsets_s, f_b, omega_ib_b)`` of the next block with the errors added.

        ``t_s`` (n,) sample times [s], continuing the previous block; ``f_b``, ``omega_ib_b``
        (n, 3) FRD [m/s^2], [rad/s]. ``stamp_offsets_s`` (n,) is the jitter to add to the
        stamps (the data are sampled on the regular clock).
        """
        e = self.errors
        t = np.asarray(t_s, dtype=float)
        f = f_b * self.accel_scale + self.accel_offset_b
        w = omega_ib_b + self.gyro_offset_b
        if e.warmup_gyro_radps:
            w = w + self.warmup_b(t)
        if self._t0_s is None and t.size:
            self._t0_s = float(t[0])
        for (frequency_hz, accel_amplitude, gyro_amplitude), phases in zip(e.vibration_lines,
                                                                           self.line_phases):
            arg = 2.0 * np.pi * frequency_hz * t[:, None]
            f = f + accel_amplitude * np.sin(arg + phases[0])
            w = w + gyro_amplitude * np.sin(arg + phases[1])
        if e.gyro_lsb_radps:
            w = np.round(w / e.gyro_lsb_radps) * e.gyro_lsb_radps
        if e.accel_lsb_mps2:
            f = np.round(f / e.accel_lsb_mps2) * e.accel_lsb_mps2
        jitter = (e.stamp_jitter_s * self._rng.standard_normal(t.size) if e.stamp_jitter_s
                  else np.zeros(t.size))
        return jitter, f, w

    def drawn(self) -> dict:
        """Return the drawn errors, JSON-ready (FRD, SI), for a truth record."""
        return {'accel_scale_frd': self.accel_scale.tolist(),
                'accel_offset_frd_mps2': self.accel_offset_b.tolist(),
                'gyro_offset_frd_radps': self.gyro_offset_b.tolist(),
                'warmup_gyro_frd_radps': self.warmup_gyro_b.tolist(),
                'vibration_lines': [list(line) for line in self.errors.vibration_lines],
                'gyro_lsb_radps': self.errors.gyro_lsb_radps,
                'accel_lsb_mps2': self.errors.accel_lsb_mps2,
                'stamp_jitter_s': self.errors.stamp_jitter_s}


def apply(errors: RealErrors, t_s, f_b, omega_ib_b, rng):
    """
    Return ``(stamp_offsets_s, f_b, omega_ib_b)`` with the real part's errors added.

    ``t_s`` (n,) sample times [s]; ``f_b``, ``omega_ib_b`` (n, 3) FRD [m/s^2], [rad/s] of one
    run; ``rng`` a numpy Generator. ``stamp_offsets_s`` (n,) is the jitter to add to the
    stamps (the data are sampled on the regular clock). One record, one draw of the errors
    (:class:`RealErrorModel` for a stream).
    """
    return RealErrorModel(errors, rng).apply(t_s, f_b, omega_ib_b)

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
IMU error specifications and the named sensor grades.

All figures are 1-sigma and SI: accelerometer bias [m/s^2], velocity random walk
[m/s/sqrt(s)], gyro bias [rad/s], angle random walk [rad/sqrt(s)], bias instability (the
steady-state sigma of a first-order Gauss-Markov process) in the bias unit, correlation time [s].
"""

import dataclasses
import math

from insalign_ros.core.nav import units


@dataclasses.dataclass(frozen=True)
class ImuErrorSpec:
    """Stochastic error figures of a 3-axis accelerometer and gyro triad (per axis)."""

    accel_bias_sd: float
    """Turn-on (per-run constant) accelerometer bias [m/s^2]."""
    accel_vrw: float
    """Velocity random walk [m/s/sqrt(s)]."""
    gyro_bias_sd: float
    """Turn-on (per-run constant) gyro bias [rad/s]."""
    gyro_arw: float
    """Angle random walk [rad/sqrt(s)]."""
    accel_bias_instability: float = 0.0
    """Gauss-Markov accelerometer bias instability [m/s^2]; 0 disables it."""
    gyro_bias_instability: float = 0.0
    """Gauss-Markov gyro bias instability [rad/s]; 0 disables it."""
    bias_correlation_time_s: float = 3600.0
    """Correlation time of both Gauss-Markov processes [s]."""

    def validate(self) -> 'ImuErrorSpec':
        """Raise ValueError unless every figure is finite and non-negative."""
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(
                    f'`{field.name}` must be a finite, non-negative number, got {value}')
        if self.bias_correlation_time_s <= 0.0:
            raise ValueError('`bias_correlation_time_s` must be positive seconds, got '
                             f'{self.bias_correlation_time_s}')
        return self

    def accel_noise_sd(self, rate_hz: float) -> float:
        """Per-sample white-noise sigma of specific force at rate_hz [m/s^2]."""
        return self.accel_vrw * math.sqrt(rate_hz)

    def gyro_noise_sd(self, rate_hz: float) -> float:
        """Per-sample white-noise sigma of angular rate at rate_hz [rad/s]."""
        return self.gyro_arw * math.sqrt(rate_hz)


GRADES = {
    # Table 1 of the paper (Fathi et al.).
    'paper': ImuErrorSpec(
        accel_bias_sd=100.0 * units.MICRO_G,
        accel_vrw=0.06 * units.MPS_PER_SQRT_HOUR,
        gyro_bias_sd=0.01 * units.DEG_PER_HOUR,
        gyro_arw=0.01 * units.DEG_PER_SQRT_HOUR),
    # A ring-laser / high-end FOG navigation-grade unit (about 1 nmi/h free inertial).
    'navigation': ImuErrorSpec(
        accel_bias_sd=30.0 * units.MICRO_G,
        accel_vrw=0.02 * units.MPS_PER_SQRT_HOUR,
        gyro_bias_sd=0.005 * units.DEG_PER_HOUR,
        gyro_arw=0.002 * units.DEG_PER_SQRT_HOUR,
        accel_bias_instability=5.0 * units.MICRO_G,
        gyro_bias_instability=0.002 * units.DEG_PER_HOUR),
    # A tactical-grade unit (HG1700 / KVH-class FOG or RLG).
    'tactical': ImuErrorSpec(
        accel_bias_sd=1.0 * units.MILLI_G,
        accel_vrw=0.065 * units.MPS_PER_SQRT_HOUR,
        gyro_bias_sd=1.0 * units.DEG_PER_HOUR,
        gyro_arw=0.125 * units.DEG_PER_SQRT_HOUR,
        accel_bias_instability=50.0 * units.MICRO_G,
        gyro_bias_instability=0.3 * units.DEG_PER_HOUR),
    # An industrial MEMS unit after factory calibration (BMI088 / ADIS-class): it cannot
    # resolve Earth rate, so heading must come from outside.
    'mems': ImuErrorSpec(
        accel_bias_sd=5.0 * units.MILLI_G,
        accel_vrw=0.1 * units.MPS_PER_SQRT_HOUR,
        gyro_bias_sd=36.0 * units.DEG_PER_HOUR,
        gyro_arw=0.3 * units.DEG_PER_SQRT_HOUR,
        accel_bias_instability=50.0 * units.MICRO_G,
        gyro_bias_instability=5.0 * units.DEG_PER_HOUR,
        bias_correlation_time_s=300.0),
}
"""Named sensor grades; paper is Table 1 of the seed paper."""


def grade(name: str) -> ImuErrorSpec:
    """Return the named grade; ValueError lists the known names otherwise."""
    try:
        return GRADES[name]
    except KeyError:
        raise ValueError(
            f'`grade` must be one of {sorted(GRADES)}, got {name!r}') from None

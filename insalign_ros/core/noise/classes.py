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
Noise classes of IMUs: what identified white noise says about the turn-on biases.

Static data identify the white noise (ARW, VRW) and the bias instability of an IMU, but never
its turn-on bias: a constant bias is indistinguishable from the Earth-rate and gravity
components it adds to (D_E goes one-to-one into heading, D_E / (Omega cos L)). The priors of
the turn-on biases therefore come from a table of IMU classes, chosen by the identified noise.

The table is built from :data:`insalign_ros.core.nav.imu_errors.GRADES` (the simulator's grades),
so a class and the grade of the same name can never disagree. All figures are 1-sigma and SI:
ARW [rad/sqrt(s)], VRW [m/s/sqrt(s)], gyro bias [rad/s], accelerometer bias [m/s^2].

Sources of the figures (in the units of the datasheets):

- ``paper``: Table 1 of the seed paper (Fathi et al.): accelerometer bias 100 ug, VRW
  0.06 m/s/sqrt(h); gyro drift 0.01 deg/h, ARW 0.01 deg/sqrt(h). No bias instability given.
- ``navigation``: a ring-laser / high-end FOG navigation-grade unit (about 1 nmi/h free
  inertial; Honeywell HG9900-class: ARW <= 0.002 deg/sqrt(h), bias <= 0.003-0.005 deg/h,
  accelerometer bias about 25-30 ug).
- ``tactical``: Honeywell HG1700-AG58-class gyros (bias 1 deg/h, ARW 0.125 deg/sqrt(h)),
  accelerometer bias 1 mg (KVH 1750 / HG1700 accelerometer class).
- ``mems``: an industrial MEMS unit after factory calibration (ADIS16470-class: ARW
  0.34 deg/sqrt(h), in-run bias stability 8 deg/h; turn-on gyro bias 0.01 deg/s = 36 deg/h,
  accelerometer bias 5 mg). A consumer part such as the BMI088 (gyro 0.014 deg/s/sqrt(Hz) =
  0.84 deg/sqrt(h)) is noisier still and classifies as ``mems`` too.

Decision rule of :func:`classify`: nearest class in log gyro ARW, i.e. the boundary between two
neighbouring classes is the geometric mean of their ARWs (see :data:`BOUNDARIES`). A gyro
noisier than every class is ``mems``; one quieter than every class is the quietest class.
"""

import dataclasses
import math

from insalign_ros.core.nav import units
from insalign_ros.core.nav.imu_errors import GRADES, ImuErrorSpec

_SOURCES = {
    'paper': 'Fathi et al., Table 1 (the seed paper)',
    'navigation': 'navigation-grade RLG/FOG, HG9900-class datasheet',
    'tactical': 'tactical-grade, HG1700-AG58 / KVH-class datasheet',
    'mems': 'industrial MEMS, ADIS16470 / BMI088-class datasheet',
}


@dataclasses.dataclass(frozen=True)
class NoiseClass:
    """The figures that characterize one class of IMU (per axis, 1-sigma, SI)."""

    name: str
    """Class name, also the name of the simulator grade it was built from."""
    gyro_arw: float
    """Gyro angle random walk [rad/sqrt(s)]."""
    accel_vrw: float
    """Accelerometer velocity random walk [m/s/sqrt(s)]."""
    gyro_bias_instability: float
    """Gyro bias instability, steady-state sigma of the Gauss-Markov bias [rad/s]."""
    accel_bias_instability: float
    """Accelerometer bias instability, steady-state sigma of the Gauss-Markov bias [m/s^2]."""
    gyro_bias_sd: float
    """Turn-on (per-run constant) gyro bias prior [rad/s]; static data cannot give it."""
    accel_bias_sd: float
    """Turn-on (per-run constant) accelerometer bias prior [m/s^2]."""
    source: str
    """Where the figures come from."""
    bias_correlation_time_s: float = 3600.0
    """Correlation time of the Gauss-Markov biases [s]."""

    @property
    def spec(self) -> ImuErrorSpec:
        """Return the class's figures as an :class:`ImuErrorSpec` (the simulator grade)."""
        return ImuErrorSpec(
            accel_bias_sd=self.accel_bias_sd, accel_vrw=self.accel_vrw,
            gyro_bias_sd=self.gyro_bias_sd, gyro_arw=self.gyro_arw,
            accel_bias_instability=self.accel_bias_instability,
            gyro_bias_instability=self.gyro_bias_instability,
            bias_correlation_time_s=self.bias_correlation_time_s)


def _from_grade(name: str, spec: ImuErrorSpec) -> NoiseClass:
    return NoiseClass(
        name=name, gyro_arw=spec.gyro_arw, accel_vrw=spec.accel_vrw,
        gyro_bias_instability=spec.gyro_bias_instability,
        accel_bias_instability=spec.accel_bias_instability,
        gyro_bias_sd=spec.gyro_bias_sd, accel_bias_sd=spec.accel_bias_sd,
        source=_SOURCES[name], bias_correlation_time_s=spec.bias_correlation_time_s)


NOISE_CLASSES: dict[str, NoiseClass] = {
    name: _from_grade(name, spec) for name, spec in GRADES.items()}
"""The noise classes keyed mems / tactical / navigation / paper (built from GRADES)."""

_BY_GYRO_ARW = sorted(NOISE_CLASSES.values(), key=lambda c: c.gyro_arw)

BOUNDARIES: tuple = tuple(
    (quiet.name, noisy.name, math.sqrt(quiet.gyro_arw * noisy.gyro_arw))
    for quiet, noisy in zip(_BY_GYRO_ARW[:-1], _BY_GYRO_ARW[1:]))
"""
Decision boundaries (quieter class, noisier class, gyro ARW [rad/sqrt(s)]), quietest first:
the geometric mean of neighbouring classes' ARWs (nearest class in log ARW)."""


def _check_density(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0.0:
        raise ValueError(f'`{name}` must be a finite, non-negative noise density, got {value}')
    return value


def classify(gyro_arw: float, accel_vrw: float | None = None) -> NoiseClass:
    """
    Return the class whose figures best explain the identified noise.

    Parameters
    ----------
    gyro_arw : float
        Identified gyro angle random walk [rad/sqrt(s)] (the noisiest axis is the safe choice:
        the turn-on bias prior grows with the class).
    accel_vrw : float, optional
        Identified velocity random walk [m/s/sqrt(s)]. Checked, but it does not move the
        decision: the classes' VRWs span only a factor 5 and overlap (paper 0.06 vs tactical
        0.065 m/s/sqrt(h)), while their gyro ARWs span a factor 150, and the gyro is what sets
        the heading.

    Returns
    -------
    NoiseClass
        Nearest class in log gyro ARW (boundaries in :data:`BOUNDARIES`); ``mems`` for a gyro
        noisier than any class.

    """
    gyro_arw = _check_density('gyro_arw', gyro_arw)
    if accel_vrw is not None:
        _check_density('accel_vrw', accel_vrw)
    chosen = _BY_GYRO_ARW[0].name
    for _, noisier, boundary in BOUNDARIES:
        if gyro_arw > boundary:
            chosen = noisier
    return NOISE_CLASSES[chosen]


def priors(noise_class: NoiseClass | str) -> dict:
    """
    Turn-on bias priors of a class, with the assumption stated.

    Returns ``gyro_bias_sigma`` [rad/s], ``accel_bias_sigma`` [m/s^2], the same in the
    datasheet units ``gyro_bias_sigma_dph`` [deg/h] and ``accel_bias_sigma_ug`` [micro-g], the
    class ``noise_class`` and ``source`` (e.g. "auto: tactical class").
    """
    if isinstance(noise_class, str):
        try:
            noise_class = NOISE_CLASSES[noise_class]
        except KeyError:
            raise ValueError(f'noise class must be one of {sorted(NOISE_CLASSES)}, '
                             f'got {noise_class!r}') from None
    return {
        'gyro_bias_sigma': noise_class.gyro_bias_sd,
        'accel_bias_sigma': noise_class.accel_bias_sd,
        'gyro_bias_sigma_dph': noise_class.gyro_bias_sd / units.DEG_PER_HOUR,
        'accel_bias_sigma_ug': noise_class.accel_bias_sd / units.MICRO_G,
        'noise_class': noise_class.name,
        'source': f'auto: {noise_class.name} class',
    }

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
Warnings on rest data that look like a unit or frame mistake.

They are warnings, not refusals: the aligner still aligns (it refuses only data that cannot be
aligned at all: a mean specific force that is not gravity, a rate that is turning,
``StaticAligner._rest_check``). Each text names the likely mistake.

- **Rest rate far above Earth rate** plus any plausible gyro bias (the largest turn-on bias of
  the class table, :mod:`insalign_ros.core.noise.classes`, five times over): rates in deg/s
  read as rad/s are 57 times Earth rate; an uncalibrated consumer gyro offset looks the same.
- **Noise beyond any grade**: white noise ten times that of the noisiest class (rates in deg/s,
  accelerations in g, or strong vibration).
- **Given figures the data contradict**: a grade or noise figures given, but the white noise
  identified from the coarse window is :data:`GIVEN_MISMATCH` times larger (a wrong grade, a
  mistyped datasheet): the heading sigma then rests on bias priors of the wrong class.
- **Gravity on the wrong sign of z**: REP-145 ``linear_acceleration`` is specific force, +g on
  z (FLU) when level; -g on z means an IMU mounted upside down, or data that are acceleration
  (gravity subtracted with the other sign) or in an FRD/NED convention.
"""

import numpy as np

from insalign_ros.core.nav import earth, units
from insalign_ros.core.noise.classes import NOISE_CLASSES

RATE_MARGIN = 5.0
"""Rest rates above Earth rate plus this many times the largest class gyro bias warn."""
NOISE_MARGIN = 10.0
"""Noise densities above this many times the noisiest class's warn."""
GIVEN_MISMATCH = 3.0
"""Identified white noise this many times the given figure warns (noise given)."""
_MAX_GYRO_BIAS = max(c.gyro_bias_sd for c in NOISE_CLASSES.values())
REST_RATE_LIMIT = RATE_MARGIN * _MAX_GYRO_BIAS
"""Rest rate beyond Earth rate that no class's gyro bias explains [rad/s]."""
_MAX_ARW = max(c.gyro_arw for c in NOISE_CLASSES.values())
_MAX_VRW = max(c.accel_vrw for c in NOISE_CLASSES.values())


def rest_warnings(f_mean_b, omega_mean_b, estimate=None) -> list:
    """
    Return the warnings on a rest window and its identified noise.

    Warnings for the mean specific force [m/s^2] and rate [rad/s] of a rest window (FRD,
    shape ([runs,] 3)) and the identified noise (a ``NoiseEstimate`` or None).
    """
    f = np.asarray(f_mean_b, dtype=float).reshape(-1, 3)
    w = np.asarray(omega_mean_b, dtype=float).reshape(-1, 3)
    warnings = []
    rate = float(np.max(np.linalg.norm(w, axis=-1)))
    rate_limit = earth.OMEGA_IE + RATE_MARGIN * _MAX_GYRO_BIAS
    if rate > rate_limit:
        warnings.append(
            f'implausible rest rate {rate / units.DEG_PER_HOUR:.4g} deg/h: far above Earth '
            f'rate ({earth.OMEGA_IE / units.DEG_PER_HOUR:.1f} deg/h) plus any plausible gyro '
            f'bias (limit {rate_limit / units.DEG_PER_HOUR:.0f} deg/h). Is angular_velocity in '
            'deg/s instead of rad/s, is the IMU turning, or is the gyro offset uncalibrated?')
    if estimate is not None:
        if estimate.gyro_arw > NOISE_MARGIN * _MAX_ARW:
            warnings.append(
                f'gyro noise {estimate.gyro_arw / units.DEG_PER_SQRT_HOUR:.3g} deg/sqrt(h) is '
                f'beyond any IMU grade (noisiest class {_MAX_ARW / units.DEG_PER_SQRT_HOUR:.2g}):'
                ' is angular_velocity in deg/s, or is the IMU vibrating or moving?')
        if estimate.accel_vrw > NOISE_MARGIN * _MAX_VRW:
            warnings.append(
                f'accelerometer noise {estimate.accel_vrw / units.MPS_PER_SQRT_HOUR:.3g} '
                'm/s/sqrt(h) is beyond any IMU grade (noisiest class '
                f'{_MAX_VRW / units.MPS_PER_SQRT_HOUR:.2g}): strong vibration (an engine '
                'running?), or linear_acceleration not in m/s^2?')
    g = float(np.mean(np.linalg.norm(f, axis=-1)))
    if g > 0.0 and float(np.max(f[:, 2])) > 0.5 * g:
        # FRD z down reads +g (FLU z reads -g): the sensor's up axis points down.
        warnings.append(
            f'gravity is on -z of the IMU frame (linear_acceleration z = '
            f'{-float(f[0, 2]):.2f} m/s^2, REP-145 expects +{g:.2f} when level, FLU): an IMU '
            'mounted upside down, or data that are acceleration instead of specific force or '
            'in an FRD/NED frame. Aligning as given.')
    return warnings


def given_figures_warning(config, estimate) -> str:
    """Warn when the given ARW or VRW is far below what the data show ('' if not)."""
    if estimate is None:
        return ''
    from insalign_ros.core.noise import classes as noise_classes  # the class of what the data show
    found = []
    if estimate.gyro_arw > GIVEN_MISMATCH * config.gyro_arw:
        found.append(f'gyro ARW {estimate.gyro_arw / units.DEG_PER_SQRT_HOUR:.3g} deg/sqrt(h) '
                     f'vs given {config.gyro_arw / units.DEG_PER_SQRT_HOUR:.3g}')
    if estimate.accel_vrw > GIVEN_MISMATCH * config.accel_vrw:
        found.append(f'VRW {estimate.accel_vrw / units.MPS_PER_SQRT_HOUR:.3g} m/s/sqrt(h) vs '
                     f'given {config.accel_vrw / units.MPS_PER_SQRT_HOUR:.3g}')
    if not found:
        return ''
    name = noise_classes.classify(estimate.gyro_arw, estimate.accel_vrw).name
    return ('the given noise figures do not match this IMU: identified ' + ', '.join(found)
            + f' (noise of the {name} class); the bias priors and the heading sigma rest on '
            'the given grade: check it, or give no grade (noise: auto)')

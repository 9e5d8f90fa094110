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
What a rest window says about the IMU's own errors: the gravity norm and the rate offset.

``|mean f| - g`` is the vertical accelerometer error (bias plus scale factor), observed. Real
uncalibrated units are off by percents (Xsens DOT 1-5 %, ADIS16405 1.6 %): up to
:data:`MAX_NORM_ERROR` they are aligned and warned, and unless the user gave calibrated
figures (``noise: given``) the horizontal axes are assumed as far off as the vertical one, so
the tilt sigma covers ``|mean f| - g`` over g. Only what cannot be specific force in m/s^2 is
refused, naming which: near 0 (gravity removed), near 1 (in g), near 2 g (gravity added twice).

A rate offset removed (:mod:`insalign_ros.core.motion.rate_offset`) leaves Earth rate as the
gyro bias uncertainty; one left to the filter widens the bias prior to what the data show.
"""

import dataclasses
import math

import numpy as np

from insalign_ros.core.nav import earth, units
from insalign_ros.core.noise import classes as noise_classes

MAX_NORM_ERROR = 0.12
"""Largest relative error of ``|mean f|`` aligned (a 10 % scale error and some bias)."""
_WARN_NORM_ERROR = 0.005
"""Relative norm errors above this and 3 sigma of the accelerometer bias prior are warned
(0.5 % = 5 mg, the noisiest class's turn-on bias)."""
_NOISE_Z = 5.0
"""Mean rates beyond this many sigmas of their noise count as a bias the data show."""
UNCALIBRATED_ACCEL_SD = 15.0 * units.MILLI_G
"""Horizontal accelerometer bias [m/s^2] assumed, at least, for a unit whose gyro offset had to
be removed: its accelerometers are not calibrated either. Consumer parts' zero-g offset
tolerance is +-40-50 mg (Bosch BMI160 +-40 mg; InvenSense MPU-6050 +-50 mg on x/y), taken as
3 sigma. ``|f| - g`` alone is no floor: it is one axis's error, small by chance as often as
not (preset xsens-dot, 25 single runs: tilt RMS error/sigma 1.95, max 4.8, without this)."""
ACCEL_WANDER_S = 3600.0
"""An uncalibrated MEMS accelerometer's bias walks through its turn-on spread within this
time [s] (warm-up and temperature: the Xsens DOT and ADIS16405 records wander by 0.2-3 mg in
minutes). Without that walk a still record lets the filter split tilt from a body-fixed bias
through weak couplings that the real units' slow wander breaks (1.2 deg of roll on a DOT)."""


def norm_error_sd(config) -> float:
    """
    Return the sigma [m/s^2] of |f| about g before rest has measured it.

    Chosen so that a norm error of :data:`MAX_NORM_ERROR` is within the stationarity
    detector's magnitude threshold (chi-square 1 dof, about 4.2 sigma at its false-alarm rate).
    """
    return MAX_NORM_ERROR * earth.normal_gravity(config.latitude_rad, config.height_m) / 4.0


def gravity_problem(f_mean_b, g) -> str:
    """
    Return why a mean specific force (runs, 3) [m/s^2] cannot be one at rest ('' if it can).

    ``g``: normal gravity [m/s^2].
    """
    norms = np.linalg.norm(np.asarray(f_mean_b, dtype=float).reshape(-1, 3), axis=-1)
    norm = float(norms[np.argmax(np.abs(norms - g))])
    head = f'mean specific force is {norm:.3f} m/s^2, not gravity ({g:.3f})'
    if abs(norm - 1.0) < 0.25:
        return f'{head}: near 1, accelerations in g instead of m/s^2?'
    if norm < 0.5 * g:
        return (f'{head}: near 0, gravity removed (linear acceleration instead of specific '
                'force, REP-145) or no accelerometer data')
    if abs(norm / g - 2.0) < 0.35:
        return f'{head}: near 2 g, gravity added twice (specific force plus gravity)?'
    if abs(norm / g - 1.0) > MAX_NORM_ERROR:
        return (f'{head}: {100.0 * (norm / g - 1.0):+.0f} %, beyond any accelerometer scale '
                'error: accelerations must be m/s^2 with gravity included (REP-145)')
    return ''


def data_priors(config, f_mean_b, omega_mean_b, rate_offset, duration_s, calibrated,
                angular_motion=False):
    """
    Return ``(config, warnings)``: bias priors at least what the rest window shows.

    ``f_mean_b``, ``omega_mean_b`` (runs, 3) FRD: the window's mean specific force [m/s^2]
    and mean rate less any removed offset [rad/s]; ``rate_offset`` the
    :class:`~insalign_ros.core.motion.rate_offset.RateOffset`; ``calibrated``: the user gave
    the noise and bias figures (then the accelerometer prior is theirs, only warned about);
    ``angular_motion``: the window sways (its mean rate is motion, not a bias).
    """
    warnings = []
    g = earth.normal_gravity(config.latitude_rad, config.height_m)
    norms = np.linalg.norm(f_mean_b, axis=-1)
    norm_error = float(np.max(np.abs(norms - g)))
    accel_sd, gyro_sd = config.accel_bias_sd, config.gyro_bias_sd
    if norm_error > max(3.0 * accel_sd, _WARN_NORM_ERROR * g):
        worst = float(norms[np.argmax(np.abs(norms - g))])
        text = (f'mean specific force {worst:.3f} m/s^2 is {100.0 * (worst / g - 1.0):+.1f} % '
                f'off normal gravity ({g:.3f}): an accelerometer scale/bias error of '
                f'{norm_error:.3f} m/s^2 along the vertical; ')
        if calibrated:
            text += ('the given accelerometer bias sigma is taken as calibrated (the tilt '
                     'sigma does not cover a horizontal error of that size)')
        else:
            accel_sd = max(accel_sd, norm_error)
            config = _tilt_prior_for(config, accel_sd, g)
            text += (f'assumed as large on the horizontal axes: the tilt sigma covers '
                     f'{math.degrees(norm_error / g):.2f} deg (give calibrated accelerometer '
                     'figures to narrow it)')
        warnings.append(text)
    accel_rw = config.accel_bias_rw
    if rate_offset.active:
        gyro_sd = max(gyro_sd, earth.OMEGA_IE)
        cls = noise_classes.classify(config.gyro_arw)
        warnings.append(f'{rate_offset.warning()}; beyond the prior of the {cls.name} class '
                        f'({config.gyro_bias_sd / units.DEG_PER_HOUR:.3g} deg/h)')
        if not warnings[0].startswith('mean specific force'):  # an uncalibrated unit: say it
            worst = float(norms[np.argmax(np.abs(norms - g))])
            warnings.insert(0, f'mean specific force {worst:.3f} m/s^2 is '
                               f'{100.0 * (worst / g - 1.0):+.2f} % off normal gravity '
                               f'({g:.3f}): within the accelerometer bias prior')
        if not calibrated:
            if accel_sd < UNCALIBRATED_ACCEL_SD:
                accel_sd = UNCALIBRATED_ACCEL_SD
                config = _tilt_prior_for(config, accel_sd, g)
                warnings.append(
                    f'uncalibrated gyros: the accelerometers are taken as uncalibrated too, '
                    f'horizontal bias {accel_sd / units.MILLI_G:.0f} mg at least: the tilt '
                    f'sigma covers {math.degrees(accel_sd / g):.2f} deg (give calibrated '
                    'accelerometer figures to narrow it)')
            accel_rw = max(accel_rw, max(accel_sd, norm_error) / math.sqrt(ACCEL_WANDER_S))
    if (accel_sd, gyro_sd, accel_rw) != (config.accel_bias_sd, config.gyro_bias_sd,
                                         config.accel_bias_rw):
        config = dataclasses.replace(config, accel_bias_sd=accel_sd, gyro_bias_sd=gyro_sd,
                                     accel_bias_rw=accel_rw)
    return config, warnings


def _tilt_prior_for(config, accel_sd, g):
    """
    Return ``config`` with a tilt prior wide enough for an accelerometer bias of ``accel_sd``.

    The coarse tilt came from these accelerometers: not independent of their bias. A wide tilt
    prior (3 ``accel_sd / g``) leaves the tilt to the ZUPT, which then carries the bias sigma.
    """
    tilt_sd = max(config.initial_attitude_sd_rad[0], 3.0 * accel_sd / g)
    return dataclasses.replace(config, initial_attitude_sd_rad=(
        tilt_sd, tilt_sd, config.initial_attitude_sd_rad[2]))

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
The options of the aligner: one definition shared by ``insalign align`` and ``fine_alignment``.

Every option is declared once in :data:`OPTIONS` with its unit in its name, as for the
simulator (:mod:`insalign_ros.options.sim`; both use :class:`insalign_ros.options.Option`):
the CLI derives its flags from it, the node its ROS parameters, and :func:`alignment_config`
turns the values into the core's SI :class:`~insalign_ros.core.config.AlignmentConfig`.
This module is ROS-free.
Defaults are the paper's (Table 1, eq. 33-36), except the noise: with no grade and no noise
figure given, ``noise: auto`` identifies the white noise from the data and takes the bias priors
from the class table (:mod:`insalign_ros.core.noise.online`); ``grade: paper`` (or
``noise: given``) is the paper's Table 1.
"""

import dataclasses
import math

from insalign_ros.core.config import (AlignmentConfig, COARSE_PRIORS, HEADING_MODELS,
                                      ZERO_RATE_MODES)
from insalign_ros.core.nav import imu_errors, units
from insalign_ros.options import ConfigError, Option

INITIAL_ATTITUDE_MODES = ('coarse', 'given', 'coarse_with_heading')
"""``coarse``: analytic coarse alignment; ``given``: initial_roll/pitch/heading_deg;
``coarse_with_heading``: coarse roll and pitch, initial_heading_deg as heading."""

_BIG = 1e9
_PAPER = AlignmentConfig(latitude_rad=0.0)
NOISE_MODES = ('auto', 'given')
"""``auto``: white noise identified from the data, bias priors from the class table (the
default when no grade and no figure is given); ``given``: a grade or the figures (unset
figures are the paper's Table 1)."""
PAPER_FIGURES = {
    'accel_vrw_mps_sqrth': _PAPER.accel_vrw / units.MPS_PER_SQRT_HOUR,
    'gyro_arw_dpsh': _PAPER.gyro_arw / units.DEG_PER_SQRT_HOUR,
    'accel_bias_sigma_ug': _PAPER.accel_bias_sd / units.MICRO_G,
    'gyro_bias_sigma_dph': _PAPER.gyro_bias_sd / units.DEG_PER_HOUR,
}
"""The noise figures an unset option stands for with ``noise: given`` (Table 1, eq. 35)."""
_FIGURE_UNSET = 'identified (noise: auto), else Table 1: '
_PRIOR_UNSET = 'the class of the identified noise (noise: auto), else Table 1: '

_TABLE = (
    Option('latitude_deg', float, None, 'deg', 'geodetic latitude of the IMU (required, unless '
           'a sensor_msgs/NavSatFix gives the site)', -90.0, 90.0, unset_means=''),
    Option('longitude_deg', float, 0.0, 'deg', 'longitude, east positive', -180.0, 180.0),
    Option('height_m', float, 0.0, 'm', 'height above the WGS-84 ellipsoid', -1e4, 1e5,
           exclusive_minimum=True, exclusive_maximum=True),
    Option('filter_period_s', float, 1.0, 's', 'Kalman filter period (the INS runs at the IMU '
           'rate)', 0.0, 60.0, exclusive_minimum=True),
    Option('noise', str, 'auto', '', 'noise model: auto (white noise identified from the '
           'data, turn-on bias priors from the class of that noise, stated in the status) or '
           'given (grade or the figures below); a grade or any figure given means given'),
    Option('grade', str, '', '', 'take every noise figure below from a sensor grade ('
           + ', '.join(sorted(imu_errors.GRADES)) + '); empty = auto or the figures as given'),
    Option('accel_vrw_mps_sqrth', float, None, 'm/s/sqrt(h)', 'velocity random walk (eq. 33)',
           0.0, _BIG, unset_means=_FIGURE_UNSET + '0.06'),
    Option('gyro_arw_dpsh', float, None, 'deg/sqrt(h)', 'angle random walk (eq. 33)', 0.0,
           _BIG, unset_means=_FIGURE_UNSET + '0.01'),
    Option('accel_bias_sigma_ug', float, None, 'ug',
           'initial 1-sigma of the accelerometer bias states (eq. 35: 0.001 m/s^2)', 0.0, _BIG,
           unset_means=_PRIOR_UNSET + f'{PAPER_FIGURES["accel_bias_sigma_ug"]:.6g}'),
    Option('gyro_bias_sigma_dph', float, None, 'deg/h', 'initial 1-sigma of the gyro drift '
           'states (Table 1)', 0.0, _BIG, unset_means=_PRIOR_UNSET + '0.01'),
    Option('zupt_sigma_mps', float, 0.01, 'm/s', 'zero-velocity measurement 1-sigma (eq. 34)',
           0.0, 100.0, exclusive_minimum=True),
    Option('initial_tilt_sigma_deg', float, 1.0, 'deg', 'initial roll/pitch error 1-sigma '
           '(eq. 35)', 0.0, 90.0, exclusive_minimum=True),
    Option('initial_heading_sigma_deg', float, 1.0, 'deg', 'initial heading error 1-sigma '
           '(eq. 35; coarse alignment may raise it)', 0.0, 180.0, exclusive_minimum=True),
    Option('heading_model', str, 'constant', '', 'error model of heading references: '
           'constant (a fixed unknown offset) or white (independent at every update, the '
           "paper's)"),
    Option('bias_feedback', bool, False, '', 'feed estimated biases back into the IMU data'),
    Option('initial_attitude', str, 'coarse', '', 'how fine alignment starts: '
           + ', '.join(INITIAL_ATTITUDE_MODES)),
    Option('coarse_duration_s', float, 10.0, 's', 'length of the analytic coarse alignment',
           0.0, 3600.0, exclusive_minimum=True),
    Option('coarse_max_duration_s', float, 120.0, 's', 'longest coarse window when angular '
           'motion (sway) needs inertial-frame alignment', 0.0, 3600.0, exclusive_minimum=True),
    Option('initial_roll_deg', float, 0.0, 'deg', 'initial roll (initial_attitude: given)',
           -180.0, 180.0),
    Option('initial_pitch_deg', float, 0.0, 'deg', 'initial pitch (initial_attitude: given)',
           -90.0, 90.0, exclusive_minimum=True, exclusive_maximum=True),
    Option('initial_heading_deg', float, 0.0, 'deg', 'initial heading, clockwise from true '
           'north (initial_attitude: given, coarse_with_heading)', -360.0, 360.0),
    Option('zero_rate', str, 'auto', '', 'zero-angular-rate aid (at rest the attitude is '
           'constant): auto (its noise identified from the data), on (noise '
           "zero_rate_sigma_urad) or off (the paper's ZUPT-only filter)"),
    Option('zero_rate_sigma_urad', float, 0.1, 'urad', 'angular disturbance of the body per '
           'filter interval: the noise of the zero-rate aid when on, its floor when auto',
           0.0, 1e6, exclusive_minimum=True),
    Option('coarse_prior', str, 'window', '', 'heading prior of fine alignment after coarse '
           "alignment: window (the coarse window's own sigma) or paper (at least "
           'initial_heading_sigma_deg)'),
    Option('zupt_gate_nis', float, 30.0, '', 'ZUPTs with a larger NIS are rejected as motion '
           '(chi-square, 3 dof; 0 = never)', 0.0, _BIG),
    Option('stationarity_detector', bool, True, '', 'decide rest / moving on the raw IMU: '
           'moving intervals get no ZUPT and moves up to max_motion_s keep the alignment '
           '(false: the ZUPT gate alone restarts after 10 rejections)'),
    Option('stationarity_false_alarm', float, 1e-4, '', 'probability that the detector calls '
           'a filter interval at rest moving', 0.0, 1.0, exclusive_minimum=True,
           exclusive_maximum=True),
    Option('rest_max_rate_dps', float, 1.7, 'deg/s', 'rotation slower than this '
           'counts as rest (wave and wind sway)', 0.0, 1e3, exclusive_minimum=True),
    Option('max_motion_s', float, 30.0, 's', 'longest move the alignment coasts through; a '
           'longer one restarts it', 0.0, 1e6),
    Option('aligned_tilt_sigma_deg', float, 0.5, 'deg', 'roll/pitch 1-sigma below which the '
           'attitude counts as aligned', 0.0, 90.0, exclusive_minimum=True),
    Option('aligned_heading_sigma_deg', float, 1.0, 'deg', 'heading 1-sigma below which the '
           'heading counts as aligned', 0.0, 180.0, exclusive_minimum=True),
    Option('max_gap_s', float, 1.0, 's', 'a stamp gap longer than this restarts the filter '
           'intervals', 0.0, 3600.0, exclusive_minimum=True),
    Option('time_jump_back_s', float, 1.0, 's', 'a stamp this far behind the last one resets '
           'the alignment (looping bag)', 0.0, 3600.0, exclusive_minimum=True),
)
# A flag left out of `insalign align` is 'not given' (None): the grade, explicit figures and
# the initial attitude are resolved together in values_from_args / alignment_config.
OPTIONS = tuple(dataclasses.replace(option, flag_unset_is_none=True) for option in _TABLE)
OPTIONS_BY_NAME = {option.name: option for option in OPTIONS}


def check_heading_request(heading_deg, sigma_deg) -> None:
    """
    Raise ``ValueError`` (the reason as text) unless a known heading is valid.

    A ``~/set_heading`` request or ``insalign align --heading-deg`` (degrees, sigma > 0).
    """
    if not math.isfinite(heading_deg):
        raise ValueError(f'heading_deg must be finite, got {heading_deg}')
    if not -360.0 <= heading_deg <= 360.0:
        raise ValueError(f'heading_deg must be within [-360, 360] deg, got {heading_deg:g}')
    if not (math.isfinite(sigma_deg) and sigma_deg > 0.0):
        raise ValueError(f'sigma_deg must be a positive finite angle [deg], got {sigma_deg}')


PLACEHOLDER_LATITUDE_DEG = 45.0
"""Latitude of the configuration when none is given and the gyros are to measure it."""


def check_values(values: dict, latitude_optional=False) -> dict:
    """
    Every option's value checked (``ConfigError`` on the first bad one), defaults filled.

    ``latitude_optional``: a missing latitude is left None (the gyros are to measure it).
    """
    checked = {}
    for option in OPTIONS:
        checked[option.name] = option.check(values.get(option.name, option.default))
    if checked['latitude_deg'] is None and not latitude_optional:
        raise ConfigError(OPTIONS_BY_NAME['latitude_deg'],
                          'is required: heading from gyrocompassing needs it (cos L)')
    for name, choices in (('heading_model', HEADING_MODELS), ('noise', NOISE_MODES),
                          ('initial_attitude', INITIAL_ATTITUDE_MODES),
                          ('zero_rate', ZERO_RATE_MODES), ('coarse_prior', COARSE_PRIORS)):
        if checked[name] not in choices:
            raise ConfigError(OPTIONS_BY_NAME[name],
                              f'must be one of {", ".join(choices)}, got {checked[name]!r}')
    if checked['grade'] and checked['grade'] not in imu_errors.GRADES:
        raise ConfigError(OPTIONS_BY_NAME['grade'], 'must be empty or one of '
                          f'{", ".join(sorted(imu_errors.GRADES))}, got {checked["grade"]!r}')
    return checked


def noise_is_auto(values: dict) -> bool:
    """``noise: auto`` and neither a grade nor any noise figure given (checked values)."""
    return (values['noise'] == 'auto' and not values['grade']
            and all(values[name] is None for name in PAPER_FIGURES))


def alignment_config(values: dict, latitude_optional=False) -> AlignmentConfig:
    """
    Return the core configuration (SI) from option values; ``ConfigError`` if any is invalid.

    ``latitude_optional``: without a latitude the aligner uses the one the gyros measure
    (``latitude_known`` False; refused if they cannot resolve Earth rate).
    """
    v = check_values(values, latitude_optional)
    latitude_known = v['latitude_deg'] is not None
    if not latitude_known:
        v['latitude_deg'] = PLACEHOLDER_LATITUDE_DEG
    auto = noise_is_auto(v)
    figures = {name: PAPER_FIGURES[name] if v[name] is None else v[name]
               for name in PAPER_FIGURES}
    initial_rph = None
    if v['initial_attitude'] == 'given':
        initial_rph = (math.radians(v['initial_roll_deg']), math.radians(v['initial_pitch_deg']),
                       math.radians(v['initial_heading_deg']))
    elif v['initial_attitude'] == 'coarse_with_heading':
        initial_rph = (0.0, 0.0, math.radians(v['initial_heading_deg']))
    config = AlignmentConfig(
        latitude_rad=math.radians(v['latitude_deg']), latitude_known=latitude_known,
        longitude_rad=math.radians(v['longitude_deg']), height_m=v['height_m'],
        filter_period_s=v['filter_period_s'],
        accel_vrw=figures['accel_vrw_mps_sqrth'] * units.MPS_PER_SQRT_HOUR,
        gyro_arw=figures['gyro_arw_dpsh'] * units.DEG_PER_SQRT_HOUR,
        accel_bias_sd=figures['accel_bias_sigma_ug'] * units.MICRO_G,
        gyro_bias_sd=figures['gyro_bias_sigma_dph'] * units.DEG_PER_HOUR, noise_auto=auto,
        initial_attitude_sd_rad=(math.radians(v['initial_tilt_sigma_deg']),) * 2
        + (math.radians(v['initial_heading_sigma_deg']),),
        zupt_sigma_mps=v['zupt_sigma_mps'], heading_model=v['heading_model'],
        bias_feedback=v['bias_feedback'],
        coarse_duration_s=0.0 if v['initial_attitude'] == 'given' else v['coarse_duration_s'],
        coarse_max_duration_s=max(v['coarse_max_duration_s'], v['coarse_duration_s']),
        initial_rph_rad=initial_rph, zupt_gate_nis=v['zupt_gate_nis'],
        stationarity_detector=v['stationarity_detector'],
        stationarity_false_alarm=v['stationarity_false_alarm'],
        rest_max_rate_radps=math.radians(v['rest_max_rate_dps']),
        max_motion_s=v['max_motion_s'],
        aligned_tilt_sd_rad=math.radians(v['aligned_tilt_sigma_deg']),
        aligned_heading_sd_rad=math.radians(v['aligned_heading_sigma_deg']),
        max_gap_s=v['max_gap_s'], time_jump_back_s=v['time_jump_back_s'],
        zero_rate=v['zero_rate'], zero_rate_sigma_rad=v['zero_rate_sigma_urad'] * 1e-6,
        coarse_prior=v['coarse_prior'])
    if v['grade']:
        config = config.with_sensor(imu_errors.grade(v['grade']))
    try:
        return config.validate()
    except ValueError as err:
        raise ConfigError(None, str(err)) from None


def add_arguments(parser, skip=()) -> None:
    """One argparse flag per option (dest = option name); a flag left out is None = not given."""
    for option in OPTIONS:
        if option.name not in skip:
            option.add_argument(parser)


def values_from_args(args) -> dict:
    """Option values given on the command line (unset ones are left to the defaults)."""
    values = {o.name: getattr(args, o.name) for o in OPTIONS
              if getattr(args, o.name, None) is not None}
    heading_given = 'initial_heading_deg' in values
    tilt_given = 'initial_roll_deg' in values or 'initial_pitch_deg' in values
    if 'initial_attitude' not in values and (heading_given or tilt_given):
        values['initial_attitude'] = 'given' if tilt_given else 'coarse_with_heading'
    return values

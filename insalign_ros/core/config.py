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
"""Configuration of the static aligner; defaults are the paper's (Table 1, eq. 33-36)."""

import dataclasses
import math

from insalign_ros.core.nav import earth, units
from insalign_ros.core.nav.imu_errors import ImuErrorSpec

HEADING_MODELS = ('constant', 'white')
"""How the error of a heading reference behaves.

``white``: an independent error at every update (the paper's eq. 36); the heading sigma then
falls far below the reference's own sigma. ``constant``: the reference is off by one fixed,
unknown amount (a runway direction known to 0.1 deg); the filter carries it as a state.
"""

COARSE_PRIORS = ('window', 'paper')
"""Heading prior of fine alignment after coarse alignment: the coarse window's own sigma, or
at least ``initial_attitude_sd_rad`` (eq. 35), as before the zero-rate work."""
ZERO_RATE_MODES = ('auto', 'on', 'off')
"""Zero-angular-rate aid: ``on``: always, noise ``zero_rate_sigma_rad``; ``auto``: noise
identified from the data (at least ``zero_rate_sigma_rad``); ``off``: the paper's filter (ZUPT
only)."""


@dataclasses.dataclass(frozen=True)
class AlignmentConfig:
    """Everything the aligner needs; SI units, angles in radians."""

    latitude_rad: float
    longitude_rad: float = 0.0
    height_m: float = 0.0
    filter_period_s: float = 1.0
    """Kalman filter period [s] (the paper's 1 s); the INS runs at the IMU rate."""
    accel_vrw: float = 0.06 * units.MPS_PER_SQRT_HOUR
    """Velocity random walk, process noise of eq. 33 [m/s/sqrt(s)]."""
    gyro_arw: float = 0.01 * units.DEG_PER_SQRT_HOUR
    """Angle random walk, process noise of eq. 33 [rad/sqrt(s)]."""
    accel_bias_sd: float = 0.001
    """Initial sigma of the accelerometer bias states, eq. 35 [m/s^2]."""
    gyro_bias_sd: float = 0.01 * units.DEG_PER_HOUR
    """Initial sigma of the gyro drift states [rad/s]. Eq. 35 prints (0.01 pi/3600 rad/s)^2,
    which is 1.8 deg/h; Table 1 says 0.01 deg/h, which we use."""
    accel_bias_rw: float = 0.0
    """Random walk of the accelerometer bias states [m/s^2/sqrt(s)]; 0 = random constant."""
    gyro_bias_rw: float = 0.0
    """Random walk of the gyro drift states [rad/s/sqrt(s)]; 0 = random constant."""
    initial_velocity_sd: float = 1.0
    """Initial velocity-error sigma, eq. 35 [m/s]."""
    initial_attitude_sd_rad: tuple = (units.DEG, units.DEG, units.DEG)
    """Initial roll/pitch/heading error sigmas (phi_N, phi_E, phi_D), eq. 35 [rad]."""
    zupt_sigma_mps: float = 0.01
    """ZUPT measurement sigma per axis, eq. 34 [m/s]."""
    heading_model: str = 'constant'
    """Default error model of heading references, see ``HEADING_MODELS``."""
    heading_white_fraction: float = 0.05
    """With the ``constant`` model, the white (update-to-update) part of the reference error
    as a fraction of its sigma; it keeps repeated identical updates well conditioned."""
    bias_feedback: bool = False
    """Feed estimated biases back into the IMU data (the paper leaves them in the state)."""
    coarse_duration_s: float = 10.0
    """Length of the analytic coarse alignment at rest [s]; 0 = start from
    ``initial_rph_rad``."""
    coarse_max_duration_s: float = 120.0
    """Longest the coarse window is extended when angular motion (sway) hides the heading
    from mean rates [s]; past it the heading is declared unknown."""
    initial_rph_rad: tuple | None = None
    """Roll, pitch, heading to start fine alignment from [rad], instead of coarse alignment.
    With coarse alignment, a heading here replaces the coarse heading (roll/pitch stay)."""
    heading_resolvable_sd_rad: float = 10.0 * units.DEG
    """Coarse heading is trusted only when its predicted sigma is below this [rad]."""
    sway_heading_sd_rad: float = 3.0 * units.DEG
    """Under angular motion (sway) the coarse window is extended (up to
    ``coarse_max_duration_s``) until its inertial-frame heading sigma is below this [rad].
    An EKF started further off in heading ends with its tilt overconfident: 50 swaying runs
    (mismatch study, paper + sway) gave a pitch RMS(error/sigma) of 1.21-1.28 from 10 deg and
    1.00-1.11 from 3 deg, for a window of 26 s instead of 12 s."""
    zupt_gate_nis: float = 30.0
    """ZUPTs whose NIS exceeds this are rejected as motion (chi-square, 3 dof; 0 = never)."""
    motion_reset_count: int = 10
    """After this many consecutive rejected ZUPTs the aligner restarts at coarse (with the
    stationarity detector: rejected while the detector calls the IMU at rest)."""
    stationarity_detector: bool = True
    """Decide rest / moving per interval on the raw IMU
    (:mod:`insalign_ros.core.motion.stationarity`):
    moving intervals get no ZUPT, the INS coasts and moves up to ``max_motion_s`` keep the
    alignment. False: the ZUPT gate alone, restarting after ``motion_reset_count`` rejections."""
    stationarity_false_alarm: float = 1e-4
    """Probability that the detector calls a window at rest moving (per window and run)."""
    rest_max_rate_radps: float = 1.7 * units.DEG
    """Rotation slower than this counts as rest (wave and wind sway) [rad/s]."""
    max_motion_s: float = 30.0
    """Longest motion the alignment coasts through [s]; a longer one restarts it."""
    aligned_tilt_sd_rad: float = 0.5 * units.DEG
    """Roll and pitch sigmas below which the attitude counts as aligned [rad]."""
    aligned_heading_sd_rad: float = 1.0 * units.DEG
    """Heading sigma below which the heading counts as aligned [rad]."""
    max_gap_s: float = 1.0
    """A stamp gap longer than this restarts the filter intervals (covariance propagated)."""
    time_jump_back_s: float = 1.0
    """A stamp this far behind the last one is a time jump (looping bag): full reset."""
    latitude_known: bool = True
    """False: ``latitude_rad`` is a placeholder, the latitude the gyros measure is used (they
    must resolve Earth rate: :mod:`insalign_ros.core.alignment.earth_check`)."""
    noise_auto: bool = False
    """``noise: auto``: identify the white noise from the data and take the bias priors
    from the class table (core/noise/online.py); the noise figures above are then replaced
    at the end of the coarse window. False: the figures above as given."""
    adapt_noise: bool = True
    """Inflate the noise when the NIS monitor finds the filter overconfident
    (core/noise/nis_monitor.py)."""

    coarse_prior: str = 'window'
    """Heading prior of fine alignment after coarse alignment: ``window`` (the coarse window's
    own predicted sigma) or ``paper`` (at least ``initial_attitude_sd_rad``, eq. 35)."""
    zero_rate: str = 'auto'
    """The zero-angular-rate aid (:mod:`insalign_ros.core.ekf.zero_rate`): ``auto`` (noise
    identified from the data), ``on`` (noise ``zero_rate_sigma_rad``) or ``off``."""
    zero_rate_sigma_rad: float = 1e-7
    """Angular disturbance of the body per filter interval [rad]: the aid's measurement noise
    with ``zero_rate: on``, its floor with ``auto`` (1e-7: a still body on a floor)."""

    def validate(self) -> 'AlignmentConfig':
        """Raise ``ValueError`` on any out-of-range value, naming it."""
        earth.check_latitude(self.latitude_rad)
        if abs(math.cos(self.latitude_rad)) < 1e-3:
            raise ValueError('`latitude` at a pole: heading is '
                             'undefined (cos L = 0)')
        positive = ('filter_period_s', 'zupt_sigma_mps', 'coarse_max_duration_s',
                    'initial_velocity_sd',
                    'heading_white_fraction', 'max_gap_s', 'time_jump_back_s',
                    'heading_resolvable_sd_rad', 'sway_heading_sd_rad', 'aligned_tilt_sd_rad',
                    'aligned_heading_sd_rad',
                    'rest_max_rate_radps')
        non_negative = ('accel_vrw', 'gyro_arw', 'accel_bias_sd', 'gyro_bias_sd',
                        'accel_bias_rw', 'gyro_bias_rw', 'coarse_duration_s', 'zupt_gate_nis',
                        'height_m', 'longitude_rad', 'max_motion_s')
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'`{name}` must be a positive finite number, got {value}')
        for name in non_negative:
            value = getattr(self, name)
            signed = name in ('height_m', 'longitude_rad')
            if not math.isfinite(value) or (value < 0.0 and not signed):
                raise ValueError(f'`{name}` must be finite and non-negative, got {value}')
        if len(self.initial_attitude_sd_rad) != 3 or not all(
                math.isfinite(v) and v > 0.0 for v in self.initial_attitude_sd_rad):
            raise ValueError('`initial_attitude_sd_rad` must be three positive sigmas [rad]')
        if self.heading_model not in HEADING_MODELS:
            raise ValueError(f'`heading_model` must be one of {HEADING_MODELS}, got '
                             f'{self.heading_model!r}')
        if self.initial_rph_rad is not None and (len(self.initial_rph_rad) != 3 or not all(
                math.isfinite(v) for v in self.initial_rph_rad)):
            raise ValueError('`initial_rph_rad` must be three finite angles [rad]')
        if self.coarse_prior not in COARSE_PRIORS:
            raise ValueError(f'`coarse_prior` must be one of {COARSE_PRIORS}, got '
                             f'{self.coarse_prior!r}')
        if self.zero_rate not in ZERO_RATE_MODES:
            raise ValueError(f'`zero_rate` must be one of {ZERO_RATE_MODES}, got '
                             f'{self.zero_rate!r}')
        if not (math.isfinite(self.zero_rate_sigma_rad) and self.zero_rate_sigma_rad > 0.0):
            raise ValueError('`zero_rate_sigma_rad` must be a positive finite angle, got '
                             f'{self.zero_rate_sigma_rad}')
        if self.motion_reset_count < 1:
            raise ValueError('`motion_reset_count` must be at least 1')
        if not 0.0 < self.stationarity_false_alarm < 1.0:
            raise ValueError('`stationarity_false_alarm` must be in (0, 1), got '
                             f'{self.stationarity_false_alarm}')
        return self

    def with_sensor(self, spec: ImuErrorSpec) -> 'AlignmentConfig':
        """Return the same configuration with the noise and bias figures of an IMU grade."""
        tau = spec.bias_correlation_time_s
        return dataclasses.replace(
            self, accel_vrw=spec.accel_vrw, gyro_arw=spec.gyro_arw,
            accel_bias_sd=math.hypot(spec.accel_bias_sd, spec.accel_bias_instability),
            gyro_bias_sd=math.hypot(spec.gyro_bias_sd, spec.gyro_bias_instability),
            accel_bias_rw=spec.accel_bias_instability * math.sqrt(2.0 / tau),
            gyro_bias_rw=spec.gyro_bias_instability * math.sqrt(2.0 / tau))

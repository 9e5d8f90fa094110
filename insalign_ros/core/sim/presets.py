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
Simulator presets named after real parts (issue 14, item 6).

Each preset is a grade (:class:`~insalign_ros.core.nav.imu_errors.ImuErrorSpec`: white noise,
turn-on bias, in-run instability) plus what the part really does on a bench or in a parked
vehicle (:class:`~insalign_ros.core.sim.sensor_errors.RealErrors`). Figures are the
manufacturers' published typical values, rounded (check the current datasheet revision before
quoting them elsewhere); uncalibrated turn-on offsets and norm errors of the consumer and
industrial parts are what the recordings in ``../shared/real/`` show.
"""

import dataclasses

from insalign_ros.core.nav import units
from insalign_ros.core.nav.imu_errors import ImuErrorSpec
from insalign_ros.core.sim.disturbances import Disturbances
from insalign_ros.core.sim.sensor_errors import RealErrors

PRESETS = {
    # Xsens DOT (consumer MEMS, uncalibrated as the user meets it). Noise: the DOT records of
    # ../shared/real (0.05 deg/s per sample at 120 Hz: 0.27 deg/sqrt(h); 0.01 m/s^2 per sample:
    # 0.055 m/s/sqrt(h)); Xsens MTi-1-series datasheet in-run gyro bias stability 10 deg/h.
    # Offsets 0.3-4 deg/s and |f| 1-4 % off g: the five records.
    'xsens-dot': (ImuErrorSpec(
        accel_bias_sd=5.0 * units.MILLI_G, accel_vrw=0.06 * units.MPS_PER_SQRT_HOUR,
        gyro_bias_sd=36.0 * units.DEG_PER_HOUR, gyro_arw=0.3 * units.DEG_PER_SQRT_HOUR,
        accel_bias_instability=0.1 * units.MILLI_G,
        gyro_bias_instability=10.0 * units.DEG_PER_HOUR,
        bias_correlation_time_s=300.0), RealErrors(
        gyro_offset_sd_radps=1.5 * units.DEG, accel_scale_sd=0.015,
        accel_offset_sd_mps2=10.0 * units.MILLI_G, warmup_gyro_radps=0.02 * units.DEG,
        warmup_tau_s=60.0, stamp_jitter_s=0.2e-3)),
    # Analog Devices ADIS16405 datasheet (rev. B): gyro noise density 0.05 deg/s/sqrt(Hz)
    # (the record: 0.35-0.43 deg/s per sample at 100 Hz, 2 deg/sqrt(h) identified), in-run bias
    # stability 0.007 deg/s, initial bias error +-3 deg/s, gyro LSB 0.05 deg/s; accelerometer
    # VRW 0.2 m/s/sqrt(h), LSB 3.33 mg; the record's |f| is 1.6 % off g.
    'adis16405': (ImuErrorSpec(
        accel_bias_sd=5.0 * units.MILLI_G, accel_vrw=0.2 * units.MPS_PER_SQRT_HOUR,
        gyro_bias_sd=36.0 * units.DEG_PER_HOUR, gyro_arw=2.0 * units.DEG_PER_SQRT_HOUR,
        accel_bias_instability=0.2 * units.MILLI_G,
        gyro_bias_instability=0.007 * units.DEG,
        bias_correlation_time_s=300.0), RealErrors(
        gyro_offset_sd_radps=0.35 * units.DEG, accel_scale_sd=0.01,
        accel_offset_sd_mps2=5.0 * units.MILLI_G, gyro_lsb_radps=0.05 * units.DEG,
        accel_lsb_mps2=3.33 * units.MILLI_G)),
    # Analog Devices ADIS16470 datasheet (rev. A): ARW 0.34 deg/sqrt(h), in-run bias stability
    # 8 deg/h, VRW 0.037 m/s/sqrt(h), accelerometer in-run bias stability 13 ug; factory
    # calibrated, offsets of a few 0.1 deg/s remain at turn-on.
    'adis16470': (ImuErrorSpec(
        accel_bias_sd=2.0 * units.MILLI_G, accel_vrw=0.037 * units.MPS_PER_SQRT_HOUR,
        gyro_bias_sd=36.0 * units.DEG_PER_HOUR, gyro_arw=0.34 * units.DEG_PER_SQRT_HOUR,
        accel_bias_instability=13.0 * units.MICRO_G,
        gyro_bias_instability=8.0 * units.DEG_PER_HOUR, bias_correlation_time_s=300.0),
        RealErrors(gyro_offset_sd_radps=0.1 * units.DEG, accel_scale_sd=0.002,
                   gyro_lsb_radps=0.1 * units.DEG / 65536.0)),
    # Safran Sensonor STIM300 datasheet (TS1524): ARW 0.15 deg/sqrt(h), bias instability
    # 0.5 deg/h, VRW 0.07 m/s/sqrt(h), accelerometer bias instability 0.05 mg; a parked
    # vehicle's engine lines at non-integer frequencies.
    'stim300': (ImuErrorSpec(
        accel_bias_sd=1.0 * units.MILLI_G, accel_vrw=0.07 * units.MPS_PER_SQRT_HOUR,
        gyro_bias_sd=1.0 * units.DEG_PER_HOUR, gyro_arw=0.15 * units.DEG_PER_SQRT_HOUR,
        accel_bias_instability=0.05 * units.MILLI_G,
        gyro_bias_instability=0.5 * units.DEG_PER_HOUR), RealErrors(
        vibration_lines=((14.7, 0.05, 0.002 * units.DEG), (22.1, 0.03, 0.001 * units.DEG)),
        stamp_jitter_s=0.05e-3)),
    # Honeywell HG4930 datasheet: ARW 0.04 deg/sqrt(h), in-run bias stability 0.25 deg/h,
    # VRW 0.03 m/s/sqrt(h), accelerometer in-run bias stability 0.025 mg.
    'hg4930': (ImuErrorSpec(
        accel_bias_sd=1.0 * units.MILLI_G, accel_vrw=0.03 * units.MPS_PER_SQRT_HOUR,
        gyro_bias_sd=1.0 * units.DEG_PER_HOUR, gyro_arw=0.04 * units.DEG_PER_SQRT_HOUR,
        accel_bias_instability=25.0 * units.MICRO_G,
        gyro_bias_instability=0.25 * units.DEG_PER_HOUR), RealErrors(
        vibration_lines=((17.3, 0.05, 0.001 * units.DEG),))),
    # Navigation-grade ring-laser unit (Honeywell HG9900 class: ARW 0.002 deg/sqrt(h), bias
    # 0.003 deg/h, accelerometer bias 25 ug) in a parked vehicle, engine running: lines near
    # 15 and 22 Hz as in the record; its 98-Hz line is moved to 43.7 Hz, below the
    # Nyquist frequency of the studies' 100-Hz sampling.
    'rlg-nav': (ImuErrorSpec(
        accel_bias_sd=25.0 * units.MICRO_G, accel_vrw=0.02 * units.MPS_PER_SQRT_HOUR,
        gyro_bias_sd=0.003 * units.DEG_PER_HOUR, gyro_arw=0.002 * units.DEG_PER_SQRT_HOUR,
        accel_bias_instability=5.0 * units.MICRO_G,
        gyro_bias_instability=0.002 * units.DEG_PER_HOUR), RealErrors(
        vibration_lines=((15.1, 0.1, 0.02 * units.DEG), (22.4, 0.05, 0.01 * units.DEG),
                         (43.7, 0.2, 0.05 * units.DEG)))),
}
"""Preset name -> (grade, real errors)."""


_PARKED_VEHICLE = Disturbances(rocking_sd_rad=(0.01 * units.DEG, 0.01 * units.DEG,
                                               0.003 * units.DEG))
"""A parked vehicle, engine running: random rocking of 0.01 deg RMS in roll and pitch (0.1-
0.15 deg/s) in its 0.8-3 Hz suspension modes."""

PRESET_DISTURBANCES = {'stim300': _PARKED_VEHICLE, 'rlg-nav': _PARKED_VEHICLE}
"""Preset name -> the environment it is simulated in (presets not named: a bench)."""


def disturbances(name: str, seed: int = 0) -> Disturbances:
    """Return the environment of a preset (no disturbance on a bench), its rocking seeded."""
    preset(name)  # the name check
    return dataclasses.replace(PRESET_DISTURBANCES.get(name, Disturbances()), rocking_seed=seed)


def preset(name: str):
    """Return the ``(ImuErrorSpec, RealErrors)`` of a preset; ValueError lists the names."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f'`preset` must be one of {sorted(PRESETS)}, got {name!r}') from None

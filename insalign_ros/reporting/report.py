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
What an alignment reports, in REP-103 terms and in people's units (ROS-free).

:func:`summary_of` turns a core :class:`~insalign_ros.core.alignment.solution.Solution` into one
:class:`~insalign_ros.reporting.summary.AlignmentSummary` (:func:`summarize`: its dict): the JSON
of ``insalign align --json``, the fields of ``AlignmentStatus`` and the values of
``/diagnostics`` all come from it, so they cannot disagree. Frames are converted with
:mod:`insalign_ros.core.nav.frames` only: orientation of the FLU sensor w.r.t. ENU, covariance
about the fixed ENU axes, biases in the FLU frame of the input message.
"""

import dataclasses
import math

import numpy as np

from insalign_ros.core.alignment import coarse, solution as solution_mod
from insalign_ros.core.alignment.solution import Phase
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import dcm, frames, units
from insalign_ros.reporting.summary import AlignmentSummary


def floors(config: AlignmentConfig) -> dict:
    """
    Theoretical 1-sigma floors of static alignment for this IMU and latitude [deg].

    NaN with ``noise: auto`` (the bias priors are not known before the coarse window is
    identified; :func:`summarize` then gives the floors of the assumed priors).
    """
    if config.noise_auto:
        return {'heading_floor_deg': math.nan, 'tilt_floor_deg': math.nan}
    return {
        'heading_floor_deg': math.degrees(coarse.heading_floor(config.gyro_bias_sd,
                                                               config.latitude_rad)),
        'tilt_floor_deg': math.degrees(coarse.tilt_floor(config.accel_bias_sd,
                                                         config.latitude_rad, config.height_m)),
    }


def orientation_covariance_enu(solution, run=0) -> np.ndarray:
    """
    Return the attitude-error covariance about ENU axes [rad^2], (3, 3).

    The yaw variance is pi^2 when the heading is unknown.
    """
    return frames.cov_enu_from_ned(_reported_phi_cov(solution, run))


def summarize(solution, config: AlignmentConfig, run=0) -> dict:
    """Flat dict of one run's solution (the JSON of ``insalign align``): :func:`summary_of`."""
    return summary_of(solution, config, run).as_dict()


def summary_of(solution, config: AlignmentConfig, run=0) -> AlignmentSummary:
    """Return the :class:`AlignmentSummary` of one run's solution."""
    rph = np.degrees(solution.rph[run])
    rph_sd = np.degrees(solution.rph_sd[run])
    q = frames.quat_enu_flu_from_C_nb(solution.C_nb[run])
    if q[3] < 0.0:
        q = -q  # the same rotation; w >= 0 reads better
    noise = noise_fields(solution.noise)
    floor = floors(config)
    if noise['assumptions']:
        # The floors of the bias priors the filter really runs with (auto: the class's).
        floor['heading_floor_deg'] = math.degrees(coarse.heading_floor(
            noise['assumptions']['gyro_bias_sigma_dph'] * units.DEG_PER_HOUR,
            config.latitude_rad))
        floor['tilt_floor_deg'] = math.degrees(coarse.tilt_floor(
            noise['assumptions']['accel_bias_sigma_ug'] * units.MICRO_G,
            config.latitude_rad, config.height_m))
    summary = AlignmentSummary(
        roll_deg=float(frames.wrap_to_pi(math.radians(rph[0])) * 180.0 / math.pi),
        pitch_deg=float(rph[1]),
        heading_deg=float(rph[2]) % 360.0,
        roll_sigma_deg=float(rph_sd[0]),
        pitch_sigma_deg=float(rph_sd[1]),
        heading_sigma_deg=float(rph_sd[2]),
        orientation_enu_xyzw=[float(v) for v in q],
        orientation_covariance_enu=[float(v) for v in
                                    orientation_covariance_enu(solution, run).ravel()],
        accel_bias_mps2=frames.flu_from_frd(solution.accel_bias_b[run]).tolist(),
        accel_bias_sigma_mps2=solution.accel_bias_sd_b[run].tolist(),
        gyro_bias_radps=frames.flu_from_frd(solution.gyro_bias_b[run]).tolist(),
        gyro_bias_sigma_radps=solution.gyro_bias_sd_b[run].tolist(),
        velocity_error_enu_mps=frames.enu_from_ned(solution.velocity_n[run]).tolist(),
        phase=Phase(solution.phase),
        heading_aided=solution.heading_aided,
        heading_observable=solution.heading_known,
        stationary=solution.stationary,
        last_nis=float(np.asarray(solution.nis).reshape(-1)[run]),
        last_nis_dof=solution.nis_dof,
        zero_rate=config.zero_rate,
        zero_rate_active=bool(solution.zero_rate_active is not None
                              and solution.zero_rate_active[run]),
        zero_rate_sigma_urad=_finite_or_none(solution.zero_rate_sigma_rad[run] * 1e6),
        elapsed_s=solution.elapsed_s,
        samples=solution.samples,
        rejected_samples=solution.rejected,
        stamp_ns=solution.t_ns,
        moving=solution.moving,
        motion_events=solution.motion_events,
        motion_s=solution.motion_s,
        **floor, **noise, **turn_advice_fields(getattr(solution, 'turn_advice', None)),
        message='')
    return dataclasses.replace(summary, message=describe(summary))


def turn_advice_fields(advice) -> dict:
    """Say whether the heading is bias-limited and what a turn in place would buy [deg, s]."""
    if advice is None:
        return {'heading_bias_limited': False, 'turn_advice': {}}
    return {'heading_bias_limited': True, 'turn_advice': {
        'text': advice.text, 'turn_deg': advice.turn_deg, 'rest_s': advice.rest_s,
        'reach_deg': math.degrees(advice.reach_rad), 'stay_deg': math.degrees(advice.stay_rad)}}


def noise_fields(noise) -> dict:
    """
    Return the noise model's part of a summary, by field name.

    From ``Solution.noise`` (None before fine alignment): mode, what was identified, the
    assumed bias priors, the NIS monitor and the data warnings.
    """
    noise = noise or {}
    return {'noise_mode': noise.get('noise_mode', ''),
            'noise_identified': dict(noise.get('noise_identified', {})),
            'assumptions': dict(noise.get('assumptions', {})),
            'noise_text': noise.get('noise_text', ''),
            'consistency': dict(noise.get('consistency', {})),
            'warnings': list(noise.get('noise_warnings', [])),
            'earth_check': dict(noise.get('earth_check', {}))}


def describe(summary: AlignmentSummary) -> str:
    """One human-readable line for a summary."""
    phase = summary.phase_name
    if not summary.heading_observable:
        return (f'{phase}: roll/pitch sigma {summary.roll_sigma_deg:.3g}/'
                f'{summary.pitch_sigma_deg:.3g} deg; heading unknown (the gyros cannot '
                'resolve Earth rate): call ~/set_heading' + _noise_suffix(summary))
    source = 'reference' if summary.heading_aided else 'gyrocompass'
    text = (f'{phase}: heading {summary.heading_deg:.3f} +- '
            f'{summary.heading_sigma_deg:.3g} deg ({source}), roll/pitch sigma '
            f'{summary.roll_sigma_deg:.3g}/{summary.pitch_sigma_deg:.3g} deg')
    if summary.zero_rate_active:
        text += f'; zero-rate aid on ({summary.zero_rate_sigma_urad:.2g} urad)'
    if summary.moving:
        text += (f'; MOVING for {summary.motion_s:.0f} s: no ZUPT, the INS coasts and the '
                 'sigmas grow')
    elif not summary.stationary:
        text += '; NOT STATIONARY: ZUPT rejected'
    if summary.turn_advice:
        text += f'; {summary.turn_advice["text"]}'
    return text + _noise_suffix(summary)


def _noise_suffix(summary) -> str:
    """Say what the heading sigma assumes (stated wherever it is shown), and any warning."""
    text = f'; {summary.noise_text}' if summary.noise_text else ''
    if summary.warnings:
        text += f'; WARNING: {summary.warnings[-1]}'
    return text


def _finite_or_none(value):
    """Return ``float(value)``, or None (JSON null) when it is not finite."""
    value = float(value)
    return value if math.isfinite(value) else None


def orientation_xyzw(C_nb, world_frame='enu'):
    """
    Return the output quaternions (E, 4) (x, y, z, w), w >= 0, of DCMs FRD -> NED (E, 3, 3).

    The sensor w.r.t. the world: FLU w.r.t. ENU (REP-103), or FRD w.r.t. NED for
    ``world_frame='ned'``.
    """
    q = (frames.quat_enu_flu_from_C_nb(C_nb) if world_frame == 'enu'
         else dcm.quat_from_dcm(C_nb))
    return np.where(q[:, 3:] < 0.0, -q, q)  # the same rotation; w >= 0 reads better


def output_arrays(solutions, world_frame='enu') -> dict:
    """
    Return what ``imu/data`` carries after each solution, stacked over solutions (run 0).

    Returns arrays: ``orientation_xyzw`` (E, 4) of the sensor w.r.t. the world (ENU/FLU, or
    NED/FRD for ``world_frame='ned'``); ``orientation_covariance`` (E, 9) about the world axes
    [rad^2]; ``accel_bias``/``gyro_bias`` (E, 3) [m/s^2, rad/s] and their variances
    ``accel_bias_var``/``gyro_bias_var`` (E, 3), in the output body frame (FLU, or FRD).
    """
    if world_frame not in ('enu', 'ned'):
        raise ValueError(f"`world_frame` must be 'enu' or 'ned', got {world_frame!r}")
    C_nb = np.stack([s.C_nb[0] for s in solutions])
    P_ned = np.stack([_reported_phi_cov(s) for s in solutions])
    accel = np.stack([s.accel_bias_b[0] for s in solutions])
    gyro = np.stack([s.gyro_bias_b[0] for s in solutions])
    accel_var = np.stack([s.accel_bias_sd_b[0] for s in solutions]) ** 2
    gyro_var = np.stack([s.gyro_bias_sd_b[0] for s in solutions]) ** 2
    q = orientation_xyzw(C_nb, world_frame)
    if world_frame == 'enu':
        cov = frames.cov_enu_from_ned(P_ned)
        accel, gyro = frames.flu_from_frd(accel), frames.flu_from_frd(gyro)
    else:
        cov = P_ned
    return {'orientation_xyzw': q, 'orientation_covariance': cov.reshape(-1, 9),
            'accel_bias': accel, 'gyro_bias': gyro, 'accel_bias_var': accel_var,
            'gyro_bias_var': gyro_var}


def _reported_phi_cov(solution, run=0):
    """NED attitude-error covariance, yaw variance pi^2 when the heading is unknown."""
    P_ned = np.array(solution.phi_cov_n[run], dtype=float)
    if not solution.heading_known:
        P_ned[2, :] = P_ned[:, 2] = 0.0
        P_ned[2, 2] = solution_mod.UNKNOWN_HEADING_SD ** 2
    return P_ned

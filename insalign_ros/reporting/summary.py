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
One alignment summary, typed: what ``align --json``, AlignmentStatus and /diagnostics show.

:func:`insalign_ros.reporting.report.summary_of` builds an :class:`AlignmentSummary` from a core
solution; the live node builds :meth:`AlignmentSummary.waiting` before fine alignment. Every
vector is already on REP-103 axes (ENU world, FLU body); angles are in degrees, everything else
SI. :meth:`AlignmentSummary.as_dict` is the JSON object.
"""

import copy
import dataclasses
import math

from insalign_ros.core.alignment.solution import Phase

_NAN3 = (math.nan,) * 3


@dataclasses.dataclass(frozen=True)
class AlignmentSummary:
    """The alignment at one filter step (or while waiting for one), as reported."""

    roll_deg: float
    """Roll of the FRD body in NED [deg] (NaN before fine alignment)."""
    pitch_deg: float
    """Pitch [deg]."""
    heading_deg: float
    """Heading, clockwise from true north, [0, 360) [deg]."""
    roll_sigma_deg: float
    """1-sigma of the roll [deg]; likewise pitch and heading."""
    pitch_sigma_deg: float
    heading_sigma_deg: float
    orientation_enu_xyzw: list
    """Orientation of the FLU sensor w.r.t. ENU, (x, y, z, w) with w >= 0."""
    orientation_covariance_enu: list
    """Attitude-error covariance about the ENU axes, 9 values row-major [rad^2]."""
    accel_bias_mps2: list
    """Accelerometer bias, FLU [m/s^2], 3 values; its 1-sigma below."""
    accel_bias_sigma_mps2: list
    gyro_bias_radps: list
    """Gyro bias, FLU [rad/s], 3 values; its 1-sigma below."""
    gyro_bias_sigma_radps: list
    velocity_error_enu_mps: list
    """Velocity error estimate, ENU [m/s], 3 values."""
    phase: Phase
    heading_aided: bool
    heading_observable: bool
    stationary: bool
    last_nis: float
    """NIS of the last ZUPT update, and its degrees of freedom."""
    last_nis_dof: int
    zero_rate: str
    """Zero-rate aid mode, whether it is on and its noise [urad] (None: not finite)."""
    zero_rate_active: bool
    zero_rate_sigma_urad: float | None
    elapsed_s: float
    """Time since the start of fine alignment [s]."""
    samples: int
    rejected_samples: int
    stamp_ns: int | None
    """Stamp of the solution [ns] (None while waiting)."""
    moving: bool
    motion_events: int
    motion_s: float
    """Duration of the current motion [s]."""
    heading_floor_deg: float
    """Theoretical 1-sigma floors of static alignment for the assumed biases [deg]."""
    tilt_floor_deg: float
    noise_mode: str
    """The noise model: mode, what was identified, the assumed priors, NIS monitor, warnings."""
    noise_identified: dict
    assumptions: dict
    noise_text: str
    consistency: dict
    warnings: list
    message: str
    """One human-readable line."""
    earth_check: dict = dataclasses.field(default_factory=dict)
    """The Earth-rate check (issue 15): resolved, measured rate, the gyros' latitude."""
    heading_bias_limited: bool = False
    """Whether the heading sigma is held up by the gyro bias (near ``D_E / (Omega cos L)``)."""
    turn_advice: dict = dataclasses.field(default_factory=dict)
    """What a turn in place would buy (issue 17), empty unless bias-limited: ``text``,
    ``turn_deg``, ``rest_s`` [s], ``reach_deg`` (sigma after turn and rest), ``stay_deg``."""

    @property
    def phase_name(self) -> str:
        """Return the phase as a word ('fine', 'aligned', ...)."""
        return Phase(self.phase).word

    @classmethod
    def waiting(cls, phase, message, *, heading_aided, zero_rate, samples, rejected_samples,
                moving, motion_events, motion_s, heading_floor_deg, tilt_floor_deg):
        """
        Return the summary of an aligner without a fine solution yet.

        Angles, sigmas and biases are NaN (not estimated yet), the orientation too; the
        noise model is empty.
        """
        return cls(
            roll_deg=math.nan, pitch_deg=math.nan, heading_deg=math.nan,
            roll_sigma_deg=math.nan, pitch_sigma_deg=math.nan, heading_sigma_deg=math.nan,
            orientation_enu_xyzw=[math.nan] * 4, orientation_covariance_enu=[math.nan] * 9,
            accel_bias_mps2=list(_NAN3), accel_bias_sigma_mps2=list(_NAN3),
            gyro_bias_radps=list(_NAN3), gyro_bias_sigma_radps=list(_NAN3),
            velocity_error_enu_mps=list(_NAN3), phase=Phase(phase), heading_aided=heading_aided,
            heading_observable=False, stationary=False, last_nis=0.0, last_nis_dof=0,
            zero_rate=zero_rate, zero_rate_active=False, zero_rate_sigma_urad=None,
            elapsed_s=0.0, samples=samples, rejected_samples=rejected_samples, stamp_ns=None,
            moving=moving, motion_events=motion_events, motion_s=motion_s,
            heading_floor_deg=heading_floor_deg, tilt_floor_deg=tilt_floor_deg, noise_mode='',
            noise_identified={}, assumptions={}, noise_text='', consistency={}, warnings=[],
            message=message)

    def as_dict(self) -> dict:
        """Return the JSON object: the fields (copies), with ``phase`` a word and ``phase_id``."""
        out = {}
        for field in dataclasses.fields(self):
            if field.name == 'phase':
                out['phase'], out['phase_id'] = self.phase_name, int(self.phase)
            else:
                out[field.name] = copy.deepcopy(getattr(self, field.name))
        return out

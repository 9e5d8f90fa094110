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
The aligner as the live node drives it, one IMU message at a time (ROS-free).

:class:`LiveAlignment` wraps :class:`~insalign_ros.core.alignment.aligner.StaticAligner` (the same
object
``insalign align`` runs, fed the same stamps, so the estimates are the same) and keeps what the
node publishes ready: the report summary of the latest solution and the constant part of every
``imu/data`` message until the next filter step. All frame changes go through
:mod:`insalign_ros.core.nav.frames` (via :mod:`insalign_ros.reporting.report`).
"""

import math
from typing import NamedTuple

import numpy as np

from insalign_ros.core.alignment.aligner import StaticAligner
from insalign_ros.core.alignment.solution import Phase
from insalign_ros.core.nav import earth, frames, strapdown
from insalign_ros.messages import imu_wire
from insalign_ros.options.align import check_heading_request
from insalign_ros.reporting import report
from insalign_ros.reporting.summary import AlignmentSummary

_COUNTER_NAMES = ('non_finite', 'zero_stamp', 'duplicate', 'out_of_order', 'implausible',
                  'time_jumps', 'gaps')


class _Output(NamedTuple):
    """The constant part of ``imu/data`` until the next filter step (world_frame axes)."""

    orientation_xyzw: tuple
    """Orientation of the sensor w.r.t. the world, (x, y, z, w), w >= 0."""
    orientation_cov: tuple
    """Its covariance about the world axes, 9 values [rad^2]."""
    gyro_bias: tuple
    """Biases in the output body frame [rad/s, m/s^2] and their variances, 3 values each."""
    accel_bias: tuple
    gyro_bias_var: tuple
    accel_bias_var: tuple


class _Attitude(NamedTuple):
    """Attitude carried with the gyro between filter steps while moving."""

    C_nb: np.ndarray
    """Body (FRD) to NED DCM, (3, 3)."""
    t_ns: int
    """Its stamp [ns]."""


def heading_from_pose(xyzw, variance: float, sigma_floor_rad: float = 0.0):
    """
    Return (heading [rad], sigma [rad]) of a heading pose (PoseWithCovarianceStamped).

    ``xyzw``: orientation of the FLU body w.r.t. ENU; ``variance``: the yaw variance
    ``covariance[35]`` [rad^2], which must be positive; the sigma is raised to
    ``sigma_floor_rad``. Raises ``ValueError`` with the reason otherwise.
    """
    xyzw = [float(v) for v in xyzw]
    if not (all(map(math.isfinite, xyzw)) and math.fsum(v * v for v in xyzw) > 0.25):
        raise ValueError(f'orientation {xyzw} is not a rotation quaternion')
    if not (math.isfinite(variance) and variance > 0.0):
        raise ValueError(f'yaw variance covariance[35] = {variance} is not positive')
    C_nb = frames.C_nb_from_quat_enu_flu(xyzw)  # scipy.spatial: 0.36 s of a node's start
    return float(frames.heading_from_C_nb(C_nb)), max(math.sqrt(variance), sigma_floor_rad)


class LiveAlignment:
    """One aligner, its latest outputs and cumulative input counters."""

    def __init__(self, config, world_frame='enu'):
        self.world_frame = world_frame
        self._base = dict.fromkeys(_COUNTER_NAMES + ('processed', 'rejected', 'resets'), 0)
        self._heading = None  # (method name, heading [rad], sigma [rad]) to re-apply
        self._start(config)

    # -- per message ------------------------------------------------------------------------
    def feed(self, t_ns: int, accel_flu, gyro_flu):
        """
        Feed one sample (FLU, SI, stamp [ns]).

        Returns ``(accepted, solutions, event)``: whether the input gate took the sample, the
        solutions of the filter steps it completed, and None or ``(kind, text)`` with kind
        'reset' (time jump, motion: the alignment restarted) or 'gap'.
        """
        al = self.aligner
        processed, resets, gaps = al.samples_processed, al.resets, al.gate.counters.gaps
        solutions = al.add_samples((t_ns,), frames.frd_from_flu(accel_flu),
                                   frames.frd_from_flu(gyro_flu))
        event = None
        if solutions:
            self._use(solutions[-1])
        elif al.moving and self._out is not None and al.samples_processed != processed:
            self._propagate(int(t_ns), gyro_flu)
        if al.resets != resets:
            event = ('reset', al.last_error)
            self.solution = self.summary = self._out = None
        elif al.gate.counters.gaps != gaps:
            event = ('gap', 'gap in the IMU stamps: filter intervals restarted, covariance '
                     'propagated over it')
        return al.samples_processed != processed, solutions, event

    def rejection_reason(self) -> str:
        """Name the input-gate counter that grew since the previous call (after a rejection)."""
        now = vars(self.aligner.gate.counters)
        reason = next((k for k in _COUNTER_NAMES if now[k] > self._seen.get(k, 0)), 'rejected')
        self._seen = dict(now)
        return reason

    def output_doubles(self, doubles):
        """
        Return the 37 doubles of ``imu/data`` for an input Imu's, or None before fine alignment.

        Orientation and its covariance, bias-corrected rate and specific force with the bias
        variances added to their covariances.
        """
        out = self._out
        if out is None:
            return None
        bg, ba, vg, va = out.gyro_bias, out.accel_bias, out.gyro_bias_var, out.accel_bias_var
        gyro, accel = doubles[imu_wire.GYRO], doubles[imu_wire.ACCEL]
        gyro_cov = list(doubles[imu_wire.GYRO_COV])
        accel_cov = list(doubles[imu_wire.ACCEL_COV])
        if self.world_frame == 'ned':  # the FRD sensor frame <frame_id>_ned
            gyro, accel = frames.frd_from_flu(gyro).tolist(), frames.frd_from_flu(accel).tolist()
            gyro_cov = frames.cov_flu_from_frd(np.reshape(gyro_cov, (3, 3))).ravel().tolist()
            accel_cov = frames.cov_flu_from_frd(np.reshape(accel_cov, (3, 3))).ravel().tolist()
        for k in range(3):
            gyro_cov[4 * k] += vg[k]
            accel_cov[4 * k] += va[k]
        return (out.orientation_xyzw + out.orientation_cov
                + (gyro[0] - bg[0], gyro[1] - bg[1], gyro[2] - bg[2]) + tuple(gyro_cov)
                + (accel[0] - ba[0], accel[1] - ba[1], accel[2] - ba[2]) + tuple(accel_cov))

    # -- commands -----------------------------------------------------------------------------
    def set_heading(self, heading_deg: float, sigma_deg: float, force=False) -> str:
        """
        Start (or replace) heading aiding; ``ValueError`` with the reason if invalid.

        A reference the gyrocompass contradicts is not applied unless ``force`` (the text says).
        """
        check_heading_request(heading_deg, sigma_deg)
        replaced = self.aligner.heading_aided
        text = self._apply('set_heading', math.radians(heading_deg), math.radians(sigma_deg),
                           force=bool(force))
        return (f'heading {heading_deg:g} +- {sigma_deg:g} deg ({self.config.heading_model} '
                f'model): {"replaced the previous reference; " if replaced else ""}{text}')

    def heading_reading(self, heading_rad: float, sigma_rad: float) -> str:
        """One reading of a continuous heading source (the ``heading`` topic)."""
        return self._apply('heading_measurement', heading_rad, sigma_rad)

    def clear_heading(self) -> str:
        """Back to ZUPT-only alignment (case 1)."""
        was = self.aligner.heading_aided
        self._heading = None
        text = self.aligner.clear_heading()
        return text if was else 'no heading reference was in use'

    def reset(self, reason: str) -> None:
        """Restart at coarse alignment (a heading reference stays)."""
        self.aligner.reset(reason)
        self.solution = self.summary = self._out = None

    def reconfigure(self, config) -> None:
        """Start a new aligner with ``config``; counters carry on, a heading reference stays."""
        counts = self.counters()
        for name in self._base:
            self._base[name] = counts[name]
        self._base['resets'] += 1
        self._start(config)
        if self._heading is not None:
            self._apply(*self._heading)

    # -- state --------------------------------------------------------------------------------
    @property
    def phase(self) -> Phase:
        """Phase of the aligner."""
        return self.aligner.phase

    @property
    def orientation(self):
        """Orientation (x, y, z, w) published on imu/data now (world_frame axes), or None."""
        return None if self._out is None else self._out.orientation_xyzw

    def counters(self) -> dict:
        """Return the input counters, resets and samples, cumulated across reconfigurations."""
        al = self.aligner
        now = dict(vars(al.gate.counters), processed=al.samples_processed,
                   rejected=al.samples_rejected, resets=al.resets)
        return {name: self._base[name] + now[name] for name in self._base}

    def current_summary(self) -> AlignmentSummary:
        """Return the latest solution's report summary, or a waiting one before fine alignment."""
        if self.summary is not None:
            return self.summary
        al = self.aligner
        phase = Phase(al.phase)
        waiting = phase == Phase.WAITING_FOR_DATA
        text = (f'{phase.word}: '
                + ('waiting for IMU data' if waiting and not al.samples_processed else
                   f'MOVING for {al.motion.current_s:.0f} s: coarse alignment waits for '
                   'rest' if al.moving else
                   f'keep the IMU at rest ({self.config.coarse_duration_s:g} s of coarse '
                   'alignment)'))
        if al.last_error:
            text += f'; last restart: {al.last_error}'
        counts = self.counters()
        return AlignmentSummary.waiting(
            phase, text, heading_aided=al.heading_aided, zero_rate=self.config.zero_rate,
            samples=counts['processed'], rejected_samples=counts['rejected'], moving=al.moving,
            motion_events=al.motion.events, motion_s=al.motion.current_s, **self._floors)

    # -- internals ----------------------------------------------------------------------------
    def _start(self, config):
        self.config = config
        self.aligner = StaticAligner(config)
        self._floors = report.floors(config)
        self._omega_ie_n = earth.omega_ie_n(config.latitude_rad)
        self._seen = {}
        self.solution = self.summary = self._out = None

    def _apply(self, method, heading_rad, sigma_rad, **options) -> str:
        text = getattr(self.aligner, method)(heading_rad, sigma_rad, **options)
        self._heading = (method, heading_rad, sigma_rad)
        return text

    def _propagate(self, t_ns, gyro_flu):
        """
        Carry the published attitude with the gyro between filter steps while moving.

        The held attitude would lag a turn by up to a filter period; the next step replaces it.
        """
        dt_s = (t_ns - self._live.t_ns) * 1e-9
        if not 0.0 < dt_s <= self.config.max_gap_s:
            return
        omega_ib_b = frames.frd_from_flu(gyro_flu) - self.solution.gyro_bias_b[0]
        C_nb = strapdown.propagate_attitude(self._live.C_nb, omega_ib_b, dt_s, self._omega_ie_n)
        self._live = _Attitude(C_nb, t_ns)
        q = report.orientation_xyzw(C_nb[None], self.world_frame)[0]
        self._out = self._out._replace(orientation_xyzw=tuple(q.tolist()))

    def _use(self, solution):
        self.solution = solution
        self._live = _Attitude(solution.C_nb[0], solution.t_ns)
        self.summary = report.summary_of(solution, self.config)
        arrays = report.output_arrays([solution], self.world_frame)
        self._out = _Output(*(tuple(arrays[key][0].tolist()) for key in (
            'orientation_xyzw', 'orientation_covariance', 'gyro_bias', 'accel_bias',
            'gyro_bias_var', 'accel_bias_var')))

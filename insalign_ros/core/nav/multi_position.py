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
Multi-position alignment: what turning about the vertical between rests buys.

At one position a horizontal gyro drift is indistinguishable from the horizontal Earth rate
(D_E unobservable, heading floor ``D_E / (Omega cos L)``) and a horizontal accelerometer bias
from a tilt (B_N, B_E). Turned about the vertical, a body-frame bias turns with the body in
the navigation frame while Earth rate and gravity do not, so the two separate: the principle
of two- and four-position gyrocompassing ("indexing") in every commercial north finder.

This module answers it for the linear error model of :mod:`.error_model`: the observability of
a sequence of level rests at given headings (the stripped observability matrix of
:mod:`.observability`), and the covariance the filter reaches over the sequence (ZUPT at the
filter period, nothing while turning), the bound of the EKF's own sigma.
"""

import dataclasses
import math

import numpy as np

from insalign_ros.core.nav import earth, error_model, frames, kalman, observability


@dataclasses.dataclass(frozen=True)
class Rest:
    """One rest of a sequence: the body's heading [rad] (level) and its duration [s]."""

    heading_rad: float
    duration_s: float
    turn_s: float = 0.0
    """Time spent turning into this rest [s]: propagated without any update."""


@dataclasses.dataclass(frozen=True)
class SensorFigures:
    """The figures the bound needs, SI, per axis (an :class:`~.imu_errors.ImuErrorSpec` fits)."""

    accel_bias_sd: float
    """Accelerometer turn-on bias prior [m/s^2]."""
    accel_vrw: float
    """Velocity random walk [m/s/sqrt(s)]."""
    gyro_bias_sd: float
    """Gyro turn-on bias prior [rad/s]."""
    gyro_arw: float
    """Angle random walk [rad/sqrt(s)]."""
    accel_bias_rw: float = 0.0
    """Accelerometer bias random walk [m/s^2/sqrt(s)]."""
    gyro_bias_rw: float = 0.0
    """Gyro bias random walk [rad/s/sqrt(s)]."""

    @classmethod
    def of(cls, spec) -> 'SensorFigures':
        """Take the white-noise and turn-on figures of an ImuErrorSpec or AlignmentConfig."""
        return cls(spec.accel_bias_sd, spec.accel_vrw, spec.gyro_bias_sd, spec.gyro_arw,
                   getattr(spec, 'accel_bias_rw', 0.0), getattr(spec, 'gyro_bias_rw', 0.0))


def sequence(headings_deg, rest_s, turn_s=0.0):
    """Return rests at the given headings [deg], each ``rest_s`` long (the first: no turn)."""
    return [Rest(math.radians(h), float(rest_s), 0.0 if k == 0 else float(turn_s))
            for k, h in enumerate(headings_deg)]


def _level(heading_rad):
    """C_nb FRD -> NED of a level body at a heading [rad], shape (3, 3)."""
    return frames.C_nb_from_rph(0.0, 0.0, heading_rad)


def sequence_observability(rests, latitude_rad, height_m=0.0,
                           heading_aided=False) -> observability.ObservabilityResult:
    """Rank and unobservable states of ZUPT (and heading) over a sequence of level rests."""
    g = earth.normal_gravity(latitude_rad, height_m)
    segments = []
    for rest in rests:
        C_nb = _level(rest.heading_rad)
        F = error_model.system_matrix(C_nb, np.array([0.0, 0.0, -g]), latitude_rad, height_m)
        segments.append((F, observability.measurement_matrix(heading_aided, C_nb)))
    name = 'positions ' + ','.join(f'{math.degrees(r.heading_rad):g}' for r in rests)
    return observability.analyse(name, observability.stripped_observability_matrix(segments))


@dataclasses.dataclass
class SequenceBound:
    """Covariance of the 12 paper states over a sequence, sampled after every update."""

    t_s: np.ndarray
    """Time since the start of the first rest [s], shape (k,)."""
    P: np.ndarray
    """Covariance after each update (NED errors, body-frame biases, SI), shape (k, 12, 12)."""

    @property
    def heading_sd_rad(self) -> np.ndarray:
        """1-sigma heading error [rad] (phi_D; level body), shape (k,)."""
        return np.sqrt(self.P[:, error_model.PHI_D, error_model.PHI_D])

    @property
    def tilt_sd_rad(self) -> np.ndarray:
        """1-sigma tilt errors phi_N, phi_E [rad], shape (k, 2)."""
        return np.sqrt(self.P[:, [3, 4], [3, 4]])

    def heading_sd_at(self, t_s: float) -> float:
        """Heading sigma [rad] of the last update at or before ``t_s``."""
        k = int(np.searchsorted(self.t_s, t_s, side='right')) - 1
        return float(self.heading_sd_rad[max(k, 0)])


def sequence_bound(rests, sensor: SensorFigures, latitude_rad, height_m=0.0, *,
                   period_s=1.0, zupt_sigma_mps=0.01, initial_velocity_sd=1.0,
                   initial_attitude_sd_rad=(math.radians(1.0),) * 3, P0=None) -> SequenceBound:
    """
    Propagate the filter's covariance over a sequence of level rests with ZUPT every period.

    The errors in the navigation frame are unchanged by a perfect turn, and the biases live in
    the body frame (as in the filter), so a turn only changes ``C_nb`` in F; while turning
    (``Rest.turn_s``) the covariance grows without updates. ``P0`` (12, 12) replaces the prior
    built from the sigmas (the paper's eq. 35 form by default).
    """
    g = earth.normal_gravity(latitude_rad, height_m)
    f_n = np.array([0.0, 0.0, -g])
    Qc = error_model.process_noise_density(sensor.accel_vrw, sensor.gyro_arw,
                                           sensor.accel_bias_rw, sensor.gyro_bias_rw)
    if P0 is None:
        P0 = np.diag(np.concatenate([
            np.full(3, initial_velocity_sd), initial_attitude_sd_rad,
            np.full(3, sensor.accel_bias_sd), np.full(3, sensor.gyro_bias_sd)]) ** 2)
    P = np.array(P0, dtype=float)
    x = np.zeros(error_model.N_STATES)
    H = error_model.zupt_matrix()
    R = np.eye(3) * zupt_sigma_mps ** 2
    times, history = [], []
    t = 0.0
    previous = None
    for rest in rests:
        C_nb = _level(rest.heading_rad)
        if rest.turn_s > 0.0 and previous is not None:
            # Half the turn at each end's attitude: the mean bias mapping of a uniform turn
            # is not needed for a bound that ignores the turn's own (short) information.
            for C_turn in (previous, C_nb):
                F = error_model.system_matrix(C_turn, f_n, latitude_rad, height_m)
                Phi, Qd = kalman.van_loan(F, Qc, 0.5 * rest.turn_s)
                x, P = kalman.predict(x, P, Phi, Qd)
            t += rest.turn_s
        F = error_model.system_matrix(C_nb, f_n, latitude_rad, height_m)
        Phi, Qd = kalman.van_loan(F, Qc, period_s)
        for _ in range(int(round(rest.duration_s / period_s))):
            x, P = kalman.predict(x, P, Phi, Qd)
            x, P, _ = kalman.update(x, P, np.zeros(3), H, R)
            t += period_s
            times.append(t)
            history.append(P)
        previous = C_nb
    return SequenceBound(np.asarray(times), np.asarray(history))

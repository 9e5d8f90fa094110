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
The process noise of the fine filter: the density Qc, its inflation, wider bias priors.

:class:`ProcessNoise` owns ``Qc`` and what noise auto (:mod:`insalign_ros.core.noise.supervisor`)
and the consistency monitor (:mod:`insalign_ros.core.noise.nis_monitor`) change in it while
the filter runs; every change bumps :attr:`ProcessNoise.version`, on which the filter keys its
discretization cache. What those changes do to the covariance itself (inflation, a wider bias
prior) are functions on the filter's explicit ``P`` (runs, N_STATES, N_STATES);
:class:`TurnWidening` widens the gyro bias over turns while the heading is unknown.
"""

import math

import numpy as np

from insalign_ros.core.ekf import N_STATES
from insalign_ros.core.nav import earth, error_model, frames

_TURN_RAD = np.radians(1.0)
"""A heading change below this over a rest step: steady (not turning)."""

_PHI_D = error_model.PHI_D


class ProcessNoise:
    """Continuous white-noise density ``Qc`` (N_STATES, N_STATES) of the fine filter."""

    def __init__(self, accel_vrw, gyro_arw, accel_bias_rw, gyro_bias_rw):
        """Start from VRW [m/s/sqrt(s)], ARW [rad/sqrt(s)] and the bias random walks."""
        self._Qc = np.zeros((N_STATES, N_STATES))
        self._Qc[:12, :12] = error_model.process_noise_density(
            accel_vrw, gyro_arw, accel_bias_rw, gyro_bias_rw)
        self.inflation = 1.0
        """Product of every factor :meth:`inflate` applied to the white noise (variances)."""
        self.version = 0
        """Bumped by every change of ``Qc``: a discretization of another version is stale."""

    @property
    def Qc(self):  # noqa: N802 (the usual symbol)
        """Spectral density, state order of ``error_model`` [unit^2/s], read-only view."""
        view = self._Qc.view()
        view.flags.writeable = False
        return view

    def set_white_noise(self, accel_vrw, gyro_arw):
        """Use new white-noise densities (VRW, ARW); the inflation so far stays on top."""
        scale = self.inflation
        self._Qc[:3, :3] = np.eye(3) * accel_vrw ** 2 * scale
        self._Qc[3:6, 3:6] = np.eye(3) * gyro_arw ** 2 * scale
        self.version += 1

    def set_bias_noise(self, accel_bias_rw, gyro_bias_rw):
        """Use new bias random walks [m/s^2/sqrt(s), rad/s/sqrt(s)]."""
        self._Qc[6:9, 6:9] = np.eye(3) * accel_bias_rw ** 2
        self._Qc[9:12, 9:12] = np.eye(3) * gyro_bias_rw ** 2
        self.version += 1

    def inflate(self, factor):
        """Scale the white noise (VRW, ARW) by ``factor`` (variances)."""
        factor = float(factor)
        self.inflation *= factor
        self._Qc[:6, :6] *= factor
        self.version += 1


def inflate_covariance(P, factor):
    """Return ``P`` with its velocity and attitude block scaled by ``factor`` (variances)."""
    d = np.ones(N_STATES)
    d[:6] = np.sqrt(float(factor))
    return P * d[:, None] * d[None, :]


def add_bias_variance(P, C_nb, g, latitude_rad, heading_known, accel_var, gyro_var):
    """
    Return ``P`` with the bias priors widened (bias instability found late).

    Widen the bias priors by ``accel_var`` [m^2/s^4] and ``gyro_var`` [rad^2/s^2] per axis:
    the bias is that much less certain than assumed. ``C_nb`` (runs, 3, 3) is the INS
    attitude, ``g`` the magnitude of gravity [m/s^2].

    The horizontal biases are unobservable at rest: ZUPTs see only ``g phi_E - B_N``,
    ``g phi_N + B_E`` and ``Omega cos L phi_D - D_E`` (from F at rest, eq. 22-26), so the
    filter's tilt and heading already carry whatever those biases are. More bias variance is
    therefore added along those unobservable directions, attitude and bias together
    (``T P T^T`` with the null vector), which widens roll, pitch and heading at once by the
    floors ``B / g`` and ``D_E / (Omega cos L)`` (the heading only while it is known); the
    vertical axes get the bias variance alone.
    """
    runs = C_nb.shape[0]
    w_cos = earth.OMEGA_IE * math.cos(latitude_rad)
    C = C_nb  # rows: NED axes in body coordinates
    for var, bias, pairs in (
            (accel_var, error_model.BA, ((0, 4, -1.0 / g),
                                         (1, 3, 1.0 / g))),
            (gyro_var, error_model.BG, ((1, _PHI_D, 1.0 / w_cos),))):
        if var <= 0.0:
            continue
        for axis, phi, gain in pairs:  # phi: 3 = phi_N, 4 = phi_E, 5 = phi_D
            if phi == _PHI_D and not heading_known:
                continue
            u = np.zeros((runs, N_STATES))
            u[:, bias] = C[:, axis, :]
            u[:, phi] = gain
            P = P + var * u[:, :, None] * u[:, None, :]
        down = np.zeros((runs, N_STATES))
        down[:, bias] = C[:, 2, :]
        P = P + var * down[:, :, None] * down[:, None, :]
    return P


def turn_variance(turned_rad, latitude_rad):
    """
    Return the gyro bias variance per horizontal axis a turn adds with the heading unknown.

    With the heading unknown, the horizontal Earth rate the INS removes is off by a vector
    fixed in NED, of up to ``2 Omega cos L`` (a heading 180 deg off), which the filter carries
    in its body-fixed gyro bias (the heading-unknown prior of the fine filter). A turn by
    ``turned_rad`` about the vertical moves it in body axes by ``2 sin(turn / 2)`` of its size,
    in a direction the filter cannot know: at most ``8 sin^2(turn / 2) (Omega cos L)^2`` per
    horizontal axis [rad^2/s^2] (the bound, not the mean: the heading error is one per run).
    """
    return 8.0 * (np.sin(0.5 * turned_rad) * earth.OMEGA_IE * math.cos(latitude_rad)) ** 2


def add_horizontal_gyro_variance(P, C_nb, var):
    """
    Return ``P`` with ``var`` (runs,) [rad^2/s^2] added to the gyro bias along NED N and E.

    ``C_nb`` (runs, 3, 3): its rows 0 and 1 are the north and east axes in body coordinates.
    """
    horizontal = C_nb[:, :2, :]
    P = P.copy()
    P[:, error_model.BG, error_model.BG] += var[:, None, None] * np.einsum(
        'rai,raj->rij', horizontal, horizontal)
    return P


class TurnWidening:
    """
    Widen the gyro bias as a turn moves the misprojected Earth rate (heading unknown).

    The move is coherent over the turn: the variance follows the whole turn since the
    heading was last steady at rest (added as it grows), not the sum of its steps.
    """

    def __init__(self, runs, latitude_rad):
        self.runs = runs
        self.latitude_rad = latitude_rad
        self.ref_rad = None  # heading when last steady at rest, per run
        self.last_rad = None
        self.added = None  # gyro variance added since, per run and horizontal axis

    def widen(self, P, C_nb, heading, at_rest):
        """Return ``P`` widened after a step to ``heading`` [rad] (runs,), ``at_rest`` or None."""
        if self.ref_rad is None:
            self.ref_rad, self.last_rad = heading, heading
            self.added = np.zeros(self.runs)
            return P
        if self.runs == 1:
            return self._widen_one(P, C_nb, heading, at_rest)
        turned = frames.wrap_to_pi(heading - self.ref_rad)
        target = np.where(np.abs(turned) > _TURN_RAD, turn_variance(turned, self.latitude_rad),
                          0.0)
        extra = np.maximum(target - self.added, 0.0)
        if np.any(extra > 0.0):
            P = add_horizontal_gyro_variance(P, C_nb, extra)
            self.added = self.added + extra
        rest = np.ones(self.runs, dtype=bool) if at_rest is None else at_rest
        steady = rest & (np.abs(frames.wrap_to_pi(heading - self.last_rad)) < _TURN_RAD)
        self.ref_rad = np.where(steady, heading, self.ref_rad)
        self.added = np.where(steady, 0.0, self.added)
        self.last_rad = heading
        return P

    def _widen_one(self, P, C_nb, heading, at_rest):
        """:meth:`widen` of one run on floats (the same element-wise operations)."""
        h, ref, last = float(heading[0]), float(self.ref_rad[0]), float(self.last_rad[0])
        added = float(self.added[0])
        turned = (h - ref + math.pi) % (2.0 * math.pi) - math.pi  # frames.wrap_to_pi
        target = (float(turn_variance(np.array([turned]), self.latitude_rad)[0])
                  if abs(turned) > _TURN_RAD else 0.0)
        extra = max(target - added, 0.0)
        if extra > 0.0:
            P = add_horizontal_gyro_variance(P, C_nb, np.array([extra]))
            added = added + extra
        steady = ((at_rest is None or bool(at_rest[0]))
                  and abs((h - last + math.pi) % (2.0 * math.pi) - math.pi) < _TURN_RAD)
        self.ref_rad = heading if steady else np.array([ref])
        self.added = np.array([0.0 if steady else added])
        self.last_rad = heading
        return P

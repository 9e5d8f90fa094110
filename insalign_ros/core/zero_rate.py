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
"""The zero-angular-rate aid: at rest the true attitude is constant.

The paper ends with "it is necessary to try new fusions such as INS aided with zero east
angular rate of earth condition in future". At rest the INS's own attitude change over a filter
interval w.r.t. the local-level frame is the change of its attitude error::

    C_est(k) = (I - [phi(k) x]) C_true,  C_true constant
    z = rotvec(C_est(k) C_est(k+1)^T) = phi(k+1) - phi(k) + v

(``z = omega_in_n T - C_nb theta_b``: the Earth rotation minus the gyro-measured rotation in
NED). ``phi(k+1) - phi(k)`` is the misprojected Earth rate (Omega cos L times the heading
error) plus the drift, and the gyro noise in it is already the process noise of the interval.
So it is a delayed-state measurement (stochastic cloning): the filter clones ``phi(k)`` at the
start of the interval, propagates, updates with ``H = [I on phi(k+1), -I on the clone]`` and
drops the clone. ``v`` is only the body's real angular disturbance over the interval (sway,
vibration), not the gyro's white noise; a pseudo-measurement "east rate minus Earth rate" with
the gyro noise as its R would count that noise twice.

``auto`` identifies ``v`` per run and NED axis from the innovations of the measurement
(covariance matching): the scatter beyond what the filter's own model (gyro noise, state
uncertainty) explains, bounded from above by its sampling uncertainty, so that a short record
makes the aid cautious and a swaying body turns it off.
"""

import math

import numpy as np

from insalign_ros.core import error_model

ZERO_RATE_MODES = ('auto', 'on', 'off')
"""``on``: always, noise ``zero_rate_sigma_rad``; ``auto``: noise identified from the data
(at least ``zero_rate_sigma_rad``); ``off``: the paper's filter (ZUPT only)."""
MIN_SAMPLES = 5
"""Intervals per axis before ``auto`` trusts its identified noise."""
BOUND_SIGMAS = 1.0
"""The identified excess variance is used at its mean plus this many standard errors."""
INACTIVE_RATIO = 100.0
"""``auto`` switches the aid off for a run whose identified noise variance exceeds this many
times the gyro noise of one interval (it would add nothing)."""
INACTIVE_VARIANCE = 1e6
"""Measurement variance [rad^2] given to inactive runs inside a batched update (zero gain)."""

_PHI = error_model.PHI


def attitude_increment_n(C_nb_start, C_nb_end):
    """``z = rotvec(C_start C_end^T)`` about NED axes [rad], shape (runs, 3).

    At rest this is ``phi(k+1) - phi(k)``; it is of order 1e-6 rad per second, so the skew
    part of the DCM product is exact to third order.
    """
    M = C_nb_start @ np.swapaxes(C_nb_end, -1, -2)
    return 0.5 * np.stack([M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0],
                           M[..., 1, 0] - M[..., 0, 1]], axis=-1)


def predict_with_clone(x, P, Phi, Qd):
    """Propagate the state and a clone of its attitude error taken at the interval's start.

    Returns ``x``, ``P`` (as :func:`kalman.predict`), the clone mean ``x_c`` (runs, 3), its
    cross-covariance with the propagated state ``P_xc = Phi P[:, :, phi]`` (runs, n, 3) and
    its own covariance ``P_cc`` (runs, 3, 3). The clone does not move (no dynamics, no noise).
    """
    x_c = x[:, _PHI].copy()
    P_cc = P[:, _PHI, _PHI].copy()
    PhiP = Phi @ P
    P_xc = PhiP[..., _PHI]
    x = np.einsum('...ij,...j->...i', Phi, x)
    P = PhiP @ np.swapaxes(Phi, -1, -2) + Qd
    return x, 0.5 * (P + np.swapaxes(P, -1, -2)), x_c, P_xc, P_cc


def augment(x, P, x_c, P_xc, P_cc):
    """The state with the clone appended: (runs, n + 3) and (runs, n + 3, n + 3)."""
    runs, n = x.shape
    x_a = np.concatenate([x, x_c], axis=1)
    P_a = np.empty((runs, n + 3, n + 3))
    P_a[:, :n, :n] = P
    P_a[:, :n, n:] = P_xc
    P_a[:, n:, :n] = np.swapaxes(P_xc, -1, -2)
    P_a[:, n:, n:] = P_cc
    return x_a, P_a


def measurement_rows(n_states):
    """H of ``phi(k+1) - clone`` on the augmented state, shape (3, n_states + 3)."""
    H = np.zeros((3, n_states + 3))
    H[:, _PHI] = np.eye(3)
    H[:, n_states:] = -np.eye(3)
    return H


def innovation_and_prior(z, x, P, x_c, P_xc, P_cc):
    """Innovation ``z - (phi - clone)`` (runs, 3) and its covariance without R (runs, 3, 3)."""
    nu = z - (x[:, _PHI] - x_c)
    P_pc = P_xc[:, _PHI, :]
    S0 = P[:, _PHI, _PHI] - P_pc - np.swapaxes(P_pc, -1, -2) + P_cc
    return nu, S0


class DisturbanceEstimator:
    """The body's angular disturbance per interval, per run and NED axis [rad^2].

    Covariance matching: with a consistent model ``E[nu_i^2] = S0_ii + R_i``, so the mean of
    ``nu_i^2 - S0_ii`` estimates ``R_i``; it is used at its mean plus ``BOUND_SIGMAS`` standard
    errors (``sqrt(2 / n)`` of the total variance for Gaussian innovations), never below
    ``floor_sd**2``. A coarse window primes it with the scatter of its increments about their
    mean (:meth:`prime`).
    """

    def __init__(self, runs, floor_sd_rad, interval_gyro_var):
        self.floor_var = float(floor_sd_rad) ** 2
        self.interval_gyro_var = float(interval_gyro_var)
        self.sum_excess = np.zeros((runs, 3))
        self.sum_model = np.zeros((runs, 3))
        self.count = np.zeros((runs, 3))

    def prime(self, z_n):
        """Scatter of a window's increments ``z_n`` (runs, k, 3) [rad] about their mean.

        The mean holds the misprojected Earth rate and the drift (constant over the window);
        what is left is the gyro noise, ``interval_gyro_var`` per interval, plus ``v``.
        """
        k = z_n.shape[1]
        if k < 3:
            return
        dof = k - 1
        scatter = np.sum((z_n - z_n.mean(axis=1, keepdims=True)) ** 2, axis=1)
        self.sum_excess += scatter - dof * self.interval_gyro_var
        self.sum_model += dof * self.interval_gyro_var
        self.count += dof

    def add(self, nu, S0, mask=None):
        """One interval's innovations ``nu`` (runs, 3) and their model covariance ``S0``."""
        s0 = np.diagonal(S0, axis1=-2, axis2=-1)
        use = np.ones(nu.shape[0], dtype=bool) if mask is None else np.asarray(mask)
        w = use[:, None].astype(float)
        self.sum_excess += w * (nu ** 2 - s0)
        self.sum_model += w * s0
        self.count += w

    def variance(self):
        """Measurement variance per run and axis [rad^2], shape (runs, 3); inf until
        ``MIN_SAMPLES`` intervals are in."""
        n = np.maximum(self.count, 1.0)
        excess = self.sum_excess / n
        total = self.sum_model / n + np.maximum(excess, 0.0)
        bound = excess + BOUND_SIGMAS * math.sqrt(2.0) * total / np.sqrt(n)
        var = np.maximum(bound, self.floor_var)
        return np.where(self.count >= MIN_SAMPLES, var, np.inf)

    def active(self, variance=None):
        """Runs for which the aid is worth applying, shape (runs,)."""
        var = self.variance() if variance is None else variance
        return np.all(var <= INACTIVE_RATIO * max(self.interval_gyro_var, self.floor_var),
                      axis=-1)

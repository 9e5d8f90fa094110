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
The zero-angular-rate aid: at rest the true attitude is constant.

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
makes the aid cautious and a swaying body turns it off
(:mod:`~insalign_ros.core.ekf.zero_rate_noise`).
"""

import functools

import numpy as np

from insalign_ros.core.ekf.zero_rate_noise import CLIP_SIGMAS, DisturbanceEstimator
from insalign_ros.core.nav import error_model, kalman

INACTIVE_VARIANCE = 1e6
"""Measurement variance [rad^2] given to inactive runs inside a batched update (zero gain)."""

_PHI = error_model.PHI
_PHI_IDX = np.arange(3, 6)
_DIAG3 = np.arange(3)
_VEE_ROW, _VEE_COL = np.array([2, 0, 1]), np.array([1, 2, 0])  # vee of [a x]: a_i = M[r, c]


def attitude_increment_n(C_nb_start, C_nb_end):
    """
    ``z = rotvec(C_start C_end^T)`` about NED axes [rad], shape (runs, 3).

    At rest this is ``phi(k+1) - phi(k)``; it is of order 1e-6 rad per second, so the skew
    part of the DCM product is exact to third order.
    """
    M = C_nb_start @ np.swapaxes(C_nb_end, -1, -2)
    return 0.5 * (M[..., _VEE_ROW, _VEE_COL] - M[..., _VEE_COL, _VEE_ROW])


def window_increments_n(C_nb, omega_ib_b, dt_s, period_s):
    """
    Attitude increments (up to a constant) of a static window, per whole filter period.

    ``C_nb`` (runs, 3, 3) is the window's attitude, ``omega_ib_b`` (runs, N, 3) FRD [rad/s],
    ``dt_s`` the sample spacing [s]. Returns ``-C_nb theta_b`` per period [rad], shape
    (runs, k, 3): what :func:`attitude_increment_n` gives at rest, less ``omega_in_n T``.
    """
    per_block = max(1, int(round(period_s / dt_s)))
    blocks = omega_ib_b.shape[1] // per_block
    theta_b = omega_ib_b[:, :blocks * per_block].reshape(
        omega_ib_b.shape[0], blocks, per_block, 3).sum(axis=2) * dt_s
    return -np.einsum('rij,rkj->rki', C_nb, theta_b)


def clone_transition(Phi, Qd):
    """
    Transition and noise of the state with the clone appended, from the state alone.

    The clone is ``phi(k)``: ``x_a(k+1) = [Phi; E_phi] x(k)`` (``E_phi`` picks phi), and it
    gets no noise. Shapes (runs, n + 3, n) and (runs, n + 3, n + 3).
    """
    runs, n = Phi.shape[0], Phi.shape[-1]
    Phi_a = np.zeros((runs, n + 3, n))
    Phi_a[:, :n] = Phi
    Phi_a[:, n + np.arange(3), np.arange(3, 6)] = 1.0
    Qd_a = np.zeros((runs, n + 3, n + 3))
    Qd_a[:, :n, :n] = Qd
    return Phi_a, Qd_a


def predict_with_clone(x, P, Phi_a, Qd_a):
    """
    Propagate the state and clone its attitude error taken at the interval's start.

    Returns ``x_a`` (runs, n + 3) and ``P_a`` (runs, n + 3, n + 3), see
    :func:`clone_transition`.
    """
    if x.shape[0] == 1:
        n = x.shape[-1]
        x_a, P_a = predict_with_clone_one(x[0], P[0], Phi_a[0, :n], Qd_a[0, :n, :n])
        return x_a[None], P_a[None]
    x_a = np.einsum('...ij,...j->...i', Phi_a, x)
    P_a = Phi_a @ P @ np.swapaxes(Phi_a, -1, -2) + Qd_a
    return x_a, 0.5 * (P_a + np.swapaxes(P_a, -1, -2))


def predict_with_clone_one(x, P, Phi, Qd):
    """
    :func:`predict_with_clone` of one run from its ``Phi`` and ``Qd`` (n, n) without the clone.

    ``x`` (n,), ``P`` (n, n); returns ``x_a`` (n + 3,) and ``P_a`` (n + 3, n + 3): the same
    products and sums, the clone's blocks slices of ``Phi P`` written in place.
    """
    n = x.shape[-1]
    A = Phi.dot(P)
    P_a = np.empty((n + 3, n + 3))
    P_nn = A.dot(Phi.T)
    P_nn += Qd
    P_a[:n, :n] = kalman.symmetrized(P_nn)
    A_phi = A[:, _PHI]
    P_a[:n, n:] = A_phi
    P_a[n:, :n] = A_phi.T
    P_a[n:, n:] = P[_PHI, _PHI]
    x_a = np.empty(n + 3)
    x_a[:n] = Phi.dot(x)
    x_a[n:] = x[_PHI]
    return x_a, P_a


def measurement_rows(n_states):
    """H of ``phi(k+1) - clone`` on the augmented state, shape (3, n_states + 3)."""
    H = np.zeros((3, n_states + 3))
    H[:, _PHI] = np.eye(3)
    H[:, n_states:] = -np.eye(3)
    return H


def innovation_and_prior(z, x_a, P_a):
    """
    Return the innovation ``z - (phi - clone)`` and its variance without R.

    Both (runs, 3) (the diagonal of the covariance only), on the augmented state of
    :func:`predict_with_clone`.
    """
    n_a = x_a.shape[-1]
    nu = z - x_a[:, _PHI] + x_a[:, n_a - 3:]
    # P_phi_phi + P_cc - 2 P_phi_c, diagonals only, in one gather.
    p = P_a.reshape(P_a.shape[0], -1)[:, _diagonal_gather(n_a)]
    return nu, p[:, :3] + p[:, 3:6] - 2.0 * p[:, 6:]


@functools.lru_cache(maxsize=4)
def _diagonal_gather(n_a):
    clone = n_a - 3 + np.arange(3)
    return np.concatenate([_PHI_IDX * (n_a + 1), clone * (n_a + 1), _PHI_IDX * n_a + clone])


def _innovation_one(C_start, C_end, x_a, P_a, variance, inactive_above):
    """
    One run's innovation, its prior variance and its total variance, lists of 3 each.

    :func:`attitude_increment_n`, :func:`innovation_and_prior` and the ``total`` of
    :meth:`ZeroRateAid.augment` on floats (``variance`` a list of 3).
    """
    (_, m01, m02), (m10, _, m12), (m20, m21, _) = C_start.dot(C_end.T).tolist()
    n_a = x_a.shape[-1]
    x = x_a.tolist()
    # The diagonals of P_phi_phi, P_cc and P_phi_c in one gather (innovation_and_prior's).
    p = P_a.ravel().take(_diagonal_gather(n_a)).tolist()
    c = n_a - 3
    nu = [0.5 * (m21 - m12) - x[3] + x[c], 0.5 * (m02 - m20) - x[4] + x[c + 1],
          0.5 * (m10 - m01) - x[5] + x[c + 2]]
    s0 = [p[0] + p[3] - 2.0 * p[6], p[1] + p[4] - 2.0 * p[7], p[2] + p[5] - 2.0 * p[8]]
    total = [s0[0] + min(variance[0], inactive_above), s0[1] + min(variance[1], inactive_above),
             s0[2] + min(variance[2], inactive_above)]
    return nu, s0, total


class ZeroRateAid:
    """
    The aid as the fine filter uses it: mode, identified noise, the delayed-state rows.

    ``mode`` is one of ``ZERO_RATE_MODES`` (``off``, ``on`` with ``sigma_rad``, ``auto``);
    ``gate_nis`` (> 0) rejects a run whose innovation NIS exceeds it (a motion edge);
    ``interval_gyro_var`` [rad^2] is the gyro noise of one filter interval.
    """

    def __init__(self, runs, mode, sigma_rad, gate_nis, interval_gyro_var):
        self.runs = runs
        self.mode = mode
        self.sigma_rad = float(sigma_rad)
        self.gate_nis = float(gate_nis)
        self.estimator = DisturbanceEstimator(runs, sigma_rad, interval_gyro_var)
        self.ready = True
        """False after a gap: no interval to difference over at the next step."""
        self._rows = {}  # by row count: (the H it holds, H with the zero-rate rows)
        self._noise = {}  # by row count: (the R it holds, the augmented R buffer)

    def variance(self, heading_known):
        """Measurement variance per run and NED axis [rad^2], (runs, 3): inf when off."""
        if self.mode == 'off' or not heading_known:
            return np.full((self.runs, 3), np.inf)
        if self.mode == 'on':
            return np.full((self.runs, 3), self.sigma_rad ** 2)
        return self.estimator.variance()

    def step_variance(self, heading_known):
        """Return the variance for this step (runs, 3), or None when no run can use the aid."""
        if self.mode == 'off' or not heading_known:
            return None
        if not self.ready:
            self.ready = True
            return None
        return self.variance(heading_known)

    def augment(self, H, R, innovation, augmented, C_start, C_end, variance, rest):
        """
        Append the delayed-state rows ``phi(k+1) - phi(k)`` to an update (H, R, innovation).

        ``augmented`` is ``(x_a, P_a)`` of :func:`predict_with_clone`; ``rest`` (bool (runs,)
        or None = all) the runs at rest. ``auto`` learns from every innovation at rest first.
        Returns ``H_a, R_a, innovation_a, active`` on the augmented state, or ``None, None,
        None, active`` when no run is active.
        """
        x_a, P_a = augmented
        if self.runs == 1:
            nu, active = self._decide_one(C_start[0], C_end[0], x_a[0], P_a[0], variance, rest)
        else:
            nu, active = self._decide(C_start, C_end, x_a, P_a, variance, rest)
        if not active.any():
            return None, None, None, active
        m, n = H.shape[-2], H.shape[-1]
        if H.ndim == 2:
            H_a = self.rows(H)
        else:
            H_a = np.zeros(H.shape[:-2] + (m + 3, n + 3))
            H_a[..., :m, :n] = H
            H_a[..., m:, :] = measurement_rows(n)
        var = variance
        if not active.all():
            var = np.where(active[:, None], variance, INACTIVE_VARIANCE)
        R_a = self._augmented_noise(R, m)
        R_a[:, m + _DIAG3, m + _DIAG3] = var
        return H_a, R_a, np.concatenate([innovation, nu], axis=1), active

    def _decide(self, C_start, C_end, x_a, P_a, variance, rest):
        """Return the innovations (runs, 3) and the active runs; ``auto`` learns first."""
        estimator = self.estimator
        nu, s0 = innovation_and_prior(attitude_increment_n(C_start, C_end), x_a, P_a)
        # Predicted innovation variance per axis (the floor until the noise is identified).
        total = s0 + np.minimum(variance, estimator.inactive_above)
        if self.mode == 'auto':
            active = estimator.active(variance)
            if rest is not None:
                active = active & rest
            estimator.add(nu, s0, rest, CLIP_SIGMAS ** 2 * total)
        else:
            active = np.ones(self.runs, dtype=bool) if rest is None else rest
        if self.gate_nis > 0.0:
            # The aid's own motion gate: a rotation the detector and the ZUPT gate missed
            # (a motion edge) must not pull the attitude.
            active = active & (np.add.reduce(nu * nu / total, axis=-1) <= self.gate_nis)
        return nu, active

    def rows(self, H):
        """
        Return the one-run update's H (m + 3, n + 3): ``H`` (m, n) and the zero-rate rows.

        Kept per row count while ``H`` is the ZUPT's own constant array; another ``H`` (with
        the heading row) goes into a copy of the last one (the zero-rate rows are constant).
        """
        m, n = H.shape
        entry = self._rows.get(m)
        if entry is not None and entry[0] is H:
            return entry[1]
        if entry is None:
            H_a = np.zeros((m + 3, n + 3))
            H_a[m:, :] = measurement_rows(n)
        else:
            H_a = entry[1].copy()
        H_a[:m, :n] = H
        self._rows[m] = (H, H_a)
        return H_a

    def _decide_one(self, C_start, C_end, x_a, P_a, variance, rest):
        """:meth:`decide_one` with the batched shapes: (1, 3) innovations, (1,) active."""
        nu, active = self.decide_one(C_start, C_end, x_a, P_a, variance, rest)
        return np.array([nu]), np.array([active])

    def decide_one(self, C_start, C_end, x_a, P_a, variance, rest):
        """
        :meth:`_decide` of one run on floats: the same element-wise operations.

        ``C_start``, ``C_end`` (3, 3), ``x_a`` (n + 3,), ``P_a`` (n + 3, n + 3), ``variance``
        (1, 3), ``rest`` bool (1,) or None. Returns the innovation (a list of 3) and whether
        the run is active (a bool).
        """
        estimator = self.estimator
        var = variance[0].tolist()
        nu, s0, total = _innovation_one(C_start, C_end, x_a, P_a, var,
                                        estimator.inactive_above)
        at_rest = True if rest is None else bool(rest[0])
        if self.mode == 'auto':
            above = estimator.inactive_above
            active = at_rest and var[0] <= above and var[1] <= above and var[2] <= above
            estimator.add_one(nu, s0, at_rest, [CLIP_SIGMAS ** 2 * t for t in total])
        else:
            active = at_rest
        if self.gate_nis > 0.0:
            active = active and (nu[0] * nu[0] / total[0] + nu[1] * nu[1] / total[1]
                                 + nu[2] * nu[2] / total[2]) <= self.gate_nis
        return nu, bool(active)

    def _augmented_noise(self, R, m):
        """
        Return the (runs, m + 3, m + 3) R buffer with ``R`` in its corner.

        The zero-rate block is the caller's to fill; the buffer is reused from step to step
        (the update only reads it), and rebuilt when ``R`` is another array of other values.
        """
        entry = self._noise.get(m)
        if entry is None or (entry[0] is not R and not np.array_equal(entry[0], R)):
            buffer = np.zeros((self.runs, m + 3, m + 3))
            buffer[:, :m, :m] = R
            entry = self._noise[m] = (R, buffer)
        return entry[1]

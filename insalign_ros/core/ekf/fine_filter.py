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
The closed-loop error-state EKF of the paper (eq. 19-36), batched over runs.

One :class:`FineAlignmentFilter` holds the INS solution (attitude, velocity, position) and
the error-state mean and covariance of ``runs`` independent alignments; a single run is the
``runs == 1`` case. Each :meth:`FineAlignmentFilter.step` takes the coning/sculling
increments of one filter interval and does: mechanization, prediction (Van Loan), ZUPT and
optional heading update (Joseph form), and feedback of velocity and attitude (the paper's
closed loop; bias feedback is optional and off by default).

States: the paper's 12 (:mod:`insalign_ros.core.nav.error_model`, biases in the body frame) plus
a 13th, the fixed error of a ``constant``-model heading reference (inert otherwise).
"""

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.ekf import HEADING_REF, N_STATES, zero_rate
from insalign_ros.core.ekf.heading_reference import HeadingAiding
from insalign_ros.core.ekf.process_noise import NoiseAdaptation
from insalign_ros.core.nav import earth, error_model, frames, kalman, strapdown

_PHI_D = error_model.PHI_D
_DIAG3 = np.arange(3)
# Discretization is reused while F moves less than this. At rest F changes only through C_nb
# (the body-frame bias coupling), so this is a 1e-3 rad (0.06 deg) change of the directions in
# which the bias states act: a relative covariance error of order 1e-3. While moving F also
# holds the interval's specific force; it is reused while that moves less than the same
# fraction of g.
_F_REUSE_TOL = 1e-3


@dataclasses.dataclass
class StepResult:
    """What one filter step saw (arrays over runs)."""

    velocity_n: np.ndarray
    """INS velocity before the ZUPT, NED [m/s], shape (runs, 3)."""
    nis: np.ndarray
    """Normalized innovation squared of the update, shape (runs,)."""
    nis_dof: int
    """Degrees of freedom of ``nis`` (3 or 4)."""
    accepted: np.ndarray
    """Runs whose ZUPT was applied (at rest and through the motion gate), shape (runs,)."""
    at_rest: np.ndarray | None = None
    """The caller's rest decision, bool (runs,); None: all at rest."""
    zero_rate_active: np.ndarray = None
    """Runs that got the zero-angular-rate update, shape (runs,)."""
    zero_rate_variance: np.ndarray = None
    """Its noise variance per run and NED axis [rad^2], shape (runs, 3); None when off."""


class FineAlignmentFilter(HeadingAiding, NoiseAdaptation):
    """Error-state EKF with ZUPT and optional known heading for ``runs`` alignments."""

    def __init__(self, config: AlignmentConfig, rot_nb: Rotation, heading_known=True):
        self.config = config.validate()
        # The attitude lives as a DCM stack in the hot loop (scipy Rotation objects cost
        # ~20 us per operation); every exponential map still comes from Rotation.
        self.C_nb = rot_nb.as_matrix().reshape(-1, 3, 3)
        runs = self.C_nb.shape[0]
        self.runs = runs
        self.v_n = np.zeros((runs, 3))
        self.latitude_rad = np.full(runs, config.latitude_rad)
        self.longitude_rad = np.full(runs, config.longitude_rad)
        self.height_m = np.full(runs, config.height_m)
        self.x = np.zeros((runs, N_STATES))
        p0 = np.concatenate([
            np.full(3, config.initial_velocity_sd), config.initial_attitude_sd_rad,
            np.full(3, config.accel_bias_sd), np.full(3, config.gyro_bias_sd), [0.0]]) ** 2
        self.P = np.broadcast_to(np.diag(p0), (runs, N_STATES, N_STATES)).copy()
        self.accel_bias_feedback_b = np.zeros((runs, 3))
        self.gyro_bias_feedback_b = np.zeros((runs, 3))
        self.heading_known = bool(heading_known)
        if not self.heading_known:
            # An unknown heading misprojects the horizontal Earth rate: to the filter that is
            # an extra gyro drift of up to Omega cos L. The heading state itself is frozen.
            extra = (earth.OMEGA_IE * np.cos(config.latitude_rad)) ** 2
            idx = np.arange(9, 12)
            self.P[:, idx, idx] += extra
            self._freeze_heading()
        self.heading_ref_rad = None
        self.heading_sigma_rad = None
        self.heading_model = None
        self._g_n = earth.gravity_n(config.latitude_rad, config.height_m)
        self._omega_ie_n = earth.omega_ie_n(config.latitude_rad)
        self._Qc = np.zeros((N_STATES, N_STATES))
        self._Qc[:12, :12] = error_model.process_noise_density(
            config.accel_vrw, config.gyro_arw, config.accel_bias_rw, config.gyro_bias_rw)
        self._cache = None  # (C_nb, T, f_n or None, Phi, Qd[, Phi, Qd with the clone])
        self._no_runs = np.zeros(runs, dtype=bool)
        self._no_runs.flags.writeable = False
        self._augmented_rows = {}
        self._augmented_R = {}  # constant H with the zero-rate rows, by row count
        self._nav_cache = None  # (T, C_nn of the Earth rate)
        self._radii = earth.radii_of_curvature(config.latitude_rad)
        self._steps = 0
        self._H_zupt = np.zeros((3, N_STATES))
        self._H_zupt[:, error_model.DV] = np.eye(3)
        self._R_zupt = np.eye(3) * config.zupt_sigma_mps ** 2
        self._noise_inflation = 1.0
        T = config.filter_period_s
        self.zero_rate_estimator = zero_rate.DisturbanceEstimator(
            runs, config.zero_rate_sigma_rad, config.gyro_arw ** 2 * T)
        self.zero_rate_active = np.zeros(runs, dtype=bool)
        """Runs whose last step had the zero-rate update, shape (runs,)."""
        self._zero_rate_ready = True  # False after a gap: no interval to difference over

    # -- the filter step ----------------------------------------------------------------
    def _discretize(self, C_nb, T, f_n=None):
        """
        Return Phi and Qd over ``T`` [s].

        At rest (``f_n`` None) F depends on the attitude only, so they are reused while no DCM
        element moved by more than ``_F_REUSE_TOL``; a moving interval's specific force ``f_n``
        (runs, 3) [m/s^2] must match too.
        """
        cache = self._cache
        if (cache is not None and cache[1] == T
                and np.max(np.abs(cache[0] - C_nb)) < _F_REUSE_TOL
                and ((f_n is None and cache[2] is None)
                     or (f_n is not None and cache[2] is not None and np.max(
                         np.abs(cache[2] - f_n)) < _F_REUSE_TOL * np.abs(self._g_n[2])))):
            return cache[3], cache[4]
        Phi, Qd = kalman.van_loan(self._system_matrix(C_nb, f_n), self._Qc, T)
        self._cache = (C_nb, T, f_n, Phi, Qd)
        return Phi, Qd

    def zero_rate_variance(self):
        """
        Return the zero-rate aid's measurement variance per run and NED axis [rad^2].

        Shape (runs, 3): inf when off or not yet identified.
        """
        mode = self.config.zero_rate
        if mode == 'off' or not self.heading_known:
            return np.full((self.runs, 3), np.inf)
        if mode == 'on':
            return np.full((self.runs, 3), self.config.zero_rate_sigma_rad ** 2)
        return self.zero_rate_estimator.variance()

    def step(self, rotvec_b, dv_b, duration_s, C_bb=None, at_rest=None) -> StepResult:
        """
        One filter interval: mechanize, predict, update (ZUPT [+ zero rate] [+ heading]).

        Velocity and attitude are fed back after the update.

        ``rotvec_b`` [rad] and ``dv_b`` [m/s] are the FRD increments of the interval
        (shape (runs, 3)), ``duration_s`` the time it covers [s]; ``C_bb`` (runs, 3, 3), the
        DCM of ``rotvec_b``, if the caller computed it already. ``at_rest`` (bool (runs,),
        None = all at rest) says which runs were at rest over the interval: the others get
        no ZUPT and no zero-rate update (a heading reference update still applies), and their
        error model uses the interval's own specific force instead of the rest one, so the
        covariance grows by what the motion does to the attitude errors.
        """
        cfg = self.config
        T = float(duration_s)
        C_start = self.C_nb
        zr_variance = self._zero_rate_prior_variance()
        f_n = None
        if at_rest is not None:
            at_rest = np.broadcast_to(np.asarray(at_rest, dtype=bool), (self.runs,))
            # The interval's mean specific force in NED (dv_b is in the start-of-interval
            # frame). It replaces the rest value -g_n in F where the body moved: the runs not
            # at rest, and those whose mean acceleration is beyond the rest motion a ZUPT
            # allows (a constant acceleration the detector may not see; the gate rejects it).
            # The INS's own tilt error shows up as g phi in f_meas: it is budgeted too.
            f_meas = (self.C_nb @ dv_b[..., None])[..., 0] / T
            tilt_var = self.P[:, 3, 3] + self.P[:, 4, 4]
            rest_sd = np.sqrt(cfg.accel_vrw ** 2 / T + 2.0 * (cfg.zupt_sigma_mps / T) ** 2
                              + self._g_n[2] ** 2 * tilt_var)
            accelerating = np.linalg.norm(f_meas + self._g_n, axis=-1) > 5.0 * rest_sd
            moved = ~at_rest | accelerating
            if moved.any():
                f_n = np.where(moved[:, None], f_meas, -self._g_n)
            if at_rest.all():
                at_rest = None
        if cfg.bias_feedback:
            rotvec_b = rotvec_b - self.gyro_bias_feedback_b * T
            dv_b = dv_b - self.accel_bias_feedback_b * T
            C_bb = None
        omega_en_n = strapdown.transport_rate_n(self.v_n, cfg.latitude_rad, cfg.height_m,
                                                self._radii)
        self.v_n = strapdown.update_velocity(self.v_n, self.C_nb, dv_b, self._g_n,
                                             self._omega_ie_n, omega_en_n, T)
        self.C_nb = strapdown.update_attitude(self.C_nb, rotvec_b,
                                              self._omega_ie_n + omega_en_n, T, C_bb,
                                              self._nav_rotation(omega_en_n, T))
        self.latitude_rad, self.longitude_rad, self.height_m = strapdown.update_position(
            self.latitude_rad, self.longitude_rad, self.height_m, self.v_n, T, self._radii)

        C_nb = self.C_nb
        Phi, Qd = self._discretize(C_nb, T, f_n)
        augmented = None
        if zr_variance is None:
            self.x, self.P = kalman.predict(self.x, self.P, Phi, Qd)
        else:
            augmented = zero_rate.predict_with_clone(self.x, self.P, *self._clone_transition())
            self.x, self.P = augmented[0][:, :N_STATES], augmented[1][:, :N_STATES, :N_STATES]
        if not self.heading_known:
            self._freeze_heading()

        rest = at_rest
        velocity_n = self.v_n.copy()
        H, R, innovation = self._measurements(C_nb, velocity_n)
        x, P = self.x, self.P
        zr_active = self._no_runs
        if augmented is not None:
            H, R, innovation, x, P, zr_active = self._add_zero_rate(
                H, R, innovation, augmented, C_start, C_nb, zr_variance, rest)
        new_x, new_P, nis = kalman.update(x, P, innovation, H, R)
        accepted = np.ones(self.runs, dtype=bool)
        if cfg.zupt_gate_nis > 0.0:
            # The motion gate looks at the ZUPT part alone; without other aiding that is
            # the update's own NIS. Gated runs keep their prior (zero gain).
            zupt_nis = nis
            if H.shape[-2] > 3:
                zupt_S_inv = np.linalg.inv(self.P[:, :3, :3] + self._R_zupt)
                zupt_nis = np.einsum('ri,rij,rj->r', innovation[:, :3], zupt_S_inv,
                                     innovation[:, :3])
            accepted = zupt_nis <= cfg.zupt_gate_nis
        gain = accepted if rest is None else accepted & rest
        if not gain.all():
            new_x, new_P, nis = kalman.update(x, P, innovation, H, R, gain)
        if new_x.shape[-1] > N_STATES:  # the clone is dropped
            new_x = np.ascontiguousarray(new_x[:, :N_STATES])
            new_P = np.ascontiguousarray(new_P[:, :N_STATES, :N_STATES])
        self.x, self.P = new_x, new_P
        if self.heading_ref_rad is not None and rest is not None and not rest.all():
            self._heading_only_update(C_nb, ~rest)
        self.zero_rate_active = zr_active if gain is accepted and accepted.all() \
            else zr_active & gain
        self._feed_back()
        return StepResult(velocity_n=velocity_n, nis=nis, nis_dof=H.shape[-2],
                          accepted=gain, at_rest=at_rest,
                          zero_rate_active=self.zero_rate_active,
                          zero_rate_variance=zr_variance)

    def _zero_rate_prior_variance(self):
        """Return the aid's variance for this step (runs, 3), or None when no run can use it."""
        if self.config.zero_rate == 'off' or not self.heading_known:
            return None
        if not self._zero_rate_ready:
            self._zero_rate_ready = True
            return None
        return self.zero_rate_variance()

    def _clone_transition(self):
        """Phi and Qd of the state with the clone appended, cached with the discretization."""
        cache = self._cache
        if len(cache) == 5:
            self._cache = cache = cache + zero_rate.clone_transition(cache[3], cache[4])
        return cache[5], cache[6]

    def _add_zero_rate(self, H, R, innovation, augmented, C_start, C_end, variance, rest):
        """
        Append the delayed-state rows ``phi(k+1) - phi(k)`` to the update.

        The update then works on the state augmented with the clone. ``auto`` learns from
        every innovation at rest first.
        """
        x_a, P_a = augmented
        z = zero_rate.attitude_increment_n(C_start, C_end)
        nu, s0 = zero_rate.innovation_and_prior(z, x_a, P_a)
        estimator = self.zero_rate_estimator
        # Predicted innovation variance per axis (the floor until the noise is identified).
        total = s0 + np.minimum(variance, estimator.inactive_above)
        if self.config.zero_rate == 'auto':
            active = estimator.active(variance)
            if rest is not None:
                active = active & rest
            estimator.add(nu, s0, rest, zero_rate.CLIP_SIGMAS ** 2 * total)
        else:
            active = np.ones(self.runs, dtype=bool) if rest is None else rest
        if self.config.zupt_gate_nis > 0.0:
            # The aid's own motion gate: a rotation the detector and the ZUPT gate missed
            # (a motion edge) must not pull the attitude.
            active = active & (np.sum(nu * nu / total, axis=-1) <= self.config.zupt_gate_nis)
        if not active.any():
            return H, R, innovation, self.x, self.P, active
        m = H.shape[-2]
        H_a = self._augmented_rows.get(m) if H.ndim == 2 else None
        if H_a is None:
            H_a = np.zeros(H.shape[:-2] + (m + 3, N_STATES + 3))
            H_a[..., :m, :N_STATES] = H
            H_a[..., m:, :] = zero_rate.measurement_rows(N_STATES)
            if H.ndim == 2:
                self._augmented_rows[m] = H_a
        var = variance
        if not active.all():
            var = np.where(active[:, None], variance, zero_rate.INACTIVE_VARIANCE)
        R_a = self._augmented_noise(R, m)
        R_a[:, m + _DIAG3, m + _DIAG3] = var
        return H_a, R_a, np.concatenate([innovation, nu], axis=1), x_a, P_a, active

    def _augmented_noise(self, R, m):
        """Return a fresh (runs, m + 3, m + 3) R with ``R`` in the corner (from a template)."""
        template = self._augmented_R.get(m)
        if template is None or not np.array_equal(template[0, :m, :m], R):
            template = np.zeros((self.runs, m + 3, m + 3))
            template[:, :m, :m] = R
            self._augmented_R[m] = template
        return template.copy()

    def _heading_only_update(self, C_nb, runs):
        """Apply the heading reference alone to ``runs`` (not at rest: no ZUPT, no zero rate)."""
        H, R, innovation = self._measurements(C_nb, self.v_n)
        self.x, self.P, _ = kalman.update(self.x, self.P, innovation[:, 3:], H[:, 3:],
                                          R[3:, 3:], runs)

    def _nav_rotation(self, omega_en_n, T):
        """
        Return the DCM of ``-(omega_ie + omega_en) T``.

        The Earth-rate part is cached per ``T``, the transport rate (|omega_en T| ~ 1e-9 rad at
        rest) enters to first order.
        """
        if self._nav_cache is None or self._nav_cache[0] != T:
            self._nav_cache = (T, Rotation.from_rotvec(-self._omega_ie_n * T).as_matrix())
        return self._nav_cache[1] @ (np.eye(3) - error_model.skew(omega_en_n * T))

    def _measurements(self, C_nb, velocity_n):
        """Stacked H, R and innovations of ZUPT (eq. 28, 31) and heading (eq. 29, 32)."""
        x_dv = self.x[:, error_model.DV]
        innovation = velocity_n - x_dv
        if self.heading_ref_rad is None:
            return self._H_zupt, self._R_zupt, innovation
        H = np.zeros((self.runs, 4, N_STATES))
        H[:, :3] = self._H_zupt
        H[:, 3, error_model.PHI] = error_model.heading_jacobian(C_nb)
        sigma = self.heading_sigma_rad
        R = np.zeros((4, 4))
        R[:3, :3] = self._R_zupt
        if self.heading_model == 'constant':
            H[:, 3, HEADING_REF] = 1.0
            R[3, 3] = (self.config.heading_white_fraction * sigma) ** 2
        else:
            R[3, 3] = sigma ** 2
        psi_ins = self.heading_rad
        predicted = np.einsum('ri,ri->r', H[:, 3], self.x)
        heading_innovation = frames.wrap_to_pi(psi_ins - self.heading_ref_rad - predicted)
        return H, R, np.concatenate([innovation, heading_innovation[:, None]], axis=1)

    def _feed_back(self):
        """Feed back (closed loop): correct velocity and attitude, zero those states."""
        self.v_n = self.v_n - self.x[:, error_model.DV]
        self.C_nb = Rotation.from_rotvec(self.x[:, error_model.PHI]).as_matrix() @ self.C_nb
        self.x[:, :6] = 0.0
        self._steps += 1
        if self._steps % 100 == 0:  # keep the DCM orthonormal against round-off
            self.C_nb = Rotation.from_matrix(self.C_nb).as_matrix()
        if self.config.bias_feedback:
            self.accel_bias_feedback_b += self.x[:, error_model.BA]
            self.gyro_bias_feedback_b += self.x[:, error_model.BG]
            self.x[:, 6:12] = 0.0

    # -- outputs ------------------------------------------------------------------------
    @property
    def rot_nb(self) -> Rotation:
        """Attitude FRD -> NED of every run."""
        return Rotation.from_matrix(self.C_nb)

    @property
    def heading_rad(self):
        """INS heading [rad] in [-pi, pi), shape (runs,)."""
        return np.arctan2(self.C_nb[:, 1, 0], self.C_nb[:, 0, 0])

    @property
    def accel_bias_b(self):
        """Estimated accelerometer bias, FRD [m/s^2], shape (runs, 3)."""
        return self.accel_bias_feedback_b + self.x[:, error_model.BA]

    @property
    def gyro_bias_b(self):
        """Estimated gyro drift, FRD [rad/s], shape (runs, 3)."""
        return self.gyro_bias_feedback_b + self.x[:, error_model.BG]

    def _system_matrix(self, C_nb, f_n=None):
        """
        Return F of eq. 22 with the specific force ``f_n`` (runs, 3) [m/s^2] NED.

        By default ``f_n`` is the rest one, ``-g_n`` (the mean of any vibration).
        """
        F = np.zeros((self.runs, N_STATES, N_STATES))
        F[:, :12, :12] = error_model.system_matrix(C_nb, -self._g_n if f_n is None else f_n,
                                                   self.config.latitude_rad,
                                                   self.config.height_m)
        return F

    def propagate_covariance(self, duration_s):
        """Grow the covariance over a data gap [s] without mechanizing (the INS is static)."""
        F = self._system_matrix(self.C_nb)
        Phi, Qd = kalman.van_loan(F, self._Qc, float(duration_s))
        self.x, self.P = kalman.predict(self.x, self.P, Phi, Qd)
        if not self.heading_known:
            self._freeze_heading()
        # The INS did not mechanize over the gap: no attitude change to compare next step.
        self._zero_rate_ready = False

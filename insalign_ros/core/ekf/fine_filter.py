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

The filter is composed of a :class:`~insalign_ros.core.ekf.process_noise.ProcessNoise` (Qc and
its inflation), a :class:`~insalign_ros.core.ekf.measurements.ZuptRows` (the ZUPT rows and their
stacking) and, while heading aiding is on, a
:class:`~insalign_ros.core.ekf.heading_reference.HeadingReference` (the reference and its
measurement row); its own public methods delegate to them. The strapdown update is a
:class:`~insalign_ros.core.ekf.mechanization.Mechanization`; the interval's motion check
(:mod:`~insalign_ros.core.ekf.interval_motion`) and the attitude feedback
(:mod:`~insalign_ros.core.ekf.feedback`) are functions on its state.
"""

import dataclasses

import numpy as np

from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.ekf import discretization, heading_reference, process_noise
from insalign_ros.core.ekf import feedback, interval_motion, measurements, mechanization
from insalign_ros.core.ekf import HEADING_REF, N_STATES, single_run, single_run_step
from insalign_ros.core.ekf import tilt_bias, zero_rate
from insalign_ros.core.ekf.heading_reference import HeadingReference
from insalign_ros.core.ekf.process_noise import ProcessNoise
from insalign_ros.core.nav import earth, error_model, frames, kalman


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


class FineAlignmentFilter:
    """Error-state EKF with ZUPT and optional known heading for ``runs`` alignments."""

    def __init__(self, config: AlignmentConfig, rot_nb, heading_known=True):
        """Start at ``rot_nb``: a ``Rotation`` stack or a DCM stack (runs, 3, 3), FRD -> NED."""
        self.config = config.validate()
        # The attitude lives as a DCM stack in the hot loop (scipy Rotation objects cost
        # ~20 us per operation, and importing scipy.spatial 0.2 s of start-up).
        C_nb = rot_nb if isinstance(rot_nb, np.ndarray) else rot_nb.as_matrix()
        self.C_nb = np.array(C_nb, dtype=float).reshape(-1, 3, 3)
        # F is linearized about the estimate without its heading corrections: a poorly known
        # heading (tactical: 5 deg) moves several mrad per update, and F taken at every new
        # estimate reads that wander as turns of the body and makes the horizontal biases
        # falsely observable (tactical tilt RMS error/sigma 2.8 in 10 runs, 0.96 without). A
        # heading offset from the estimate only rotates the body-frame bias states about the
        # vertical, which commutes with turns about the vertical: no false information.
        self._C_lin = self.C_nb.copy()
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
            heading_reference.freeze_heading(self.x, self.P)
        self.earth_rate_blind = None
        """Runs (bool (runs,)) whose gyros cannot resolve Earth rate (an offset removed); with
        the heading unknown their tilt follows the accelerometers (tilt_bias). None: none."""
        self.heading_reference: HeadingReference | None = None
        """The heading reference in use (case 2), None without heading aiding (case 1)."""
        self._g_n = earth.gravity_n(config.latitude_rad, config.height_m)
        self._g_norm = float(np.linalg.norm(self._g_n))
        self._omega_ie_n = earth.omega_ie_n(config.latitude_rad)
        self.process_noise = ProcessNoise(config.accel_vrw, config.gyro_arw,
                                          config.accel_bias_rw, config.gyro_bias_rw)
        """Qc and its inflation."""
        self._discretizer = discretization.Discretizer(runs, self._g_n, config.latitude_rad,
                                                       config.height_m)
        self._no_runs = np.zeros(runs, dtype=bool)
        self._no_runs.flags.writeable = False
        self._turns = process_noise.TurnWidening(runs, config.latitude_rad)  # heading unknown
        self._radii = earth.radii_of_curvature(config.latitude_rad)
        self._mechanization = mechanization.Mechanization(self.config, self._g_n,
                                                          self._omega_ie_n, self._radii)
        self._steps = 0
        self.zupt = measurements.ZuptRows(runs, config.zupt_sigma_mps)
        """The ZUPT rows and their stacking with the heading row."""
        self.zero_rate_aid = zero_rate.ZeroRateAid(
            runs, config.zero_rate, config.zero_rate_sigma_rad, config.zupt_gate_nis,
            config.gyro_arw ** 2 * config.filter_period_s)
        """The zero-angular-rate aid (its mode, identified noise and rows)."""
        self.zero_rate_active = np.zeros(runs, dtype=bool)
        """Runs whose last step had the zero-rate update, shape (runs,)."""
        self.one_run_path = True
        """One run, heading known: predict and update on 2-D arrays (single_run_step, the same
        operations); False takes the batched code (the tests compare the bits)."""
        self._one_run_blocks = single_run_step.OneRunBlocks()

    # -- the filter step ----------------------------------------------------------------
    def zero_rate_variance(self):
        """
        Return the zero-rate aid's measurement variance per run and NED axis [rad^2].

        Shape (runs, 3): inf when off or not yet identified.
        """
        return self.zero_rate_aid.variance(self.heading_known)

    @property
    def zero_rate_estimator(self) -> zero_rate.DisturbanceEstimator:
        """Return the zero-rate aid's identification of the body's angular disturbance."""
        return self.zero_rate_aid.estimator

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
        zr_variance = self.zero_rate_aid.step_variance(self.heading_known)
        f_n, at_rest = interval_motion.specific_force_n(cfg, self.C_nb, self.P, dv_b, T,
                                                        self._g_n, at_rest)
        if cfg.bias_feedback:
            rotvec_b = rotvec_b - self.gyro_bias_feedback_b * T
            dv_b = dv_b - self.accel_bias_feedback_b * T
            C_bb = None
        self._mechanization.step(self, rotvec_b, dv_b, C_bb, T)

        C_nb = self.C_nb
        Phi, Qd = self._discretizer.transition(self._C_lin, T, f_n, self.process_noise)
        if self.runs == 1 and self.heading_known and self.one_run_path:
            velocity_n, nis, dof, gain, self.zero_rate_active = single_run_step.predict_update(
                self, C_start, zr_variance, at_rest)
            self._feed_back()
            return StepResult(velocity_n=velocity_n, nis=nis, nis_dof=dof, accepted=gain,
                              at_rest=at_rest, zero_rate_active=self.zero_rate_active,
                              zero_rate_variance=zr_variance)
        augmented = None
        if zr_variance is None:
            self.x, self.P = kalman.predict(self.x, self.P, Phi, Qd)
        else:
            augmented = zero_rate.predict_with_clone(
                self.x, self.P, *self._discretizer.clone_transition())
            self.x, self.P = augmented[0][:, :N_STATES], augmented[1][:, :N_STATES, :N_STATES]
        if not self.heading_known:
            heading_reference.freeze_heading(self.x, self.P)
            self.P = self._turns.widen(self.P, self.C_nb, self.heading_rad, at_rest)

        rest = at_rest
        velocity_n = self.v_n.copy()
        H, R, innovation = self._measurements(C_nb, velocity_n)
        x, P = self.x, self.P
        zr_active = self._no_runs
        if augmented is not None:
            H_a, R_a, nu_a, zr_active = self.zero_rate_aid.augment(
                H, R, innovation, augmented, C_start, C_nb, zr_variance, rest)
            if H_a is not None:
                H, R, innovation, (x, P) = H_a, R_a, nu_a, augmented
        # Gyros that cannot resolve Earth rate, no heading: nothing learnt along the
        # tilt/horizontal-bias null vectors (tilt_bias).
        mapped = None if self.heading_known or self.earth_rate_blind is None else \
            tilt_bias.gain_map(self._C_lin, self._g_norm, x.shape[-1], self.earth_rate_blind)
        new_x, new_P, nis = kalman.update(x, P, innovation, H, R, gain_map=mapped)
        accepted = np.ones(self.runs, dtype=bool)
        if cfg.zupt_gate_nis > 0.0:
            # The motion gate looks at the ZUPT part alone; without other aiding that is
            # the update's own NIS. Gated runs keep their prior (zero gain).
            zupt_nis = self.zupt.gate_nis(self.P, innovation, nis, H.shape[-2])
            accepted = zupt_nis <= cfg.zupt_gate_nis
        gain = accepted if rest is None else accepted & rest
        if not gain.all():
            new_x, new_P, nis = kalman.update(x, P, innovation, H, R, gain, mapped)
        if new_x.shape[-1] > N_STATES:  # the clone is dropped
            new_x = np.ascontiguousarray(new_x[:, :N_STATES])
            new_P = np.ascontiguousarray(new_P[:, :N_STATES, :N_STATES])
        self.x, self.P = new_x, new_P
        if self.heading_reference is not None and rest is not None and not rest.all():
            self._heading_only_update(C_nb, ~rest)
        self.zero_rate_active = zr_active if gain is accepted and accepted.all() \
            else zr_active & gain
        self._feed_back()
        return StepResult(velocity_n=velocity_n, nis=nis, nis_dof=H.shape[-2],
                          accepted=gain, at_rest=at_rest,
                          zero_rate_active=self.zero_rate_active,
                          zero_rate_variance=zr_variance)

    def _heading_only_update(self, C_nb, runs):
        """Apply the heading reference alone to ``runs`` (not at rest: no ZUPT, no zero rate)."""
        H, R, innovation = self.heading_reference.rows(self.x, C_nb, self.heading_rad)
        self.x, self.P, _ = kalman.update(self.x, self.P, innovation, H, R, runs)

    def _measurements(self, C_nb, velocity_n):
        """Stacked H, R and innovations of ZUPT (eq. 28, 31) and heading (eq. 29, 32)."""
        if self.heading_reference is None:
            return self.zupt.stack(self.x, velocity_n)
        return self.zupt.stack(self.x, velocity_n,
                               self.heading_reference.rows(self.x, C_nb, self.heading_rad))

    def _feed_back(self):
        """Feed back (closed loop): correct velocity and attitude, zero those states."""
        # The estimate takes the whole correction, the linearization attitude its tilt part
        # only (see __init__: no turns from heading corrections).
        if self.runs == 1:
            self.v_n, self.C_nb, self._C_lin = feedback.correct_one(self.x[0], self.v_n[0],
                                                                    self.C_nb[0], self._C_lin[0])
        else:
            self.v_n = self.v_n - self.x[:, error_model.DV]
            self.C_nb, self._C_lin = feedback.correct_attitudes(self.x[:, error_model.PHI],
                                                                self.C_nb, self._C_lin)
        self.x[:, :6] = 0.0
        self._steps += 1
        if self._steps % feedback.ORTHONORMALIZE_STEPS == 0:  # against round-off
            self.C_nb = feedback.orthonormalize(self.C_nb)
            self._C_lin = feedback.orthonormalize(self._C_lin)
        if self.config.bias_feedback:
            self.accel_bias_feedback_b += self.x[:, error_model.BA]
            self.gyro_bias_feedback_b += self.x[:, error_model.BG]
            self.x[:, 6:12] = 0.0

    # -- heading reference (delegates to HeadingReference) --------------------------------
    def set_heading(self, heading_rad, sigma_rad, model=None):
        """
        Start (or replace) heading aiding with a reference heading [rad] and its sigma.

        Returns the runs whose INS heading was re-initialized to the reference because it
        was unknown or outside the linear range (more than 3 sigma off or over 5 deg).
        """
        model = self.config.heading_model if model is None else model
        heading_rad = np.broadcast_to(np.asarray(heading_rad, dtype=float), (self.runs,))
        reference = HeadingReference(heading_rad, sigma_rad, model,
                                     self.config.heading_white_fraction)
        sigma = reference.sigma_rad
        heading_reference.drop_reference_state(self.x, self.P)
        innovation = frames.wrap_to_pi(self.heading_rad - heading_rad)
        reset = heading_reference.needs_reset(innovation, self.heading_variance(), sigma)
        if not self.heading_known:
            reset[:] = True
        if np.any(reset):
            C_before = self.C_nb
            self.C_nb, self.v_n, self.x, self.P = heading_reference.reset_heading(
                self.C_nb, self.v_n, self.x, self.P, reset, innovation, sigma, model)
            # The same turn about down for the linearization attitude.
            self._C_lin = self.C_nb @ np.swapaxes(C_before, -1, -2) @ self._C_lin
        if model == 'constant':
            self.P[~reset, HEADING_REF, HEADING_REF] = sigma ** 2
        self.heading_reference = reference
        self.heading_known = True
        return reset

    def update_reference(self, heading_rad, sigma_rad=None):
        """
        Apply a new reading of the same heading source [rad].

        Only the measured value (and optionally its sigma) changes; a ``constant``-model reference
        error state is kept.
        """
        if self.heading_reference is None:
            raise ValueError('no heading reference is set: call set_heading first')
        self.heading_reference.replace(heading_rad, sigma_rad)

    def clear_heading(self):
        """Stop heading aiding (the heading estimate and its covariance stay)."""
        heading_reference.drop_reference_state(self.x, self.P)
        self.heading_reference = None

    def heading_variance(self):
        """Variance of the INS heading error [rad^2], shape (runs,); inf when unknown."""
        if not self.heading_known:
            return np.full(self.runs, np.inf)
        if self.runs == 1:
            return np.array([single_run.quadratic_form(
                single_run.heading_jacobian(self.C_nb[0].tolist()),
                self.P[0, error_model.PHI, error_model.PHI].tolist())])
        return heading_reference.heading_variance(self.C_nb, self.P)

    @property
    def heading_ref_rad(self):
        """Return the reference heading per run [rad] (runs,); None without heading aiding."""
        return None if self.heading_reference is None else self.heading_reference.heading_rad

    @property
    def heading_sigma_rad(self):
        """Return the 1-sigma of the reference [rad]; None without heading aiding."""
        return None if self.heading_reference is None else self.heading_reference.sigma_rad

    @property
    def heading_model(self):
        """Return the reference's error model (``HEADING_MODELS``); None without aiding."""
        return None if self.heading_reference is None else self.heading_reference.model

    # -- process noise (delegates to ProcessNoise) ----------------------------------------
    def set_white_noise(self, accel_vrw, gyro_arw):
        """
        Use new white-noise densities from the next step on.

        Use new white-noise densities (VRW [m/s/sqrt(s)], ARW [rad/sqrt(s)]) from the next
        step on; any inflation applied by :meth:`inflate_noise` is kept on top.
        """
        self.process_noise.set_white_noise(accel_vrw, gyro_arw)

    def set_bias_noise(self, accel_bias_rw, gyro_bias_rw):
        """Use new bias random walks [m/s^2/sqrt(s), rad/s/sqrt(s)] from the next step on."""
        self.process_noise.set_bias_noise(accel_bias_rw, gyro_bias_rw)

    def add_attitude_variance(self, variance):
        """
        Widen the attitude error by ``variance`` (runs,) [rad^2] about every axis.

        The rotation samples lost in transport leave untold (:mod:`~insalign_ros.core.
        alignment.sample_gaps`).
        """
        phi = error_model.PHI
        self.P = self.P.copy()
        self.P[:, phi, phi] += np.asarray(variance, dtype=float)[:, None, None] * np.eye(3)

    def add_bias_variance(self, accel_var, gyro_var):
        """
        Widen the bias priors (bias instability found late).

        Widen them by ``accel_var`` [m^2/s^4] and ``gyro_var`` [rad^2/s^2] per axis, along the
        directions ZUPTs cannot see (see :func:`process_noise.add_bias_variance`).
        """
        self.P = process_noise.add_bias_variance(
            self.P, self.C_nb, float(np.linalg.norm(self._g_n)), self.config.latitude_rad,
            self.heading_known, accel_var, gyro_var)

    def inflate_noise(self, factor):
        """
        Scale the white process noise and the velocity/attitude covariance.

        Scale the white process noise (VRW, ARW) and the velocity/attitude covariance by
        ``factor`` (variances): the remedy of the consistency monitor (core/nis_monitor).
        """
        self.process_noise.inflate(factor)
        self.P = process_noise.inflate_covariance(self.P, factor)

    def zupt_innovation_parts(self):
        """
        Return the ZUPT innovation variance and its white-process-noise share.

        Per-axis variances [m^2/s^2] of a ZUPT innovation, averaged over runs and axes:
        the whole predicted one ``H P H^T + R`` and the share of the last interval's white
        process noise (for covariance matching of Q, core/nis_monitor); 0 before a step with
        the current noise.
        """
        cache = self._discretizer.current(self.process_noise)
        qd = 0.0 if cache is None else float(np.mean(np.trace(np.broadcast_to(
                cache.Qd, (self.runs, N_STATES, N_STATES))[:, :3, :3],
                axis1=-2, axis2=-1))) / 3.0
        s = (float(np.mean(np.trace(self.P[:, :3, :3], axis1=-2, axis2=-1)))
             + float(np.trace(self.zupt.R))) / 3.0 + qd
        return s, qd

    # -- outputs ------------------------------------------------------------------------
    @property
    def rot_nb(self):
        """Attitude FRD -> NED of every run (a ``Rotation`` stack)."""
        from scipy.spatial.transform import Rotation  # lazily: see __init__
        return Rotation.from_matrix(self.C_nb)

    @property
    def heading_rad(self):
        """INS heading [rad] in [-pi, pi), shape (runs,)."""
        return frames.heading_from_C_nb(self.C_nb)

    @property
    def accel_bias_b(self):
        """Estimated accelerometer bias, FRD [m/s^2], shape (runs, 3)."""
        return self.accel_bias_feedback_b + self.x[:, error_model.BA]

    @property
    def gyro_bias_b(self):
        """Estimated gyro drift, FRD [rad/s], shape (runs, 3)."""
        return self.gyro_bias_feedback_b + self.x[:, error_model.BG]

    def coast(self, rotvec_b, dv_b, duration_s):
        """
        Mechanize over ``duration_s`` [s] without predict or update (a bridged data gap).

        ``rotvec_b`` [rad] and ``dv_b`` [m/s] (runs, 3) FRD: the increments over it; the
        covariance is the caller's (:meth:`propagate_covariance`, :meth:`add_attitude_variance`).
        """
        self._mechanization.step(self, np.asarray(rotvec_b, dtype=float),
                                 np.asarray(dv_b, dtype=float), None, float(duration_s))

    def propagate_covariance(self, duration_s):
        """Grow the covariance over a data gap [s] without mechanizing (the INS is static)."""
        F = self._discretizer.system_matrix(self._C_lin)
        Phi, Qd = kalman.van_loan(F, self.process_noise.Qc, float(duration_s))
        self.x, self.P = kalman.predict(self.x, self.P, Phi, Qd)
        if not self.heading_known:
            heading_reference.freeze_heading(self.x, self.P)
        # The INS did not mechanize over the gap: no attitude change to compare next step.
        self.zero_rate_aid.ready = False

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
The static aligner: input gate, coarse alignment, then fine alignment.

Fed sample by sample or in bulk with identical results.

This is the one object the live node, offline bag alignment and the Monte Carlo share::

    aligner = StaticAligner(AlignmentConfig(latitude_rad=...))
    for solution in aligner.add_samples(t_ns, f_b, omega_ib_b):   # FRD, SI
        ...

The phases only: rest is decided by ``rest_decisions``, the coarse window kept by
``coarse_window``, the filter intervals (fixed in integer nanoseconds, so chunking the input
does not change the result) by ``fine_intervals``; the hand-over, heading aiding, rate glue
and solutions by ``fine_start``, ``heading_requests``, ``rate_checks``, ``fine_solution``.
"""

import numpy as np

from insalign_ros.core.alignment import coarse, fine_start, rest_evidence, sample_gaps
from insalign_ros.core.alignment.coarse_window import CoarseBuffer
from insalign_ros.core.alignment.earth_monitor import EarthMonitor
from insalign_ros.core.alignment.fine_intervals import FineIntervals
from insalign_ros.core.alignment.fine_solution import at_stamp, at_stamps, SolutionBuilder
from insalign_ros.core.alignment.heading_requests import HeadingRequests
from insalign_ros.core.alignment.heading_seed import HeadingSeed
from insalign_ros.core.alignment.input_gate import InputGate
from insalign_ros.core.alignment.rate_checks import RateChecks
from insalign_ros.core.alignment.resampling import TrueRate
from insalign_ros.core.alignment.rest_decisions import RestDecider
from insalign_ros.core.alignment.solution import (PHASE_COARSE, PHASE_FINE,
                                                  PHASE_WAITING_FOR_DATA, Solution)
from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.ekf.fine_filter import FineAlignmentFilter
from insalign_ros.core.motion.motion_monitor import MotionMonitor
from insalign_ros.core.motion.rate_offset import RateOffset
from insalign_ros.core.nav import dcm, strapdown
from insalign_ros.core.noise.classes import NOISE_CLASSES
from insalign_ros.core.noise.plausibility import REST_RATE_LIMIT
from insalign_ros.core.noise.supervisor import NoiseSupervisor


class StaticAligner:
    """Coarse-then-fine static alignment of ``runs`` IMUs sharing one time base."""

    def __init__(self, config: AlignmentConfig, runs: int | None = None,
                 initial_rot_nb=None):
        """
        Create the aligner; ``initial_rot_nb`` may give the initial attitude.

        ``initial_rot_nb`` (a Rotation stack over runs, FRD -> NED) overrides
        ``config.initial_rph_rad`` when coarse alignment is off, e.g. per-run initial errors of a
        Monte Carlo study.
        """
        self.config = config.validate()
        self.runs = 1 if runs is None else int(runs)
        self._initial_rot_nb = initial_rot_nb
        if (config.coarse_duration_s == 0.0 and config.initial_rph_rad is None
                and initial_rot_nb is None):
            raise ValueError('an initial attitude (`initial_rph_rad`) is required when '
                             '`coarse_duration_s` is 0')
        self._batched = runs is not None
        self.gate = InputGate(config.max_gap_s, config.time_jump_back_s)
        self._period_ns = int(round(config.filter_period_s * 1e9))
        self.resets = 0
        self.last_error = ''
        self.last_reset_reason = ''
        """Why the alignment last restarted ('' never)."""
        self.samples_processed = 0
        self.noise = NoiseSupervisor(self.config)
        """Noise identification (noise: auto), consistency monitor and adaptation."""
        self._headings = HeadingRequests(self.config, self.noise)
        self._run_config = self.config
        self.motion = MotionMonitor(config.max_motion_s, config.motion_reset_count)
        # noise auto: until the coarse window is identified, the detector assumes the noisiest
        # class (it then flags only what is motion for any IMU); fine alignment rebuilds it with
        # the identified figures (_start_fine).
        self.rest = RestDecider(
            self.config, self.runs, self._period_ns, self.motion,
            config.with_sensor(max(NOISE_CLASSES.values(), key=lambda c: c.gyro_arw).spec)
            if self.noise.auto else config,
            RateOffset(config.latitude_rad, REST_RATE_LIMIT, self.runs))
        """Rest decisions: the stationarity detector and the rest checks."""
        self.rate_offset = self.rest.rate_offset
        """A constant rate far above any class's bias, gravity fixed: a gyro offset, removed."""
        self._norm_warned = False  # the coarse window found |f| off g (rest_evidence)
        self._coarse_buffer = CoarseBuffer(config.coarse_duration_s)
        self.true_rate = TrueRate()
        """Sample-and-hold or interpolated input taken back to the sensor's rate."""
        self.earth = EarthMonitor()
        """The Earth-rate check over the rest record (its findings outlive restarts)."""
        self._rate_checks = RateChecks(self.rate_offset, self.earth, self.noise)
        self._solutions = SolutionBuilder(self.config, self.runs, self.rate_offset, self.motion,
                                          self.gate, self.noise)
        self._intervals = FineIntervals(self._period_ns)
        self._last_sample = None  # (omega_ib_b, f_b) before the next batch (sample_gaps)
        self._long_gap = None  # (gap [s], the sample before it) until the sample after it
        self._restart()

    # -- public API -----------------------------------------------------------------------
    @property
    def phase(self) -> int:
        """PHASE_WAITING_FOR_DATA, PHASE_COARSE, PHASE_FINE or PHASE_ALIGNED."""
        return self._phase

    @property
    def filter(self) -> FineAlignmentFilter | None:  # noqa: A003 (public API name)
        """Return the fine-alignment filter once coarse alignment is done."""
        return self._filter

    @property
    def solution(self) -> Solution | None:
        """Return the newest filter solution, or None before the first filter step."""
        return self._solution

    @property
    def detector(self):
        """Return the stationarity detector, or None when it is off."""
        return self.rest.detector

    @property
    def moving(self) -> bool:
        """Whether the IMU moves now (stationarity detector or ZUPT gate)."""
        return self.motion.moving

    @property
    def latitude_rad(self) -> float:
        """Latitude the alignment runs with [rad]: the given one, or the gyros' (earth_check)."""
        return self._run_config.latitude_rad

    @property
    def heading_aided(self) -> bool:
        """Whether a heading reference is in use (or waiting for fine alignment)."""
        return self._headings.active

    def reset(self, reason=''):
        """Start over at coarse alignment; a heading request stays and is re-applied."""
        self.resets += 1
        self.last_error = reason
        self.last_reset_reason = reason
        self.gate.restart()
        self.motion.restart()
        self._restart()

    def set_heading(self, heading_rad, sigma_rad, model=None, force=False) -> str:
        """
        Use a known heading [rad] with 1-sigma ``sigma_rad`` from now on (case 2).

        A reference that contradicts the gyrocompass (:mod:`heading_check`) is not applied
        unless ``force``; the returned text and a warning say why. Raises ``ValueError`` on a
        non-finite heading or a non-positive sigma; the filter is untouched then. Returns a
        human-readable description of what happened.
        """
        return self._headings.set_heading(self._filter, heading_rad, sigma_rad, model, force)

    def heading_measurement(self, heading_rad, sigma_rad, model=None) -> str:
        """
        Apply a reading of a continuous heading source (a heading topic, a dual-antenna GNSS).

        The first reading starts aiding like :meth:`set_heading`; later readings with the
        same model only replace the measured value, so a ``constant`` reference error stays
        one state and a ``white`` one is a fresh independent error at every filter update.
        """
        return self._headings.measurement(self._filter, heading_rad, sigma_rad, model)

    def clear_heading(self) -> str:
        """Stop heading aiding (back to ZUPT only, case 1)."""
        return self._headings.clear(self._filter)

    def add_samples(self, t_ns, f_b, omega_ib_b) -> list:
        """
        Feed IMU samples; returns the solutions of the filter steps they completed.

        Parameters
        ----------
        t_ns : array_like of int, shape (n,)
            Sample stamps [ns]; sample k covers (t[k-1], t[k]].
        f_b : array_like, shape ([runs,] n, 3)
            Specific force, FRD [m/s^2].
        omega_ib_b : array_like, shape ([runs,] n, 3)
            Angular rate w.r.t. inertial space, FRD [rad/s].

        """
        t_ns = np.asarray(t_ns, dtype=np.int64).reshape(-1)
        f_b = np.asarray(f_b, dtype=float)
        omega_ib_b = np.asarray(omega_ib_b, dtype=float)
        if not self._batched:
            f_b, omega_ib_b = f_b.reshape(1, -1, 3), omega_ib_b.reshape(1, -1, 3)
        if f_b.shape != (self.runs, t_ns.size, 3) or omega_ib_b.shape != f_b.shape:
            raise ValueError(f'`f_b` and `omega_ib_b` must have shape ([runs,] n, 3) with n = '
                             f'{t_ns.size}, got {f_b.shape} and {omega_ib_b.shape}')
        t_ns, f_b, omega_ib_b = self.true_rate.filter(t_ns, f_b, omega_ib_b)
        if self.true_rate.warning and self.true_rate.warning not in self.noise.warnings:
            self.noise.add_check([self.true_rate.warning])
        solutions = []
        for segment in self.gate.split(t_ns, f_b, omega_ib_b):
            if segment.kind == 'reset':
                self.rest.reset()
                self.reset('time jumped backwards: alignment restarted')
            elif segment.kind == 'gap':
                self._on_gap(segment.gap_ns)
            else:
                i = segment.index
                solutions += self._accept(t_ns[i], f_b[:, i], omega_ib_b[:, i])
        return solutions

    @property
    def samples_rejected(self) -> int:
        """Return the number of samples the input gate dropped."""
        return self.gate.counters.rejected

    # -- internals ----------------------------------------------------------------------
    def _restart(self):
        self.earth.restart()
        self._phase = PHASE_WAITING_FOR_DATA
        self._filter = None
        self._long_gap = None
        self.heading_seed = None
        self._solution = None
        self._intervals.stop()
        self._coarse_buffer.clear()
        self.coarse_window = None
        self._motion_count = 0

    def _accept(self, t_ns, f_b, omega_ib_b):
        """Route samples through the phases in a loop: each hands back what it did not use."""
        self.samples_processed += t_ns.size
        solutions = []
        samples = (t_ns, f_b, omega_ib_b)
        while samples is not None and samples[0].size:
            phase = (self._coarse if self._phase in (PHASE_WAITING_FOR_DATA, PHASE_COARSE)
                     else self._fine)
            samples = phase(*samples, solutions)
        return solutions

    def _coarse(self, t_ns, f_b, omega_ib_b, solutions):
        """
        Collect the coarse window; at its end, align analytically and start fine.

        A window with angular motion (sway) is aligned in inertial frames instead of from mean
        rates, and extended (up to ``coarse_max_duration_s``) until that heading is resolved.
        Returns the samples it did not use (``solutions``: the phases' shared signature).
        """
        cfg = self.config
        if cfg.coarse_duration_s == 0.0:
            self._start_fine(t_ns[0], None)
            return t_ns[1:], f_b[:, 1:], omega_ib_b[:, 1:]
        buffer = self._coarse_buffer
        if not buffer.active:
            self._phase = PHASE_COARSE
            buffer.start(t_ns[0])
        n_in = buffer.take(t_ns, f_b, omega_ib_b)
        rest = (t_ns[n_in:], f_b[:, n_in:], omega_ib_b[:, n_in:])
        moved = self.rest.coarse_motion(buffer)
        if moved:
            self.last_error = moved
            if not buffer.active:
                self._phase = PHASE_WAITING_FOR_DATA
            return rest
        if t_ns[n_in - 1] < buffer.end_ns:
            return rest
        t_all, f_all, w_all = buffer.joined()
        dt_all = np.diff(t_all, prepend=t_all[0]) * 1e-9
        dt_all[0] = dt_all[1:].mean() if t_all.size > 1 else cfg.filter_period_s
        w_raw, w_all = w_all, self.rate_offset.finish(f_all, w_all, dt_all)
        f_mean, omega_mean = f_all.mean(axis=1), w_all.mean(axis=1)
        problem = self.rest.rest_check(f_mean, omega_mean)
        if problem:
            self.last_error = problem
            buffer.clear()
            return rest
        noise_config = self.noise.coarse_config(f_all, w_all, dt_all)
        window = coarse.CoarseWindow(t_all, f_all, w_all, noise_config)
        self._run_config, warnings = rest_evidence.data_priors(
            noise_config, f_mean, omega_mean, self.rate_offset, float(dt_all.sum()),
            not self.noise.auto, window.angular_motion)
        self.noise.add_check(warnings)
        self._norm_warned = any(w.startswith('mean specific force') for w in warnings)
        if self._run_config is not noise_config:
            window = coarse.CoarseWindow(t_all, f_all, w_all, self._run_config)
        sway_target = min(cfg.sway_heading_sd_rad, cfg.heading_resolvable_sd_rad)
        if window.angular_motion and window.heading_sd > sway_target:
            needed_s = min(window.duration_needed_s(sway_target),
                           cfg.coarse_max_duration_s)
            end_ns = buffer.t0_ns + int(round(needed_s * 1e9))
            if end_ns > int(t_all[-1]):
                buffer.end_ns = end_ns
                return rest
        # The Earth check sees the rates as measured (an offset removed is its finding too).
        refusal, checked_config = self._rate_checks.window(f_all, w_raw, window,
                                                           self._run_config, cfg.latitude_known)
        if refusal:
            self.last_error = refusal
            buffer.clear()
            return rest
        if checked_config is not self._run_config:
            self._run_config = checked_config
            window = coarse.CoarseWindow(t_all, f_all, w_all, self._run_config)
        self.coarse_window = window
        self._start_fine(t_all[-1], window)
        return rest

    def _start_fine(self, t_ns, window):
        cfg = self._run_config
        C_nb, filter_config, heading_known = fine_start.initial_attitude(
            cfg, window, self.runs, self._initial_rot_nb)
        self._filter = FineAlignmentFilter(filter_config, C_nb, heading_known)
        if heading_known and cfg.coarse_prior == 'window':
            fine_start.correlate_window_heading(self._filter, cfg, window)
        if self.rate_offset.active:  # the tilt follows the accelerometers (ekf/tilt_bias)
            self._filter.earth_rate_blind = self.rate_offset.active_runs.copy()
        # A heading the window could not resolve: the growing gyrocompass may later.
        # A removed rate offset is tracked at rest: it would absorb what a turn shows.
        self.heading_seed = None if heading_known else HeadingSeed(
            cfg, self.runs, window, two_position=not self.rate_offset.active)
        self.noise.start_filter(self._filter)
        if self.noise.auto and self.detector is not None:
            self.rest.rebuild(cfg)  # with the identified noise and priors
            if window is not None and self._norm_warned:  # the |f| the window measured
                self.detector.expect_magnitude(np.linalg.norm(window.f_mean, axis=-1),
                                               cfg.accel_vrw ** 2 / window.averaging_s)
        fine_start.prime_zero_rate(self._filter, cfg, window, C_nb)
        self._phase = PHASE_FINE
        self._intervals.start(t_ns)
        self._last_sample = None
        self._solutions.start(filter_config, t_ns)
        self._headings.apply(self._filter)

    def _fine(self, t_ns, f_b, omega_ib_b, solutions):
        """Append the solutions of the completed intervals; return the samples after a reset."""
        if self._long_gap is not None:  # the first sample after it: bridge it
            gap_s, before = self._long_gap
            self._long_gap = None
            after = (self.rate_offset.remove(omega_ib_b[:, :1])[:, 0], f_b[:, 0])
            sample_gaps.bridge_long_gap(self._filter, before, after, gap_s)
        batch = self._intervals.add(t_ns, f_b, omega_ib_b)
        if batch is None:
            return None
        t_all, f_all, w_all, dt_all, starts, n_done = batch
        w_raw, w_all = w_all, self.rate_offset.remove(w_all)
        w_mech, f_mech, gap_var = sample_gaps.bridge(
            w_all[:, :n_done], f_all[:, :n_done], dt_all[:n_done], starts, self._last_sample)
        self._last_sample = (w_all[:, n_done - 1], f_all[:, n_done - 1])
        rotvec, dv, duration = strapdown.segment_increments(w_mech, f_mech, dt_all[:n_done],
                                                            starts)
        if gap_var is not None:  # per interval: what the lost samples leave untold
            gap_var = np.add.reduceat(gap_var, starts, axis=1)
        ends = batch.ends
        self.noise.add_interval_data(f_all[:, :n_done], w_all[:, :n_done], dt_all[:n_done],
                                     dv, rotvec, duration, starts)
        # Every interval's body rotation in one call (a Rotation costs ~20 us each).
        C_bb = dcm.from_rotvec(rotvec.reshape(-1, 3)).reshape(
            rotvec.shape + (3,))
        snapshot = self.rest.snapshot()
        at_rest_all = self.rest.intervals(f_all, w_all, dt_all, starts, ends, dv, C_bb)
        pending = []
        for k in range(starts.size):
            at_rest = (self.rest.interval(f_all, w_all, dt_all, starts[k], ends[k] + 1,
                                          (dv[:, k], C_bb[:, k]))
                       if at_rest_all is None else at_rest_all[:, k])
            rotvec_k, C_bb_k = self._rate_checks.track(rotvec[:, k], C_bb[:, k], dv[:, k],
                                                       duration[k], at_rest)
            if gap_var is not None and gap_var[:, k].any():
                self._filter.add_attitude_variance(gap_var[:, k])
            solution = self._step(rotvec_k, dv[:, k], duration[k], t_all[ends[k]], C_bb_k,
                                  at_rest)
            # The stamps' attitudes in one product after the loop (nothing reads a solution's
            # attitude before).
            pending.append((solution, w_all[:, ends[k]], dt_all[ends[k]],
                            duration[k] / max(ends[k] + 1 - starts[k], 1)))
            solutions.append(solution)
            if self._filter is None:
                at_stamps(pending, self.config.latitude_rad)
                # A motion reset inside the batch: what follows starts coarse alignment again,
                # exactly as if it had arrived in later calls. The detector decided the whole
                # batch ahead: take it back to where the sequence stopped.
                if at_rest_all is not None:
                    self.rest.restore(snapshot)
                    for j in range(k + 1):
                        self.rest.interval(f_all, w_all, dt_all, starts[j], ends[j] + 1,
                                           (dv[:, j], C_bb[:, j]))
                rest = slice(ends[k] + 1, None)
                return t_all[rest], f_all[:, rest], w_raw[:, rest]
        at_stamps(pending, self.config.latitude_rad)
        return None

    def _step(self, rotvec_b, dv_b, duration_s, t_ns, C_bb=None, at_rest=None):
        f = self._filter
        result = f.step(rotvec_b, dv_b, duration_s, C_bb, at_rest=at_rest)
        self.noise.after_step(f, result)
        earth_reason = self._rate_checks.interval(
            rotvec_b, dv_b, duration_s, result.accepted if at_rest is None
            else np.asarray(at_rest) & result.accepted, self._run_config)
        if self.heading_seed is not None:
            fresh = self.heading_seed.after_step(f, rotvec_b, dv_b, duration_s, at_rest)
            if fresh is not None:
                self._filter = fresh
                self.noise.start_filter(fresh)
        stationary = bool(result.accepted.all())
        if self.detector is None:
            self._motion_count = 0 if stationary else self._motion_count + 1
            solution = self._make_solution(t_ns, result, stationary, None)
            if self._motion_count >= self.config.motion_reset_count:
                self.reset('not at rest: ZUPTs rejected repeatedly, alignment restarted')
            elif earth_reason:
                self.reset(earth_reason)
            return solution
        rest = np.ones(self.runs, dtype=bool) if at_rest is None else at_rest
        reason = self.motion.interval(int(t_ns) - int(round(duration_s * 1e9)), t_ns, rest,
                                      result.accepted, result.velocity_n)
        solution = self._make_solution(t_ns, result, stationary, rest)
        if reason or earth_reason:
            self.reset(reason or earth_reason)
        return solution

    def _make_solution(self, t_ns, result, stationary, at_rest):
        solution = self._solutions.make(self._filter, t_ns, result, stationary, at_rest,
                                        self.samples_processed)
        self._phase = solution.phase
        self._solution = solution
        return solution

    def _on_gap(self, gap_ns):
        """Handle a long gap: finish the partial interval, grow the covariance, restart."""
        if self._filter is None:
            self._coarse_buffer.clear()
            self._phase = PHASE_WAITING_FOR_DATA
            return
        self._flush_pending()
        before, self._last_sample = self._last_sample, None  # the intervals restart after it
        self.noise.restart_intervals()
        if self._filter is not None:  # the partial interval may have restarted the alignment
            self._filter.propagate_covariance(gap_ns * 1e-9)
            if before is not None:
                self._long_gap = (gap_ns * 1e-9, before)

    def _flush_pending(self):
        data = self._intervals.flush()
        if data is None:
            return
        t_all, f_all, w_all, dt_all = data
        w_all = self.rate_offset.remove(w_all)
        rotvec, dv, duration = strapdown.segment_increments(w_all, f_all, dt_all,
                                                            np.array([0]))
        at_rest = self.rest.interval(f_all, w_all, dt_all, 0, t_all.size)
        self.noise.unqueued_step()
        rotvec_b, C_bb = self._rate_checks.track(rotvec[:, 0], None, dv[:, 0], duration[0],
                                                 at_rest)
        at_stamp(self._step(rotvec_b, dv[:, 0], duration[0], t_all[-1], C_bb, at_rest),
                 w_all[:, -1], dt_all[-1], self.config.latitude_rad,
                 duration[0] / max(t_all.size, 1))
        self._last_sample = (w_all[:, -1], f_all[:, -1])  # the last before a gap

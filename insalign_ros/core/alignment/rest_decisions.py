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
The aligner's rest decisions: the stationarity detector, and the rest checks of the means.

:class:`RestDecider` owns the detector and decides, for
:class:`~insalign_ros.core.alignment.aligner.StaticAligner`, whether the coarse window moved
(coarse alignment waits for rest), whether fine intervals are at rest (no ZUPT while moving;
a bag's intervals in one call), and whether a window's mean force and rate can be rest at all.
"""

import numpy as np

from insalign_ros.core.alignment.rest_evidence import (gravity_problem, MAX_NORM_ERROR,
                                                       norm_error_sd)
from insalign_ros.core.motion.stationarity import StationarityDetector
from insalign_ros.core.nav import earth

GRAVITY_TOLERANCE = MAX_NORM_ERROR
"""Relative: the mean specific force must be within 12 % of normal gravity (issue 14: real
uncalibrated units are off by percents; rest_evidence warns and widens the priors)."""
MAX_REST_RATE = 0.05
"""Mean angular rate above which the window is motion, or not in rad/s [rad/s]."""


class RestDecider:
    """
    Rest decisions of ``runs`` IMUs over filter periods of ``period_ns``.

    ``config`` gives the site (latitude, height) of the rest checks; ``motion`` (a
    :class:`~insalign_ros.core.motion.motion_monitor.MotionMonitor`) records the coarse
    window's detector windows.
    """

    def __init__(self, config, runs: int, period_ns: int, motion, detector_config=None,
                 rate_offset=None):
        """
        Create the decider; the detector is built from ``detector_config`` (else config).

        ``rate_offset`` (a :class:`~insalign_ros.core.motion.rate_offset.RateOffset`, optional)
        takes a constant gyro offset out of the coarse window's rates before the detector.
        """
        self.config = config
        self.runs = int(runs)
        self.period_ns = int(period_ns)
        self.motion = motion
        self.rate_offset = rate_offset
        self._undecided = None  # (start, end) stamps [ns] of the periods a pending rate holds
        self.detector = None
        self.rebuild(config if detector_config is None else detector_config, coarse=True)

    def rebuild(self, cfg, coarse=False):
        """
        Build the detector with the noise and priors of ``cfg`` (None when it is off).

        ``coarse``: before a coarse window has measured |f|, it may be off g by an uncalibrated
        scale error (rest_evidence.norm_error_sd).
        """
        accel_bias_sd = (max(cfg.accel_bias_sd, norm_error_sd(cfg)) if coarse
                         else cfg.accel_bias_sd)
        self.detector = None if not cfg.stationarity_detector else StationarityDetector(
            cfg.accel_vrw, cfg.gyro_arw, accel_bias_sd, cfg.gyro_bias_sd, cfg.latitude_rad,
            cfg.height_m, cfg.stationarity_false_alarm, cfg.rest_max_rate_radps,
            cfg.zupt_sigma_mps, self.runs)

    def rest_check(self, f_mean, omega_mean) -> str:
        """
        Return why mean force and rate (runs, 3) cannot be rest, or '' when they can.

        ``f_mean`` FRD [m/s^2] must be gravity, ``omega_mean`` FRD [rad/s] below MAX_REST_RATE.
        """
        g = earth.normal_gravity(self.config.latitude_rad, self.config.height_m)
        problem = gravity_problem(f_mean, g)
        if problem:
            return problem
        if float(np.max(np.linalg.norm(omega_mean, axis=-1))) > MAX_REST_RATE:
            return (f'mean angular rate is {np.linalg.norm(omega_mean[0]):.4f} rad/s: the IMU '
                    'is turning, or rates are not in rad/s')
        return ''

    def coarse_motion(self, buffer) -> str:
        """
        Run the detector over the newly complete periods of the coarse window ``buffer``.

        If one moves, drop the window through that period (coarse alignment needs rest) and
        return why; '' when it stays at rest (or the detector is off).
        """
        if self.detector is None:
            return ''
        t_all, f_all, w_all = buffer.joined()
        moved_until = None
        while buffer.check_ns + self.period_ns <= int(t_all[-1]):
            lo = int(np.searchsorted(t_all, buffer.check_ns, side='right'))
            end_ns = buffer.check_ns + self.period_ns
            hi = int(np.searchsorted(t_all, end_ns, side='right'))
            buffer.check_ns = end_ns
            if hi - lo < 2:
                continue
            dt = np.diff(t_all[lo - 1:hi]) * 1e-9
            if self.rest_check(f_all[:, lo:hi].mean(axis=1), np.zeros((self.runs, 3))):
                continue  # not gravity at all (units): the rest check of the window says so
            w = w_all[:, lo:hi]
            if self.rate_offset is not None:
                w = self.rate_offset.probe(f_all[:, lo:hi], w, dt)
            decision = self.detector.window(f_all[:, lo:hi], w, dt)
            moving = not decision.at_rest.all()
            moving = self._pending_rate(moving, float(dt.sum()), t_all[lo - 1],
                                        t_all[hi - 1], buffer)
            if moving is None:
                continue
            self.motion.coarse_window(t_all[lo - 1], t_all[hi - 1], moving)
            if moving:
                moved_until = end_ns
                rate = float(np.max(decision.rate_radps))
                # The next window starts at the first sample after this period, however the
                # data arrive (in one bag or message by message): its periods count from there.
                if hi < t_all.size:
                    buffer.check_ns = int(t_all[hi])
        if moved_until is None:
            return ''
        buffer.drop_through(moved_until)
        return (f'moving (stationarity detector; rate up to {rate:.3g} rad/s): '
                'coarse alignment waits for rest')

    def _pending_rate(self, moving, duration_s, t_start_ns, t_end_ns, buffer):
        """
        Settle a pending constant rate (rate_offset) with one period's detector decision.

        Returns whether the period moved, or None while the rate is undecided: the period
        waits and the window grows to hold it. When it settles, the waiting periods are
        recorded as what it was: motion (a turn, and a rate step is motion) or rest (an offset).
        """
        if self.rate_offset is None:
            return moving
        verdict = self.rate_offset.settle(moving, duration_s)
        if self.rate_offset.pending:
            start = t_start_ns if self._undecided is None else self._undecided[0]
            self._undecided = (start, t_end_ns)
            buffer.end_ns = max(buffer.end_ns, buffer.check_ns + self.period_ns)
            return None
        if self._undecided is not None:
            self.motion.coarse_window(*self._undecided, verdict == 'turn')
            self._undecided = None
        return moving or verdict == 'turn'

    def intervals(self, f_all, w_all, dt_all, starts, ends, dv, C_bb):
        """
        Return the rest decisions (runs, k) of ``k`` intervals of equal length at once.

        Samples ``f_all``, ``w_all`` FRD (runs, n, 3), ``dt_all`` (n,) [s]; interval j is
        samples ``starts[j]..ends[j]``, with increments ``dv`` (runs, k, 3) and ``C_bb``
        (runs, k, 3, 3). None when the detector is off, or the intervals differ in length (then
        :meth:`interval` decides them one by one, with the same result).
        """
        if self.detector is None or starts.size < 2:
            return None
        n = int(ends[0] - starts[0] + 1)
        if not np.all(ends - starts + 1 == n) or not np.all(np.diff(starts) == n):
            return None
        lo, hi = int(starts[0]), int(starts[0]) + starts.size * n
        shape = (self.runs, starts.size, n, 3)
        return self.detector.windows(f_all[:, lo:hi].reshape(shape),
                                     w_all[:, lo:hi].reshape(shape),
                                     dt_all[lo:hi].reshape(starts.size, n), (dv, C_bb)).at_rest

    def interval(self, f_all, w_all, dt_all, lo, hi, increments=None):
        """Return the detector's rest decision (runs,) on samples lo:hi (None without it)."""
        if self.detector is None:
            return None
        return self.detector.window(f_all[:, lo:hi], w_all[:, lo:hi], dt_all[lo:hi],
                                    increments).at_rest

    def snapshot(self):
        """Return the detector's learnt state (None without it), for :meth:`restore`."""
        return None if self.detector is None else self.detector.snapshot()

    def restore(self, snapshot):
        """Take the detector back to ``snapshot``."""
        if self.detector is not None:
            self.detector.restore(snapshot)

    def reset(self):
        """Forget what the detector learnt and a pending rate's periods (time jumped back)."""
        if self.detector is not None:
            self.detector.reset()
        self._undecided = None
        if self.rate_offset is not None:
            self.rate_offset.drop_pending()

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
A late heading: restart the fine filter from the growing gyrocompass once it holds one.

When the coarse window cannot resolve the heading (its sigma above
``heading_resolvable_sd_rad``), fine alignment runs with the heading frozen. Meanwhile the
:class:`~.gyrocompass.GrowingGyrocompass` sums every interval at rest; as soon as its heading
sigma is inside the same threshold (the filter's linear range) for every run, the filter is
started again from the gyrocompass attitude with the joint prior of attitude and biases. The
new filter sees only later data, so nothing is counted twice: the past is all in the prior.
"""

import dataclasses

import numpy as np

from insalign_ros.core.alignment import coarse
from insalign_ros.core.alignment.gyrocompass import GrowingGyrocompass
from insalign_ros.core.alignment.two_position import SEED_SD_RAD, TwoPosition
from insalign_ros.core.ekf import N_STATES
from insalign_ros.core.ekf.fine_filter import FineAlignmentFilter
from insalign_ros.core.nav import dcm, error_model, frames


class HeadingSeed:
    """Watch a heading-frozen filter's intervals and hand over a filter with a heading."""

    def __init__(self, config, runs, window=None, two_position=True):
        """
        Watch from the coarse ``window`` on, with the run's (identified) ``config``.

        ``two_position``: also try the two-position gyrocompass after a turn (not where a
        removed gyro offset is tracked at rest: the tracking takes in what the turn shows).
        """
        self.config = config
        self.gyrocompass = GrowingGyrocompass(config, runs)
        if window is not None and not window.angular_motion:
            self.gyrocompass.seed(window.f_mean, window.omega_mean, window.duration_s)
        self.positions = TwoPosition(config, runs) if two_position else None
        """The rest before the last turn (the two-position gyrocompass)."""
        self.two_position = False
        """Whether the filter was restarted from the two-position gyrocompass."""
        self.seeded_at_s = None
        """Rest time [s] of the gyrocompass the filter was restarted from (None: not yet)."""

    def after_step(self, fine_filter, rotvec_b, dv_b, duration_s, at_rest=None):
        """
        Add the interval (FRD increments, [rad], [m/s], over [s]); return a new filter or None.

        ``at_rest`` (bool (runs,), None: all) restarts the sums of the runs that moved.
        """
        if fine_filter.heading_known:
            return None
        g = self.gyrocompass
        if self.positions is not None:
            self.positions.observe(fine_filter.C_nb, g, duration_s, at_rest)
        g.add(dv_b, rotvec_b, duration_s, at_rest)
        cfg = self.config
        limit = cfg.heading_resolvable_sd_rad
        # The first-order sigma (cheap) first: the joint prior costs a Jacobian per run.
        if coarse.coarse_heading_sd(cfg.gyro_bias_sd, cfg.gyro_arw, float(g.duration_s.min()),
                                    cfg.latitude_rad) > 1.2 * limit:
            return self._two_position(fine_filter)
        sd = g.heading_sd()
        if not np.all(sd <= limit):
            return self._two_position(fine_filter)
        return self._restart(fine_filter, sd)

    def _two_position(self, old):
        """Restart from the two-position gyrocompass once it holds the heading, else None."""
        solution = (None if self.positions is None
                    else self.positions.solve(old.C_nb, self.gyrocompass))
        if solution is None:
            return None
        alpha, var_alpha, b, P_b, cov_alpha_b = solution
        sd_alpha = np.sqrt(var_alpha)
        if not np.all(sd_alpha <= min(self.config.heading_resolvable_sd_rad, SEED_SD_RAD)):
            return None
        # The INS frame is NED turned by alpha about the vertical: turn the attitude back.
        zero = np.zeros_like(alpha)
        R = frames.C_nb_from_rph(zero, zero, -alpha)
        fresh = self._fresh(dcm.orthonormalize(R @ old.C_nb), sd_alpha)
        # Velocity, tilt and accelerometer bias go on as the old filter had them; heading and
        # gyro bias are the two-position solution's (phi_D = alpha_hat - alpha: the error of
        # the estimate of alpha, against the bias state's true-minus-estimate: minus).
        # Velocity and attitude errors are in the INS frame: turned with it.
        T = np.tile(np.eye(old.P.shape[-1]), (old.runs, 1, 1))
        T[:, error_model.DV, error_model.DV] = R
        T[:, error_model.PHI, error_model.PHI] = R
        P = T @ old.P @ np.swapaxes(T, -1, -2)
        d, bg = error_model.PHI_D, np.arange(error_model.BG.start, error_model.BG.stop)
        P[:, d, :] = P[:, :, d] = 0.0
        P[:, bg, :] = P[:, :, bg] = 0.0
        P[:, d, d] = var_alpha
        P[:, bg[:, None], bg] = P_b
        P[:, d, bg] = P[:, bg, d] = -cov_alpha_b
        self._set_prior(fresh, P)
        fresh.x[:, error_model.BA] = old.x[:, error_model.BA]
        fresh.x[:, error_model.BG] = b - old.gyro_bias_feedback_b
        fresh.accel_bias_feedback_b = old.accel_bias_feedback_b.copy()
        fresh.gyro_bias_feedback_b = old.gyro_bias_feedback_b.copy()
        fresh.v_n = np.einsum('rij,rj->ri', R, old.v_n)
        self.two_position = True
        self.seeded_at_s = float(self.gyrocompass.duration_s.min())
        return fresh

    def _restart(self, old, heading_sd):
        g = self.gyrocompass
        fresh = self._fresh(g.attitude_dcm(), heading_sd)
        self._set_prior(fresh, g.prior())
        self.seeded_at_s = float(g.duration_s.min())
        return fresh

    def _fresh(self, C_nb, heading_sd):
        """Return a filter at ``C_nb`` (runs, 3, 3), its heading prior the worst run's."""
        sd = list(self.config.initial_attitude_sd_rad)
        sd[2] = float(np.max(heading_sd))
        # The zero-rate aid stays off here: it buys a bias-limited IMU nothing at one position
        # (tactical 600 s: 5.09 deg with it, 5.08 without) and after turns it made the heading
        # overconfident (four positions, 10 runs: RMS error/sigma 2.5 with it, 1.08 without).
        return FineAlignmentFilter(dataclasses.replace(
            self.config, initial_attitude_sd_rad=tuple(sd), zero_rate='off'), C_nb, True)

    @staticmethod
    def _set_prior(fresh, P_paper):
        """Give ``fresh`` the prior of the 12 paper states; its extra states keep their own."""
        P = np.zeros_like(fresh.P)
        P[:, :error_model.N_STATES, :error_model.N_STATES] = \
            P_paper[:, :error_model.N_STATES, :error_model.N_STATES]
        P[:, N_STATES - 1:, N_STATES - 1:] = fresh.P[:, N_STATES - 1:, N_STATES - 1:]
        fresh.P = P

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
from insalign_ros.core.ekf import N_STATES
from insalign_ros.core.ekf.fine_filter import FineAlignmentFilter
from insalign_ros.core.nav import error_model


class HeadingSeed:
    """Watch a heading-frozen filter's intervals and hand over a filter with a heading."""

    def __init__(self, config, runs, window=None):
        """``config``: the run's (identified) configuration; ``window``: the coarse window."""
        self.config = config
        self.gyrocompass = GrowingGyrocompass(config, runs)
        if window is not None and not window.angular_motion:
            self.gyrocompass.seed(window.f_mean, window.omega_mean, window.duration_s)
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
        g.add(dv_b, rotvec_b, duration_s, at_rest)
        cfg = self.config
        limit = cfg.heading_resolvable_sd_rad
        # The first-order sigma (cheap) first: the joint prior costs a Jacobian per run.
        if coarse.coarse_heading_sd(cfg.gyro_bias_sd, cfg.gyro_arw, float(g.duration_s.min()),
                                    cfg.latitude_rad) > 1.2 * limit:
            return None
        sd = g.heading_sd()
        if not np.all(sd <= limit):
            return None
        return self._restart(fine_filter, sd)

    def _restart(self, old, heading_sd):
        g = self.gyrocompass
        sd = list(self.config.initial_attitude_sd_rad)
        sd[2] = float(np.max(heading_sd))
        # The zero-rate aid stays off here: it buys a bias-limited IMU nothing at one position
        # (tactical 600 s: 5.09 deg with it, 5.08 without) and after turns it made the heading
        # overconfident (four positions, 10 runs: RMS error/sigma 2.5 with it, 1.08 without).
        fresh = FineAlignmentFilter(dataclasses.replace(
            self.config, initial_attitude_sd_rad=tuple(sd), zero_rate='off'), g.attitude(),
            True)
        P = np.zeros_like(fresh.P)
        P[:, :error_model.N_STATES, :error_model.N_STATES] = g.prior()
        P[:, N_STATES - 1:, N_STATES - 1:] = fresh.P[:, N_STATES - 1:, N_STATES - 1:]
        fresh.P = P
        self.seeded_at_s = float(g.duration_s.min())
        return fresh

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
The aligner's use of the stationarity detector: building it, and its decisions.

A mixin of :class:`~insalign_ros.core.alignment.aligner.StaticAligner`: the detector on the coarse
window (coarse alignment waits for rest) and on the fine intervals (no ZUPT while moving),
a bag's intervals decided in one call.
"""

import numpy as np

from insalign_ros.core.alignment.solution import PHASE_WAITING_FOR_DATA
from insalign_ros.core.motion.stationarity import StationarityDetector


class DetectorUse:
    """Stationarity decisions for :class:`~insalign_ros.core.alignment.aligner.StaticAligner`."""

    def _make_detector(self, cfg):
        if not cfg.stationarity_detector:
            return None
        return StationarityDetector(
            cfg.accel_vrw, cfg.gyro_arw, cfg.accel_bias_sd, cfg.gyro_bias_sd, cfg.latitude_rad,
            cfg.height_m, cfg.stationarity_false_alarm, cfg.rest_max_rate_radps,
            cfg.zupt_sigma_mps, self.runs)

    def _coarse_motion_check(self) -> bool:
        """
        Run the detector over the coarse window's newly complete periods.

        If one moves, drop the window up to its end (coarse alignment needs rest) and return
        True.
        """
        t_all, f_all, w_all = self._coarse_joined()
        moved_until = None
        while self._coarse_check_ns + self._period_ns <= int(t_all[-1]):
            lo = int(np.searchsorted(t_all, self._coarse_check_ns, side='right'))
            end_ns = self._coarse_check_ns + self._period_ns
            hi = int(np.searchsorted(t_all, end_ns, side='right'))
            self._coarse_check_ns = end_ns
            if hi - lo < 2:
                continue
            dt = np.diff(t_all[lo - 1:hi]) * 1e-9
            if self._rest_check(f_all[:, lo:hi].mean(axis=1), np.zeros((self.runs, 3))):
                continue  # not gravity at all (units): the rest check below says so
            decision = self.detector.window(f_all[:, lo:hi], w_all[:, lo:hi], dt)
            moving = not decision.at_rest.all()
            self.motion.coarse_window(t_all[lo - 1], t_all[hi - 1], moving)
            if moving:
                moved_until = end_ns
                rate = float(np.max(decision.rate_radps))
                # The next window starts at the first sample after this period, however the
                # data arrive (in one bag or message by message): its periods count from there.
                if hi < t_all.size:
                    self._coarse_check_ns = int(t_all[hi])
        if moved_until is None:
            return False
        self.last_error = (f'moving (stationarity detector; rate up to {rate:.3g} rad/s): '
                           'coarse alignment waits for rest')
        keep = t_all > moved_until
        if not keep.any():
            self._coarse_data = None
            self._phase = PHASE_WAITING_FOR_DATA
            return True
        self._coarse_data = [(t_all[keep], f_all[:, keep], w_all[:, keep])]
        self._coarse_t0_ns = int(t_all[keep][0])
        duration_ns = int(round(self.config.coarse_duration_s * 1e9))
        self._coarse_end_ns = self._coarse_t0_ns + duration_ns
        return True

    def _detect_all(self, f_all, w_all, dt_all, starts, ends, dv, C_bb):
        """
        Return the rest decisions (runs, k) of ``k`` intervals of equal length at once.

        None when the detector is off, or the intervals differ in length (then
        :meth:`_detect` decides them one by one, with the same result).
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

    def _detect(self, f_all, w_all, dt_all, lo, hi, increments=None):
        """Return the detector's rest decision (runs,) on samples lo:hi (None without it)."""
        if self.detector is None:
            return None
        return self.detector.window(f_all[:, lo:hi], w_all[:, lo:hi], dt_all[lo:hi],
                                    increments).at_rest

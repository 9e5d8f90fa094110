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
The Earth-rate check over the whole rest record, not just the coarse window.

Ten seconds of a paper-grade gyro resolve Earth rate to about 0.2 deg/h; two minutes to 0.06.
A small mistake (gyro x and y swapped on a unit tilted a few degrees) shows only over the longer
record, and the latitude the gyros measure sharpens with it. :class:`EarthMonitor` sums the
filter intervals at rest since the last motion or restart, checks them (:func:`earth_check.judge`)
whenever the rest time doubles, and keeps what it found across restarts: a mismatch restarts the
alignment once, with the widened bias prior or the gyros' latitude from then on.
"""

import dataclasses

import numpy as np

from insalign_ros.core.alignment import coarse, earth_check

Z_LIMIT = 5.0
"""The record is checked up to ~10 times (every doubling): a stricter limit than the window's."""
FIRST_CHECK_S = 20.0
"""Rest time [s] of the first check (the coarse window has checked the first 10 s)."""


class EarthMonitor:
    """Rest-record sums of rate and specific force; a verdict kept across restarts."""

    def __init__(self):
        self.overrides = {}
        """Config fields the data called for (``gyro_bias_sd``, ``latitude_rad``), sticky."""
        self.fields = {}
        self.checked = False
        """The last :meth:`interval` ran a check (``fields`` is new)."""
        self.jitter_rad = 0.0
        """The coarse window's attitude jitter (vibration) [rad], taken to last."""
        self.restart()

    def window(self, f_b, omega_ib_b, duration_s, config, angular_motion, latitude_known,
               identified_arw) -> earth_check.EarthCheck:
        """Check a coarse window with :func:`earth_check.check_window`; keep its jitter."""
        check = earth_check.check_window(f_b, omega_ib_b, duration_s, config, angular_motion,
                                         latitude_known, identified_arw)
        self.jitter_rad = check.jitter_rad
        if check.use_latitude_rad is not None:
            self.overrides['latitude_rad'] = check.use_latitude_rad  # the record refines it
        return check

    def restart(self):
        """Forget the sums (after motion or a restart): the body may have turned."""
        self._rotvec = None
        self._dv = None
        self._duration = 0.0
        self._rate_sq = 0.0  # sum over intervals of |rotvec|^2 / duration (the scatter)
        self._intervals = 0
        self._next_check_s = FIRST_CHECK_S

    def apply(self, config, check: earth_check.EarthCheck | None = None):
        """Return ``config`` with the window's and the record's findings applied."""
        if check is not None:
            config = check.apply(config)
        changes = {k: v for k, v in self.overrides.items()
                   if k != 'gyro_bias_sd' or v > config.gyro_bias_sd}
        return dataclasses.replace(config, **changes) if changes else config

    def interval(self, rotvec_b, dv_b, duration_s, at_rest, config, identified_arw=0.0) -> tuple:
        """
        Add one filter interval; return ``(reason, warnings)``, a restart reason if found.

        ``rotvec_b`` [rad] and ``dv_b`` [m/s] (runs, 3) are the interval's increments (FRD),
        ``at_rest`` (runs,) or None; ``config`` the running configuration, ``identified_arw``
        the ARW the data show [rad/sqrt(s)] or a callable returning it (the sigma takes the
        larger).
        """
        self.checked = False
        if at_rest is not None and not np.asarray(at_rest).all():  # the method: np.all costs 4x
            self.restart()
            return '', ()
        rotvec_b, dv_b = np.asarray(rotvec_b, dtype=float), np.asarray(dv_b, dtype=float)
        if self._rotvec is None:
            self._rotvec, self._dv = np.zeros_like(rotvec_b), np.zeros_like(dv_b)
        self._rotvec += rotvec_b  # the sums are this monitor's own arrays
        self._dv += dv_b
        self._duration += float(duration_s)
        if rotvec_b.shape[0] == 1:  # one run: |rotvec|^2 on floats (einsum costs ~5 us)
            x, y, z = rotvec_b[0].tolist()
            self._rate_sq += (x * x + y * y + z * z) / duration_s
        else:
            self._rate_sq += float(np.max(np.einsum('ri,ri->r', rotvec_b,
                                                    rotvec_b))) / duration_s
        self._intervals += 1
        if self._duration < self._next_check_s:
            return '', ()
        self._next_check_s *= 2.0
        if callable(identified_arw):  # evaluated only when a check is due (it costs)
            identified_arw = identified_arw()
        arw = max(config.gyro_arw, identified_arw)
        sd = earth_check.mean_rate_sd(config.gyro_bias_sd, arw, self._duration, self.jitter_rad)
        if sd >= earth_check.RESOLVE_FRACTION * earth_check.earth.OMEGA_IE:
            return '', ()
        if self._swaying(arw):
            return '', ()
        w_mean = self._rotvec / self._duration
        up_b = self._dv / np.linalg.norm(self._dv, axis=-1, keepdims=True)
        if 'latitude_rad' in self.overrides:
            # Aligning with the gyros' latitude already: this record refines it.
            vertical = float(w_mean[0] @ up_b[0]) / earth_check.earth.OMEGA_IE
            self.overrides['latitude_rad'] = float(np.arcsin(np.clip(vertical, -1.0, 1.0)))
            config = dataclasses.replace(config, latitude_rad=self.overrides['latitude_rad'])
        check = earth_check.judge(w_mean, up_b, sd, config, limit=Z_LIMIT)
        self.fields, self.checked = check.fields(), True
        if check.gyro_bias_sd is None and check.use_latitude_rad is None:
            return '', ()
        if check.gyro_bias_sd is not None:
            self.overrides['gyro_bias_sd'] = check.gyro_bias_sd
        if check.use_latitude_rad is not None:
            self.overrides['latitude_rad'] = check.use_latitude_rad
        return (f'{check.warnings[-1]} (over {self._duration:.0f} s at rest): alignment '
                'restarted', check.warnings)

    def _swaying(self, arw) -> bool:
        """
        Return whether the intervals' rates scatter beyond the white noise (sway).

        Sway averages out only as its amplitude over the record (0.01 deg over 80 s is 0.45
        deg/h, several sigma of a paper-grade gyro): such a record is not checked, as the coarse
        window's angular motion is not (the ratio of ``CoarseWindow.MOTION_RATIO``).
        """
        n = self._intervals
        if n < 3:
            return False
        mean = self._rotvec / self._duration
        mean_sq = float(np.max(np.einsum('ri,ri->r', mean, mean))) * self._duration
        scatter = (self._rate_sq - mean_sq) / (3.0 * (n - 1))  # per axis, per unit time
        return scatter > coarse.CoarseWindow.MOTION_RATIO * arw ** 2

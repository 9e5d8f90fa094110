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
The fine filter's mechanization over one interval: velocity, both attitudes, position.

:class:`Mechanization` applies :mod:`insalign_ros.core.nav.strapdown` (eq. 1-5) to a
:class:`~insalign_ros.core.ekf.fine_filter.FineAlignmentFilter`'s INS solution; with one run
the 3-vector maths is done on Python floats (:mod:`~insalign_ros.core.ekf.single_run`) and the
3 x 3 products with ``ndarray.dot``: a numpy call costs more than its arithmetic there.
"""

import numpy as np

from insalign_ros.core.ekf import single_run
from insalign_ros.core.nav import dcm, error_model, rotvec, strapdown

_EYE3 = np.eye(3)
_EYE3.flags.writeable = False


class Mechanization:
    """Strapdown update of a fine filter's INS solution at one site (config, gravity, radii)."""

    def __init__(self, config, g_n, omega_ie_n, radii):
        """Gravity ``g_n`` and Earth rate ``omega_ie_n`` NED [m/s^2, rad/s], ``radii`` [m]."""
        self.config = config
        self._g_n = g_n
        self._omega_ie_n = omega_ie_n
        self._radii = radii
        self._nav_cache = None  # (T, C_nn of the Earth rate)
        r_n, r_e = radii
        self._one_run_site = (g_n.tolist(), omega_ie_n.tolist(),
                              float(np.tan(config.latitude_rad)),
                              (float(r_n + config.height_m), float(r_e + config.height_m)))

    def step(self, f, rotvec_b, dv_b, C_bb, T):
        """
        Mechanize filter ``f`` over ``T`` [s]: its ``v_n``, ``C_nb``, ``_C_lin``, position.

        ``rotvec_b`` [rad] and ``dv_b`` [m/s] (runs, 3) FRD, ``C_bb`` the DCM of ``rotvec_b``
        (runs, 3, 3) or None.
        """
        if f.runs == 1:
            v_n = self._attitude_velocity_one(f, rotvec_b, dv_b, C_bb, T)
            latitude, longitude, height = single_run.update_position(
                float(f.latitude_rad[0]), float(f.longitude_rad[0]), float(f.height_m[0]),
                v_n, T, self._radii)
            f.latitude_rad, f.longitude_rad, f.height_m = (
                np.array([latitude]), np.array([longitude]), np.array([height]))
            return
        cfg = self.config
        omega_en_n = strapdown.transport_rate_n(f.v_n, cfg.latitude_rad, cfg.height_m,
                                                self._radii)
        f.v_n = strapdown.update_velocity(f.v_n, f.C_nb, dv_b, self._g_n, self._omega_ie_n,
                                          omega_en_n, T)
        nav_rotation = self._nav_rotation(omega_en_n, T)
        if C_bb is None:  # once for both attitudes
            C_bb = dcm.from_rotvec(rotvec_b)
        omega_in_n = self._omega_ie_n + omega_en_n
        f.C_nb = strapdown.update_attitude(f.C_nb, rotvec_b, omega_in_n, T, C_bb,
                                           nav_rotation)
        f._C_lin = strapdown.update_attitude(f._C_lin, rotvec_b, omega_in_n, T, C_bb,
                                             nav_rotation)
        f.latitude_rad, f.longitude_rad, f.height_m = strapdown.update_position(
            f.latitude_rad, f.longitude_rad, f.height_m, f.v_n, T, self._radii)

    def _attitude_velocity_one(self, f, rotvec_b, dv_b, C_bb, T):
        """Update the velocity and both attitudes of one run (floats, 2-D products): new v_n."""
        g_n, omega_ie_n, tan_latitude, radii_h = self._one_run_site
        C_nb = f.C_nb[0]
        v_n, omega_en_n = single_run.mechanize(f.v_n[0].tolist(), C_nb.tolist(),
                                               dv_b[0].tolist(), g_n, omega_ie_n,
                                               tan_latitude, radii_h, T)
        f.v_n = np.array([v_n])
        C_nn = single_run.frame_turn(self._earth_turn(T), omega_en_n, T)
        C_bb = (np.array(rotvec.rotvec_to_dcm(*rotvec_b[0].tolist())) if C_bb is None
                else C_bb[0] if C_bb.ndim == 3 else C_bb.reshape(3, 3))
        f.C_nb = C_nn.dot(C_nb).dot(C_bb)[None]
        f._C_lin = C_nn.dot(f._C_lin[0]).dot(C_bb)[None]
        return v_n

    def _earth_turn(self, T):
        """Return the DCM of ``-omega_ie T`` (cached per ``T``)."""
        if self._nav_cache is None or self._nav_cache[0] != T:
            self._nav_cache = (T, dcm.from_rotvec(-self._omega_ie_n * T))
        return self._nav_cache[1]

    def _nav_rotation(self, omega_en_n, T):
        """
        Return the DCM of ``-(omega_ie + omega_en) T``.

        The Earth-rate part is cached per ``T``, the transport rate (|omega_en T| ~ 1e-9 rad at
        rest) enters to first order.
        """
        return self._earth_turn(T) @ (_EYE3 - error_model.skew(omega_en_n * T))

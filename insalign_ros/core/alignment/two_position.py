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
A two-position gyrocompass: the heading of an IMU whose gyro bias hides it at one position.

At one rest the mean rate is Earth rate plus the gyro bias, and the heading error is
D_E / (Omega cos L): 16 deg for a 3.5 deg/h gyro. Turned about the vertical, the body-fixed
bias turns with the body while Earth rate stays fixed in NED, and two rests tell them apart.
With the heading frozen, the INS frame n' is NED turned about the vertical by an unknown angle
alpha; the INS attitudes C_k (body k to n') at the two rests are right up to it. Each
rest's mean rate w_k [rad/s, FRD] gives, in n',

    C_k w_k - (0, 0, -Omega sin L) = (Omega cos L cos alpha, Omega cos L sin alpha, 0) + C_k b,

linear in (c, s) = Omega cos L (cos alpha, sin alpha) and the bias b: weighted least
squares with the class's bias prior, the white noise averaged over each rest and the bias's
random walk between them. alpha = atan2(s, c) is the INS heading's error; its covariance
with b seeds a filter that has the heading (:class:`~.heading_seed.HeadingSeed`).
"""

import math

import numpy as np

from insalign_ros.core.nav import earth

_E2 = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
MIN_REST_S = 30.0
SEED_SD_RAD = math.radians(3.5)
"""Seed the filter once the heading sigma is inside this [rad]: tighter than the one-position
seed's 10 deg, because the turns that follow meet the error (tactical gyro of 3.5 deg/h, four
positions 90 deg apart, 50 runs: seeded at 4.7 deg the heading ended at RMS error/sigma 1.44,
max 4.4; at 3.5 deg, 1.15 and 3.8)."""
"""Each rest must be at least this long [s] (its mean rate, and the turn behind it)."""
_MAGNITUDE_Z = 5.0
"""|(c, s)| must be Omega cos L within this many sigmas: else the rests disagree (sway)."""


class TwoPosition:
    """The last rest before a motion and the INS attitude there, per run; the joint solution."""

    def __init__(self, config, runs):
        """config: noise (ARW), gyro bias prior and random walk, latitude."""
        self.config = config
        self.runs = int(runs)
        self.w_b = np.zeros((self.runs, 3))
        """Mean rate of the previous rest, FRD [rad/s], (runs, 3)."""
        self.duration_s = np.zeros(self.runs)
        """Length of the previous rest [s] (0: none yet)."""
        self.C_nb = np.tile(np.eye(3), (self.runs, 1, 1))
        """INS attitude (FRD -> INS NED) at the previous rest's end, (runs, 3, 3)."""
        self.since_s = np.zeros(self.runs)
        """Time since the previous rest's end [s]."""
        self._last_C_nb = None
        self._was_rest = np.zeros(self.runs, dtype=bool)

    def observe(self, C_nb, gyrocompass, duration_s, at_rest):
        """
        Before the gyrocompass adds an interval: keep the rest that a motion now ends.

        C_nb (runs, 3, 3) the INS attitude now; gyrocompass the
        :class:`~.gyrocompass.GrowingGyrocompass` (its sums: the rest so far); at_rest
        bool (runs,) or None (all at rest) for the interval being added.
        """
        rest = (np.ones(self.runs, dtype=bool) if at_rest is None
                else np.asarray(at_rest, dtype=bool))
        ended = self._was_rest & ~rest & (gyrocompass.duration_s >= MIN_REST_S)
        if ended.any():
            _, w = gyrocompass.means()
            self.w_b[ended] = w[ended]
            self.duration_s[ended] = gyrocompass.duration_s[ended]
            self.C_nb[ended] = self._last_C_nb[ended]
            self.since_s[ended] = 0.0
        self.since_s += float(duration_s)
        if self._last_C_nb is None:
            self._last_C_nb = np.array(C_nb, dtype=float)
        self._last_C_nb[rest] = C_nb[rest]
        self._was_rest = rest

    def solve(self, C_nb, gyrocompass):
        """
        Return (alpha, var_alpha, b, P_b, cov_alpha_b) per run, or None if not all can.

        alpha (runs,) [rad]: the INS heading's error (subtract it); b (runs, 3) FRD
        [rad/s] the gyro bias with covariance P_b (runs, 3, 3); cov_alpha_b (runs, 3)
        the covariance of the errors of the estimates of alpha and b. C_nb is the INS
        attitude now, gyrocompass holds the current rest.
        """
        cfg = self.config
        T2 = gyrocompass.duration_s
        if not np.all((self.duration_s >= MIN_REST_S) & (T2 >= MIN_REST_S)):
            return None
        _, w2 = gyrocompass.means()
        up = np.array([0.0, 0.0, -earth.OMEGA_IE * math.sin(cfg.latitude_rad)])
        # The bias the first rest saw had time to wander: its half-rest plus the gap.
        gap = self.since_s + 0.5 * (self.duration_s + T2)
        wander = cfg.gyro_bias_rw ** 2 * gap
        # The frozen heading drifts with the vertical bias between the two attitudes: it turns
        # the first rest's Earth rate by that much.
        horizontal = earth.OMEGA_IE * abs(math.cos(cfg.latitude_rad))
        turned = (cfg.gyro_bias_sd * gap * horizontal) ** 2
        var = [cfg.gyro_arw ** 2 / self.duration_s + wander + turned, cfg.gyro_arw ** 2 / T2]
        info = np.zeros((self.runs, 5, 5))
        info[:, 2:, 2:] = np.eye(3) / cfg.gyro_bias_sd ** 2
        rhs = np.zeros((self.runs, 5))
        for C, w, v in ((self.C_nb, self.w_b, var[0]), (C_nb, w2, var[1])):
            A = np.concatenate([np.broadcast_to(_E2, (self.runs, 3, 2)), C], axis=-1)
            m = np.einsum('rij,rj->ri', C, w) - up
            info += np.einsum('rki,rkj->rij', A, A) / v[:, None, None]
            rhs += np.einsum('rki,rk->ri', A, m) / v[:, None]
        cov = np.linalg.inv(info)
        theta = np.einsum('rij,rj->ri', cov, rhs)
        c, s = theta[:, 0], theta[:, 1]
        r2 = c ** 2 + s ** 2
        g = np.stack([-s, c], axis=-1) / r2[:, None]  # d alpha / d (c, s)
        var_alpha = np.einsum('ri,rij,rj->r', g, cov[:, :2, :2], g)
        # The rests must agree on the size of the horizontal Earth rate.
        u = np.stack([c, s], axis=-1) / np.sqrt(r2)[:, None]
        var_r = np.einsum('ri,rij,rj->r', u, cov[:, :2, :2], u)
        if not np.all(np.abs(np.sqrt(r2) - horizontal) <= _MAGNITUDE_Z * np.sqrt(var_r)):
            return None
        cov_alpha_b = np.einsum('ri,rij->rj', g, cov[:, :2, 2:])
        return np.arctan2(s, c), var_alpha, theta[:, 2:], cov[:, 2:, 2:], cov_alpha_b

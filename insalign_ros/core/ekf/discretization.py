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
The fine filter's transition and process noise per interval (eq. 22, Van Loan), reused.

:class:`Discretizer` returns ``Phi`` and ``Qd`` (runs, N_STATES, N_STATES) of an interval and
keeps the last pair while F barely moves and the :class:`~insalign_ros.core.ekf.process_noise.
ProcessNoise` is of the same version, so a step at rest costs no matrix exponential.
"""

import dataclasses
import operator

import numpy as np

from insalign_ros.core.ekf import N_STATES, zero_rate
from insalign_ros.core.nav import error_model, kalman

# Discretization is reused while F moves less than this. At rest F changes only through C_nb
# (the body-frame bias coupling), so this is a 1e-3 rad (0.06 deg) change of the directions in
# which the bias states act: a relative covariance error of order 1e-3. While moving F also
# holds the interval's specific force; it is reused while that moves less than the same
# fraction of g.
F_REUSE_TOL = 1e-3


@dataclasses.dataclass
class Discretization:
    """Phi and Qd of one interval and what they were computed for (the reuse key)."""

    noise_version: int
    C_nb: np.ndarray
    T: float
    f_n: np.ndarray | None
    Phi: np.ndarray
    Qd: np.ndarray
    Phi_a: np.ndarray | None = None
    """Phi with the zero-rate clone appended (:func:`zero_rate.clone_transition`)."""
    Qd_a: np.ndarray | None = None
    C_nb_list: list | None = None
    """``C_nb`` of one run as a flat list (the reuse check on floats)."""


def _max_abs_difference(last, C_nb):
    """
    Return ``max |last.C_nb - C_nb|`` over the DCM elements.

    One run on floats: the same differences and the same maximum as numpy's.
    """
    if C_nb.shape[0] != 1:
        return np.max(np.abs(last.C_nb - C_nb))
    if last.C_nb_list is None:
        last.C_nb_list = last.C_nb.ravel().tolist()
    return max(map(abs, map(operator.sub, last.C_nb_list, C_nb.ravel().tolist())))


class Discretizer:
    """Phi and Qd of the fine filter's intervals for ``runs`` runs at one site."""

    def __init__(self, runs, g_n, latitude_rad, height_m):
        """Use gravity ``g_n`` NED [m/s^2] (the rest specific force is ``-g_n``)."""
        self.runs = runs
        self._g_n = g_n
        self._latitude_rad = latitude_rad
        self._height_m = height_m
        self.last: Discretization | None = None
        """The newest discretization (None before the first)."""

    def system_matrix(self, C_nb, f_n=None):
        """
        Return F of eq. 22 (runs, N_STATES, N_STATES) with the specific force ``f_n``.

        ``f_n`` (runs, 3) [m/s^2] NED; by default the rest one, ``-g_n`` (the mean of any
        vibration). The heading-reference state has no dynamics.
        """
        F = np.zeros((self.runs, N_STATES, N_STATES))
        F[:, :12, :12] = error_model.system_matrix(C_nb, -self._g_n if f_n is None else f_n,
                                                   self._latitude_rad, self._height_m)
        return F

    def transition(self, C_nb, T, f_n, noise):
        """
        Return Phi and Qd over ``T`` [s] with the density of ``noise`` (a ProcessNoise).

        At rest (``f_n`` None) F depends on the attitude only, so they are reused while no DCM
        element moved by more than ``F_REUSE_TOL``; a moving interval's specific force ``f_n``
        (runs, 3) [m/s^2] must match too.
        """
        last = self.last
        if (last is not None and last.noise_version == noise.version and last.T == T
                and _max_abs_difference(last, C_nb) < F_REUSE_TOL
                and ((f_n is None and last.f_n is None)
                     or (f_n is not None and last.f_n is not None and np.max(
                         np.abs(last.f_n - f_n)) < F_REUSE_TOL * np.abs(self._g_n[2])))):
            return last.Phi, last.Qd
        Phi, Qd = kalman.van_loan(self.system_matrix(C_nb, f_n), noise.Qc, T)
        self.last = Discretization(noise.version, C_nb, T, f_n, Phi, Qd)
        return Phi, Qd

    def clone_transition(self):
        """Phi and Qd of the newest interval with the zero-rate clone appended (cached)."""
        last = self.last
        if last.Phi_a is None:
            last.Phi_a, last.Qd_a = zero_rate.clone_transition(last.Phi, last.Qd)
        return last.Phi_a, last.Qd_a

    def current(self, noise):
        """Return the newest discretization if it has ``noise``'s version, else None."""
        last = self.last
        return last if last is not None and last.noise_version == noise.version else None

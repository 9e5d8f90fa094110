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
What a Monte Carlo study of the aligner returns and how it is judged against chi-square.

:class:`StudyResult` holds the histories of one case over all runs; :meth:`StudyResult.statistics`
and :meth:`StudyResult.nees_statistics` give :class:`Consistency` (RMS error over mean sigma) and
:class:`NeesStatistic` (mean attitude NEES) rows with their bands (:func:`ratio_band`,
:func:`nees_band`). :mod:`insalign_ros.core.studies.montecarlo` runs the study.
"""

import dataclasses

import numpy as np

from insalign_ros.core.nav import quantiles

CASES = {1: 'zupt', 2: 'zupt_heading'}
"""The paper's two cases: ZUPT (eq. 31), ZUPT and a known heading (eq. 32)."""
TABLE_TIMES_S = (10.0, 30.0, 60.0, 120.0, 300.0, 600.0)
"""Times of the consistency table [s]."""
QUANTITIES = ('roll', 'pitch', 'heading', 'B_D')
"""Quantities checked for consistency: attitude [rad] and the down accel bias [m/s^2]."""


@dataclasses.dataclass(frozen=True)
class Consistency:
    """RMS error over runs against the filter's mean sigma at one time (SI units)."""

    quantity: str
    t_s: float
    rms: float
    sigma: float
    low: float
    high: float

    @property
    def ratio(self) -> float:
        """RMS error over mean sigma (1 for a consistent filter)."""
        return self.rms / self.sigma

    @property
    def consistent(self) -> bool:
        """Return whether the ratio lies in the chi-square band."""
        return self.low <= self.ratio <= self.high


@dataclasses.dataclass(frozen=True)
class NeesStatistic:
    """Mean attitude NEES over runs at one time and its chi-square band."""

    t_s: float
    mean: float
    dof: int
    low: float
    high: float

    @property
    def consistent(self) -> bool:
        """Return whether the mean NEES lies in the chi-square band."""
        return self.low <= self.mean <= self.high


@dataclasses.dataclass
class StudyResult:
    """
    Histories of one case over all runs; arrays have shape (runs, steps, ...).

    Angles in rad, accelerometer bias in m/s^2, gyro drift in rad/s, velocity in m/s. Errors are
    estimate minus truth (angles wrapped to [-pi, pi)); sigmas are the filter's 1-sigma.
    """

    case: int
    runs: int
    seed: int | None
    latitude_rad: float
    heading_sigma_rad: float
    heading_model: str
    rest_motion_sd_mps: float
    """Sigma of the body's true velocity at each update (0: perfectly still) [m/s]."""
    t_s: np.ndarray
    """Time since the start [s], shape (steps,): 0 (the initial state, before any update),
    then the end of every filter step."""
    rph_true: np.ndarray
    """True roll, pitch, heading [rad], shape (3,)."""
    rph: np.ndarray
    """Estimated roll, pitch, heading [rad] (heading in [-pi, pi)), shape (runs, steps, 3)."""
    rph_error: np.ndarray
    rph_sd: np.ndarray
    attitude_nees: np.ndarray
    """phi^T P_phi^-1 phi of the true attitude error (3 dof), shape (runs, steps)."""
    velocity_n: np.ndarray
    """INS velocity before each ZUPT, NED [m/s] (Fig. 1)."""
    accel_bias_n: np.ndarray
    """Accelerometer bias estimate in NED, B = C_nb B_b (eq. 16) [m/s^2]."""
    accel_bias_n_sd: np.ndarray
    accel_bias_n_true: np.ndarray
    """True accelerometer bias in NED [m/s^2], shape (runs, 3)."""
    gyro_drift_n: np.ndarray
    """Gyro drift estimate in NED, D = C_nb D_b (eq. 17) [rad/s]."""
    gyro_drift_n_sd: np.ndarray
    gyro_drift_n_true: np.ndarray
    """True gyro drift in NED [rad/s], shape (runs, 3)."""
    nis: np.ndarray
    """Normalized innovation squared of each update, shape (runs, steps) (NaN at 0)."""
    nis_dof: int
    rejected_steps: int
    """Filter steps in which a run's ZUPT failed the motion gate."""

    @property
    def name(self) -> str:
        """'zupt' or 'zupt_heading'."""
        return CASES[self.case]

    @property
    def accel_bias_n_error(self) -> np.ndarray:
        """Accelerometer bias estimation error, NED [m/s^2], shape (runs, steps, 3)."""
        return self.accel_bias_n - self.accel_bias_n_true[:, None]

    @property
    def gyro_drift_n_error(self) -> np.ndarray:
        """Gyro drift estimation error, NED [rad/s], shape (runs, steps, 3)."""
        return self.gyro_drift_n - self.gyro_drift_n_true[:, None]

    def index_at(self, t_s: float) -> int:
        """Index of the filter step ending at ``t_s`` [s]; ValueError if there is none."""
        i = int(np.argmin(np.abs(self.t_s - t_s)))
        if abs(self.t_s[i] - t_s) > 1e-6:
            raise ValueError(f'`t_s` {t_s} s is not a filter step of this study')
        return i

    def error_and_sd(self, quantity: str):
        """Error and sigma histories of a quantity of :data:`QUANTITIES`, shape (runs, steps)."""
        if quantity in ('roll', 'pitch', 'heading'):
            axis = ('roll', 'pitch', 'heading').index(quantity)
            return self.rph_error[..., axis], self.rph_sd[..., axis]
        if quantity == 'B_D':
            return self.accel_bias_n_error[..., 2], self.accel_bias_n_sd[..., 2]
        raise ValueError(f'`quantity` must be one of {QUANTITIES}, got {quantity!r}')

    def table_times(self, times=TABLE_TIMES_S) -> list:
        """Return the times of ``times`` [s] that this study reached."""
        return [float(t) for t in times if t <= self.t_s[-1] + 1e-6]

    def statistics(self, times=TABLE_TIMES_S, quantities=QUANTITIES, level=0.95) -> list:
        """:class:`Consistency` of every quantity at every reached time."""
        low, high = ratio_band(self.runs, level)
        rows = []
        for quantity in quantities:
            error, sd = self.error_and_sd(quantity)
            for t in self.table_times(times):
                i = self.index_at(t)
                rows.append(Consistency(quantity, t, float(np.sqrt(np.mean(error[:, i] ** 2))),
                                        float(np.mean(sd[:, i])), low, high))
        return rows

    def nees_statistics(self, times=TABLE_TIMES_S, level=0.95) -> list:
        """:class:`NeesStatistic` of the attitude at every reached time."""
        low, high = nees_band(self.runs, 3, level)
        return [NeesStatistic(t, float(np.mean(self.attitude_nees[:, self.index_at(t)])), 3,
                              low, high) for t in self.table_times(times)]


def ratio_band(runs: int, level: float = 0.95):
    """Two-sided chi-square band of RMS error over sigma for ``runs`` runs."""
    q = np.array([(1.0 - level) / 2.0, (1.0 + level) / 2.0])
    low, high = np.sqrt(quantiles.chi2_ppf(q, runs) / runs)
    return float(low), float(high)


def nees_band(runs: int, dof: int = 3, level: float = 0.95):
    """Two-sided chi-square band of the mean NEES (``dof`` each) over ``runs`` runs."""
    q = np.array([(1.0 - level) / 2.0, (1.0 + level) / 2.0])
    low, high = quantiles.chi2_ppf(q, dof * runs) / runs
    return float(low), float(high)

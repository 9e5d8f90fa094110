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
Consistency monitor on the innovations: does the noise model match this IMU.

A consistent filter's NIS is chi-square with ``m`` degrees of freedom at every update, and
independent between updates, so the sum over a window of ``N`` accepted updates (and over the
runs of a batch, independent too) is chi-square with ``N m runs`` degrees of freedom. The
monitor tests that sum against the two-sided chi-square bounds at ``level`` when a window is
full, then starts the next window.

Above the upper bound the filter is overconfident: its sigmas no longer cover its errors. The
remedy (:meth:`NisMonitor.matched_inflation`; the aligner applies it with
:meth:`~insalign_ros.core.ekf.fine_filter.FineAlignmentFilter.inflate_noise`) is covariance
matching of Q: the excess of the measured innovation variance over the predicted one,
``(ratio - 1) S``, is attributed to the white process noise of one interval, ``H Qd H^T``, so
the white process noise (VRW and ARW together) is scaled by ``1 + (ratio - 1) S / (H Qd H^T)``.
The ZUPT noise R is left alone: scaling Q and R together leaves the Kalman gain as it was and
misses a wrong VRW that R hides (tried: the issue's vibration bag stayed 2.7 sigma off in tilt).
The velocity/attitude block of ``P`` is scaled by the same factor, so the attitude errors the
wrong model let through are covered at once (the filter re-converges from there); the bias
priors are left alone (static data cannot tell them). Below the lower bound the filter is
pessimistic: honest, reported, not adapted.

Updates the motion gate rejected are not counted: they are motion, not noise.
"""

import dataclasses
import math

import numpy as np

from insalign_ros.core.nav import quantiles

WINDOW_STEPS = 30
"""Filter updates per window (30 s at the paper's 1 Hz)."""
LEVEL = 0.999
"""Two-sided confidence of the bounds: a consistent filter fails one window in 1000."""
MAX_INFLATION = 1e6
"""Largest total noise inflation [ratio of variances]; beyond it the data are not an IMU at
rest and adapting further would only hide that."""


@dataclasses.dataclass(frozen=True)
class Verdict:
    """The test of one full window."""

    ratio: float
    """Mean NIS over its expectation (1 for a consistent filter)."""
    low: float
    """Lower chi-square bound of ``ratio``."""
    high: float
    """Upper chi-square bound of ``ratio``."""
    dof: int
    """Degrees of freedom of the window's NIS sum."""

    @property
    def state(self) -> str:
        """'ok', 'high' (overconfident: adapt) or 'low' (pessimistic)."""
        if self.ratio > self.high:
            return 'high'
        return 'low' if self.ratio < self.low else 'ok'


class NisMonitor:
    """Windowed NIS test over the accepted updates of ``runs`` alignments."""

    def __init__(self, window_steps=WINDOW_STEPS, level=LEVEL):
        self.window_steps = int(window_steps)
        self.level = float(level)
        self.last = None
        """The latest :class:`Verdict` (None before the first full window)."""
        self.inflation = 1.0
        """Product of the inflations applied so far."""
        self.failures = 0
        """Windows that failed high."""
        self.worst_ratio = 0.0
        """Largest ratio of a window that failed high."""
        self._bounds = {}
        self._restart_window()

    def _restart_window(self):
        self._nis_sum = 0.0
        self._dof = 0
        self._steps = 0

    def restart(self):
        """Forget the current window (a restart of the alignment keeps the inflation)."""
        self._restart_window()

    def add(self, nis, dof, accepted) -> float:
        """
        Add one update's NIS and test the window when it is full.

        One update's NIS (runs,) with ``dof`` each; returns the ratio of a window that
        failed high (adapt now, :meth:`matched_inflation`), 1.0 otherwise.
        """
        if getattr(nis, 'shape', None) == (1,):  # one alignment (node, insalign align)
            value = float(nis[0])
            if accepted[0] and math.isfinite(value):
                self._nis_sum += value
                self._dof += int(dof)
        else:
            accepted = np.asarray(accepted, dtype=bool).reshape(-1)
            nis = np.asarray(nis, dtype=float).reshape(-1)
            use = accepted & np.isfinite(nis)
            if use.any():
                self._nis_sum += float(nis[use].sum())
                self._dof += int(dof) * int(use.sum())
        self._steps += 1
        if self._steps < self.window_steps or self._dof == 0:
            return 1.0
        verdict = self._verdict(self._nis_sum, self._dof)
        self._restart_window()
        self.last = verdict
        if verdict.state != 'high' or self.inflation >= MAX_INFLATION:
            return 1.0
        self.failures += 1
        self.worst_ratio = max(self.worst_ratio, verdict.ratio)
        return verdict.ratio

    def matched_inflation(self, ratio, innovation_var, process_var) -> float:
        """
        Return the factor on the white process noise that explains a NIS ratio.

        Factor on the white process noise that explains a window's NIS ``ratio``, given
        the predicted innovation variance and its white-process-noise share (per axis);
        recorded in :attr:`inflation` (capped at ``MAX_INFLATION`` in total).
        """
        factor = 1.0 + (ratio - 1.0) * innovation_var / max(process_var, 1e-30)
        factor = min(max(factor, ratio), MAX_INFLATION / self.inflation)
        self.inflation *= factor
        return factor

    def _verdict(self, nis_sum, dof) -> Verdict:
        if dof not in self._bounds:
            q = np.array([(1.0 - self.level) / 2.0, (1.0 + self.level) / 2.0])
            self._bounds[dof] = quantiles.chi2_ppf(q, dof) / dof
        low, high = self._bounds[dof]
        return Verdict(ratio=nis_sum / dof, low=float(low), high=float(high), dof=dof)

    def warning(self) -> str:
        """Return the user-facing text once a window failed high ('' otherwise)."""
        if not self.failures:
            return ''
        return (f'the noise model does not match this IMU: windowed NIS {self.worst_ratio:.3g}'
                f' times its expected value (chi-square {self.level:.1%} bound '
                f'{self.last.high:.2f} over {self.window_steps} updates); white process '
                f'noise inflated x{self.inflation:.3g} so the sigmas cover the errors')

    def summary(self) -> dict:
        """For the JSON and diagnostics: last ratio, bounds, windows failed, inflation."""
        v = self.last
        return {'nis_ratio': None if v is None else v.ratio,
                'nis_ratio_low': None if v is None else v.low,
                'nis_ratio_high': None if v is None else v.high,
                'state': 'collecting' if v is None else v.state,
                'windows_failed': self.failures, 'noise_inflation': self.inflation}

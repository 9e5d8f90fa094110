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
Resampled IMU data recognised, and taken back to the sensor's true rate.

A driver that publishes faster than its sensor samples repeats each value (sample-and-hold) or
draws straight lines between them (linear interpolation). Either hides the white noise: the
per-sample noise identified from second differences drops by the factor (an ARW 12x too small
made a paper-grade unit look navigation grade, with sigmas that did not cover the errors). The
first :data:`DETECT_SAMPLES` samples decide (they pass as they are); from then on only the true
samples pass (the first of each repeated run, or the interpolation's knots), so the noise is
identified at the true rate, and the warning says so. Integrals are unchanged: a held value
covers its whole run either way.
"""

import numpy as np

DETECT_SAMPLES = 200
"""Samples the decision rests on (2 s at 100 Hz; the coarse window is longer)."""
MIN_FRACTION = 0.5
"""At least this fraction of the samples repeated (or on straight lines) is resampling."""
MIN_TRUE_SAMPLES = 10
"""Fewer true samples than this in the decision window is constant data, not resampling."""
_LINEAR_TOLERANCE = 1e-9
"""A second difference below this times the channel's size is a straight line (rounding)."""


class TrueRate:
    """Streaming filter of ([runs,] n, 3) samples that drops resampled ones once recognised."""

    def __init__(self):
        self._buffer = []
        self._buffered = 0
        self.mode = None
        """None (deciding), '' (not resampled), 'hold' or 'linear'."""
        self.factor = 1
        self.warning = ''
        self._last = None  # the previous raw sample (hold), (runs, 6)
        self._count = 0  # raw samples seen since the decision window started (linear)
        self._phase = 0

    def filter(self, t_ns, f_b, omega_ib_b):  # noqa: A003 (a filter, the word fits)
        """
        Return the true samples of a batch (stamps (n,), f_b/omega_ib_b (runs, n, 3)).

        The first DETECT_SAMPLES samples pass as they are (they are not delayed); the decision
        is taken at exactly that sample, so chunking the input does not change the result.
        """
        if self.mode == '':
            return t_ns, f_b, omega_ib_b
        if self.mode is None:
            take = min(DETECT_SAMPLES - self._buffered, t_ns.size)
            x = np.concatenate([f_b[:, :take], omega_ib_b[:, :take]], axis=-1)
            self._buffer.append(x)
            self._buffered += take
            if self._buffered < DETECT_SAMPLES:
                return t_ns, f_b, omega_ib_b
            x = np.concatenate(self._buffer, axis=1)
            self._buffer = []
            self._decide(x)
            self._last, self._count = x[:, -1].copy(), DETECT_SAMPLES
            if self.mode == '' or take == t_ns.size:
                return t_ns, f_b, omega_ib_b
            rest = self.filter(t_ns[take:], f_b[:, take:], omega_ib_b[:, take:])
            return (np.concatenate([t_ns[:take], rest[0]]),
                    np.concatenate([f_b[:, :take], rest[1]], axis=1),
                    np.concatenate([omega_ib_b[:, :take], rest[2]], axis=1))
        keep = self._keep(np.concatenate([f_b, omega_ib_b], axis=-1))
        return t_ns[keep], f_b[:, keep], omega_ib_b[:, keep]

    def _decide(self, x):
        """Decide from (runs, n, 6) samples whether and how they were resampled."""
        n = x.shape[1]
        repeated = np.all(x[:, 1:] == x[:, :-1], axis=(0, 2))
        changes = int(n - 1 - repeated.sum())
        if repeated.mean() >= MIN_FRACTION and changes >= MIN_TRUE_SAMPLES:
            self.mode, self.factor = 'hold', int(round((n - 1) / changes))
            self.warning = (
                f'sample-and-hold data: {100.0 * repeated.mean():.0f} % of the samples repeat '
                f'the previous one exactly (each value about {self.factor} times): the driver '
                'publishes faster than the sensor samples. The repeats are dropped; the noise is '
                f'identified at the true rate (1/{self.factor} of the message rate)')
            return
        d2 = x[:, 2:] - 2.0 * x[:, 1:-1] + x[:, :-2]
        size = np.abs(x).max(axis=1, keepdims=True) + 1e-300
        straight = np.all(np.abs(d2) <= _LINEAR_TOLERANCE * size, axis=(0, 2))
        knots = np.flatnonzero(~straight) + 1  # sample index of each bend
        if straight.mean() >= MIN_FRACTION and knots.size >= MIN_TRUE_SAMPLES:
            self.mode = 'linear'
            self.factor = max(int(round(float(np.median(np.diff(knots))))), 2)
            values, counts = np.unique(knots % self.factor, return_counts=True)
            self._phase = int(values[np.argmax(counts)])
            self.warning = (
                f'linearly interpolated data: {100.0 * straight.mean():.0f} % of the samples lie '
                f'on straight lines between every {self.factor}th: the driver interpolates '
                "to a higher rate. Only the sensor's own samples are used; the noise is "
                f'identified at the true rate (1/{self.factor} of the message rate)')
            return
        self.mode = ''

    def _keep(self, x):
        """Return the index of the true samples in (runs, n, 6) and advance the state."""
        n = x.shape[1]
        if self.mode == 'hold':
            previous = np.concatenate([self._last[:, None], x[:, :-1]], axis=1)
            self._last = x[:, -1].copy()
            return np.flatnonzero(~np.all(x == previous, axis=(0, 2)))
        index = self._count + np.arange(n)
        self._count += n
        return np.flatnonzero((index - self._phase) % self.factor == 0)

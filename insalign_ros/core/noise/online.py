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
``noise: auto``: the white noise of the IMU identified from the data while it aligns.

The filter needs the noise densities at the two time scales it works on:

- the **IMU interval**: the sensor's own white noise, the floor of a robust Welch PSD
  (:mod:`spectral_floor`: vibration lines at any frequency and the segments a motion edge
  spoils are left out), at least the rounding noise of the output's LSB
  (:mod:`quantization`); second differences ``x[k+1] - 2 x[k] + x[k-1]`` (variance
  ``6 sigma^2``) stand in until the first 5 s segment is complete;
- the **filter period** ``T``: the Allan variance of the period means (successive differences,
  ``2 q / T`` for a density ``q``). Vibration faster than the filter (engine, 25 Hz) is large per
  sample but averages out over a period; vibration that looks white to the filter is in both.

The density used is the per-sample one (the precise estimate), unless the filter-period one is
significantly smaller (chi-square, 1 %): then high-frequency vibration inflates the samples and
the filter-period estimate is used, at its upper 84 % confidence bound while few periods are in
(pessimistic, never optimistic). A filter-period estimate larger than the per-sample one is
slow motion (sway, rest motion) that the strapdown mechanizes or the ZUPT noise covers; it is
not noise.

All runs of a batch are taken as the same IMU model (a Monte Carlo study) and pooled; the
noisiest axis sets the isotropic density of the filter (the safe side). The turn-on bias priors
cannot come from static data; they come from :mod:`insalign_ros.core.noise.classes`, keyed by the
identified class, and :class:`NoiseReport` states them.
"""

import dataclasses
import functools
import math

import numpy as np

from insalign_ros.core.config import AlignmentConfig
from insalign_ros.core.nav import quantiles, units
from insalign_ros.core.noise import bias_instability, classes as noise_classes
from insalign_ros.core.noise import quantization
from insalign_ros.core.noise.spectral_floor import SpectralFloor

GYRO_RW_UNIT = units.DEG_PER_HOUR / 60.0
"""One deg/h/sqrt(h) in rad/s/sqrt(s)."""
ACCEL_RW_UNIT = units.MICRO_G / 60.0
"""One micro-g/sqrt(h) in m/s^2/sqrt(s)."""
_SIGNIFICANCE = 0.01  # filter-period estimate below the per-sample one at this level: vibration
_UPPER_BOUND = 0.16  # one-sided lower chi-square quantile: the 84 % upper bound of a density


@dataclasses.dataclass(frozen=True)
class NoiseEstimate:
    """Identified white-noise densities (per axis, FRD) and how they were found."""

    accel_vrw_b: np.ndarray
    """Velocity random walk per body axis [m/s/sqrt(s)], shape (3,)."""
    gyro_arw_b: np.ndarray
    """Angle random walk per body axis [rad/sqrt(s)], shape (3,)."""
    accel_scale: str
    """'sample' or 'filter': the time scale the accelerometer figure comes from."""
    gyro_scale: str
    """'sample' or 'filter': the time scale the gyro figure comes from."""
    samples: int
    """Samples (per run) the per-sample estimate rests on."""
    periods: int
    """Filter periods (per run) the filter-period estimate rests on."""
    accel_bias_rw_b: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    """Accelerometer bias random walk seen at long cluster times [m/s^2/sqrt(s)] (3,)."""
    gyro_bias_rw_b: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    """Gyro bias random walk seen at long cluster times [rad/s/sqrt(s)] (3,)."""
    record_s: float = 0.0
    """Length of the rest record the bias random walks rest on [s]."""
    slow_motion: bool = False
    """The filter-period means vary more than the white noise explains (sway, rest motion):
    no bias instability is read from them."""

    @property
    def accel_vrw(self) -> float:
        """Return the filter's isotropic VRW: the noisiest axis [m/s/sqrt(s)]."""
        return float(np.max(self.accel_vrw_b))

    @property
    def gyro_arw(self) -> float:
        """Return the filter's isotropic ARW: the noisiest axis [rad/sqrt(s)]."""
        return float(np.max(self.gyro_arw_b))


class _Scale:
    """
    Running sum of squared differences per axis (pooled over runs) at one time scale.

    Data may arrive ahead of the filter (a whole bag in one call): :meth:`add` then queues
    the sums per filter interval, and :meth:`commit` takes them in one interval at a time, so
    that an estimate never sees samples after the filter step it serves (chunking the input
    does not change the result).
    """

    def __init__(self, order):
        self.order = order  # 1: Allan (successive differences), 2: second differences
        self.tail = None  # the last `order` values of the previous chunk, (runs, order, 3)
        self.sum_sq = np.zeros(3)
        self.terms = 0  # differences per axis, all runs together
        self.weight = 0.0  # sum of the scale factors (dt or T) of those differences
        self.count = 0  # values per run
        self._queue = []  # chunks of per-interval sums: [sum_sq (k, 3), terms (k,),
        # weight (k,), count (k,), next row]

    def add(self, y, step_s, interval=None):
        """
        Add mean values over ``step_s`` each.

        ``y`` (runs, n, 3) of mean values over ``step_s`` (scalar or (n,)) each; with
        ``interval`` (n,) (non-decreasing ids) the sums are queued per interval.
        """
        n = y.shape[1]
        if n == 0:
            return
        step_s = np.broadcast_to(np.asarray(step_s, dtype=float), (n,))
        fresh = n
        if self.tail is not None:
            y = np.concatenate([self.tail, y], axis=1)
            step_s = np.concatenate([np.full(self.order, step_s[0]), step_s])
        self.tail = y[:, -self.order:].copy()
        d = np.diff(y, n=self.order, axis=1)
        sq = np.einsum('rni,rni->ni', d, d)  # (m, 3), m differences, each ends at a new value
        w = step_s[y.shape[1] - d.shape[1]:] * y.shape[0]
        m = d.shape[1]
        if interval is None:
            self._take(sq.sum(axis=0), m * y.shape[0], float(w.sum()), fresh)
            return
        interval = np.asarray(interval)
        g_start = np.flatnonzero(np.diff(interval, prepend=interval[0] - 1))
        g_end = np.append(g_start[1:], fresh)
        first_diff = fresh - m  # index (in the fresh values) of the first value ending one
        lo = np.maximum(g_start - first_diff, 0)
        hi = np.maximum(g_end - first_diff, 0)
        cs = np.zeros((m + 1, 3))  # the running sums after a zero row, written in place
        np.cumsum(sq, axis=0, out=cs[1:])
        cw = np.zeros(m + 1)
        np.cumsum(w, out=cw[1:])
        self._queue.append([cs[hi] - cs[lo], (hi - lo) * y.shape[0], cw[hi] - cw[lo],
                            g_end - g_start, 0])

    def _take(self, sum_sq, terms, weight, count):
        self.sum_sq = self.sum_sq + sum_sq
        self.terms += terms
        self.weight += weight
        self.count += count

    def commit(self, n=1, keep=None):
        """
        Take in the ``n`` oldest queued intervals (as many as are queued).

        ``keep`` (bool (n,), optional) drops the intervals where it is False: the ones the
        stationarity detector called moving are not noise.
        """
        done = 0
        while n > 0 and self._queue:
            chunk = self._queue[0]
            j = chunk[4]
            k = min(n, chunk[3].size - j)
            rows = np.arange(j, j + k)
            if keep is not None:
                rows = rows[keep[done:done + k]]
            self._take(chunk[0][rows].sum(axis=0), int(chunk[1][rows].sum()),
                       float(chunk[2][rows].sum()), int(chunk[3][rows].sum()))
            chunk[4] = j + k
            n -= k
            done += k
            if chunk[4] == chunk[3].size:
                self._queue.pop(0)

    def restart(self):
        """Forget the last values (a gap: the next value does not follow them)."""
        self.tail = None

    def density(self):
        """Per-axis density [unit^2 s] (None before the first difference)."""
        if self.terms == 0:
            return None
        # white noise of density q: a mean over s has variance q / s; a first difference
        # 2 q / s, a second difference 6 q / s.
        mean_step = self.weight / self.terms
        gain = 2.0 if self.order == 1 else 6.0
        return self.sum_sq / self.terms * mean_step / gain


class NoiseIdentifier:
    """
    Running identification of accelerometer and gyro white noise at rest (runs pooled).

    Feed raw samples with :meth:`add_samples` and filter-period increments with
    :meth:`add_periods`; :meth:`estimate` gives the densities the filter should use.
    """

    def __init__(self):
        self._accel_sample, self._gyro_sample = _Scale(2), _Scale(2)
        self._accel_floor, self._gyro_floor = SpectralFloor(), SpectralFloor()
        self._accel_period, self._gyro_period = _Scale(1), _Scale(1)
        self._lsb = None  # (accel [m/s^2], gyro [rad/s]) steps per axis, from the first data
        self._dt = None
        self._accel_history = bias_instability.PeriodHistory()
        self._gyro_history = bias_instability.PeriodHistory()
        self._runs = 1

    def add_samples(self, f_b, omega_ib_b, dt_s, interval=None):
        """
        Add raw samples.

        Raw samples: specific force [m/s^2] and rate [rad/s], FRD, shape (runs, n, 3);
        ``dt_s`` the sample intervals [s], shape (n,) (or a scalar). With ``interval`` (n,),
        the filter interval of each sample, they wait for :meth:`commit`.
        """
        self._runs = f_b.shape[0]
        if self._lsb is None and f_b.shape[1] >= 100:
            self._lsb = (quantization.lsb_step(f_b), quantization.lsb_step(omega_ib_b))
            self._dt = float(np.mean(dt_s))
        self._accel_sample.add(f_b, dt_s, interval)
        self._gyro_sample.add(omega_ib_b, dt_s, interval)
        self._accel_floor.add(f_b, dt_s, interval)
        self._gyro_floor.add(omega_ib_b, dt_s, interval)

    def add_periods(self, dv_b, rotvec_b, duration_s, queued=False):
        """
        Add filter-period increments.

        Filter-period increments: velocity [m/s] and rotation vector [rad], FRD, shape
        (runs, k, 3), over ``duration_s`` [s], shape (k,); ``queued``: wait for
        :meth:`commit`, one period per call.
        """
        duration_s = np.asarray(duration_s, dtype=float).reshape(-1)
        interval = np.arange(duration_s.size) if queued else None
        accel, gyro = dv_b / duration_s[:, None], rotvec_b / duration_s[:, None]
        self._accel_period.add(accel, duration_s, interval)
        self._gyro_period.add(gyro, duration_s, interval)
        self._accel_history.add(accel, duration_s, queued)
        self._gyro_history.add(gyro, duration_s, queued)

    def commit(self, n=1, keep=None):
        """Take in the data of the next ``n`` queued filter intervals (``keep``: see _Scale)."""
        for scale in self._scales:
            scale.commit(n, keep)

    def restart(self):
        """After a gap in the data: the next sample does not follow the last one."""
        for scale in self._scales:
            scale.restart()

    @property
    def _scales(self):
        return (self._accel_sample, self._gyro_sample, self._accel_floor, self._gyro_floor,
                self._accel_period, self._gyro_period, self._accel_history,
                self._gyro_history)

    def _sample_density(self):
        """Per-sample densities (accel, gyro): the spectral floor, at least the LSB's."""
        out = []
        for floor, fallback, k in ((self._accel_floor, self._accel_sample, 0),
                                   (self._gyro_floor, self._gyro_sample, 1)):
            q = floor.density()
            if q is None:
                q = fallback.density()
            if q is not None and self._lsb is not None:
                q = np.maximum(q, quantization.density(self._lsb[k], self._dt))
            out.append(q)
        return out

    @property
    def lsb(self):
        """Return the recognised quantization steps (accel [m/s^2], gyro [rad/s]) or None."""
        return self._lsb

    @property
    def samples(self) -> int:
        """Return the samples per run seen so far."""
        return self._accel_sample.count

    def estimate(self) -> NoiseEstimate | None:
        """Return the densities to use (None until at least three samples are in)."""
        q_accel_s, q_gyro_s = self._sample_density()
        if q_accel_s is None:
            return None
        accel, accel_scale = _choose(q_accel_s, self._accel_period)
        gyro, gyro_scale = _choose(q_gyro_s, self._gyro_period)
        # Period means that vary more than either per-sample estimate (second differences, as
        # before the floor, or the floor: lines alias into the period means) are not read for
        # bias instability.
        q_accel_d, q_gyro_d = self._accel_sample.density(), self._gyro_sample.density()
        motion = _slow_motion(np.minimum(q_accel_d, q_accel_s), self._accel_period) or \
            _slow_motion(np.minimum(q_gyro_d, q_gyro_s), self._gyro_period)
        rw_accel = rw_gyro = np.zeros(3)
        if not motion:
            rw_accel = self._accel_history.random_walk(accel)
            rw_gyro = self._gyro_history.random_walk(gyro)
        return NoiseEstimate(accel_vrw_b=np.sqrt(accel), gyro_arw_b=np.sqrt(gyro),
                             accel_scale=accel_scale, gyro_scale=gyro_scale,
                             samples=self.samples, periods=self._accel_period.count,
                             accel_bias_rw_b=rw_accel, gyro_bias_rw_b=rw_gyro,
                             record_s=self._gyro_history.seconds, slow_motion=motion)


_Z = {p: float(quantiles.norm_ppf(p))
      for p in (_SIGNIFICANCE, _UPPER_BOUND, 1.0 - _SIGNIFICANCE)}


@functools.lru_cache(maxsize=1024)
def _chi2_quantile_ratio(p, dof):
    """
    Return ``chi2.ppf(p, dof) / dof``, fast.

    Wilson-Hilferty above 30 dof (within 0.5 %), exact below, cached (the exact quantile
    costs ~14 us, and this is called at every refinement).
    """
    if dof < 30:
        return float(quantiles.chi2_ppf(p, dof)) / dof
    c = 2.0 / (9.0 * dof)
    return (1.0 - c + _Z[p] * math.sqrt(c)) ** 3


def _slow_motion(q_sample, period: _Scale) -> bool:
    """Tell whether the filter-period density is significantly above the per-sample one."""
    q_period = period.density()
    dof = period.terms
    if q_period is None or dof < 1:
        return False
    return bool(np.any(q_period > _chi2_quantile_ratio(1.0 - _SIGNIFICANCE, dof) * q_sample))


def _choose(q_sample, period: _Scale):
    """Per-sample density, or the filter-period one where that is significantly smaller."""
    q_period = period.density()
    dof = period.terms  # differences per axis, all runs
    if q_period is None or dof < 1:
        return q_sample, 'sample'
    smaller = q_period < _chi2_quantile_ratio(_SIGNIFICANCE, dof) * q_sample
    if not np.any(smaller):
        return q_sample, 'sample'
    upper = q_period / _chi2_quantile_ratio(_UPPER_BOUND, dof)
    return np.where(smaller, np.minimum(upper, q_sample), q_sample), 'filter'


@dataclasses.dataclass(frozen=True)
class NoiseReport:
    """What ``noise: auto`` identified and what it assumed, for the status and the JSON."""

    mode: str
    """'auto' (identified) or 'given' (grade or explicit figures)."""
    noise_class: str
    """The class the turn-on bias priors come from ('' when given)."""
    gyro_arw_dpsh: float
    """ARW the filter uses [deg/sqrt(h)]."""
    accel_vrw_mps_sqrth: float
    """VRW the filter uses [m/s/sqrt(h)]."""
    gyro_bias_sigma_dph: float
    """Assumed turn-on (plus instability) gyro bias sigma [deg/h]."""
    accel_bias_sigma_ug: float
    """Assumed accelerometer bias sigma [micro-g]."""
    source: str
    """Where the bias priors come from, e.g. 'auto: tactical class'."""
    samples: int = 0
    """Samples per run the identification rests on."""
    scales: str = ''
    """Time scales the figures come from, e.g. 'accel sample, gyro filter'."""
    gyro_bias_rw_dph_sqrth: float = 0.0
    """Gyro bias random walk in Q [deg/h/sqrt(h)]: the class's, or what the data showed."""
    accel_bias_rw_ug_sqrth: float = 0.0
    """Accelerometer bias random walk in Q [micro-g/sqrt(h)]."""
    bias_rw_source: str = 'class'
    """'class' (the class's bias instability) or 'data' (seen in the data, larger)."""

    @property
    def assumptions(self) -> dict:
        """Return the figures static data cannot give, as stated with every heading sigma."""
        return {'gyro_bias_sigma_dph': self.gyro_bias_sigma_dph,
                'accel_bias_sigma_ug': self.accel_bias_sigma_ug, 'source': self.source}

    @property
    def identified(self) -> dict:
        """Return the figures identified from the data (empty when given)."""
        if self.mode != 'auto':
            return {}
        return {'noise_class': self.noise_class, 'gyro_arw_dpsh': self.gyro_arw_dpsh,
                'accel_vrw_mps_sqrth': self.accel_vrw_mps_sqrth, 'samples': self.samples,
                'time_scales': self.scales,
                'gyro_bias_rw_dph_sqrth': self.gyro_bias_rw_dph_sqrth,
                'accel_bias_rw_ug_sqrth': self.accel_bias_rw_ug_sqrth,
                'bias_rw_source': self.bias_rw_source}

    def describe(self) -> str:
        """One phrase for the status message."""
        if self.mode != 'auto':
            return (f'noise given (gyro bias {self.gyro_bias_sigma_dph:.3g} deg/h, '
                    f'{self.source})')
        return (f'noise auto: {self.noise_class} class (identified ARW '
                f'{self.gyro_arw_dpsh:.3g} deg/sqrt(h), VRW {self.accel_vrw_mps_sqrth:.3g} '
                f'm/s/sqrt(h); assumed gyro bias {self.gyro_bias_sigma_dph:.3g} deg/h, '
                f'accel bias {self.accel_bias_sigma_ug:.3g} ug)')


def auto_config(config: AlignmentConfig, estimate: NoiseEstimate):
    """
    Return the configuration ``noise: auto`` runs with, and its :class:`NoiseReport`.

    White noise from ``estimate``; turn-on bias priors and bias instability (bias random walk
    in Q, :meth:`AlignmentConfig.with_sensor`) from the class of the identified gyro ARW.
    """
    noise_class = noise_classes.classify(estimate.gyro_arw, estimate.accel_vrw)
    tuned = dataclasses.replace(config.with_sensor(noise_class.spec),
                                accel_vrw=estimate.accel_vrw, gyro_arw=estimate.gyro_arw)
    prior = noise_classes.priors(noise_class)
    report = NoiseReport(
        mode='auto', noise_class=noise_class.name,
        gyro_arw_dpsh=estimate.gyro_arw / units.DEG_PER_SQRT_HOUR,
        accel_vrw_mps_sqrth=estimate.accel_vrw / units.MPS_PER_SQRT_HOUR,
        gyro_bias_sigma_dph=tuned.gyro_bias_sd / units.DEG_PER_HOUR,
        accel_bias_sigma_ug=tuned.accel_bias_sd / units.MICRO_G, source=prior['source'],
        samples=estimate.samples,
        scales=f'accel {estimate.accel_scale}, gyro {estimate.gyro_scale}',
        gyro_bias_rw_dph_sqrth=tuned.gyro_bias_rw / GYRO_RW_UNIT,
        accel_bias_rw_ug_sqrth=tuned.accel_bias_rw / ACCEL_RW_UNIT)
    return tuned, report


def given_report(config: AlignmentConfig, source='given figures') -> NoiseReport:
    """Return the :class:`NoiseReport` of a configuration whose figures were given."""
    return NoiseReport(
        mode='given', noise_class='', gyro_arw_dpsh=config.gyro_arw / units.DEG_PER_SQRT_HOUR,
        accel_vrw_mps_sqrth=config.accel_vrw / units.MPS_PER_SQRT_HOUR,
        gyro_bias_sigma_dph=config.gyro_bias_sd / units.DEG_PER_HOUR,
        accel_bias_sigma_ug=config.accel_bias_sd / units.MICRO_G, source=source)


def changed_enough(old: float, new: float, tolerance=0.02) -> bool:
    """Tell whether a refined density moved by more than ``tolerance`` (relative)."""
    return not math.isclose(old, new, rel_tol=tolerance)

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
Noise identification of an IMU at rest: Allan deviation and the IEEE-952-style fit.

Per axis, the overlapping Allan deviation (``allantools.oadev``) on log-spaced cluster times,
read the way IEEE Std 952 Annex C, allan_variance_ros, imu_utils and kalibr_allan read it
(:mod:`insalign_ros.core.noise.allan_fit`): white noise ``N`` (ARW [rad/sqrt(s)], VRW
[m/s/sqrt(s)]) from the -1/2 line at tau = 1 s, bias instability ``B`` ([rad/s], [m/s^2]) from
the floor / 0.664, rate random walk ``K`` ([rad/s/sqrt(s)], [m/s^2/sqrt(s)]) from the +1/2
line at tau = 3 s; a term the record does not show is a 2-sigma upper bound.

The filter does not see the sensor's asymptotes but its data at two time scales: each IMU
interval (the strapdown increments) and each filter period (the ZUPT). Vibration, aliased
engine harmonics or quantization that look white there are what the filter must model, so the
equivalent white-noise densities ``adev(tau) sqrt(tau)`` at tau = IMU interval and tau =
filter period are returned too (they equal ``N`` for pure white noise).

1-sigma uncertainties: the relative 1-sigma of an Allan deviation estimated from ``n``
samples at cluster size ``m`` is about ``1 / sqrt(2 (n/m - 1))`` (Lawrence / Greenhall's
approximation from the number of independent clusters; conservative for the overlapping
estimator). Neighbouring points share data, so a fit over a region earns no averaging credit:
its relative sigma is that of its best-determined point, combined with the region's scatter
about the fitted line. The inputs are axis-agnostic (FRD or FLU alike).
"""

import dataclasses
import math

import numpy as np

from insalign_ros.core.noise.allan_fit import (  # noqa: F401 (public here too)
    AxisNoise, fit_axis, FLICKER_FLOOR, relative_sigma, RRW_READ_TAU_S, WHITE_READ_TAU_S)

POINTS_PER_DECADE = 10
"""Log-spaced cluster times per decade."""
MIN_CLUSTERS = 4
"""The longest cluster time leaves at least this many clusters (n/m >= 4, about 41 %)."""
MIN_DURATION_S = 60.0
"""Shortest record identified [s]: 60 clusters at a 1 s filter period (about 9 % 1-sigma)."""
MIN_SAMPLES = 100
"""Fewest samples identified."""
MAX_GAP_FRACTION = 0.01
"""Largest share of the record's duration lost in gaps (intervals > 1.5 x the median)."""


@dataclasses.dataclass(frozen=True)
class ImuNoise:
    """Identified noise of an IMU: three accelerometer and three gyro axes (input order)."""

    accel: tuple
    """Three :class:`AxisNoise`, specific force axes [m/s^2 based units]."""
    gyro: tuple
    """Three :class:`AxisNoise`, angular rate axes [rad/s based units]."""
    rate_hz: float
    """Sample rate [Hz] (from the median interval)."""
    duration_s: float
    """Record length [s]."""
    samples: int
    """Number of samples."""
    filter_period_s: float
    """Filter period the densities were evaluated at [s]."""

    @property
    def gyro_arw(self) -> float:
        """Largest gyro white noise over the axes [rad/sqrt(s)] (the safe figure)."""
        return max(axis.white_noise for axis in self.gyro)

    @property
    def accel_vrw(self) -> float:
        """Largest accelerometer white noise over the axes [m/s/sqrt(s)]."""
        return max(axis.white_noise for axis in self.accel)

    def noise_class(self):
        """Return the :class:`~insalign_ros.core.noise.classes.NoiseClass` of the gyro ARW."""
        from insalign_ros.core.noise import classes as noise_classes
        return noise_classes.classify(self.gyro_arw, self.accel_vrw)


def cluster_sizes(samples: int, rate_hz: float, filter_period_s: float = 1.0) -> np.ndarray:
    """Log-spaced cluster sizes 1 .. samples / MIN_CLUSTERS, plus the filter period's."""
    m_max = max(1, samples // MIN_CLUSTERS)
    count = max(2, int(math.log10(max(m_max, 1)) * POINTS_PER_DECADE) + 1)
    m = np.unique(np.round(np.logspace(0.0, math.log10(m_max), count)).astype(np.int64))
    m_filter = int(round(filter_period_s * rate_hz))
    if 1 <= m_filter <= m_max:
        m = np.union1d(m, [m_filter])
    return m


def allan_deviation(y, rate_hz: float, m) -> tuple:
    """
    Overlapping Allan deviation of a uniformly sampled rate signal.

    Parameters
    ----------
    y : array_like, shape (n,)
        Rate samples (angular rate [rad/s] or specific force [m/s^2]).
    rate_hz : float
        Sample rate [Hz].
    m : array_like of int
        Cluster sizes (cluster time m / rate_hz).

    Returns
    -------
    tau_s, adev : numpy.ndarray
        Cluster times [s] and Allan deviation [unit of y] (allantools drops sizes that leave
        no cluster).

    """
    # Imported here: allantools pulls in scipy.interpolate and more (0.3-0.5 s measured on
    # the 2-core dev box), which importing the core for alignment alone should not pay.
    import allantools
    y = np.asarray(y, dtype=float)
    # The mean does not change the Allan deviation; removing it keeps the cumulative sum
    # (phase) small, so 1e7-sample records lose no precision to gravity or Earth rate.
    tau_s, adev, _, _ = allantools.oadev(y - y.mean(), rate=rate_hz, data_type='freq',
                                         taus=np.asarray(m, dtype=float) / rate_hz)
    return np.asarray(tau_s, dtype=float), np.asarray(adev, dtype=float)


def sample_rate(t_s) -> tuple:
    """
    Sample rate [Hz] from the median interval and the duration [s]; ValueError if unusable.

    Allan deviation needs uniform sampling: times must increase, and gaps (intervals beyond
    1.5 median intervals) may lose at most :data:`MAX_GAP_FRACTION` of the record.
    """
    t_s = np.asarray(t_s, dtype=float)
    if t_s.ndim != 1 or t_s.size < MIN_SAMPLES:
        raise ValueError(f'noise identification needs at least {MIN_SAMPLES} samples, got '
                         f'{t_s.size}')
    dt = np.diff(t_s)
    if not np.all(np.isfinite(t_s)) or np.any(dt <= 0.0):
        raise ValueError('sample times must be finite and strictly increasing')
    dt_median = float(np.median(dt))
    duration_s = float(t_s[-1] - t_s[0]) + dt_median
    gaps = dt[dt > 1.5 * dt_median]
    lost_s = float(np.sum(gaps - dt_median))
    if lost_s > MAX_GAP_FRACTION * duration_s:
        raise ValueError(f'{gaps.size} gaps lose {lost_s:.3g} s of {duration_s:.3g} s '
                         f'(> {MAX_GAP_FRACTION:.0%}): Allan deviation needs uniform sampling')
    if duration_s < MIN_DURATION_S:
        raise ValueError(f'the record lasts {duration_s:.1f} s; noise identification needs '
                         f'at least {MIN_DURATION_S:g} s at rest (1 h or more to see the '
                         'bias instability)')
    return 1.0 / dt_median, duration_s


def identify_noise(t_s, f_b, omega_b, filter_period_s: float = 1.0, progress=None) \
        -> ImuNoise:
    """
    Identify the noise of an IMU at rest, per axis.

    Parameters
    ----------
    t_s : array_like, shape (n,)
        Sample times [s], uniformly spaced.
    f_b : array_like, shape (n, 3)
        Specific force [m/s^2], body axes (FRD or FLU: the figures are per axis).
    omega_b : array_like, shape (n, 3)
        Angular rate [rad/s], the same body axes.
    filter_period_s : float
        Filter period whose time scale is evaluated [s] (the filter's 1 s by default).
    progress : callable, optional
        Called with 1 after each of the six channels (e.g. ``tqdm.update``).

    Returns
    -------
    ImuNoise
        Per-axis :class:`AxisNoise` of the accelerometers and gyros.

    Raises
    ------
    ValueError
        On a record too short, not uniformly sampled, of the wrong shape or non-finite.

    """
    rate_hz, duration_s = sample_rate(t_s)
    f_b, omega_b = np.asarray(f_b, dtype=float), np.asarray(omega_b, dtype=float)
    n = len(t_s)
    for name, value in (('f_b', f_b), ('omega_b', omega_b)):
        if value.shape != (n, 3):
            raise ValueError(f'`{name}` must have shape ({n}, 3), got {value.shape}')
        if not np.all(np.isfinite(value)):
            raise ValueError(f'`{name}` holds non-finite values')
    longest_s = duration_s / MIN_CLUSTERS
    if not (math.isfinite(filter_period_s) and 0.0 < filter_period_s <= longest_s):
        raise ValueError(f'`filter_period_s` must be positive seconds, at most 1/{MIN_CLUSTERS} '
                         f'of the record ({duration_s:.1f} s), got {filter_period_s}')
    m = cluster_sizes(n, rate_hz, filter_period_s)
    axes = []
    for name, signal in (('f_b', f_b), ('omega_b', omega_b)):
        for axis in range(3):
            tau_s, adev = allan_deviation(signal[:, axis], rate_hz, m)
            try:
                axes.append(fit_axis(tau_s, adev, n, rate_hz, filter_period_s))
            except ValueError as err:
                raise ValueError(f'`{name}` axis {axis}: {err}') from None
            if progress is not None:
                progress(1)
    return ImuNoise(accel=tuple(axes[:3]), gyro=tuple(axes[3:]), rate_hz=rate_hz,
                    duration_s=duration_s, samples=n, filter_period_s=filter_period_s)
